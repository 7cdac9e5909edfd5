//! `chlmps check`: parse and validate a case, build its initial state, print a summary.
//! Needs neither MPI nor PETSc.

use super::Failure;
use crate::case::{Case, Geometry, Probe, ProbeQuantity, ProbeSampling};
use crate::domain::SingleRank;
use crate::domain::{AxisRule, Bisection};
use crate::fluid::FluidModel;
use crate::geometry::InitialParticles;
use crate::kernel::Wendland;
use crate::output::probes::gauge_height;
use crate::particles::{ParticleKind, Particles, Vector};
use crate::scenarios::diffusion;
use std::collections::BTreeMap;
use std::path::Path;

/// Counts of particles by kind, in a fixed order.
fn count_kinds(kinds: &[ParticleKind]) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    for kind in kinds {
        *counts
            .entry(format!("{kind:?}").to_lowercase())
            .or_insert(0) += 1;
    }
    counts
}

/// The solver the case's pressure matrix gets before any option overrides it.
fn default_solver(case: &Case) -> String {
    let defaults = crate::scenarios::pressure_solver_defaults(case);
    format!(
        "{} + {}/{} (rtol {:e}), prefix ppe_",
        defaults.ksp_type,
        defaults.pc_type,
        defaults.hypre_type.unwrap_or("-"),
        defaults.rtol
    )
}

/// `x` to 4 significant digits, as `chlmps check` prints positions.
fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// What `probe` samples in the particles at t = 0, by its sampling: the particle that a
/// `nearest*` probe reads (the nearest fluid, wall, or non-dummy particle), or for a fit the
/// fluid and wall particles within `re`; for a wave gauge, the surface it reads.
fn sampled_at_start(probe: &Probe, case: &Case, initial: &InitialParticles, re: f64) -> String {
    let point = Vector::new(probe.position[0], probe.position[1]);
    if probe.quantity == ProbeQuantity::SurfaceHeight {
        let length = case.geometry.as_tank().map_or(f64::NAN, |tank| tank.length);
        // every fluid particle: the initial PND is not computed, and nothing is thrown off
        let height = gauge_height(
            probe,
            &initial.particles,
            (length, &Wendland::new(re)),
            (initial.d0, f64::NEG_INFINITY),
            &SingleRank,
        );
        let kernel_gauge = probe.sampling == ProbeSampling::KernelAverage;
        let x = short(point.x);
        return match (height.is_finite(), kernel_gauge) {
            (true, true) => format!(
                "reads the kernel-smoothed surface at x = {x} at y = {} m at t = 0",
                short(height)
            ),
            (true, false) => format!(
                "reads the surface within d0 of x = {x} at y = {} m at t = 0",
                short(height)
            ),
            (false, true) => format!("no fluid or floor within 3 d0 of x = {x} at t = 0"),
            (false, false) => format!("no fluid within d0 of x = {x} at t = 0"),
        };
    }
    let (what, accept): (&str, fn(ParticleKind) -> bool) = match probe.sampling {
        ProbeSampling::NearestFluid => ("fluid particle", |k| k == ParticleKind::Fluid),
        ProbeSampling::NearestWall => ("wall particle", |k| k == ParticleKind::Wall),
        ProbeSampling::Nearest => ("particle", |k| k != ParticleKind::Dummy),
        ProbeSampling::KernelAverage | ProbeSampling::LinearFit => {
            let positions = &initial.particles.position;
            let within = initial
                .particles
                .owned()
                .filter(|&j| {
                    matches!(
                        initial.particles.kind[j],
                        ParticleKind::Fluid | ParticleKind::Wall
                    ) && (positions[j] - point).norm() <= re
                })
                .count();
            return format!("{within} fluid and wall particles within re at t = 0");
        }
    };
    match initial.nearest(point, accept) {
        Some(index) => {
            let at = initial.particles.position[index];
            format!(
                "samples {what} {index} at ({}, {}){}",
                short(at.x),
                short(at.y),
                crate::geometry::summary::farther_than_re(at, point, initial.d0, re)
            )
        }
        None => format!("no {what} at t = 0"),
    }
}

/// The check lines with each probe's line ending in the particle the probe samples (the
/// geometry's lines name the nearest fluid particle whatever the sampling). The probe lines
/// are the last ones, one per probe, `probe NAME: ...; <at the start>`.
fn with_sampled_particles(
    mut lines: Vec<String>,
    case: &Case,
    initial: &InitialParticles,
) -> Vec<String> {
    let re = case.particles.re_over_d0 * initial.d0;
    let first = lines.len().saturating_sub(case.probes.len());
    for (line, probe) in lines[first..].iter_mut().zip(&case.probes) {
        if probe.sampling == ProbeSampling::NearestFluid
            && probe.quantity != ProbeQuantity::SurfaceHeight
        {
            continue; // the geometry's line already names it
        }
        let ours = line.starts_with(&format!("probe {}: ", probe.name));
        if let (true, Some((head, _))) = (ours, line.rsplit_once("; ")) {
            *line = format!("{head}; {}", sampled_at_start(probe, case, initial, re));
        }
    }
    lines
}

/// The lines of `--ranks`: how `particles` (t = 0) split over `ranks` ranks with `rule`, the
/// halo copies counted within `width`.
fn decomposition_lines(
    particles: &Particles,
    ranks: usize,
    rule: AxisRule,
    width: f64,
) -> Vec<String> {
    let (points, velocities) = (&particles.position, &particles.velocity);
    let weights = vec![1; points.len()];
    let tree = Bisection::balanced_in_flow(points, velocities, &weights, ranks, rule, width);
    let (owned, halo) = tree.census(points, width);
    let cuts: Vec<String> = tree
        .report()
        .iter()
        .map(|cut| format!("{} {}", cut.axis, short(cut.at)))
        .collect();
    let range = |v: &[usize]| {
        let (lo, hi) = (v.iter().min().unwrap_or(&0), v.iter().max().unwrap_or(&0));
        format!("{lo}-{hi}")
    };
    let worst = owned
        .iter()
        .zip(&halo)
        .filter(|(&o, _)| o > 0)
        .map(|(&o, &h)| h as f64 / o as f64)
        .fold(0.0, f64::max);
    let empty = owned.iter().filter(|&&o| o == 0).count();
    let mut lines = vec![
        format!(
            "decomposition on {ranks} ranks at t = 0 ({}): cuts {}",
            rule.describe(),
            if cuts.is_empty() {
                "none".to_string()
            } else {
                cuts.join(", ")
            }
        ),
        format!(
            "  particles per rank {} (max / mean {:.3}); halo copies per rank {} (within {} m), \
             {} in all, at most {worst:.2} of a rank's own",
            range(&owned),
            crate::domain::quantiles::imbalance(&owned),
            range(&halo),
            short(width),
            halo.iter().sum::<usize>()
        ),
        format!("  particles per rank: {owned:?}"),
        format!("  halo copies per rank: {halo:?}"),
    ];
    if empty > 0 {
        lines.push(format!(
            "  warning: {empty} of the {ranks} ranks own no particle at t = 0 ({} particles in \
             all): they have nothing to compute until the flow or a rebalance brings some",
            points.len()
        ));
    }
    lines
}

/// Validates the case at `path`, builds its initial state and prints a summary; with
/// `ranks = Some((N, rule))` also the decomposition over N ranks.
pub fn check(path: &Path, ranks: Option<(usize, AxisRule)>) -> Result<(), Failure> {
    let case = Case::load(path).map_err(|e| Failure::Input(e.to_string()))?;
    // check builds the whole initial state once, as one rank of a run does
    super::memory_check::check(&case, path, super::memory_check::Asker::Check)?;
    crate::say!("{}: valid", path.display());
    for line in case.summary_lines() {
        crate::say!("  {line}");
    }
    match &case.geometry {
        Geometry::GridPoisson(grid) => {
            let m = grid.cells as usize - 1;
            crate::say!("  unknowns: {}", m * m);
            if ranks.is_some() {
                crate::say!(
                    "  --ranks: a grid Poisson case has no particles; PETSc splits its rows"
                );
            }
        }
        Geometry::UnitSquare(square) => {
            let lattice = diffusion::build_lattice(square);
            let counts = count_kinds(&lattice.particles.kind);
            crate::say!(
                "  initial particles: {} ({counts:?}), unknowns {}",
                lattice.particles.len(),
                lattice.unknowns
            );
            if let Some((n, rule)) = ranks {
                let width = diffusion::halo_width(&case, lattice.spacing);
                for line in decomposition_lines(&lattice.particles, n, rule, width) {
                    crate::say!("  {line}");
                }
            }
        }
        Geometry::Tank(_)
        | Geometry::Jet(_)
        | Geometry::DamBreak(_)
        | Geometry::EllipticalDrop(_) => {
            let initial = crate::geometry::build_initial(&case).map_err(Failure::Input)?;
            let lines = crate::geometry::summary::check_lines(&case, &initial);
            for line in with_sampled_particles(lines, &case, &initial) {
                crate::say!("  {line}");
            }
            if let Some((n, rule)) = ranks {
                let width = FluidModel::from_case(&case).halo_width();
                for line in decomposition_lines(&initial.particles, n, rule, width) {
                    crate::say!("  {line}");
                }
            }
        }
    }
    crate::say!("  solver: {}", default_solver(&case));
    if !case.petsc.options.trim().is_empty() {
        crate::say!("  case-file PETSc options: {}", case.petsc.options.trim());
    }
    Ok(())
}
