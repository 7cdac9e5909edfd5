//! What `chlmps check` prints about the initial particles of a tank or jet case, and the
//! time-step bound of eq. 28 before the run knows its u_max.

use super::InitialParticles;
use crate::case::{Case, Geometry, Gravity, ProbeSampling};
use crate::particles::{ParticleKind, Vector};
use std::f64::consts::PI;

/// Eq. 28, `dt = min(kappa d0 / u_max, dt_max)`, with a reference speed `u_ref` in place of
/// the u_max the run will measure.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStepBound {
    /// The reference speed (m/s).
    pub u_ref: f64,
    /// The formula of `u_ref`: `sqrt(2 g_max h)` (tank) or `U` (jet).
    pub u_ref_formula: &'static str,
    /// What went into it, e.g. `tank, g_max = 9.81 m/s2, h = 0.1 m`.
    pub u_ref_inputs: String,
    /// `kappa d0 / u_ref` (s); infinite when `u_ref = 0`.
    pub courant_dt: f64,
    /// `time.dt_max` (s).
    pub dt_max: f64,
    /// `time.end` (s).
    pub end: f64,
}

impl TimeStepBound {
    /// The case's bound: `u_ref = sqrt(2 g_max h)` for a tank (`h` the water depth, `g_max`
    /// the largest `|g_d(t)|` up to `time.end`, [`largest_gravity`]): the speed of a fall
    /// through the whole depth, the scale of the sloshing and dam-break speeds. It is an
    /// estimate, not a bound of the flow: a dam-break front runs at up to `2 sqrt(g h)`
    /// (Ritter), sqrt(2) faster, which the run's own u_max accounts for. For a jet `u_ref = U`,
    /// the jet velocity (the steady jet is nowhere faster, Bernoulli without gravity).
    /// For the elliptical drop `u_ref = A0 R`, its largest speed at t = 0 (the drop slows
    /// down). `None` for the scalar problems, or without `[time]` or d0.
    pub fn of_case(case: &Case) -> Option<TimeStepBound> {
        let time = case.time.as_ref()?;
        let d0 = case.particles.d0?;
        let (u_ref, u_ref_formula, u_ref_inputs) = match &case.geometry {
            Geometry::Tank(_) | Geometry::DamBreak(_) => {
                let tank = case.geometry.as_tank().expect("a tank or dam break");
                let g_max = largest_gravity(&case.physics.gravity, time.end);
                let u_ref = (2.0 * g_max * tank.water_depth).sqrt();
                let inputs = format!(
                    "tank, g_max = {} m/s2, h = {} m",
                    significant(g_max),
                    significant(tank.water_depth)
                );
                (u_ref, "sqrt(2 g_max h)", inputs)
            }
            Geometry::Jet(jet) => (jet.jet_velocity, "U", "the jet velocity".to_string()),
            Geometry::EllipticalDrop(drop) => (
                drop.stretch_rate * drop.radius,
                "A0 R",
                "the drop's initial largest speed".to_string(),
            ),
            Geometry::UnitSquare(_) | Geometry::GridPoisson(_) => return None,
        };
        let courant_dt = if u_ref > 0.0 {
            time.courant * d0 / u_ref
        } else {
            f64::INFINITY
        };
        Some(TimeStepBound {
            u_ref,
            u_ref_formula,
            u_ref_inputs,
            courant_dt,
            dt_max: time.dt_max,
            end: time.end,
        })
    }

    /// `min(kappa d0 / u_ref, dt_max)`.
    pub fn dt(&self) -> f64 {
        self.courant_dt.min(self.dt_max)
    }

    /// Steps of `dt_max` to reach `time.end`: `ceil(end / dt_max)`, less a relative 1e-9 so
    /// that 0.4 / 2e-5 is 20000, not 20001 by rounding.
    pub fn steps_at_dt_max(&self) -> u64 {
        (self.end / self.dt_max * (1.0 - 1e-9)).ceil() as u64
    }
}

/// `time.speed_limit_over_u_ref` times the case's reference speed u_ref
/// ([`TimeStepBound::of_case`]); `None` without one (u_ref = 0: a tank without gravity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedLimit {
    pub u_ref: f64,
    pub over_u_ref: f64,
}

impl SpeedLimit {
    pub fn of_case(case: &Case) -> Option<SpeedLimit> {
        let u_ref = TimeStepBound::of_case(case)?.u_ref;
        let over_u_ref = case.time.as_ref()?.speed_limit_over_u_ref;
        (u_ref > 0.0).then_some(SpeedLimit { u_ref, over_u_ref })
    }

    /// The limit in m/s.
    pub fn speed(&self) -> f64 {
        self.over_u_ref * self.u_ref
    }

    /// The blow-up `max_speed` (every rank's largest particle speed) shows against the limit.
    pub fn exceeded_by(&self, max_speed: f64) -> Option<String> {
        (max_speed > self.speed()).then(|| {
            format!(
                "the largest particle speed, {max_speed:.3e} m/s, is {:.1} times u_ref = {} m/s, \
                 above time.speed_limit_over_u_ref = {}",
                max_speed / self.u_ref,
                significant(self.u_ref),
                self.over_u_ref
            )
        })
    }
}

/// An upper bound of `|g_d(t)|` (m/s^2) for `0 <= t <= end`: `g` (constant),
/// `g (2 + |delta|)` (eq. 27), `g (2 + |delta| exp(max(epsilon, 0) pi end/T))` (eq. 29, the
/// envelope at the end), 0 (none).
pub fn largest_gravity(gravity: &Gravity, end: f64) -> f64 {
    match gravity {
        Gravity::Constant(constant) => constant.g,
        Gravity::Sinusoidal(s) => s.g * (2.0 + s.delta.abs()),
        Gravity::Exponential(e) => {
            let envelope = (e.epsilon.max(0.0) * PI * end / e.period).exp();
            e.g * (2.0 + e.delta.abs() * envelope)
        }
        Gravity::None {} => 0.0,
    }
}

/// `x` to 4 significant digits, trailing zeros dropped; exponent notation outside
/// `[1e-3, 1e6)`.
pub fn significant(x: f64) -> String {
    let magnitude = x.abs();
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    if !(1e-3..1e6).contains(&magnitude) {
        let text = format!("{x:.3e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        return format!("{}e{exponent}", trim_zeros(mantissa));
    }
    let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
    trim_zeros(&format!("{x:.decimals$}")).to_string()
}

fn trim_zeros(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

fn point(p: Vector) -> String {
    format!("({}, {})", significant(p.x), significant(p.y))
}

/// The kebab-case name serde writes for a unit enum variant.
fn serde_name<T: serde::Serialize>(value: &T) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::String(name)) => name,
        _ => String::from("?"),
    }
}

/// The lines `chlmps check` prints for a tank or jet: the particles per kind with d0 and
/// re, the disorder applied, the time-step bound and the steps it takes, and each probe
/// with the fluid particle nearest to it at t = 0 (a jet has none yet).
pub fn check_lines(case: &Case, initial: &InitialParticles) -> Vec<String> {
    let d0 = initial.d0;
    let re = case.particles.re_over_d0 * d0;
    let mut lines = vec![format!(
        "initial particles: {}, d0 = {} m, re = {} m",
        initial.kind_counts(),
        significant(d0),
        significant(re)
    )];
    let displaced: Vec<&Vector> = initial
        .displacement
        .iter()
        .filter(|shift| **shift != Vector::zeros())
        .collect();
    if !displaced.is_empty() {
        let largest = |axis: usize| displaced.iter().map(|s| s[axis].abs()).fold(0.0, f64::max);
        lines.push(format!(
            "disorder: {} particles displaced, max |dx| = {} d0, max |dy| = {} d0",
            displaced.len(),
            significant(largest(0) / d0),
            significant(largest(1) / d0)
        ));
    }
    if let Some(bound) = TimeStepBound::of_case(case) {
        let binding = if bound.dt_max <= bound.courant_dt {
            "dt_max binds"
        } else {
            "the Courant bound binds"
        };
        // an estimate: the run takes u_max from its particles at every step, so a fluid at
        // rest steps at dt_max until it moves
        lines.push(format!(
            "time step (eq. 28), estimated at the reference speed u_ref below: min(kappa d0/u_ref, dt_max) = min({}, {}) s = {} s ({binding}); the run takes u_max from its particles at every step (dt_max while at rest); {} steps if all were dt_max, to {} s",
            significant(bound.courant_dt),
            significant(bound.dt_max),
            significant(bound.dt()),
            bound.steps_at_dt_max(),
            significant(bound.end)
        ));
        lines.push(format!(
            "  u_ref = {} = {} m/s ({})",
            bound.u_ref_formula,
            significant(bound.u_ref),
            bound.u_ref_inputs
        ));
    }
    for probe in &case.probes {
        let position = Vector::new(probe.position[0], probe.position[1]);
        let nearest = initial.nearest(position, |kind| kind == ParticleKind::Fluid);
        let re = case.particles.re_over_d0 * initial.d0;
        let at_start = match nearest {
            Some(index) => format!(
                "nearest fluid particle {index} at {}{}",
                point(initial.particles.position[index]),
                farther_than_re(initial.particles.position[index], position, initial.d0, re)
            ),
            None => "no fluid at t = 0".to_string(),
        };
        let sampling = match probe.sampling {
            ProbeSampling::NearestFluid => String::new(),
            other => format!(", sampling {}", serde_name(&other)),
        };
        lines.push(format!(
            "probe {}: {} at {}{sampling}; {at_start}",
            probe.name,
            serde_name(&probe.quantity),
            point(position)
        ));
    }
    lines
}

/// A warning to append to a probe's line when the particle it samples at t = 0 lies farther
/// than re from its position (a probe in the air, or off the water: it reads that particle,
/// whatever the distance), empty otherwise.
pub fn farther_than_re(sampled: Vector, probe: Vector, d0: f64, re: f64) -> String {
    let distance = (sampled - probe).norm();
    if distance > re {
        format!(
            " ({} d0 from the probe, farther than re = {} d0: the probe reads the nearest \
             particle however far it is, until the flow brings one closer)",
            significant(distance / d0),
            significant(re / d0)
        )
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::build_initial;
    use crate::geometry::test_support::load_case;

    #[test]
    fn hydrostatic_bound_and_steps() {
        // hydrostatic.toml: d0 = 5 mm, dt_max = 1e-4, end = 0.5 s; 120 x 40 inner cells, so
        // the wall ring has 120 + 2 * 40 + 2 = 202 nodes and the dummy rings 206 and 210.
        let case = load_case("hydrostatic.toml");
        let bound = TimeStepBound::of_case(&case).unwrap();
        let u_ref = (2.0f64 * 9.81 * 0.1).sqrt();
        assert!((bound.u_ref - u_ref).abs() < 1e-12);
        assert!((bound.courant_dt - 0.2 * 0.005 / u_ref).abs() < 1e-15);
        assert_eq!(bound.dt(), 1e-4);
        assert_eq!(bound.steps_at_dt_max(), 5_000);
        let lines = check_lines(&case, &build_initial(&case).unwrap());
        assert!(
            lines[0].contains("3018 (fluid 2400, wall 202, dummy 416)"),
            "{lines:?}"
        );
        assert!(lines
            .iter()
            .any(|line| line.contains("particle 59 at (0.2975, 0.0025)")));
    }

    #[test]
    fn jet_bound_uses_the_jet_velocity() {
        let case = load_case("jet.toml");
        let bound = TimeStepBound::of_case(&case).unwrap();
        assert_eq!(bound.u_ref, 1.32);
        assert_eq!(bound.steps_at_dt_max(), 25_000);
        let lines = check_lines(&case, &build_initial(&case).unwrap());
        assert!(lines.iter().any(|line| line.contains("no fluid at t = 0")));
    }

    #[test]
    fn largest_gravity_of_the_designed_accelerations() {
        let case = load_case("sinusoidal.toml");
        assert!((largest_gravity(&case.physics.gravity, 0.4) - 9.81 * 2.4).abs() < 1e-12);
        assert_eq!(significant(0.29500000000000004), "0.295");
        assert_eq!(significant(2e-5), "2e-5");
        assert_eq!(significant(1.4007), "1.401");
    }
}
