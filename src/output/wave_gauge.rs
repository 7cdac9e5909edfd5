//! The kernel wave gauge: a `surface-height` probe with `sampling = "kernel-average"`.
//!
//! The top-particle gauge ([`super::probes::surface_height`]) reads the top of the highest
//! fluid particle near the gauge's x, so it jumps by up to a d0 when another particle
//! becomes its column's top. This one reads a continuous surface instead, the way SPH
//! codes' gauges do (the smoothed amount of water along a vertical line, and the height
//! where it falls to what a lattice's has at its surface, about half its inside's):
//!
//! ```text
//! m(y)   = sum_j g(x_j - x) w(|y_j - y|)                  over the matter particles j
//! g(s)   = 1 for |s| <= d0,  (1 + cos(pi (|s| - d0) / (2 d0))) / 2 to 0 at |s| = 3 d0
//! m_s    = sum_i g(x_i - x) sum_{k >= 0} w((k + 1/2) d0)  (the lattice's m at its surface)
//! eta    = the highest y with m(y) = m_s                  (linear between samples)
//! ```
//!
//! with the scheme's Wendland kernel `w` as the vertical profile (support re) and a
//! horizontal window `g` flat over the nearest columns; `x_i = (i + 1/2) d0` are the tank
//! lattice's columns between the side walls. The matter is the fluid with n >= 0.4 n0 (as
//! the top-particle gauge, a particle thrown off the surface, alone or in a pair, has less)
//! and the floor: the wall and dummy particles below the floor (y < 0) between the side
//! walls (0 <= x <= length). The side walls are left out, so the line may lie on a wall's face
//! (x = 0 or x = length), where the window holds the three columns next to the wall.
//!
//! Why `m_s`: on the tank's lattice filled up to a flat surface (the top of its top row, its
//! centre + d0/2, where the top-particle gauge reads), the rows below lie at (k + 1/2) d0
//! under the surface, so m there is exactly `m_s`, at any x and re: the gauge reads that
//! surface exactly (to the sampling's rounding), down to a dry bed, which reads 0 because
//! the floor counts as matter. As `w` is symmetric, `m_s` is about half of m inside the
//! water (the rows below the surface, reflected about it, are the rows that would lie
//! above): 1.3 % below half of m's mean there at re = 2.4 d0, the lattice's ripple along y.
//!
//! Why a flat window, not the 2D kernel `w(|r_j - (x, y)|)`: on a wall's face the 2D kernel
//! weighs the column next to the wall almost alone and steeply by its distance from the
//! wall, so a column standing 0.1 d0 off the wall (as the water next to a side wall does in
//! the sloshing tank) read as a surface several mm low. The flat window counts that column
//! at its full weight wherever it stands within d0 of the line.
//!
//! Why the lattice's `m_s` and not one from the run's own m below the surface: that one
//! carries the flow's compression, which peaks where the bottom row is pressed onto the
//! floor (m up to 10 % above the lattice's in the sloshing tank), and a reference taken
//! from it would move the gauge with the pressure. The water's own compression (about 1 %
//! of m) moves this gauge by a few hundredths of a d0.
//!
//! Choices of ours (the paper has no gauge): the window's widths; samples every d0/20 along
//! y, from re below the lowest matter particle within the window to re above the highest;
//! a blob of water above the gauge's surface reads as water. Distributed runs:
//! each rank sums its owned particles into the same samples and the samples are summed over
//! the ranks (so each particle counts once), and every rank finds the same crossing.

use crate::domain::Domain;
use crate::kernel::Wendland;
use crate::particles::{ParticleKind, Particles};

/// Samples per d0 along the gauge's line.
const SAMPLES_PER_D0: usize = 20;

/// The horizontal window `g(dx)` (module docs): 1 within d0, a raised cosine to 0 at 3 d0.
fn window(dx: f64, d0: f64) -> f64 {
    let beyond = (dx.abs() - d0) / (2.0 * d0);
    if beyond <= 0.0 {
        1.0
    } else if beyond >= 1.0 {
        0.0
    } else {
        0.5 * (1.0 + (std::f64::consts::PI * beyond).cos())
    }
}

/// The kernel gauge's surface height (m) on the vertical line at `x` in a tank of inner
/// length `length` (collective; module docs), counting the fluid particles with
/// `n_j >= min_fluid_pnd` (`GAUGE_MIN_PND_RATIO n0` in a run, src/output/probes.rs). NaN when no matter on the line reaches `m_s`.
pub fn kernel_surface_height(
    particles: &Particles,
    x: f64,
    length: f64,
    kernel: &Wendland,
    (d0, min_fluid_pnd): (f64, f64),
    domain: &dyn Domain,
) -> f64 {
    let re = kernel.re;
    let is_matter = |j: usize| {
        let r = particles.position[j];
        match particles.kind[j] {
            ParticleKind::Fluid => particles.pnd[j] >= min_fluid_pnd,
            ParticleKind::Wall | ParticleKind::Dummy => r.y < 0.0 && (0.0..=length).contains(&r.x),
            _ => false,
        }
    };
    let near: Vec<(f64, f64)> = particles
        .owned()
        .filter(|&j| is_matter(j))
        .map(|j| {
            (
                window(particles.position[j].x - x, d0),
                particles.position[j].y,
            )
        })
        .filter(|&(weight, _)| weight > 0.0)
        .collect();
    let heights = near.iter().map(|&(_, y)| y);
    let lowest = -domain.max(-heights.clone().fold(f64::INFINITY, f64::min));
    let highest = domain.max(heights.fold(f64::NEG_INFINITY, f64::max));
    // none anywhere (and, were a position not finite, no grid to lay)
    if !(lowest.is_finite() && highest.is_finite()) {
        return f64::NAN;
    }
    let step = d0 / SAMPLES_PER_D0 as f64;
    let bottom = lowest - re;
    let samples = ((highest + re - bottom) / step).ceil() as usize + 1;
    let mut matter = vec![0.0; samples];
    for &(weight, y_j) in &near {
        let first = ((y_j - re - bottom) / step).ceil().max(0.0) as usize;
        let last = (((y_j + re - bottom) / step).floor() as usize).min(samples - 1);
        for (k, m) in matter.iter_mut().enumerate().take(last + 1).skip(first) {
            let y = bottom + k as f64 * step;
            *m += weight * kernel.w((y_j - y).abs());
        }
    }
    domain.sum_each(&mut matter);
    crossing(
        &matter,
        bottom,
        step,
        lattice_surface_matter(x, length, kernel, d0),
    )
}

/// The highest y (linear between samples) where the samples `matter[k]` at
/// `y = bottom + k step` fall to `level`; NaN when none reaches it.
fn crossing(matter: &[f64], bottom: f64, step: f64, level: f64) -> f64 {
    // the last sample lies re above every particle, where m = 0 < level
    match matter.iter().rposition(|&m| m >= level) {
        Some(k) if k + 1 < matter.len() => {
            let (above, below) = (matter[k + 1], matter[k]);
            bottom + step * (k as f64 + (below - level) / (below - above))
        }
        _ => f64::NAN,
    }
}

/// `m_s` at `x` (module docs): the m of the tank's lattice (src/geometry/tank.rs: columns
/// at `(i + 1/2) d0` between the side walls, rows at `(k + 1/2) d0` below the surface) on
/// the line at `x`, at the surface.
fn lattice_surface_matter(x: f64, length: f64, kernel: &Wendland, d0: f64) -> f64 {
    let columns = (length / d0).round() as i64;
    let nearest = (x / d0).floor() as i64;
    let column_weight: f64 = (nearest - 4..=nearest + 4)
        .filter(|i| (0..columns).contains(i))
        .map(|i| window((i as f64 + 0.5) * d0 - x, d0))
        .sum();
    let rows = (kernel.re / d0).ceil() as i64 + 1;
    let row_sum: f64 = (0..rows).map(|k| kernel.w((k as f64 + 0.5) * d0)).sum();
    column_weight * row_sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::SingleRank;
    use crate::particles::Vector;

    const D0: f64 = 0.01;
    const LENGTH: f64 = 0.6;

    /// The tank's lattice (src/geometry/tank.rs): `rows` of fluid over the inner length,
    /// `extra` more rows in column i for each `(i, extra)` given, three floor rows below and
    /// three wall columns beside, to y = 0.3; every PND n0 = 1.
    fn tank(rows: i64, extra: &[(i64, i64)]) -> Particles {
        let mut particles = Particles::new();
        let columns = (LENGTH / D0).round() as i64;
        for i in -3..columns + 3 {
            for j in -3..30 {
                let inside = (0..columns).contains(&i) && j >= 0;
                let height = rows + extra.iter().find(|e| e.0 == i).map_or(0, |e| e.1);
                let kind = if !inside {
                    ParticleKind::Wall
                } else if j < height {
                    ParticleKind::Fluid
                } else {
                    continue;
                };
                let at = Vector::new((i as f64 + 0.5) * D0, (j as f64 + 0.5) * D0);
                let j = particles.push(at, Vector::zeros(), kind, particles.len() as u64);
                particles.pnd[j] = 1.0;
            }
        }
        particles
    }

    /// The kernel gauge at `x`, fluid counted from n = 0.4 n0 as in a run.
    fn gauge(particles: &Particles, x: f64) -> f64 {
        let kernel = Wendland::new(2.4 * D0);
        let min_pnd = crate::output::probes::GAUGE_MIN_PND_RATIO; // n0 = 1 here
        kernel_surface_height(particles, x, LENGTH, &kernel, (D0, min_pnd), &SingleRank)
    }

    /// Adds a fluid particle at `at` with PND `pnd` (in n0).
    fn add(particles: &mut Particles, at: Vector, pnd: f64) -> usize {
        let j = particles.push(
            at,
            Vector::zeros(),
            ParticleKind::Fluid,
            1_000_000 + particles.len() as u64,
        );
        particles.pnd[j] = pnd;
        j
    }

    #[test]
    fn a_flat_surface_reads_the_top_of_its_top_row_anywhere_along_the_tank() {
        let particles = tank(20, &[]);
        for x in [0.0, 0.0025, 0.005, 0.013, 0.3, 0.597, LENGTH] {
            let read = gauge(&particles, x);
            assert!((read - 0.2).abs() < 0.002 * D0, "x = {x}: {read}");
        }
    }

    #[test]
    fn a_thin_layer_and_a_dry_bed_read_their_own_height() {
        for rows in [0, 1, 2] {
            let read = gauge(&tank(rows, &[]), 0.3);
            let want = rows as f64 * D0;
            assert!((read - want).abs() < 0.002 * D0, "{rows} rows: {read}");
        }
    }

    #[test]
    fn one_particle_more_on_the_top_moves_the_gauge_by_a_fraction_of_d0() {
        let flat = gauge(&tank(20, &[]), 0.3);
        let one_more = gauge(&tank(20, &[(29, 1)]), 0.3);
        let rise = one_more - flat;
        assert!(rise > 0.1 * D0 && rise < 0.7 * D0, "rise {rise}");
    }

    #[test]
    fn a_top_particle_passing_beside_the_gauge_moves_it_without_the_top_gauges_jump() {
        // one particle on the surface slides from 0.5 d0 to 2 d0 beside the gauge: the
        // top-particle gauge (within d0) drops by a d0 as it leaves, this one by steps of
        // a fraction of its 0.05 d0 moves
        let mut particles = tank(20, &[]);
        let x = 0.3;
        let top = add(&mut particles, Vector::new(x + 0.5 * D0, 0.205), 1.0);
        let top_gauge = |particles: &Particles| {
            crate::output::probes::column_top(particles, x, D0, 0.0) + 0.5 * D0
        };
        let (first_top, mut last) = (top_gauge(&particles), gauge(&particles, x));
        for _ in 0..30 {
            particles.position[top].x += 0.05 * D0;
            let read = gauge(&particles, x);
            assert!((read - last).abs() < 0.02 * D0, "{last} -> {read}");
            last = read;
        }
        let top_drop = first_top - top_gauge(&particles);
        assert!(
            (top_drop - D0).abs() < 1e-9,
            "the top-particle gauge fell by {top_drop}"
        );
    }

    #[test]
    fn the_column_next_to_a_wall_read_from_the_wall_face_counts_wherever_it_stands() {
        let mut particles = tank(20, &[]);
        for j in 0..particles.len() {
            let r = particles.position[j];
            if particles.kind[j] == ParticleKind::Fluid && r.x > LENGTH - D0 {
                particles.position[j].x -= 0.2 * D0;
            }
        }
        // within d0 of the face the window is flat: the same reading, to the last bits
        let read = gauge(&particles, LENGTH);
        let unshifted = gauge(&tank(20, &[]), LENGTH);
        assert!(
            (read - unshifted).abs() < 1e-12,
            "{read} against {unshifted}"
        );
    }

    #[test]
    fn particles_thrown_above_the_surface_are_not_read_even_on_a_wall_face() {
        // a lone particle (n = 0.1 n0 by its own support, here any PND below 0.4) and a pair
        // side by side (n = 0.19 n0 each), 5 d0 above the surface, mid-tank and on the face
        for x in [0.3, 0.0] {
            let mut particles = tank(20, &[]);
            add(&mut particles, Vector::new(x + 0.5 * D0, 0.25), 0.19);
            add(&mut particles, Vector::new(x + 1.5 * D0, 0.25), 0.19);
            add(&mut particles, Vector::new(x + 0.5 * D0, 0.27), 0.1);
            let read = gauge(&particles, x);
            assert!((read - 0.2).abs() < 0.002 * D0, "x = {x}: {read}");
        }
    }

    #[test]
    fn a_sloping_surface_reads_its_mean_line_at_a_step() {
        // one row more every 10 columns: a staircase of slope 0.1 whose mean line, through
        // the steps' middles, is 0.1 + 0.1 (x - 0.05); at x = 0.3 the staircase steps from
        // 0.12 to 0.13 (the top-particle gauge reads 0.13)
        let extra: Vec<(i64, i64)> = (0..60).map(|i| (i, i / 10)).collect();
        let particles = tank(10, &extra);
        let read = gauge(&particles, 0.3);
        assert!((read - 0.125).abs() < 0.1 * D0, "{read}");
    }
}
