//! Checks of the `[geometry]` table: every kind's lengths, spacing and wall layers.

use super::Checker;
use crate::case::error::Num;
use crate::case::geometry::{
    DamBreakGeometry, EllipticalDropGeometry, Geometry, JetGeometry, TankGeometry,
    UnitSquareGeometry,
};
use crate::case::physics::Gravity;
use crate::case::schema::Case;

/// Layers of wall + dummy particles must give the fluid next to a wall its full support.
fn check_layers(check: &mut Checker, wall_layers: u32, dummy_layers: u32, re_over_d0: f64) {
    if wall_layers == 0 {
        check.fail("geometry.wall_layers", "must be >= 1, got 0");
    }
    if re_over_d0.is_finite() && re_over_d0 > 1.0 {
        let needed = re_over_d0.floor() as u32;
        if wall_layers + dummy_layers < needed {
            check.fail(
                "geometry.dummy_layers",
                format!(
                    "wall_layers + dummy_layers must be >= floor(re/d0) = {needed} (particles.re_over_d0 = {}) so that fluid next to a wall has full support, got {wall_layers} + {dummy_layers} = {}",
                    Num(re_over_d0),
                    wall_layers + dummy_layers
                ),
            );
        }
    }
}

pub(super) fn check_geometry(check: &mut Checker, case: &Case) {
    let d0 = case.particles.d0.unwrap_or(f64::NAN);
    let re_over_d0 = case.particles.re_over_d0;
    match &case.geometry {
        Geometry::Tank(tank) => check_tank(check, tank, d0, re_over_d0),
        Geometry::Jet(jet) => check_jet(check, jet, d0, re_over_d0),
        Geometry::DamBreak(dam) => check_dam_break(check, dam, d0, re_over_d0),
        Geometry::EllipticalDrop(drop) => check_drop(check, case, drop, d0, re_over_d0),
        Geometry::UnitSquare(square) => check_unit_square(check, square),
        Geometry::GridPoisson(grid) => {
            if grid.cells < 2 {
                check.fail(
                    "geometry.cells",
                    format!("must be >= 2, got {}", grid.cells),
                );
            }
            check.positive("geometry.side", grid.side);
        }
    }
}

fn check_tank(check: &mut Checker, tank: &TankGeometry, d0: f64, re_over_d0: f64) {
    check.positive("geometry.length", tank.length);
    check.positive("geometry.water_depth", tank.water_depth);
    check.positive("geometry.height", tank.height);
    if let Some(width) = tank.water_column_width {
        check.positive("geometry.water_column_width", width);
        if width > tank.length {
            check.fail(
                "geometry.water_column_width",
                format!("must be <= geometry.length = {}, got {width}", tank.length),
            );
        }
    }
    if tank.water_depth > tank.height {
        check.fail(
            "geometry.water_depth",
            format!(
                "must be <= geometry.height = {}, got {}",
                tank.height, tank.water_depth
            ),
        );
    }
    check.multiple_of_spacing("geometry.length", tank.length, d0);
    check.multiple_of_spacing("geometry.water_depth", tank.water_depth, d0);
    check.multiple_of_spacing("geometry.height", tank.height, d0);
    if let Some(width) = tank.water_column_width {
        check.multiple_of_spacing("geometry.water_column_width", width, d0);
    }
    check_layers(check, tank.wall_layers, tank.dummy_layers, re_over_d0);
}

fn check_dam_break(check: &mut Checker, dam: &DamBreakGeometry, d0: f64, re_over_d0: f64) {
    check.positive("geometry.column_width", dam.column_width);
    check.positive("geometry.tank_length", dam.tank_length);
    if let Some(height) = dam.column_height {
        check.positive("geometry.column_height", height);
    }
    if let Some(height) = dam.tank_height {
        check.positive("geometry.tank_height", height);
    }
    if dam.tank_length <= dam.column_width {
        check.fail(
            "geometry.tank_length",
            format!(
                "must be > geometry.column_width = {} (the water needs room to break), got {}",
                Num(dam.column_width),
                Num(dam.tank_length)
            ),
        );
    }
    if dam.tank_height() < dam.column_height() {
        check.fail(
            "geometry.tank_height",
            format!(
                "must be >= the column height {}, got {}",
                Num(dam.column_height()),
                Num(dam.tank_height())
            ),
        );
    }
    check.multiple_of_spacing("geometry.column_width", dam.column_width, d0);
    check.multiple_of_spacing("geometry.column_height", dam.column_height(), d0);
    check.multiple_of_spacing("geometry.tank_length", dam.tank_length, d0);
    check.multiple_of_spacing("geometry.tank_height", dam.tank_height(), d0);
    check_layers(check, dam.wall_layers, dam.dummy_layers, re_over_d0);
}

fn check_jet(check: &mut Checker, jet: &JetGeometry, d0: f64, re_over_d0: f64) {
    check.positive("geometry.jet_width", jet.jet_width);
    check.positive("geometry.plate_distance", jet.plate_distance);
    check.positive("geometry.plate_length", jet.plate_length);
    check.positive("geometry.jet_velocity", jet.jet_velocity);
    if jet.plate_length < jet.jet_width {
        check.fail(
            "geometry.plate_length",
            format!(
                "must be >= geometry.jet_width = {}, got {}",
                jet.jet_width, jet.plate_length
            ),
        );
    }
    if jet.inflow_layers == 0 {
        check.fail("geometry.inflow_layers", "must be >= 1, got 0");
    }
    // The inflow moves at the jet velocity whatever the flow below it: no particle's support
    // may reach both its lowest row (y = D + d0/2) and the plate's top row (y = -d0/2), or
    // the prescribed motion presses on the plate through a single support (D = d0 gave
    // 32 m/s and a thousand times rho U^2 / 2). So D + d0 > 2 re.
    let closest = 2.0 * re_over_d0 * d0 - d0;
    if jet.plate_distance.is_finite() && jet.plate_distance <= closest {
        check.fail(
            "geometry.plate_distance",
            format!(
                "must be > 2 re - d0 = {} (no particle's support may reach both the inflow \
                 and the plate), got {}",
                Num(closest),
                Num(jet.plate_distance)
            ),
        );
    }
    check.multiple_of_spacing("geometry.jet_width", jet.jet_width, d0);
    check.multiple_of_spacing("geometry.plate_length", jet.plate_length, d0);
    check_layers(check, jet.wall_layers, jet.dummy_layers, re_over_d0);
}

/// The drop needs an interior: a radius of at least twice the kernel radius; and its exact
/// solution holds for an inviscid drop without gravity only.
fn check_drop(
    check: &mut Checker,
    case: &Case,
    drop: &EllipticalDropGeometry,
    d0: f64,
    re_over_d0: f64,
) {
    if !matches!(case.physics.gravity, Gravity::None {}) {
        check.fail(
            "physics.gravity",
            "must be { kind = \"none\" } for an elliptical drop (its exact solution has no body force)",
        );
    }
    if case.physics.kinematic_viscosity != 0.0 {
        check.fail(
            "physics.kinematic_viscosity",
            format!(
                "must be 0 for an elliptical drop (its exact solution is inviscid), got {}",
                Num(case.physics.kinematic_viscosity)
            ),
        );
    }
    check.positive("geometry.radius", drop.radius);
    check.positive("geometry.stretch_rate", drop.stretch_rate);
    let smallest = 2.0 * re_over_d0 * d0;
    if drop.radius.is_finite() && smallest.is_finite() && drop.radius < smallest {
        check.fail(
            "geometry.radius",
            format!(
                "must be >= 2 re = {} m (a drop with an interior beyond its free surface), got {}",
                Num(smallest),
                Num(drop.radius)
            ),
        );
    }
}

fn check_unit_square(check: &mut Checker, square: &UnitSquareGeometry) {
    check.positive("geometry.side", square.side);
    if square.divisions < 2 {
        let got = square.divisions;
        check.fail("geometry.divisions", format!("must be >= 2, got {got}"));
    }
    check.positive("geometry.diffusivity", square.diffusivity);
}
