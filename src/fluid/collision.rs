//! The collision stabiliser of MPS codes (commonly credited to Koshizuka, Nobe & Oka 1998, Int.
//! J. Numer. Methods Fluids 26, 751-769; also e.g. Lee et al. 2011, Comput. Methods Appl.
//! Mech. Engrg. 200, 1113-1125; its parameters here are method.md's prototype's): a fluid
//! particle closer than `distance` to a neighbour that it approaches loses the approaching
//! part of the relative normal velocity, with restitution e.
//!
//! With `n = r_ij / |r_ij|` (`r_ij = r_j - r_i`, from i to j) and the approach speed
//! `a = (u_i - u_j) . n > 0`:
//! ```text
//! fluid-fluid (equal masses):        du_i = -(1 + e)/2 a n
//! fluid-wall/dummy (walls at rest):  du_i = -(1 + e)   a n
//! ```
//! and `r_i += dt du_i`. An inflow neighbour counts as fluid (the 1/2 share), though its own
//! velocity is never changed; any other kind as a wall. Candidates are the step's neighbour
//! list (built at r*), distances and velocities those after the velocity correction. Every
//! fluid particle is corrected from the velocities before the collisions of this step (a
//! Jacobi sweep), so the result does not depend on particle order and a pair is treated the
//! same from both sides (momentum conserved between fluids). Off by default; not part of the
//! paper's method; `[scheme.collision]` defaults to distance 0.8 d0 and e = 0.2 (method.md's
//! prototype). With `fluid_pairs` false only the fluid-wall/dummy pairs collide.

use crate::neighbours::NeighbourList;
use crate::particles::{ParticleKind, Particles, Vector};

/// `[scheme.collision]` in lengths: pairs closer than `distance` collide, with restitution
/// `restitution`; fluid-fluid (and fluid-inflow) pairs only with `fluid_pairs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionParameters {
    pub distance: f64,
    pub restitution: f64,
    pub fluid_pairs: bool,
}

/// Applies the collision model to the owned fluid particles; returns the number of particles
/// whose velocity changed. `corrections` is a reused buffer.
pub fn apply_collisions(
    particles: &mut Particles,
    neighbours: &NeighbourList,
    parameters: &CollisionParameters,
    dt: f64,
    corrections: &mut Vec<(usize, Vector)>,
) -> usize {
    corrections.clear();
    let distance2 = parameters.distance * parameters.distance;
    let restitution = parameters.restitution;
    for i in 0..particles.n_owned {
        if particles.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let mut delta = Vector::zeros();
        for &j in neighbours.of(i) {
            let j = j as usize;
            let r_ij = particles.position[j] - particles.position[i];
            let r2 = r_ij.norm_squared();
            if r2 >= distance2 || r2 == 0.0 {
                continue;
            }
            let normal = r_ij / r2.sqrt();
            let approach = (particles.velocity[i] - particles.velocity[j]).dot(&normal);
            if approach <= 0.0 {
                continue;
            }
            let share = match particles.kind[j] {
                ParticleKind::Fluid | ParticleKind::Inflow if !parameters.fluid_pairs => continue,
                ParticleKind::Fluid | ParticleKind::Inflow => 0.5,
                _ => 1.0,
            };
            delta -= (1.0 + restitution) * share * approach * normal;
        }
        if delta != Vector::zeros() {
            corrections.push((i, delta));
        }
    }
    for &(i, delta) in corrections.iter() {
        particles.velocity[i] += delta;
        particles.position[i] += dt * delta;
    }
    corrections.len()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::NeighbourSearch;

    /// The neighbour list of `particles` within the 1 mm collision distance of these tests.
    fn pairs_within_1mm(particles: &Particles) -> NeighbourList {
        let mut list = NeighbourList::new();
        NeighbourSearch::new(1e-3)
            .build(&particles.position, particles.n_owned, &mut list)
            .expect("finite positions");
        list
    }

    /// Fluid particle 0 at the origin moving +x at 1 m/s towards `other` (kind `kind`, at rest)
    /// 0.5 mm away: its velocity after one collision sweep (distance 1 mm, restitution 0).
    fn velocity_after(kind: ParticleKind, fluid_pairs: bool) -> Vector {
        let mut particles = Particles::with_capacity(2);
        particles.push(
            Vector::zeros(),
            Vector::new(1.0, 0.0),
            ParticleKind::Fluid,
            0,
        );
        particles.push(Vector::new(5e-4, 0.0), Vector::zeros(), kind, 1);
        let list = pairs_within_1mm(&particles);
        let parameters = CollisionParameters {
            distance: 1e-3,
            restitution: 0.0,
            fluid_pairs,
        };
        apply_collisions(&mut particles, &list, &parameters, 1e-4, &mut Vec::new());
        particles.velocity[0]
    }

    #[test]
    fn fluid_pairs_off_leaves_fluid_fluid_pairs_alone_and_keeps_the_walls() {
        // two fluid particles share the approach: each loses half of it (e = 0)
        assert!((velocity_after(ParticleKind::Fluid, true).x - 0.5).abs() < 1e-12);
        assert_eq!(
            velocity_after(ParticleKind::Fluid, false),
            Vector::new(1.0, 0.0)
        );
        assert_eq!(
            velocity_after(ParticleKind::Inflow, false),
            Vector::new(1.0, 0.0)
        );
        // a wall particle at rest stops the approach, with or without fluid pairs
        for fluid_pairs in [true, false] {
            assert!(velocity_after(ParticleKind::Wall, fluid_pairs).x.abs() < 1e-12);
        }
    }

    /// Two fluid particles closer than the collision distance, approaching along an oblique
    /// line, restitution 0.2: total momentum is conserved (equal masses), the relative normal
    /// velocity after is -e times the one before, and the tangential velocities are unchanged.
    #[test]
    fn a_fluid_pair_rebounds_with_the_restitution_and_keeps_its_momentum() {
        let restitution = 0.2;
        let (u0, u1) = (Vector::new(1.0, 0.3), Vector::new(-0.5, 0.2));
        let offset = 6e-4 * Vector::new(0.8, 0.6); // 0.6 mm < 1 mm, at an angle
        let mut particles = Particles::with_capacity(2);
        particles.push(Vector::new(0.01, 0.02), u0, ParticleKind::Fluid, 0);
        particles.push(Vector::new(0.01, 0.02) + offset, u1, ParticleKind::Fluid, 1);
        let list = pairs_within_1mm(&particles);
        let parameters = CollisionParameters {
            distance: 1e-3,
            restitution,
            fluid_pairs: true,
        };
        let changed = apply_collisions(&mut particles, &list, &parameters, 1e-4, &mut Vec::new());
        assert_eq!(changed, 2);
        let (v0, v1) = (particles.velocity[0], particles.velocity[1]);
        let normal = offset / offset.norm();
        let tangent = Vector::new(-normal.y, normal.x);
        let approach_before = (u0 - u1).dot(&normal);
        assert!(
            approach_before > 0.5,
            "the pair approaches: {approach_before}"
        );
        let approach_after = (v0 - v1).dot(&normal);
        assert!(
            (approach_after + restitution * approach_before).abs() < 1e-12,
            "relative normal velocity {approach_after}, expected {}",
            -restitution * approach_before
        );
        assert!(
            ((v0 + v1) - (u0 + u1)).norm() < 1e-12,
            "momentum {:?}",
            v0 + v1
        );
        for (before, after) in [(u0, v0), (u1, v1)] {
            assert!((after.dot(&tangent) - before.dot(&tangent)).abs() < 1e-12);
        }
        // a receding pair (velocities swapped) is left alone
        particles.velocity[0] = u1;
        particles.velocity[1] = u0;
        let before = particles.velocity.clone();
        particles.position[1] = particles.position[0] + offset;
        let changed = apply_collisions(&mut particles, &list, &parameters, 1e-4, &mut Vec::new());
        assert_eq!(changed, 0);
        assert_eq!(particles.velocity, before);
    }
}
