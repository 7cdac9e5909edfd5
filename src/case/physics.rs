//! `[physics]`: fluid properties and the (designed) gravitational acceleration.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// Earth's gravitational acceleration (m/s^2), the paper's g.
pub const EARTH_GRAVITY: f64 = 9.81;

/// Fluid properties and body force. Not used by `unit-square` and `grid-poisson`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Physics {
    /// Density rho (kg/m^3), > 0. Default: 1000.
    pub density: f64,
    /// Kinematic viscosity nu (m^2/s), >= 0 (0 = inviscid, as the jets). Default: 1e-6.
    pub kinematic_viscosity: f64,
    /// Body acceleration, acting in -y. Default: `{ kind = "constant", g = 9.81 }`.
    pub gravity: Gravity,
    /// The tank's own horizontal motion, for sloshing (tanks and dam breaks). The particles
    /// live in the tank's frame, where it acts as the body force `-X''(t)` along x beside
    /// gravity. Default: none (the tank at rest).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excitation: Option<Excitation>,
}

/// `[physics] excitation`: how the tank moves; chosen by `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Excitation {
    /// Harmonic sway from rest, `X(t) = amplitude sin(2 pi t / period)`: the body force
    /// `-X''(t) = amplitude (2 pi / period)^2 sin(2 pi t / period)` along x, which is 0 at
    /// t = 0, so the water starts at rest in the tank (Faltinsen 1978's forced sloshing).
    Sway(SwayExcitation),
}

/// `kind = "sway"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwayExcitation {
    /// Amplitude A of the tank's displacement (m), > 0. Required.
    pub amplitude: f64,
    /// Period T of the motion (s), > 0. Required.
    pub period: f64,
}

impl SwayExcitation {
    /// The angular frequency 2 pi / T (rad/s).
    pub fn angular_frequency(&self) -> f64 {
        2.0 * PI / self.period
    }
}

impl Excitation {
    /// The body force per unit mass it makes in the tank's frame at `time`, `(-X''(t), 0)`.
    pub fn body_force(&self, time: f64) -> [f64; 2] {
        match self {
            Excitation::Sway(sway) => {
                let omega = sway.angular_frequency();
                [sway.amplitude * omega * omega * (omega * time).sin(), 0.0]
            }
        }
    }
}

impl Default for Physics {
    fn default() -> Physics {
        Physics {
            density: 1000.0,
            kinematic_viscosity: 1e-6,
            gravity: Gravity::Constant(ConstantGravity::default()),
            excitation: None,
        }
    }
}

/// The body force per unit mass on the fluid at `time` (m/s^2): `g_d(t)` of `gravity` and,
/// for a moving tank, `-X''(t)` of `excitation` along x.
pub fn body_force(gravity: &Gravity, excitation: Option<&Excitation>, time: f64) -> [f64; 2] {
    let [gx, gy] = gravity.acceleration(time);
    let [ex, ey] = excitation.map_or([0.0, 0.0], |excitation| excitation.body_force(time));
    [gx + ex, gy + ey]
}

/// The acceleration applied to fluid particles, `g_d(t)`, pointing in -y; chosen by `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Gravity {
    /// `g_d = g`.
    Constant(ConstantGravity),
    /// `g_d = 2g + delta g sin(2 pi t/T)` (eq. 27, §4.1).
    Sinusoidal(SinusoidalGravity),
    /// `g_d = 2g + delta g sin(2 pi t/T) exp(epsilon pi t/T)` (eq. 29, §4.2).
    Exponential(ExponentialGravity),
    /// No body force (the jets of §4.3, §4.4). A struct variant (`Gravity::None {}`) so that
    /// stray fields next to `kind = "none"` are rejected too.
    None {},
}

/// `kind = "constant"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantGravity {
    /// Magnitude g (m/s^2), > 0. Default: 9.81.
    #[serde(default = "default_g")]
    pub g: f64,
}

impl Default for ConstantGravity {
    fn default() -> ConstantGravity {
        ConstantGravity { g: EARTH_GRAVITY }
    }
}

/// `kind = "sinusoidal"`: eq. 27.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinusoidalGravity {
    /// Magnitude g (m/s^2), > 0. Default: 9.81.
    #[serde(default = "default_g")]
    pub g: f64,
    /// Amplitude coefficient delta; |delta| < 2 keeps g_d downwards. Required. Paper: 0.4.
    pub delta: f64,
    /// Period T (s), > 0. Required. Paper: 0.01.
    pub period: f64,
}

/// `kind = "exponential"`: eq. 29.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExponentialGravity {
    /// Magnitude g (m/s^2), > 0. Default: 9.81.
    #[serde(default = "default_g")]
    pub g: f64,
    /// Amplitude coefficient delta; `|delta| exp(epsilon pi t_end/T) < 2` keeps g_d
    /// downwards to the end. Required. Paper: 0.2.
    pub delta: f64,
    /// Period T (s), > 0. Required. Paper: 0.01.
    pub period: f64,
    /// Growth coefficient epsilon. Required. Paper: 0.015.
    pub epsilon: f64,
}

impl Gravity {
    /// The `kind` string as written in the case file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Gravity::Constant(_) => "constant",
            Gravity::Sinusoidal(_) => "sinusoidal",
            Gravity::Exponential(_) => "exponential",
            Gravity::None {} => "none",
        }
    }

    /// `|g_d(t)|` (m/s^2); the acceleration itself is `(0, -|g_d(t)|)` while it is positive.
    pub fn magnitude(&self, time: f64) -> f64 {
        match self {
            Gravity::Constant(constant) => constant.g,
            Gravity::Sinusoidal(s) => s.g * (2.0 + s.delta * (2.0 * PI * time / s.period).sin()),
            Gravity::Exponential(e) => {
                let phase = time / e.period;
                e.g * (2.0 + e.delta * (2.0 * PI * phase).sin() * (e.epsilon * PI * phase).exp())
            }
            Gravity::None {} => 0.0,
        }
    }

    /// The acceleration vector `g_d(t) = (0, -magnitude(t))` (m/s^2).
    pub fn acceleration(&self, time: f64) -> [f64; 2] {
        [0.0, -self.magnitude(time)]
    }
}

fn default_g() -> f64 {
    EARTH_GRAVITY
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designed_accelerations_follow_eqs_27_and_29() {
        let sinusoidal = Gravity::Sinusoidal(SinusoidalGravity {
            g: 9.81,
            delta: 0.4,
            period: 0.01,
        });
        assert!((sinusoidal.magnitude(0.0) - 19.62).abs() < 1e-12);
        assert!((sinusoidal.magnitude(0.0025) - 9.81 * 2.4).abs() < 1e-12);
        let exponential = Gravity::Exponential(ExponentialGravity {
            g: 9.81,
            delta: 0.2,
            period: 0.01,
            epsilon: 0.015,
        });
        let expected = 9.81 * (2.0 + 0.2 * (0.015 * PI * 0.25f64).exp());
        assert!((exponential.magnitude(0.0025) - expected).abs() < 1e-12);
        assert_eq!(Gravity::None {}.acceleration(1.0), [0.0, -0.0]);
    }

    #[test]
    fn a_swaying_tank_adds_minus_its_acceleration_along_x() {
        let gravity = Physics::default().gravity;
        let sway = Excitation::Sway(SwayExcitation {
            amplitude: 0.01,
            period: 0.5,
        });
        // X = A sin(w t), -X'' = A w^2 sin(w t): 0 at t = 0, A w^2 at a quarter period
        let omega: f64 = 4.0 * PI;
        assert_eq!(body_force(&gravity, Some(&sway), 0.0), [0.0, -9.81]);
        let [fx, fy] = body_force(&gravity, Some(&sway), 0.125);
        assert!((fx - 0.01 * omega * omega).abs() < 1e-12 && fy == -9.81);
        assert_eq!(body_force(&gravity, None, 0.125), [0.0, -9.81]);
    }
}
