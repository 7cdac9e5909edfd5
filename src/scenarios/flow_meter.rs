//! What the benchmarks read from a flow run: the wall time of each of the last steps, the
//! phases over those steps, the KSP iterations of their solves, and the peak memory.
//!
//! "A fixed number of steps from a developed state": a run may stop after `--max-steps N`
//! ([`RunLimits`]); the meter keeps the last `--timed-steps M` steps (default
//! [`DEFAULT_TIMED_STEPS`]), so the first `N - M` steps are a warm-up that the figures leave
//! out (the first solve's set-up of BoomerAMG, the start-up pressure transient, page faults
//! of the first allocations). The run's `wall_time_phases` still cover the whole run.
//!
//! Peak memory: `VmHWM` of `/proc/self/status` (the resident-set high-water mark, the same
//! figure as `getrusage`'s `ru_maxrss`, read without `unsafe`), per rank, then the largest
//! and the sum over ranks.

use crate::domain::{Domain, MpiDomain};
use crate::timing::PhaseTimes;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};
use std::time::Instant;

/// Steps timed at the end of a run when `--timed-steps` is not given.
pub const DEFAULT_TIMED_STEPS: usize = 20;

/// Limits a run by the command line, beside the case's end time.
#[derive(Clone, Copy, Debug)]
pub struct RunLimits {
    /// Stop after this many steps even before `time.end` (the summary's status then says
    /// so).
    pub max_steps: Option<usize>,
    /// Steps, counted back from the last, that [`StepMeter`] reports.
    pub timed_steps: usize,
}

impl Default for RunLimits {
    fn default() -> RunLimits {
        RunLimits {
            max_steps: None,
            timed_steps: DEFAULT_TIMED_STEPS,
        }
    }
}

/// The last steps of a run, timed.
#[derive(Clone, Debug, Serialize)]
pub struct StepTiming {
    /// Steps timed (the last of the run; fewer when the run had fewer).
    pub timed_steps: usize,
    /// Steps before them (warm-up, not timed here).
    pub warm_up_steps: usize,
    /// Wall time of each timed step (s), rank 0's clock (every step ends in collectives).
    pub step_wall_times: Vec<f64>,
    pub median_step_wall_time: f64,
    /// Mean wall time per timed step in each phase (s).
    pub phases_per_step: BTreeMap<String, f64>,
    /// KSP iterations of the timed steps' solves: median.
    pub ksp_iterations_median: f64,
}

/// Records the wall time and the phase clock at the start of each of the last steps.
#[derive(Debug)]
pub struct StepMeter {
    window: usize,
    started: Option<(Instant, PhaseTimes)>,
    /// (phases at the step's start, the step's wall time), the last `window` steps.
    steps: VecDeque<(PhaseTimes, f64)>,
    total_steps: usize,
}

impl StepMeter {
    pub fn new(window: usize) -> StepMeter {
        StepMeter {
            window: window.max(1),
            started: None,
            steps: VecDeque::with_capacity(window.max(1) + 1),
            total_steps: 0,
        }
    }

    /// Marks the start of a step.
    pub fn begin(&mut self, phases: &PhaseTimes) {
        self.started = Some((Instant::now(), phases.clone()));
    }

    /// Marks the end of the step begun last.
    pub fn end(&mut self) {
        if let Some((start, phases)) = self.started.take() {
            self.steps
                .push_back((phases, start.elapsed().as_secs_f64()));
            self.total_steps += 1;
            if self.steps.len() > self.window {
                self.steps.pop_front();
            }
        }
    }

    /// The timing of the kept steps; `phases` is the clock now (after the last step),
    /// `iterations` every step's KSP iterations in order.
    pub fn report(&self, phases: &PhaseTimes, iterations: &[i32]) -> StepTiming {
        let timed = self.steps.len();
        let walls: Vec<f64> = self.steps.iter().map(|(_, wall)| *wall).collect();
        let mut phases_per_step = BTreeMap::new();
        if let Some((first, _)) = self.steps.front() {
            for (name, seconds) in phases.iter() {
                let spent = seconds - first.get(name);
                phases_per_step.insert(name.to_string(), spent / timed as f64);
            }
        }
        let last_iterations = &iterations[iterations.len().saturating_sub(timed)..];
        StepTiming {
            timed_steps: timed,
            warm_up_steps: self.total_steps - timed,
            median_step_wall_time: median(&walls),
            step_wall_times: walls,
            phases_per_step,
            ksp_iterations_median: median(
                &last_iterations
                    .iter()
                    .map(|&i| f64::from(i))
                    .collect::<Vec<_>>(),
            ),
        }
    }
}

/// The median (0 for none).
fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Peak resident memory over the ranks (module doc).
#[derive(Clone, Debug, Serialize)]
pub struct PeakMemory {
    pub source: &'static str,
    /// The largest rank's peak (bytes).
    pub max_rank_bytes: f64,
    /// The sum of every rank's peak (bytes).
    pub total_bytes: f64,
    /// `total_bytes` / particles.
    pub bytes_per_particle: f64,
}

/// This process's `VmHWM` (bytes), `None` where `/proc/self/status` has none.
pub fn resident_high_water_mark() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kilobytes: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kilobytes * 1024.0)
}

/// Peak memory over the ranks of `domain` (collective), per particle of `particles`.
pub fn peak_memory(domain: &MpiDomain, particles: usize) -> PeakMemory {
    let own = resident_high_water_mark().unwrap_or(f64::NAN);
    let total = domain.sum(own);
    PeakMemory {
        source: "VmHWM of /proc/self/status, per rank",
        max_rank_bytes: domain.max(own),
        total_bytes: total,
        bytes_per_particle: total / particles.max(1) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_meter_keeps_the_last_steps_and_their_phases() {
        let mut phases = PhaseTimes::default();
        let mut meter = StepMeter::new(2);
        for step in 0..5 {
            meter.begin(&phases);
            phases.add("solve", 1.0 + step as f64);
            meter.end();
        }
        let report = meter.report(&phases, &[1, 2, 3, 4, 5]);
        assert_eq!((report.timed_steps, report.warm_up_steps), (2, 3));
        // The last two steps spent 4 and 5 s in the solve: 4.5 s per step.
        assert!((report.phases_per_step["solve"] - 4.5).abs() < 1e-12);
        assert_eq!(report.ksp_iterations_median, 4.5);
    }

    #[test]
    fn this_process_has_a_high_water_mark() {
        let bytes = resident_high_water_mark().unwrap();
        assert!(bytes > 1e5, "{bytes}");
    }
}
