//! The `chlmps` command: argument parsing, start-up (MPI, then PETSc), and how failures end a
//! run on every rank.
//!
//! Exit codes: 0 success; 2 bad input (command line, case file, a `--restart` checkpoint
//! that does not fit, or PETSc options that the pressure solver's `KSPSetFromOptions`
//! rejects), reported once by rank 0, every rank exiting cleanly since every rank meets the
//! same input (rank 0 reads the case file and a checkpoint and sends the others what it
//! found: src/first_rank.rs); 1 an I/O failure; 3 any other PETSc error; 4 a diverged or
//! blown-up run;
//! 5 a flow run stopped by SIGINT, SIGTERM, SIGHUP, SIGUSR1 or SIGUSR2 after writing its
//! checkpoint and a summary with
//! status `interrupted` (every rank stops at the same step). A diverged KSP solve is also collective (the
//! converged reason comes from global norms, the same on every rank): reported once, clean
//! exit. 101: a panic (a bug), which on more than one rank aborts the MPI job
//! (src/cli/run.rs). Any other runtime failure on more than one rank ends with `MPI_Abort`,
//! so that no rank waits forever for a peer that has stopped.

mod check;
mod memory_check;
mod operators;
mod output_dir;
pub mod petsc_args;
mod plot;
mod provenance;
mod restart;
mod run;

use clap::{CommandFactory, Parser, Subcommand};
use std::path::PathBuf;

const PETSC_HELP: &str = "\
PETSc options follow the case file, with one dash, as PETSc users type them (a lone `--` before them is also accepted):
  chlmps run cases/poisson.toml -ppe_ksp_type gmres -ppe_pc_type gamg -ppe_ksp_monitor -log_view
The pressure solver's prefix is `ppe_`. Precedence: command line > the case file's [petsc] options > code defaults (BoomerAMG; CG for a symmetric matrix, GMRES otherwise; rtol 1e-8).
`chlmps run CASE -help` prints PETSc's own help for the options it reads, and stops without running the case.
An option that nothing read is warned about after the first solve and listed in summary.json (petsc_options_unused); options PETSc rejects are bad input (exit 2).";

#[derive(Parser, Debug)]
#[command(
    name = "chlmps",
    version,
    about = "Distributed MPS-HS-CHL-ECS-GC solver for incompressible free-surface flow",
    after_help = PETSC_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a case (under `mpirun -n N` for N ranks); writes DIR/summary.json at the end.
    Run(RunArgs),
    /// Parse and validate a case, build its initial state and print a summary.
    Check {
        /// The case file (TOML).
        case: PathBuf,
        /// Also print how the particles at t = 0 would be split over N ranks: the cuts, the
        /// particles and the halo copies per rank (no MPI needed; for planning a run).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100000))]
        ranks: Option<u32>,
        /// The decomposition `--ranks` shows (as `run --decomposition`).
        #[arg(
            long,
            value_enum,
            value_name = "HOW",
            default_value = "bisection",
            requires = "ranks"
        )]
        decomposition: crate::domain::AxisRule,
    },
    /// Print the operator accuracy report: method.md's lattice table and the error of each
    /// Laplacian on regular and perturbed clouds, inside and at a truncated edge.
    Operators {
        /// Markdown tables (as in the README) instead of plain text.
        #[arg(long)]
        markdown: bool,
    },
    /// Plot runs as PNG: their probes against time, overlaid (e.g. HL against CHL), with the
    /// analytical curve; §4.5 diffusion runs as steady-state RMSE against L/D with Table 2.
    Plot(plot::PlotArgs),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// The case file (TOML).
    case: PathBuf,
    /// Output directory. Default: runs/<case file stem>.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress lines; errors are still reported.
    #[arg(long)]
    quiet: bool,
    /// Continue a flow run (tank, jet, dam break, elliptical drop) from this checkpoint
    /// (DIR/checkpoint.bin of an earlier run of the same case; only time.end, [output],
    /// [petsc] and the description may differ).
    #[arg(long, value_name = "CHECKPOINT")]
    restart: Option<PathBuf>,
    /// Flow cases: stop after step N even before `time.end` (summary.json's status then
    /// reads `stopped-at-step-limit`); steps count from t = 0, a restart's included. For
    /// benchmarks.
    #[arg(long, value_name = "N", value_parser = at_least_one_step)]
    max_steps: Option<usize>,
    /// Flow cases: time the last M steps (summary.json's `results.step_timing`).
    #[arg(long, value_name = "M", default_value_t = crate::scenarios::flow_meter::DEFAULT_TIMED_STEPS)]
    timed_steps: usize,
    /// Flow cases: how long a rank that has failed in a step (a PETSc error, a blow-up)
    /// waits for the other ranks to reach the end of that step. A failure on one rank alone
    /// can leave the others waiting for it in a collective call: after this long it prints
    /// its failure and aborts the MPI job (exit 4) instead of waiting for ever.
    #[arg(long, value_name = "SECONDS", default_value = "60", value_parser = positive_seconds)]
    peer_timeout: std::time::Duration,
    /// How the particles are split over the ranks (docs/running.md): on many ranks
    /// bisection's boxes have a rim of halo where slabs have two full columns; on 2 ranks
    /// both make the same cut for every case file in cases/ at t = 0. A restart on the
    /// checkpoint's rank count keeps the checkpoint's cuts until the next rebalance.
    #[arg(long, value_enum, value_name = "HOW", default_value = "bisection")]
    decomposition: crate::domain::AxisRule,
}

/// `--max-steps`: a whole number of steps, at least 1 (a run of no step is no run).
fn at_least_one_step(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(steps) if steps >= 1 => Ok(steps),
        _ => Err(format!(
            "expected a whole number of steps, at least 1, got {text:?}"
        )),
    }
}

/// `--peer-timeout`: a number of seconds above 0 that a `Duration` holds.
fn positive_seconds(text: &str) -> Result<std::time::Duration, String> {
    match text.parse::<f64>() {
        Ok(seconds) if seconds > 0.0 => std::time::Duration::try_from_secs_f64(seconds)
            .map_err(|_| format!("{text} seconds is more than a duration can hold")),
        _ => Err(format!(
            "expected a number of seconds above 0, got {text:?}"
        )),
    }
}

/// Why a run stopped early, and the exit code that says so.
#[derive(Debug)]
pub enum Failure {
    /// Bad input: the same on every rank (exit 2).
    Input(String),
    /// An I/O failure (exit 1).
    Io(String),
    /// A PETSc error (exit 3).
    Petsc(crate::petsc::Error),
    /// A diverged or blown-up run (exit 4): detected collectively, every rank stops at the
    /// same step.
    Diverged(String),
    /// A run stopped by SIGINT/SIGTERM after its checkpoint and summary (exit 5): collective.
    Interrupted(String),
}

impl Failure {
    pub fn exit_code(&self) -> i32 {
        match self {
            Failure::Input(_) => 2,
            Failure::Io(_) => 1,
            // the exit code of a job that the failure check aborts, too
            Failure::Petsc(crate::petsc::Error::Diverged { .. }) | Failure::Diverged(_) => {
                crate::domain::STRANDED_EXIT_CODE
            }
            Failure::Petsc(_) => 3,
            Failure::Interrupted(_) => 5,
        }
    }

    /// Whether every rank meets this failure at the same point, so that all can exit cleanly.
    fn is_collective(&self) -> bool {
        matches!(
            self,
            Failure::Input(_)
                | Failure::Diverged(_)
                | Failure::Interrupted(_)
                | Failure::Petsc(crate::petsc::Error::Diverged { .. })
        )
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Input(message)
            | Failure::Io(message)
            | Failure::Diverged(message)
            | Failure::Interrupted(message) => f.write_str(message),
            Failure::Petsc(error) => write!(f, "{error}"),
        }
    }
}

impl From<crate::petsc::Error> for Failure {
    fn from(error: crate::petsc::Error) -> Failure {
        Failure::Petsc(error)
    }
}

/// The long names of our own flags (every subcommand's), without `help` and `version`, which
/// PETSc has too (`-help`, `-version`).
fn long_flags() -> Vec<String> {
    fn collect(command: &clap::Command, names: &mut Vec<String>) {
        for argument in command.get_arguments() {
            if let Some(long) = argument.get_long() {
                names.push(long.to_string());
            }
        }
        for subcommand in command.get_subcommands() {
            collect(subcommand, names);
        }
    }
    let mut names = Vec::new();
    collect(&Cli::command(), &mut names);
    names.retain(|name| !matches!(name.as_str(), "help" | "version"));
    names.sort_unstable();
    names.dedup();
    names
}

/// Whether this process prints a command-line error, which every rank of an `mpirun` finds
/// before MPI starts: only the launcher's rank 0 (Open MPI, PMIx, PMI or Slurm's `srun` says
/// which), or a process started without a launcher.
fn prints_command_line_errors() -> bool {
    [
        "OMPI_COMM_WORLD_RANK",
        "PMIX_RANK",
        "PMI_RANK",
        "SLURM_PROCID",
    ]
    .iter()
    .find_map(|name| std::env::var(name).ok())
    .is_none_or(|rank| rank.trim() == "0")
}

/// Runs the command line of this process; returns the exit code.
pub fn main() -> i32 {
    let args: Vec<String> = std::env::args().collect();
    let printing = prints_command_line_errors();
    if let Some((typed, meant)) = petsc_args::misspelt_flag(&args, &long_flags()) {
        if printing {
            eprintln!(
                "error: `{typed}` is chlmps's own flag written with one dash: did you mean \
                 {meant}? (options with one dash go to PETSc)"
            );
        }
        return 2;
    }
    let split = petsc_args::split(&args);
    let cli = match Cli::try_parse_from(&split.ours) {
        Ok(cli) => cli,
        Err(error) => {
            if printing {
                let _ = error.print();
            }
            return if error.use_stderr() { 2 } else { 0 };
        }
    };
    if !matches!(cli.command, Command::Run(_)) && split.petsc.len() > 1 {
        if printing {
            eprintln!(
                "error: PETSc options ({}) apply to `chlmps run` only",
                split.petsc[1..].join(" ")
            );
        }
        return 2;
    }
    match cli.command {
        Command::Check {
            case,
            ranks,
            decomposition,
        } => match check::check(&case, ranks.map(|n| (n as usize, decomposition))) {
            Ok(()) => 0,
            Err(failure) => {
                eprintln!("error: {failure}");
                failure.exit_code()
            }
        },
        Command::Operators { markdown } => {
            print!("{}", operators::report(markdown));
            0
        }
        Command::Run(run_args) => run::run_command(&run_args, &split.petsc),
        Command::Plot(plot_args) => plot::plot_command(&plot_args),
    }
}

#[cfg(test)]
mod tests {
    use super::positive_seconds;
    use std::time::Duration;

    #[test]
    fn peer_timeout_takes_positive_seconds_a_duration_holds() {
        assert_eq!(positive_seconds("2.5"), Ok(Duration::from_millis(2500)));
        for bad in ["0", "-1", "nan", "inf", "1e30", "soon"] {
            assert!(positive_seconds(bad).is_err(), "{bad} accepted");
        }
    }
}
