//! `chlmps check`: parse and validate a case, build its initial state, print a summary.
//! Needs neither MPI nor PETSc.

use super::Failure;
use crate::case::{Case, Geometry};
use crate::operators::LaplacianScheme;
use crate::particles::ParticleKind;
use crate::scenarios::diffusion;
use std::collections::BTreeMap;
use std::path::Path;

/// Counts of particles by kind, in a fixed order.
fn count_kinds(kinds: &[ParticleKind]) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    for kind in kinds {
        *counts
            .entry(format!("{kind:?}").to_lowercase())
            .or_insert(0) += 1;
    }
    counts
}

/// The solver a matrix of `scheme` gets before any option overrides it.
fn default_solver(symmetric: bool) -> String {
    let defaults = crate::petsc::KrylovDefaults::for_poisson(symmetric);
    format!(
        "{} + {}/{} (rtol {:e}), prefix ppe_",
        defaults.ksp_type,
        defaults.pc_type,
        defaults.hypre_type.unwrap_or("-"),
        defaults.rtol
    )
}

pub fn check(path: &Path) -> Result<(), Failure> {
    let case = Case::load(path).map_err(|e| Failure::Input(e.to_string()))?;
    println!("{}: valid", path.display());
    for line in case.summary_lines() {
        println!("  {line}");
    }
    match &case.geometry {
        Geometry::GridPoisson(grid) => {
            let m = grid.cells as usize - 1;
            println!("  unknowns: {}", m * m);
            println!("  solver: {}", default_solver(true));
        }
        Geometry::UnitSquare(square) => {
            let lattice = diffusion::build_lattice(square);
            let counts = count_kinds(&lattice.particles.kind);
            println!(
                "  initial particles: {} ({counts:?}), unknowns {}",
                lattice.particles.len(),
                lattice.unknowns
            );
            let scheme: LaplacianScheme = case.scheme.laplacian;
            println!("  solver: {}", default_solver(scheme.is_symmetric()));
        }
        Geometry::Tank(_)
        | Geometry::Jet(_)
        | Geometry::DamBreak(_)
        | Geometry::EllipticalDrop(_) => {
            let initial = crate::geometry::build_initial(&case).map_err(Failure::Input)?;
            for line in crate::geometry::summary::check_lines(&case, &initial) {
                println!("  {line}");
            }
            let scheme: LaplacianScheme = case.scheme.laplacian;
            println!("  solver: {}", default_solver(scheme.is_symmetric()));
        }
    }
    if !case.petsc.options.trim().is_empty() {
        println!("  case-file PETSc options: {}", case.petsc.options.trim());
    }
    Ok(())
}
