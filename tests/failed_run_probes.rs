//! A run stopped by a failure keeps its probe history to the failure in `probes.csv` (one row
//! per step it completed), and a dam break its front to the failure in `front.csv`; it says
//! so in its message, and writes no `summary.json`.

mod common;

use common::{mpirun_with_env, scratch_dir, write_case, Finished};
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);

/// Runs the case `text` on one rank (the failure is then seen by every rank at the step's
/// end) with a failure injected in `step`; it must exit 4. Returns the run and its output
/// directory.
fn run_failing_in_step(tag: &str, text: &str, step: usize) -> (Finished, PathBuf) {
    let dir = scratch_dir(tag);
    let case = write_case(&dir, "case.toml", text);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let args = ["run", &case, "--out", &out_str, "--quiet"];
    let fail_at = format!("0:{step}");
    let finished = mpirun_with_env(1, &[("CHLMPS_FAIL_AT", &fail_at)], &args, LIMIT);
    assert_eq!(finished.code, Some(4), "{}", finished.describe());
    (finished, out)
}

#[test]
fn a_failed_run_keeps_its_probes_up_to_the_failure() {
    let text = std::fs::read_to_string(common::repo_root().join("cases/hydrostatic.toml"))
        .expect("read case");
    let text = text
        .replacen("d0 = 0.005", "d0 = 0.01", 1)
        .replacen("dt_max = 1e-4", "dt_max = 1e-3", 1)
        .replacen("snapshots = true", "snapshots = false", 1);
    assert!(text.contains("d0 = 0.01") && text.contains("dt_max = 1e-3"));
    let (finished, out) = run_failing_in_step("failed-run-probes", &text, 6);
    let probes = out.join("probes.csv");
    assert!(
        finished.stderr.contains(&format!(
            "the probes up to the failure in {}",
            probes.display()
        )),
        "{}",
        finished.describe()
    );
    let text = std::fs::read_to_string(&probes).expect("probes.csv of the failed run");
    let header = text.lines().next().expect("a header");
    assert!(
        header.starts_with("time,") && header.contains('A'),
        "{header}"
    );
    let times = times_of(&probes);
    assert_eq!(times.len(), 5, "steps 1-5 completed: {times:?}");
    assert!(
        (times[4] - 5e-3).abs() < 1e-12,
        "the last row is step 5's: {times:?}"
    );
    assert!(!out.join("summary.json").exists(), "summary.json");
}

/// The times (first column) of a CSV file with a header.
fn times_of(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|line| line.split(',').next().unwrap().parse().expect("a time"))
        .collect()
}

#[test]
fn a_failed_dam_break_keeps_its_front_up_to_the_failure() {
    let text = common::edited_case(
        "dambreak.toml",
        &[("dt_max = 1e-3", "dt_max = 0.0009765625")],
    );
    let (finished, out) = run_failing_in_step("failed-run-front", &text, 9);
    let front = out.join("front.csv");
    let said = format!("the front up to the failure in {}", front.display());
    assert!(finished.stderr.contains(&said), "{}", finished.describe());
    // front.csv is sampled with the probes (every 2 ms: steps 1, 4 and 7 of 2^-10 s), up to
    // step 8, the last one completed
    let (front_times, probe_times) = (times_of(&front), times_of(&out.join("probes.csv")));
    assert_eq!(
        front_times, probe_times,
        "front.csv and probes.csv sample together"
    );
    let steps: Vec<i64> = front_times
        .iter()
        .map(|t| (t / 0.0009765625).round() as i64)
        .collect();
    assert_eq!(steps, [1, 4, 7], "{front_times:?}");
    assert!(!out.join("summary.json").exists(), "summary.json");
}
