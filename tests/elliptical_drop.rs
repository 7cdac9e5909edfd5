//! The elliptical drop (cases/elliptical-drop-coarse.toml: Monaghan 1994, R = 1 m,
//! A0 = 1 1/s, R/d0 = 20, 1257 particles) against its exact solution
//! (src/scenarios/elliptical_drop.rs), run to A0 t = 0.15 on 2 ranks, HL and CHL, and on
//! 1 rank (CHL).
//!
//! Up to A0 t = 0.15 the drop's y-spacing stays above the collision distance (b > 0.86 R),
//! the shifting barely moves the particles, and the projection holds the shape and the
//! pressure. The exact semi-axis the run is measured against is itself checked: a/R at
//! A0 t = 0.15 from the run's RK4 must equal the one this test finds by inverting the
//! quadrature t(a) = int_R^a da' / (A(a') a') (energy integral, Simpson's rule).
//!
//! The other bounds are **regression bounds**, not derived: each was set above what this
//! build measured (beside it), with room for small changes, and a real loss of accuracy
//! crosses it:
//! - the semi-axes within 0.1 % of the exact ones at every sample (measured 0.06 %, HL and
//!   CHL);
//! - the pressure error, rms over the particles of p_i less the exact field at their
//!   positions over the exact centre pressure, below 6 % at the end and on average over the
//!   samples (4.4 % and 4.4 % CHL, 4.5 % and 4.4 % HL);
//! - the centre probe's RMSE against the exact centre pressure after the first 0.01 s (the
//!   projection's start: the first step reads 309 Pa for 500) below 25 Pa, 5 % of its
//!   initial 500 Pa (CHL 15.1 Pa, HL 14.7 Pa);
//! - 1 vs 2 ranks: the semi-axes agree to 1e-6 R and the pressure errors to 1e-3.
//!
//! By A0 t = 0.2 the lattice is stretched enough for the HS source's PND rate to read part of
//! the strain as a compression (docs/elliptical-drop.md): averaged over A0 t = 0.18-0.2 the
//! centre pressure is above the exact one by more than 8 % (this build: HL +14.5 %, CHL
//! +15.2 %), and within 4 % of it, and within a quarter of that excess, when HS reads div u*
//! from the corrected velocity gradient (HL and CHL -1.3 %). These three are regression bounds
//! too, set between the measured figures: they hold the finding (the PND rate overshoots by
//! several per cent, the corrected divergence does not), not a derived accuracy.

mod common;

use common::{mpirun, read_summary, scratch_dir, write_case};
use std::path::PathBuf;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(600);

fn run(ranks: usize, laplacian: &str) -> PathBuf {
    run_to(ranks, laplacian, "0.15", "")
}

/// The coarse drop with `laplacian`, to A0 t = `end`, with `scheme_line` (if any) added to
/// its `[scheme]`.
fn run_to(ranks: usize, laplacian: &str, end: &str, scheme_line: &str) -> PathBuf {
    let variant = if scheme_line.is_empty() {
        ""
    } else {
        "-variant"
    };
    let tag = format!("elliptical-drop-{laplacian}-{ranks}-{end}{variant}");
    let text =
        std::fs::read_to_string(common::repo_root().join("cases/elliptical-drop-coarse.toml"))
            .expect("read case");
    assert!(
        text.contains("end = 0.76 ")
            && text.contains("laplacian = \"chl\"")
            && text.contains("\nhs = true\n")
    );
    let text = text
        .replace("end = 0.76 ", &format!("end = {end} "))
        .replace(
            "laplacian = \"chl\"",
            &format!("laplacian = \"{laplacian}\""),
        )
        .replace("\nhs = true\n", &format!("\nhs = true\n{scheme_line}\n"));
    let dir = scratch_dir(&tag);
    let case = write_case(&dir, "elliptical-drop.toml", &text);
    let out = dir.join("out");
    let out_arg = out.display().to_string();
    let finished = mpirun(ranks, &["run", &case, "--out", &out_arg, "--quiet"], LIMIT);
    assert_eq!(finished.code, Some(0), "{tag}: {}", finished.describe());
    out
}

/// `drop.csv` rows: (A0 t, a/R, exact a/R, b/R, exact b/R, pressure error).
fn drop_series(dir: &std::path::Path) -> Vec<[f64; 6]> {
    let text = std::fs::read_to_string(dir.join("drop.csv")).expect("drop.csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("time,A0_t,a_over_R,a_over_R_exact,b_over_R,b_over_R_exact,centre_pressure_exact,pressure_error")
    );
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            [v[1], v[2], v[3], v[4], v[5], v[7]]
        })
        .collect()
}

/// a/R of the exact drop (R = 1, A0 = 1) at A0 t = `t`, independently of the code's RK4:
/// the energy integral A^2 (a^2 + b^2) = 2 A0^2 R^2 with b = R^2/a gives A(a), so
/// t(a) = int_1^a da' / (A(a') a'), by Simpson's rule, inverted by bisection.
fn semi_axis_by_quadrature(t: f64) -> f64 {
    let time_to = |a: f64| {
        let f = |x: f64| 1.0 / ((2.0 / (x * x + 1.0 / (x * x))).sqrt() * x);
        let n = 2000;
        let h = (a - 1.0) / n as f64;
        let inner: f64 = (1..n)
            .map(|k| (if k % 2 == 1 { 4.0 } else { 2.0 }) * f(1.0 + k as f64 * h))
            .sum();
        (f(1.0) + inner + f(a)) * h / 3.0
    };
    let (mut low, mut high) = (1.0, 2.0);
    for _ in 0..60 {
        let mid = 0.5 * (low + high);
        if time_to(mid) < t {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

fn check_against_exact(dir: &std::path::Path, label: &str) {
    let summary = read_summary(dir);
    assert_eq!(summary["status"], "complete", "{label}");
    let figures = &summary["results"]["elliptical_drop"];
    let number = |key: &str| {
        figures[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{label}: {key}"))
    };
    assert!((number("final_a0_t") - 0.15).abs() < 1e-9, "{figures}");
    // The exact semi-axis the run is compared with, against an independent computation
    // (RK4's error is far below 1e-9 at this step; the quadrature's likewise).
    let a_exact = semi_axis_by_quadrature(0.15);
    assert!(
        (number("final_a_over_r_exact") - a_exact).abs() < 1e-8,
        "{label}: exact a/R {} vs {a_exact} by quadrature",
        number("final_a_over_r_exact")
    );
    assert!(a_exact > 1.15, "the drop has stretched: a/R = {a_exact}");
    assert!(
        number("max_abs_relative_error_a") < 1e-3,
        "{label}: {figures}"
    );
    assert!(
        number("max_abs_relative_error_b") < 1e-3,
        "{label}: {figures}"
    );
    assert!(number("final_pressure_error") < 0.06, "{label}: {figures}");
    assert!(number("mean_pressure_error") < 0.06, "{label}: {figures}");
    let centre = &summary["results"]["probes"][0];
    assert_eq!(centre["name"], "centre");
    let rmse = centre["rmse_vs_analytic_after_transient"]
        .as_f64()
        .expect("centre rmse");
    assert!(rmse < 25.0, "{label}: centre RMSE {rmse} Pa");
    let series = drop_series(dir);
    assert_eq!(series.len(), number("samples") as usize);
}

#[test]
fn the_drop_follows_the_exact_ellipse_with_hl_and_chl() {
    let chl = run(2, "chl");
    check_against_exact(&chl, "CHL, 2 ranks");
    check_against_exact(&run(2, "hl"), "HL, 2 ranks");
    let one = run(1, "chl");
    check_against_exact(&one, "CHL, 1 rank");
    let (two, one) = (drop_series(&chl), drop_series(&one));
    assert_eq!(two.len(), one.len());
    for (a, b) in two.iter().zip(&one) {
        assert!(
            (a[1] - b[1]).abs() < 1e-6 && (a[3] - b[3]).abs() < 1e-6,
            "{a:?} vs {b:?}"
        );
        assert!((a[5] - b[5]).abs() < 1e-3, "{a:?} vs {b:?}");
    }
}

/// The centre probe's pressure and its exact value, each averaged over the samples in
/// [`from`, `to`] (the centre particle's pressure scatters by a few Pa from step to step).
fn centre_mean(dir: &std::path::Path, from: f64, to: f64) -> (f64, f64) {
    let text = std::fs::read_to_string(dir.join("probes.csv")).expect("probes.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,centre.pressure,centre.analytic"));
    let window: Vec<(f64, f64)> = lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1], v[2])
        })
        .filter(|&(t, _, _)| t >= from - 1e-9 && t <= to + 1e-9)
        .map(|(_, p, exact)| (p, exact))
        .collect();
    assert!(
        window.len() >= 10,
        "{} samples in [{from}, {to}]",
        window.len()
    );
    let n = window.len() as f64;
    (
        window.iter().map(|w| w.0).sum::<f64>() / n,
        window.iter().map(|w| w.1).sum::<f64>() / n,
    )
}

#[test]
fn the_pnd_rate_takes_the_stretch_for_a_compression_and_the_corrected_divergence_does_not() {
    for laplacian in ["hl", "chl"] {
        let (pnd_rate, exact) = centre_mean(&run_to(2, laplacian, "0.2", ""), 0.18, 0.2);
        let divergence = run_to(
            2,
            laplacian,
            "0.2",
            "hs_divergence = \"corrected-velocity\"",
        );
        let summary = read_summary(&divergence);
        assert!(
            summary["scheme"]
                .as_str()
                .is_some_and(|s| s.contains("HS(div u)")),
            "{}",
            summary["scheme"]
        );
        let (corrected, exact_again) = centre_mean(&divergence, 0.18, 0.2);
        assert!(
            (exact - exact_again).abs() < 1e-6 * exact,
            "{exact} vs {exact_again}"
        );
        let (pnd_error, corrected_error) = (pnd_rate / exact - 1.0, corrected / exact - 1.0);
        assert!(
            pnd_error > 0.08,
            "{laplacian}, PND rate: {pnd_rate} Pa, exact {exact}"
        );
        assert!(
            corrected_error.abs() < 0.04 && corrected_error.abs() < 0.25 * pnd_error,
            "{laplacian}, corrected divergence: {corrected} Pa, exact {exact} (PND rate {pnd_rate})"
        );
    }
}
