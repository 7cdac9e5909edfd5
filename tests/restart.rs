//! Checkpoint and restart. With steps of exactly 2^-10 s (so that t adds up without
//! rounding), a run of 2N steps against N steps, a checkpoint, and a restart for N more:
//! - on the same rank count (2) the final particle states and probes.csv are identical,
//!   byte for byte, for the tank at rest, for the jet (whose inflow releases rows in both
//!   halves: the open-boundary state is in the checkpoint), and for the dam break and the
//!   elliptical drop, whose front.csv and drop.csv are too (their series are in it);
//! - the 2-rank checkpoint resumed on 1 rank agrees within the solver tolerance (rtol 1e-12:
//!   max |dp| / max |p| <= 1e-6, positions within 1e-9 m);
//! - rank 0 alone reads the checkpoint: a restart whose rank 1 cannot see the file (another
//!   working directory, as on a host without the shared file system) continues bit for bit;
//! - a checkpoint of another case is refused, naming both cases;
//! - SIGTERM to one rank of a 2-rank run stops both after the same step, with exit code 5, a
//!   checkpoint and a summary with status "interrupted"; the checkpoint restarts.

mod common;

use common::{
    mpirun_ranks_apart, mpirun_with_env, read_summary, scratch_dir, write_case, Finished,
    RankSetting,
};
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const LIMIT: Duration = Duration::from_secs(300);
const DT: f64 = 0.0009765625;
const TIGHT: [&str; 2] = ["-ppe_ksp_rtol", "1e-12"];

/// `file` at d0 = 10 mm with dt = 2^-10 s for `steps` steps, checkpoints every `every`
/// steps, no snapshots.
fn case_text(file: &str, steps: usize, every: usize) -> String {
    let text =
        std::fs::read_to_string(common::repo_root().join("cases").join(file)).expect("read case");
    let mut text = text.replace("d0 = 0.005", "d0 = 0.01");
    for old in ["dt_max = 1e-4", "dt_max = 2e-4", "dt_max = 1e-3"] {
        text = text.replace(old, &format!("dt_max = {DT}"));
    }
    for old in ["end = 0.5 ", "end = 1.2 ", "end = 0.3 ", "end = 0.76 "] {
        text = text.replace(old, &format!("end = {} ", steps as f64 * DT));
    }
    text.replace("snapshots = true", "snapshots = false")
        .replace("[output]", &format!("[output]\ncheckpoint_steps = {every}"))
}

/// Runs `case` on `ranks` ranks into `dir/name` (with the final state), optionally from
/// `restart`; returns the output directory.
fn run(ranks: usize, case: &str, out: &Path, restart: Option<&Path>, petsc: &[&str]) -> Finished {
    let out = out.display().to_string();
    let restart = restart.map(|p| p.display().to_string());
    let mut args = vec!["run", case, "--out", &out, "--quiet"];
    if let Some(restart) = &restart {
        args.extend(["--restart", restart]);
    }
    args.extend(petsc);
    mpirun_with_env(ranks, &[("CHLMPS_FINAL_STATE", "1")], &args, LIMIT)
}

fn ok(finished: Finished) {
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
}

/// 2N steps in one go (`full`) and N steps (`half`) on `ranks`; returns both directories.
fn full_and_half(
    tag: &str,
    file: &str,
    n: usize,
    ranks: usize,
    petsc: &[&str],
) -> (PathBuf, PathBuf, String) {
    let dir = scratch_dir(tag);
    let full = write_case(&dir, "full.toml", &case_text(file, 2 * n, n));
    let half = write_case(&dir, "half.toml", &case_text(file, n, n));
    ok(run(ranks, &full, &dir.join("full"), None, petsc));
    ok(run(ranks, &half, &dir.join("half"), None, petsc));
    (dir.join("full"), dir.join("half"), full)
}

/// Runs `file` for 2N steps in one go and for N, then restarts the N-step checkpoint for N
/// more, all on 2 ranks: the final state, probes.csv and each of `recorded` (front.csv,
/// drop.csv) must be the same bytes.
fn bitwise_restart(tag: &str, file: &str, n: usize, recorded: &[&str]) -> serde_json::Value {
    bitwise_restart_on(tag, file, n, 2, recorded)
}

/// [`bitwise_restart`] on `ranks` ranks.
fn bitwise_restart_on(
    tag: &str,
    file: &str,
    n: usize,
    ranks: usize,
    recorded: &[&str],
) -> serde_json::Value {
    let (full, half, full_case) = full_and_half(tag, file, n, ranks, &[]);
    let resumed = full.with_file_name("resumed");
    ok(run(
        ranks,
        &full_case,
        &resumed,
        Some(&half.join("checkpoint.bin")),
        &[],
    ));
    for &name in ["final-state.csv", "probes.csv"].iter().chain(recorded) {
        let (a, b) = (full.join(name), resumed.join(name));
        let (a, b) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        assert!(
            a == b,
            "{tag}: {name} differs between the run in one go and the restart"
        );
    }
    let summary = read_summary(&resumed);
    assert_eq!(summary["status"], "complete");
    assert_eq!(summary["steps"], 2 * n);
    assert_eq!(summary["results"]["restart_step"], n);
    let one_go = read_summary(&full);
    assert_eq!(
        summary["solver"]["iterations"],
        one_go["solver"]["iterations"]
    );
    summary
}

#[test]
fn a_tank_restarted_on_the_same_rank_count_continues_bit_for_bit() {
    bitwise_restart("restart-tank", "hydrostatic.toml", 4, &[]);
}

#[test]
fn a_jet_restarted_on_the_same_rank_count_continues_bit_for_bit() {
    // a row is released every d0 / U = 7.6 ms, about 8 steps: twice in each half
    let summary = bitwise_restart("restart-jet", "jet-coarse.toml", 20, &[]);
    let ledger = &summary["results"]["open_boundaries"];
    assert!(ledger["released_rows"].as_u64().unwrap() >= 4, "{ledger}");
    assert_eq!(ledger["conserved"], true, "{ledger}");
}

#[test]
fn a_dam_break_restarted_continues_its_front_series_bit_for_bit() {
    // front.csv at the first step 2 ms or more after the last sample, every third step of
    // 2^-10 s: 7 samples in 20 steps, 3 of them after the restart
    let summary = bitwise_restart("restart-dambreak", "dambreak.toml", 10, &["front.csv"]);
    let figures = &summary["results"]["dam_break"];
    assert_eq!(figures["samples"], 7, "{figures}");
}

#[test]
fn an_elliptical_drop_restarted_continues_its_comparison_bit_for_bit() {
    // a sample every step (no probe_interval): 20, 10 of them after the restart
    let summary = bitwise_restart(
        "restart-drop",
        "elliptical-drop-coarse.toml",
        10,
        &["drop.csv"],
    );
    let figures = &summary["results"]["elliptical_drop"];
    assert_eq!(figures["samples"], 20, "{figures}");
}

/// On 4 ranks (oversubscribed) the elliptical drop, a round domain, is cut by the default
/// bisection into 2 x 2 boxes; the checkpoint keeps that tree (both axes), so the restart
/// decomposes as the run did and continues bit for bit. (A restart that balanced afresh
/// would cut the particles where they are at the checkpoint, not where they were at t = 0,
/// and differ in the last digits.)
#[test]
fn a_restart_on_four_ranks_keeps_the_bisection_and_continues_bit_for_bit() {
    let summary = bitwise_restart_on(
        "restart-drop-four",
        "elliptical-drop-coarse.toml",
        10,
        4,
        &["drop.csv"],
    );
    let domain = &summary["results"]["domain"];
    let axes: Vec<&str> = domain["cuts"]
        .as_array()
        .expect("cuts")
        .iter()
        .map(|cut| cut["axis"].as_str().expect("axis"))
        .collect();
    assert_eq!(axes, ["x", "y", "y"], "{domain}");
    assert_eq!(domain["rebalances"], 0, "{domain}");
}

/// The checkpoint is given by a relative path that only rank 0's working directory holds:
/// rank 1 starts in an empty directory. Rank 0 reads the file and sends rank 1 its share, so
/// the restart runs and continues bit for bit. (When every rank read the file, rank 1 was
/// refused the file while rank 0 went on, and the job hung.)
#[test]
fn a_restart_needs_the_checkpoint_on_rank_0_only() {
    let (full, half, full_case) = full_and_half("restart-rank-0", "dambreak.toml", 10, 2, &[]);
    let blind = full.with_file_name("no-checkpoint-here");
    std::fs::create_dir_all(&blind).expect("create directory");
    let resumed = full.with_file_name("resumed").display().to_string();
    let env = [("CHLMPS_FINAL_STATE", "1")];
    let finished = mpirun_ranks_apart(
        &[
            RankSetting {
                dir: &half,
                env: &env,
            },
            RankSetting {
                dir: &blind,
                env: &env,
            },
        ],
        &[
            "run",
            &full_case,
            "--restart",
            "checkpoint.bin",
            "--out",
            &resumed,
            "--quiet",
        ],
        LIMIT,
    );
    ok(finished);
    let resumed = Path::new(&resumed);
    for name in ["final-state.csv", "probes.csv", "front.csv"] {
        let (a, b) = (full.join(name), resumed.join(name));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{name} differs between the run in one go and the restart"
        );
    }
    assert_eq!(read_summary(resumed)["results"]["restart_step"], 10);
}

/// `global id -> (kind, x, y, pressure)` of a final-state.csv.
fn final_state(dir: &Path) -> BTreeMap<u64, (String, f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("final-state.csv")).expect("final-state.csv");
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let number = |k: usize| f[k].parse::<f64>().unwrap();
            (
                f[0].parse().unwrap(),
                (f[1].to_string(), number(2), number(3), number(6)),
            )
        })
        .collect()
}

#[test]
fn a_two_rank_checkpoint_resumes_on_one_rank_within_the_solver_tolerance() {
    let (full, half, full_case) = full_and_half("restart-1-rank", "hydrostatic.toml", 4, 2, &TIGHT);
    let resumed = full.with_file_name("resumed-1");
    ok(run(
        1,
        &full_case,
        &resumed,
        Some(&half.join("checkpoint.bin")),
        &TIGHT,
    ));
    let (a, b) = (final_state(&full), final_state(&resumed));
    assert!(a.keys().eq(b.keys()), "different particles");
    let p_max = common::max_or_nan(a.values().map(|s| s.3.abs()));
    let (mut dp, mut dr) = (0.0f64, 0.0f64);
    for (id, s) in &a {
        let t = &b[id];
        assert_eq!(s.0, t.0, "kind of {id}");
        dr = common::max_or_nan([dr, (s.1 - t.1).abs(), (s.2 - t.2).abs()]);
        dp = common::nan_max(dp, (s.3 - t.3).abs());
    }
    eprintln!(
        "2 ranks vs 1 rank after a restart: max |dp|/max |p| = {:.3e}, max |dr| = {dr:.3e} m",
        dp / p_max
    );
    assert!(dp / p_max <= 1e-6, "max |dp| / max |p| = {:e}", dp / p_max);
    assert!(dr <= 1e-9, "positions differ by {dr:e} m");
    assert!(p_max > 500.0, "max pressure {p_max}");
}

#[test]
fn a_checkpoint_of_another_case_is_refused_naming_both() {
    let (_, half, _) = full_and_half("restart-mismatch", "hydrostatic.toml", 2, 1, &[]);
    let dir = half.parent().unwrap().to_path_buf();
    let other = case_text("hydrostatic.toml", 4, 2)
        .replace("name = \"hydrostatic\"", "name = \"denser\"")
        .replace("density = 1000.0", "density = 1100.0");
    let other = write_case(&dir, "other.toml", &other);
    let finished = run(
        1,
        &other,
        &dir.join("other"),
        Some(&half.join("checkpoint.bin")),
        &[],
    );
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    let message = &finished.stderr;
    for part in [
        "checkpoint.bin",
        "'hydrostatic'",
        "half.toml",
        "'denser'",
        "other.toml",
    ] {
        assert!(message.contains(part), "message lacks {part}: {message}");
    }
    assert!(!dir.join("other/summary.json").exists());
}

/// The pids of the `chlmps` processes whose command line mentions `marker`.
fn ranks_running(marker: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let comm = std::fs::read_to_string(format!("/proc/{pid}/comm")).unwrap_or_default();
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        if comm.trim() == "chlmps" && String::from_utf8_lossy(&cmdline).contains(marker) {
            pids.push(pid);
        }
    }
    pids.sort_unstable();
    pids
}

#[test]
fn sigterm_to_one_rank_stops_all_with_a_checkpoint_and_an_interrupted_summary() {
    signal_to_one_rank_stops_all("TERM");
}

/// A hang-up (the terminal or ssh session gone) and a batch scheduler's warning signal stop
/// the run as SIGTERM does (PETSc's own handler, which would abort the job, is off).
#[test]
fn sighup_and_sigusr1_stop_a_run_as_sigterm_does() {
    signal_to_one_rank_stops_all("HUP");
    signal_to_one_rank_stops_all("USR1");
}

/// `SIG{signal}` to rank 1 of a 2-rank run, after its first step: both ranks stop after the
/// same step, exit 5, with a checkpoint that continues and a summary that names the signal.
fn signal_to_one_rank_stops_all(signal: &str) {
    let dir = scratch_dir(&format!("restart-sig{}", signal.to_lowercase()));
    // long enough never to end by itself within the test
    let case = write_case(
        &dir,
        "long.toml",
        &case_text("hydrostatic.toml", 100_000, 1_000_000),
    );
    let out = dir.join("out");
    let mpi_job = common::one_mpi_job_at_a_time();
    let mut mpirun = common::mpirun_command(2, &[]);
    let session_directory = common::OpenMpiTmpdir::for_command(&mut mpirun);
    let mut child = mpirun
        .args(["run", &case, "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start mpirun");
    // whatever fails below, the job does not outlive the test
    let _kill_session = common::KillSessionOnDrop(child.id());
    // stdout's lines and stderr are read on threads, so that every wait below has a deadline
    // (LIMIT) after which the session is killed: the test cannot hang
    let (line_sender, lines) = std::sync::mpsc::channel::<String>();
    let stdout = child.stdout.take().unwrap();
    let out_reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if line_sender.send(line).is_err() {
                break;
            }
        }
    });
    let mut stderr_pipe = child.stderr.take().unwrap();
    let err_reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = std::io::Read::read_to_string(&mut stderr_pipe, &mut text);
        text
    });
    // wait for the first progress line (step 1 done), then signal rank 1 only
    let started = Instant::now();
    let first = match lines.recv_timeout(LIMIT) {
        Ok(line) => line,
        Err(why) => {
            // no line in time (the session is killed), or mpirun closed its stdout (ended)
            let (status, timed_out, _) =
                common::wait_with_limit(&mut child, Duration::from_secs(10), true);
            let stderr = err_reader.join().unwrap_or_default();
            panic!(
                "no progress line ({why:?}; mpirun exit {:?}, killed: {timed_out}); stderr:\n{stderr}",
                status.code()
            );
        }
    };
    assert!(first.starts_with("step"), "{first}");
    let ranks = loop {
        let ranks = ranks_running(&case);
        if ranks.len() == 2 || started.elapsed() > LIMIT {
            break ranks;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(ranks.len(), 2, "rank processes {ranks:?}");
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &ranks[1].to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let (status, timed_out, survivors) = common::wait_with_limit(&mut child, LIMIT, true);
    let code = status.code();
    drop((session_directory, mpi_job));
    let stderr = err_reader.join().unwrap_or_default();
    let _ = out_reader.join();
    let rest: Vec<String> = lines.try_iter().collect();
    assert!(
        !timed_out && survivors.is_empty(),
        "the job did not end within {LIMIT:?} of SIG{signal} (killed; survivors {survivors:?}); \
         stdout {rest:?}\nstderr {stderr}"
    );
    assert_eq!(code, Some(5), "stdout {rest:?}\nstderr {stderr}");
    assert!(
        stderr.contains(&format!("interrupted by SIG{signal}")),
        "{stderr}"
    );
    // a tank can be continued, and is told how
    assert!(stderr.contains("continue with --restart"), "{stderr}");
    let summary = read_summary(&out);
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(
        summary["results"]["interrupted_by"],
        format!("SIG{signal}").as_str()
    );
    let steps = summary["steps"].as_u64().unwrap() as usize;
    assert_eq!(summary["results"]["checkpoint_step"], steps);
    assert!(steps >= 1);
    // the checkpoint is valid: two more steps from it on one rank
    let more = write_case(
        &dir,
        "more.toml",
        &case_text("hydrostatic.toml", steps + 2, 1_000_000),
    );
    ok(run(
        1,
        &more,
        &dir.join("more"),
        Some(&out.join("checkpoint.bin")),
        &[],
    ));
    let resumed = read_summary(&dir.join("more"));
    assert_eq!(resumed["steps"], steps + 2);
    assert_eq!(resumed["results"]["restart_step"], steps);
    eprintln!(
        "SIG{signal} after step {steps}: checkpoint restarted to step {}",
        steps + 2
    );
}
