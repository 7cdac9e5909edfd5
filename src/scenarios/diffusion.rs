//! The §4.5 diffusion problem: `d phi/dt = k lap phi` on the square `[0, L]^2`, `phi = x` on
//! `y = 0` (the corner `(L, 0)` holding `L`), `phi = 0` on the other sides and inside at t = 0.
//!
//! Configuration (method.md, which reproduces the paper's Table 2 with it): particles at the
//! lattice nodes `(i D, j D)`, `i, j = 0..N`, `N = L/D`; the nodes on the sides are one layer
//! of Dirichlet particles, no outer layers, so particles next to the boundary have a truncated
//! support and C_i is built from that truncated neighbourhood. If C_i cannot be inverted under
//! the corrective criteria the lattice value C0 is used instead, and counted.
//!
//! Two solutions are computed, both against the exact series ([`super::diffusion_exact`]) by
//! the RMSE over the interior unknowns:
//! - the steady state in one solve, `-L phi = 0` with the Dirichlet values, for every
//!   Laplacian scheme (a uniform scale of `L` does not change it, so this checks the shape of
//!   the operator near the boundary);
//! - the time march of the case's scheme, as the paper ran it (its text does not say how: the
//!   implicit, backward Euler, step is this code's choice):
//!   `(I/(k dt) - L) phi^{n+1} = phi^n/(k dt)` through the same assembly and KSP, with
//!   `dt = time.dt_max`, each solve starting from `phi^n`, until `max_i |phi^{n+1}_i -
//!   phi^n_i| / dt < time.steady_tolerance` (steady mode) or `t >= time.end`. Implicit steps are
//!   unconditionally stable, so dt only sets how many steps the march takes.
//!
//! Distribution: the same decomposition as the flow cases ([`MpiDomain`]): rank 0 builds
//! the lattice and sends each rank its box (balanced by particle count; `--decomposition`);
//! each rank receives halo copies within `re` of it (the lattice is static: one halo build
//! serves the whole run). Owned unknowns get contiguous global rows after the rank's offset
//! (exclusive scan), halo unknowns their owner's row; the Dirichlet values travel as the
//! halo copies' `pressure`. The solution is written by rank 0 to `solution.csv` (every node,
//! by global id: x, y, phi, the exact steady phi), and the case's probes, sampled every
//! `output.probe_interval` of the march as in a flow run, to `probes.csv` (time, then phi at
//! each probe).

use super::diffusion_exact::square_phi;
use crate::case::{Case, UnitSquareGeometry};
use crate::domain::{AxisRule, Domain, DomainReport, MpiDomain, Start};
use crate::kernel::Wendland;
use crate::neighbours::{NeighbourList, NeighbourSearch};
use crate::operators::corrective::{CorrectionCriteria, Corrector};
use crate::operators::laplacian::Laplacian;
use crate::operators::pnd::LatticeConstants;
use crate::operators::LaplacianScheme;
use crate::output::dump::write_particles_csv;
use crate::output::probes::sample;
use crate::output::progress::{Progress, StepFigures};
use crate::particles::{Matrix, ParticleKind, Particles, Vector};
use crate::petsc::{self, DistVector, Index, KrylovDefaults, Solver};
use crate::ppe::{assemble_system, ParticleRoles, PoissonSystem, RowScratch};
use crate::scenarios::flow::FINAL_STATE;
use crate::scenarios::flow_probes::{write_probe_csv, ProbeSeries};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;
use mpi::traits::Communicator;
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// The whole lattice, as rank 0 builds it: every node an owned particle (unknowns are
/// [`ParticleKind::Fluid`], the sides [`ParticleKind::Dirichlet`] with their value in
/// `pressure`), global id `j (N + 1) + i`.
pub struct DiffusionLattice {
    pub particles: Particles,
    pub unknowns: usize,
    pub spacing: f64,
}

/// The halo the lattice needs: re, no skin (the lattice is static).
pub fn halo_width(case: &Case, spacing: f64) -> f64 {
    case.particles.re_over_d0 * spacing
}

/// The nodes, the unknowns and the spacing of `geometry`'s lattice (without building it).
fn lattice_sizes(geometry: &UnitSquareGeometry) -> (usize, usize, f64) {
    let n = geometry.divisions as usize;
    ((n + 1) * (n + 1), (n - 1) * (n - 1), geometry.spacing())
}

/// Builds the lattice of `geometry`.
pub fn build_lattice(geometry: &UnitSquareGeometry) -> DiffusionLattice {
    let n = geometry.divisions as usize;
    let (nodes, unknowns, spacing) = lattice_sizes(geometry);
    let mut particles = Particles::with_capacity(nodes);
    for j in 0..=n {
        for i in 0..=n {
            let p = Vector::new(i as f64 * spacing, j as f64 * spacing);
            let interior = i >= 1 && i < n && j >= 1 && j < n;
            let kind = if interior {
                ParticleKind::Fluid
            } else {
                ParticleKind::Dirichlet
            };
            let k = particles.push(p, Vector::zeros(), kind, (j * (n + 1) + i) as u64);
            particles.pressure[k] = if !interior && j == 0 { p.x } else { 0.0 };
        }
    }
    DiffusionLattice {
        particles,
        unknowns,
        spacing,
    }
}
/// The RMSE of one scheme's steady state.
#[derive(Clone, Debug, Serialize)]
pub struct SchemeRmse {
    pub scheme: LaplacianScheme,
    pub rmse: f64,
    /// Table 2's figure for this scheme and L/D, where the paper gives one.
    pub paper_rmse: Option<f64>,
    /// (ours - paper) / paper.
    pub relative_difference: Option<f64>,
    pub ksp_iterations: i32,
}

/// What a diffusion run found.
#[derive(Clone, Debug, Serialize)]
pub struct DiffusionResult {
    pub divisions: u32,
    pub particles: usize,
    pub unknowns: usize,
    pub scheme: LaplacianScheme,
    /// RMSE of the case's scheme at the end of the time march.
    pub march_rmse: f64,
    pub march_paper_rmse: Option<f64>,
    pub march_steps: usize,
    pub march_time: f64,
    pub march_reached_steady: bool,
    /// `max |phi^{n+1} - phi^n| / dt` of the last step.
    pub march_final_rate: f64,
    /// The steady state by one solve, every scheme.
    pub steady: Vec<SchemeRmse>,
    /// How often C_i fell back to the lattice value C0.
    pub corrective_fallbacks: usize,
    /// The decomposition: particles and halo copies per rank, cuts.
    pub domain: DomainReport,
}

/// Why a diffusion run stopped.
#[derive(Debug)]
pub enum DiffusionFailure {
    Petsc(petsc::Error),
    Io(String),
}

impl From<petsc::Error> for DiffusionFailure {
    fn from(error: petsc::Error) -> Self {
        DiffusionFailure::Petsc(error)
    }
}

/// Operators of this rank's owned unknowns: neighbour list, C_i, lattice constants.
struct LatticeOperators {
    neighbours: NeighbourList,
    correctives: Vec<Matrix>,
    lattice: LatticeConstants,
    kernel: Wendland,
    fallbacks: usize,
}

fn lattice_operators(particles: &Particles, spacing: f64, re_over_d0: f64) -> LatticeOperators {
    let kernel = Wendland::new(re_over_d0 * spacing);
    let constants = LatticeConstants::from_lattice(&kernel, spacing);
    let positions = &particles.position;
    let mut neighbours = NeighbourList::new();
    NeighbourSearch::new(kernel.re)
        .build(positions, particles.n_owned, &mut neighbours)
        .expect("lattice positions are finite");
    let corrector = Corrector::new(kernel, &constants, CorrectionCriteria::default());
    let reference = corrector.reference.chl_corrective;
    let mut fallbacks = 0;
    // C_i of the unknowns only (the Dirichlet sides have no row).
    let correctives = particles
        .owned()
        .map(|i| {
            if particles.kind[i] != ParticleKind::Fluid {
                return reference;
            }
            corrector
                .chl(i, neighbours.of(i), positions, |_| true)
                .unwrap_or_else(|_| {
                    fallbacks += 1;
                    reference
                })
        })
        .collect();
    LatticeOperators {
        neighbours,
        correctives,
        lattice: constants,
        kernel,
        fallbacks,
    }
}

/// What every particle of this rank (owned and halo) is in the linear systems.
struct Roles {
    global_row: Vec<Option<Index>>,
    in_laplacian: Vec<bool>,
    dirichlet_value: Vec<f64>,
}

/// Owned unknowns numbered in particle order after this rank's offset, halo unknowns with
/// their owner's rows; every node takes part in the Laplacian, the sides with their value.
fn roles(particles: &Particles, domain: &mut MpiDomain) -> Roles {
    let is_unknown = |i: usize| particles.kind[i] == ParticleKind::Fluid;
    let owned_unknowns = particles.owned().filter(|&i| is_unknown(i)).count();
    let first_row = domain.row_offset(owned_unknowns) as Index;
    let mut global_row = vec![None; particles.len()];
    let owned_unknown = particles.owned().filter(|&i| is_unknown(i));
    for (row, i) in (first_row..).zip(owned_unknown) {
        global_row[i] = Some(row);
    }
    domain.refresh_halo_rows(particles, &mut global_row);
    Roles {
        global_row,
        in_laplacian: vec![true; particles.len()],
        dirichlet_value: particles.pressure.clone(),
    }
}

fn rmse(domain: &MpiDomain, values: &[f64], exact: &[f64], count: usize) -> f64 {
    let local: f64 = values
        .iter()
        .zip(exact)
        .map(|(v, e)| (v - e) * (v - e))
        .sum();
    (domain.sum(local) / count as f64).sqrt()
}

/// Rank 0 writes `solution.csv` (every node: global id, x, y, phi, exact steady phi) and,
/// under [`FINAL_STATE`], `final-state.csv` (phi in the pressure column).
fn write_solution(
    out_dir: &Path,
    side: f64,
    all: Option<Particles>,
) -> Result<(), DiffusionFailure> {
    let Some(all) = all else {
        return Ok(());
    };
    let io =
        |what: &str, e: std::io::Error| DiffusionFailure::Io(format!("cannot write {what}: {e}"));
    let path = out_dir.join("solution.csv");
    let mut file =
        std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| io("solution.csv", e))?);
    let mut write = || -> std::io::Result<()> {
        writeln!(file, "global_id,x,y,phi,exact")?;
        for i in all.owned() {
            let r = all.position[i];
            writeln!(
                file,
                "{},{:e},{:e},{:e},{:e}",
                all.global_id[i],
                r.x,
                r.y,
                all.pressure[i],
                square_phi(side, r.x, r.y)
            )?;
        }
        file.flush()
    };
    write().map_err(|e| io("solution.csv", e))?;
    if std::env::var_os(FINAL_STATE).is_some() {
        write_particles_csv(&out_dir.join("final-state.csv"), &all)
            .map_err(|e| io("final-state.csv", e))?;
    }
    Ok(())
}

/// Records the case's probes at time `t` of the march (collective): `march` (the owned
/// unknowns' particles and their phi) into the particles' `pressure` (the Dirichlet sides
/// hold their values there already), refreshed in the halo, then each probe sampled as in a
/// flow run ([`sample`]: the nearest particle, or a fit over the particles within re).
fn record_probes(
    case: &Case,
    series: &mut ProbeSeries,
    t: f64,
    march: (&[usize], &[f64]),
    particles: &mut Particles,
    operators: &LatticeOperators,
    domain: &mut MpiDomain,
) {
    let (row_particles, phi) = march;
    for (&i, &value) in row_particles.iter().zip(phi) {
        particles.pressure[i] = value;
    }
    let mut values = std::mem::take(&mut particles.pressure);
    domain.refresh_halo_f64(particles, &mut values);
    particles.pressure = values;
    let (kernel, n0) = (&operators.kernel, operators.lattice.n0);
    series.record(case, t, |probe| {
        sample(probe, particles, &[], kernel, n0, domain).map_or(f64::NAN, |(_, v)| v)
    });
}

/// Runs the diffusion case: the steady solve of every scheme, then the time march of the
/// case's scheme, and writes the solution into `out_dir`. KSP iterations of every solve are
/// appended to `iterations`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    comm: &SimpleCommunicator,
    case: &Case,
    geometry: &UnitSquareGeometry,
    prefix: &str,
    out_dir: &Path,
    phases: &mut PhaseTimes,
    progress: &mut Progress,
    iterations: &mut Vec<i32>,
    decomposition: AxisRule,
) -> Result<(DiffusionResult, Solver), DiffusionFailure> {
    // Rank 0 alone builds the lattice and sends each rank its share.
    let (total_particles, unknowns, spacing) = lattice_sizes(geometry);
    let mut particles = phases.time("setup", || match comm.rank() {
        0 => build_lattice(geometry).particles,
        _ => Particles::new(),
    });
    let mut domain = MpiDomain::new(comm, decomposition);
    let width = halo_width(case, spacing);
    phases.time("halo_and_migration", || {
        domain.distribute_from_first(&mut particles, Start::Balanced, width);
        domain.migrate_and_build_halo(&mut particles, width);
    });
    let operators = phases.time("neighbours", || {
        lattice_operators(&particles, spacing, case.particles.re_over_d0)
    });
    let roles = phases.time("halo_and_migration", || roles(&particles, &mut domain));
    let particle_roles = ParticleRoles {
        global_row: &roles.global_row,
        in_laplacian: &roles.in_laplacian,
        dirichlet_value: &roles.dirichlet_value,
        stand_in_column: None,
    };
    let rows: Vec<usize> = particles
        .owned()
        .filter(|&i| roles.global_row[i].is_some())
        .collect();
    let exact: Vec<f64> = rows
        .iter()
        .map(|&i| {
            let r = particles.position[i];
            square_phi(geometry.side, r.x, r.y)
        })
        .collect();
    let zeros = vec![0.0; rows.len()];
    let mut scratch = RowScratch::default();
    let mut assemble = |laplacian: &Laplacian, shift: f64| -> petsc::Result<PoissonSystem> {
        assemble_system(
            comm,
            &particles.position,
            &operators.neighbours,
            laplacian,
            &operators.correctives,
            &particle_roles,
            shift,
            &zeros,
            &mut scratch,
        )
    };

    let mut steady = Vec::new();
    for scheme in LaplacianScheme::ALL {
        let laplacian = Laplacian::new(scheme, operators.kernel, &operators.lattice);
        let system = phases.time("assembly", || assemble(&laplacian, 0.0))?;
        let mut solver = Solver::new(
            comm,
            prefix,
            &KrylovDefaults::for_poisson(scheme.is_symmetric()),
        )?;
        let mut solution = DistVector::new(comm, rows.len())?;
        let report = phases.time("solve", || {
            solver.set_operator(&system.matrix)?;
            solver.solve(&system.rhs, &mut solution)
        })?;
        iterations.push(report.iterations);
        let rmse = rmse(&domain, &solution.to_local_vec()?, &exact, unknowns);
        let paper_rmse = crate::paper::diffusion_rmse(geometry.divisions, scheme);
        steady.push(SchemeRmse {
            scheme,
            rmse,
            paper_rmse,
            relative_difference: paper_rmse.map(|paper| (rmse - paper) / paper),
            ksp_iterations: report.iterations,
        });
    }

    // The time march of the case's scheme.
    let scheme = case.scheme.laplacian;
    let time = case
        .time
        .as_ref()
        .expect("validated: unit-square cases have [time]");
    let dt = time.dt_max;
    let shift = 1.0 / (geometry.diffusivity * dt);
    let laplacian = Laplacian::new(scheme, operators.kernel, &operators.lattice);
    let system = phases.time("assembly", || assemble(&laplacian, shift))?;
    let boundary_rhs = system.rhs.to_local_vec()?;
    let mut solver = Solver::new(comm, prefix, &super::pressure_solver_defaults(case))?;
    solver.set_operator(&system.matrix)?;
    solver.set_initial_guess_nonzero(true)?;
    let mut phi = vec![0.0; rows.len()];
    let mut rhs = DistVector::new(comm, rows.len())?;
    let mut solution = DistVector::new(comm, rows.len())?;
    let (mut step, mut t, mut rate) = (0usize, 0.0f64, f64::INFINITY);
    let steady_mode = time.mode == crate::case::TimeMode::Steady;
    let mut rhs_values = vec![0.0; rows.len()];
    let end_time = time.end;
    let mut probes = ProbeSeries::new(case);
    let mut next_probe_time = 0.0;
    while t < end_time * (1.0 - 1e-12) && !(steady_mode && rate < time.steady_tolerance) {
        for k in 0..rows.len() {
            rhs_values[k] = boundary_rhs[k] + shift * phi[k];
        }
        rhs.set_local(&rhs_values)?;
        solution.set_local(&phi)?;
        let report = phases.time("solve", || solver.solve(&rhs, &mut solution))?;
        iterations.push(report.iterations);
        let next = solution.to_local_vec()?;
        let change = next
            .iter()
            .zip(&phi)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        rate = domain.max(change) / dt;
        phi = next;
        step += 1;
        t += dt;
        if !case.probes.is_empty() && t >= next_probe_time - 1e-15 {
            next_probe_time = t + case.output.probe_interval;
            phases.time("output", || {
                let march = (&system.row_particles[..], &phi[..]);
                record_probes(
                    case,
                    &mut probes,
                    t,
                    march,
                    &mut particles,
                    &operators,
                    &mut domain,
                )
            });
        }
        progress.step(
            &StepFigures {
                step,
                time: t,
                end_time,
                dt,
                ksp_iterations: report.iterations,
                particles: total_particles,
            },
            false,
        );
    }
    let march_rmse = rmse(&domain, &phi, &exact, unknowns);
    for (&i, &value) in system.row_particles.iter().zip(&phi) {
        particles.pressure[i] = value;
    }
    write_solution(out_dir, geometry.side, domain.gather_owned(&particles))?;
    if !case.probes.is_empty() && comm.rank() == 0 {
        write_probe_csv(&out_dir.join("probes.csv"), case, &probes).map_err(|e| {
            DiffusionFailure::Io(format!("{}: {e}", out_dir.join("probes.csv").display()))
        })?;
    }
    let result = DiffusionResult {
        divisions: geometry.divisions,
        particles: total_particles,
        unknowns,
        scheme,
        march_rmse,
        march_paper_rmse: crate::paper::diffusion_rmse(geometry.divisions, scheme),
        march_steps: step,
        march_time: t,
        march_reached_steady: rate < time.steady_tolerance,
        march_final_rate: rate,
        steady,
        corrective_fallbacks: domain.sum(operators.fallbacks as f64) as usize,
        domain: domain.report(&particles),
    };
    Ok((result, solver))
}
