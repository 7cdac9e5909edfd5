//! The dam break's measurement: the surge front and the height of the column at the left
//! wall against time, non-dimensional as Martin & Moyce (1952) plot them, written to
//! `front.csv` and summarised (against their data) in `summary.json`.
//!
//! Definitions (a = the column width, floor at y = 0, left wall at x = 0):
//!
//! - **front**: of the fluid particles whose centre lies within [`BAND_OVER_D0`] d0 of the
//!   floor (the two lowest rows), sorted by x, the last of the run that starts at the left
//!   wall and has no gap wider than the kernel radius r_e between neighbours in x; the front
//!   is that particle's x plus d0/2 (the fluid's edge, half a spacing beyond the outermost
//!   centre, as the column's face is at t = 0, so that Z(0) = 1). A particle more than r_e
//!   ahead of the rest shares no neighbour with it: that is splash, and is ignored.
//! - **column height**: the same along y for the fluid particles within
//!   [`BAND_OVER_D0`] d0 of the left wall, from the floor up; plus d0/2 (H(0) = 1).
//! - Non-dimensional: Z = front/a and T = t sqrt(2 g/a) (Martin & Moyce's n^2 = 2 scaling
//!   of the front, n = sqrt(2)); H = height/(2a), against tau = t sqrt(g/a) (their
//!   residual-column scaling, eta = h/(n^2 a), tau = t sqrt(g/a)).
//!
//! Samples are taken every `output.probe_interval` (every step when 0), with the probes. On
//! several ranks the band particles' coordinates are gathered to every rank (a band is
//! O(sqrt(N)) particles), so the result does not depend on the decomposition.

use crate::case::{Case, Geometry};
use crate::domain::exchange::all_gather_varcount;
use crate::particles::{ParticleKind, Particles};
use mpi::topology::SimpleCommunicator;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// Width of the bands along the floor and the left wall, in d0 (the two rows or columns of
/// particles next to the wall).
pub const BAND_OVER_D0: f64 = 2.0;

/// Martin & Moyce (1952), Phil. Trans. R. Soc. Lond. A 244, 312-324, Fig. 3: the surge front
/// of the n^2 = 2 column of a = 2.25 in, `(T, Z)` with T = t sqrt(2 g/a), Z = x/a, for
/// Z < 4 (a tank 4a long, as Koshizuka & Oka's). Values as digitised from the figure by
/// the PySPH project (pysph/examples/db_exp_data.py, `mm_data_2`).
pub const MARTIN_MOYCE_FRONT: [(f64, f64); 4] = [
    (0.832, 1.217),
    (1.219, 1.474),
    (1.997, 2.292),
    (2.547, 2.995),
];

/// The front and column-height series of a dam-break run.
#[derive(Clone, Debug)]
pub struct DamBreakFront {
    a: f64,
    d0: f64,
    gap: f64,
    gravity: f64,
    times: Vec<f64>,
    fronts: Vec<f64>,
    heights: Vec<f64>,
}

/// One Martin & Moyce point against the run.
#[derive(Clone, Debug, Serialize)]
pub struct FrontComparison {
    pub t_nondim: f64,
    pub z_experiment: f64,
    /// The run's Z at that T (linear interpolation between samples).
    pub z_run: f64,
    /// (z_run - z_experiment) / z_experiment.
    pub relative_error: f64,
}

/// What `summary.json` reports of a dam break (`results.dam_break`).
#[derive(Clone, Debug, Serialize)]
pub struct DamBreakFigures {
    pub column_width: f64,
    pub definition: String,
    pub samples: usize,
    /// The last sample: T, Z, H.
    pub final_t_nondim: f64,
    pub final_z: f64,
    pub final_h: f64,
    /// Martin & Moyce's n^2 = 2 points within the run's T.
    pub martin_moyce: Vec<FrontComparison>,
    /// The largest |relative_error| of those; `None` (null) when the run ended before the
    /// first of them, so that a run too short to compare reports no agreement.
    pub max_abs_relative_error: Option<f64>,
}

impl DamBreakFront {
    /// A recorder for a dam-break case, `None` for other geometries.
    pub fn for_case(case: &Case, d0: f64, re: f64) -> Option<DamBreakFront> {
        let Geometry::DamBreak(dam) = &case.geometry else {
            return None;
        };
        Some(DamBreakFront {
            a: dam.column_width,
            d0,
            gap: re,
            gravity: case.physics.gravity.magnitude(0.0).abs(),
            times: Vec::new(),
            fronts: Vec::new(),
            heights: Vec::new(),
        })
    }

    /// Records the front and the column height at `time` (collective: every rank calls it).
    pub fn record(&mut self, comm: &SimpleCommunicator, particles: &Particles, time: f64) {
        let band = BAND_OVER_D0 * self.d0;
        let mut floor_x = Vec::new();
        let mut wall_y = Vec::new();
        for i in particles.owned() {
            if particles.kind[i] != ParticleKind::Fluid {
                continue;
            }
            let r = particles.position[i];
            if r.y < band {
                floor_x.push(r.x);
            }
            if r.x < band {
                wall_y.push(r.y);
            }
        }
        let floor_x = all_gather_varcount(comm, &floor_x);
        let wall_y = all_gather_varcount(comm, &wall_y);
        self.times.push(time);
        self.fronts
            .push(contiguous_reach(floor_x, self.gap).map_or(0.0, |x| x + 0.5 * self.d0));
        self.heights
            .push(contiguous_reach(wall_y, self.gap).map_or(0.0, |y| y + 0.5 * self.d0));
    }

    /// The series so far, for a checkpoint: the times, the fronts and the heights.
    pub fn saved(&self) -> Vec<Vec<f64>> {
        vec![
            self.times.clone(),
            self.fronts.clone(),
            self.heights.clone(),
        ]
    }

    /// Continues the series `saved` ([`Self::saved`]) of the run a checkpoint was taken from.
    pub fn restore(&mut self, saved: &[Vec<f64>]) -> Result<(), String> {
        match saved {
            [times, fronts, heights]
                if fronts.len() == times.len() && heights.len() == times.len() =>
            {
                (self.times, self.fronts, self.heights) =
                    (times.clone(), fronts.clone(), heights.clone());
                Ok(())
            }
            _ => Err("the checkpoint holds no dam-break front series".into()),
        }
    }

    /// T = t sqrt(2 g/a).
    fn t_nondim(&self, time: f64) -> f64 {
        time * (2.0 * self.gravity / self.a).sqrt()
    }

    /// `front.csv`: t, T, front, Z, column height, H, tau (module doc).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(file, "time,T,front,Z,column_height,H,tau")?;
        let tau_scale = (self.gravity / self.a).sqrt();
        for ((&t, &front), &height) in self.times.iter().zip(&self.fronts).zip(&self.heights) {
            writeln!(
                file,
                "{t:.8e},{:.6e},{front:.6e},{:.6e},{height:.6e},{:.6e},{:.6e}",
                self.t_nondim(t),
                front / self.a,
                height / (2.0 * self.a),
                t * tau_scale
            )?;
        }
        file.flush()
    }

    /// The run's Z at non-dimensional time `t_nondim`, interpolated; `None` outside the
    /// samples.
    fn z_at(&self, t_nondim: f64) -> Option<f64> {
        let ts: Vec<f64> = self.times.iter().map(|&t| self.t_nondim(t)).collect();
        let k = ts.iter().position(|&t| t >= t_nondim)?;
        let z = |j: usize| self.fronts[j] / self.a;
        if k == 0 {
            return (ts[0] == t_nondim).then(|| z(0));
        }
        let w = (t_nondim - ts[k - 1]) / (ts[k] - ts[k - 1]);
        Some((1.0 - w) * z(k - 1) + w * z(k))
    }

    /// The figures for `summary.json`.
    pub fn figures(&self) -> DamBreakFigures {
        let martin_moyce: Vec<FrontComparison> = MARTIN_MOYCE_FRONT
            .iter()
            .filter_map(|&(t_nondim, z_experiment)| {
                self.z_at(t_nondim).map(|z_run| FrontComparison {
                    t_nondim,
                    z_experiment,
                    z_run,
                    relative_error: (z_run - z_experiment) / z_experiment,
                })
            })
            .collect();
        let last = self.times.len().checked_sub(1);
        DamBreakFigures {
            column_width: self.a,
            definition: format!(
                "front: largest x + d0/2 of the fluid within {BAND_OVER_D0} d0 of the floor, \
                 contiguous from the left wall (gaps <= r_e); height: the same along y at the \
                 left wall; Z = front/a, T = t sqrt(2g/a), H = height/(2a)"
            ),
            samples: self.times.len(),
            final_t_nondim: last.map_or(0.0, |k| self.t_nondim(self.times[k])),
            final_z: last.map_or(0.0, |k| self.fronts[k] / self.a),
            final_h: last.map_or(0.0, |k| self.heights[k] / (2.0 * self.a)),
            max_abs_relative_error: martin_moyce
                .iter()
                .map(|c| c.relative_error.abs())
                .reduce(f64::max),
            martin_moyce,
        }
    }
}

/// The largest of `values` reached from the smallest without a step wider than `gap`
/// between consecutive sorted values; `None` for no values.
pub fn contiguous_reach(mut values: Vec<f64>, gap: f64) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let mut reach = *values.first()?;
    for &v in &values[1..] {
        if v - reach > gap {
            break;
        }
        reach = v;
    }
    Some(reach)
}

#[cfg(test)]
mod tests {
    use super::{contiguous_reach, DamBreakFront, MARTIN_MOYCE_FRONT};

    fn recorder(times: Vec<f64>, fronts: Vec<f64>) -> DamBreakFront {
        let heights = vec![0.0; times.len()];
        DamBreakFront {
            a: 0.1,
            d0: 0.01,
            gap: 0.024,
            gravity: 9.81,
            times,
            fronts,
            heights,
        }
    }

    #[test]
    fn a_run_that_ends_before_the_first_experimental_point_reports_no_error() {
        let figures = recorder(vec![1e-3, 2e-3], vec![0.1, 0.1]).figures();
        assert!(figures.martin_moyce.is_empty());
        assert_eq!(figures.max_abs_relative_error, None);
        let empty = recorder(vec![], vec![]).figures();
        assert_eq!((empty.samples, empty.max_abs_relative_error), (0, None));
    }

    #[test]
    fn the_largest_error_is_read_over_the_experimental_points_in_the_run() {
        // A front that stands still at the start, x = a (Z = 1), over T = 0..3.2.
        let a: f64 = 0.1;
        let t_end = 3.2 / (2.0 * 9.81 / a).sqrt();
        let times: Vec<f64> = (0..=100).map(|k| t_end * k as f64 / 100.0).collect();
        let figures = recorder(times.clone(), vec![a; times.len()]).figures();
        let expected = MARTIN_MOYCE_FRONT
            .iter()
            .filter(|&&(t, _)| t <= 3.2)
            .map(|&(_, z)| ((1.0 - z) / z).abs())
            .fold(0.0, f64::max);
        assert!(!figures.martin_moyce.is_empty());
        assert!((figures.max_abs_relative_error.unwrap() - expected).abs() < 1e-12);
    }

    #[test]
    fn the_reach_stops_at_the_first_wide_gap() {
        let reach = contiguous_reach(vec![0.3, 0.1, 0.2, 0.9, 0.45], 0.2);
        assert_eq!(reach, Some(0.45));
        assert_eq!(contiguous_reach(vec![], 0.2), None);
        assert_eq!(contiguous_reach(vec![0.5], 0.2), Some(0.5));
    }
}
