//! `chlmps run`: MPI start-up, the case, PETSc start-up with the options in their order of
//! precedence, the scenario, and `summary.json`.

use super::memory_check;
use super::petsc_args::OptionSources;
use super::provenance::{self, RunStart};
use super::restart;
use super::{output_dir, Failure, RunArgs};
use crate::case::{Case, Geometry};
use crate::checkpoint::{self, signals::StopRequest, CaseIdentity};
use crate::first_rank;
use crate::output::progress::Progress;
use crate::output::stderr_line;
use crate::petsc::{Error as PetscError, Petsc, Solver, UnusedOptionsWarning};
use crate::scenarios::flow::{self, FlowFailure, RunControls};
use crate::scenarios::flow_meter::RunLimits;
use crate::scenarios::flow_probes::SteadyFigures;
use crate::scenarios::{diffusion, grid_poisson, pressure_solver_defaults};
use crate::summary::{IterationStats, SolverSummary, Summary};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options prefix of the pressure Poisson solver: `-ppe_ksp_type`, `-ppe_pc_type`, ...
pub const PPE_PREFIX: &str = "ppe_";

/// Runs `chlmps run` and returns the process exit code. Never returns while a peer rank could
/// still be waiting on this one: a non-collective failure aborts the MPI job.
pub fn run_command(args: &RunArgs, petsc_cli_options: &[String]) -> i32 {
    let Some(universe) = mpi::initialize() else {
        eprintln!("error: MPI could not be initialised (or was initialised twice)");
        return 1;
    };
    let world = universe.world();
    let rank = world.rank();
    if world.size() > 1 {
        abort_the_job_on_panic();
    }
    let result = run(&world, args, petsc_cli_options);
    match result {
        Ok(()) => 0,
        Err(failure) if failure.is_collective() => {
            if rank == 0 {
                stderr_line(&format!("error: {failure}"));
            }
            failure.exit_code()
        }
        Err(failure) => {
            // every rank that failed says so, at once: one write each, so that the lines
            // stay whole in mpirun's merged stderr
            stderr_line(&format!("error (rank {rank}): {failure}"));
            if world.size() > 1 {
                world.abort(failure.exit_code());
            }
            failure.exit_code()
        }
    }
}

/// The exit code of a rank that panicked (Rust's own for a panic).
const PANIC_EXIT_CODE: i32 = 101;

/// A panic (a bug) on one rank of several would leave the others waiting for it in their next
/// collective call, for ever: unwinding drops the MPI universe, whose `MPI_Finalize` waits
/// there too. After the usual message, the panicking rank aborts the MPI job, exit 101.
fn abort_the_job_on_panic() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        report(info);
        mpi::topology::SimpleCommunicator::world().abort(PANIC_EXIT_CODE);
    }));
}

/// The PETSc argv: the program name, then the case file's options, then the command line's,
/// so that a later (command-line) occurrence of an option wins in PETSc's options database,
/// and both win over the code defaults that each solver sets before `KSPSetFromOptions`.
///
/// The case file's string is split on whitespace (no quoting).
///
/// First of all comes `-no_signal_handler`: PETSc's handler turns SIGHUP and SIGPIPE (stdout
/// piped into `head`) into an `MPI_Abort` without a checkpoint; without it the flow runs stop
/// at a hang-up as at SIGTERM (src/checkpoint/signals.rs) and a closed stdout is ignored. A
/// crash (SIGSEGV, SIGBUS) then ends the rank by the system's default, and `mpirun` ends the
/// others.
pub fn petsc_argv(petsc_cli: &[String], case_options: &str) -> Vec<String> {
    let mut argv = Vec::with_capacity(petsc_cli.len() + 8);
    argv.push(
        petsc_cli
            .first()
            .cloned()
            .unwrap_or_else(|| "chlmps".to_string()),
    );
    argv.push("-no_signal_handler".to_string());
    argv.extend(case_options.split_whitespace().map(str::to_string));
    argv.extend(petsc_cli.iter().skip(1).cloned());
    argv
}

fn default_output_dir(case_path: &Path) -> PathBuf {
    let stem = case_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".to_string());
    PathBuf::from("runs").join(stem)
}

/// A failure with PETSc's rejection of the solver's options turned into bad input that says
/// where the options came from (every rank meets it at the same call: collective).
fn options_failure(failure: Failure, sources: &OptionSources) -> Failure {
    match failure {
        Failure::Petsc(error @ PetscError::OptionsRejected { .. }) => {
            let PetscError::OptionsRejected { prefix, .. } = &error else {
                unreachable!()
            };
            Failure::Input(sources.rejection(prefix, &error.to_string()))
        }
        other => other,
    }
}

fn run(world: &SimpleCommunicator, args: &RunArgs, petsc_cli: &[String]) -> Result<(), Failure> {
    let started = Instant::now();
    let run_start = RunStart::now();
    let rank0 = world.rank() == 0;
    // rank 0 reads the file, every rank parses and checks the same text
    let case_text = first_rank::share_text(
        world,
        rank0.then(|| Case::read_text(&args.case).map_err(|e| e.to_string())),
    )
    .map_err(Failure::Input)?;
    let case = Case::from_str(&case_text, &args.case).map_err(|e| Failure::Input(e.to_string()))?;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_output_dir(&args.case));
    memory_check::check_every_host(world, &case, &args.case)?;
    let restart = restart::read_restart(world, &case, args)?;
    let petsc = Petsc::initialize(&petsc_argv(petsc_cli, &case.petsc.options))?;
    let sources = OptionSources::new(
        petsc_cli,
        &args.case.display().to_string(),
        &case.petsc.options,
    );
    // The solver's options are read once before anything is written, so that options PETSc
    // rejects leave the output directory as it was; with -help this prints PETSc's help for
    // them, and the run stops there.
    let help = petsc.has_option("-help")?;
    let defaults = pressure_solver_defaults(&case);
    let solver = Solver::new(world, PPE_PREFIX, &defaults)
        .map_err(|e| options_failure(e.into(), &sources))?;
    if let Some(warning) = symmetric_method_on_a_non_symmetric_matrix(&defaults, &solver)? {
        if rank0 {
            eprintln!("warning: {warning}");
        }
    }
    drop(solver);
    if help {
        if rank0 {
            crate::say!("-help: PETSc's help printed; the case was not run");
        }
        return Ok(());
    }
    let provenance = run_start.provenance(world, &petsc)?;
    // Diffusion runs solve with CG and then GMRES: options of the second are unused after
    // the first solve, so they are checked at the end.
    petsc.warn_unused_options(match case.geometry {
        Geometry::UnitSquare(_) => UnusedOptionsWarning::AtEnd,
        _ => UnusedOptionsWarning::AfterFirstSolve,
    });
    if rank0 {
        let continuing = output_dir::restart_continues_in(args.restart.as_deref(), &out_dir);
        let checkpoint_step = restart
            .as_ref()
            .map(|(_, checkpoint)| checkpoint.state.step);
        let removed = output_dir::prepare(&out_dir, checkpoint_step.filter(|_| continuing))?;
        if !removed.is_empty() && !args.quiet {
            crate::say!(
                "{}: removed an earlier run's results: {}",
                out_dir.display(),
                removed.join(", ")
            );
        }
        provenance::write_case_copy(&out_dir, &case_text)?;
        let kept_checkpoint = out_dir.join(output_dir::CHECKPOINT);
        if !continuing && kept_checkpoint.is_file() && !args.quiet {
            crate::say!(
                "{}: kept, from an earlier run (continue it with --restart; this run replaces \
                 it only at its own first checkpoint)",
                kept_checkpoint.display()
            );
        }
    }
    // no rank writes into the directory before rank 0 has cleared it
    world.barrier();
    let mut phases = PhaseTimes::default();
    let outcome = run_scenario(world, &case, args, restart, &out_dir, &mut phases)
        .map_err(|failure| options_failure(failure, &sources))?;
    let interrupted = outcome.interrupted.clone();
    let summary = Summary {
        status: if interrupted.is_some() {
            "interrupted"
        } else {
            outcome.status
        }
        .to_string(),
        chlmps_version: env!("CARGO_PKG_VERSION").to_string(),
        provenance,
        case_name: case.case.name.clone(),
        case_file: args.case.display().to_string(),
        scheme: outcome.scheme,
        ranks: world.size() as usize,
        steps: outcome.steps,
        simulated_time: outcome.simulated_time,
        wall_time_total: 0.0,
        wall_time_phases: phases,
        solver: outcome.solver,
        results: outcome.results,
        petsc_options_unused: petsc.unused_options_at_end(rank0)?,
    };
    drop(petsc);
    if rank0 {
        let mut summary = summary;
        summary.wall_time_total = started.elapsed().as_secs_f64();
        // the flow cases' probes.png, when they have probes to draw
        let with_plot = !case.probes.is_empty()
            && matches!(
                case.geometry,
                Geometry::Tank(_)
                    | Geometry::Jet(_)
                    | Geometry::DamBreak(_)
                    | Geometry::EllipticalDrop(_)
            );
        let plot = output_dir::finish(&out_dir, &summary, with_plot)?;
        if !args.quiet {
            if let Some(plot) = plot {
                crate::say!("plot: {}", plot.display());
            }
            crate::say!("results: {}", out_dir.join("summary.json").display());
        }
    }
    match interrupted {
        Some(message) => Err(Failure::Interrupted(message)),
        None => Ok(()),
    }
}

/// What a scenario hands back for the summary.
struct Outcome {
    /// `complete`, or `stopped-at-step-limit` for a flow run that `--max-steps` ended early.
    status: &'static str,
    scheme: String,
    steps: usize,
    simulated_time: f64,
    solver: SolverSummary,
    results: serde_json::Value,
    /// Set when a signal stopped the run: what happened and where the checkpoint is.
    interrupted: Option<String>,
}

fn to_json<T: serde::Serialize>(value: &T) -> Result<serde_json::Value, Failure> {
    serde_json::to_value(value)
        .map_err(|e| Failure::Io(format!("cannot serialise the results: {e}")))
}

fn run_scenario(
    world: &SimpleCommunicator,
    case: &Case,
    args: &RunArgs,
    restart: Option<(String, checkpoint::Checkpoint)>,
    out_dir: &Path,
    phases: &mut PhaseTimes,
) -> Result<Outcome, Failure> {
    let show = world.rank() == 0 && !args.quiet;
    match &case.geometry {
        Geometry::GridPoisson(geometry) => {
            let mut solver = phases.time("setup", || {
                Solver::new(world, PPE_PREFIX, &pressure_solver_defaults(case))
            })?;
            let result = grid_poisson::solve(world, geometry, &mut solver, phases)?;
            if show {
                crate::say!(
                    "grid-poisson {} x {} cells, {} unknowns on {} ranks: {} iterations ({}), \
                     max error {:.3e}, rms error {:.3e}",
                    geometry.cells,
                    geometry.cells,
                    result.unknowns,
                    world.size(),
                    result.solve.iterations,
                    result.solve.reason,
                    result.max_error,
                    result.rms_error
                );
            }
            Ok(Outcome {
                status: "complete",
                scheme: "5-point finite differences".to_string(),
                steps: 1,
                simulated_time: 0.0,
                solver: solver_summary(&solver, &[result.solve.iterations], Some(&result.solve))?,
                results: to_json(&result)?,
                interrupted: None,
            })
        }
        Geometry::UnitSquare(geometry) => {
            let mut progress = Progress::new(show);
            let mut iterations = Vec::new();
            let (result, solver) = diffusion::run(
                world,
                case,
                geometry,
                PPE_PREFIX,
                out_dir,
                phases,
                &mut progress,
                &mut iterations,
                args.decomposition,
            )
            .map_err(|failure| match failure {
                diffusion::DiffusionFailure::Petsc(error) => Failure::Petsc(error),
                diffusion::DiffusionFailure::Io(message) => Failure::Io(message),
            })?;
            progress.finish();
            if show {
                crate::say!(
                    "diffusion L/D = {}: {} steps to t = {:.3} s, RMSE {:.6e} ({}; paper {})",
                    result.divisions,
                    result.march_steps,
                    result.march_time,
                    result.march_rmse,
                    result.scheme.name(),
                    result
                        .march_paper_rmse
                        .map_or("-".to_string(), |p| format!("{p:.6e}"))
                );
                for row in &result.steady {
                    crate::say!(
                        "  steady solve {:>16}: RMSE {:.6e}  paper {}",
                        row.scheme.name(),
                        row.rmse,
                        row.paper_rmse
                            .map_or("-".to_string(), |p| format!("{p:.6e}"))
                    );
                }
            }
            Ok(Outcome {
                status: "complete",
                scheme: format!(
                    "diffusion, {} Laplacian, backward Euler",
                    result.scheme.name()
                ),
                steps: result.march_steps,
                simulated_time: result.march_time,
                solver: solver_summary(&solver, &iterations, None)?,
                results: to_json(&result)?,
                interrupted: None,
            })
        }
        Geometry::Tank(_)
        | Geometry::Jet(_)
        | Geometry::DamBreak(_)
        | Geometry::EllipticalDrop(_) => {
            let case_identity = CaseIdentity::of(case, &args.case);
            let stop = StopRequest::install()
                .map_err(|e| Failure::Io(format!("cannot install the signal handlers: {e}")))?;
            let mut controls = RunControls {
                case_identity,
                restart,
                stop,
                limits: RunLimits {
                    max_steps: args.max_steps,
                    timed_steps: args.timed_steps,
                },
                peer_patience: args.peer_timeout,
                decomposition: args.decomposition,
            };
            let mut progress = Progress::new(show);
            progress.stop_at_step(args.max_steps);
            let mut iterations = Vec::new();
            let flow_result = flow::run(
                world,
                case,
                PPE_PREFIX,
                out_dir,
                phases,
                &mut progress,
                &mut iterations,
                &mut controls,
            );
            progress.finish();
            let (result, projection) = flow_result.map_err(|failure| match failure {
                FlowFailure::Input(message) => Failure::Input(message),
                FlowFailure::Diverged(message) => Failure::Diverged(message),
                FlowFailure::Petsc(error) => Failure::Petsc(error),
                FlowFailure::Io(message) => Failure::Io(message),
            })?;
            if show {
                crate::say!(
                    "{}: {} steps to t = {:.4} s, {} particles, max speed {:.3} m/s",
                    result.scheme,
                    result.steps,
                    result.simulated_time,
                    result.particles,
                    result.max_speed
                );
                let window = mean_window(result.simulated_time);
                for probe in &result.probes {
                    // each figure the probe has: RMSE only beside an analytical value, the
                    // PND's deviation only for a pnd-ratio probe
                    let rmse = probe
                        .rmse_vs_analytic
                        .map_or(String::new(), |v| format!("RMSE vs analytic {v:.3}  "));
                    let pnd = probe
                        .max_abs_deviation_from_one
                        .map_or(String::new(), |v| format!("  max |n/n0 - 1| {v:.2e}"));
                    crate::say!(
                        "  probe {}: {rmse}mean {:.4} over {window}{pnd}",
                        probe.name,
                        probe.mean_last_window,
                    );
                    if let Some(steady) = &probe.steady {
                        crate::say!("  probe {}: {}", probe.name, steady_line(steady));
                    }
                }
                if let Some(ledger) = &result.open_boundaries {
                    crate::say!(
                        "  particles: {} initial + {} created - {} removed = {} ({})",
                        ledger.initial,
                        ledger.created,
                        ledger.removed,
                        ledger.current,
                        if ledger.conserved {
                            "conserved"
                        } else {
                            "NOT conserved"
                        }
                    );
                }
            }
            Ok(Outcome {
                status: if result.stopped_at_step_limit {
                    "stopped-at-step-limit"
                } else {
                    "complete"
                },
                scheme: result.scheme.clone(),
                steps: result.steps,
                simulated_time: result.simulated_time,
                solver: solver_summary(projection.solver(), &iterations, None)?,
                results: to_json(&result)?,
                interrupted: result.interrupted_by.as_ref().map(|signal| {
                    format!(
                        "interrupted by {signal} after step {} (t = {:.6e} s); checkpoint {}; \
                         continue with --restart",
                        result.steps,
                        result.simulated_time,
                        result.checkpoint.as_deref().unwrap_or("-")
                    )
                }),
            })
        }
    }
}

/// The window of `mean_last_window` in the probe statistics.
const PROBE_MEAN_WINDOW: f64 = crate::scenarios::flow_probes::MEAN_WINDOW;

/// The window a run's probe means are over, as the console says it.
fn mean_window(end: f64) -> String {
    let start = end - PROBE_MEAN_WINDOW;
    if start > 0.0 {
        format!("t >= {start:.4} s (the last {PROBE_MEAN_WINDOW} s)")
    } else {
        format!("the whole run (t <= {end:.4} s, shorter than {PROBE_MEAN_WINDOW} s)")
    }
}

/// The console line of a jet probe's steady figures; a window that starts before the jet
/// reaches the plate (`window_after_arrival: false`) gives no steady value, and says so.
fn steady_line(steady: &SteadyFigures) -> String {
    let figures = format!(
        "{:.1} Pa over the {} (t >= {:.3} s) vs {:.1} Pa ({:+.2} %), noise {:.1} Pa",
        steady.steady_value,
        steady.window,
        steady.window_start,
        steady.analytic,
        100.0 * steady.relative_error,
        steady.noise
    );
    if steady.window_after_arrival {
        format!("steady {figures}")
    } else {
        format!(
            "NOT steady: the window starts before the jet reaches the plate (D / U = {:.3} s; \
             window_after_arrival: false): mean {figures}",
            steady.jet_arrival_time
        )
    }
}

/// KSP types that assume a symmetric operator (PETSc's manual pages: CG and its pipelined
/// and flexible forms, CR, MINRES, SYMMLQ and the trust-region CG variants).
const SYMMETRIC_ONLY_KSP_TYPES: [&str; 14] = [
    "cg", "pipecg", "pipecgrr", "groppcg", "fcg", "pipefcg", "cr", "pipecr", "minres", "symmlq",
    "nash", "stcg", "gltr", "qcg",
];

/// A warning when the options chose a Krylov method that assumes a symmetric matrix for a
/// case whose pressure matrix is not symmetric (CHL, or dummies at their wall particle's
/// pressure): PETSc runs it without complaint, and it may stall or stop at a wrong answer.
fn symmetric_method_on_a_non_symmetric_matrix(
    defaults: &crate::petsc::KrylovDefaults,
    solver: &Solver,
) -> Result<Option<String>, Failure> {
    let chosen = solver.ksp_type()?;
    let symmetric_matrix = defaults.ksp_type == "cg";
    Ok(
        (!symmetric_matrix && SYMMETRIC_ONLY_KSP_TYPES.contains(&chosen.as_str())).then(|| {
            format!(
                "-{PPE_PREFIX}ksp_type {chosen} assumes a symmetric matrix, and this case's \
                 pressure matrix is not (CHL's C_i differs from particle to particle, or the \
                 dummies carry their wall particle's pressure): it may stall or stop at a \
                 wrong answer; GMRES (the default here) or BiCGStab (bcgs) is right for it"
            )
        }),
    )
}

fn solver_summary(
    solver: &Solver,
    iterations: &[i32],
    last: Option<&crate::petsc::SolveReport>,
) -> Result<SolverSummary, Failure> {
    Ok(SolverSummary {
        options_prefix: solver.prefix().to_string(),
        ksp_type: solver.ksp_type()?,
        pc_type: solver.pc_type()?,
        rtol: solver.rtol()?,
        iterations: IterationStats::from_iterations(iterations),
        preconditioner_builds: solver.preconditioner_builds(),
        last_solve: last.cloned(),
    })
}

#[cfg(test)]
mod tests {
    use super::petsc_argv;

    #[test]
    fn command_line_options_come_after_the_case_files() {
        let cli = vec!["chlmps".to_string(), "-ppe_ksp_type".into(), "bcgs".into()];
        let argv = petsc_argv(&cli, " -ppe_ksp_type gmres\n -ppe_pc_type gamg ");
        assert_eq!(
            argv,
            [
                "chlmps",
                "-no_signal_handler",
                "-ppe_ksp_type",
                "gmres",
                "-ppe_pc_type",
                "gamg",
                "-ppe_ksp_type",
                "bcgs"
            ]
        );
    }
}
