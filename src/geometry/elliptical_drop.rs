//! Monaghan's (1994) elliptical drop at t = 0: the fluid particles on the lattice nodes
//! `(i d0, j d0)` inside the circle of radius R, moving with `u = (A0 x, -A0 y)`. No walls.
//!
//! Nodes with `i^2 + j^2 <= (R/d0)^2 (1 + 1e-9)` are kept (the tolerance keeps a node that
//! rounding puts a hair outside): about `pi (R/d0)^2` particles, so that with one d0^2 of
//! area each the patch has the circle's area, and one sits at the centre, where the exact
//! pressure is largest and the velocity is zero at all times.

use super::{InitialParticles, ParticleBuilder};
use crate::case::EllipticalDropGeometry;
use crate::particles::{ParticleKind, Vector};

/// Sets every particle's velocity to the drop's linear field `(A0 x, -A0 y)` at its position.
pub fn set_linear_velocity(drop: &EllipticalDropGeometry, initial: &mut InitialParticles) {
    let particles = &mut initial.particles;
    for (velocity, position) in particles.velocity.iter_mut().zip(&particles.position) {
        *velocity = Vector::new(
            drop.stretch_rate * position.x,
            -drop.stretch_rate * position.y,
        );
    }
}

/// The drop's particles at d0 (module doc), at rest: [`crate::geometry::build_initial`] gives
/// them the linear field once, after any `[initial] disorder` has moved them.
pub fn build(drop: &EllipticalDropGeometry, d0: f64) -> InitialParticles {
    let reach = (drop.radius / d0).floor() as i64;
    let limit = (drop.radius / d0).powi(2) * (1.0 + 1e-9);
    let mut builder = ParticleBuilder::with_capacity((4 * (reach + 1) * (reach + 1)) as usize, d0);
    for j in -reach..=reach {
        for i in -reach..=reach {
            if ((i * i + j * j) as f64) > limit {
                continue;
            }
            let position = Vector::new(i as f64 * d0, j as f64 * d0);
            builder.push(position, Vector::zeros(), ParticleKind::Fluid, 0);
        }
    }
    builder.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R = 20 d0: the Gauss circle count N(20) = 1257 nodes, symmetric about both axes, with
    /// zero net momentum and the linear velocity field.
    #[test]
    fn circle_of_lattice_nodes_with_the_linear_velocity() {
        let drop = EllipticalDropGeometry {
            radius: 1.0,
            stretch_rate: 2.0,
        };
        let mut initial = build(&drop, 0.05);
        set_linear_velocity(&drop, &mut initial);
        let particles = &initial.particles;
        assert_eq!(particles.len(), 1257);
        assert_eq!(initial.kind_counts().fluid, 1257);
        let momentum: Vector = particles.velocity.iter().sum();
        assert!(momentum.norm() < 1e-9, "{momentum}");
        for k in 0..particles.len() {
            let (r, u) = (particles.position[k], particles.velocity[k]);
            assert!(r.norm() <= 1.0 + 1e-9);
            assert!((u - Vector::new(2.0 * r.x, -2.0 * r.y)).norm() < 1e-12);
        }
        assert!(particles.position.iter().any(|r| r.norm() < 1e-12));
    }

    /// A drop too small for an interior, or one that is not stretched, is refused with file,
    /// line, column and field; the case files build.
    #[test]
    fn bad_drops_are_refused_with_their_location() {
        let text = "[case]\nname = \"d\"\n\n[geometry]\nkind = \"elliptical-drop\"\n\
                    radius = 0.1\nstretch_rate = -1.0\n\n[particles]\nd0 = 0.05\n\n\
                    [time]\nend = 0.1\ndt_max = 1e-3\n";
        let error = crate::case::Case::from_str(text, std::path::Path::new("cases/d.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("cases/d.toml:6:10: geometry.radius: must be >= 2 re = 0.24 m"),
            "{error}"
        );
        assert!(
            error.contains("cases/d.toml:7:16: geometry.stretch_rate: must be > 0, got -1"),
            "{error}"
        );
        for name in ["elliptical-drop.toml", "elliptical-drop-coarse.toml"] {
            let case = crate::geometry::test_support::load_case(name);
            let initial = crate::geometry::build_initial(&case).unwrap();
            assert!(initial.kind_counts().fluid > 1000, "{name}");
        }
        let text = text
            .replace("radius = 0.1", "radius = 1.0")
            .replace("stretch_rate = -1.0", "stretch_rate = 1.0")
            + "\n[physics]\nkinematic_viscosity = 1e-6\ngravity = { kind = \"constant\", g = 9.81 }\n";
        let error = crate::case::Case::from_str(&text, std::path::Path::new("cases/d.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("physics.gravity: must be { kind = \"none\" }")
                && error.contains("physics.kinematic_viscosity: must be 0"),
            "{error}"
        );
    }

    /// A disordered drop starts on the exact flow: the linear field at the displaced
    /// positions.
    #[test]
    fn a_disordered_drop_moves_with_the_linear_field() {
        let mut case = crate::geometry::test_support::load_case("elliptical-drop-coarse.toml");
        case.initial.disorder.amplitude_over_d0 = 0.05;
        let initial = crate::geometry::build_initial(&case).unwrap();
        let moved = (0..initial.particles.len())
            .filter(|&k| initial.displacement[k].norm() > 0.0)
            .count();
        assert!(moved > 1000, "{moved}");
        for k in 0..initial.particles.len() {
            let (r, u) = (initial.particles.position[k], initial.particles.velocity[k]);
            assert!((u - Vector::new(r.x, -r.y)).norm() < 1e-12, "{k}: {r} {u}");
        }
    }
}
