//! The dam break (Martin & Moyce 1952; Koshizuka & Oka 1996): the water column
//! `[0, a] x [0, 2a]` against the left wall of a tank, released at t = 0.
//!
//! The particles are exactly those of the tank ([`super::tank::build`]) whose water column is
//! `column_width` wide and `column_height` deep: the same cell-centred lattice, so the column
//! holds `a/d0` columns and `column_height/d0` rows of fluid (`2 (a/d0)^2` particles for
//! n^2 = 2: a/d0 = 22, 71, 224, 707 give about 10^3, 10^4, 10^5, 10^6), its faces lie d0/2
//! beyond the outermost fluid centres, and the walls (1 wall + 2 dummy layers by default)
//! are the tank's.

use super::{tank, InitialParticles};
use crate::case::DamBreakGeometry;

/// The dam break's particles at d0 (module doc); errors name the dam-break fields.
pub fn build(dam: &DamBreakGeometry, d0: f64) -> Result<InitialParticles, String> {
    tank::build(&dam.tank(), d0).map_err(|error| {
        error
            .replace("geometry.water_column_width", "geometry.column_width")
            .replace("geometry.water_depth", "geometry.column_height")
            .replace("geometry.length", "geometry.tank_length")
            .replace("geometry.height", "geometry.tank_height")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::build_initial;
    use crate::geometry::test_support::load_case;
    use crate::particles::ParticleKind;

    fn column(a: f64, length: f64) -> DamBreakGeometry {
        DamBreakGeometry {
            column_width: a,
            column_height: None,
            tank_length: length,
            tank_height: None,
            wall_layers: 1,
            dummy_layers: 2,
        }
    }

    /// a = 0.146 m at d0 = a/20: 20 x 40 fluid; the column's faces at x = a, y = 2a.
    #[test]
    fn column_of_width_a_and_height_2a() {
        let a = 0.146;
        let d0 = a / 20.0;
        let initial = build(&column(a, 4.0 * a), d0).unwrap();
        assert_eq!(initial.kind_counts().fluid, 20 * 40);
        let fluid: Vec<_> = (0..initial.particles.len())
            .filter(|&k| initial.particles.kind[k] == ParticleKind::Fluid)
            .map(|k| initial.particles.position[k])
            .collect();
        let right = fluid.iter().map(|p| p.x).fold(f64::MIN, f64::max);
        let top = fluid.iter().map(|p| p.y).fold(f64::MIN, f64::max);
        assert!((right + 0.5 * d0 - a).abs() < 1e-12, "right = {right}");
        assert!((top + 0.5 * d0 - 2.0 * a).abs() < 1e-12, "top = {top}");
    }

    #[test]
    fn errors_name_the_dam_break_fields() {
        let dam = DamBreakGeometry {
            column_height: Some(0.292),
            ..column(0.1455, 0.584)
        };
        let error = build(&dam, 0.146 / 20.0).unwrap_err();
        assert!(error.contains("geometry.column_width"), "{error}");
    }

    #[test]
    fn the_case_file_builds() {
        let initial = build_initial(&load_case("dambreak.toml")).unwrap();
        let fluid = initial.kind_counts().fluid;
        assert!((800..=20_000).contains(&fluid), "fluid = {fluid}");
    }

    /// A bad dam-break field is refused with file, line, column and field.
    #[test]
    fn a_tank_shorter_than_the_column_is_refused_with_its_location() {
        let text = "[case]\nname = \"d\"\n\n[geometry]\nkind = \"dam-break\"\n\
                    column_width = 0.146\ntank_length = 0.1\n\n[particles]\nd0 = 0.0073\n\n\
                    [time]\nend = 0.1\ndt_max = 1e-3\n";
        let error = crate::case::Case::from_str(text, std::path::Path::new("cases/d.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("cases/d.toml:7:") && error.contains("geometry.tank_length: must be >"),
            "{error}"
        );
        let text = text.replace("tank_length = 0.1", "tank_length = 0.584\nlid = true");
        let error = crate::case::Case::from_str(&text, std::path::Path::new("cases/d.toml"))
            .unwrap_err()
            .to_string();
        assert!(error.contains("lid"), "{error}");
    }
}
