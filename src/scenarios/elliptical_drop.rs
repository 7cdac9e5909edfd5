//! The elliptical drop (Monaghan 1994, "Simulating free surface flows with SPH", J. Comput.
//! Phys. 110): its exact solution, and the run's shape and pressure against it, written to
//! `drop.csv` and summarised in `summary.json` (`results.elliptical_drop`).
//!
//! **Exact solution.** An inviscid patch, no gravity, `p = 0` on its free surface, moving with
//! `u = (A x, -A y)` (divergence-free) stays an ellipse `x^2/a^2 + y^2/b^2 <= 1` with
//!
//! ```text
//! da/dt = A a,   b = R^2 / a   (area conserved),   dA/dt = A^2 (b^2 - a^2) / (a^2 + b^2)
//! p(x, y, t) = rho P(t) (1 - x^2/a^2 - y^2/b^2),   P = A^2 a^2 b^2 / (a^2 + b^2)
//! ```
//!
//! from Euler's equation (`Du/Dt = (A' + A^2) x`, `Dv/Dt = (A^2 - A') y`) and `p = 0` on the
//! whole ellipse. At t = 0, `a = b = R`, `A = A0` and the centre pressure is
//! `rho A0^2 R^2 / 2`. The kinetic energy `rho pi a b A^2 (a^2 + b^2) / 8` is conserved (the
//! free surface does no work), so `A^2 (a^2 + b^2) = 2 A0^2 R^2`: the unit tests check the
//! integration against it. The ODE is integrated by classical RK4 from t = 0 in steps of at
//! most `1e-3 / A0` (error far below 1e-9 of a for A0 t <= 10).
//!
//! **The run's semi-axes** are read from the fluid's second moments: under the exact flow
//! every particle moves with the linear map `x -> (a/R) x, y -> (b/R) y`, so
//! `a_run = R sqrt(sum x^2 / sum x0^2)` and `b_run = R sqrt(sum y^2 / sum y0^2)` equal a and b
//! exactly, whatever the lattice, with the sums over the fluid particles now and at t = 0
//! (the centroid stays at the origin by symmetry). **The pressure error** of a sample is
//! `sqrt(mean_i (p_i - p(x_i, y_i, t))^2) / (rho P(t))` over every fluid particle, the exact
//! field at each particle's own position (0 outside the exact ellipse).

use crate::case::{Case, Geometry};
use crate::particles::{ParticleKind, Particles, Vector};
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The largest RK4 step, in units of 1/A0.
const RK4_STEP_TIMES_A0: f64 = 1e-3;

/// The exact drop: initial radius R and stretch rate A0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactDrop {
    pub radius: f64,
    pub stretch_rate: f64,
}

/// The exact drop at one time: semi-axes a (along x), b (along y) and the stretch rate A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropState {
    pub a: f64,
    pub b: f64,
    pub rate: f64,
}

impl DropState {
    /// P = A^2 a^2 b^2 / (a^2 + b^2): the centre pressure over rho.
    pub fn centre_pressure_over_rho(&self) -> f64 {
        let (a2, b2) = (self.a * self.a, self.b * self.b);
        self.rate * self.rate * a2 * b2 / (a2 + b2)
    }

    /// The exact pressure at `position` (0 outside the ellipse).
    pub fn pressure(&self, rho: f64, position: Vector) -> f64 {
        let shape = 1.0 - (position.x / self.a).powi(2) - (position.y / self.b).powi(2);
        rho * self.centre_pressure_over_rho() * shape.max(0.0)
    }
}

impl ExactDrop {
    /// The drop of an elliptical-drop case, `None` for other geometries.
    pub fn of_case(case: &Case) -> Option<ExactDrop> {
        match &case.geometry {
            Geometry::EllipticalDrop(drop) => Some(ExactDrop {
                radius: drop.radius,
                stretch_rate: drop.stretch_rate,
            }),
            _ => None,
        }
    }

    /// The state at time `t >= 0` (module doc: RK4 on (a, A), b = R^2/a).
    pub fn at(&self, t: f64) -> DropState {
        let r2 = self.radius * self.radius;
        let derivative = |a: f64, rate: f64| {
            let b = r2 / a;
            let (a2, b2) = (a * a, b * b);
            (rate * a, rate * rate * (b2 - a2) / (a2 + b2))
        };
        let steps = (t.max(0.0) * self.stretch_rate / RK4_STEP_TIMES_A0)
            .ceil()
            .max(1.0);
        let h = t.max(0.0) / steps;
        let (mut a, mut rate) = (self.radius, self.stretch_rate);
        for _ in 0..steps as usize {
            let k1 = derivative(a, rate);
            let k2 = derivative(a + 0.5 * h * k1.0, rate + 0.5 * h * k1.1);
            let k3 = derivative(a + 0.5 * h * k2.0, rate + 0.5 * h * k2.1);
            let k4 = derivative(a + h * k3.0, rate + h * k3.1);
            a += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            rate += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        DropState { a, b: r2 / a, rate }
    }
}

/// The run's shape and pressure against the exact drop, sample by sample.
#[derive(Clone, Debug)]
pub struct DropRecorder {
    exact: ExactDrop,
    density: f64,
    /// sum x^2 and sum y^2 over the fluid at t = 0.
    initial_moments: (f64, f64),
    times: Vec<f64>,
    run_axes: Vec<(f64, f64)>,
    exact_states: Vec<DropState>,
    pressure_errors: Vec<f64>,
}

/// What `summary.json` reports of an elliptical drop (`results.elliptical_drop`).
#[derive(Clone, Debug, Serialize)]
pub struct DropFigures {
    pub radius: f64,
    pub stretch_rate: f64,
    pub definition: String,
    pub samples: usize,
    /// The last sample: A0 t, the run's and the exact semi-axes over R.
    pub final_a0_t: f64,
    pub final_a_over_r: f64,
    pub final_a_over_r_exact: f64,
    pub final_b_over_r: f64,
    pub final_b_over_r_exact: f64,
    /// The largest |a_run/a - 1| and |b_run/b - 1| over the samples.
    pub max_abs_relative_error_a: f64,
    pub max_abs_relative_error_b: f64,
    /// The pressure error (module doc) at the last sample and its mean over the samples.
    pub final_pressure_error: f64,
    pub mean_pressure_error: f64,
}

/// (sum x^2, sum y^2, sum of squared pressure errors, fluid count) over the owned fluid.
fn local_sums(particles: &Particles, exact: Option<(&DropState, f64)>) -> [f64; 4] {
    let mut sums = [0.0; 4];
    for i in particles.owned() {
        if particles.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let r = particles.position[i];
        sums[0] += r.x * r.x;
        sums[1] += r.y * r.y;
        if let Some((state, rho)) = exact {
            let error = particles.pressure[i] - state.pressure(rho, r);
            sums[2] += error * error;
        }
        sums[3] += 1.0;
    }
    sums
}

fn global_sums(comm: &SimpleCommunicator, local: [f64; 4]) -> [f64; 4] {
    let mut global = [0.0; 4];
    comm.all_reduce_into(&local[..], &mut global[..], SystemOperation::sum());
    global
}

impl DropRecorder {
    /// A recorder for an elliptical-drop case started from `particles` at t = 0 (collective),
    /// `None` for other geometries.
    pub fn for_case(
        case: &Case,
        comm: &SimpleCommunicator,
        particles: &Particles,
    ) -> Option<DropRecorder> {
        let exact = ExactDrop::of_case(case)?;
        let sums = global_sums(comm, local_sums(particles, None));
        Some(DropRecorder {
            exact,
            density: case.physics.density,
            initial_moments: (sums[0], sums[1]),
            times: Vec::new(),
            run_axes: Vec::new(),
            exact_states: Vec::new(),
            pressure_errors: Vec::new(),
        })
    }

    /// Records the semi-axes and the pressure error at `time` (collective).
    pub fn record(&mut self, comm: &SimpleCommunicator, particles: &Particles, time: f64) {
        let state = self.exact.at(time);
        let sums = global_sums(comm, local_sums(particles, Some((&state, self.density))));
        let radius = self.exact.radius;
        let (x0, y0) = self.initial_moments;
        self.times.push(time);
        self.run_axes.push((
            radius * (sums[0] / x0).sqrt(),
            radius * (sums[1] / y0).sqrt(),
        ));
        let centre = self.density * state.centre_pressure_over_rho();
        self.pressure_errors
            .push((sums[2] / sums[3].max(1.0)).sqrt() / centre);
        self.exact_states.push(state);
    }

    /// The comparison so far, for a checkpoint: the initial moments (sum x^2, sum y^2 at
    /// t = 0, which a restart cannot take from its particles), then per sample the time, the
    /// run's semi-axes, the exact state and the pressure error, one column each.
    pub fn saved(&self) -> Vec<Vec<f64>> {
        let column = |f: &dyn Fn(usize) -> f64| (0..self.times.len()).map(f).collect();
        vec![
            vec![self.initial_moments.0, self.initial_moments.1],
            self.times.clone(),
            column(&|k| self.run_axes[k].0),
            column(&|k| self.run_axes[k].1),
            column(&|k| self.exact_states[k].a),
            column(&|k| self.exact_states[k].b),
            column(&|k| self.exact_states[k].rate),
            self.pressure_errors.clone(),
        ]
    }

    /// Continues the comparison `saved` ([`Self::saved`]) of the run a checkpoint was taken
    /// from.
    pub fn restore(&mut self, saved: &[Vec<f64>]) -> Result<(), String> {
        let [moments, times, run_a, run_b, exact_a, exact_b, exact_rate, errors] = saved else {
            return Err("the checkpoint holds no elliptical-drop comparison".into());
        };
        let n = times.len();
        if moments.len() != 2
            || [run_a, run_b, exact_a, exact_b, exact_rate, errors]
                .iter()
                .any(|column| column.len() != n)
        {
            return Err("the checkpoint's elliptical-drop comparison is malformed".into());
        }
        self.initial_moments = (moments[0], moments[1]);
        self.times = times.clone();
        self.run_axes = run_a.iter().copied().zip(run_b.iter().copied()).collect();
        self.exact_states = (0..n)
            .map(|k| DropState {
                a: exact_a[k],
                b: exact_b[k],
                rate: exact_rate[k],
            })
            .collect();
        self.pressure_errors = errors.clone();
        Ok(())
    }

    /// `drop.csv`: t, A0 t, a/R and b/R of the run and exact, the exact centre pressure, the
    /// pressure error (module doc).
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(
            file,
            "time,A0_t,a_over_R,a_over_R_exact,b_over_R,b_over_R_exact,centre_pressure_exact,pressure_error"
        )?;
        let radius = self.exact.radius;
        for k in 0..self.times.len() {
            let (state, (a, b)) = (&self.exact_states[k], self.run_axes[k]);
            writeln!(
                file,
                "{:.8e},{:.6e},{:.8e},{:.8e},{:.8e},{:.8e},{:.6e},{:.6e}",
                self.times[k],
                self.times[k] * self.exact.stretch_rate,
                a / radius,
                state.a / radius,
                b / radius,
                state.b / radius,
                self.density * state.centre_pressure_over_rho(),
                self.pressure_errors[k]
            )?;
        }
        file.flush()
    }

    /// The figures of the run so far.
    pub fn figures(&self) -> DropFigures {
        let radius = self.exact.radius;
        let relative = |k: usize| {
            let (state, (a, b)) = (&self.exact_states[k], self.run_axes[k]);
            (a / state.a - 1.0, b / state.b - 1.0)
        };
        let samples = self.times.len();
        let last = samples.checked_sub(1);
        let largest = |pick: fn((f64, f64)) -> f64| {
            (0..samples)
                .map(|k| pick(relative(k)).abs())
                .fold(0.0, f64::max)
        };
        DropFigures {
            radius,
            stretch_rate: self.exact.stretch_rate,
            definition: "semi-axes from the fluid's second moments, a_run = R sqrt(sum x^2 / \
                         sum x0^2), b_run likewise in y, against Monaghan's (1994) exact \
                         ellipse; pressure error: rms over the fluid particles of p_i less \
                         the exact field at x_i, over the exact centre pressure"
                .to_string(),
            samples,
            final_a0_t: last.map_or(0.0, |k| self.times[k] * self.exact.stretch_rate),
            final_a_over_r: last.map_or(1.0, |k| self.run_axes[k].0 / radius),
            final_a_over_r_exact: last.map_or(1.0, |k| self.exact_states[k].a / radius),
            final_b_over_r: last.map_or(1.0, |k| self.run_axes[k].1 / radius),
            final_b_over_r_exact: last.map_or(1.0, |k| self.exact_states[k].b / radius),
            max_abs_relative_error_a: largest(|(a, _)| a),
            max_abs_relative_error_b: largest(|(_, b)| b),
            final_pressure_error: last.map_or(0.0, |k| self.pressure_errors[k]),
            mean_pressure_error: self.pressure_errors.iter().sum::<f64>() / samples.max(1) as f64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DROP: ExactDrop = ExactDrop {
        radius: 1.0,
        stretch_rate: 1.0,
    };

    /// The kinetic energy integral A^2 (a^2 + b^2) = 2 A0^2 R^2 holds along the integration
    /// (which keeps a b = R^2 by construction), from a = b = R, A = A0.
    #[test]
    fn the_integration_keeps_energy_and_area() {
        let start = DROP.at(0.0);
        assert_eq!((start.a, start.b, start.rate), (1.0, 1.0, 1.0));
        for t in [0.25, 0.76, 1.0, 2.0, 3.0] {
            let s = DROP.at(t);
            let energy = s.rate * s.rate * (s.a * s.a + s.b * s.b);
            assert!((energy - 2.0).abs() < 1e-9, "t = {t}: {energy}");
        }
    }

    /// An independent route to a(t): with the energy integral, A = A0 R sqrt(2/(a^2 + b^2))
    /// depends on a alone, so t(a) = int_R^a da' / (A(a') a') (Simpson's rule here) inverts
    /// the integration; and the flow is the same in A0 t for every A0 (Monaghan's
    /// A0 = 100 1/s to t = 0.0076 s is A0 t = 0.76).
    #[test]
    fn the_time_to_reach_a_semi_axis_by_quadrature() {
        let s = DROP.at(0.76);
        let rate = |a: f64| (2.0 / (a * a + 1.0 / (a * a))).sqrt();
        let n = 2000;
        let h = (s.a - 1.0) / n as f64;
        let f = |k: usize| {
            let a = 1.0 + k as f64 * h;
            1.0 / (rate(a) * a)
        };
        let simpson: f64 = (0..=n)
            .map(|k| {
                let weight = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                weight * f(k)
            })
            .sum::<f64>()
            * h
            / 3.0;
        assert!((simpson - 0.76).abs() < 1e-9, "t(a = {}) = {simpson}", s.a);
        let fast = ExactDrop {
            radius: 1.0,
            stretch_rate: 100.0,
        }
        .at(0.0076);
        assert!((fast.a - s.a).abs() < 1e-9);
        assert!((fast.rate / 100.0 - s.rate).abs() < 1e-9);
    }

    /// The pressure: rho A0^2 R^2 / 2 at the centre at t = 0, 0 on and outside the ellipse.
    #[test]
    fn the_exact_pressure_field() {
        let s = DROP.at(0.0);
        assert!((s.pressure(1000.0, Vector::zeros()) - 500.0).abs() < 1e-12);
        assert!((s.pressure(1000.0, Vector::new(0.6, 0.0)) - 500.0 * 0.64).abs() < 1e-9);
        assert_eq!(s.pressure(1000.0, Vector::new(1.0, 0.5)), 0.0);
        let later = DROP.at(1.0);
        let on_surface = Vector::new(later.a * 0.6, later.b * 0.8);
        assert!(later.pressure(1000.0, on_surface).abs() < 1e-9);
    }
}
