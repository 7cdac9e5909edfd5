//! The kernel wave gauge: a `surface-height` probe with `sampling = "kernel-average"`.
//!
//! The top-particle gauge ([`super::probes::surface_height`]) reads the top of the highest
//! fluid particle near the gauge's x, so it jumps by up to a d0 when another particle
//! becomes its column's top. This one reads a continuous surface instead, the way SPH
//! codes' gauges do (the kernel-summed fluid fraction along a vertical line, and the height
//! where it falls to half):
//!
//! ```text
//! m(y)   = sum_j w(|r_j - (x, y)|)                        over the matter particles j
//! m_full = m of the tank's lattice filling every row, its mean over one d0 along the line
//! eta    = the highest y with m(y) = m_full / 2           (linear between samples)
//! ```
//!
//! with the scheme's Wendland kernel `w` (support re, so the surface is smoothed over about
//! re). The matter is the fluid and the floor: the wall and dummy particles below the floor
//! (y < 0) between the side walls (0 <= x <= length). The side walls are left out, so the
//! line may lie on a wall's face (x = 0 or x = length).
//!
//! Why half: for a flat surface at eta over matter that fills the half-space below it, or
//! the quarter-space beside a vertical wall, the kernel's symmetry about the line y = eta
//! gives `m(eta) = m_full / 2` exactly, whatever the line's distance from the wall. On the
//! tank's lattice the same reflection maps the rows below the top of the top row onto the
//! rows that would lie above it, so the crossing is the top of the top row (its centre +
//! d0/2, where the top-particle gauge reads) up to the lattice's ripple along y: within
//! 0.01 d0 (the unit tests). Counting the floor as matter keeps that true down to a dry bed,
//! which reads 0 (a gauge over water thinner than re reads its top, not the floor's
//! truncation of the kernel). The mean over d0 takes the lattice's ripple (1-2 % of m)
//! out of `m_full`. Why the lattice's and not the run's own m below the surface: that one
//! carries the flow's compression, which peaks where the bottom row is pressed onto the
//! floor (m up to 10 % above the lattice's in the sloshing tank), and a reference taken
//! from it would move the gauge with the pressure. The water's own compression (about 1 %
//! of m) moves this gauge by a few hundredths of a d0.
//!
//! Choices of ours (the paper has no gauge): samples every d0/20 along y, from re below the
//! lowest matter particle within re of the line to re above the highest; a lone particle or
//! a pair thrown above the surface reads as nothing (its m is a fraction of m_full / 2), a
//! blob of water above the gauge's surface as water. Distributed runs: each rank sums its
//! owned particles into the same samples and the samples are summed over the ranks (so each
//! particle counts once), and every rank finds the same crossing.

use crate::domain::Domain;
use crate::kernel::Wendland;
use crate::particles::{ParticleKind, Particles};

/// Samples per d0 along the gauge's line.
const SAMPLES_PER_D0: usize = 20;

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
    let near: Vec<usize> = particles
        .owned()
        .filter(|&j| is_matter(j) && (particles.position[j].x - x).abs() < re)
        .collect();
    let heights = near.iter().map(|&j| particles.position[j].y);
    let lowest = -domain.max(-heights.clone().fold(f64::INFINITY, f64::min));
    let highest = domain.max(heights.fold(f64::NEG_INFINITY, f64::max));
    if !highest.is_finite() {
        return f64::NAN;
    }
    let step = d0 / SAMPLES_PER_D0 as f64;
    let bottom = lowest - re;
    let samples = ((highest + re - bottom) / step).ceil() as usize + 1;
    let mut matter = vec![0.0; samples];
    for &j in &near {
        let r = particles.position[j];
        let dx = r.x - x;
        let reach = (re * re - dx * dx).sqrt();
        let first = ((r.y - reach - bottom) / step).ceil().max(0.0) as usize;
        let last = (((r.y + reach - bottom) / step).floor() as usize).min(samples - 1);
        for (k, m) in matter.iter_mut().enumerate().take(last + 1).skip(first) {
            let y = bottom + k as f64 * step;
            *m += kernel.w(dx.hypot(r.y - y));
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
    let re = kernel.re;
    let reach = (re / d0).ceil() as i64 + 1;
    let columns = (length / d0).round() as i64;
    let nearest = (x / d0).floor() as i64;
    let mut total = 0.0;
    for k in 0..SAMPLES_PER_D0 {
        let y = (k as f64 + 0.5) * d0 / SAMPLES_PER_D0 as f64;
        for i in (nearest - reach..=nearest + reach).filter(|i| (0..columns).contains(i)) {
            let dx = (i as f64 + 0.5) * d0 - x;
            for j in -reach..=reach {
                total += kernel.w(dx.hypot((j as f64 + 0.5) * d0 - y));
            }
        }
    }
    total / SAMPLES_PER_D0 as f64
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
