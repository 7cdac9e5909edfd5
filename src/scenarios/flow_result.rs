//! What a flow run found ([`FlowResult`], `summary.json`'s `results`), or why it stopped
//! early ([`FlowFailure`]).
use super::dambreak_front::DamBreakFigures;
use super::elliptical_drop::DropFigures;
use super::flow_meter::{PeakMemory, StepTiming};
use super::flow_probes::ProbeStatistics;
use crate::boundary::ParticleLedger;
use crate::domain::DomainReport;
use serde::Serialize;

/// Why a flow run stopped early.
#[derive(Debug)]
pub enum FlowFailure {
    /// Bad set-up (e.g. the geometry cannot be built).
    Input(String),
    /// Blow-up or a diverged solve: step, time, reason, and where the dump went.
    Diverged(String),
    Petsc(crate::petsc::Error),
    Io(String),
}

/// What a flow run found.
#[derive(Clone, Debug, Serialize)]
pub struct FlowResult {
    pub scheme: String,
    pub particles: usize,
    /// Fluid particles at the end (a jet starts with none).
    pub fluid_particles: usize,
    pub steps: usize,
    pub simulated_time: f64,
    pub max_speed: f64,
    pub probes: Vec<ProbeStatistics>,
    pub corrective_fallbacks: usize,
    pub gradient_fallbacks: usize,
    /// PPE rows (particle-steps) whose HS source read the MPS divergence where the corrected
    /// one was asked for (`hs_divergence = "corrected-velocity"`); 0 with the PND rate.
    pub divergence_fallbacks: usize,
    /// Particle shifting: particle-steps whose shift hit the per-step limit, and the largest
    /// shift of the run over d0 (both 0 without `[scheme.shifting]`).
    pub shifts_limited: usize,
    pub max_shift_over_d0: f64,
    /// Whether every fluid particle stayed inside the tank, or above a jet's plate (checked
    /// every step).
    pub all_inside: bool,
    /// Jets: particles created by the inflow and removed by the outflow.
    pub open_boundaries: Option<ParticleLedger>,
    /// The decomposition: particles per rank, balancing, time in migration and halo.
    pub domain: DomainReport,
    /// The checkpoint this run started from, and its step (`None`: from t = 0).
    pub restarted_from: Option<String>,
    pub restart_step: Option<usize>,
    /// The signal that stopped the run early (`None`: it reached its end).
    pub interrupted_by: Option<String>,
    /// The last checkpoint written, if any, and its step.
    pub checkpoint: Option<String>,
    pub checkpoint_step: Option<usize>,
    /// Snapshots written (PVD entries, restarts included).
    pub snapshots: usize,
    /// Whether `--max-steps` stopped the run before `time.end`.
    pub stopped_at_step_limit: bool,
    /// The last steps timed, and the peak memory ([`super::flow_meter`]).
    pub step_timing: StepTiming,
    pub peak_memory: PeakMemory,
    /// Dam breaks: the front and column height against Martin & Moyce (1952).
    pub dam_break: Option<DamBreakFigures>,
    /// Elliptical drops: the semi-axes and pressure against the exact solution.
    pub elliptical_drop: Option<DropFigures>,
}
