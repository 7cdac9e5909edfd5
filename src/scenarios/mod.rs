//! The problems a case file can describe, each building its own data and running its own loop.
pub mod dambreak_front;
pub mod diffusion;
pub mod diffusion_exact;
pub mod elliptical_drop;
pub mod flow;
mod flow_clock;
pub mod flow_meter;
pub mod flow_probes;
pub mod flow_result;
pub mod grid_poisson;
pub mod sloshing;
pub mod step_failure;

use crate::case::{Case, Geometry};
use crate::petsc::KrylovDefaults;

/// The code defaults of a case's pressure solver, before any PETSc option overrides them: the
/// one place they are worked out, for the solver that runs (`chlmps run`'s scenarios), the
/// options check made before anything is written, and `chlmps check`'s summary.
///
/// CG + BoomerAMG where the matrix is symmetric, GMRES + BoomerAMG where it is not
/// ([`KrylovDefaults::for_poisson`]): the grid Poisson problem's 5-point matrix is; the
/// diffusion lattice's is when its Laplacian is ([`crate::operators::LaplacianScheme`]; the
/// steady solves of the other schemes choose for their own); a flow case's is when its
/// Laplacian is and no dummy particle carries its wall particle's pressure
/// ([`crate::case::pressure_matrix_is_symmetric`]).
pub fn pressure_solver_defaults(case: &Case) -> KrylovDefaults {
    let symmetric = match &case.geometry {
        Geometry::GridPoisson(_) => true,
        Geometry::UnitSquare(_) => case.scheme.laplacian.is_symmetric(),
        Geometry::Tank(_)
        | Geometry::Jet(_)
        | Geometry::DamBreak(_)
        | Geometry::EllipticalDrop(_) => case.scheme.pressure_matrix_is_symmetric(),
    };
    KrylovDefaults::for_poisson(symmetric)
}
