//! The probes of a flow run: their time series, the analytical pressure beside them, their
//! statistics for `summary.json` and `probes.csv`.
//!
//! Analytical pressure: in a tank whose water fills its length `rho |g_d(t)| (h - y)`
//! (hydrostatic under the case's gravity, h the water depth; none for a narrower column,
//! which collapses). The model holds p = 0 on the free-surface row, whose centres lie d0/2
//! below h: a probe that reads the field at its own position reads about
//! `rho |g_d| d0 / 2` below this line, a `nearest-wall` probe on the floor reads the wall row
//! d0/2 below it, which makes up for the offset. A swaying tank has none (it sloshes). On a
//! jet's plate the stagnation pressure of Bernoulli, `rho U^2 / 2` (871 Pa for §4.3, 500 Pa
//! for §4.4), which the stagnation point reaches once the flow is steady; in the elliptical
//! drop the exact field `rho P(t) (1 - x^2/a^2 - y^2/b^2)` ([`super::elliptical_drop`]).
//!
//! Analytical surface height (wave gauges) in a tank whose water fills its length: the still
//! level h at rest; swaying under constant gravity, h plus the linear solution's elevation
//! ([`super::sloshing`]), which holds while the waves are small against h and L.
//!
//! Jets ([`SteadyFigures`]): the steady value is the mean over the last 30 % of the run,
//! `[0.7 t_end, t_end]`; the noise figure is the standard deviation of the samples about it.
//! The window must start after the jet has reached the plate (`D / U`, reported beside it);
//! the case files choose their end times so that it does, with room for the impact transient.

use super::elliptical_drop::ExactDrop;
use super::sloshing::LinearSloshing;
use crate::case::{Case, Geometry, Probe, ProbeQuantity};
use crate::checkpoint::ProbeState;
use crate::particles::Vector;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The share of a jet run, counted back from its end, over which the steady value is taken.
pub const STEADY_WINDOW_SHARE: f64 = 0.3;

/// The steady stagnation pressure of a jet probe.
#[derive(Clone, Debug, Serialize)]
pub struct SteadyFigures {
    /// `last 30 % of the run`.
    pub window: String,
    pub window_start: f64,
    pub window_end: f64,
    pub samples: usize,
    /// When the jet's front reaches the plate at the jet velocity, `D / U` (s).
    pub jet_arrival_time: f64,
    pub window_after_arrival: bool,
    /// Mean over the window (Pa), `rho U^2 / 2`, and (mean - that) / that.
    pub steady_value: f64,
    pub analytic: f64,
    pub relative_error: f64,
    /// Standard deviation of the samples about the steady value (Pa), and over `rho U^2/2`.
    pub noise: f64,
    pub relative_noise: f64,
}

/// Statistics of one probe over the run.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeStatistics {
    pub name: String,
    pub quantity: ProbeQuantity,
    pub samples: usize,
    /// Pressure probes in a tank (and in the elliptical drop, against its exact field): RMSE
    /// against `rho |g_d(t)| (h - y)` over the whole run (as
    /// the paper's Table 1) and after the start-up transient (t > 0.01 s).
    pub rmse_vs_analytic: Option<f64>,
    pub rmse_vs_analytic_after_transient: Option<f64>,
    /// Mean of the probe and of the analytical value over the last [`MEAN_WINDOW`].
    pub mean_last_window: f64,
    pub analytic_mean_last_window: Option<f64>,
    /// PND probes: max and mean of |n/n0 - 1|.
    pub max_abs_deviation_from_one: Option<f64>,
    pub mean_abs_deviation_from_one: Option<f64>,
    /// Pressure probes of a jet: the steady value and the noise.
    pub steady: Option<SteadyFigures>,
}

/// The sampled time series of every probe.
pub struct ProbeSeries {
    pub times: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub analytic: Vec<Option<Vec<f64>>>,
}

impl ProbeSeries {
    /// The series so far, for a checkpoint.
    pub fn to_state(&self) -> ProbeState {
        ProbeState {
            times: self.times.clone(),
            values: self.values.clone(),
            analytic: self.analytic.clone(),
        }
    }

    /// Empty series for the probes of `case`, with an analytical column for every pressure
    /// probe that has one.
    pub fn new(case: &Case) -> ProbeSeries {
        ProbeSeries {
            times: Vec::new(),
            values: vec![Vec::new(); case.probes.len()],
            analytic: case
                .probes
                .iter()
                .map(|p| analytic_value(case, p, 0.0).map(|_| Vec::new()))
                .collect(),
        }
    }

    /// Records every probe of `case` at time `t`: `value_of(probe)` (NaN where no particle
    /// qualifies), and the analytical value beside the probes that have one. Collective when
    /// `value_of` is (a sample over the ranks).
    pub fn record(&mut self, case: &Case, t: f64, mut value_of: impl FnMut(&Probe) -> f64) {
        self.times.push(t);
        for (k, probe) in case.probes.iter().enumerate() {
            self.values[k].push(value_of(probe));
            if let Some(analytic) = self.analytic[k].as_mut() {
                analytic.push(analytic_value(case, probe, t).unwrap_or(0.0));
            }
        }
    }
}

/// The analytical value of `probe` at `time` (module docs), if it has one: the pressure
/// probes' below, and a wave gauge's surface in a full tank, the still level at rest and the
/// linear solution of [`LinearSloshing`] when it sways.
pub fn analytic_value(case: &Case, probe: &Probe, time: f64) -> Option<f64> {
    match probe.quantity {
        ProbeQuantity::Pressure => analytic_pressure(case, probe.position, time),
        ProbeQuantity::SurfaceHeight => {
            let tank = case.geometry.as_tank()?;
            if tank.water_column_width() < tank.length {
                return None;
            }
            match (&case.physics.excitation, LinearSloshing::of_case(case)) {
                (None, _) => Some(tank.water_depth),
                (Some(_), Some(linear)) => {
                    Some(tank.water_depth + linear.elevation(probe.position[0], time))
                }
                (Some(_), None) => None,
            }
        }
        _ => None,
    }
}

/// The analytical pressure at the probe position `[x, y]` (module docs), if the geometry has
/// one.
pub fn analytic_pressure(case: &Case, position: [f64; 2], time: f64) -> Option<f64> {
    let rho = case.physics.density;
    match &case.geometry {
        // hydrostatic only where the water fills the tank's length and the tank is at rest: a
        // narrower column collapses (a dam break), a swaying tank sloshes, and neither
        // pressure has a closed form
        Geometry::Tank(tank)
            if tank.water_column_width() >= tank.length && case.physics.excitation.is_none() =>
        {
            Some(
                rho * case.physics.gravity.magnitude(time).abs() * (tank.water_depth - position[1]),
            )
        }
        Geometry::Jet(jet) => Some(0.5 * rho * jet.jet_velocity * jet.jet_velocity),
        Geometry::EllipticalDrop(_) => {
            let exact = ExactDrop::of_case(case)?.at(time);
            Some(exact.pressure(rho, Vector::new(position[0], position[1])))
        }
        _ => None,
    }
}

/// The largest of `values` (0 for none), NaN if any is NaN: `f64::max` alone drops NaN, so
/// a probe that read nothing (NaN samples) would report 0.
fn max_propagating_nan(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, |largest: f64, v| {
        if largest.is_nan() || v.is_nan() {
            f64::NAN
        } else {
            largest.max(v)
        }
    })
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n).sqrt()
}

/// The steady value and noise of a jet's pressure series (module docs).
fn steady_figures(case: &Case, times: &[f64], values: &[f64], end: f64) -> Option<SteadyFigures> {
    let Geometry::Jet(jet) = &case.geometry else {
        return None;
    };
    let start = (1.0 - STEADY_WINDOW_SHARE) * end;
    let window: Vec<f64> = times
        .iter()
        .zip(values)
        .filter(|(&t, v)| t >= start && v.is_finite())
        .map(|(_, &v)| v)
        .collect();
    // NaN samples (no particle to read) are left out and `samples` counts the others; with
    // none left the steady value and the noise are NaN, not 0
    let n = window.len() as f64;
    let mean = window.iter().sum::<f64>() / n;
    let noise = (window.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let analytic = analytic_pressure(case, [0.0, 0.0], end)?;
    let arrival = jet.plate_distance / jet.jet_velocity;
    Some(SteadyFigures {
        window: format!("last {:.0} % of the run", 100.0 * STEADY_WINDOW_SHARE),
        window_start: start,
        window_end: end,
        samples: window.len(),
        jet_arrival_time: arrival,
        window_after_arrival: start > arrival,
        steady_value: mean,
        analytic,
        relative_error: (mean - analytic) / analytic,
        noise,
        relative_noise: noise / analytic,
    })
}

/// The window of `mean_last_window` (s): the samples at `t >= end - MEAN_WINDOW`, which is
/// every sample of a run shorter than that.
pub const MEAN_WINDOW: f64 = 0.1;

/// The statistics of every probe of a run that ended at `end`.
pub fn probe_statistics(case: &Case, series: &ProbeSeries, end: f64) -> Vec<ProbeStatistics> {
    let window_start = end - MEAN_WINDOW;
    let transient_end = 0.01;
    let rmse_against_analytic = matches!(
        case.geometry,
        Geometry::Tank(_) | Geometry::EllipticalDrop(_)
    );
    case.probes
        .iter()
        .enumerate()
        .map(|(k, probe)| {
            let values = &series.values[k];
            let in_window: Vec<usize> = (0..values.len())
                .filter(|&s| series.times[s] >= window_start)
                .collect();
            let mean_of = |v: &[f64]| {
                in_window.iter().map(|&s| v[s]).sum::<f64>() / in_window.len().max(1) as f64
            };
            let after: Vec<usize> = (0..values.len())
                .filter(|&s| series.times[s] > transient_end)
                .collect();
            let analytic = series.analytic[k].as_ref();
            let rmse_analytic = analytic.filter(|_| rmse_against_analytic);
            let pick = |v: &[f64], idx: &[usize]| idx.iter().map(|&s| v[s]).collect::<Vec<_>>();
            let pnd = probe.quantity == ProbeQuantity::PndRatio;
            let pressure = probe.quantity == ProbeQuantity::Pressure;
            ProbeStatistics {
                name: probe.name.clone(),
                quantity: probe.quantity,
                samples: values.len(),
                rmse_vs_analytic: rmse_analytic.map(|a| rmse(values, a)),
                rmse_vs_analytic_after_transient: rmse_analytic
                    .map(|a| rmse(&pick(values, &after), &pick(a, &after))),
                mean_last_window: mean_of(values),
                analytic_mean_last_window: analytic.map(|a| mean_of(a)),
                max_abs_deviation_from_one: pnd
                    .then(|| max_propagating_nan(values.iter().map(|v| (v - 1.0).abs()))),
                mean_abs_deviation_from_one: pnd.then(|| {
                    values.iter().map(|v| (v - 1.0).abs()).sum::<f64>() / values.len().max(1) as f64
                }),
                steady: pressure
                    .then(|| steady_figures(case, &series.times, values, end))
                    .flatten(),
            }
        })
        .collect()
}

/// `probes.csv`: time, then every probe's value (and its analytical value, if any).
pub fn write_probe_csv(path: &Path, case: &Case, series: &ProbeSeries) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(file, "time")?;
    for (k, probe) in case.probes.iter().enumerate() {
        let quantity = serde_json::to_value(probe.quantity)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        write!(file, ",{}.{}", probe.name, quantity)?;
        if series.analytic[k].is_some() {
            write!(file, ",{}.analytic", probe.name)?;
        }
    }
    writeln!(file)?;
    for (s, t) in series.times.iter().enumerate() {
        write!(file, "{t:.8e}")?;
        for (k, values) in series.values.iter().enumerate() {
            write!(file, ",{:.8e}", values[s])?;
            if let Some(analytic) = &series.analytic[k] {
                write!(file, ",{:.8e}", analytic[s])?;
            }
        }
        writeln!(file)?;
    }
    file.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(file: &str) -> Case {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cases")
            .join(file);
        let text = std::fs::read_to_string(&path).expect("case file");
        Case::from_str(&text, &path).expect("valid case")
    }

    /// The hydrostatic tank's probes (A: pressure, B: pnd-ratio) over three samples, B as
    /// given, A at its analytical value.
    fn tank_statistics(b: [f64; 3]) -> ProbeStatistics {
        let case = case("hydrostatic.toml");
        assert_eq!(case.probes[1].quantity, ProbeQuantity::PndRatio);
        let mut series = ProbeSeries::new(&case);
        for (s, t) in [0.0, 0.05, 0.1].into_iter().enumerate() {
            series.times.push(t);
            let exact = analytic_pressure(&case, case.probes[0].position, t).unwrap();
            series.values[0].push(exact);
            series.analytic[0].as_mut().unwrap().push(exact);
            series.values[1].push(b[s]);
        }
        probe_statistics(&case, &series, 0.1).remove(1)
    }

    #[test]
    fn a_pnd_probe_with_nan_samples_reports_nan_not_zero() {
        let finite = tank_statistics([1.0, 1.02, 0.99]);
        let max = finite.max_abs_deviation_from_one.unwrap();
        let mean = finite.mean_abs_deviation_from_one.unwrap();
        assert!((max - 0.02).abs() < 1e-12, "{max}");
        assert!((mean - 0.01).abs() < 1e-12, "{mean}");
        for b in [[f64::NAN; 3], [1.0, f64::NAN, 1.01], [f64::NAN, 1.0, 1.0]] {
            let s = tank_statistics(b);
            assert!(s.max_abs_deviation_from_one.unwrap().is_nan(), "{b:?}");
            assert!(s.mean_abs_deviation_from_one.unwrap().is_nan(), "{b:?}");
            assert!(s.mean_last_window.is_nan(), "{b:?}");
        }
        assert_eq!(max_propagating_nan([]), 0.0);
    }

    /// A jet's steady window over the samples that read a value: NaN ones are not counted,
    /// and with none the steady value is NaN (it was 0, an error of exactly -100 %).
    #[test]
    fn a_jet_probe_steady_value_skips_nan_samples_and_is_nan_without_any() {
        let case = case("jet-coarse.toml");
        let end = 1.0;
        let times: Vec<f64> = (0..=10).map(|k| 0.1 * k as f64).collect();
        // the window is [0.7, 1.0]: four samples, two of them NaN
        let mut values = vec![100.0; 11];
        values[8] = f64::NAN;
        values[10] = f64::NAN;
        values[7] = 860.0;
        values[9] = 880.0;
        let steady = steady_figures(&case, &times, &values, end).unwrap();
        assert_eq!(steady.samples, 2);
        assert!(
            (steady.steady_value - 870.0).abs() < 1e-9,
            "{}",
            steady.steady_value
        );
        assert!((steady.noise - 10.0).abs() < 1e-9, "{}", steady.noise);
        let steady = steady_figures(&case, &times, &[f64::NAN; 11], end).unwrap();
        assert_eq!(steady.samples, 0);
        assert!(steady.steady_value.is_nan() && steady.noise.is_nan());
        assert!(steady.relative_error.is_nan());
    }
}
