//! Progress lines of long runs, printed by rank 0: step, simulated time against the end, dt,
//! KSP iterations, particles, wall time and an ETA from the simulated-time rate so far.
//! In a terminal the line is rewritten in place (carriage return) at most every 0.2 s; when
//! stdout is not a terminal (CI, files), one plain line per interval (at most every 2 s of
//! wall time). Under `mpirun` a rank's stdout is a pseudo-terminal whatever `mpirun`'s own
//! output is, so there (`OMPI_COMM_WORLD_SIZE` or `PMI_SIZE` set) the plain lines are the
//! default; `CHLMPS_PROGRESS=inline` or `=lines` chooses either way. The ETA uses the rate
//! since the end of the first step of the run (or of a restart): "-" until then. It is the
//! sooner of the end time at the simulated-time rate and, under `--max-steps`, the step limit
//! at the step rate. A closed stdout is ignored ([`crate::output::stdout_line`]).

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Rewrite the line in place when stdout is a terminal and no MPI launcher started us.
fn default_in_place() -> bool {
    std::io::stdout().is_terminal()
        && std::env::var_os("OMPI_COMM_WORLD_SIZE").is_none()
        && std::env::var_os("PMI_SIZE").is_none()
}

pub struct Progress {
    enabled: bool,
    started: Instant,
    last_print: Option<Instant>,
    min_interval: Duration,
    /// Rewrite one line in place (stdout is a terminal).
    in_place: bool,
    /// Simulated time when this process started stepping (> 0 after a restart).
    /// The wall clock and simulated time at the end of the first step since the start (or
    /// the restart): the ETA's rate is measured from there, so that the start-up (case
    /// building, the first preconditioner set-up) does not inflate it.
    rate_origin: Option<(Instant, f64, usize)>,
    /// `--max-steps`: the run stops at this step at the latest.
    step_limit: Option<usize>,
}

/// One step's figures for a progress line.
pub struct StepFigures {
    pub step: usize,
    pub time: f64,
    pub end_time: f64,
    pub dt: f64,
    pub ksp_iterations: i32,
    pub particles: usize,
}

impl Progress {
    /// `enabled` is false on ranks other than 0 and with `--quiet`.
    pub fn new(enabled: bool) -> Progress {
        let in_place = match std::env::var("CHLMPS_PROGRESS").as_deref() {
            Ok("inline") => true,
            Ok("lines") => false,
            Ok(other) if enabled => {
                crate::output::stderr_line(&format!(
                    "warning: CHLMPS_PROGRESS={other:?} is neither \"inline\" nor \"lines\"; \
                     ignored"
                ));
                default_in_place()
            }
            _ => default_in_place(),
        };
        Progress {
            enabled,
            started: Instant::now(),
            last_print: None,
            min_interval: Duration::from_millis(if in_place { 200 } else { 2000 }),
            in_place,
            rate_origin: None,
            step_limit: None,
        }
    }

    /// The step the run stops at if `time.end` is not reached first (`--max-steps`), for
    /// the ETA.
    pub fn stop_at_step(&mut self, limit: Option<usize>) {
        self.step_limit = limit;
    }

    /// The time stepping starts here (from t = 0 or a checkpoint): the wall clock and the
    /// ETA count from here.
    pub fn resume(&mut self) {
        self.started = Instant::now();
        self.rate_origin = None;
    }

    /// Ends a line rewritten in place, so that what follows starts on its own line.
    pub fn finish(&mut self) {
        if self.enabled && self.in_place && self.last_print.is_some() {
            crate::say!();
        }
    }

    /// Prints a line if the interval has passed since the last one (or `force`).
    pub fn step(&mut self, figures: &StepFigures, force: bool) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        let origin = *self
            .rate_origin
            .get_or_insert((now, figures.time, figures.step));
        let due = self
            .last_print
            .is_none_or(|last| now.duration_since(last) >= self.min_interval);
        if !(due || force) {
            return;
        }
        self.last_print = Some(now);
        let wall = now.duration_since(self.started).as_secs_f64();
        // "-" until a step after the first has been timed
        let (since, done) = (
            now.duration_since(origin.0).as_secs_f64(),
            figures.time - origin.1,
        );
        let by_time = (done > 0.0 && since > 0.0 && figures.end_time > figures.time)
            .then(|| since * (figures.end_time - figures.time) / done);
        let steps_done = figures.step.saturating_sub(origin.2);
        let by_steps = self
            .step_limit
            .filter(|&limit| limit > figures.step && steps_done > 0 && since > 0.0)
            .map(|limit| since * (limit - figures.step) as f64 / steps_done as f64);
        let eta = match (by_time, by_steps) {
            (Some(a), Some(b)) => format!("{:.0} s", a.min(b)),
            (Some(a), None) | (None, Some(a)) => format!("{a:.0} s"),
            (None, None) => "-".to_string(),
        };
        let line = format!(
            "step {:>7}  t {:.4e} / {:.4e} s  dt {:.3e} s  ksp {:>4}  particles {}  wall {:.1} s  ETA {}",
            figures.step,
            figures.time,
            figures.end_time,
            figures.dt,
            figures.ksp_iterations,
            figures.particles,
            wall,
            eta
        );
        if self.in_place {
            let mut stdout = std::io::stdout().lock();
            let _ = write!(stdout, "\r{line}\x1b[K").and_then(|()| stdout.flush());
        } else {
            crate::say!("{line}");
        }
    }
}
