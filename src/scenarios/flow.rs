//! The time loop of the free-surface flow cases (tanks and jets): dt from eq. 28, projection
//! steps, probes, the open boundaries of the jets, blow-up checks, progress.
//!
//! A run stops with [`FlowFailure`] (and a state dump) when a position, velocity or pressure
//! becomes NaN or infinite, when a fluid particle leaves through a wall (a tank's: further
//! than d0/2 beyond the inner box, i.e. past the first wall layer's centres; a jet's plate:
//! below its wall row's centres within its span,
//! [`crate::boundary::Outflow::through_plate`]), or when the
//! pressure solve diverges.
//!
//! Jets: after every step (and after the probes have read it) the inflow releases and
//! creates its rows and the outflow removes the fluid past the plate's ends
//! ([`crate::boundary`]); the summary reports the particle count ([`ParticleLedger`]).

use super::dambreak_front::{DamBreakFigures, DamBreakFront};
use super::flow_meter::{peak_memory, PeakMemory, RunLimits, StepMeter, StepTiming};
use super::flow_probes::{
    analytic_pressure, probe_statistics, write_probe_csv, ProbeSeries, ProbeStatistics,
};
use crate::boundary::{OpenBoundaries, ParticleLedger};
use crate::case::{Case, ProbeSampling};
use crate::domain::{Domain, DomainReport, MpiDomain, Start};
use crate::fluid::{FluidModel, ProjectionStep, StepFailure};
use crate::geometry::build_initial;
use crate::output::dump::{write_dump, write_particles_csv};
use crate::output::probes::sample;
use crate::output::progress::{Progress, StepFigures};
use crate::particles::{ParticleKind, Particles};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::Serialize;
use std::path::Path;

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
    /// Whether `--max-steps` stopped the run before `time.end`.
    pub stopped_at_step_limit: bool,
    /// The last steps timed, and the peak memory ([`super::flow_meter`]).
    pub step_timing: StepTiming,
    pub peak_memory: PeakMemory,
    /// Dam breaks: the front and column height against Martin & Moyce (1952).
    pub dam_break: Option<DamBreakFigures>,
}

/// The first owned fluid particle that left through a wall, and the wall.
fn escaped(
    case: &Case,
    open: Option<&OpenBoundaries>,
    particles: &Particles,
    d0: f64,
) -> Option<(usize, &'static str)> {
    if let Some(open) = open {
        return open
            .outflow
            .through_plate(particles)
            .map(|i| (i, "the plate"));
    }
    let tank = case.geometry.as_tank()?;
    let margin = 0.5 * d0;
    (0..particles.n_owned)
        .find(|&i| {
            let r = particles.position[i];
            particles.kind[i] == ParticleKind::Fluid
                && (r.x < -margin || r.x > tank.length + margin || r.y < -margin)
        })
        .map(|i| (i, "a wall of the tank"))
}

/// Set (to anything): every particle starts on rank 0, for the balancing test.
pub const START_ON_RANK_ZERO: &str = "CHLMPS_START_ON_RANK_ZERO";
/// Set (to anything): rank 0 writes every particle at the end to `final-state.csv`, sorted
/// by global id (the 1-vs-N-ranks comparison reads it).
pub const FINAL_STATE: &str = "CHLMPS_FINAL_STATE";

/// Runs a tank, dam-break or jet case on `comm` and writes `probes.csv` (and a dam break's
/// `front.csv`) into `out_dir` (rank 0); `limits` may stop it after a number of steps.
// The case, the communicator, where to write, what to record, and how far to go.
#[allow(clippy::too_many_arguments)]
pub fn run(
    comm: &SimpleCommunicator,
    case: &Case,
    prefix: &str,
    out_dir: &Path,
    phases: &mut PhaseTimes,
    progress: &mut Progress,
    iterations: &mut Vec<i32>,
    limits: RunLimits,
) -> Result<(FlowResult, ProjectionStep), FlowFailure> {
    let initial = phases
        .time("setup", || build_initial(case))
        .map_err(FlowFailure::Input)?;
    let mut particles = initial.particles;
    // Every rank built the same particles; each keeps its slab. The imbalanced start is a
    // hook for the balancing test only.
    let mut domain = MpiDomain::new(comm);
    let start = if std::env::var_os(START_ON_RANK_ZERO).is_some() {
        Start::AllOnFirstRank
    } else {
        Start::Balanced
    };
    phases.time("halo_and_migration", || {
        domain.distribute(&mut particles, start)
    });
    // Fits read halo copies, which must then be at the positions of the end of the step.
    let probes_read_halo = comm.size() > 1
        && case.probes.iter().any(|p| {
            matches!(
                p.sampling,
                ProbeSampling::KernelAverage | ProbeSampling::LinearFit
            )
        });
    let model = FluidModel::from_case(case);
    let (d0, n0, kernel) = (model.d0, model.lattice.n0, model.kernel);
    let initial_count = domain.sum(particles.n_owned as f64).round() as usize;
    let mut open = OpenBoundaries::for_case(case, d0, kernel.re, initial_count);
    let scheme = model.scheme_name();
    let mut projection = ProjectionStep::new(comm, model, prefix).map_err(FlowFailure::Petsc)?;
    let time = case
        .time
        .as_ref()
        .expect("validated: flow cases have [time]");
    let mut series = ProbeSeries::new(case);
    let mut front = DamBreakFront::for_case(case, d0, kernel.re);
    let mut meter = StepMeter::new(limits.timed_steps);
    let (mut t, mut step, mut max_speed_run) = (0.0f64, 0usize, 0.0f64);
    let (mut corrective_fallbacks, mut gradient_fallbacks) = (0, 0);
    let (mut shifts_limited, mut max_shift) = (0, 0.0f64);
    let mut next_probe_time = 0.0;
    // Diagnostics: CHLMPS_DUMP_INTERVAL=<seconds> dumps the particles every so often.
    let dump_interval: Option<f64> = std::env::var("CHLMPS_DUMP_INTERVAL")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&v: &f64| v > 0.0);
    let mut next_dump_time = 0.0;
    let mut stopped_at_step_limit = false;
    while t < time.end * (1.0 - 1e-12) {
        if limits.max_steps.is_some_and(|max| step >= max) {
            stopped_at_step_limit = true;
            break;
        }
        meter.begin(phases);
        let max_speed = domain.max(
            (0..particles.n_owned)
                .map(|i| particles.velocity[i].norm())
                .fold(0.0, f64::max),
        );
        max_speed_run = max_speed_run.max(max_speed);
        let dt = projection.model.time_step(max_speed).min(time.end - t);
        let report = projection.step(comm, &mut particles, &mut domain, t, dt, phases);
        step += 1;
        let failure = match report {
            Ok(report) => {
                iterations.push(report.ksp.iterations);
                corrective_fallbacks += report.corrective_fallbacks;
                gradient_fallbacks += report.gradient_fallbacks;
                shifts_limited += report.shifts_limited;
                max_shift = max_shift.max(report.max_shift);
                progress.step(
                    &StepFigures {
                        step,
                        time: t + dt,
                        end_time: time.end,
                        dt,
                        ksp_iterations: report.ksp.iterations,
                        particles: domain.total_owned(),
                    },
                    false,
                );
                let non_finite = (0..particles.n_owned).find(|&i| {
                    !(particles.position[i].iter().all(|v| v.is_finite())
                        && particles.velocity[i].iter().all(|v| v.is_finite())
                        && particles.pressure[i].is_finite())
                });
                if let Some(i) = non_finite {
                    Some(format!(
                        "particle {} has a non-finite position, velocity or pressure",
                        particles.global_id[i]
                    ))
                } else {
                    escaped(case, open.as_ref(), &particles, d0).map(|(i, wall)| {
                        let r = particles.position[i];
                        format!(
                            "fluid particle {} left through {wall} at ({:.4}, {:.4})",
                            particles.global_id[i], r.x, r.y
                        )
                    })
                }
            }
            Err(StepFailure::Petsc(error)) => Some(error.to_string()),
            Err(StepFailure::NonFinite(what)) => Some(what),
        };
        // A blow-up seen by any rank stops every rank at the same step: each dumps its
        // particles, a rank that saw a reason prints it, and all return the same failure, so
        // that no rank is left waiting in the next collective call.
        if domain.any(failure.is_some()) {
            let dump_written = write_dump(out_dir, step, comm.rank(), &particles).is_ok();
            let dumps = format!(
                "{}/dump-step-{step}-rank-*.csv{}",
                out_dir.display(),
                if dump_written {
                    ""
                } else {
                    " (this rank's dump failed)"
                }
            );
            let when = format!("step {step}, t = {:.6e} s", t + dt);
            if let Some(reason) = &failure {
                if comm.rank() != 0 {
                    eprintln!("error (rank {}): {when}: {reason}", comm.rank());
                }
            }
            let reason = failure.unwrap_or_else(|| "blow-up on another rank (see above)".into());
            return Err(FlowFailure::Diverged(format!(
                "{when}: {reason}; particles dumped to {dumps}"
            )));
        }
        t += dt;
        if let Some(interval) = dump_interval {
            if t >= next_dump_time - 1e-15 {
                next_dump_time = t + interval;
                let _ = write_dump(out_dir, step, comm.rank(), &particles);
            }
        }
        let probe_interval = case.output.probe_interval;
        if t >= next_probe_time - 1e-15 {
            next_probe_time = t + probe_interval;
            series.times.push(t);
            if probes_read_halo {
                domain.refresh_halo_motion(&mut particles);
                let mut pnd = std::mem::take(&mut particles.pnd);
                domain.refresh_halo_f64(&particles, &mut pnd);
                particles.pnd = pnd;
            }
            for (k, probe) in case.probes.iter().enumerate() {
                let surface = projection.surface_flags();
                let value = sample(probe, &particles, surface, &kernel, n0, &domain)
                    .map(|(_, v)| v)
                    .unwrap_or(f64::NAN);
                series.values[k].push(value);
                if let Some(analytic) = series.analytic[k].as_mut() {
                    analytic.push(analytic_pressure(case, probe.position[1], t).unwrap_or(0.0));
                }
            }
            if let Some(front) = front.as_mut() {
                phases.time("output", || front.record(comm, &particles, t));
            }
        }
        if let Some(open) = open.as_mut() {
            let result = phases.time("open_boundaries", || {
                open.after_step(&mut particles, &domain, dt)
            });
            if let Err(reason) = result {
                let _ = write_dump(out_dir, step, comm.rank(), &particles);
                return Err(FlowFailure::Diverged(format!(
                    "step {step}, t = {t:.6e} s: {reason}"
                )));
            }
        }
        meter.end();
    }
    if std::env::var_os(FINAL_STATE).is_some() {
        if let Some(all) = domain.gather_owned(&particles) {
            write_particles_csv(&out_dir.join("final-state.csv"), &all)
                .map_err(|e| FlowFailure::Io(format!("cannot write final-state.csv: {e}")))?;
        }
    }
    if comm.rank() == 0 {
        write_probe_csv(&out_dir.join("probes.csv"), case, &series)
            .map_err(|e| FlowFailure::Io(format!("cannot write probes.csv: {e}")))?;
        if let Some(front) = &front {
            front
                .write_csv(&out_dir.join("front.csv"))
                .map_err(|e| FlowFailure::Io(format!("cannot write front.csv: {e}")))?;
        }
    }
    let probes = probe_statistics(case, &series, t);
    let total_particles = domain.sum(particles.n_owned as f64) as usize;
    let result = FlowResult {
        scheme,
        particles: total_particles,
        fluid_particles: domain.sum(
            particles
                .owned()
                .filter(|&i| particles.kind[i] == ParticleKind::Fluid)
                .count() as f64,
        ) as usize,
        steps: step,
        simulated_time: t,
        max_speed: max_speed_run,
        probes,
        corrective_fallbacks,
        gradient_fallbacks,
        shifts_limited,
        max_shift_over_d0: max_shift / d0,
        all_inside: !domain.any(escaped(case, open.as_ref(), &particles, d0).is_some()),
        open_boundaries: open.as_ref().map(|o| o.ledger(&particles, &domain)),
        domain: domain.report(&particles),
        stopped_at_step_limit,
        step_timing: meter.report(phases, iterations),
        peak_memory: peak_memory(&domain, total_particles),
        dam_break: front.as_ref().map(DamBreakFront::figures),
    };
    Ok((result, projection))
}
