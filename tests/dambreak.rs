//! The dam break (cases/dambreak.toml: a = 0.146 m, column a x 2a, tank 4a, d0 = a/20,
//! 800 fluid particles), run to t = 0.23 s (T = t sqrt(2g/a) = 2.67), on 1 and 2 ranks.
//!
//! - The surge front Z = x/a against Martin & Moyce (1952, Phil. Trans. R. Soc. Lond. A 244,
//!   312-324, Fig. 3, n^2 = 2, a = 2.25 in; digitised by PySPH, pysph/examples/db_exp_data.py)
//!   at T = 0.832, 1.219, 1.997, 2.547 (Z = 1.217, 1.474, 2.292, 2.995). Tolerance: the
//!   front may run ahead by up to 20 % early (T < 1.5) and 12 % later, and may not lag by
//!   more than 5 %. Why ahead: MPS (and SPH) fronts are known to lead the experiment early
//!   on (Koshizuka & Oka 1996, Fig. 6; the experiment's gate took time to lift); measured
//!   here +14, +17, +11, +8 %.
//! - 1 vs 2 ranks: Z and H = h/(2a) agree within 0.01 at every sample (the decompositions
//!   differ only in summation order until the splash after T ~ 3).
//! - `--max-steps` stops the run early and the summary says so.

mod common;

use common::{mpirun, read_summary, scratch_dir, write_case};
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(600);

fn case_text() -> String {
    let text = std::fs::read_to_string(common::repo_root().join("cases/dambreak.toml"))
        .expect("read case");
    assert!(text.contains("end = 0.3 "));
    text.replace("end = 0.3 ", "end = 0.23 ")
}

fn run(ranks: usize, tag: &str, extra: &[&str]) -> std::path::PathBuf {
    let dir = scratch_dir(tag);
    let case = write_case(&dir, "dambreak.toml", &case_text());
    let out = dir.join("out");
    let out_arg = out.display().to_string();
    let mut args = vec!["run", &case, "--out", &out_arg, "--quiet"];
    args.extend_from_slice(extra);
    let finished = mpirun(ranks, &args, LIMIT);
    assert_eq!(finished.code, Some(0), "{tag}: {}", finished.describe());
    out
}

/// `front.csv` as rows of (T, Z, H).
fn front_series(dir: &Path) -> Vec<(f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("front.csv")).expect("front.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,T,front,Z,column_height,H,tau"));
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            (v[1], v[3], v[5])
        })
        .collect()
}

#[test]
fn front_follows_martin_and_moyce_on_one_and_two_ranks() {
    let one = run(1, "dambreak-1", &[]);
    let two = run(2, "dambreak-2", &[]);
    for dir in [&one, &two] {
        let summary = read_summary(dir);
        assert_eq!(summary["status"], "complete");
        let dam = &summary["results"]["dam_break"];
        let points = dam["martin_moyce"].as_array().expect("martin_moyce");
        assert_eq!(points.len(), 4, "{dam}");
        for point in points {
            let t = point["t_nondim"].as_f64().unwrap();
            let error = point["relative_error"].as_f64().unwrap();
            let ahead = if t < 1.5 { 0.20 } else { 0.12 };
            assert!(
                (-0.05..=ahead).contains(&error),
                "T = {t}: Z = {} vs {} ({:+.1} %)",
                point["z_run"],
                point["z_experiment"],
                100.0 * error
            );
        }
        let series = front_series(dir);
        // The column falls and the front advances: H(end) < 0.8, Z(end) > 3.
        let (_, z_end, h_end) = *series.last().unwrap();
        assert!(z_end > 3.0 && h_end < 0.8, "Z = {z_end}, H = {h_end}");
        assert!(
            series.windows(2).all(|w| w[1].1 >= w[0].1 - 0.02),
            "front retreats"
        );
    }
    let (a, b) = (front_series(&one), front_series(&two));
    // dt follows the largest speed, so the two runs' sample times drift apart by rounding:
    // compare 2 ranks interpolated to the 1-rank sample times.
    assert!(
        a.len() > 90 && b.len() > 90,
        "{} and {} samples",
        a.len(),
        b.len()
    );
    let mut compared = 0;
    for x in &a {
        let Some(k) = b.iter().position(|y| y.0 >= x.0).filter(|&k| k > 0) else {
            continue;
        };
        let w = (x.0 - b[k - 1].0) / (b[k].0 - b[k - 1].0);
        let z = (1.0 - w) * b[k - 1].1 + w * b[k].1;
        let h = (1.0 - w) * b[k - 1].2 + w * b[k].2;
        assert!(
            (x.1 - z).abs() < 0.01 && (x.2 - h).abs() < 0.01,
            "T = {}: 1 rank Z {} H {}, 2 ranks Z {z} H {h}",
            x.0,
            x.1,
            x.2
        );
        compared += 1;
    }
    assert!(compared > 90, "{compared} samples compared");
}

#[test]
fn a_step_limit_stops_the_run_and_says_so() {
    let out = run(
        1,
        "dambreak-steps",
        &["--max-steps", "12", "--timed-steps", "5"],
    );
    let summary = read_summary(&out);
    assert_eq!(summary["status"], "stopped-at-step-limit");
    assert_eq!(summary["steps"], 12);
    let timing = &summary["results"]["step_timing"];
    assert_eq!(timing["timed_steps"], 5);
    assert_eq!(timing["warm_up_steps"], 7);
    assert_eq!(timing["step_wall_times"].as_array().unwrap().len(), 5);
    let memory = &summary["results"]["peak_memory"];
    assert!(memory["max_rank_bytes"].as_f64().unwrap() > 1e6, "{memory}");
}
