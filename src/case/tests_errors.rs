//! Every class of bad input gives one message naming file, line, column, field and reason.

use std::path::Path;

use super::*;

/// A valid tank case; the tests below change one line of it (1-based line numbers).
const BASE: &str = r#"[case]
name = "x"

[geometry]
kind = "tank"
length = 0.6
water_depth = 0.1
height = 0.2

[particles]
d0 = 0.01

[time]
end = 0.4
dt_max = 2e-5

[[probes]]
name = "A"
position = [0.3, 0.0]
quantity = "pressure"

[[probes]]
name = "B"
position = [0.3, 0.05]
quantity = "pnd-ratio"
"#;

const FILE: &str = "cases/x.toml";

/// BASE with line `line` (1-based) replaced by `text` (which may hold several lines).
fn with_line(line: usize, text: &str) -> String {
    let mut lines: Vec<&str> = BASE.lines().collect();
    lines[line - 1] = text;
    lines.join("\n") + "\n"
}

fn error_of(text: &str) -> CaseError {
    match Case::from_str(text, Path::new(FILE)) {
        Ok(case) => panic!("accepted a bad case:\n{text}\n{case:?}"),
        Err(error) => error,
    }
}

/// Every message of `error`, one per problem.
fn issue_lines(error: &CaseError) -> Vec<String> {
    error
        .issues()
        .iter()
        .map(|issue| issue.to_string())
        .collect()
}

/// The first message for `text`.
fn message(text: &str) -> String {
    error_of(text).first().to_string()
}

#[test]
fn the_base_case_is_valid() {
    let case = Case::from_str(BASE, Path::new(FILE)).unwrap();
    assert_eq!(case.particles.d0, Some(0.01));
    assert_eq!(case.physics.density, 1000.0);
    assert_eq!(case.scheme.surface_pnd_ratio, 0.97);
}

#[test]
fn unknown_field() {
    assert_eq!(
        message(&with_line(11, "d0 = 0.01\nspacing = 0.01")),
        "cases/x.toml:12:1: particles.spacing: unknown field, expected `d0` or `re_over_d0`"
    );
    // Inside the internally tagged [geometry] table.
    let text = message(&with_line(8, "heigth = 0.2"));
    assert!(
        text.starts_with("cases/x.toml:8:1: geometry.heigth: unknown field, expected "),
        "{text}"
    );
    // An unknown section.
    let text = message(&with_line(10, "[partcles]"));
    assert!(
        text.starts_with("cases/x.toml:10:2: partcles: unknown field, expected "),
        "{text}"
    );
    // In an inline table of the second probe.
    let text = message(&with_line(24, "position = [0.3, 0.05]\ncolour = \"red\""));
    assert!(
        text.starts_with("cases/x.toml:25:1: probes[1].colour: unknown field"),
        "{text}"
    );
    assert_eq!(
        error_of(&with_line(8, "heigth = 0.2")).kind(),
        CaseErrorKind::Schema
    );
}

#[test]
fn wrong_type() {
    assert_eq!(
        message(&with_line(11, "d0 = \"small\"")),
        "cases/x.toml:11:6: particles.d0: invalid type: string \"small\", expected f64"
    );
    assert_eq!(
        message(&with_line(7, "water_depth = true")),
        "cases/x.toml:7:15: geometry.water_depth: invalid type: boolean `true`, expected f64"
    );
    assert_eq!(
        message(&with_line(24, "position = [0.3]")),
        "cases/x.toml:24:12: probes[1].position: invalid length 1, expected an array of length 2"
    );
    assert_eq!(
        message(&with_line(24, "position = [0.3, 0.0, 0.1]")),
        "cases/x.toml:24:12: probes[1].position: invalid length 3, expected an array of length 2"
    );
    let gravity = "[physics]\ngravity = { kind = \"sinusoidal\", delta = \"big\", period = 0.01 }";
    let text = message(&format!("{BASE}{gravity}\n"));
    assert_eq!(
        text,
        "cases/x.toml:27:42: physics.gravity.delta: invalid type: string \"big\", expected f64"
    );
}

#[test]
fn missing_required_field() {
    assert_eq!(
        message(&with_line(7, "")),
        "cases/x.toml:4:1: geometry.water_depth: required field is missing"
    );
    assert_eq!(
        message(&with_line(2, "")),
        "cases/x.toml:1:1: case.name: required field is missing"
    );
    let geometry = "[geometry]\nkind = \"tank\"\nlength = 0.6\nwater_depth = 0.1\nheight = 0.2\n";
    let text = message(&BASE.replace(geometry, ""));
    assert_eq!(
        text,
        "cases/x.toml:1:1: geometry: required field is missing"
    );
    assert_eq!(
        message(&with_line(20, "")),
        "cases/x.toml:17:1: probes[0].quantity: required field is missing"
    );
}

#[test]
fn negative_or_zero_d0() {
    let error = error_of(&with_line(11, "d0 = -0.01"));
    assert_eq!(error.kind(), CaseErrorKind::Invalid);
    assert_eq!(
        error.first().to_string(),
        "cases/x.toml:11:6: particles.d0: must be > 0, got -0.01"
    );
    assert_eq!(
        message(&with_line(11, "d0 = -2e-5")),
        "cases/x.toml:11:6: particles.d0: must be > 0, got -2e-5"
    );
    assert_eq!(
        message(&with_line(11, "d0 = 0.0")),
        "cases/x.toml:11:6: particles.d0: must be > 0, got 0"
    );
    assert_eq!(
        message(&with_line(11, "re_over_d0 = 2.4")),
        "cases/x.toml:10:1: particles.d0: is required for geometry kind \"tank\""
    );
}

#[test]
fn a_sway_needs_a_positive_amplitude_and_period_and_a_tank() {
    let sway = "[physics]\nexcitation = { kind = \"sway\", amplitude = -0.01, period = 1.3 }";
    assert_eq!(
        message(&format!("{BASE}{sway}\n")),
        "cases/x.toml:27:43: physics.excitation.amplitude: must be > 0, got -0.01"
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/jet-coarse.toml");
    let jet = std::fs::read_to_string(path)
        .expect("cases/jet-coarse.toml")
        .replace(
            "gravity = { kind = \"none\" }",
            "gravity = { kind = \"none\" }\nexcitation = { kind = \"sway\", amplitude = 0.01, period = 1.3 }",
        );
    let text = message(&jet);
    assert!(
        text.contains(
            "physics.excitation: only a tank or a dam break can sway, not geometry kind \"jet\""
        ),
        "{text}"
    );
}

#[test]
fn a_wave_gauge_takes_its_two_samplings_only() {
    assert_eq!(
        message(&with_line(25, "quantity = \"surface-height\"\nsampling = \"nearest-wall\"")),
        "cases/x.toml:26:12: probes[1].sampling: a \"surface-height\" gauge reads the top particle (\"nearest-fluid\", the default) or the kernel-smoothed surface (\"kernel-average\")"
    );
}

#[test]
fn too_few_wall_layers_for_the_support_name_both_fields_and_the_counts() {
    assert_eq!(
        message(&with_line(11, "d0 = 0.01\nre_over_d0 = 24")),
        "cases/x.toml:4:1: geometry.dummy_layers: wall_layers + dummy_layers must be >= \
         floor(re/d0) = 24 (particles.re_over_d0 = 24) so that fluid next to a wall has full \
         support, got 1 + 2 = 3"
    );
}

#[test]
fn probe_outside_the_domain() {
    assert_eq!(
        message(&with_line(24, "position = [0.7, 0.05]")),
        "cases/x.toml:24:12: probes[1].position: [0.7, 0.05] is outside the tank domain [0, 0.6] x [0, 0.2]"
    );
}

#[test]
fn missing_file() {
    let error = Case::load(Path::new("cases/does-not-exist.toml")).unwrap_err();
    assert_eq!(error.kind(), CaseErrorKind::Read);
    assert_eq!(
        error.to_string(),
        "cases/does-not-exist.toml: cannot read case file: No such file or directory"
    );
    assert_eq!(error.exit_code(), 2);
}

#[test]
fn duplicate_probe_name() {
    assert_eq!(
        message(&with_line(23, "name = \"A\"")),
        "cases/x.toml:23:8: probes[1].name: duplicate probe name \"A\" (first used by probes[0])"
    );
    assert_eq!(
        message(&with_line(23, "name = \"\"")),
        "cases/x.toml:23:8: probes[1].name: must not be empty"
    );
}

#[test]
fn bad_enum_value() {
    assert_eq!(
        message(&with_line(25, "quantity = \"presure\"")),
        "cases/x.toml:25:12: probes[1].quantity: unknown variant `presure`, expected one of `pressure`, `pnd-ratio`, `velocity`, `surface-height`, `scalar`"
    );
    assert_eq!(
        message(&with_line(5, "kind = \"tonk\"")),
        "cases/x.toml:5:8: geometry.kind: unknown variant `tonk`, expected one of `tank`, `jet`, `dam-break`, `elliptical-drop`, `unit-square`, `grid-poisson`"
    );
    let text = message(&format!("{BASE}[scheme]\nlaplacian = \"chl2\"\n"));
    assert!(
        text.starts_with("cases/x.toml:27:13: scheme.laplacian: unknown variant `chl2`"),
        "{text}"
    );
}

#[test]
fn syntax_error() {
    let error = error_of(&with_line(11, "d0 = = 0.01"));
    assert_eq!(error.kind(), CaseErrorKind::Syntax);
    assert!(error.to_string().starts_with("cases/x.toml:11:"), "{error}");
    assert!(error.to_string().contains("invalid TOML"), "{error}");
}

#[test]
fn a_duplicate_key_is_named_with_the_line_that_first_set_it() {
    let error = error_of(&with_line(11, "d0 = 0.01\nd0 = 0.02"));
    assert_eq!(error.kind(), CaseErrorKind::Syntax);
    assert_eq!(
        error.first().to_string(),
        "cases/x.toml:12:1: particles.d0: invalid TOML: duplicate key, first set on line 11"
    );
    assert_eq!(
        message(&with_line(24, "name = \"C\"")),
        "cases/x.toml:24:1: probes[1].name: invalid TOML: duplicate key, first set on line 23"
    );
    assert_eq!(
        message(&with_line(10, "[case]")),
        "cases/x.toml:10:2: case: invalid TOML: duplicate key, first set on line 1"
    );
    assert_eq!(
        message(&with_line(
            16,
            "[physics]\ngravity.kind = \"none\"\ngravity.kind = \"none\""
        )),
        "cases/x.toml:18:9: physics.gravity.kind: invalid TOML: duplicate key, first set on line 17"
    );
    // inside an inline table, on one line or over several (TOML 1.1)
    assert_eq!(
        message(&with_line(
            16,
            "[physics]\ngravity = { kind = \"none\", kind = \"none\" }"
        )),
        "cases/x.toml:17:28: physics.gravity.kind: invalid TOML: duplicate key, first set on line 17"
    );
    assert_eq!(
        message(&with_line(
            16,
            "[physics]\ngravity = {\n  kind = \"none\",\n  kind = \"none\"\n}"
        )),
        "cases/x.toml:19:3: physics.gravity.kind: invalid TOML: duplicate key, first set on line 18"
    );
}

#[test]
fn a_duplicate_key_is_named_as_toml_reads_the_text_around_it() {
    // a `[[probes]]` header with a comment or spaces still opens the next element
    let text = with_line(22, "[[ probes ]] # the second probe");
    let text = text.replace(
        "quantity = \"pnd-ratio\"\n",
        "quantity = \"pnd-ratio\"\nname = \"C\"\n",
    );
    assert_eq!(
        message(&text),
        "cases/x.toml:26:1: probes[1].name: invalid TOML: duplicate key, first set on line 23"
    );
    // a header-like line inside a multi-line string is not a header
    assert_eq!(
        message(&with_line(
            2,
            "name = \"x\"\ndescription = \"\"\"\n[physics]\n\"\"\"\nname = \"y\""
        )),
        "cases/x.toml:6:1: case.name: invalid TOML: duplicate key, first set on line 2"
    );
    // a quoted key and a quoted header name are named without their quotes
    assert_eq!(
        message(&with_line(11, "d0 = 0.01\n\"d0\" = 0.02")),
        "cases/x.toml:12:1: particles.d0: invalid TOML: duplicate key, first set on line 11"
    );
    assert_eq!(
        message(&with_line(10, "[\"case\"]")),
        "cases/x.toml:10:2: case: invalid TOML: duplicate key, first set on line 1"
    );
}

#[test]
fn inconsistent_geometry_and_ranges() {
    assert_eq!(
        message(&with_line(7, "water_depth = 0.3")),
        "cases/x.toml:7:15: geometry.water_depth: must be <= geometry.height = 0.2, got 0.3"
    );
    assert_eq!(
        message(&with_line(6, "length = 0.605")),
        "cases/x.toml:6:10: geometry.length: must be a whole number of particle spacings d0 = 0.01, got 0.605 = 60.5000 d0"
    );
    assert_eq!(
        message(&with_line(15, "dt_max = 2e-5\ncourant = 1.5")),
        "cases/x.toml:16:11: time.courant: must be in (0, 0.5): a step moves the fastest \
         particle courant d0 (eq. 28), and each may move less than d0 / 2 (the halo's bound), \
         got 1.5"
    );
    // 0.5 itself is refused (a Courant-limited step moves the fastest particle d0 / 2 before
    // any acceleration)
    assert!(message(&with_line(15, "dt_max = 2e-5\ncourant = 0.5"))
        .contains("time.courant: must be in (0, 0.5)"));
    let disorder = "[initial]\ndisorder = { amplitude_over_d0 = 0.5 }";
    assert_eq!(
        message(&format!("{BASE}{disorder}\n")),
        "cases/x.toml:27:34: initial.disorder.amplitude_over_d0: must be in [0, 0.5), got 0.5"
    );
    // A check on a field the file does not write points at its nearest written ancestor.
    let exponential = "[physics]\ngravity = { kind = \"exponential\", delta = 0.5, period = 0.01, epsilon = 0.015 }";
    assert_eq!(
        message(&format!("{BASE}{exponential}\n")),
        "cases/x.toml:27:43: physics.gravity.delta: |delta| exp(epsilon pi end/T) = 3.2930 must be < 2 so that g_d stays downwards until time.end"
    );
    let collision = "[scheme.collision]\nrestitution = 1.5";
    assert_eq!(
        message(&format!("{BASE}{collision}\n")),
        "cases/x.toml:27:15: scheme.collision.restitution: must be in [0, 1], got 1.5"
    );
    let shifting = "[scheme.shifting]\nmax_shift_over_d0 = 0.8";
    assert_eq!(
        message(&format!("{BASE}{shifting}\n")),
        "cases/x.toml:27:21: scheme.shifting.max_shift_over_d0: must be in (0, 0.5], got 0.8"
    );
    let shifting = "[scheme.shifting]\ncoefficient = 0.0";
    assert_eq!(
        message(&format!("{BASE}{shifting}\n")),
        "cases/x.toml:27:15: scheme.shifting.coefficient: must be > 0, got 0"
    );
    let divergence = "[scheme]\nhs = false\nhs_divergence = \"corrected-velocity\"";
    assert_eq!(
        message(&format!("{BASE}{divergence}\n")),
        "cases/x.toml:28:17: scheme.hs_divergence: reads div u* for the HS source, so it needs \
         `hs = true` (without HS the source is the standard PND deviation, which has no \
         divergence to read)"
    );
    let snapshots = "[output]\nsnapshots = true";
    assert_eq!(
        message(&format!("{BASE}{snapshots}\n")),
        "cases/x.toml:27:13: output.snapshots: needs output.interval > 0 (0 means no output)"
    );
}

#[test]
fn missing_section_and_unused_section() {
    let without_time = BASE.replace("[time]\nend = 0.4\ndt_max = 2e-5\n", "");
    assert_eq!(
        message(&without_time),
        "cases/x.toml: time: section [time] is required for geometry kind \"tank\""
    );
    let square = "[case]\nname = \"s\"\n[geometry]\nkind = \"unit-square\"\ndivisions = 10\n[time]\nend = 1.0\ndt_max = 0.1\n[physics]\ndensity = 1.0\n";
    assert_eq!(
        message(square),
        "cases/x.toml:9:1: physics: section [physics] is not used by geometry kind \"unit-square\"; remove it"
    );
    let grid = "[case]\nname = \"p\"\n[geometry]\nkind = \"grid-poisson\"\ncells = 8\n[time]\nend = 1.0\ndt_max = 0.1\n";
    assert_eq!(
        message(grid),
        "cases/x.toml:6:1: time: section [time] is not used by geometry kind \"grid-poisson\"; remove it"
    );
}

#[test]
fn snapshots_and_checkpoints_are_refused_where_no_flow_writes_them() {
    let square = "[case]\nname = \"s\"\n[geometry]\nkind = \"unit-square\"\ndivisions = 10\n[time]\nend = 1.0\ndt_max = 0.1\n[output]\ninterval = 0.1\nsnapshots = true\ncheckpoint_steps = 5\n";
    assert_eq!(
        issue_lines(&error_of(square)),
        [
            "cases/x.toml:11:13: output.snapshots: snapshots = true applies to flow cases only (tank, jet, dam-break, elliptical-drop), not to geometry kind \"unit-square\"",
            "cases/x.toml:12:20: output.checkpoint_steps: a checkpoint applies to flow cases only (tank, jet, dam-break, elliptical-drop), not to geometry kind \"unit-square\"",
        ]
    );
    // the interval alone (it sets when snapshots are written) is refused too
    let interval = square.replace("snapshots = true\ncheckpoint_steps = 5\n", "");
    assert_eq!(
        issue_lines(&error_of(&interval)),
        ["cases/x.toml:10:12: output.interval: the snapshot interval applies to flow cases only (tank, jet, dam-break, elliptical-drop), not to geometry kind \"unit-square\""]
    );
    // The tank takes both.
    let tank = format!("{BASE}[output]\ninterval = 0.1\nsnapshots = true\ncheckpoint_steps = 5\n");
    assert!(Case::from_str(&tank, Path::new(FILE)).is_ok());
}

#[test]
fn all_problems_are_collected_in_document_order() {
    let text = with_line(11, "d0 = -0.01").replace("name = \"B\"", "name = \"A\"");
    let error = error_of(&text);
    let lines = issue_lines(&error);
    assert_eq!(
        lines,
        [
            "cases/x.toml:11:6: particles.d0: must be > 0, got -0.01",
            "cases/x.toml:23:8: probes[1].name: duplicate probe name \"A\" (first used by probes[0])",
        ]
    );
    assert_eq!(error.to_string(), lines.join("\n"));
    assert_eq!(error.first().field.as_deref(), Some("particles.d0"));
    assert_eq!(
        error.first().location,
        Some(Location {
            line: 11,
            column: 6
        })
    );
}

#[test]
fn steady_mode_and_a_jet_too_close_to_its_plate_are_refused() {
    // only the diffusion march stops at a steady state: a tank would run to time.end anyway
    assert_eq!(
        message(&with_line(15, "dt_max = 2e-5\nmode = \"steady\"")),
        "cases/x.toml:16:8: time.mode: \"steady\" applies to the diffusion problem (geometry \
         kind \"unit-square\") only; a \"tank\" run ends at time.end: use \"transient\""
    );
    let jet = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/jet-coarse.toml"),
    )
    .unwrap();
    let from = "plate_distance = 0.5 ";
    assert_eq!(jet.matches(from).count(), 1);
    // d0 = 10 mm, re = 2.4 d0: the inflow's lowest row and the plate's top row are D + d0
    // apart, and no support may reach both, so D > 2 re - d0 = 38 mm
    let too_close = jet.replace(from, "plate_distance = 0.038 ");
    assert!(message(&too_close).contains(
        "geometry.plate_distance: must be > 2 re - d0 = 0.038 (no particle's support may reach \
         both the inflow and the plate), got 0.038"
    ));
    let clear = jet.replace(from, "plate_distance = 0.039 ");
    assert!(Case::from_str(&clear, Path::new(FILE)).is_ok());
}
