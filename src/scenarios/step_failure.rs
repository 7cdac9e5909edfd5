//! The end-of-step failure check of the flow runs ([`super::flow`]): a failure seen by any
//! rank stops every rank at the same step, each with its particles dumped and all with the
//! same message; a failure on one rank alone, whose peers never come to the check, aborts
//! the job after `--peer-timeout` ([`Domain::any_failure`]). And the failure a test can
//! inject on one rank (`CHLMPS_FAIL_AT`). A run stopped so keeps its probe history to the
//! failure. And three of the blow-ups it stops: a fluid particle through a wall, a time step
//! collapsed, a particle past the case's speed limit.

use super::dambreak_front::DamBreakFront;
use super::elliptical_drop::DropRecorder;
use super::flow::FlowFailure;
use super::flow_probes::{write_probe_csv, ProbeSeries};
use crate::boundary::OpenBoundaries;
use crate::case::Case;
use crate::domain::Domain;
use crate::first_rank;
use crate::geometry::summary::SpeedLimit;
use crate::output::dump::write_dump;
use crate::particles::{ParticleKind, Particles};
use mpi::topology::SimpleCommunicator;
use mpi::traits::Communicator;
use std::path::Path;
use std::time::Duration;

/// What `CHLMPS_FAIL_AT` injects: a failure the step reports, or a panic (a bug's way out).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InjectedFailure {
    Reported,
    Panic,
}

/// `CHLMPS_FAIL_AT=<rank>:<step>[:panic]` (testing; rank 0's environment,
/// [`first_rank::var`]): the step that fails on that rank alone, before it starts, while the
/// other ranks go on into its exchanges: the failure that [`Domain::any_failure`] must not
/// leave them waiting on, or with `:panic` a panic, which must end the job too
/// (`cli::run_command`'s hook; tests/bad_input.rs). `None` when unset or for another rank; an
/// error (every rank's) when set but not in that form. Collective.
pub fn injected_failure(
    comm: &SimpleCommunicator,
) -> Result<Option<(usize, InjectedFailure)>, FlowFailure> {
    let Some(value) = first_rank::var(comm, "CHLMPS_FAIL_AT") else {
        return Ok(None);
    };
    let fields: Vec<&str> = value.split(':').map(str::trim).collect();
    let parsed = match fields[..] {
        [rank, step] => Some((rank, step, InjectedFailure::Reported)),
        [rank, step, "panic"] => Some((rank, step, InjectedFailure::Panic)),
        _ => None,
    }
    .and_then(|(rank, step, kind)| Some((rank.parse::<i32>().ok()?, step.parse().ok()?, kind)));
    match parsed {
        Some((rank, step, kind)) => Ok((rank == comm.rank()).then_some((step, kind))),
        None => Err(FlowFailure::Input(format!(
            "CHLMPS_FAIL_AT: expected <rank>:<step> or <rank>:<step>:panic (rank and step \
             whole numbers), got {value:?}"
        ))),
    }
}

/// Where and when a step ended, for the failure message.
pub struct StepEnd<'a> {
    pub out_dir: &'a Path,
    pub step: usize,
    /// The simulated time at the end of the step (at its start for a failure found before
    /// the step ran: the time of the particles dumped).
    pub time: f64,
    pub rank: i32,
}

/// The end-of-step check, called by every rank after every step with its own failure (if
/// any): `Some` (the same on every rank) when some rank failed. Every rank then dumps its
/// particles to `dump-step-N-rank-R.csv`, and the message gives the step, the time, the
/// reason of the lowest rank that failed (named when it is not rank 0) and the dumps. A rank
/// that failed dumps before the check: if the others never come, [`Domain::any_failure`]
/// prints this rank's failure with its dump and aborts the job.
pub fn failure_at_step_end(
    domain: &dyn Domain,
    failure: Option<&str>,
    end: &StepEnd,
    particles: &Particles,
    patience: Duration,
) -> Option<FlowFailure> {
    let dump_here = || write_dump(end.out_dir, end.step, end.rank, particles);
    let own_dump = failure.map(|_| dump_here());
    let message_if_stranded = failure.map(|reason| {
        let dump = match &own_dump {
            Some(Ok(path)) => format!("this rank's particles dumped to {}", path.display()),
            Some(Err(error)) => format!("this rank's particles could not be dumped: {error}"),
            None => unreachable!("a failure has its dump attempted"),
        };
        format!(
            "step {}, t = {:.6e} s: {reason}; {dump}",
            end.step, end.time
        )
    });
    if !domain.any_failure(message_if_stranded.as_deref(), patience) {
        return None;
    }
    let dump_written = own_dump.unwrap_or_else(dump_here).is_ok();
    let report = domain.failure_report(failure, dump_written);
    let seen_on = if report.rank == 0 {
        String::new()
    } else {
        format!(" (seen on rank {})", report.rank)
    };
    let missing = if report.missing_dumps > 0 {
        format!(" ({} rank(s) could not write theirs)", report.missing_dumps)
    } else {
        String::new()
    };
    Some(FlowFailure::Diverged(format!(
        "step {}, t = {:.6e} s: {}{seen_on}; particles dumped to {}/dump-step-{}-rank-*.csv{missing}",
        end.step,
        end.time,
        report.reason,
        end.out_dir.display(),
        end.step
    )))
}

/// What a flow run records beside its probes, which a failed run keeps and a checkpoint
/// holds: a dam break's front series, an elliptical drop's comparison (none for tanks and
/// jets).
#[derive(Clone, Copy)]
pub enum Recorded<'a> {
    Nothing,
    Front(&'a DamBreakFront),
    Drop(&'a DropRecorder),
}

impl<'a> Recorded<'a> {
    pub fn of(front: Option<&'a DamBreakFront>, drop: Option<&'a DropRecorder>) -> Recorded<'a> {
        match (front, drop) {
            (Some(front), _) => Recorded::Front(front),
            (None, Some(drop)) => Recorded::Drop(drop),
            (None, None) => Recorded::Nothing,
        }
    }

    /// The recorder's file in the output directory (`front.csv`, `drop.csv`) and what it
    /// holds, in words; `None` for nothing recorded.
    pub fn csv_file(self) -> Option<(&'static str, &'static str)> {
        match self {
            Recorded::Nothing => None,
            Recorded::Front(_) => Some(("front.csv", "front")),
            Recorded::Drop(_) => Some(("drop.csv", "drop comparison")),
        }
    }

    /// Writes the series so far to `path` (nothing for nothing recorded).
    pub fn write_csv(self, path: &Path) -> std::io::Result<()> {
        match self {
            Recorded::Nothing => Ok(()),
            Recorded::Front(front) => front.write_csv(path),
            Recorded::Drop(drop) => drop.write_csv(path),
        }
    }

    /// The series so far, for a checkpoint (empty for nothing recorded).
    pub fn saved(self) -> Vec<Vec<f64>> {
        match self {
            Recorded::Nothing => Vec::new(),
            Recorded::Front(front) => front.saved(),
            Recorded::Drop(drop) => drop.saved(),
        }
    }
}

/// A run stopped by a failure writes its probe history up to the failure to `probes.csv`,
/// and a dam break's front or a drop's comparison to `front.csv` or `drop.csv` (rank 0,
/// which reports the failure), for its diagnosis: the pressure at a probe, or the front,
/// before a blow-up is what one wants to see. The directory still holds no `summary.json`,
/// so it never reads as a finished result. The message says where they are, or why they are
/// not.
pub fn with_probes_until_failure(
    failure: FlowFailure,
    rank: i32,
    out_dir: &Path,
    case: &Case,
    series: &ProbeSeries,
    recorded: Recorded,
) -> FlowFailure {
    let FlowFailure::Diverged(message) = failure else {
        return failure;
    };
    if rank != 0 {
        return FlowFailure::Diverged(message);
    }
    let kept = |what: &str, path: &Path, written: std::io::Result<()>| match written {
        Ok(()) => format!("the {what} up to the failure in {}", path.display()),
        Err(error) => format!(
            "the {what} could not be written to {}: {error}",
            path.display()
        ),
    };
    let path = out_dir.join("probes.csv");
    let mut said = kept("probes", &path, write_probe_csv(&path, case, series));
    if let Some((file, what)) = recorded.csv_file() {
        let path = out_dir.join(file);
        said += &format!(", {}", kept(what, &path, recorded.write_csv(&path)));
    }
    FlowFailure::Diverged(format!("{message}; {said}"))
}

/// The fraction of `dt_max` below which a Courant-limited time step (eq. 28) counts as a
/// blow-up: `kappa d0 / u_max < 1e-3 dt_max` (at d0 = 2.5 mm and dt_max = 2e-5 s, speeds above
/// 25 m/s in a tank whose water moves at centimetres per second).
pub const DT_COLLAPSE_FRACTION: f64 = 1e-3;

/// The largest speed of every rank's owned particles. Collective.
pub fn largest_speed(domain: &dyn Domain, particles: &Particles) -> f64 {
    domain.max(
        (0..particles.n_owned)
            .map(|i| particles.velocity[i].norm())
            .fold(0.0, f64::max),
    )
}

/// The two blow-ups a step's largest particle speed `max_speed` (every rank's) shows before
/// the step, stopped like any other: a time step (eq. 28, `courant_dt`) cut to a thousandth of
/// `dt_max`, which means speeds a thousand times the flow's (left alone, dt falls to 1e-25 s
/// and the run never ends), and a speed above the case's limit, a runaway the Courant step
/// would follow down at ever greater cost and an ever less physical pressure (a §4.4 jet
/// reached 712 U, its dt cut 70-fold, the pressure at D 10^7 Pa, and finished). The limit
/// catches only runs that have plainly run away: in a jet without gravity the steady flow is
/// nowhere faster than U, the §4.4 runs at 2.5 mm stay below 5 U, and at 10 mm single
/// particles thrown off reach 15-35 U in some of the README's variants (their fastest).
pub fn speed_failure(
    max_speed: f64,
    courant_dt: f64,
    dt_max: f64,
    limit: Option<SpeedLimit>,
) -> Option<String> {
    if courant_dt < DT_COLLAPSE_FRACTION * dt_max {
        return Some(format!(
            "the time step (eq. 28) fell to {courant_dt:.3e} s, below {DT_COLLAPSE_FRACTION:e} \
             dt_max: the largest particle speed is {max_speed:.3e} m/s"
        ));
    }
    limit?.exceeded_by(max_speed)
}

/// The first owned fluid particle that left the domain, and the message that says how:
/// through a jet's plate, through a tank's floor or side wall, or over a side wall's top
/// (`geometry`'s wall height), which the tank's walls cannot stop: the message says so and
/// names the field to raise.
pub fn escaped(
    case: &Case,
    open: Option<&OpenBoundaries>,
    particles: &Particles,
    d0: f64,
) -> Option<(usize, String)> {
    let id = |i: usize| particles.global_id[i];
    let at = |i: usize| {
        let r = particles.position[i];
        format!("({:.4}, {:.4})", r.x, r.y)
    };
    if let Some(open) = open {
        let i = open.outflow.through_plate(particles)?;
        let message = format!(
            "fluid particle {} left through the plate at {}",
            id(i),
            at(i)
        );
        return Some((i, message));
    }
    let tank = case.geometry.as_tank()?;
    let margin = 0.5 * d0;
    let i = (0..particles.n_owned).find(|&i| {
        let r = particles.position[i];
        particles.kind[i] == ParticleKind::Fluid
            && (r.x < -margin || r.x > tank.length + margin || r.y < -margin)
    })?;
    let r = particles.position[i];
    let side = if r.x < -margin { "left" } else { "right" };
    let message = if r.y < -margin {
        format!(
            "fluid particle {} left through the floor of the tank at {}",
            id(i),
            at(i)
        )
    } else if r.y > tank.height {
        let field = match case.geometry {
            crate::case::Geometry::DamBreak(_) => "geometry.tank_height",
            _ => "geometry.height",
        };
        format!(
            "fluid particle {} went over the tank's {side} wall at {}, above its top at \
             y = {} m (the tank is open above: raise {field} to keep the water in)",
            id(i),
            at(i),
            tank.height
        )
    } else {
        format!(
            "fluid particle {} left through the {side} wall of the tank at {}",
            id(i),
            at(i)
        )
    };
    Some((i, message))
}

#[cfg(test)]
mod tests {
    use super::speed_failure;
    use crate::geometry::summary::SpeedLimit;

    #[test]
    fn speeds_stop_a_run_past_the_limit_or_with_a_collapsed_step() {
        let limit = Some(SpeedLimit {
            u_ref: 2.0,
            over_u_ref: 50.0,
        });
        assert_eq!(speed_failure(100.0, 1e-4, 2e-4, limit), None);
        let runaway = speed_failure(100.5, 1e-4, 2e-4, limit).expect("past 50 u_ref");
        assert!(runaway.contains("is 50.2 times u_ref = 2 m/s"), "{runaway}");
        assert_eq!(speed_failure(1e6, 1e-4, 2e-4, None), None);
        let collapsed = speed_failure(1.0, 1e-7, 2e-4, None).expect("below 1e-3 dt_max");
        assert!(collapsed.contains("fell to 1.000e-7 s"), "{collapsed}");
    }
}
