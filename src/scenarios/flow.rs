//! The time loop of the free-surface flow cases (tanks, jets, dam breaks, elliptical drops): dt
//! from eq. 28, projection steps, probes, the jets' open boundaries, blow-up checks, progress.
//!
//! A run stops with [`FlowFailure`] (and a state dump) when a position, velocity or pressure
//! becomes NaN or infinite, when a fluid particle leaves through a wall or over a side
//! wall's top (a tank's: further than d0/2 beyond the inner box, i.e. past the first wall
//! layer's centres, named as over the wall above its height; a jet's plate:
//! below its wall row's centres within its span,
//! [`crate::boundary::Outflow::through_plate`]), or when the
//! pressure solve diverges.
//!
//! Jets: after every step (and after the probes have read it) the inflow releases and
//! creates its rows and the outflow removes the fluid past the plate's ends
//! ([`crate::boundary`]); the summary reports the particle count ([`crate::boundary::ParticleLedger`]).
//!
//! Outputs between steps (after the probes, before the open boundaries, so that the step's
//! free-surface flags still match the particles): snapshots every `output.interval` and at
//! the end ([`crate::output::vtk`]), checkpoints every `output.checkpoint_steps` steps or
//! `output.checkpoint_minutes` minutes and at the end ([`crate::checkpoint`]). A SIGINT or
//! SIGTERM on any rank stops every rank after the same step (a reduction each step), with a
//! checkpoint. Any of them can start from a checkpoint instead of the initial state; a dam
//! break's front series and an elliptical drop's exact-solution comparison are in it, as the
//! probe series are.

use super::dambreak_front::DamBreakFront;
use super::elliptical_drop::DropRecorder;
use super::flow_clock::{reaches_the_end, step_towards_the_end};
use super::flow_meter::{peak_memory, RunLimits, StepMeter};
use super::flow_probes::{probe_statistics, write_probe_csv, ProbeSeries};
pub use super::flow_result::{FlowFailure, FlowResult};
use super::step_failure::{
    escaped, failure_at_step_end, injected_failure, largest_speed, speed_failure,
    with_probes_until_failure, InjectedFailure, Recorded, StepEnd,
};
use crate::boundary::OpenBoundaries;
use crate::case::{Case, ProbeQuantity, ProbeSampling};
use crate::checkpoint::signals::StopRequest;
use crate::checkpoint::{self, CaseIdentity, Checkpoint, FlowState};
use crate::domain::{AxisRule, Domain, MpiDomain, SavedLayout, Start};
use crate::first_rank;
use crate::fluid::{FluidModel, ProjectionStep, StepFailure};
use crate::geometry::build_on_first_rank;
use crate::geometry::summary::SpeedLimit;
use crate::output::dump::{write_dump, write_particles_csv};
use crate::output::probes::{gauge_height, sample, GAUGE_MIN_PND_RATIO};
use crate::output::progress::{Progress, StepFigures};
use crate::output::vtk::{rebase_pvd_entries, write_pvd, write_snapshot, SnapshotFields};
use crate::particles::{ParticleKind, Particles};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::Path;
use std::time::Instant;

/// How a flow run starts and stops: from a checkpoint or from t = 0, the signal flag, and a
/// step limit.
pub struct RunControls {
    pub case_identity: CaseIdentity,
    /// A checkpoint read and checked against the case by rank 0, whole there and without its
    /// particles on the other ranks (src/cli/restart.rs).
    pub restart: Option<(String, Checkpoint)>,
    pub stop: StopRequest,
    /// `--max-steps` and `--timed-steps` ([`super::flow_meter`]).
    pub limits: RunLimits,
    /// `--peer-timeout`: how long a rank that has failed waits at the end of the step for
    /// the others before it aborts the job ([`Domain::any_failure`]).
    pub peer_patience: std::time::Duration,
    /// `--decomposition`: how the ranks' boxes are cut.
    pub decomposition: AxisRule,
}

/// Gathers the state after a step to rank 0 and writes it there (collective).
#[allow(clippy::too_many_arguments)]
fn save_checkpoint(
    comm: &SimpleCommunicator,
    out_dir: &Path,
    controls: &RunControls,
    scalars: &FlowState,
    particles: &Particles,
    domain: &MpiDomain,
    open: Option<&OpenBoundaries>,
    series: &ProbeSeries,
    iterations: &[i32],
) -> Result<String, FlowFailure> {
    let open_boundaries = open.map(|o| o.state(domain));
    let gathered = domain.gather_owned(particles);
    let path = out_dir.join(checkpoint::FILE_NAME);
    if let Some(all) = gathered {
        let (decomposition, settled_imbalance) = domain.layout();
        let state = FlowState {
            iterations: iterations.to_vec(),
            probes: series.to_state(),
            snapshots: scalars.snapshots.clone(),
            open_boundaries,
            decomposition,
            settled_imbalance,
            particles: all,
            ..scalars.clone()
        };
        checkpoint::write(&path, &controls.case_identity, comm.size() as usize, &state).map_err(
            |e| {
                FlowFailure::Io(format!(
                    "{}: cannot write the checkpoint: {e}",
                    path.display()
                ))
            },
        )?;
    }
    Ok(path.display().to_string())
}

/// Set (to anything, in rank 0's environment: [`first_rank::var`], as the other variables
/// below): every particle starts on rank 0, for the balancing test.
pub const START_ON_RANK_ZERO: &str = "CHLMPS_START_ON_RANK_ZERO";
/// Set (to anything): rank 0 writes every particle at the end to `final-state.csv`, sorted
/// by global id (the 1-vs-N-ranks comparison reads it).
pub const FINAL_STATE: &str = "CHLMPS_FINAL_STATE";

/// Runs a tank, dam-break, jet or elliptical-drop case on `comm` (from t = 0, or from
/// `controls.restart`) and writes `probes.csv` (and a dam break's `front.csv`, a
/// drop's `drop.csv`) into `out_dir` (rank 0);
/// `controls.limits` may stop it after a number of steps.
#[allow(clippy::too_many_arguments)]
pub fn run(
    comm: &SimpleCommunicator,
    case: &Case,
    prefix: &str,
    out_dir: &Path,
    phases: &mut PhaseTimes,
    progress: &mut Progress,
    iterations: &mut Vec<i32>,
    controls: &mut RunControls,
) -> Result<(FlowResult, ProjectionStep), FlowFailure> {
    let mut domain = MpiDomain::new(comm, controls.decomposition);
    // From a checkpoint: where it came from and the rank count that wrote it.
    let (restart, mut particles, mut state) = match controls.restart.take() {
        None => {
            let particles = phases
                .time("setup", || build_on_first_rank(comm, case))
                .map_err(FlowFailure::Input)?;
            (None, particles, FlowState::default())
        }
        Some((path, checkpoint)) => {
            let mut state = checkpoint.state;
            let particles = std::mem::take(&mut state.particles);
            (Some((path, checkpoint.ranks)), particles, state)
        }
    };
    // Rank 0 built the particles, or read them from the checkpoint, and sends each rank its
    // share. The imbalanced start is a hook for the balancing test.
    let start = if first_rank::var(comm, START_ON_RANK_ZERO).is_some() {
        Start::AllOnFirstRank
    } else {
        Start::Balanced
    };
    let model = FluidModel::from_case(case);
    let saved = restart.as_ref().map(|(path, ranks)| SavedLayout {
        file: path,
        ranks: *ranks,
        cuts: &state.decomposition,
        settled: state.settled_imbalance,
    });
    phases
        .time("halo_and_migration", || {
            domain.lay_out(&mut particles, saved, start, model.halo_width())
        })
        .map_err(FlowFailure::Input)?;
    // Fits read halo copies, which must then be at the positions of the end of the step
    // (a wave gauge reads owned particles only).
    let probes_read_halo = comm.size() > 1
        && case.probes.iter().any(|p| {
            p.quantity != ProbeQuantity::SurfaceHeight
                && matches!(
                    p.sampling,
                    ProbeSampling::KernelAverage | ProbeSampling::LinearFit
                )
        });
    // the inner length of a tank, which bounds a kernel wave gauge's floor
    let tank_length = case.geometry.as_tank().map_or(f64::NAN, |tank| tank.length);
    let (d0, n0, kernel) = (model.d0, model.lattice.n0, model.kernel);
    let initial_count = domain.sum(particles.n_owned as f64).round() as usize;
    let mut open =
        OpenBoundaries::for_case(case, d0, kernel.re, initial_count).map_err(FlowFailure::Input)?;
    if let (Some(open), Some(saved)) = (open.as_mut(), state.open_boundaries.as_ref()) {
        open.restore(saved, comm.rank() == 0);
    }
    let scheme = model.scheme_name();
    let mut projection =
        ProjectionStep::new(comm, model, prefix, &super::pressure_solver_defaults(case))
            .map_err(FlowFailure::Petsc)?;
    let time = case
        .time
        .as_ref()
        .expect("validated: flow cases have [time]");
    let mut series = ProbeSeries::new(case);
    if restart.is_some() {
        let saved = std::mem::take(&mut state.probes);
        if saved.values.len() != series.values.len() {
            return Err(FlowFailure::Input(
                "the checkpoint has another number of probes than the case".into(),
            ));
        }
        (series.times, series.values, series.analytic) =
            (saved.times, saved.values, saved.analytic);
        *iterations = std::mem::take(&mut state.iterations);
    }
    if let (Some((path, _)), 0) = (restart.as_ref(), comm.rank()) {
        // The PVD (rank 0's) lists the earlier snapshots relative to the checkpoint's directory.
        let written_in = Path::new(path)
            .parent()
            .filter(|d| !d.as_os_str().is_empty());
        rebase_pvd_entries(
            &mut state.snapshots,
            written_in.unwrap_or(Path::new(".")),
            out_dir,
        );
        // now: the directory holds the whole series even if no snapshot follows
        if case.output.snapshots && !state.snapshots.is_empty() {
            write_pvd(out_dir, &state.snapshots).map_err(|e| {
                FlowFailure::Io(format!("{}: cannot write the PVD: {e}", out_dir.display()))
            })?;
        }
    }
    let restart_step = restart.as_ref().map(|_| state.step);
    progress.resume();
    let mut front = DamBreakFront::for_case(case, d0, kernel.re);
    let mut drop_shape = DropRecorder::for_case(case, comm, &particles);
    if restart.is_some() {
        // the series recorded before the checkpoint (front.csv and drop.csv hold the whole run)
        let saved = std::mem::take(&mut state.recorder);
        let restored = match (front.as_mut(), drop_shape.as_mut()) {
            (Some(front), _) => front.restore(&saved),
            (_, Some(drop_shape)) => drop_shape.restore(&saved),
            (None, None) => Ok(()),
        };
        restored.map_err(FlowFailure::Input)?;
    }
    let mut meter = StepMeter::new(controls.limits.timed_steps);
    let dump_interval = crate::output::dump::interval_from_env(comm);
    let injected_failure = injected_failure(comm)?;
    let speed_limit = SpeedLimit::of_case(case);
    let output = &case.output;
    let checkpointing = output.checkpoint_steps > 0 || output.checkpoint_minutes > 0.0;
    let mut last_checkpoint: Option<(String, usize)> = None;
    let mut last_checkpoint_wall = Instant::now();
    let mut interrupted_by: Option<String> = None;
    let mut stopped_at_step_limit = false;
    while !reaches_the_end(state.t, time.end) {
        if controls
            .limits
            .max_steps
            .is_some_and(|max| state.step >= max)
        {
            stopped_at_step_limit = true;
            break;
        }
        meter.begin(phases);
        let (t, step) = (state.t, state.step + 1);
        let max_speed = largest_speed(&domain, &particles);
        state.max_speed = state.max_speed.max(max_speed);
        let courant_dt = projection.model.time_step(max_speed);
        let dt = step_towards_the_end(t, courant_dt, time.end);
        let runaway = speed_failure(max_speed, courant_dt, projection.model.dt_max, speed_limit);
        let report = if let Some(runaway) = runaway {
            Err(runaway)
        } else if let Some((_, kind)) = injected_failure.filter(|&(at, _)| at == step) {
            let injected = format!(
                "a failure injected on rank {} (CHLMPS_FAIL_AT)",
                comm.rank()
            );
            match kind {
                InjectedFailure::Reported => Err(injected),
                InjectedFailure::Panic => panic!("{injected}"),
            }
        } else {
            Ok(projection.step(comm, &mut particles, &mut domain, t, dt, phases))
        };
        let stopped_before_the_step = report.is_err();
        state.step = step;
        let failure = match report {
            Err(collapse) => Some(collapse),
            Ok(Ok(report)) => {
                iterations.push(report.ksp.iterations);
                state.corrective_fallbacks += report.corrective_fallbacks;
                state.gradient_fallbacks += report.gradient_fallbacks;
                state.divergence_fallbacks += report.divergence_fallbacks;
                state.shifts_limited += report.shifts_limited;
                state.max_shift = state.max_shift.max(report.max_shift);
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
                    escaped(case, open.as_ref(), &particles, d0).map(|(_, message)| message)
                }
            }
            Ok(Err(StepFailure::Petsc(error))) => Some(error.to_string()),
            Ok(Err(StepFailure::NonFinite(what) | StepFailure::OutranHalo(what))) => Some(what),
        };
        let end = StepEnd {
            out_dir,
            step,
            time: if stopped_before_the_step { t } else { t + dt },
            rank: comm.rank(),
        };
        let mut stop = failure_at_step_end(
            &domain,
            failure.as_deref(),
            &end,
            &particles,
            controls.peer_patience,
        );
        // the last step's speeds, which no next step checks (every rank comes here), whether
        // the run ends at time.end or at --max-steps
        let last_step = reaches_the_end(t + dt, time.end)
            || controls.limits.max_steps.is_some_and(|max| step >= max);
        if stop.is_none() && last_step {
            let max_speed = largest_speed(&domain, &particles);
            state.max_speed = state.max_speed.max(max_speed);
            let runaway = speed_limit.and_then(|limit| limit.exceeded_by(max_speed));
            let patience = controls.peer_patience;
            stop = failure_at_step_end(&domain, runaway.as_deref(), &end, &particles, patience);
        }
        if let Some(stop) = stop {
            let rank = comm.rank();
            return Err(with_probes_until_failure(
                stop,
                rank,
                out_dir,
                case,
                &series,
                Recorded::of(front.as_ref(), drop_shape.as_ref()),
            ));
        }
        let t = t + dt;
        state.t = t;
        if let Some(interval) = dump_interval {
            if t >= state.next_dump_time - 1e-15 {
                state.next_dump_time = t + interval;
                let _ = write_dump(out_dir, step, comm.rank(), &particles);
            }
        }
        let probe_interval = case.output.probe_interval;
        if t >= state.next_probe_time - 1e-15 {
            state.next_probe_time = t + probe_interval;
            if probes_read_halo {
                domain.refresh_halo_motion(&mut particles);
                let mut pnd = std::mem::take(&mut particles.pnd);
                domain.refresh_halo_f64(&particles, &mut pnd);
                particles.pnd = pnd;
            }
            let surface = projection.surface_flags();
            series.record(case, t, |probe| match probe.quantity {
                ProbeQuantity::SurfaceHeight => gauge_height(
                    probe,
                    &particles,
                    (tank_length, &kernel),
                    (d0, GAUGE_MIN_PND_RATIO * n0),
                    &domain,
                ),
                _ => sample(probe, &particles, surface, &kernel, n0, &domain)
                    .map_or(f64::NAN, |(_, v)| v),
            });
            if let Some(front) = front.as_mut() {
                phases.time("output", || front.record(comm, &particles, t));
            }
            if let Some(drop_shape) = drop_shape.as_mut() {
                phases.time("output", || drop_shape.record(comm, &particles, t));
            }
        }
        // On the schedule, and once more after the step that completes the run (its end
        // state, unless the schedule has just written it). That last one leaves the schedule
        // alone, so that a restart from the final checkpoint goes on writing at the times a
        // run to the later end would have.
        let scheduled = t >= state.next_snapshot_time - 1e-15;
        if output.snapshots && (scheduled || reaches_the_end(t, time.end)) {
            if scheduled {
                state.next_snapshot_time = t + output.interval;
            }
            let fields = SnapshotFields {
                surface: projection.surface_flags(),
                n0,
                rank: comm.rank(),
            };
            let size = comm.size() as usize;
            let written = phases.time("output", || {
                let file = write_snapshot(out_dir, step, size, &particles, &fields)?;
                state.snapshots.push((t, file));
                if comm.rank() == 0 {
                    write_pvd(out_dir, &state.snapshots)?;
                }
                Ok::<(), std::io::Error>(())
            });
            written.map_err(|e| {
                FlowFailure::Io(format!(
                    "{}: cannot write a snapshot: {e}",
                    out_dir.display()
                ))
            })?;
        }
        if let Some(open) = open.as_mut() {
            let result = phases.time("open_boundaries", || {
                open.after_step(&mut particles, &domain, dt)
            });
            if let Err(reason) = result {
                let _ = write_dump(out_dir, step, comm.rank(), &particles);
                let failure =
                    FlowFailure::Diverged(format!("step {step}, t = {t:.6e} s: {reason}"));
                let rank = comm.rank();
                return Err(with_probes_until_failure(
                    failure,
                    rank,
                    out_dir,
                    case,
                    &series,
                    Recorded::of(front.as_ref(), drop_shape.as_ref()),
                ));
            }
        }
        // Every rank takes the same decision: the signal and the wall clock (rank 0's) go
        // through reductions.
        // (the flag is set after the signal number: read it first)
        // A signal in the step that completes the run stops nothing: the run is complete.
        let stop = domain.any(controls.stop.requested()) && !reaches_the_end(t, time.end);
        let signal = domain.max(controls.stop.signal_number() as f64) as i32;
        let by_steps = output.checkpoint_steps > 0 && step as u64 % output.checkpoint_steps == 0;
        let by_time = output.checkpoint_minutes > 0.0
            && domain.any(
                comm.rank() == 0
                    && last_checkpoint_wall.elapsed().as_secs_f64()
                        >= 60.0 * output.checkpoint_minutes,
            );
        if stop || by_steps || by_time {
            state.recorder = Recorded::of(front.as_ref(), drop_shape.as_ref()).saved();
            let path = phases.time("output", || {
                save_checkpoint(
                    comm,
                    out_dir,
                    controls,
                    &state,
                    &particles,
                    &domain,
                    open.as_ref(),
                    &series,
                    iterations,
                )
            })?;
            projection.start_afresh_as_after_a_restart();
            last_checkpoint = Some((path, step));
            last_checkpoint_wall = Instant::now();
        }
        meter.end();
        if stop {
            interrupted_by = Some(StopRequest::name_of(signal).to_string());
            break;
        }
    }
    if checkpointing
        && interrupted_by.is_none()
        && last_checkpoint.as_ref().is_none_or(|c| c.1 != state.step)
    {
        state.recorder = Recorded::of(front.as_ref(), drop_shape.as_ref()).saved();
        let path = save_checkpoint(
            comm,
            out_dir,
            controls,
            &state,
            &particles,
            &domain,
            open.as_ref(),
            &series,
            iterations,
        )?;
        last_checkpoint = Some((path, state.step));
    }
    let (t, step) = (state.t, state.step);
    if first_rank::var(comm, FINAL_STATE).is_some() {
        if let Some(all) = domain.gather_owned(&particles) {
            write_particles_csv(&out_dir.join("final-state.csv"), &all)
                .map_err(|e| FlowFailure::Io(format!("cannot write final-state.csv: {e}")))?;
        }
    }
    if comm.rank() == 0 {
        write_probe_csv(&out_dir.join("probes.csv"), case, &series)
            .map_err(|e| FlowFailure::Io(format!("cannot write probes.csv: {e}")))?;
        let recorded = Recorded::of(front.as_ref(), drop_shape.as_ref());
        if let Some((file, _)) = recorded.csv_file() {
            recorded
                .write_csv(&out_dir.join(file))
                .map_err(|e| FlowFailure::Io(format!("cannot write {file}: {e}")))?;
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
        max_speed: state.max_speed,
        probes,
        corrective_fallbacks: state.corrective_fallbacks,
        gradient_fallbacks: state.gradient_fallbacks,
        divergence_fallbacks: state.divergence_fallbacks,
        shifts_limited: state.shifts_limited,
        max_shift_over_d0: state.max_shift / d0,
        all_inside: !domain.any(escaped(case, open.as_ref(), &particles, d0).is_some()),
        open_boundaries: open.as_ref().map(|o| o.ledger(&particles, &domain)),
        domain: domain.report(&particles),
        restarted_from: restart.as_ref().map(|(path, _)| path.clone()),
        restart_step,
        interrupted_by,
        checkpoint: last_checkpoint.as_ref().map(|c| c.0.clone()),
        checkpoint_step: last_checkpoint.as_ref().map(|c| c.1),
        snapshots: state.snapshots.len(),
        stopped_at_step_limit,
        step_timing: meter.report(phases, iterations),
        peak_memory: peak_memory(&domain, total_particles),
        dam_break: front.as_ref().map(DamBreakFront::figures),
        elliptical_drop: drop_shape.as_ref().map(DropRecorder::figures),
    };
    Ok((result, projection))
}
