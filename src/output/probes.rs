//! Probes: values of the particle fields at fixed points, sampled on the particles near them.
//!
//! How a point value is taken ([`ProbeSampling`]):
//! - `nearest-fluid`: the value of the fluid particle nearest to the point (ties: lowest index);
//! - `nearest`: the same over every particle but dummies;
//! - `nearest-wall`: the nearest wall particle, as MPS codes read wall pressure sensors. In a
//!   tank the free-surface row (p = 0) lies d0/2 below the water's top and the first wall row
//!   d0/2 below the bottom, so the wall row is exactly the water depth below the surface row
//!   and a bottom probe reads `rho g h` at rest, at any d0. (The pressure at the wall face
//!   itself, by `linear-fit`, reads `rho g (h - d0/2)`: the MPS surface offset.)
//! - `kernel-average`: `sum_j w(|r_j - x|) f_j / sum_j w(|r_j - x|)` over fluid and wall
//!   particles within re (Shepard);
//! - `linear-fit`: a moving-least-squares fit `f(r) ~ a + b . (r - x)` over fluid and
//!   non-surface wall particles within re, with the kernel as weight, evaluated at the point
//!   (`a`): exact for linear fields, so a probe on the bottom of a tank at rest reads the
//!   hydrostatic pressure at its own depth, between the fluid row above and the wall row
//!   below. Falls back to `kernel-average` if the 3x3 moment matrix is singular.
//!
//! Distributed runs ([`sample`] over a [`Domain`]): for the `nearest*` samplings each rank
//! offers its nearest owned candidate and the global nearest wins (ties: lowest global id,
//! which is the lowest index of a one-rank run). The fits are evaluated by the one rank whose
//! subdomain holds the probe point, over its owned and halo particles: every particle within
//! re of the point lies within re of that subdomain, so inside the halo (width re + d0, built
//! at the step's start) as long as no particle moved d0 or more in the step, and the set is
//! the one a single rank would use. The explicit update's move is checked (under d0 / 2,
//! src/fluid/step.rs); the correction's, the collisions' and the shifts' are not. The caller
//! refreshes the halo copies' motion and PND before sampling.
//!
//! Quantities: `pressure` (Pa), `pnd-ratio` (n/n0 of the sampled particles), `velocity`
//! (speed |u|, m/s), `scalar` (the pressure field, which holds phi in scalar problems), and
//! `surface-height` (m), a wave gauge read over a column of particles ([`surface_height`]).

use crate::case::{Probe, ProbeQuantity, ProbeSampling};
use crate::domain::{nearest_candidate, Candidate, Domain};
use crate::kernel::Wendland;
use crate::output::wave_gauge::kernel_surface_height;
use crate::particles::{ParticleKind, Particles, Vector};
use nalgebra::{Matrix3, Vector3};

/// The per-particle field a probe reads.
fn field_value(particles: &Particles, n0: f64, quantity: ProbeQuantity, j: usize) -> f64 {
    match quantity {
        ProbeQuantity::Pressure | ProbeQuantity::Scalar => particles.pressure[j],
        ProbeQuantity::PndRatio => particles.pnd[j] / n0,
        ProbeQuantity::Velocity => particles.velocity[j].norm(),
        // read over a column, not a particle: [`surface_height`]
        ProbeQuantity::SurfaceHeight => f64::NAN,
    }
}

/// The highest centre y of the owned fluid particles with `|x_j - x| < d0` and
/// `n_j >= min_pnd` (`-inf` for none): the column a `surface-height` probe reads.
pub fn column_top(particles: &Particles, x: f64, d0: f64, min_pnd: f64) -> f64 {
    particles
        .owned()
        .filter(|&j| {
            particles.kind[j] == ParticleKind::Fluid
                && (particles.position[j].x - x).abs() < d0
                && particles.pnd[j] >= min_pnd
        })
        .map(|j| particles.position[j].y)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The PND (in n0) from which a fluid particle counts for a wave gauge: particles thrown off
/// the surface have at most a neighbour or two (a pair at d0 has n = 0.19 n0), while the
/// surface's own particles have about half a full support.
pub const GAUGE_MIN_PND_RATIO: f64 = 0.4;

/// The top-particle `surface-height` gauge at `x` (collective): the top, `y_j + d0/2`, of the
/// highest fluid particle with `|x_j - x| < d0` and `n_j >= min_pnd` over every rank (owned
/// particles only, so each counts once); NaN where no particle qualifies (a dry column).
pub fn surface_height(
    particles: &Particles,
    x: f64,
    d0: f64,
    min_pnd: f64,
    domain: &dyn Domain,
) -> f64 {
    let highest = domain.max(column_top(particles, x, d0, min_pnd));
    if highest.is_finite() {
        highest + 0.5 * d0
    } else {
        f64::NAN
    }
}

/// A `surface-height` probe's reading (collective), by its sampling: the kernel gauge
/// ([`kernel_surface_height`], `kernel-average`) or the top particle ([`surface_height`]),
/// fluid counted from `n_j >= min_pnd` (`GAUGE_MIN_PND_RATIO n0` in a run), in a tank of
/// inner length `tank_length`.
pub fn gauge_height(
    probe: &Probe,
    particles: &Particles,
    (tank_length, kernel): (f64, &Wendland),
    (d0, min_pnd): (f64, f64),
    domain: &dyn Domain,
) -> f64 {
    let x = probe.position[0];
    if probe.sampling == ProbeSampling::KernelAverage {
        kernel_surface_height(particles, x, tank_length, kernel, (d0, min_pnd), domain)
    } else {
        surface_height(particles, x, d0, min_pnd, domain)
    }
}

/// Samples `probe` over all ranks of `domain` (collective). `surface[j]` marks free-surface
/// particles (owned and halo). Returns `(distance to the nearest particle used, value)` on
/// every rank, or `None` if no particle qualifies anywhere.
pub fn sample(
    probe: &Probe,
    particles: &Particles,
    surface: &[bool],
    kernel: &Wendland,
    n0: f64,
    domain: &dyn Domain,
) -> Option<(f64, f64)> {
    let point = Vector::new(probe.position[0], probe.position[1]);
    let local = match probe.sampling {
        ProbeSampling::KernelAverage | ProbeSampling::LinearFit => domain
            .owns_point(&point)
            .then(|| fit(probe, particles, surface, kernel, n0, &point))
            .flatten(),
        _ => nearest_owned(probe, particles, n0, &point),
    };
    domain.nearest(local).map(|c| (c.distance, c.value))
}

/// The nearest owned particle of the sampling's kinds (ties: lowest global id).
fn nearest_owned(
    probe: &Probe,
    particles: &Particles,
    n0: f64,
    point: &Vector,
) -> Option<Candidate> {
    let keep = |kind: ParticleKind| match probe.sampling {
        ProbeSampling::NearestFluid => kind == ParticleKind::Fluid,
        ProbeSampling::NearestWall => kind == ParticleKind::Wall,
        _ => kind != ParticleKind::Dummy,
    };
    nearest_candidate(
        particles
            .owned()
            .filter(|&j| keep(particles.kind[j]))
            .map(|j| Candidate {
                distance: (particles.position[j] - point).norm(),
                global_id: particles.global_id[j],
                value: field_value(particles, n0, probe.quantity, j),
            }),
    )
}

/// `kernel-average` or `linear-fit` at `point` over every particle present (owned and halo).
fn fit(
    probe: &Probe,
    particles: &Particles,
    surface: &[bool],
    kernel: &Wendland,
    n0: f64,
    point: &Vector,
) -> Option<Candidate> {
    let point = *point;
    let distance = |j: usize| (particles.position[j] - point).norm();
    let value = |j: usize| field_value(particles, n0, probe.quantity, j);
    let near: Vec<usize> = (0..particles.len())
        .filter(|&j| {
            matches!(particles.kind[j], ParticleKind::Fluid | ParticleKind::Wall)
                && distance(j) <= kernel.re
                && !(probe.sampling == ProbeSampling::LinearFit
                    && particles.kind[j] == ParticleKind::Wall
                    && surface.get(j).copied().unwrap_or(false))
        })
        .collect();
    let closest = nearest_candidate(near.iter().map(|&j| Candidate {
        distance: distance(j),
        global_id: particles.global_id[j],
        value: 0.0,
    }))?;
    let weights: Vec<f64> = near.iter().map(|&j| kernel.w(distance(j))).collect();
    let total: f64 = weights.iter().sum();
    let shepard = near
        .iter()
        .zip(&weights)
        .map(|(&j, w)| w * value(j))
        .sum::<f64>()
        / total;
    if probe.sampling == ProbeSampling::KernelAverage {
        return Some(Candidate {
            value: shepard,
            ..closest
        });
    }
    let mut moment = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for (&j, &w) in near.iter().zip(&weights) {
        let d = particles.position[j] - point;
        let basis = Vector3::new(1.0, d.x / kernel.re, d.y / kernel.re);
        moment += w * basis * basis.transpose();
        rhs += w * value(j) * basis;
    }
    let fit = moment
        .try_inverse()
        .filter(|inverse| inverse.iter().all(|v| v.is_finite()))
        .map(|inverse| (inverse * rhs)[0]);
    Some(Candidate {
        value: fit.unwrap_or(shepard),
        ..closest
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const D0: f64 = 0.01;
    const N0: f64 = 1.631489;

    /// The linear pressure field the lattice carries.
    fn linear(r: Vector) -> f64 {
        1000.0 + 2.0e4 * r.x - 9.81e3 * r.y
    }

    /// A tank bottom in miniature: fluid on the nodes (i d0, j d0), i = 0..12, j = 0..7; one
    /// wall row at y = -d0; two dummy rows below. Fluid and wall particles carry the linear
    /// field, PND n0 (1 + x) and speed 1 + y; the dummies a pressure of 1e6 Pa that no sampling
    /// may read. Global ids follow the push order. Returns the particles and the index of the
    /// wall particle at (6 d0, -d0), flagged free surface with p = 0 (as a dry wall particle
    /// is): `linear-fit` must leave it out, `kernel-average` takes it.
    fn lattice() -> (Particles, Vec<bool>, usize) {
        let mut particles = Particles::new();
        let mut surface = Vec::new();
        let mut flagged = usize::MAX;
        for j in -3..8 {
            for i in 0..13 {
                let r = Vector::new(i as f64 * D0, j as f64 * D0);
                let kind = match j {
                    -3 | -2 => ParticleKind::Dummy,
                    -1 => ParticleKind::Wall,
                    _ => ParticleKind::Fluid,
                };
                let id = particles.len() as u64;
                let k = particles.push(r, Vector::new(0.0, 1.0 + r.y), kind, id);
                particles.pressure[k] = if kind == ParticleKind::Dummy {
                    1e6
                } else {
                    linear(r)
                };
                particles.pnd[k] = N0 * (1.0 + r.x);
                let dry = kind == ParticleKind::Wall && i == 6;
                if dry {
                    particles.pressure[k] = 0.0;
                    flagged = k;
                }
                surface.push(dry);
            }
        }
        (particles, surface, flagged)
    }

    fn probe(sampling: ProbeSampling, quantity: ProbeQuantity, at: Vector) -> Probe {
        Probe {
            name: "P".into(),
            position: [at.x, at.y],
            quantity,
            sampling,
        }
    }

    fn kernel() -> Wendland {
        Wendland::new(2.4 * D0)
    }

    /// method.md's kernel, written out: `(1 - s)^4 (1 + 4 s)`, s = r/re, 0 beyond re.
    fn w(r: f64) -> f64 {
        let s = r / (2.4 * D0);
        if s > 1.0 {
            0.0
        } else {
            (1.0 - s).powi(4) * (1.0 + 4.0 * s)
        }
    }

    fn fitted(sampling: ProbeSampling, quantity: ProbeQuantity, at: Vector) -> Candidate {
        let (particles, surface, _) = lattice();
        fit(
            &probe(sampling, quantity, at),
            &particles,
            &surface,
            &kernel(),
            N0,
            &at,
        )
        .expect("particles within re")
    }

    fn nearest(sampling: ProbeSampling, quantity: ProbeQuantity, at: Vector) -> Candidate {
        let (particles, _, _) = lattice();
        nearest_owned(&probe(sampling, quantity, at), &particles, N0, &at).expect("a particle")
    }

    /// `linear-fit` reproduces the linear field exactly, off the lattice nodes, in the fluid
    /// and between the fluid's bottom row and the wall row (where its neighbourhood is one-
    /// sided above the dummies and holds the p = 0 surface wall particle, left out).
    #[test]
    fn linear_fit_is_exact_for_a_linear_field() {
        for at in [
            Vector::new(0.0437, 0.0312),
            Vector::new(0.0600, -0.0050), // above the flagged wall particle
            Vector::new(0.0551, 0.0),
        ] {
            let value = fitted(ProbeSampling::LinearFit, ProbeQuantity::Pressure, at).value;
            assert!(
                (value - linear(at)).abs() < 1e-9 * linear(at),
                "at {at:?}: {value} vs {}",
                linear(at)
            );
        }
    }

    /// `kernel-average` is the Shepard mean over fluid and wall particles within re (the
    /// surface-flagged wall particle included, dummies not), computed here directly; at an
    /// interior node with a symmetric neighbourhood it is the linear field's value there.
    #[test]
    fn kernel_average_is_the_shepard_mean_of_fluid_and_wall_particles() {
        let (particles, _, flagged) = lattice();
        for at in [Vector::new(0.0600, -0.0050), Vector::new(0.0437, 0.0312)] {
            let (mut weighted, mut total) = (0.0, 0.0);
            for j in 0..particles.len() {
                if particles.kind[j] == ParticleKind::Dummy {
                    continue;
                }
                let weight = w((particles.position[j] - at).norm());
                weighted += weight * particles.pressure[j];
                total += weight;
            }
            let value = fitted(ProbeSampling::KernelAverage, ProbeQuantity::Pressure, at).value;
            assert!(
                (value - weighted / total).abs() < 1e-9 * value.abs(),
                "at {at:?}: {value} vs {}",
                weighted / total
            );
        }
        // the flagged wall particle (p = 0) pulls the average below the field next to it
        let at = particles.position[flagged] + Vector::new(0.0, 0.5 * D0);
        let value = fitted(ProbeSampling::KernelAverage, ProbeQuantity::Pressure, at).value;
        assert!(value < linear(at) - 10.0, "{value} vs {}", linear(at));
        let node = Vector::new(0.06, 0.04);
        let value = fitted(ProbeSampling::KernelAverage, ProbeQuantity::Pressure, node).value;
        assert!(
            (value - linear(node)).abs() < 1e-9 * linear(node),
            "{value}"
        );
    }

    /// The `nearest*` samplings pick the particle their docs name: the nearest of any kind
    /// but dummy, the nearest fluid particle, the nearest wall particle; a tie goes to the
    /// lowest global id.
    #[test]
    fn the_nearest_samplings_pick_their_particle() {
        use ProbeQuantity::{PndRatio, Pressure, Velocity};
        // just above a dummy at (3 d0, -2 d0): nearest non-dummy is the wall particle above
        let at = Vector::new(0.03, -0.0185);
        let wall = Vector::new(0.03, -0.01);
        let c = nearest(ProbeSampling::Nearest, Pressure, at);
        assert_eq!(c.value, linear(wall));
        assert!((c.distance - 0.0085).abs() < 1e-12);
        let fluid = Vector::new(0.03, 0.0);
        assert_eq!(
            nearest(ProbeSampling::NearestFluid, Pressure, at).value,
            linear(fluid)
        );
        assert_eq!(
            nearest(ProbeSampling::NearestWall, Pressure, at).value,
            linear(wall)
        );
        // inside the fluid, the nearest wall particle is still the one below
        let at = Vector::new(0.0812, 0.0345);
        assert_eq!(
            nearest(ProbeSampling::NearestWall, Pressure, at).value,
            linear(Vector::new(0.08, -0.01))
        );
        let c = nearest(ProbeSampling::NearestFluid, Pressure, at);
        assert_eq!(c.value, linear(Vector::new(0.08, 0.03)));
        // the other quantities of the same particle: n/n0 and |u|
        let c = nearest(ProbeSampling::NearestFluid, PndRatio, at);
        assert!((c.value - 1.08).abs() < 1e-12, "{}", c.value);
        let c = nearest(ProbeSampling::NearestFluid, Velocity, at);
        assert!((c.value - 1.03).abs() < 1e-12, "{}", c.value);
        // an exact tie (distances 0.5 and 0.5): the lower global id wins, not the first pushed
        let mut pair = Particles::new();
        for (x, id, p) in [(0.5, 9, 1.0), (-0.5, 4, 2.0)] {
            let k = pair.push(
                Vector::new(x, 0.0),
                Vector::zeros(),
                ParticleKind::Fluid,
                id,
            );
            pair.pressure[k] = p;
        }
        let origin = Vector::zeros();
        let probe = probe(ProbeSampling::NearestFluid, Pressure, origin);
        let c = nearest_owned(&probe, &pair, N0, &origin).expect("a particle");
        assert_eq!((c.global_id, c.value), (4, 2.0));
    }
}
