//! Bad input and failing solves: each class of bad case file gives one clear message (file,
//! line where known, field, reason) from rank 0 only and exit code 2 under `mpirun -n 2`, with
//! no output directory; a PETSc error ends every rank, without a hang; a diverged solve exits 4;
//! a failure on one rank alone, while the other waits for it in the step's exchanges, aborts
//! the job after `--peer-timeout` instead of hanging it.

mod common;

use common::{chlmps, mpirun, mpirun_with_env, repo_root, scratch_dir, write_case, Finished};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(60);

/// A bad case: a real case file of `cases/` with `from` replaced by `to` (exactly once).
struct BadCase {
    tag: &'static str,
    base: &'static str,
    from: &'static str,
    to: &'static str,
    /// The field the message must name, as the parser spells it.
    field: &'static str,
    /// Text of the reason the message must give.
    reason: &'static str,
}

const BAD_CASES: [BadCase; 8] = [
    BadCase {
        tag: "unknown-field",
        base: "poisson.toml",
        from: "cells = 64",
        to: "cels = 64",
        field: "geometry.cels",
        reason: "unknown field",
    },
    BadCase {
        tag: "wrong-type",
        base: "diffusion-L10.toml",
        from: "divisions = 10 ",
        to: "divisions = \"ten\" ",
        field: "geometry.divisions",
        reason: "invalid type: string \"ten\"",
    },
    BadCase {
        tag: "negative-d0",
        base: "hydrostatic.toml",
        from: "d0 = 0.005 ",
        to: "d0 = -0.005 ",
        field: "particles.d0",
        reason: "must be > 0, got -0.005",
    },
    BadCase {
        tag: "zero-d0",
        base: "hydrostatic.toml",
        from: "d0 = 0.005 ",
        to: "d0 = 0.0 ",
        field: "particles.d0",
        reason: "must be > 0, got 0",
    },
    BadCase {
        tag: "probe-outside",
        base: "diffusion-L10.toml",
        from: "position = [0.5, 0.5]",
        to: "position = [0.5, 1.5]",
        field: "probes[0].position",
        reason: "outside",
    },
    BadCase {
        tag: "unknown-geometry",
        base: "poisson.toml",
        from: "kind = \"grid-poisson\"",
        to: "kind = \"bathtub\"",
        field: "geometry.kind",
        reason: "unknown variant `bathtub`",
    },
    BadCase {
        tag: "duplicate-probe",
        base: "hydrostatic.toml",
        from: "name = \"B\"",
        to: "name = \"A\"",
        field: "probes[1].name",
        reason: "duplicate probe name \"A\"",
    },
    BadCase {
        tag: "courant-past-the-halo",
        base: "hydrostatic.toml",
        from: "courant = 0.2",
        to: "courant = 0.5",
        field: "time.courant",
        reason: "must be in (0, 0.5)",
    },
];

impl BadCase {
    /// Writes the edited case into `dir`; returns its path and the 1-based line of the edit.
    fn write(&self, dir: &Path) -> (String, usize) {
        let path = repo_root().join("cases").join(self.base);
        let text = std::fs::read_to_string(&path).expect("read base case");
        assert_eq!(
            text.matches(self.from).count(),
            1,
            "{}: `{}` must occur once in {}",
            self.tag,
            self.from,
            path.display()
        );
        let at = text.find(self.from).unwrap();
        let line = 1 + text[..at].matches('\n').count();
        let edited = text.replacen(self.from, self.to, 1);
        (write_case(dir, "bad.toml", &edited), line)
    }
}

/// The lines of `stderr` that are our error messages.
fn error_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.starts_with("error")).collect()
}

/// Exactly one error line, `error: {prefix}...`, containing each of `needles`.
fn assert_one_message(finished: &Finished, prefix: &str, needles: &[&str]) {
    let lines = error_lines(&finished.stderr);
    assert_eq!(lines.len(), 1, "one message: {}", finished.describe());
    let message = lines[0];
    assert!(
        message.starts_with(&format!("error: {prefix}")),
        "message should start with `error: {prefix}`: {message}"
    );
    for needle in needles {
        assert!(message.contains(needle), "`{needle}` not in: {message}");
    }
}

fn assert_no_output(out: &Path) {
    assert!(
        !out.join("summary.json").exists(),
        "{} has a summary.json",
        out.display()
    );
    assert!(!out.exists(), "{} was created", out.display());
}

#[test]
fn each_bad_case_gives_one_message_and_exit_2_on_two_ranks() {
    for bad in &BAD_CASES {
        let dir = scratch_dir(&format!("bad-{}", bad.tag));
        let (case, line) = bad.write(&dir);
        let out = dir.join("out");
        let out_str = out.display().to_string();
        let finished = mpirun(2, &["run", &case, "--out", &out_str], LIMIT);
        assert!(!finished.timed_out, "{}: {}", bad.tag, finished.describe());
        assert_eq!(
            finished.code,
            Some(2),
            "{}: {}",
            bad.tag,
            finished.describe()
        );
        assert!(finished.survivors.is_empty(), "{}", finished.describe());
        let location = format!("{case}:{line}:");
        assert_one_message(&finished, &location, &[bad.field, bad.reason]);
        assert_no_output(&out);

        let checked = chlmps(&["check", &case], LIMIT);
        assert_eq!(checked.code, Some(2), "{}: {}", bad.tag, checked.describe());
        assert_one_message(&checked, &location, &[bad.field, bad.reason]);
        assert!(checked.stdout.is_empty(), "{}", checked.describe());
    }
}

#[test]
fn missing_case_file_gives_one_message_and_exit_2() {
    let dir = scratch_dir("bad-missing");
    let case = dir.join("no-such-case.toml").display().to_string();
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let finished = mpirun(2, &["run", &case, "--out", &out_str], LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    let reason = ["cannot read case file", "No such file or directory"];
    assert_one_message(&finished, &format!("{case}: "), &reason);
    assert_no_output(&out);

    let checked = chlmps(&["check", &case], LIMIT);
    assert_eq!(checked.code, Some(2), "{}", checked.describe());
    assert_one_message(&checked, &format!("{case}: "), &reason);
}

#[test]
fn a_restart_of_a_case_without_checkpoints_gives_one_message_and_exit_2() {
    let dir = scratch_dir("bad-restart-diffusion");
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let checkpoint = dir.join("checkpoint.bin").display().to_string();
    let case = "cases/diffusion-L10.toml";
    let args = ["run", case, "--out", &out_str, "--restart", &checkpoint];
    let finished = mpirun(2, &args, LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    let needles = ["--restart applies to flow cases only", "write checkpoints"];
    assert_one_message(&finished, &format!("{case}: "), &needles);
    assert_no_output(&out);
}

#[test]
fn max_steps_needs_a_flow_case_and_at_least_one_step() {
    let dir = scratch_dir("bad-max-steps");
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let case = "cases/diffusion-L10.toml";
    let finished = mpirun(
        2,
        &["run", case, "--out", &out_str, "--max-steps", "3"],
        LIMIT,
    );
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    let needles = [
        "--max-steps applies to flow cases only",
        "\"unit-square\" run ends",
    ];
    assert_one_message(&finished, &format!("{case}: "), &needles);
    assert_no_output(&out);
    // a run of no step is refused before anything starts (clap's usage error, exit 2)
    let jet = "cases/jet-coarse.toml";
    let finished = chlmps(&["run", jet, "--out", &out_str, "--max-steps", "0"], LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(
        finished
            .stderr
            .contains("expected a whole number of steps, at least 1, got \"0\""),
        "{}",
        finished.describe()
    );
    assert_no_output(&out);
}

#[test]
fn a_case_too_large_for_memory_is_refused_before_anything_is_built() {
    let dir = scratch_dir("bad-too-large");
    let out = dir.join("out");
    let out_str = out.display().to_string();
    // a d0 typed three zeros short: about 10^9 particles
    let text = std::fs::read_to_string(repo_root().join("cases/hydrostatic.toml")).unwrap();
    let typo = text.replacen("d0 = 0.005 ", "d0 = 0.000005 ", 1);
    assert_ne!(typo, text);
    let case = write_case(&dir, "typo.toml", &typo);
    let finished = mpirun(2, &["run", &case, "--out", &out_str], LIMIT);
    assert_eq!(finished.code, Some(2), "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    let needles = [
        "particles.d0 = 0.000005 m makes about",
        "is d0 what you meant?",
    ];
    assert_one_message(&finished, &format!("{case}: "), &needles);
    assert_no_output(&out);
}

/// `chlmps run cases/poisson.toml` on 2 ranks with extra PETSc options.
fn poisson_with(tag: &str, options: &[&str]) -> (Finished, std::path::PathBuf) {
    let dir = scratch_dir(tag);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let mut args = vec!["run", "cases/poisson.toml", "--out", &out_str, "--quiet"];
    args.extend_from_slice(options);
    (mpirun(2, &args, Duration::from_secs(30)), out)
}

#[test]
fn petsc_errors_end_every_rank_without_a_hang() {
    for (tag, option, value, complaint) in [
        ("petsc-bad-pc", "-ppe_pc_type", "nonexistent_pc", "PC type"),
        ("petsc-bad-ksp", "-ppe_ksp_type", "nonexistent", "KSP type"),
    ] {
        let (finished, out) = poisson_with(tag, &[option, value]);
        assert!(!finished.timed_out, "{tag} hung: {}", finished.describe());
        assert!(finished.survivors.is_empty(), "{}", finished.describe());
        // options the pressure solver's KSPSetFromOptions rejects are bad input
        assert_eq!(finished.code, Some(2), "{tag}: {}", finished.describe());
        assert!(
            finished
                .stderr
                .contains(&format!("Unable to find requested {complaint} {value}")),
            "{tag}: {}",
            finished.describe()
        );
        assert!(
            error_lines(&finished.stderr)
                .iter()
                .any(|l| l.contains("KSPSetFromOptions failed with error code 86")),
            "{tag}: {}",
            finished.describe()
        );
        assert!(!out.join("summary.json").exists(), "{tag}: summary.json");
    }
}

/// The tank at rest at d0 = 20 mm, written into scratch dir `name`: its case file, its output
/// directory and that directory as an argument.
fn coarse_tank(name: &str) -> (String, std::path::PathBuf, String) {
    let dir = scratch_dir(name);
    let case = std::fs::read_to_string(repo_root().join("cases/hydrostatic.toml"))
        .expect("read case")
        .replace("d0 = 0.005 ", "d0 = 0.02 ");
    let case = write_case(&dir, "tank.toml", &case);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    (case, out, out_str)
}

/// A PETSc error in a time step, raised on every rank (ILU has no parallel AIJ version):
/// the run stops with the step, PETSc's own message and a dump from every rank, exit 4,
/// without a summary. PETSc's default error handler ended rank 1 with `exit` instead, and
/// mpirun killed rank 0 before it said any of that (src/petsc/session.rs).
#[test]
fn a_petsc_error_in_a_step_names_the_step_and_dumps_every_rank() {
    let (case, out, out_str) = coarse_tank("petsc-step-error");
    let args = [
        "run",
        &case,
        "--out",
        &out_str,
        "--quiet",
        "-ppe_pc_type",
        "ilu",
    ];
    let finished = mpirun(2, &args, LIMIT);
    assert!(!finished.timed_out, "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(4), "{}", finished.describe());
    assert_one_message(
        &finished,
        "step 1, t = ",
        &[
            "KSPSetUp failed",
            "Could not locate a solver type for factorization type ILU",
            "particles dumped to",
        ],
    );
    for rank in 0..2 {
        let dump = out.join(format!("dump-step-1-rank-{rank}.csv"));
        assert!(dump.exists(), "{} missing", dump.display());
    }
    assert!(!out.join("summary.json").exists(), "summary.json");
}

#[test]
fn a_diverged_solve_exits_4_and_says_why() {
    let (finished, out) = poisson_with(
        "petsc-diverged",
        &["-ppe_ksp_max_it", "1", "-ppe_ksp_rtol", "1e-14"],
    );
    assert!(!finished.timed_out, "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(4), "{}", finished.describe());
    // every rank sees the same converged reason: one message, from rank 0
    assert_one_message(
        &finished,
        "KSP solve (ppe_) diverged: ",
        &["DIVERGED_ITS", "after 1 iterations"],
    );
    assert!(!out.join("summary.json").exists(), "summary.json");
}

#[test]
fn a_failure_on_one_rank_alone_aborts_the_job_instead_of_hanging() {
    let (case, out, out_str) = coarse_tank("stranded-failure");
    let args = [
        "run",
        &case,
        "--out",
        &out_str,
        "--quiet",
        "--peer-timeout",
        "2",
    ];
    // rank 1 fails step 3 before it starts; rank 0 goes into the step's particle exchange
    // and waits there for rank 1, which never comes
    let finished = mpirun_with_env(2, &[("CHLMPS_FAIL_AT", "1:3")], &args, LIMIT);
    assert!(!finished.timed_out, "hung: {}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(4), "{}", finished.describe());
    let message = finished
        .stderr
        .lines()
        .find(|line| line.starts_with("error (rank 1): "))
        .unwrap_or_else(|| panic!("no message from rank 1: {}", finished.describe()));
    for needle in [
        "step 3, t = ",
        "a failure injected on rank 1 (CHLMPS_FAIL_AT)",
        "dump-step-3-rank-1.csv",
        "did not reach the end of this step within 2 s (--peer-timeout)",
        "aborting the MPI job",
    ] {
        assert!(message.contains(needle), "`{needle}` not in: {message}");
    }
    assert!(out.join("dump-step-3-rank-1.csv").exists(), "rank 1's dump");
    assert!(
        !out.join("dump-step-3-rank-0.csv").exists(),
        "rank 0 never got there"
    );
    assert!(!out.join("summary.json").exists(), "summary.json");
}

/// A panic (a bug) on one rank alone ends the job: rank 1 panics before step 3 while rank 0
/// goes into the step's exchanges; rank 1's panic hook aborts the MPI job (exit 101) instead
/// of leaving rank 0 waiting (unwinding alone ends in an `MPI_Finalize` that waits too).
#[test]
fn a_panic_on_one_rank_alone_aborts_the_job_instead_of_hanging() {
    let (case, out, out_str) = coarse_tank("stranded-panic");
    let args = ["run", &case, "--out", &out_str, "--quiet"];
    let finished = mpirun_with_env(2, &[("CHLMPS_FAIL_AT", "1:3:panic")], &args, LIMIT);
    assert!(!finished.timed_out, "hung: {}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(101), "{}", finished.describe());
    assert!(
        finished
            .stderr
            .contains("a failure injected on rank 1 (CHLMPS_FAIL_AT)"),
        "{}",
        finished.describe()
    );
    assert!(!out.join("summary.json").exists(), "summary.json");
}
