//! A short human-readable description of a case (for `chlmps check`).

use std::fmt;

use super::error::Num;
use super::geometry::{Geometry, InflowPressure, InflowRows, JetGeometry};
use super::physics::{Excitation, Gravity};
use super::schema::{
    Case, DisorderDirection, DisorderDistribution, DummyPressure, GradientScheme,
    LaplacianNormalisation, TimeMode, WallSurface,
};
use crate::geometry::summary::{significant, SpeedLimit};
use crate::operators::LaplacianScheme;

impl Case {
    /// One line per section, e.g. `scheme: MPS-HS-CHL-ECS-GC, surface n* < 0.97 n0`.
    pub fn summary_lines(&self) -> Vec<String> {
        let mut lines = Vec::new();
        let description = &self.case.description;
        if description.is_empty() {
            lines.push(format!("case: {}", self.case.name));
        } else {
            lines.push(format!("case: {} ({description})", self.case.name));
        }
        lines.push(format!("geometry: {}", self.geometry_summary()));
        if self.geometry.uses_particles() {
            let d0 = self.spacing().unwrap_or(f64::NAN);
            let re = self.particles.re_over_d0;
            lines.push(format!(
                "particles: d0 = {} m, re = {re} d0 = {} m",
                Num(d0),
                Num(re * d0)
            ));
        }
        if self.geometry.is_flow() {
            let physics = &self.physics;
            lines.push(format!(
                "physics: rho = {} kg/m3, nu = {} m2/s, gravity {}{}",
                physics.density,
                Num(physics.kinematic_viscosity),
                gravity_summary(&physics.gravity),
                physics
                    .excitation
                    .as_ref()
                    .map_or(String::new(), excitation_summary)
            ));
        }
        if self.geometry.uses_particles() {
            lines.push(format!("scheme: {}", self.scheme_summary()));
        }
        if let Some(time) = &self.time {
            let mode = match time.mode {
                TimeMode::Transient => format!("transient to {} s", time.end),
                TimeMode::Steady => format!(
                    "steady (|dphi/dt| < {}) or {} s at most",
                    Num(time.steady_tolerance),
                    time.end
                ),
            };
            let limit = match (self.geometry.is_flow(), SpeedLimit::of_case(self)) {
                (true, Some(limit)) => format!(
                    ", speed limit {} u_ref = {} m/s",
                    Num(limit.over_u_ref),
                    significant(limit.speed())
                ),
                (true, None) => ", no speed limit (u_ref = 0)".to_string(),
                (false, _) => String::new(),
            };
            lines.push(format!(
                "time: {mode}, dt_max = {} s, courant = {}{limit}",
                Num(time.dt_max),
                time.courant
            ));
        }
        if self.geometry.uses_particles() {
            lines.push(format!("initial: {}", self.initial_summary()));
        }
        let probes: Vec<String> = self
            .probes
            .iter()
            .map(|probe| {
                let quantity = serde_name(&probe.quantity);
                let [x, y] = probe.position;
                format!("{} {quantity} at ({x}, {y})", probe.name)
            })
            .collect();
        if probes.is_empty() {
            lines.push("probes: none".to_string());
        } else {
            lines.push(format!("probes: {}", probes.join(", ")));
        }
        let output = &self.output;
        if output.interval > 0.0 {
            let snapshots = if output.snapshots {
                " with snapshots"
            } else {
                ""
            };
            lines.push(format!("output: every {} s{snapshots}", output.interval));
        } else {
            lines.push("output: none (probes only)".to_string());
        }
        if !self.petsc.options.trim().is_empty() {
            lines.push(format!("petsc: {}", self.petsc.options.trim()));
        }
        lines
    }

    fn geometry_summary(&self) -> String {
        match &self.geometry {
            Geometry::Tank(tank) => format!(
                "tank {} m x {} m, water {} m x {} m, {} wall + {} dummy layers",
                tank.length,
                tank.height,
                tank.water_column_width(),
                tank.water_depth,
                tank.wall_layers,
                tank.dummy_layers
            ),
            Geometry::DamBreak(dam) => format!(
                "dam break: water column a = {} m x {} m in a tank {} m x {} m, {} wall + {} dummy layers",
                dam.column_width,
                dam.column_height(),
                dam.tank_length,
                dam.tank_height(),
                dam.wall_layers,
                dam.dummy_layers
            ),
            Geometry::Jet(jet) => format!(
                "jet W = {} m at U = {} m/s onto a {} m plate at D = {} m, {} inflow layers{}, {} wall + {} dummy layers",
                jet.jet_width,
                jet.jet_velocity,
                jet.plate_length,
                jet.plate_distance,
                jet.inflow_layers,
                inflow_options(jet),
                jet.wall_layers,
                jet.dummy_layers
            ),
            Geometry::EllipticalDrop(drop) => format!(
                "elliptical drop: radius {} m, stretch rate A0 = {} 1/s, no walls",
                drop.radius, drop.stretch_rate
            ),
            Geometry::UnitSquare(square) => format!(
                "unit-square diffusion, side {} m, L/D = {}, diffusivity {} m2/s",
                square.side, square.divisions, square.diffusivity
            ),
            Geometry::GridPoisson(grid) => format!(
                "grid-poisson {} x {} cells on a {} m square, exact solution {}",
                grid.cells,
                grid.cells,
                grid.side,
                serde_name(&grid.solution)
            ),
        }
    }

    fn scheme_summary(&self) -> String {
        let scheme = &self.scheme;
        let mut name = vec!["MPS"];
        if scheme.hs {
            name.push(scheme.hs_divergence.scheme_token());
        }
        // The standard MPS Laplacian has no token of its own (the paper's MPS-HS-ECS-GC).
        match scheme.laplacian {
            LaplacianScheme::Mps => {}
            LaplacianScheme::Hl => name.push("HL"),
            LaplacianScheme::Chl => name.push("CHL"),
            LaplacianScheme::ChlNoEq25 => name.push("CHL(no eq. 25)"),
            LaplacianScheme::ChlHessianOnly => name.push("CHL(Hessian only)"),
        }
        if scheme.ecs {
            name.push("ECS");
        }
        if scheme.gradient == GradientScheme::Gc {
            name.push("GC");
        }
        let mut text = format!(
            "{}, surface n* < {} n0",
            name.join("-"),
            scheme.surface_pnd_ratio
        );
        if let Some(ratio) = scheme.surface_neighbour_ratio {
            text.push_str(&format!(" and neighbours < {ratio} N0"));
        }
        if scheme.gradient != GradientScheme::Gc {
            text.push_str(&format!(", gradient {}", serde_name(&scheme.gradient)));
        }
        if scheme.laplacian_normalisation != LaplacianNormalisation::None {
            text.push_str(&format!(
                ", Laplacian normalised ({})",
                serde_name(&scheme.laplacian_normalisation)
            ));
        }
        if scheme.wall_surface == WallSurface::DryOnly {
            text.push_str(" (walls only where dry)");
        }
        if scheme.dummy_pressure == DummyPressure::NearestWall {
            text.push_str(", dummies at the nearest wall particle's pressure");
        }
        text.push_str(&format!(
            ", C_i support {}",
            serde_name(&scheme.correction_support)
        ));
        if let Some(collision) = &scheme.collision {
            text.push_str(&format!(
                ", collisions at {} d0 (restitution {}{})",
                collision.distance_over_d0,
                collision.restitution,
                if collision.fluid_pairs {
                    ""
                } else {
                    ", with walls only"
                }
            ));
        }
        if let Some(shifting) = &scheme.shifting {
            text.push_str(&format!(
                ", shifting (A = {}, speed floor {} m/s, at most {} d0 per step{})",
                shifting.coefficient,
                shifting.speed_floor,
                shifting.max_shift_over_d0,
                if shifting.surface_tangential {
                    ""
                } else {
                    ", also normal to the surface"
                }
            ));
        }
        text
    }

    fn initial_summary(&self) -> String {
        let disorder = &self.initial.disorder;
        if disorder.amplitude_over_d0 == 0.0 {
            return "regular lattice".to_string();
        }
        let draw = match disorder.distribution {
            DisorderDistribution::Uniform => "uniform in +-",
            DisorderDistribution::FixedMagnitudeRandomSign => "random sign, magnitude ",
        };
        let direction = match disorder.direction {
            DisorderDirection::Both => "x and y",
            DisorderDirection::Horizontal => "x",
            DisorderDirection::Vertical => "y",
        };
        let which = match disorder.layers {
            Some(layers) => format!("first {layers} inflow layers"),
            None => "fluid particles".to_string(),
        };
        format!(
            "{which} displaced {draw}{} d0 in {direction}, seed {}",
            disorder.amplitude_over_d0, disorder.seed
        )
    }
}

fn gravity_summary(gravity: &Gravity) -> String {
    match gravity {
        Gravity::Constant(constant) => format!("constant g = {} m/s2", constant.g),
        Gravity::Sinusoidal(s) => format!(
            "g_d = 2g + {} g sin(2 pi t/{} s), g = {} m/s2",
            s.delta, s.period, s.g
        ),
        Gravity::Exponential(e) => format!(
            "g_d = 2g + {} g sin(2 pi t/{} s) exp({} pi t/{} s), g = {} m/s2",
            e.delta, e.period, e.epsilon, e.period, e.g
        ),
        Gravity::None {} => "none".to_string(),
    }
}

fn excitation_summary(excitation: &Excitation) -> String {
    match excitation {
        Excitation::Sway(sway) => format!(
            ", the tank swayed by X = {} m sin(2 pi t/{} s) (the body force -X''(t) along x)",
            Num(sway.amplitude),
            Num(sway.period)
        ),
    }
}

/// The kebab-case name serde writes for a unit enum variant.
fn serde_name<T: serde::Serialize>(value: &T) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::String(name)) => name,
        _ => String::from("?"),
    }
}

impl fmt::Display for Case {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (index, line) in self.summary_lines().iter().enumerate() {
            if index > 0 {
                writeln!(f)?;
            }
            write!(f, "{line}")?;
        }
        Ok(())
    }
}

/// The jet's inflow options that differ from the defaults, as " (a, b)", or "" for none.
fn inflow_options(jet: &JetGeometry) -> String {
    let options: Vec<&str> = [
        (jet.inflow_pressure == InflowPressure::Zero).then_some("held at p = 0"),
        (jet.inflow_rows == InflowRows::Recycled).then_some("rows recycled"),
    ]
    .into_iter()
    .flatten()
    .collect();
    if options.is_empty() {
        String::new()
    } else {
        format!(" ({})", options.join(", "))
    }
}
