//! What `chlmps run` leaves in its output directory and prints at the end: a fresh run clears
//! an earlier run's result files (only those), a restart into its checkpoint's directory keeps
//! what it continues, `summary.json` is written last (after `probes.png`), the console summary
//! of a jet says when its window is not a steady one and over which window the probe means
//! are; and `chlmps check` names the particle a `nearest-wall` probe samples.

mod common;

use common::{chlmps, mpirun, read_summary, repo_root, scratch_dir, write_case, Finished};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(60);
const DT: f64 = 0.0009765625;

fn ok(finished: &Finished) {
    assert!(!finished.timed_out, "{}", finished.describe());
    assert!(finished.survivors.is_empty(), "{}", finished.describe());
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
}

/// The tank at rest at d0 = 20 mm, dt = 2^-10 s, to `steps` steps, a snapshot every step and
/// a checkpoint every 2 steps.
fn coarse_tank(steps: usize) -> String {
    let text = std::fs::read_to_string(repo_root().join("cases/hydrostatic.toml")).expect("read");
    let mut text = text;
    for (from, to) in [
        ("d0 = 0.005 ", "d0 = 0.02 ".to_string()),
        ("dt_max = 1e-4 ", format!("dt_max = {DT} ")),
        ("end = 0.5 ", format!("end = {} ", steps as f64 * DT)),
        (
            "interval = 0.01",
            format!("interval = {DT}\ncheckpoint_steps = 2"),
        ),
    ] {
        assert_eq!(
            text.matches(from).count(),
            1,
            "`{from}` once in hydrostatic.toml"
        );
        text = text.replace(from, &to);
    }
    text
}

fn run_tank(case: &str, out: &Path, restart: Option<&Path>) -> Finished {
    let out = out.display().to_string();
    let restart = restart.map(|p| p.display().to_string());
    let mut args = vec!["run", case, "--out", &out];
    if let Some(restart) = &restart {
        args.extend(["--restart", restart]);
    }
    mpirun(2, &args, LIMIT)
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The data rows of a probes.csv.
fn probe_rows(out: &Path) -> usize {
    read(&out.join("probes.csv")).lines().skip(1).count()
}

#[test]
fn a_fresh_run_removes_an_earlier_runs_results_and_nothing_else() {
    let dir = scratch_dir("outdir-fresh");
    let case = write_case(&dir, "tank.toml", &coarse_tank(2));
    let out = dir.join("out");
    let stale = [
        "summary.json",
        "probes.csv",
        "probes.png",
        "plot.png",
        "front.csv",
        "drop.csv",
        "solution.csv",
        "final-state.csv",
        "checkpoint.bin.tmp",
        "snapshots.pvd",
        "dump-step-7-rank-1.csv",
        "snapshots/step-0000099.pvtu",
        "snapshots/step-0000099-rank-0.vtu",
        "snapshots/step-0000099-rank-1.vtu",
    ];
    for name in stale {
        write(&out.join(name), "stale\n");
    }
    let kept = ["notes.txt", "probes.csv.bak", "snapshots/my-view.pvsm"];
    for name in kept {
        write(&out.join(name), "mine\n");
    }
    let finished = run_tank(&case, &out, None);
    ok(&finished);
    assert!(
        finished.stdout.contains("removed an earlier run's results"),
        "{}",
        finished.describe()
    );
    for name in kept {
        assert_eq!(
            read(&out.join(name)),
            "mine\n",
            "{name} is not ours to remove"
        );
    }
    for name in stale {
        let path = out.join(name);
        // the ones this run writes again hold this run's results
        if path.exists() {
            let bytes = std::fs::read(&path).unwrap();
            assert_ne!(bytes, b"stale\n", "{name} is an earlier run's");
        }
    }
    for gone in [
        "plot.png",
        "front.csv",
        "drop.csv",
        "solution.csv",
        "final-state.csv",
        "dump-step-7-rank-1.csv",
        "snapshots/step-0000099.pvtu",
        "snapshots/step-0000099-rank-1.vtu",
    ] {
        assert!(!out.join(gone).exists(), "{gone} left from the earlier run");
    }
    assert_eq!(probe_rows(&out), 2);
    assert!(out.join("snapshots/step-0000002.pvtu").exists());
    assert!(!read(&out.join("snapshots.pvd")).contains("step-0000099"));
}

/// A rerun that forgot `--restart` keeps the checkpoint it finds (it may hold hours of
/// computation) and says so; a run that checkpoints replaces it with its own.
#[test]
fn no_run_removes_an_earlier_checkpoint_before_writing_its_own() {
    let dir = scratch_dir("outdir-checkpoint");
    let out = dir.join("out");
    let earlier = out.join("checkpoint.bin");
    write(&earlier, "an earlier run's\n");
    let without_checkpoints = coarse_tank(2).replace("checkpoint_steps = 2", "");
    let case = write_case(&dir, "tank.toml", &without_checkpoints);
    let finished = run_tank(&case, &out, None);
    ok(&finished);
    assert_eq!(read(&earlier), "an earlier run's\n");
    assert!(
        finished.stdout.contains("kept, from an earlier run"),
        "{}",
        finished.describe()
    );
    let checkpointing = write_case(&dir, "checkpointing.toml", &coarse_tank(2));
    ok(&run_tank(&checkpointing, &out, None));
    assert_ne!(std::fs::read(&earlier).unwrap(), b"an earlier run's\n");
}

#[test]
fn a_restart_into_its_own_directory_keeps_what_it_continues() {
    let dir = scratch_dir("outdir-restart");
    let half = write_case(&dir, "half.toml", &coarse_tank(2));
    let full = write_case(&dir, "full.toml", &coarse_tank(4));
    let out = dir.join("out");
    ok(&run_tank(&half, &out, None));
    let checkpoint = out.join("checkpoint.bin");
    assert!(checkpoint.exists() && out.join("snapshots/step-0000001-rank-0.vtu").exists());
    // leftovers of a failed attempt, which a restart does not continue
    write(&out.join("dump-step-3-rank-0.csv"), "stale\n");
    write(&out.join("plot.png"), "stale\n");
    // a snapshot an earlier attempt wrote after the checkpoint's step, past this run's end
    write(&out.join("snapshots/step-0000009-rank-0.vtu"), "stale\n");
    ok(&run_tank(&full, &out, Some(&checkpoint)));
    assert!(
        !out.join("snapshots/step-0000009-rank-0.vtu").exists(),
        "a snapshot after the checkpoint's step is not this run's"
    );
    let summary = read_summary(&out);
    assert_eq!(summary["results"]["restart_step"], 2);
    assert_eq!(summary["steps"], 4);
    // the probe history and the earlier snapshots are the whole run's
    assert_eq!(probe_rows(&out), 4);
    let pvd = read(&out.join("snapshots.pvd"));
    for step in 1..=4 {
        let piece = format!("snapshots/step-{step:07}.pvtu");
        assert!(pvd.contains(&piece), "{piece} not in the PVD: {pvd}");
        assert!(out.join(&piece).exists(), "{piece} missing");
    }
    assert!(!out.join("dump-step-3-rank-0.csv").exists());
    assert!(!out.join("plot.png").exists());
}

#[test]
fn summary_json_is_written_after_the_probe_plot() {
    let dir = scratch_dir("outdir-order");
    let case = write_case(&dir, "tank.toml", &coarse_tank(2));
    let out = dir.join("out");
    let finished = run_tank(&case, &out, None);
    ok(&finished);
    let modified = |name: &str| {
        std::fs::metadata(out.join(name))
            .and_then(|m| m.modified())
            .unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    assert!(
        modified("summary.json") >= modified("probes.png"),
        "summary.json is older than probes.png"
    );
    let plot_at = finished.stdout.find("plot: ").expect("plot line");
    let results_at = finished.stdout.find("results: ").expect("results line");
    assert!(plot_at < results_at, "{}", finished.describe());
    assert!(
        !out.join(".probes-plot").exists(),
        "the plot's staging directory is left"
    );
}

#[test]
fn a_jet_stopped_before_it_reaches_the_plate_has_no_steady_value_on_the_console() {
    let out = scratch_dir("outdir-early-jet").join("out");
    let out_str = out.display().to_string();
    let args = [
        "run",
        "cases/jet-coarse.toml",
        "--out",
        &out_str,
        "--max-steps",
        "3",
    ];
    let finished = mpirun(2, &args, LIMIT);
    ok(&finished);
    let summary = read_summary(&out);
    let steady = &summary["results"]["probes"][0]["steady"];
    assert_eq!(steady["window_after_arrival"], false, "{summary}");
    let line = finished
        .stdout
        .lines()
        .find(|l| l.starts_with("  probe C: ") && l.contains(" Pa over the "))
        .unwrap_or_else(|| panic!("no steady line: {}", finished.describe()));
    assert!(
        line.contains("NOT steady") && line.contains("window_after_arrival: false"),
        "{line}"
    );
    assert!(!line.contains(": steady "), "{line}");
    // 3 steps of 0.2 ms: the probe means are over the whole run, not a last 0.1 s
    let means = finished
        .stdout
        .lines()
        .find(|l| l.starts_with("  probe C: ") && l.contains(" over the whole run"))
        .unwrap_or_else(|| panic!("no probe line: {}", finished.describe()));
    assert!(
        means.contains("over the whole run (t <= 0.0006 s"),
        "{means}"
    );
    assert!(!means.contains("last 0.1 s"), "{means}");
}

#[test]
fn check_names_the_wall_particle_that_a_nearest_wall_probe_samples() {
    let checked = chlmps(&["check", "cases/jet-coarse.toml"], LIMIT);
    assert_eq!(checked.code, Some(0), "{}", checked.describe());
    // the case file: C samples the wall particle at (-d0/2, -d0/2), d0 = 10 mm
    assert!(
        checked
            .stdout
            .contains("probe C: pressure at (0, 0), sampling nearest-wall; samples wall particle ")
            && checked.stdout.contains(" at (-0.005, -0.005)"),
        "{}",
        checked.describe()
    );
    assert!(
        !checked.stdout.contains("no fluid at t = 0"),
        "{}",
        checked.describe()
    );
    let checked = chlmps(&["check", "cases/hydrostatic.toml"], LIMIT);
    assert_eq!(checked.code, Some(0), "{}", checked.describe());
    let line = |name: &str| {
        checked
            .stdout
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("probe {name}: ")))
            .unwrap_or_else(|| panic!("no probe {name}: {}", checked.describe()))
            .to_string()
    };
    // A, on the bottom, samples the first wall row d0/2 below it; B keeps the nearest fluid
    assert!(
        line("A").ends_with("samples wall particle 2714 at (0.2975, -0.0025)"),
        "{}",
        line("A")
    );
    assert!(
        line("B").contains("nearest fluid particle") && !line("B").contains("farther than re"),
        "{}",
        line("B")
    );
    // a probe in the air, 0.1 m above the water's top row, is told how far its particle is
    let air =
        "[[probes]]\nname = \"air\"\nposition = [0.2975, 0.1975]\nquantity = \"pnd-ratio\"\n\n\
               [output]";
    let dir = scratch_dir("check-probe-in-air");
    let case = write_case(
        &dir,
        "air.toml",
        &common::edited_case("hydrostatic.toml", &[("[output]", air)]),
    );
    let checked = chlmps(&["check", &case], LIMIT);
    assert_eq!(checked.code, Some(0), "{}", checked.describe());
    let air_line = checked
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("probe air: "))
        .unwrap_or_else(|| panic!("no probe air: {}", checked.describe()));
    // the top row's centres at 0.0975: 0.1 m = 20 d0 below, straight down
    assert!(
        air_line.contains("at (0.2975, 0.0975) (20 d0 from the probe, farther than re = 2.4 d0"),
        "{air_line}"
    );
}
