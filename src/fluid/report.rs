//! What a projection step reports: its failure ([`StepFailure`]) or what it did
//! ([`StepReport`]: the KSP's report, the unknowns, the fallbacks and the shifting's limits).

use crate::petsc::{self, SolveReport};
use serde::Serialize;

/// Why a step could not be completed.
#[derive(Debug)]
pub enum StepFailure {
    Petsc(petsc::Error),
    /// A particle position became NaN or infinite.
    NonFinite(String),
    /// A particle moved too far in the explicit update for the halo built at the step's
    /// start to hold its new neighbours.
    OutranHalo(String),
}

impl From<petsc::Error> for StepFailure {
    fn from(error: petsc::Error) -> Self {
        StepFailure::Petsc(error)
    }
}

impl std::fmt::Display for StepFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepFailure::Petsc(error) => write!(f, "{error}"),
            StepFailure::NonFinite(what) | StepFailure::OutranHalo(what) => f.write_str(what),
        }
    }
}

/// What one step did.
#[derive(Clone, Debug, Serialize)]
pub struct StepReport {
    pub ksp: SolveReport,
    pub unknowns: usize,
    pub surface_particles: usize,
    /// Owned particles whose C_i fell back to the lattice value C0.
    pub corrective_fallbacks: usize,
    /// Owned fluid particles whose GC gradient fell back to the MPS gradient.
    pub gradient_fallbacks: usize,
    /// Owned unknowns (fluid, wall, inflow off the surface) whose corrected divergence
    /// (`hs_divergence = "corrected-velocity"`) fell back to the MPS divergence in the HS
    /// source; 0 with the PND rate.
    pub divergence_fallbacks: usize,
    /// Owned fluid particles whose shift was scaled back to the per-step limit.
    pub shifts_limited: usize,
    /// Largest shift of the step (m); 0 without shifting.
    pub max_shift: f64,
}
