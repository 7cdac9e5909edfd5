//! Range and consistency checks on a parsed [`Case`]; every problem names its field path.

use std::collections::HashMap;
use std::f64::consts::PI;

mod geometry;

use super::error::Num;
use super::geometry::Geometry;
use super::physics::{Excitation, Gravity};
use super::schema::{Case, HsDivergence, ProbeQuantity, ProbeSampling, TimeMode};

/// A value that fails a check, without a place in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldProblem {
    /// Dotted field path, e.g. `probes[2].position`.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

/// Collects problems as the checks run.
#[derive(Default)]
struct Checker {
    problems: Vec<FieldProblem>,
}

impl Checker {
    fn fail(&mut self, field: impl Into<String>, reason: impl Into<String>) {
        self.problems.push(FieldProblem {
            field: field.into(),
            reason: reason.into(),
        });
    }

    fn positive(&mut self, field: &str, value: f64) {
        if value.is_infinite() && value > 0.0 {
            self.fail(field, "must be a finite number > 0, got inf");
        } else if !(value.is_finite() && value > 0.0) {
            self.fail(field, format!("must be > 0, got {}", Num(value)));
        }
    }

    fn non_negative(&mut self, field: &str, value: f64) {
        if !(value.is_finite() && value >= 0.0) {
            self.fail(field, format!("must be >= 0, got {}", Num(value)));
        }
    }

    fn finite(&mut self, field: &str, value: f64) {
        if !value.is_finite() {
            self.fail(
                field,
                format!("must be a finite number, got {}", Num(value)),
            );
        }
    }

    /// `low < value <= high`.
    fn in_half_open_above(&mut self, field: &str, value: f64, low: f64, high: f64) {
        if !(value > low && value <= high) {
            self.fail(
                field,
                format!("must be in ({low}, {high}], got {}", Num(value)),
            );
        }
    }

    /// `low <= value <= high`.
    fn in_closed(&mut self, field: &str, value: f64, low: f64, high: f64) {
        if !(value >= low && value <= high) {
            self.fail(
                field,
                format!("must be in [{low}, {high}], got {}", Num(value)),
            );
        }
    }

    /// `length` must be a whole number of spacings `d0` (relative tolerance 1e-6).
    fn multiple_of_spacing(&mut self, field: &str, length: f64, d0: f64) {
        if !(length.is_finite() && length > 0.0 && d0.is_finite() && d0 > 0.0) {
            return;
        }
        let count = length / d0;
        if (count - count.round()).abs() > 1e-6 * count.max(1.0) {
            self.fail(
                field,
                format!(
                    "must be a whole number of particle spacings d0 = {}, got {} = {count:.4} d0",
                    Num(d0),
                    Num(length)
                ),
            );
        }
    }

    fn name_characters(&mut self, field: &str, name: &str) {
        if name.is_empty() {
            self.fail(field, "must not be empty");
        } else if let Some(bad) = name
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')))
        {
            self.fail(
                field,
                format!("may hold only letters, digits, '-', '_' and '.', got {bad:?} in {name:?}"),
            );
        }
    }
}

/// Every problem of `case`, in check order.
pub fn problems(case: &Case) -> Vec<FieldProblem> {
    let mut check = Checker::default();
    check.name_characters("case.name", &case.case.name);
    check_particles(&mut check, case);
    geometry::check_geometry(&mut check, case);
    if case.geometry.is_flow() {
        check_physics(&mut check, case);
    }
    check_scheme(&mut check, case);
    check_time(&mut check, case);
    check_initial(&mut check, case);
    check_probes(&mut check, case);
    check_output(&mut check, case);
    check_petsc(&mut check, case);
    check.problems
}

fn check_particles(check: &mut Checker, case: &Case) {
    let particles = &case.particles;
    if let Some(d0) = particles.d0 {
        check.positive("particles.d0", d0);
    }
    if !(particles.re_over_d0.is_finite() && particles.re_over_d0 > 1.0) {
        check.fail(
            "particles.re_over_d0",
            format!("must be > 1, got {}", Num(particles.re_over_d0)),
        );
    }
    match &case.geometry {
        Geometry::Tank(_)
        | Geometry::Jet(_)
        | Geometry::DamBreak(_)
        | Geometry::EllipticalDrop(_)
            if particles.d0.is_none() =>
        {
            let kind = case.geometry.kind_name();
            check.fail(
                "particles.d0",
                format!("is required for geometry kind \"{kind}\""),
            );
        }
        Geometry::UnitSquare(square) => {
            let spacing = square.spacing();
            let given = particles
                .d0
                .filter(|d0| (d0 - spacing).abs() > 1e-9 * spacing);
            if let Some(d0) = given {
                check.fail(
                    "particles.d0",
                    format!(
                        "must equal geometry.side / geometry.divisions = {} (or be left out), got {}",
                        Num(spacing),
                        Num(d0)
                    ),
                );
            }
        }
        _ => {}
    }
}

fn check_physics(check: &mut Checker, case: &Case) {
    let physics = &case.physics;
    check.positive("physics.density", physics.density);
    check.non_negative("physics.kinematic_viscosity", physics.kinematic_viscosity);
    match &physics.gravity {
        Gravity::Constant(constant) => check.positive("physics.gravity.g", constant.g),
        Gravity::Sinusoidal(s) => {
            check.positive("physics.gravity.g", s.g);
            check.positive("physics.gravity.period", s.period);
            check.finite("physics.gravity.delta", s.delta);
            if s.delta.abs() >= 2.0 {
                let reason = format!(
                    "|delta| must be < 2 so that g_d stays downwards, got {}",
                    s.delta
                );
                check.fail("physics.gravity.delta", reason);
            }
        }
        Gravity::Exponential(e) => {
            check.positive("physics.gravity.g", e.g);
            check.positive("physics.gravity.period", e.period);
            check.finite("physics.gravity.delta", e.delta);
            check.finite("physics.gravity.epsilon", e.epsilon);
            if let (Some(time), true) = (&case.time, e.period > 0.0) {
                let growth = (e.epsilon.max(0.0) * PI * time.end / e.period).exp();
                let peak = e.delta.abs() * growth;
                if peak.is_nan() || peak >= 2.0 {
                    let reason = format!(
                        "|delta| exp(epsilon pi end/T) = {peak:.4} must be < 2 so that g_d stays downwards until time.end"
                    );
                    check.fail("physics.gravity.delta", reason);
                }
            }
        }
        Gravity::None {} => {}
    }
    if let Some(Excitation::Sway(sway)) = &physics.excitation {
        check.positive("physics.excitation.amplitude", sway.amplitude);
        check.positive("physics.excitation.period", sway.period);
        if !matches!(case.geometry, Geometry::Tank(_) | Geometry::DamBreak(_)) {
            let reason = format!(
                "only a tank or a dam break can sway, not geometry kind {:?}",
                case.geometry.kind_name()
            );
            check.fail("physics.excitation", reason);
        }
    }
}

fn check_scheme(check: &mut Checker, case: &Case) {
    let scheme = &case.scheme;
    check.in_half_open_above(
        "scheme.surface_pnd_ratio",
        scheme.surface_pnd_ratio,
        0.0,
        1.0,
    );
    if let Some(ratio) = scheme.surface_neighbour_ratio {
        check.in_half_open_above("scheme.surface_neighbour_ratio", ratio, 0.0, 1.0);
    }
    if !scheme.hs && scheme.hs_divergence != HsDivergence::PndRate {
        check.fail(
            "scheme.hs_divergence",
            "reads div u* for the HS source, so it needs `hs = true` (without HS the source is \
             the standard PND deviation, which has no divergence to read)",
        );
    }
    if let Some(collision) = &scheme.collision {
        let distance = collision.distance_over_d0;
        check.in_half_open_above("scheme.collision.distance_over_d0", distance, 0.0, 1.0);
        check.in_closed(
            "scheme.collision.restitution",
            collision.restitution,
            0.0,
            1.0,
        );
    }
    if let Some(shifting) = &scheme.shifting {
        check.positive("scheme.shifting.coefficient", shifting.coefficient);
        check.non_negative("scheme.shifting.speed_floor", shifting.speed_floor);
        check.in_half_open_above(
            "scheme.shifting.max_shift_over_d0",
            shifting.max_shift_over_d0,
            0.0,
            0.5,
        );
    }
}

fn check_time(check: &mut Checker, case: &Case) {
    let Some(time) = &case.time else {
        if case.geometry.uses_particles() {
            let kind = case.geometry.kind_name();
            check.fail(
                "time",
                format!("section [time] is required for geometry kind \"{kind}\""),
            );
        }
        return;
    };
    check.positive("time.end", time.end);
    check.positive("time.dt_max", time.dt_max);
    if time.dt_max > time.end {
        let reason = format!(
            "must be <= time.end = {}, got {}",
            Num(time.end),
            Num(time.dt_max)
        );
        check.fail("time.dt_max", reason);
    }
    // the fastest particle moves courant d0 in a Courant-limited step (eq. 28), and the halo
    // built at the step's start holds every pair only while each moves less than d0 / 2
    // (src/fluid/step.rs): a courant of 0.5 or more would stop the run at such a step
    if !(time.courant > 0.0 && time.courant < 0.5) {
        let reason = format!(
            "must be in (0, 0.5): a step moves the fastest particle courant d0 (eq. 28), and \
             each may move less than d0 / 2 (the halo's bound), got {}",
            Num(time.courant)
        );
        check.fail("time.courant", reason);
    }
    check.positive("time.speed_limit_over_u_ref", time.speed_limit_over_u_ref);
    check.positive("time.steady_tolerance", time.steady_tolerance);
    // only the diffusion march stops at a steady state (src/scenarios/diffusion.rs); a flow
    // run that accepted the mode would run to time.end regardless
    if time.mode == TimeMode::Steady && !matches!(case.geometry, Geometry::UnitSquare(_)) {
        let kind = case.geometry.kind_name();
        check.fail(
            "time.mode",
            format!(
                "\"steady\" applies to the diffusion problem (geometry kind \"unit-square\") \
                 only; a \"{kind}\" run ends at time.end: use \"transient\""
            ),
        );
    }
}

fn check_initial(check: &mut Checker, case: &Case) {
    let disorder = &case.initial.disorder;
    let amplitude = disorder.amplitude_over_d0;
    if !(0.0..0.5).contains(&amplitude) {
        let reason = format!("must be in [0, 0.5), got {amplitude}");
        check.fail("initial.disorder.amplitude_over_d0", reason);
    }
    if let Some(layers) = disorder.layers {
        match &case.geometry {
            Geometry::Jet(jet) if layers >= 1 && layers <= jet.inflow_layers => {}
            Geometry::Jet(jet) => {
                let reason = format!(
                    "must be in 1..={} (geometry.inflow_layers), got {layers}",
                    jet.inflow_layers
                );
                check.fail("initial.disorder.layers", reason);
            }
            other => {
                let reason = format!(
                    "applies to geometry kind \"jet\" only, not \"{}\"",
                    other.kind_name()
                );
                check.fail("initial.disorder.layers", reason);
            }
        }
    }
}

fn check_probes(check: &mut Checker, case: &Case) {
    let domain = case.geometry.bounding_box();
    let mut first_index_of_name: HashMap<&str, usize> = HashMap::new();
    for (index, probe) in case.probes.iter().enumerate() {
        let field = |name: &str| format!("probes[{index}].{name}");
        check.name_characters(&field("name"), &probe.name);
        if !probe.name.is_empty() {
            match first_index_of_name.get(probe.name.as_str()) {
                Some(&first) => {
                    let reason = format!(
                        "duplicate probe name {:?} (first used by probes[{first}])",
                        probe.name
                    );
                    check.fail(field("name"), reason);
                }
                None => {
                    first_index_of_name.insert(&probe.name, index);
                }
            }
        }
        let [x, y] = probe.position;
        if !(x.is_finite() && y.is_finite()) {
            check.fail(field("position"), format!("must be finite, got [{x}, {y}]"));
        } else if !domain.contains(probe.position) {
            let kind = case.geometry.kind_name();
            let reason = format!(
                "[{x}, {y}] is outside the {kind} domain [{}, {}] x [{}, {}]",
                domain.min[0], domain.max[0], domain.min[1], domain.max[1]
            );
            check.fail(field("position"), reason);
        }
        let scalar_geometry = !case.geometry.is_flow();
        if scalar_geometry != (probe.quantity == ProbeQuantity::Scalar) {
            let allowed = if scalar_geometry {
                "\"scalar\""
            } else {
                "\"pressure\", \"pnd-ratio\", \"velocity\" or \"surface-height\""
            };
            let kind = case.geometry.kind_name();
            check.fail(
                field("quantity"),
                format!("geometry kind \"{kind}\" records {allowed}"),
            );
        }
        if probe.quantity == ProbeQuantity::SurfaceHeight {
            if case.geometry.as_tank().is_none() {
                let kind = case.geometry.kind_name();
                let reason = format!(
                    "\"surface-height\" is for tanks and dam breaks, not geometry kind \"{kind}\""
                );
                check.fail(field("quantity"), reason);
            }
            if !matches!(
                probe.sampling,
                ProbeSampling::NearestFluid | ProbeSampling::KernelAverage
            ) {
                let reason = "a \"surface-height\" gauge reads the top particle (\"nearest-fluid\", the default) or the kernel-smoothed surface (\"kernel-average\")";
                check.fail(field("sampling"), reason.to_string());
            }
        }
    }
}

fn check_output(check: &mut Checker, case: &Case) {
    let output = &case.output;
    check.non_negative("output.interval", output.interval);
    check.non_negative("output.probe_interval", output.probe_interval);
    check.non_negative("output.checkpoint_minutes", output.checkpoint_minutes);
    if output.snapshots && output.interval == 0.0 {
        check.fail(
            "output.snapshots",
            "needs output.interval > 0 (0 means no output)",
        );
    }
    // Snapshots (and their interval) and checkpoints are written by the particle flows
    // only: a diffusion or grid case that asks for them would silently get none.
    if !case.geometry.is_flow() {
        let kind = case.geometry.kind_name();
        let flow_only = |field: &str| {
            format!("{field} applies to flow cases only (tank, jet, dam-break, elliptical-drop), not to geometry kind \"{kind}\"")
        };
        if output.interval > 0.0 && !output.snapshots {
            check.fail("output.interval", flow_only("the snapshot interval"));
        }
        if output.snapshots {
            check.fail("output.snapshots", flow_only("snapshots = true"));
        }
        if output.checkpoint_steps > 0 {
            check.fail("output.checkpoint_steps", flow_only("a checkpoint"));
        }
        if output.checkpoint_minutes > 0.0 {
            check.fail("output.checkpoint_minutes", flow_only("a checkpoint"));
        }
    }
}

fn check_petsc(check: &mut Checker, case: &Case) {
    let options = &case.petsc.options;
    let first = options.split_whitespace().next();
    if let Some(first) = first.filter(|first| !first.starts_with('-')) {
        let reason = format!("must start with an option such as -ppe_ksp_type, got {first:?}");
        check.fail("petsc.options", reason);
    }
}
