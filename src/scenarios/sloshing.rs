//! Linear sloshing in a swaying rectangular tank: the free surface the `surface-height`
//! probes of a swaying tank are compared with.
//!
//! Potential flow in the tank's frame (x in [0, L] from the left wall, the still surface at
//! depth h above the floor), linearised about rest, under gravity g and the sway
//! `X(t) = A sin(w t)` from rest (Faltinsen 1978; Faltinsen & Timokha, "Sloshing", 2009,
//! ch. 5). With `k_n = n pi / L` and the natural frequencies `w_n^2 = g k_n tanh(k_n h)`,
//! expanding x in the walls' cosine modes (`x - L/2 = sum_n c_n cos(k_n x)`,
//! `c_n = -4 / (L k_n^2)` for odd n, 0 for even n) and the potential in
//! `a_n(t) cos(k_n x) cosh(k_n (y + h)) / cosh(k_n h)`, the free-surface conditions give
//! `a_n'' + w_n^2 a_n = -X''' c_n`, and from rest (`a_n = a_n' = 0`, `X''(0) = 0`)
//!
//! ```text
//! eta(x, t) = sum_{n odd} 4 A w^2 w_n / (g L k_n^2 (w_n^2 - w^2))
//!             (w sin(w_n t) - w_n sin(w t)) cos(k_n x)
//! ```
//!
//! (at resonance, `w = w_n`, the term's limit `(w t cos(w t) - sin(w t)) / (2 w)` in place
//! of the bracket over `w_n^2 - w^2`). Its quasi-static limit (w -> 0) is the tilted surface
//! `eta = (-X''/g) (x - L/2)`, checked below. The sum is taken over the first
//! [`MODES`] odd modes: its terms fall as n^-2.5.

use crate::case::{Case, Excitation, Geometry, Gravity};
use std::f64::consts::PI;

/// Odd modes summed.
pub const MODES: usize = 2000;

/// The linear solution of a full tank swaying harmonically under constant gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSloshing {
    pub length: f64,
    pub depth: f64,
    pub g: f64,
    pub amplitude: f64,
    pub omega: f64,
}

impl LinearSloshing {
    /// The solution for `case`, if it is a tank full across its length, under constant
    /// gravity, with a sway excitation.
    pub fn of_case(case: &Case) -> Option<LinearSloshing> {
        let Geometry::Tank(tank) = &case.geometry else {
            return None;
        };
        let Gravity::Constant(gravity) = &case.physics.gravity else {
            return None;
        };
        let Some(Excitation::Sway(sway)) = &case.physics.excitation else {
            return None;
        };
        (tank.water_column_width() >= tank.length).then(|| LinearSloshing {
            length: tank.length,
            depth: tank.water_depth,
            g: gravity.g,
            amplitude: sway.amplitude,
            omega: sway.angular_frequency(),
        })
    }

    /// The wave number of mode n, `n pi / L`.
    fn wave_number(&self, n: usize) -> f64 {
        n as f64 * PI / self.length
    }

    /// `w_n = sqrt(g k_n tanh(k_n h))` (rad/s).
    pub fn natural_frequency(&self, n: usize) -> f64 {
        let k = self.wave_number(n);
        (self.g * k * (k * self.depth).tanh()).sqrt()
    }

    /// The free surface's elevation above the still level at `x` and `time` (m).
    pub fn elevation(&self, x: f64, time: f64) -> f64 {
        let w = self.omega;
        (1..=2 * MODES)
            .step_by(2)
            .map(|n| {
                let k = self.wave_number(n);
                let wn = self.natural_frequency(n);
                // (w sin(w_n t) - w_n sin(w t)) / (w_n^2 - w^2), or its limit at resonance
                let response = if (wn - w).abs() <= 1e-9 * w {
                    (w * time * (w * time).cos() - (w * time).sin()) / (2.0 * w)
                } else {
                    (w * (wn * time).sin() - wn * (w * time).sin()) / (wn * wn - w * w)
                };
                4.0 * self.amplitude * w * w * wn / (self.g * self.length * k * k)
                    * response
                    * (k * x).cos()
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank(period: f64) -> LinearSloshing {
        LinearSloshing {
            length: 0.6,
            depth: 0.1,
            g: 9.81,
            amplitude: 0.002,
            omega: 2.0 * PI / period,
        }
    }

    #[test]
    fn the_first_natural_period_is_the_dispersion_relations() {
        // w_1^2 = g (pi/L) tanh(pi h/L): L = 0.6, h = 0.1 gives T_1 = 1.26477 s
        let t1 = 2.0 * PI / tank(1.0).natural_frequency(1);
        assert!((t1 - 1.26477).abs() < 1e-5, "{t1}");
    }

    #[test]
    fn a_slow_sway_tilts_the_surface_quasi_statically() {
        // w << w_1: eta -> (-X''/g) (x - L/2) = (A w^2 sin(w t) / g) (x - L/2), but for the
        // free oscillation the start leaves, of relative size w / w_1 (1.3e-3 here)
        let slow = tank(1000.0);
        let t = 250.0; // a quarter period: sin(w t) = 1
        let tilt = slow.amplitude * slow.omega * slow.omega / slow.g;
        for x in [0.0, 0.1, 0.45, 0.6] {
            let expected = tilt * (x - 0.3);
            let eta = slow.elevation(x, t);
            assert!(
                (eta - expected).abs() < 2e-3 * tilt * 0.3,
                "x = {x}: {eta} against {expected}"
            );
        }
    }

    #[test]
    fn the_surface_starts_flat_and_keeps_its_volume() {
        let sway = tank(1.0);
        assert!(sway.elevation(0.0, 0.0).abs() < 1e-15);
        // the mean of eta over the length is 0 (every mode is a cosine of a whole number of
        // half waves), by the midpoint rule on 600 cells
        let t = 0.7;
        let mean: f64 = (0..600)
            .map(|i| sway.elevation((i as f64 + 0.5) * 0.001, t))
            .sum::<f64>()
            / 600.0;
        let scale = sway.elevation(0.0, t).abs();
        assert!(mean.abs() < 1e-3 * scale, "{mean} against {scale}");
    }

    #[test]
    fn at_resonance_the_response_is_the_limit_of_its_neighbours() {
        let mut resonant = tank(1.0);
        resonant.omega = resonant.natural_frequency(1);
        let mut near = resonant.clone();
        near.omega *= 1.0 + 1e-6;
        let (a, b) = (resonant.elevation(0.0, 3.0), near.elevation(0.0, 3.0));
        assert!((a - b).abs() < 1e-4 * a.abs(), "{a} against {b}");
    }
}
