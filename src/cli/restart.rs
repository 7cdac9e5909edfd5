//! `chlmps run --restart FILE`: reading the checkpoint, on rank 0 alone, and the checks of
//! a restart that are made before anything is written.

use super::{Failure, RunArgs};
use crate::case::Case;
use crate::checkpoint::{self, CaseIdentity, Checkpoint};
use crate::first_rank;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::Path;

/// Reads the `--restart` checkpoint before anything is written (rank 0 reads the file, the
/// others get it without the particles: [`read_on_first_rank`]): a checkpoint of another
/// case or build, or a case type that cannot be continued, is bad input (and so is
/// `--max-steps` for a case that has no flow steps to count). Collective.
pub fn read_restart(
    world: &SimpleCommunicator,
    case: &Case,
    args: &RunArgs,
) -> Result<Option<(String, checkpoint::Checkpoint)>, Failure> {
    if args.max_steps.is_some() && !case.geometry.is_flow() {
        return Err(Failure::Input(format!(
            "{}: --max-steps applies to flow cases only (tank, jet, dam-break and \
             elliptical-drop geometries); a \"{}\" run ends at time.end (or when steady)",
            args.case.display(),
            case.geometry.kind_name()
        )));
    }
    let Some(path) = &args.restart else {
        return Ok(None);
    };
    // The flow cases write checkpoints; the grid Poisson and diffusion cases have none.
    if !case.geometry.is_flow() {
        return Err(Failure::Input(format!(
            "{}: --restart applies to flow cases only (tank, jet, dam-break and \
             elliptical-drop geometries), which write checkpoints",
            args.case.display()
        )));
    }
    let checkpoint = read_on_first_rank(world, path, &CaseIdentity::of(case, &args.case))?;
    let (step, t) = (checkpoint.state.step, checkpoint.state.t);
    // A restart that would run no step is a mistake, not a finished run.
    let end = case.time.as_ref().map_or(f64::INFINITY, |time| time.end);
    if end <= t * (1.0 + 1e-12) {
        return Err(Failure::Input(format!(
            "{}: time.end = {end} s, but the checkpoint {} is at t = {} s (step {step}): \
             raise time.end to run further",
            args.case.display(),
            path.display(),
            to_12_decimals(t)
        )));
    }
    if let Some(max_steps) = args.max_steps.filter(|&max| max <= step) {
        return Err(Failure::Input(format!(
            "--max-steps {max_steps} counts the steps from t = 0, and the checkpoint {} is at \
             step {step}: give more than {step} to run further",
            path.display()
        )));
    }
    Ok(Some((path.display().to_string(), checkpoint)))
}

/// The checkpoint at `path`, read and checked against `case` by rank 0, which keeps it
/// whole; the other ranks get it without its particles (which they are sent as their shares
/// at the start of the run), so only rank 0 holds the whole state, and only rank 0 needs to
/// see the file. A refusal (unreadable, damaged, another case or build) is every rank's, with
/// rank 0's message. Collective.
fn read_on_first_rank(
    world: &SimpleCommunicator,
    path: &Path,
    case: &CaseIdentity,
) -> Result<Checkpoint, Failure> {
    let mut read = (world.rank() == 0).then(|| checkpoint::read(path, case));
    // (on 1 rank nothing is sent)
    let sent = read.as_mut().map(|result| match result {
        Ok(_) if world.size() == 1 => Ok(Vec::new()),
        Ok(checkpoint) => Ok(checkpoint.to_bytes_without_particles()),
        Err(refusal) => Err(refusal.clone()),
    });
    let shared = first_rank::share(world, sent).map_err(Failure::Input)?;
    match read {
        Some(read) => read.map_err(Failure::Input),
        // Rank 0 accepted it, so this fails only if this rank runs another executable than
        // rank 0 (the build identity differs): this rank's own failure, which ends the job.
        None => checkpoint::from_bytes(&shared, path, case)
            .map_err(|e| Failure::Io(format!("rank 0's checkpoint, as sent: {e}"))),
    }
}

/// `t` to 12 decimals, trailing zeros dropped: a time summed over steps, as 0.2 rather than
/// 0.1999999999999943 (the 1e-12 tolerance of the end's comparison).
fn to_12_decimals(t: f64) -> String {
    let text = format!("{t:.12}");
    match text.trim_end_matches('0').trim_end_matches('.') {
        "" | "-" => "0".to_string(),
        trimmed => trimmed.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::to_12_decimals;

    #[test]
    fn summed_times_print_without_their_rounding() {
        assert_eq!(to_12_decimals(0.1999999999999943), "0.2");
        assert_eq!(to_12_decimals(0.0501), "0.0501");
        assert_eq!(to_12_decimals(100.0), "100");
        assert_eq!(to_12_decimals(0.0), "0");
        assert_eq!(to_12_decimals(1.5e-13), "0");
    }
}
