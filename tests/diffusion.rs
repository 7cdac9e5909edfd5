//! §4.5 two-dimensional diffusion (Khayyer et al. 2015), Table 2: the RMSE of the steady state
//! for HL and CHL at L/D = 10 and 100, reproduced to 3 significant digits by the steady solve and
//! by the time march, on 1 rank and on 2, with the ranks agreeing.

mod common;

use common::{mpirun, read_summary, repo_root, scratch_dir, write_case};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(120);

/// Table 2 of the paper: (L/D, scheme, RMSE).
const TABLE_2: [(u32, &str, f64); 4] = [
    (10, "hl", 0.00748421),
    (10, "chl", 0.00649334),
    (100, "hl", 0.00125827),
    (100, "chl", 0.00105165),
];

/// method.md's independent steady solve of the same configuration (6 digits given).
const INDEPENDENT: [(u32, &str, f64); 4] = [
    (10, "hl", 0.00748424),
    (10, "chl", 0.00649334),
    (100, "hl", 0.00125800),
    (100, "chl", 0.00105135),
];

/// Tight rtol, so that rank counts can be compared to 1e-6.
const PETSC: [&str; 2] = ["-ppe_ksp_rtol", "1e-12"];

fn lookup(table: &[(u32, &str, f64)], divisions: u32, scheme: &str) -> f64 {
    table
        .iter()
        .find(|(d, s, _)| *d == divisions && *s == scheme)
        .map(|row| row.2)
        .unwrap()
}

/// `x` rounded to 3 significant digits, as text (`1.26e-3`).
fn three_digits(x: f64) -> String {
    format!("{x:.2e}")
}

/// Asserts that `ours` reproduces the paper's `paper` to 3 significant digits.
fn assert_reproduces(what: &str, ours: f64, paper: f64) {
    assert_eq!(
        three_digits(ours),
        three_digits(paper),
        "{what}: ours {ours:.8e}, paper {paper:.8e}"
    );
    let relative = (ours - paper) / paper;
    assert!(
        relative.abs() < 1e-3,
        "{what}: ours {ours:.8e}, paper {paper:.8e}, relative difference {relative:+.2e}"
    );
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Runs `cases/diffusion-L{divisions}.toml` with `laplacian = "{scheme}"` on `ranks` ranks.
fn run(divisions: u32, scheme: &str, ranks: usize) -> Value {
    let base = repo_root().join(format!("cases/diffusion-L{divisions}.toml"));
    let text = std::fs::read_to_string(&base).expect("read case");
    let from = "laplacian = \"chl\"";
    assert_eq!(text.matches(from).count(), 1, "{}", base.display());
    let dir = scratch_dir(&format!("diffusion-L{divisions}-{scheme}-{ranks}"));
    // a second probe, a kernel average astride the 2-rank cut (x = 0.5): it reads halo copies
    let cut_probe = "\n[[probes]]\nname = \"cut\"\nposition = [0.45, 0.3]\n\
                     quantity = \"scalar\"\nsampling = \"kernel-average\"\n";
    let case = write_case(
        &dir,
        "case.toml",
        &(text.replace(from, &format!("laplacian = \"{scheme}\"")) + cut_probe),
    );
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let mut args = vec!["run", case.as_str(), "--out", out_str.as_str(), "--quiet"];
    args.extend_from_slice(&PETSC);
    let finished = mpirun(ranks, &args, LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let summary = read_summary(&out);
    assert_eq!(summary["status"], "complete");
    check_probes(&out, &summary, divisions);
    assert_eq!(summary["ranks"], ranks);
    assert_eq!(summary["results"]["divisions"], divisions);
    assert_eq!(summary["results"]["scheme"], scheme);
    assert_eq!(
        summary["results"]["unknowns"],
        (divisions - 1) * (divisions - 1)
    );
    summary
}

/// The probes are recorded at every step of the march (`probe_interval` 0): one row per
/// step, the first at t = dt. The last row holds the end state of `solution.csv`: the case's
/// probe `centre` (at (0.5, 0.5), a lattice node) that node's phi, and the test's `cut` the
/// kernel average (Wendland, re = 2.4 D) of the interior nodes within re of (0.45, 0.3),
/// some of them on the other rank of a 2-rank run.
fn check_probes(out: &Path, summary: &Value, divisions: u32) {
    let probes = std::fs::read_to_string(out.join("probes.csv")).expect("probes.csv");
    let mut lines = probes.lines();
    assert_eq!(lines.next(), Some("time,centre.scalar,cut.scalar"));
    let rows: Vec<Vec<f64>> = lines
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len() as u64, summary["steps"].as_u64().unwrap());
    let dt = rows[1][0] - rows[0][0];
    assert!(
        (rows[0][0] - dt).abs() < 1e-12,
        "first sample at t = dt: {rows:?}"
    );
    let solution = std::fs::read_to_string(out.join("solution.csv")).expect("solution.csv");
    let nodes: Vec<Vec<f64>> = solution
        .lines()
        .skip(1)
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let centre = nodes
        .iter()
        .find(|v| (v[1] - 0.5).abs() < 1e-9 && (v[2] - 0.5).abs() < 1e-9)
        .expect("a node at the centre")[3];
    let re = 2.4 / f64::from(divisions);
    let (mut weighted, mut total) = (0.0, 0.0);
    for v in &nodes {
        let interior = [v[1], v[2]].iter().all(|&c| c > 1e-9 && c < 1.0 - 1e-9);
        let s = ((v[1] - 0.45).powi(2) + (v[2] - 0.3).powi(2)).sqrt() / re;
        if interior && s <= 1.0 {
            let w = (1.0 - s).powi(4) * (1.0 + 4.0 * s);
            (weighted, total) = (weighted + w * v[3], total + w);
        }
    }
    let last = rows.last().unwrap();
    for (name, sampled, expected) in [
        ("centre", last[1], centre),
        ("cut", last[2], weighted / total),
    ] {
        assert!(
            (sampled - expected).abs() <= 1e-8 * expected.abs(),
            "{name}: last probe sample {sampled:e}, from solution.csv {expected:e}"
        );
    }
}

fn steady_rmse(summary: &Value, scheme: &str) -> f64 {
    let row = summary["results"]["steady"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["scheme"] == scheme)
        .unwrap_or_else(|| panic!("no steady row for {scheme}"));
    row["rmse"].as_f64().unwrap()
}

/// Checks one run: the steady solves of HL and CHL and the march of `scheme` against Table 2.
fn check_run(summary: &Value, divisions: u32, scheme: &str, ranks: usize) {
    let results = &summary["results"];
    let what = |s: &str, kind: &str| format!("L/D {divisions}, {s}, {kind}, {ranks} ranks");
    for s in ["hl", "chl"] {
        let row = results["steady"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["scheme"] == s)
            .unwrap();
        let rmse = row["rmse"].as_f64().unwrap();
        let paper = lookup(&TABLE_2, divisions, s);
        assert_eq!(
            row["paper_rmse"].as_f64(),
            Some(paper),
            "{}",
            what(s, "paper")
        );
        assert_reproduces(&what(s, "steady"), rmse, paper);
        let reported = row["relative_difference"].as_f64().unwrap();
        assert!(
            (reported - (rmse - paper) / paper).abs() < 1e-12,
            "{}: relative_difference {reported:e}",
            what(s, "steady")
        );
        let independent = lookup(&INDEPENDENT, divisions, s);
        assert!(
            rel(rmse, independent) < 1e-5,
            "{}: {rmse:.8e} vs method.md's independent solve {independent:.8e}",
            what(s, "steady")
        );
    }
    assert!(
        steady_rmse(summary, "chl") < steady_rmse(summary, "hl"),
        "CHL beats HL"
    );

    let march = results["march_rmse"].as_f64().unwrap();
    assert_eq!(
        results["march_reached_steady"],
        true,
        "{}",
        what(scheme, "march")
    );
    let final_rate = results["march_final_rate"].as_f64().unwrap();
    assert!(final_rate < 1e-8, "final |dphi/dt| {final_rate:e}");
    assert!(
        summary["steps"].as_u64().unwrap() > 10,
        "a march, not one step"
    );
    assert_eq!(
        results["march_paper_rmse"].as_f64(),
        Some(lookup(&TABLE_2, divisions, scheme))
    );
    assert_reproduces(
        &what(scheme, "march"),
        march,
        lookup(&TABLE_2, divisions, scheme),
    );
    // the march's end is the steady state: |dphi/dt| < 1e-8 leaves phi within about 1e-9
    let steady = steady_rmse(summary, scheme);
    assert!(
        rel(march, steady) < 1e-5,
        "{}: march {march:.10e} vs steady solve {steady:.10e}",
        what(scheme, "march")
    );
}

fn table_2_on_one_and_two_ranks(divisions: u32) {
    for scheme in ["hl", "chl"] {
        let one = run(divisions, scheme, 1);
        let two = run(divisions, scheme, 2);
        check_run(&one, divisions, scheme, 1);
        check_run(&two, divisions, scheme, 2);
        for s in ["mps", "hl", "chl", "chl-no-eq25", "chl-hessian-only"] {
            let (a, b) = (steady_rmse(&one, s), steady_rmse(&two, s));
            assert!(
                rel(b, a) < 1e-6,
                "L/D {divisions}, {s} steady: 1 rank {a:.10e}, 2 ranks {b:.10e}"
            );
        }
        let (a, b) = (
            one["results"]["march_rmse"].as_f64().unwrap(),
            two["results"]["march_rmse"].as_f64().unwrap(),
        );
        assert!(
            rel(b, a) < 1e-6,
            "L/D {divisions}, {scheme} march: 1 rank {a:.10e}, 2 ranks {b:.10e}"
        );
    }
}

#[test]
fn table_2_at_l_over_d_10() {
    table_2_on_one_and_two_ranks(10);
}

#[test]
fn table_2_at_l_over_d_100() {
    table_2_on_one_and_two_ranks(100);
}

#[test]
fn three_digit_rounding_is_strict() {
    // the comparison must be able to fail: one unit in the 3rd digit
    assert_eq!(three_digits(0.00125827), "1.26e-3");
    assert_ne!(three_digits(0.00125827), three_digits(0.00124827));
    assert_ne!(three_digits(0.00649334), three_digits(0.00654334));
}
