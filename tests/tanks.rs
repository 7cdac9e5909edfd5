//! The tank tests of the paper (§4.1 sinusoidal, §4.2 exponential) at d0 = 10 mm over the
//! paper's 0.4 s, HL and CHL: no blow-up (the largest particle speed stays below a bound that a
//! quiet run is far from, every fluid particle inside the tank), the PND at B within 3 % of
//! n0, and the pressure at A following `rho |g_d(t)| h`.
//!
//! Both starts: the regular lattice and the paper's irregular one (uniform +-0.05 d0, seed
//! 2015), with the case files' stabilisers (neighbour-count surface criterion, lattice-normalised
//! Laplacian, particle shifting, collisions; README, "Numerical choices"). And the tank at
//! rest: d0 = 5 mm, 0.5 s, the pressure at A within 2 % of rho g h.

mod common;

use common::{chlmps, read_summary, replace_once, scratch_dir, write_case};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(900);

/// A quiet run of these tanks moves at a few cm/s; a blown-up one at metres per second.
const MAX_SPEED_BOUND: f64 = 0.5;

/// The paper's irregular start (§4.1 and §4.2: every fluid particle displaced within
/// +-0.05 d0 in both directions; the uniform draw and the seed are our choices, as in
/// `cases/exponential.toml`).
const IRREGULAR_START: &str = "disorder = { amplitude_over_d0 = 0.05, distribution = \"uniform\", direction = \"both\", seed = 2015 }";
const REGULAR_START: &str = "disorder = { amplitude_over_d0 = 0.0 }";

/// The case file with the Laplacian and the start substituted, whichever start the file ships
/// (a file without a disorder line starts on the lattice).
fn case_with(file: &str, laplacian: &str, regular: bool) -> String {
    let text =
        std::fs::read_to_string(common::repo_root().join("cases").join(file)).expect("read case");
    let mut text = replace_once(
        &text,
        "laplacian = \"chl\"",
        &format!("laplacian = \"{laplacian}\""),
        file,
    );
    let (start, other) = if regular {
        (REGULAR_START, IRREGULAR_START)
    } else {
        (IRREGULAR_START, REGULAR_START)
    };
    let starts_at_rest = !text.contains("disorder");
    if !(text.contains(start) || (regular && starts_at_rest)) {
        text = replace_once(&text, other, start, file);
    }
    text.replace("snapshots = true", "snapshots = false")
}

fn run_tank(file: &str, laplacian: &str, regular: bool) -> serde_json::Value {
    let tag = format!("{}-{laplacian}-{regular}", file.trim_end_matches(".toml"));
    let dir = scratch_dir(&tag);
    let case = write_case(&dir, "case.toml", &case_with(file, laplacian, regular));
    let out = dir.join("out");
    let out = out.display().to_string();
    let finished = chlmps(&["run", &case, "--out", &out, "--quiet"], LIMIT);
    assert_eq!(finished.code, Some(0), "{tag}: {}", finished.describe());
    read_summary(std::path::Path::new(&out))
}

fn probe<'a>(summary: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    summary["results"]["probes"]
        .as_array()
        .expect("probes")
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no probe {name}"))
}

fn assert_quiet(summary: &serde_json::Value, what: &str, rmse_bound: f64) {
    let results = &summary["results"];
    assert!(
        (results["simulated_time"].as_f64().unwrap() - 0.4).abs() < 1e-9,
        "{what}"
    );
    assert_eq!(
        results["all_inside"], true,
        "{what}: a particle left the tank"
    );
    let max_speed = results["max_speed"].as_f64().unwrap();
    assert!(
        max_speed < MAX_SPEED_BOUND,
        "{what}: max speed {max_speed} m/s"
    );
    let pnd = probe(summary, "B")["max_abs_deviation_from_one"]
        .as_f64()
        .unwrap();
    assert!(pnd < 0.03, "{what}: max |n/n0 - 1| at B = {pnd}");
    let rmse = probe(summary, "A")["rmse_vs_analytic_after_transient"]
        .as_f64()
        .unwrap();
    assert!(
        rmse < rmse_bound,
        "{what}: RMSE at A after 0.01 s = {rmse} Pa"
    );
}

// The RMSE bound: rho g h = 981 Pa and g_d swings by +-0.4 g; a quiet run tracks
// rho |g_d| h to a few percent of that swing (we measured about 10 Pa).

#[test]
fn hydrostatic_tank_holds_rho_g_h_at_d0_5mm() {
    let summary = run_tank("hydrostatic.toml", "chl", true);
    let results = &summary["results"];
    assert!((results["simulated_time"].as_f64().unwrap() - 0.5).abs() < 1e-9);
    assert_eq!(results["all_inside"], true, "a particle crossed a wall");
    let a = probe(&summary, "A");
    let mean = a["mean_last_window"].as_f64().unwrap();
    let exact = 1000.0 * 9.81 * 0.1;
    assert!(
        ((mean - exact) / exact).abs() < 0.02,
        "p(A) over the last 0.1 s = {mean} Pa, rho g h = {exact} Pa"
    );
}

/// The wall model with the dummy particles at their nearest wall particle's pressure plus the
/// hydrostatic difference (`dummy_pressure = "nearest-wall"`): the tank at rest still holds
/// rho g h at A (a wrong offset moves the bottom rows' pressure by rho g d0 per layer).
#[test]
fn hydrostatic_tank_holds_rho_g_h_with_dummies_at_the_wall_pressure() {
    let text = case_with("hydrostatic.toml", "chl", true).replacen(
        "gradient = \"gc\"",
        "gradient = \"gc\"\ndummy_pressure = \"nearest-wall\"",
        1,
    );
    assert!(text.contains("dummy_pressure"));
    let dir = scratch_dir("hydrostatic-dummies-at-wall-pressure");
    let case = write_case(&dir, "case.toml", &text);
    let out = dir.join("out").display().to_string();
    let finished = chlmps(&["run", &case, "--out", &out, "--quiet"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    let summary = read_summary(std::path::Path::new(&out));
    assert_eq!(
        summary["results"]["all_inside"], true,
        "a particle crossed a wall"
    );
    let mean = probe(&summary, "A")["mean_last_window"].as_f64().unwrap();
    let exact = 1000.0 * 9.81 * 0.1;
    assert!(
        ((mean - exact) / exact).abs() < 0.01,
        "p(A) over the last 0.1 s = {mean} Pa, rho g h = {exact} Pa"
    );
}

#[test]
fn sinusoidal_irregular_start_hl() {
    assert_quiet(
        &run_tank("sinusoidal.toml", "hl", false),
        "§4.1 HL irregular",
        50.0,
    );
}

#[test]
fn sinusoidal_irregular_start_chl() {
    assert_quiet(
        &run_tank("sinusoidal.toml", "chl", false),
        "§4.1 CHL irregular",
        50.0,
    );
}

#[test]
fn exponential_irregular_start_hl() {
    assert_quiet(
        &run_tank("exponential.toml", "hl", false),
        "§4.2 HL irregular",
        50.0,
    );
}

#[test]
fn exponential_irregular_start_chl() {
    assert_quiet(
        &run_tank("exponential.toml", "chl", false),
        "§4.2 CHL irregular",
        50.0,
    );
}

#[test]
fn sinusoidal_regular_start_hl() {
    assert_quiet(&run_tank("sinusoidal.toml", "hl", true), "§4.1 HL", 50.0);
}

#[test]
fn sinusoidal_regular_start_chl() {
    assert_quiet(&run_tank("sinusoidal.toml", "chl", true), "§4.1 CHL", 50.0);
}

#[test]
fn exponential_regular_start_hl() {
    assert_quiet(&run_tank("exponential.toml", "hl", true), "§4.2 HL", 50.0);
}

#[test]
fn exponential_regular_start_chl() {
    assert_quiet(&run_tank("exponential.toml", "chl", true), "§4.2 CHL", 50.0);
}

/// Every rank of a blown-up run wrote one dump and nothing wrote a summary.
fn assert_dumped_without_summary(out: &std::path::Path, ranks: usize) {
    for rank in 0..ranks {
        let dumps = std::fs::read_dir(out)
            .expect("out dir")
            .filter_map(Result::ok)
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                name.starts_with("dump-step-") && name.ends_with(&format!("-rank-{rank}.csv"))
            })
            .count();
        assert_eq!(dumps, 1, "rank {rank} should have written one dump");
    }
    assert!(!out.join("summary.json").exists());
}

fn run_to_failure(name: &str, text: &str) -> (common::Finished, std::path::PathBuf) {
    run_to_failure_with(name, text, &[])
}

/// As `run_to_failure`, with `extra` appended to the command line.
fn run_to_failure_with(
    name: &str,
    text: &str,
    extra: &[&str],
) -> (common::Finished, std::path::PathBuf) {
    let dir = scratch_dir(name);
    let case = write_case(&dir, "case.toml", text);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let mut args = vec!["run", &case, "--out", &out_str, "--quiet"];
    args.extend_from_slice(extra);
    let finished = common::mpirun(2, &args, Duration::from_secs(300));
    assert!(!finished.timed_out, "{}", finished.describe());
    assert_eq!(finished.code, Some(4), "{}", finished.describe());
    assert!(finished.stderr.contains("step "), "{}", finished.describe());
    (finished, out)
}

/// A run that blows up (here: dt far beyond any stable step) stops every rank at the same step
/// with exit 4, names the step and the reason in one line from rank 0 (whichever rank saw
/// it), dumps every rank's particles, and leaves no summary.json.
#[test]
fn a_blown_up_run_stops_every_rank_with_a_dump() {
    // without collisions: with them this tank survives even dt = 5e-3 s for 1 s
    let text = case_with("hydrostatic.toml", "chl", true)
        .replace("d0 = 0.005", "d0 = 0.01")
        .replace("dt_max = 1e-4", "dt_max = 5e-3")
        .replace("end = 0.5", "end = 1.0")
        .replace("\n[scheme.collision]", "\n# [scheme.collision]");
    assert!(text.contains("dt_max = 5e-3") && text.contains("# [scheme.collision]"));
    let (finished, out) = run_to_failure("blow-up", &text);
    assert!(
        [
            "left through",
            "went over the tank's",
            "non-finite",
            "time step (eq. 28) fell",
            "past the halo's bound"
        ]
        .iter()
        .any(|reason| finished.stderr.contains(reason)),
        "{}",
        finished.describe()
    );
    let error_lines = finished
        .stderr
        .lines()
        .filter(|line| line.starts_with("error"))
        .count();
    assert_eq!(error_lines, 1, "{}", finished.describe());
    assert_dumped_without_summary(&out, 2);
}

/// A run whose eq. 28 step collapses (as under speeds a thousand times the flow's; here the
/// jet's inflow at U = 1.32 m/s with kappa = 0.01 and dt_max = 1 s: kappa d0 / U = 7.6e-5 s
/// < 1e-3 dt_max) stops at once like any blow-up, instead of creeping on with ever smaller
/// steps.
#[test]
fn a_collapsing_time_step_stops_the_run_as_a_blow_up() {
    let edited = common::edited_case(
        "jet-coarse.toml",
        &[
            ("dt_max = 2e-4", "dt_max = 1.0"),
            ("courant = 0.2", "courant = 0.01"),
        ],
    );
    let (finished, out) = run_to_failure("dt-collapse", &edited);
    assert!(
        finished.stderr.contains("step 1,")
            && finished
                .stderr
                .contains("time step (eq. 28) fell to 7.576e-5 s"),
        "{}",
        finished.describe()
    );
    assert_dumped_without_summary(&out, 2);
}

/// A step that starts with a particle faster than `time.speed_limit_over_u_ref` times the
/// case's reference speed (a runaway, which eq. 28's shrinking step would otherwise follow
/// to the end) stops the run as a blow-up: here the jet's inflow at U = 1.32 m/s against a
/// limit of 0.5 U.
#[test]
fn a_particle_past_the_speed_limit_stops_the_run_as_a_blow_up() {
    let edited = common::edited_case(
        "jet-coarse.toml",
        &[(
            "courant = 0.2",
            "courant = 0.2\nspeed_limit_over_u_ref = 0.5",
        )],
    );
    let (finished, out) = run_to_failure("speed-limit", &edited);
    assert!(
        finished.stderr.contains("step 1,")
            && finished.stderr.contains(
                "the largest particle speed, 1.320e0 m/s, is 1.0 times u_ref = 1.32 m/s, above \
                 time.speed_limit_over_u_ref = 0.5"
            ),
        "{}",
        finished.describe()
    );
    assert_dumped_without_summary(&out, 2);
}

/// Runs the dam break (at rest at t = 0; dt_max 1e-3 s, so its first step is of 1 ms) to
/// `end` with a speed limit of 1e-3 u_ref = 2.4e-3 m/s and `extra` on the command line, and
/// checks that it stops after step 1, where its water falls at about g dt = 9.8e-3 m/s.
fn assert_stopped_past_the_speed_limit_after_step_1(name: &str, end: &str, extra: &[&str]) {
    let edited = common::edited_case(
        "dambreak.toml",
        &[(
            "end = 0.3 ",
            &format!("end = {end}\nspeed_limit_over_u_ref = 1e-3 "),
        )],
    );
    let (finished, out) = run_to_failure_with(name, &edited, extra);
    assert!(
        finished
            .stderr
            .contains("step 1, t = 1.000000e-3 s: the largest particle speed")
            && finished.stderr.contains("times u_ref = 2.394 m/s, above"),
        "{}",
        finished.describe()
    );
    assert_dumped_without_summary(&out, 2);
}

/// A particle past the speed limit after the last step, which no next step checks, stops
/// the run too, rather than letting it report complete: the dam break run for one step.
#[test]
fn a_particle_past_the_speed_limit_after_the_last_step_stops_the_run() {
    assert_stopped_past_the_speed_limit_after_step_1("speed-limit-last-step", "1e-3", &[]);
}

/// So does one past it after the step that `--max-steps` makes the last: the same dam break
/// run to 0.3 s but stopped after step 1.
#[test]
fn a_particle_past_the_speed_limit_after_the_step_limit_stops_the_run() {
    assert_stopped_past_the_speed_limit_after_step_1(
        "speed-limit-step-limit",
        "0.3",
        &["--max-steps", "1"],
    );
}

/// Water that goes over a side wall's top (the tank is open above) stops the run with a
/// message that says so and names the field to raise, not as a leak through the wall: a
/// dam break of a column 0.1 m wide and 0.2 m high in a tank 0.2 m long whose walls are as
/// high as the column (`tank_height`'s default), where the surge runs up the right wall,
/// splashes back across and over the left one at about 0.24 s.
#[test]
fn water_over_a_side_wall_is_named_as_going_over_it() {
    let text = "[case]\nname = \"overtop\"\n\n[geometry]\nkind = \"dam-break\"\n\
                column_width = 0.1\ncolumn_height = 0.2\ntank_length = 0.2\n\n[physics]\n\
                density = 1000.0\nkinematic_viscosity = 1e-6\n\
                gravity = { kind = \"constant\", g = 9.81 }\n\n[particles]\nd0 = 0.01\n\n\
                [scheme]\nlaplacian = \"chl\"\nsurface_neighbour_ratio = 0.85\n\
                laplacian_normalisation = \"lattice\"\n\n[scheme.shifting]\n\
                speed_floor = 0.1\n\n[scheme.collision]\n\n[time]\nend = 0.6\n\
                dt_max = 1e-3\n\n[output]\nsnapshots = false\n";
    let (finished, out) = run_to_failure("overtopped", text);
    let reason = finished
        .stderr
        .lines()
        .find(|line| line.contains("went over the tank's"))
        .unwrap_or_else(|| panic!("no overtopping named: {}", finished.describe()));
    assert!(
        reason.contains("above its top at y = 0.2 m")
            && reason.contains("raise geometry.tank_height"),
        "{reason}"
    );
    let y: f64 = reason
        .split("), above")
        .next()
        .and_then(|rest| rest.rsplit(", ").next())
        .and_then(|rest| rest.split(')').next())
        .and_then(|number| number.parse().ok())
        .unwrap_or_else(|| panic!("no position in {reason}"));
    assert!(y > 0.2, "{reason}");
    assert_dumped_without_summary(&out, 2);
}

/// A step whose explicit update moves a particle more than d0 / 2 (which the halo of
/// re + d0 copies built at the step's start no longer covers) stops the run: here the tank at
/// rest from t = 0 with dt_max = 0.05 s, whose first step (u_max = 0, so dt = dt_max) moves
/// every fluid particle g dt^2 = 2.4525 d0 at d0 = 10 mm. On 1 rank too (no halo there,
/// but 1 and N ranks must run the same steps).
#[test]
fn a_step_that_outruns_the_halo_stops_the_run() {
    let text = case_with("hydrostatic.toml", "chl", true)
        .replace("d0 = 0.005", "d0 = 0.01")
        .replace("dt_max = 1e-4", "dt_max = 0.05");
    assert!(text.contains("dt_max = 0.05") && text.contains("d0 = 0.01 "));
    let dir = scratch_dir("outran-halo-1-rank");
    let case = write_case(&dir, "case.toml", &text);
    let out_str = dir.join("out").display().to_string();
    let one_rank = common::mpirun(
        1,
        &["run", &case, "--out", &out_str, "--quiet"],
        Duration::from_secs(300),
    );
    assert_eq!(one_rank.code, Some(4), "{}", one_rank.describe());
    assert!(
        one_rank.stderr.contains("step 1,") && one_rank.stderr.contains("past the halo's bound"),
        "{}",
        one_rank.describe()
    );
    let (finished, out) = run_to_failure("outran-halo", &text);
    let moved: f64 = finished
        .stderr
        .split("a particle moved ")
        .nth(1)
        .and_then(|rest| rest.split(" d0").next())
        .and_then(|number| number.parse().ok())
        .unwrap_or_else(|| panic!("no displacement named: {}", finished.describe()));
    let exact = 9.81 * 0.05f64.powi(2) / 0.01;
    assert!((moved - exact).abs() < 1e-3, "{moved} d0 against {exact}");
    assert!(
        finished.stderr.contains("step 1,") && finished.stderr.contains("past the halo's bound"),
        "{}",
        finished.describe()
    );
    assert_dumped_without_summary(&out, 2);
}
