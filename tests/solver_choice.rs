//! The Krylov method follows the pressure matrix's symmetry: CG for HL's symmetric matrix,
//! GMRES once the dummies stand in for their wall particle's unknown
//! (`dummy_pressure = "nearest-wall"`), which makes even HL's matrix non-symmetric (until
//! 2026-12-20 CG was handed that matrix), and GMRES for CHL. Read from the summary of a
//! short run, the solver that actually ran, and from `chlmps check`, which reports the same
//! defaults before any run (both from `scenarios::pressure_solver_defaults`).

mod common;

use common::{chlmps, mpirun, read_summary, scratch_dir, write_case};
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(120);

/// The ksp type that ran for the tank at rest (d0 = 20 mm, three steps) with `laplacian` and
/// `dummy_pressure`.
fn ksp_type(laplacian: &str, dummy_pressure: &str) -> String {
    let scheme = format!("laplacian = \"{laplacian}\"");
    let wall_model = format!("gradient = \"gc\"\ndummy_pressure = \"{dummy_pressure}\"");
    let text = common::edited_case(
        "hydrostatic.toml",
        &[
            ("d0 = 0.005 ", "d0 = 0.02 "),
            ("laplacian = \"chl\"", &scheme),
            ("gradient = \"gc\"", &wall_model),
            ("snapshots = true", "snapshots = false"),
        ],
    );
    let tag = format!("solver-{laplacian}-{dummy_pressure}");
    let dir = scratch_dir(&tag);
    let case = write_case(&dir, "case.toml", &text);
    let out = dir.join("out");
    let out_str = out.display().to_string();
    let args = [
        "run",
        &case,
        "--out",
        &out_str,
        "--quiet",
        "--max-steps",
        "3",
    ];
    let finished = mpirun(2, &args, LIMIT);
    assert_eq!(finished.code, Some(0), "{tag}: {}", finished.describe());
    let ran = read_summary(&out)["solver"]["ksp_type"]
        .as_str()
        .expect("solver.ksp_type")
        .to_string();
    let checked = chlmps(&["check", &case], LIMIT);
    assert_eq!(checked.code, Some(0), "{tag}: {}", checked.describe());
    let reported = format!("  solver: {ran} + hypre/boomeramg");
    assert!(
        checked
            .stdout
            .lines()
            .any(|line| line.starts_with(&reported)),
        "{tag}: chlmps check should report {reported:?}:\n{}",
        checked.stdout
    );
    ran
}

#[test]
fn the_krylov_method_follows_the_pressure_matrix_symmetry() {
    assert_eq!(ksp_type("hl", "none"), "cg");
    assert_eq!(ksp_type("hl", "nearest-wall"), "gmres");
    assert_eq!(ksp_type("mps", "nearest-wall"), "gmres");
    assert_eq!(ksp_type("chl", "none"), "gmres");
}
