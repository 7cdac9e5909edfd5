//! The kernel wave gauge: a `surface-height` probe with `sampling = "kernel-average"`.
//!
//! The top-particle gauge ([`super::probes::surface_height`]) reads the top of the highest
//! fluid particle near the gauge's x, so it jumps by up to a d0 when another particle
//! becomes its column's top. This one reads a continuous surface instead, the way SPH
//! codes' gauges do (the smoothed amount of water along a vertical line, and the height
//! where it falls to half):
//!
//! ```text
//! m(y)   = sum_j g(x_j - x) w(|y_j - y|)                  over the matter particles j
//! g(s)   = 1 for |s| <= d0,  (1 + cos(pi (|s| - d0) / 2 d0)) / 2 to 0 at |s| = 3 d0
//! m_full = m of the tank's lattice filling every row, its mean over one d0 along y
//! eta    = the highest y with m(y) = m_full / 2           (linear between samples)
//! ```
//!
//! with the scheme's Wendland kernel `w` as the vertical profile (support re) and a
//! horizontal window `g` flat over the nearest columns. The matter is the fluid and the
//! floor: the wall and dummy particles below the floor (y < 0) between the side walls
//! (0 <= x <= length). The side walls are left out, so the line may lie on a wall's face
//! (x = 0 or x = length), where the window holds the three columns next to the wall.
//!
//! Why half: `w` is symmetric, so for a flat surface at eta over matter that fills the rows
//! below it, the reflection about y = eta maps those rows onto the ones that would lie
//! above, and `m(eta) = m_full / 2`. On the tank's lattice the crossing is the top of the top
//! row (its centre + d0/2, where the top-particle gauge reads) up to the lattice's ripple
//! along y: within 0.01 d0 (the unit tests). Counting the floor as matter keeps that true
//! down to a dry bed, which reads 0. The mean over d0 takes the ripple out of `m_full`.
//!
//! Why a flat window, not the 2D kernel `w(|r_j - (x, y)|)`: on a wall's face the 2D kernel
//! weighs the column next to the wall almost alone and steeply by its distance from the
//! wall, so a column standing 0.1 d0 off the wall (as the water next to a side wall does in
//! the sloshing tank) read as a surface several mm low. The flat window counts that column
//! at its full weight wherever it stands within d0 of the line.
//!
//! Why the lattice's `m_full` and not the run's own m below the surface: that one carries
//! the flow's compression, which peaks where the bottom row is pressed onto the floor (m up
//! to 10 % above the lattice's in the sloshing tank), and a reference taken from it would
//! move the gauge with the pressure. The water's own compression (about 1 % of m) moves
//! this gauge by a few hundredths of a d0.
//!
//! Choices of ours (the paper has no gauge): the window's widths; samples every d0/20 along
//! y, from re below the lowest matter particle within the window to re above the highest;
//! a lone particle or a pair thrown above the surface reads as nothing (its m is a fraction
//! of m_full / 2), a blob of water above the gauge's surface as water. Distributed runs:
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
/// length `length` (collective; module docs). NaN when no matter on the line reaches half the
/// lattice's.
pub fn kernel_surface_height(
    particles: &Particles,
    x: f64,
    length: f64,
    kernel: &Wendland,
    d0: f64,
    domain: &dyn Domain,
) -> f64 {
    let re = kernel.re;
    let is_matter = |j: usize| {
        let r = particles.position[j];
        match particles.kind[j] {
            ParticleKind::Fluid => true,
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
    if !highest.is_finite() {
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
    let half = 0.5 * lattice_matter(x, length, kernel, d0);
    crossing(&matter, bottom, step, half)
}

/// The highest y (linear between samples) where the samples `matter[k]` at
/// `y = bottom + k step` fall to `half`; NaN when none reaches it.
fn crossing(matter: &[f64], bottom: f64, step: f64, half: f64) -> f64 {
    // the last sample lies re above every particle, where m = 0 < half
    match matter.iter().rposition(|&m| m >= half) {
        Some(k) if k + 1 < matter.len() => {
            let (above, below) = (matter[k + 1], matter[k]);
            bottom + step * (k as f64 + (below - half) / (below - above))
        }
        _ => f64::NAN,
    }
}

/// `m_full` at `x` (module docs): the mean over one d0 along y of the matter a tank's lattice
/// (src/geometry/tank.rs: columns at `(i + 1/2) d0` between the side walls, rows at
/// `(j + 1/2) d0`) would put on the line at `x` if it filled every row.
fn lattice_matter(x: f64, length: f64, kernel: &Wendland, d0: f64) -> f64 {
    let columns = (length / d0).round() as i64;
    let nearest = (x / d0).floor() as i64;
    let column_weight: f64 = (nearest - 4..=nearest + 4)
        .filter(|i| (0..columns).contains(i))
        .map(|i| window((i as f64 + 0.5) * d0 - x, d0))
        .sum();
    let rows = (kernel.re / d0).ceil() as i64 + 1;
    let row_sum: f64 = (0..SAMPLES_PER_D0)
        .map(|k| {
            let y = (k as f64 + 0.5) * d0 / SAMPLES_PER_D0 as f64;
            (-rows..=rows)
                .map(|j| kernel.w(((j as f64 + 0.5) * d0 - y).abs()))
                .sum::<f64>()
        })
        .sum();
    column_weight * row_sum / SAMPLES_PER_D0 as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::SingleRank;
    use crate::particles::Vector;

    const D0: f64 = 0.01;
    const LENGTH: f64 = 0.6;

    /// The tank's lattice (src/geometry/tank.rs): `rows` of fluid over the inner length,
    /// `tops[i]` more rows in column i where given, three floor rows below and three wall
    /// columns beside, to y = 0.3.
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
                particles.push(at, Vector::zeros(), kind, particles.len() as u64);
            }
        }
        particles
    }

    fn gauge(particles: &Particles, x: f64) -> f64 {
        let kernel = Wendland::new(2.4 * D0);
        kernel_surface_height(particles, x, LENGTH, &kernel, D0, &SingleRank)
    }

    #[test]
    fn a_flat_surface_reads_the_top_of_its_top_row_anywhere_along_the_tank() {
        let particles = tank(20, &[]);
        for x in [0.0, 0.0025, 0.005, 0.013, 0.3, 0.597, LENGTH] {
            let read = gauge(&particles, x);
            assert!((read - 0.2).abs() < 0.01 * D0, "x = {x}: {read}");
        }
    }

    #[test]
    fn a_thin_layer_and_a_dry_bed_read_their_own_height() {
        for rows in [0, 1, 2] {
            let read = gauge(&tank(rows, &[]), 0.3);
            let want = rows as f64 * D0;
            assert!((read - want).abs() < 0.01 * D0, "{rows} rows: {read}");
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
    fn the_gauge_follows_a_rising_top_particle_without_a_jump() {
        let mut particles = tank(20, &[(29, 1)]);
        let top = (0..particles.len())
            .filter(|&j| particles.kind[j] == ParticleKind::Fluid)
            .max_by(|&a, &b| particles.position[a].y.total_cmp(&particles.position[b].y))
            .expect("fluid");
        let mut last = gauge(&particles, 0.3);
        for _ in 0..10 {
            particles.position[top].y += 0.05 * D0;
            let read = gauge(&particles, 0.3);
            // no step larger than the particle's (as it rises off the surface the reading
            // first follows it, then falls back towards the flat surface's)
            assert!((read - last).abs() < 0.05 * D0, "{last} -> {read}");
            last = read;
        }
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
        let read = gauge(&particles, LENGTH);
        assert!((read - 0.2).abs() < 0.02 * D0, "{read}");
    }

    #[test]
    fn a_particle_thrown_above_the_surface_is_not_read() {
        let mut particles = tank(20, &[]);
        let above = Vector::new(0.3, 0.25);
        particles.push(above, Vector::zeros(), ParticleKind::Fluid, 99_999);
        let read = gauge(&particles, 0.3);
        assert!((read - 0.2).abs() < 0.05 * D0, "{read}");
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
