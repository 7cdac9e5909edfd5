//! The same physics on 1 or N ranks: the tank cases (hydrostatic and sinusoidal, HL and CHL,
//! d0 = 10 mm) run for 100 steps (t = 2 ms) under `mpirun -n 1` and `-n 2` (a disordered start
//! also on 3 and 4 ranks, oversubscribed) with a tight KSP tolerance, and the final states
//! (`final-state.csv`, gathered to rank 0 by `CHLMPS_FINAL_STATE`) are compared particle by
//! particle, matched by global id: max |p1 - p2| / max |p| <= 1e-6, positions within 1e-9 m,
//! the same particles (so none lost or duplicated by migration); the probes agree too. A start
//! with every particle on rank 0 (`CHLMPS_START_ON_RANK_ZERO`) must be balanced within the
//! first steps, as `summary.json` reports. The §4.5 diffusion lattice (on the same
//! decomposition) is compared node by node after its time march in the same way.

mod common;

use common::{chlmps, mpirun_with_env, read_summary, repo_root, scratch_dir, write_case, Finished};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(180);
/// Tight rtol, so that rank counts can be compared to 1e-6.
const PETSC: [&str; 2] = ["-ppe_ksp_rtol", "1e-12"];
/// Particles of the d0 = 10 mm tank.
const TANK_PARTICLES: usize = 918;

/// One particle of `final-state.csv`.
#[derive(Clone, Debug, PartialEq)]
struct State {
    kind: String,
    x: f64,
    y: f64,
    pressure: f64,
}

/// The shipped case `name` at d0 = 10 mm ending at 2 ms (100 steps of 2e-5 s), with the Laplacian `scheme`,
/// optionally a disordered start, and a `linear-fit` probe beside the shipped ones.
fn short_case(dir: &Path, name: &str, scheme: &str, disorder: bool) -> String {
    let path = repo_root().join("cases").join(format!("{name}.toml"));
    let text = std::fs::read_to_string(&path).expect("read case");
    let mut lines: Vec<String> = text
        .lines()
        .filter(|line| !line.starts_with("disorder = ") && *line != "[initial]")
        .map(|line| {
            if line.starts_with("end = ") {
                "end = 2e-3".to_string()
            } else if line.starts_with("d0 = ") {
                "d0 = 0.01".to_string()
            } else if line.starts_with("dt_max = ") {
                "dt_max = 2e-5".to_string()
            } else if line.starts_with("laplacian = ") {
                format!("laplacian = \"{scheme}\"")
            } else {
                line.to_string()
            }
        })
        .collect();
    if disorder {
        lines.push("[initial]".into());
        lines.push(
            "disorder = { amplitude_over_d0 = 0.05, distribution = \"uniform\", seed = 2015 }"
                .into(),
        );
    }
    lines.push(
        "[[probes]]\nname = \"Afit\"\nposition = [0.3, 0.0]\nquantity = \"pressure\"\n\
         sampling = \"linear-fit\""
            .into(),
    );
    let file = format!("{name}-{scheme}-{disorder}.toml");
    write_case(dir, &file, &(lines.join("\n") + "\n"))
}

/// Runs `case` on `ranks` ranks into `dir/ranks-N` and returns that directory.
fn run(case: &str, dir: &Path, ranks: usize, env: &[(&str, &str)]) -> PathBuf {
    run_into(case, &dir.join(format!("ranks-{ranks}")), ranks, env, &[])
}

/// Runs `case` on `ranks` ranks into `out` with the further `run` arguments `extra`.
fn run_into(case: &str, out: &Path, ranks: usize, env: &[(&str, &str)], extra: &[&str]) -> PathBuf {
    let out_str = out.display().to_string();
    let mut args = vec!["run", "--quiet", case, "--out", &out_str];
    args.extend(PETSC);
    args.extend(extra);
    let mut all_env = vec![("CHLMPS_FINAL_STATE", "1")];
    all_env.extend_from_slice(env);
    let finished: Finished = mpirun_with_env(ranks, &all_env, &args, LIMIT);
    assert_eq!(
        finished.code,
        Some(0),
        "{case} on {ranks} ranks: {}",
        finished.describe()
    );
    out.to_path_buf()
}

fn final_state(dir: &Path) -> BTreeMap<u64, State> {
    let path = dir.join("final-state.csv");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("global_id,kind,x,y,u,v,pressure,pnd"),
        "header"
    );
    let mut states = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let number = |k: usize| f[k].parse::<f64>().expect("number");
        let id = f[0].parse::<u64>().expect("global id");
        let state = State {
            kind: f[1].to_string(),
            x: number(2),
            y: number(3),
            pressure: number(6),
        };
        assert!(states.insert(id, state).is_none(), "global id {id} twice");
    }
    states
}

/// The probe columns of `probes.csv`.
fn probes(dir: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("probes.csv")).expect("probes.csv");
    text.lines()
        .skip(1)
        .map(|line| {
            line.split(',')
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect()
}

/// Asserts that the runs in `a` and `b` (of a case with `particles` particles) agree; returns
/// (max |dp| / max |p|, max |dr|).
fn assert_same_state(a: &Path, b: &Path, particles: usize) -> (f64, f64) {
    let (one, other) = (final_state(a), final_state(b));
    assert_eq!(one.len(), particles, "{}", a.display());
    assert!(
        one.keys().eq(other.keys()),
        "{} and {} hold different particles",
        a.display(),
        b.display()
    );
    let p_max = common::max_or_nan(one.values().map(|s| s.pressure.abs()));
    let (mut dp, mut dr) = (0.0f64, 0.0f64);
    for (id, s) in &one {
        let t = &other[id];
        assert_eq!(s.kind, t.kind, "kind of particle {id}");
        dp = common::nan_max(dp, (s.pressure - t.pressure).abs());
        dr = common::max_or_nan([dr, (s.x - t.x).abs(), (s.y - t.y).abs()]);
    }
    let relative = dp / p_max;
    assert!(
        relative <= 1e-6,
        "{} vs {}: max |dp| / max |p| = {relative:e}",
        a.display(),
        b.display()
    );
    assert!(
        dr <= 1e-9,
        "{} vs {}: positions differ by {dr:e} m",
        a.display(),
        b.display()
    );
    let has_probes = a.join("probes.csv").exists();
    let (pa, pb) = if has_probes {
        (probes(a), probes(b))
    } else {
        (Vec::new(), Vec::new())
    };
    assert_eq!(pa.len(), pb.len(), "probe samples");
    for (ra, rb) in pa.iter().zip(&pb) {
        for (x, y) in ra.iter().zip(rb) {
            assert!(
                (x - y).abs() <= 1e-6 * x.abs().max(1.0),
                "probes differ: {ra:?} vs {rb:?}"
            );
        }
    }
    eprintln!(
        "{} vs {}: max |dp| / max |p| = {relative:.3e}, max |dr| = {dr:.3e} m",
        a.display(),
        b.display()
    );
    (relative, dr)
}

fn domain_report(dir: &Path) -> Value {
    let summary = read_summary(dir);
    summary["results"]["domain"].clone()
}

fn per_rank(report: &Value, key: &str) -> Vec<usize> {
    report[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} in {report}"))
        .iter()
        .map(|v| v.as_u64().expect("count") as usize)
        .collect()
}

/// Particles per rank add up to the tank's; the report has its timings.
fn assert_accounted(dir: &Path, ranks: usize) -> Value {
    let report = domain_report(dir);
    let counts = per_rank(&report, "particles_per_rank");
    assert_eq!(counts.len(), ranks, "{report}");
    assert_eq!(counts.iter().sum::<usize>(), TANK_PARTICLES, "{report}");
    assert!(report["migration_seconds"].as_f64().is_some(), "{report}");
    assert!(report["halo_seconds"].as_f64().is_some(), "{report}");
    let phases = &read_summary(dir)["wall_time_phases"];
    assert!(phases["halo_and_migration"].as_f64().is_some(), "{phases}");
    report
}

fn one_and_two_ranks(name: &str, scheme: &str) {
    let dir = scratch_dir(&format!("distribution-{name}-{scheme}"));
    let case = short_case(&dir, name, scheme, false);
    let one = run(&case, &dir, 1, &[]);
    let two = run(&case, &dir, 2, &[]);
    assert_same_state(&one, &two, TANK_PARTICLES);
    assert_accounted(&one, 1);
    let report = assert_accounted(&two, 2);
    let counts = per_rank(&report, "particles_per_rank");
    assert!(counts.iter().all(|&c| c > 0), "{report}");
    assert!(report["imbalance"].as_f64().unwrap() <= 1.1, "{report}");
}

#[test]
fn hydrostatic_chl_agrees_on_one_and_two_ranks() {
    one_and_two_ranks("hydrostatic", "chl");
}

#[test]
fn hydrostatic_hl_agrees_on_one_and_two_ranks() {
    one_and_two_ranks("hydrostatic", "hl");
}

#[test]
fn sinusoidal_chl_agrees_on_one_and_two_ranks() {
    one_and_two_ranks("sinusoidal", "chl");
}

#[test]
fn sinusoidal_hl_agrees_on_one_and_two_ranks() {
    one_and_two_ranks("sinusoidal", "hl");
}

/// A disordered start (particles move and some cross the cuts) on 1, 2, 3 and 4 ranks. The
/// crossings are asserted: without a migration the comparison would not cover it (this build:
/// 1, 2 and 3 particles migrated on 2, 3 and 4 ranks in the 100 steps, no rebalance).
#[test]
fn disordered_sinusoidal_agrees_on_up_to_four_ranks() {
    let dir = scratch_dir("distribution-disordered");
    let case = short_case(&dir, "sinusoidal", "chl", true);
    let one = run(&case, &dir, 1, &[]);
    for ranks in 2..=4 {
        let many = run(&case, &dir, ranks, &[]);
        assert_same_state(&one, &many, TANK_PARTICLES);
        let report = assert_accounted(&many, ranks);
        assert!(
            report["migrated_particles"].as_u64().unwrap() > 0,
            "no particle crossed a cut on {ranks} ranks: {report}"
        );
    }
}

/// Every particle starts on rank 0 (ranks 1.. own none, which must not hang anyone): the
/// first step balances, and the answer is the one-rank answer.
#[test]
fn start_on_rank_zero_is_balanced_within_a_few_steps() {
    let dir = scratch_dir("distribution-imbalanced");
    let case = short_case(&dir, "sinusoidal", "chl", false);
    let one = run(&case, &dir, 1, &[]);
    for ranks in [2, 4] {
        let sub = dir.join(format!("imbalanced-{ranks}"));
        std::fs::create_dir_all(&sub).expect("mkdir");
        let many = run(&case, &sub, ranks, &[("CHLMPS_START_ON_RANK_ZERO", "1")]);
        let report = assert_accounted(&many, ranks);
        let initial = per_rank(&report, "initial_particles_per_rank");
        let mut expected = vec![0; ranks];
        expected[0] = TANK_PARTICLES;
        assert_eq!(initial, expected, "{report}");
        let first = report["rebalance_steps"][0].as_u64().expect("a rebalance");
        assert!(first <= 3, "first rebalance at step {first}: {report}");
        assert!(report["imbalance"].as_f64().unwrap() <= 1.1, "{report}");
        assert!(
            report["migrated_particles"].as_u64().unwrap() > 0,
            "{report}"
        );
        assert_same_state(&one, &many, TANK_PARTICLES);
    }
}

/// Dummy particles at the pressure of their nearest wall particle (`dummy_pressure =
/// "nearest-wall"`), on a disordered hydrostatic tank: the same state on 1 and 2 ranks (the
/// dummies' stand-in columns cross the cut through the bottom wall), and every dummy carries
/// its nearest wall particle's pressure plus rho g (y_w - y_d), to rounding.
#[test]
fn dummies_at_the_wall_pressure_agree_on_one_and_two_ranks() {
    let dir = scratch_dir("distribution-dummies-at-wall-pressure");
    let case = short_case(&dir, "hydrostatic", "chl", true);
    let text = std::fs::read_to_string(&case).expect("read case");
    let text = text.replacen(
        "gradient = \"gc\"",
        "gradient = \"gc\"\ndummy_pressure = \"nearest-wall\"",
        1,
    );
    assert!(
        text.contains("dummy_pressure"),
        "no gradient line in {case}"
    );
    let case = write_case(&dir, "dummies.toml", &text);
    let one = run(&case, &dir, 1, &[]);
    let two = run(&case, &dir, 2, &[]);
    assert_same_state(&one, &two, TANK_PARTICLES);
    let states = final_state(&two);
    let walls: Vec<&State> = states
        .iter()
        .filter(|(_, s)| s.kind == "Wall")
        .map(|(_, s)| s)
        .collect();
    let largest = common::max_or_nan(states.values().map(|s| s.pressure.abs()));
    let mut dummies = 0;
    for (id, dummy) in states.iter().filter(|(_, s)| s.kind == "Dummy") {
        let distance = |w: &State| (w.x - dummy.x).hypot(w.y - dummy.y);
        let nearest = walls
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .expect("walls");
        if distance(nearest) > 2.4 * 0.01 {
            continue; // no wall particle within re: takes no part
        }
        let expected = nearest.pressure + 1000.0 * 9.81 * (nearest.y - dummy.y);
        assert!(
            (dummy.pressure - expected).abs() <= 1e-9 * largest.max(1.0),
            "dummy {id} at ({}, {}): p = {}, its wall particle's {} + hydrostatic = {expected}",
            dummy.x,
            dummy.y,
            dummy.pressure,
            nearest.pressure
        );
        dummies += 1;
    }
    assert!(dummies > 100, "only {dummies} dummies checked");
}

/// §4.5 diffusion, L/D = 10 and 100, CHL: the backward-Euler march to steady state on 1, 2 and
/// (L/D = 100) 3 ranks gives the same phi at every node (the pressure column of
/// `final-state.csv`), and the decomposition splits the nodes.
#[test]
fn diffusion_agrees_node_by_node_on_one_two_and_three_ranks() {
    for divisions in [10usize, 100] {
        let dir = scratch_dir(&format!("distribution-diffusion-L{divisions}"));
        let case = repo_root()
            .join(format!("cases/diffusion-L{divisions}.toml"))
            .display()
            .to_string();
        let nodes = (divisions + 1) * (divisions + 1);
        let one = run(&case, &dir, 1, &[]);
        let rank_counts: &[usize] = if divisions == 100 { &[2, 3] } else { &[2] };
        for &ranks in rank_counts {
            let many = run(&case, &dir, ranks, &[]);
            assert_same_state(&one, &many, nodes);
            let report = domain_report(&many);
            let counts = per_rank(&report, "particles_per_rank");
            assert_eq!(counts.iter().sum::<usize>(), nodes, "{report}");
            assert!(counts.iter().all(|&c| c > 0), "{report}");
            assert!(report["imbalance"].as_f64().unwrap() <= 1.1, "{report}");
        }
    }
}

/// The cuts' axes in the tree's pre-order, as `summary.json` reports them.
fn cut_axes(report: &Value) -> Vec<String> {
    report["cuts"]
        .as_array()
        .unwrap_or_else(|| panic!("cuts in {report}"))
        .iter()
        .map(|cut| cut["axis"].as_str().expect("axis").to_string())
        .collect()
}

/// §4.5's square lattice, L/D = 100 (101 x 101 nodes 0.01 apart, halo width re = 0.024), on
/// 4 ranks (oversubscribed). Recursive coordinate bisection, the default, cuts it at x = 0.5
/// and then each half at y = 0.5: 2 x 2 boxes. The box [0, 0.5) x [0, 0.5) (50 x 50 nodes)
/// then receives 3 columns of 50 nodes from its right neighbour (x = 0.50, 0.51, 0.52, within
/// 0.024 of its side), 3 rows of 50 from the one above, and the 8 nodes (0.50 + 0.01 i,
/// 0.50 + 0.01 j) within 0.024 of its corner (i, j <= 2 but not both 2): 308 halo copies.
/// Slabs (`--decomposition slabs`) cut four columns at x = 0.25, 0.5, 0.75, and the slab
/// [0.25, 0.5) receives 2 columns from its left and 3 from its right, of 101 nodes: 505.
/// Both give the one-rank phi at every node.
#[test]
fn bisection_cuts_a_square_both_ways_with_the_smaller_halo() {
    let dir = scratch_dir("distribution-bisection");
    let case = repo_root()
        .join("cases/diffusion-L100.toml")
        .display()
        .to_string();
    let nodes = 101 * 101;
    let one = run(&case, &dir, 1, &[]);
    let boxes = run_into(&case, &dir.join("bisection-4"), 4, &[], &[]);
    let slabs = run_into(
        &case,
        &dir.join("slabs-4"),
        4,
        &[],
        &["--decomposition", "slabs"],
    );
    for (many, decomposition, axes, halo) in [
        (
            &boxes,
            "recursive coordinate bisection",
            ["x", "y", "y"],
            308,
        ),
        (&slabs, "slabs along x", ["x", "x", "x"], 505),
    ] {
        assert_same_state(&one, many, nodes);
        let report = domain_report(many);
        assert_eq!(report["decomposition"], decomposition, "{report}");
        assert_eq!(cut_axes(&report), axes, "{report}");
        let counts = per_rank(&report, "particles_per_rank");
        assert_eq!(counts.iter().sum::<usize>(), nodes, "{report}");
        assert!(report["imbalance"].as_f64().unwrap() <= 1.1, "{report}");
        let halos = per_rank(&report, "halo_per_rank");
        assert_eq!(halos.iter().max(), Some(&halo), "{report}");
    }
}

/// The list `chlmps check` prints after `label: ` (`particles per rank: [..]`).
fn printed_list(stdout: &str, label: &str) -> Vec<usize> {
    let line = stdout
        .lines()
        .find_map(|line| line.trim().strip_prefix(label))
        .unwrap_or_else(|| panic!("no `{label}` in\n{stdout}"));
    line.trim_matches(|c| c == '[' || c == ']' || c == ' ')
        .split(", ")
        .map(|v| v.parse().expect("a count"))
        .collect()
}

/// `chlmps check CASE --ranks N` counts, without MPI, what a run on N ranks does at its first
/// halo build: each rank's particles and halo copies. A one-step run of the elliptical drop
/// on 4 ranks (its halo at t = 0, the positions the census counts) and the diffusion lattice
/// on 3 (static: its only halo) must report the same lists, exchanged through MPI.
#[test]
fn check_with_ranks_counts_what_a_run_exchanges() {
    let dir = scratch_dir("distribution-census");
    for (file, ranks, extra) in [
        ("elliptical-drop-coarse.toml", 4, &["--max-steps", "1"][..]),
        ("diffusion-L10.toml", 3, &[][..]),
    ] {
        let case = repo_root().join("cases").join(file).display().to_string();
        let out = run_into(&case, &dir.join(file), ranks, &[], extra);
        let report = domain_report(&out);
        let n = ranks.to_string();
        let check = chlmps(&["check", &case, "--ranks", &n], LIMIT);
        assert_eq!(check.code, Some(0), "{}", check.describe());
        for (label, key) in [
            ("particles per rank: ", "particles_per_rank"),
            ("halo copies per rank: ", "halo_per_rank"),
        ] {
            assert_eq!(
                printed_list(&check.stdout, label),
                per_rank(&report, key),
                "{file} on {ranks} ranks: {report}"
            );
        }
        assert!(per_rank(&report, "halo_per_rank").iter().all(|&h| h > 0));
    }
}
