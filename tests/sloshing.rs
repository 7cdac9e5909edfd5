//! A swaying tank against linear sloshing theory: `cases/sloshing.toml` (a tank 0.6 m long,
//! 0.3 m deep, swayed by X = A sin(2 pi t / T), A = 10 mm, T = 1.3 s) at d0 = 10 mm for one
//! period of the sway, on 2 ranks. Its kernel wave gauges on both walls (`surface-height`,
//! `sampling = "kernel-average"`) are held against the linear potential-flow solution from
//! rest (src/scenarios/sloshing.rs, which probes.csv carries beside them): within 0.25 d0 in
//! RMSE, and correlated with it by more than 0.97, while the waves reach 1.9 d0. (Measured
//! with the case's collisions at 0.9 d0, 2026-12-21: RMSE 1.41 and 1.09 mm, correlation 0.992
//! and 0.995, left and right; top-particle gauges at the same places, in docs/sloshing.md's sloshing
//! table's run, 5.6 and 3.0 mm, 0.84 and 0.96; at 0.8 d0, when written, 0.83 and 1.47 mm. A
//! body force of the wrong sign would give a negative correlation, one twice too large an
//! RMSE of about 1 d0.)
//! And a tank that does not sway keeps its gauges at the still level.

mod common;

use common::{mpirun, read_summary, scratch_dir, write_case};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(900);

/// The columns of probes.csv by name.
fn probe_columns(dir: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("probes.csv")).expect("probes.csv");
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .expect("a header")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for line in lines {
        for (column, cell) in columns.iter_mut().zip(line.split(',')) {
            column.push(cell.parse().expect("a number"));
        }
    }
    names.into_iter().zip(columns).collect()
}

fn run_sloshing(name: &str, edits: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = scratch_dir(name);
    let case = write_case(
        &dir,
        "case.toml",
        &common::edited_case("sloshing.toml", edits),
    );
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let finished = mpirun(2, &["run", &case, "--out", &out_str, "--quiet"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    assert_eq!(read_summary(&out)["status"], "complete");
    out
}

#[test]
fn the_wave_gauges_of_a_swaying_tank_follow_linear_theory() {
    let out = run_sloshing("sloshing", &[("end = 4.0", "end = 1.3")]);
    let columns = probe_columns(&out);
    let d0 = 0.01;
    for side in ["left", "right"] {
        let run = &columns[&format!("{side}.surface-height")];
        let exact = &columns[&format!("{side}.analytic")];
        let n = run.len() as f64;
        let rmse = (run
            .iter()
            .zip(exact)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let (wave, model): (Vec<f64>, Vec<f64>) = exact
            .iter()
            .zip(run)
            .map(|(e, r)| (e - 0.3, r - 0.3))
            .unzip();
        let largest = wave.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let correlation = dot(&wave, &model) / (dot(&wave, &wave) * dot(&model, &model)).sqrt();
        assert!(largest > 1.5 * d0, "{side}: the waves reach {largest} m");
        assert!(
            rmse < 0.25 * d0 && correlation > 0.97,
            "{side}: RMSE {rmse} m, correlation {correlation}, waves up to {largest} m"
        );
    }
    // a probe's analytic column exists only where there is one: none for pressure here
    assert!(!columns.contains_key("A.analytic"));
}

#[test]
fn a_tank_at_rest_keeps_its_gauges_at_the_still_level() {
    let out = run_sloshing(
        "sloshing-at-rest",
        &[
            (
                "excitation = { kind = \"sway\", amplitude = 0.01, period = 1.3 }\n",
                "",
            ),
            ("end = 4.0", "end = 0.2"),
        ],
    );
    let columns = probe_columns(&out);
    for side in ["left", "right"] {
        let run = &columns[&format!("{side}.surface-height")];
        assert!(
            columns[&format!("{side}.analytic")]
                .iter()
                .all(|&h| h == 0.3),
            "the still level"
        );
        let drift = run.iter().fold(0.0f64, |m, v| m.max((v - 0.3).abs()));
        assert!(drift < 0.1 * 0.01, "{side}: the gauge moved {drift} m");
    }
}
