//! CHL's C_i over the Laplacian row's own support (`correction_support = "truncated"`) counts
//! the dummies that stand in for a wall particle (`dummy_pressure = "nearest-wall"`): the row
//! holds them, so its correction must see them. In the tank at rest every dummy within re of
//! an unknown has a wall particle within re, so the row's support is the full one and the run
//! is the `with-dummies` run (probes.csv identical to its 9 digits; until 2026-12-20 the
//! truncated C_i left those dummies out, and the two runs differed from the first step).
//! Without the mirror wall the dummies are in no row, and the two supports must differ.

mod common;

use common::{mpirun, scratch_dir, write_case};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(300);

/// probes.csv of the tank at rest (d0 = 10 mm, to t = 0.05 s, 2 ranks) with `dummy_pressure`
/// and `correction_support`.
fn tank_probes(dummy_pressure: &str, correction_support: &str) -> String {
    let wall_model = format!(
        "gradient = \"gc\"\ndummy_pressure = \"{dummy_pressure}\"\n\
         correction_support = \"{correction_support}\""
    );
    let text = common::edited_case(
        "hydrostatic.toml",
        &[
            ("d0 = 0.005 ", "d0 = 0.01 "),
            ("end = 0.5 ", "end = 0.05 "),
            ("gradient = \"gc\"", &wall_model),
            ("snapshots = true", "snapshots = false"),
        ],
    );
    let dir = scratch_dir(&format!(
        "correction-support-{dummy_pressure}-{correction_support}"
    ));
    let case = write_case(&dir, "case.toml", &text);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let finished = mpirun(2, &["run", &case, "--out", &out_str, "--quiet"], LIMIT);
    assert_eq!(finished.code, Some(0), "{}", finished.describe());
    std::fs::read_to_string(out.join("probes.csv")).expect("probes.csv")
}

#[test]
fn the_truncated_support_holds_the_dummies_that_stand_in_for_walls() {
    let full = tank_probes("nearest-wall", "with-dummies");
    let truncated = tank_probes("nearest-wall", "truncated");
    assert!(full.lines().count() > 5, "{full}");
    assert_eq!(truncated, full, "the row's support is the full one here");
}

#[test]
fn without_the_mirror_wall_the_truncated_support_leaves_the_dummies_out() {
    let full = tank_probes("none", "with-dummies");
    let truncated = tank_probes("none", "truncated");
    assert!(full.lines().count() > 5, "{full}");
    assert_ne!(truncated, full, "the wall rows' C_i differ");
}
