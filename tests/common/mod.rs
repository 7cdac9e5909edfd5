//! Shared helpers of the integration tests: running the built `chlmps` binary, alone or under
//! `mpirun`, with a time limit, in a scratch directory.
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One mpirun at a time per test binary: the machine has two cores.
static MPI_JOBS: Mutex<()> = Mutex::new(());

/// Numbers the Open MPI session directories of this test binary's jobs.
static OPEN_MPI_JOBS_STARTED: AtomicUsize = AtomicUsize::new(0);

/// A session directory of its own for one Open MPI job (`OMPI_MCA_orte_tmpdir_base`),
/// removed when dropped. Without it Open MPI 4.1's jobs share `/tmp/ompi.HOST.UID`, which a
/// job ending may remove while another creates its directory in it: the second job then
/// dies at start-up (open-mpi/ompi#8510), as a singleton `chlmps` can beside an mpirun.
pub struct OpenMpiTmpdir(PathBuf);

impl OpenMpiTmpdir {
    /// Creates the directory and points `command`'s Open MPI at it.
    pub fn for_command(command: &mut Command) -> OpenMpiTmpdir {
        let number = OPEN_MPI_JOBS_STARTED.fetch_add(1, Ordering::Relaxed);
        // short: Open MPI puts Unix socket paths under it
        let dir = std::env::temp_dir().join(format!("chlmps-ompi-{}-{number}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create Open MPI session directory");
        command.env("OMPI_MCA_orte_tmpdir_base", &dir);
        OpenMpiTmpdir(dir)
    }
}

impl Drop for OpenMpiTmpdir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Holds off every other mpirun of this test binary while the guard lives (for a test that
/// drives its own `mpirun` process).
pub fn one_mpi_job_at_a_time() -> MutexGuard<'static, ()> {
    MPI_JOBS.lock().unwrap_or_else(|e| e.into_inner())
}

pub fn chlmps_binary() -> &'static str {
    env!("CARGO_BIN_EXE_chlmps")
}

/// The repository root (where `cases/` is).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty scratch directory for one test.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = repo_root()
        .join("target")
        .join("test-scratch")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// The result of a finished (or killed) process.
pub struct Finished {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub timed_out: bool,
    /// Processes of the launched session still alive after it ended (only for [`mpirun`]):
    /// ranks that outlived `mpirun`. Empty when every rank has ended.
    pub survivors: Vec<u32>,
}

impl Finished {
    pub fn describe(&self) -> String {
        format!(
            "exit {:?}{}{}\n--- stdout\n{}\n--- stderr\n{}",
            self.code,
            if self.timed_out { " (timed out)" } else { "" },
            if self.survivors.is_empty() {
                String::new()
            } else {
                format!(" (survivors {:?})", self.survivors)
            },
            self.stdout,
            self.stderr
        )
    }
}

/// Live (not zombie) processes whose session id is `session`, read from `/proc`.
fn session_members(session: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|entry| entry.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&pid| {
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
                return false;
            };
            // after "pid (comm)": state ppid pgrp session ...
            let Some(tail) = stat.rsplit_once(')').map(|(_, tail)| tail) else {
                return false;
            };
            let fields: Vec<&str> = tail.split_whitespace().collect();
            fields.len() > 3 && fields[0] != "Z" && fields[3].parse() == Ok(session)
        })
        .collect()
}

fn signal(pids: &[u32], name: &str) {
    if pids.is_empty() {
        return;
    }
    let _ = Command::new("kill")
        .arg(format!("-{name}"))
        .args(pids.iter().map(u32::to_string))
        .stderr(Stdio::null())
        .status();
}

/// Runs `command`, killing it after `limit`. With `own_session` the command was started under
/// `setsid` (same pid, new session): on a timeout every process of that session is killed, and
/// after the end the processes still in it are reported as `survivors`.
fn run_with_limit(command: Command, limit: Duration) -> Finished {
    run_in_session(command, limit, false)
}

/// Waits for `child` at most `limit`, then kills it (with `own_session`, as started under
/// `setsid`: every process of its session, and after the end the session's survivors, which
/// are returned). Returns the exit status and whether the limit was hit. Never blocks longer
/// than `limit` plus a few seconds of grace.
pub fn wait_with_limit(
    child: &mut Child,
    limit: Duration,
    own_session: bool,
) -> (ExitStatus, bool, Vec<u32>) {
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > limit {
            timed_out = true;
            if own_session {
                // mpirun forwards SIGTERM to its ranks; then SIGKILL whatever is left
                signal(&[child.id()], "TERM");
                std::thread::sleep(Duration::from_secs(2));
                signal(&session_members(child.id()), "KILL");
            }
            let _ = child.kill();
            break child.wait().expect("wait after kill");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut survivors = Vec::new();
    if own_session {
        // give the ranks of an aborted job a moment to be reaped
        let grace = Instant::now();
        survivors = session_members(child.id());
        while !survivors.is_empty() && grace.elapsed() < Duration::from_secs(3) {
            std::thread::sleep(Duration::from_millis(50));
            survivors = session_members(child.id());
        }
        signal(&survivors, "KILL");
    }
    (status, timed_out, survivors)
}

fn run_in_session(mut command: Command, limit: Duration, own_session: bool) -> Finished {
    let _session_directory = OpenMpiTmpdir::for_command(&mut command);
    command.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = command.spawn().expect("spawn process");
    let mut stdout = child.stdout.take().expect("stdout");
    let mut stderr = child.stderr.take().expect("stderr");
    let out_reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = stdout.read_to_string(&mut text);
        text
    });
    let err_reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = stderr.read_to_string(&mut text);
        text
    });
    let (status, timed_out, survivors) = wait_with_limit(&mut child, limit, own_session);
    Finished {
        code: status.code(),
        stdout: out_reader.join().unwrap_or_default(),
        stderr: err_reader.join().unwrap_or_default(),
        timed_out,
        survivors,
    }
}

/// Runs `chlmps ARGS` directly (no mpirun).
pub fn chlmps(args: &[&str], limit: Duration) -> Finished {
    let mut command = Command::new(chlmps_binary());
    command.args(args).current_dir(repo_root());
    run_with_limit(command, limit)
}

/// Runs `mpirun -n RANKS chlmps ARGS` (with `--oversubscribe` beyond two ranks) in a session
/// of its own (`setsid`), so that ranks outliving `mpirun` can be found and killed.
pub fn mpirun(ranks: usize, args: &[&str], limit: Duration) -> Finished {
    mpirun_with_env(ranks, &[], args, limit)
}

/// [`mpirun`] with environment variables `(name, value)` set for every rank (`-x`).
pub fn mpirun_with_env(
    ranks: usize,
    env: &[(&str, &str)],
    args: &[&str],
    limit: Duration,
) -> Finished {
    let _guard = one_mpi_job_at_a_time();
    let mut command = mpirun_command(ranks, env);
    command.args(args);
    run_in_session(command, limit, true)
}

/// `setsid mpirun -n RANKS ... chlmps` (in the repository root), its arguments still to add:
/// the command [`mpirun_with_env`] runs, for a test that drives the process itself (it must
/// hold [`one_mpi_job_at_a_time`] and an [`OpenMpiTmpdir`] while the job runs).
pub fn mpirun_command(ranks: usize, env: &[(&str, &str)]) -> Command {
    let mut command = setsid_mpirun(ranks);
    command.args(["-n", &ranks.to_string()]);
    for (name, value) in env {
        command.env(name, value).args(["-x", name]);
    }
    command.arg(chlmps_binary()).current_dir(repo_root());
    command
}

/// `setsid mpirun` run as root, unbound, oversubscribed beyond two of its `ranks`: what
/// every `mpirun` of the tests starts with.
fn setsid_mpirun(ranks: usize) -> Command {
    let mut command = Command::new("setsid");
    command
        .arg("mpirun")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .args(["--bind-to", "none"]);
    if ranks > 2 {
        command.arg("--oversubscribe");
    }
    command
}

/// One rank of [`mpirun_ranks_apart`]: its working directory and its own environment.
pub struct RankSetting<'a> {
    pub dir: &'a Path,
    pub env: &'a [(&'a str, &'a str)],
}

/// `mpirun` with rank k in `ranks[k].dir` as its working directory and `ranks[k].env` in its
/// environment only (Open MPI's MPMD form, `-n 1 --wdir DIR -x NAME=VALUE chlmps ARGS : ...`),
/// each given `args`: ranks that see different files and variables, as on hosts without a
/// shared file system, where `mpirun` passes the launching shell's environment to its own
/// host's ranks only.
pub fn mpirun_ranks_apart(ranks: &[RankSetting], args: &[&str], limit: Duration) -> Finished {
    let _guard = one_mpi_job_at_a_time();
    let mut command = setsid_mpirun(ranks.len());
    for (k, rank) in ranks.iter().enumerate() {
        if k > 0 {
            command.arg(":");
        }
        command.args(["-n", "1", "--wdir"]).arg(rank.dir);
        for (name, value) in rank.env {
            command.args(["-x", &format!("{name}={value}")]);
        }
        command.arg(chlmps_binary()).args(args);
    }
    command.current_dir(repo_root());
    run_in_session(command, limit, true)
}

/// Reads `dir/summary.json`.
pub fn read_summary(dir: &Path) -> serde_json::Value {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// `text` (the case file `file`) with `from` replaced by `to`, where it must hold `from`
/// exactly once: a substitution that silently matched nothing would test another case.
pub fn replace_once(text: &str, from: &str, to: &str, file: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "{file} should hold `{from}` exactly once"
    );
    text.replacen(from, to, 1)
}

/// The case file `cases/FILE` with each `(from, to)` of `edits` substituted in turn, each
/// matching exactly once ([`replace_once`]).
pub fn edited_case(file: &str, edits: &[(&str, &str)]) -> String {
    let path = repo_root().join("cases").join(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    edits
        .iter()
        .fold(text, |text, (from, to)| replace_once(&text, from, to, file))
}

/// Writes `text` as a case file `name` in `dir` and returns its path as a string.
pub fn write_case(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write case");
    path.display().to_string()
}

/// The larger of `a` and `b`, NaN if either is NaN (`f64::max` returns the other one, so a
/// NaN pressure or position would vanish from a largest difference and pass its bound).
pub fn nan_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The largest of `values` (0 for none), NaN if any is NaN.
pub fn max_or_nan(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, nan_max)
}

/// Kills (SIGKILL) every process of the session led by `leader` when dropped, for a test that
/// drives an `mpirun` under `setsid` itself: a failed assertion then leaves no job running.
pub struct KillSessionOnDrop(pub u32);

impl Drop for KillSessionOnDrop {
    fn drop(&mut self) {
        signal(&session_members(self.0), "KILL");
    }
}
