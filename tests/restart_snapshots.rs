//! A restart into another output directory: its `snapshots.pvd` lists the whole run, and
//! every entry, the earlier run's snapshots included, names a file that exists relative to
//! the new PVD (ParaView resolves them so). Until 2026-12-20 the earlier entries kept their
//! paths relative to the first directory and pointed at nothing. And a restart that would run
//! no step (`time.end` not past the checkpoint, `--max-steps` not past its step) is bad input,
//! not a finished run. A run also writes a snapshot at its end when the schedule does not
//! land there, and that one leaves the schedule alone: the restart writes at the times a
//! straight run to the later end does.

mod common;

use common::{mpirun, read_summary, scratch_dir, write_case};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);

/// The tank at rest at d0 = 10 mm, dt 1e-3 s, for `steps` steps: a snapshot every 5 ms (every
/// 5 steps), a checkpoint every 10 steps.
fn case_text(steps: usize) -> String {
    let end = format!("end = {} ", steps as f64 * 1e-3);
    common::edited_case(
        "hydrostatic.toml",
        &[
            ("d0 = 0.005", "d0 = 0.01"),
            ("dt_max = 1e-4", "dt_max = 1e-3"),
            ("end = 0.5 ", &end),
            ("interval = 0.01", "interval = 0.005"),
            ("[output]", "[output]\ncheckpoint_steps = 10"),
        ],
    )
}

/// The values of `attribute` in a PVD's entries, in order.
fn pvd_attribute(pvd: &Path, attribute: &str) -> Vec<String> {
    let text = std::fs::read_to_string(pvd).expect("read the PVD");
    text.split(&format!(" {attribute}=\""))
        .skip(1)
        .map(|rest| rest.split('"').next().expect("closing quote").to_string())
        .collect()
}

/// The `file` attributes of a PVD, in order.
fn pvd_files(pvd: &Path) -> Vec<String> {
    pvd_attribute(pvd, "file")
}

/// The `timestep` attributes of a PVD, in order.
fn pvd_times(pvd: &Path) -> Vec<f64> {
    pvd_attribute(pvd, "timestep")
        .iter()
        .map(|value| value.parse().expect("a timestep"))
        .collect()
}

/// `times` rounded to the step (1e-3 s) they were written after.
fn steps_of(times: &[f64]) -> Vec<i64> {
    times.iter().map(|t| (t / 1e-3).round() as i64).collect()
}

#[test]
fn a_restart_into_another_directory_lists_every_snapshot_where_it_is() {
    let dir = scratch_dir("restart-snapshots");
    let first_case = write_case(&dir, "first.toml", &case_text(10));
    let longer_case = write_case(&dir, "longer.toml", &case_text(20));
    let (first, second) = (dir.join("first"), dir.join("elsewhere").join("second"));
    let first_out = first.display().to_string();
    let run = mpirun(
        2,
        &["run", &first_case, "--out", &first_out, "--quiet"],
        LIMIT,
    );
    assert_eq!(run.code, Some(0), "{}", run.describe());
    let checkpoint = first.join("checkpoint.bin").display().to_string();
    let second_out = second.display().to_string();
    let args = [
        "run",
        &longer_case,
        "--out",
        &second_out,
        "--restart",
        &checkpoint,
        "--quiet",
    ];
    let restarted = mpirun(2, &args, LIMIT);
    assert_eq!(restarted.code, Some(0), "{}", restarted.describe());

    let before = pvd_files(&first.join("snapshots.pvd"));
    let after = pvd_files(&second.join("snapshots.pvd"));
    assert!(!before.is_empty(), "the first run wrote no snapshot");
    assert!(
        after.len() > before.len(),
        "the restart's PVD should add snapshots to the first run's {}: {after:?}",
        before.len()
    );
    for file in &after {
        assert!(
            second.join(file).exists(),
            "{file} (in {}) names no file",
            second.join("snapshots.pvd").display()
        );
    }
    // The earlier entries lead to the first run's own files, not to copies.
    for (old, rebased) in before.iter().zip(&after) {
        assert_eq!(
            first.join(old).canonicalize().unwrap(),
            second.join(rebased).canonicalize().unwrap()
        );
    }

    // The schedule (after step 1, then 5 ms after the last) and the end: steps 1, 6 and 10.
    let first_steps = steps_of(&pvd_times(&first.join("snapshots.pvd")));
    assert_eq!(first_steps, [1, 6, 10], "the first run's snapshots");
    // A straight run to step 20 (1, 6, 11, 16, and its end, 20): the restart writes the same,
    // and keeps the first run's end (10) among them.
    let straight = dir.join("straight");
    let straight_out = straight.display().to_string();
    let run = mpirun(
        2,
        &["run", &longer_case, "--out", &straight_out, "--quiet"],
        LIMIT,
    );
    assert_eq!(run.code, Some(0), "{}", run.describe());
    let straight_steps = steps_of(&pvd_times(&straight.join("snapshots.pvd")));
    assert_eq!(
        straight_steps,
        [1, 6, 11, 16, 20],
        "the straight run's snapshots"
    );
    let restarted_steps = steps_of(&pvd_times(&second.join("snapshots.pvd")));
    assert_eq!(
        restarted_steps,
        [1, 6, 10, 11, 16, 20],
        "the restart's snapshots"
    );
}

/// A restart into another directory that stops (`--max-steps`) before a snapshot of its own
/// still leaves the whole series there: the first run's snapshots, in a PVD of its own.
#[test]
fn a_restart_that_writes_no_snapshot_still_lists_the_earlier_ones() {
    let dir = scratch_dir("restart-snapshots-none");
    // snapshots after step 1, then 7.5 ms after the last: steps 1, 9, the end (10), next 17
    let sparse = |steps| case_text(steps).replace("interval = 0.005", "interval = 0.0075");
    let first_case = write_case(&dir, "first.toml", &sparse(10));
    let longer_case = write_case(&dir, "longer.toml", &sparse(20));
    let (first, short) = (dir.join("first"), dir.join("elsewhere").join("short"));
    let first_out = first.display().to_string();
    let run = mpirun(
        2,
        &["run", &first_case, "--out", &first_out, "--quiet"],
        LIMIT,
    );
    assert_eq!(run.code, Some(0), "{}", run.describe());
    assert_eq!(
        steps_of(&pvd_times(&first.join("snapshots.pvd"))),
        [1, 9, 10]
    );
    let checkpoint = first.join("checkpoint.bin").display().to_string();
    let short_out = short.display().to_string();
    let args = [
        "run",
        &longer_case,
        "--out",
        &short_out,
        "--restart",
        &checkpoint,
        "--max-steps",
        "13",
        "--quiet",
    ];
    let finished = mpirun(2, &args, LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert_eq!(read_summary(&short)["steps"], 13);
    let listed = pvd_files(&short.join("snapshots.pvd"));
    assert_eq!(
        steps_of(&pvd_times(&short.join("snapshots.pvd"))),
        [1, 9, 10]
    );
    for (old, rebased) in pvd_files(&first.join("snapshots.pvd")).iter().zip(&listed) {
        assert_eq!(
            first.join(old).canonicalize().unwrap(),
            short.join(rebased).canonicalize().unwrap()
        );
    }
}

#[test]
fn a_restart_that_would_run_no_step_is_bad_input() {
    let dir = scratch_dir("restart-no-step");
    let case = write_case(&dir, "case.toml", &case_text(10));
    let longer = write_case(&dir, "longer.toml", &case_text(20));
    let first = dir.join("first");
    let first_out = first.display().to_string();
    let run = mpirun(2, &["run", &case, "--out", &first_out, "--quiet"], LIMIT);
    assert_eq!(run.code, Some(0), "{}", run.describe());
    let checkpoint = first.join("checkpoint.bin").display().to_string();
    let again = dir.join("again").display().to_string();
    let restart = |case: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            case,
            "--out",
            &again,
            "--restart",
            &checkpoint,
            "--quiet",
        ];
        args.extend_from_slice(extra);
        mpirun(2, &args, LIMIT)
    };
    for (finished, needle) in [
        (restart(&case, &[]), "raise time.end to run further"),
        (
            restart(&longer, &["--max-steps", "10"]),
            "--max-steps 10 counts the steps from t = 0",
        ),
    ] {
        assert_eq!(finished.code, Some(2), "{}", finished.describe());
        assert!(finished.stderr.contains(needle), "{}", finished.describe());
        assert_eq!(
            finished.stderr.matches(needle).count(),
            1,
            "one message: {}",
            finished.describe()
        );
    }
    assert!(!dir.join("again").join("summary.json").exists());
    // one step more runs
    let one_more = restart(&longer, &["--max-steps", "11"]);
    assert_eq!(one_more.code, Some(0), "{}", one_more.describe());
}
