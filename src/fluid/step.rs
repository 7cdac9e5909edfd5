//! One semi-implicit projection step of MPS-HS-(HL|CHL)-ECS-GC (method.md, "Step"):
//!
//! ```text
//! rates at k   n^k, (Dn/Dt)^k (ECS), nu lap u^k            neighbours at r^k
//! explicit     u* = u^k + dt (g_d(t) + nu lap u^k),  r* = r^k + dt u*     (fluid only)
//! PND, surface n*, (Dn/Dt)* with u* (or -n0 div u*: hs_divergence); free surface where
//!              n* < beta_fs n0 (and, if set,
//!              the neighbour count < ratio N0)                    neighbours at r*
//! PPE          <lap p^{k+1}>_i = s_i (HS + ECS), wall particles unknowns, surface p = 0
//! correct      u^{k+1} = u* - (dt/rho) <grad p^{k+1}>_i (GC),  r^{k+1} = r* + dt (u^{k+1} - u*)
//! ```
//! The last line is `r^{k+1} = r^k + dt u^{k+1}` written without keeping `r^k`. Then, if on,
//! the stabilisers: collisions ([`super::collision`]) and particle shifting
//! ([`super::shifting`]), in that order, with the neighbour list of r*.
//!
//! Particle roles. Fluid and wall particles take part in the Laplacian and are PPE unknowns
//! unless flagged free surface (then Dirichlet, p = 0; with `wall_surface = "dry-only"` a
//! wall particle is flagged only where no fluid or inflow particle is within re). Dummy
//! particles (the outer wall layers) count in the PND and, with `correction_support =
//! with-dummies`, in C_i, but are neither unknowns nor Laplacian neighbours, and are left out
//! of the gradient, unless `dummy_pressure = "nearest-wall"` gives them the pressure of their
//! nearest wall particle ([`super::dummies`]). Wall and dummy particles do not move. Inflow
//! particles move at their own velocity and are unknowns like fluid, or, with the jet's
//! `inflow_pressure = "zero"`, Dirichlet rows (p = 0) counted with the surface.

use super::collision::apply_collisions;
use super::correctives::fill_correctives;
use super::dummies::DummyMirrors;
use super::model::FluidModel;
use super::report::{StepFailure, StepReport};
use super::shifting::ShiftReport;
use super::sources::{hs_rate, ppe_source};
use crate::case::{DummyPressure, GradientScheme, InflowPressure, WallSurface};
use crate::domain::Domain;
use crate::neighbours::{NeighbourList, VerletNeighbours};
use crate::operators::gradient::{gc_gradient, mps_gradient, PressureReference};
use crate::operators::pnd::{particle_number_density, pnd_rate};
use crate::particles::{Matrix, ParticleKind, Particles, Vector};
use crate::petsc::{
    self, DistVector, Index, KrylovDefaults, SolveReport, Solver, DEFAULT_REUSE_EXTRA_ITERATIONS,
};
use crate::ppe::{assemble_system, ParticleRoles, RowScratch};
use crate::timing::PhaseTimes;
use mpi::topology::SimpleCommunicator;

/// Per-particle buffers of a step, reused from step to step.
#[derive(Default)]
struct StepBuffers {
    neighbours: NeighbourList,
    pnd_k: Vec<f64>,
    rate_k: Vec<f64>,
    viscous: Vec<Vector>,
    rate_star: Vec<f64>,
    surface: Vec<bool>,
    in_laplacian: Vec<bool>,
    global_row: Vec<Option<Index>>,
    dirichlet: Vec<f64>,
    correctives: Vec<Matrix>,
    rhs_base: Vec<f64>,
    initial_guess: Vec<f64>,
    rows: RowScratch,
    collisions: Vec<(usize, Vector)>,
    dummies: DummyMirrors,
}

/// The projection solver of a run: the model, the buffers and the pressure KSP.
pub struct ProjectionStep {
    pub model: FluidModel,
    search: VerletNeighbours,
    buffers: StepBuffers,
    solver: Solver,
}

/// The Verlet skin of the neighbour lists, over d0: candidates within re + 0.5 d0 serve every
/// configuration until some particle has moved 0.25 d0 (checked at every search, which searches
/// afresh past it), i.e. both searches of a step (at r^k and r*, a particle moves about
/// courant d0 = 0.2 d0 in between, eq. 28, plus dt^2 |a|) and, in a slow flow,
/// hundreds of steps. Measured (tank, d0 10 mm, 1000 steps, 1 rank): neighbours 1.08 ms/step
/// with a fresh search at both, 0.10 / 0.12 / 0.12 / 0.14 ms/step with skins 0.1 / 0.25 / 0.5
/// / 1.0 d0; 0.5 keeps the margin for fast flows (jets) at little cost.
const VERLET_SKIN_OVER_D0: f64 = 0.5;

fn moves(kind: ParticleKind) -> bool {
    matches!(kind, ParticleKind::Fluid)
}

fn in_laplacian(kind: ParticleKind) -> bool {
    matches!(
        kind,
        ParticleKind::Fluid | ParticleKind::Wall | ParticleKind::Inflow
    )
}

impl ProjectionStep {
    /// Creates the pressure solver for `model` (options prefix `prefix`) from the code
    /// defaults `defaults`: the case's, [`crate::scenarios::pressure_solver_defaults`] (CG for
    /// a symmetric pressure matrix, GMRES otherwise, BoomerAMG).
    pub fn new(
        comm: &SimpleCommunicator,
        model: FluidModel,
        prefix: &str,
        defaults: &KrylovDefaults,
    ) -> petsc::Result<ProjectionStep> {
        let mut solver = Solver::new(comm, prefix, defaults)?;
        solver.set_initial_guess_nonzero(true)?;
        // The PPE matrix changes little from step to step: BoomerAMG's hierarchy is kept
        // until it costs DEFAULT_REUSE_EXTRA_ITERATIONS more iterations than when it was
        // built (or the unknowns change); see Solver::enable_preconditioner_reuse.
        solver.enable_preconditioner_reuse(DEFAULT_REUSE_EXTRA_ITERATIONS)?;
        Ok(ProjectionStep {
            search: VerletNeighbours::new(model.kernel.re, VERLET_SKIN_OVER_D0 * model.d0),
            model,
            buffers: StepBuffers::default(),
            solver,
        })
    }

    /// The free-surface flags of the last step (owned particles, then halo).
    pub fn surface_flags(&self) -> &[bool] {
        &self.buffers.surface
    }

    /// The pressure solver (for its type names in the summary).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Makes the next step build a fresh preconditioner, as a run restarted here would: called
    /// after every checkpoint, so that a run and its restart from that checkpoint take the same
    /// steps bit for bit (the kept BoomerAMG hierarchy is not in the checkpoint; the neighbour
    /// lists are exact whatever their history, see [`VerletNeighbours`]).
    pub fn start_afresh_as_after_a_restart(&mut self) {
        self.solver.rebuild_preconditioner();
    }

    /// Advances `particles` from `time` to `time + dt`.
    pub fn step(
        &mut self,
        comm: &SimpleCommunicator,
        particles: &mut Particles,
        domain: &mut dyn Domain,
        time: f64,
        dt: f64,
        phases: &mut PhaseTimes,
    ) -> Result<StepReport, StepFailure> {
        // The halo is built once per step, at r^k, with a skin of one d0 beyond re. The
        // neighbours are searched again at r* only (the collisions and the shifts reuse that
        // list), so the copies hold every pair within re at r* as long as no two particles
        // close in by more than d0 in the explicit update: each moves at most d0 / 2. Eq. 28
        // bounds the move by kappa d0 + dt^2 |g + viscous| (kappa = 0.2 as shipped), not by
        // d0 / 2 outright, so the largest move is measured and a step past the bound stops
        // the run (every rank alike, with 1 rank too, so that 1 and N ranks agree).
        let (halo_skin, halo_width) = (self.model.halo_skin(), self.model.halo_width());
        phases.time("halo_and_migration", || {
            domain.migrate_and_build_halo(particles, halo_width)
        });
        self.find_neighbours(particles, phases)?;
        let largest_move = phases.time("explicit", || {
            self.rates_at_start(particles);
            self.explicit_update(particles, time, dt)
        });
        let largest_move = domain.max(largest_move);
        if largest_move.is_infinite() {
            return Err(StepFailure::NonFinite(
                "the explicit update gave a particle a non-finite velocity or position".into(),
            ));
        }
        if largest_move > 0.5 * halo_skin {
            return Err(StepFailure::OutranHalo(format!(
                "a particle moved {:.3} d0 in the explicit update, past the halo's bound of \
                 0.5 d0 (re + d0 copies): the time step {dt:.3e} s is too large for the \
                 accelerations (lower time.dt_max or time.courant)",
                largest_move / self.model.d0
            )));
        }
        phases.time("halo_and_migration", || {
            domain.refresh_halo_motion(particles)
        });
        self.find_neighbours(particles, phases)?;
        let (surface_particles, divergence_fallbacks) =
            phases.time("pnd_and_surface", || self.pnd_and_surface(particles));
        let (ksp, unknowns, corrective_fallbacks) =
            self.solve_pressure(comm, particles, domain, time, dt, phases)?;
        let gradient_fallbacks = phases.time("gradient_and_update", || self.correct(particles, dt));
        if let Some(collision) = self.model.collision {
            // the collisions read the neighbours' corrected motion: halo copies too
            phases.time("halo_and_migration", || {
                domain.refresh_halo_motion(particles)
            });
            phases.time("gradient_and_update", || {
                apply_collisions(
                    particles,
                    &self.buffers.neighbours,
                    &collision,
                    dt,
                    &mut self.buffers.collisions,
                )
            });
        }
        let mut shift_report = ShiftReport::default();
        if let Some(shifting) = self.model.shifting {
            // the shifts read the neighbours' positions after the correction (and the
            // collisions), as one rank does: halo copies too, or 1 and N ranks part ways
            phases.time("halo_and_migration", || {
                domain.refresh_halo_motion(particles)
            });
            shift_report = phases.time("gradient_and_update", || {
                shifting.apply(
                    particles,
                    &self.buffers.neighbours,
                    &self.buffers.surface,
                    &self.model.kernel,
                    self.model.lattice.n0,
                    dt,
                    &mut self.buffers.collisions,
                )
            });
        }
        Ok(StepReport {
            ksp,
            unknowns,
            surface_particles: domain.sum(surface_particles as f64) as usize,
            corrective_fallbacks: domain.sum(corrective_fallbacks as f64) as usize,
            gradient_fallbacks: domain.sum(gradient_fallbacks as f64) as usize,
            divergence_fallbacks: domain.sum(divergence_fallbacks as f64) as usize,
            shifts_limited: domain.sum(shift_report.limited as f64) as usize,
            max_shift: domain.max(shift_report.max_shift),
        })
    }

    fn find_neighbours(
        &mut self,
        particles: &Particles,
        phases: &mut PhaseTimes,
    ) -> Result<(), StepFailure> {
        phases.time("neighbours", || {
            self.search
                .build(
                    &particles.position,
                    &particles.global_id,
                    particles.n_owned,
                    &mut self.buffers.neighbours,
                )
                .map(|_| ())
                .map_err(|e| StepFailure::NonFinite(format!("{e:?}")))
        })
    }

    /// n^k and (Dn/Dt)^k (for ECS) and `nu lap u^k` of the owned particles. The paper does not
    /// say how viscosity is discretised: here the standard MPS Laplacian `2 D w / (lambda n0)`
    /// (Koshizuka & Oka 1996; never lattice-normalised, C_i unused) over the fluid, wall and
    /// inflow neighbours (not dummies): walls at rest give no slip.
    fn rates_at_start(&mut self, particles: &Particles) {
        let model = &self.model;
        let buffers = &mut self.buffers;
        let n_owned = particles.n_owned;
        let (positions, velocities) = (&particles.position, &particles.velocity);
        buffers.pnd_k.resize(n_owned, 0.0);
        buffers.rate_k.resize(n_owned, 0.0);
        buffers.viscous.resize(n_owned, Vector::zeros());
        for i in 0..n_owned {
            let nb = buffers.neighbours.of(i);
            buffers.pnd_k[i] = particle_number_density(i, nb, positions, &model.kernel);
            buffers.rate_k[i] = pnd_rate(i, nb, positions, velocities, &model.kernel);
            buffers.viscous[i] = if model.kinematic_viscosity > 0.0 && moves(particles.kind[i]) {
                let mut sum = Vector::zeros();
                let identity = Matrix::identity();
                for &j in nb {
                    let j = j as usize;
                    if in_laplacian(particles.kind[j]) {
                        let a = model.viscous_laplacian.pair_coefficient(
                            &(positions[j] - positions[i]),
                            &identity,
                            2.0,
                        );
                        sum += a * (velocities[j] - velocities[i]);
                    }
                }
                sum * model.kinematic_viscosity
            } else {
                Vector::zeros()
            };
        }
    }

    /// `u* = u^k + dt (g_d(t) + nu lap u^k)`, `r* = r^k + dt u*` for fluid; inflow particles
    /// move at their own velocity; walls and dummies stay. g_d is taken at the step's start
    /// `t = t^k` (explicit Euler; the paper does not say), with a swaying tank's `-X''(t)`
    /// along x added to it ([`FluidModel::body_force`]).
    /// Returns the largest displacement `dt |u|` of an owned fluid (`u = u*`) or inflow
    /// particle, infinite if one is not finite (so that a max-reduction carries it to every
    /// rank).
    fn explicit_update(&mut self, particles: &mut Particles, time: f64, dt: f64) -> f64 {
        let gravity = self.model.body_force(time);
        let mut largest_move: f64 = 0.0;
        for i in 0..particles.n_owned {
            let u = match particles.kind[i] {
                ParticleKind::Fluid => {
                    let u = particles.velocity[i] + dt * (gravity + self.buffers.viscous[i]);
                    particles.velocity[i] = u;
                    u
                }
                ParticleKind::Inflow => particles.velocity[i],
                _ => continue,
            };
            particles.position[i] += dt * u;
            let moved = dt * u.norm();
            largest_move = if moved.is_finite() {
                largest_move.max(moved)
            } else {
                f64::INFINITY
            };
        }
        largest_move
    }

    /// n* (stored in `particles.pnd`), (Dn/Dt)* with u* (or its stand-in `-n0 div u*`,
    /// [`hs_rate`]), and the free-surface flags of the owned particles; returns the number
    /// flagged and the number of unknowns whose corrected divergence fell back to the MPS
    /// form.
    fn pnd_and_surface(&mut self, particles: &mut Particles) -> (usize, usize) {
        let model = &self.model;
        let buffers = &mut self.buffers;
        let n_owned = particles.n_owned;
        let n0 = model.lattice.n0;
        let full_count = model.lattice.n_neighbours as f64;
        buffers.rate_star.resize(n_owned, 0.0);
        buffers.surface.clear();
        buffers.surface.resize(particles.len(), false);
        let (mut flagged, mut divergence_fallbacks) = (0, 0);
        for i in 0..n_owned {
            let nb = buffers.neighbours.of(i);
            let pnd = particle_number_density(i, nb, &particles.position, &model.kernel);
            particles.pnd[i] = pnd;
            let (rate, fell_back) = hs_rate(model, i, nb, &particles.position, &particles.velocity);
            buffers.rate_star[i] = rate;
            // n* and the count over every neighbour, dummies included (as eq. 1)
            let low_pnd = pnd < model.surface_pnd_ratio * n0;
            let few_neighbours = model
                .surface_neighbour_ratio
                .is_none_or(|ratio| (nb.len() as f64) < ratio * full_count);
            let kind = particles.kind[i];
            // wall_surface = "dry-only": a wall particle with a fluid or inflow neighbour stays
            // an unknown (its p pushes the fluid back); dry patches keep their p = 0 anchor.
            let may_be_surface = match (kind, model.wall_surface) {
                (ParticleKind::Wall, WallSurface::DryOnly) => !nb.iter().any(|&j| {
                    matches!(
                        particles.kind[j as usize],
                        ParticleKind::Fluid | ParticleKind::Inflow
                    )
                }),
                _ => true,
            };
            let held_at_zero =
                kind == ParticleKind::Inflow && model.inflow_pressure == InflowPressure::Zero;
            let surface =
                held_at_zero || (in_laplacian(kind) && may_be_surface && low_pnd && few_neighbours);
            buffers.surface[i] = surface;
            flagged += usize::from(surface);
            // counted where the source is read: the rows of the PPE's unknowns
            divergence_fallbacks += usize::from(fell_back && in_laplacian(kind) && !surface);
        }
        (flagged, divergence_fallbacks)
    }

    /// Assembles and solves the PPE; writes p into `particles.pressure` (0 on the surface and
    /// for dummies) and refreshes the halo copies. Returns the solve report, the number of
    /// unknowns (all ranks) and the C_i fallbacks.
    fn solve_pressure(
        &mut self,
        comm: &SimpleCommunicator,
        particles: &mut Particles,
        domain: &mut dyn Domain,
        time: f64,
        dt: f64,
        phases: &mut PhaseTimes,
    ) -> Result<(SolveReport, usize, usize), StepFailure> {
        let n_all = particles.len();
        let n_owned = particles.n_owned;
        let buffers = &mut self.buffers;
        let model = &self.model;
        let start = std::time::Instant::now();
        // Roles and global rows: owned unknowns numbered in particle order after this rank's
        // offset, halo rows from their owners.
        buffers.in_laplacian.clear();
        buffers
            .in_laplacian
            .extend(particles.kind.iter().map(|&k| in_laplacian(k)));
        buffers.global_row.clear();
        buffers.global_row.resize(n_all, None);
        buffers.dirichlet.clear();
        buffers.dirichlet.resize(n_all, 0.0);
        let owned_unknowns = (0..n_owned)
            .filter(|&i| buffers.in_laplacian[i] && !buffers.surface[i])
            .count();
        let mut next_row = domain.row_offset(owned_unknowns) as Index;
        for i in 0..n_owned {
            if buffers.in_laplacian[i] && !buffers.surface[i] {
                buffers.global_row[i] = Some(next_row);
                next_row += 1;
            }
        }
        domain.refresh_halo_rows(particles, &mut buffers.global_row);
        let dummies_stand_in = model.dummy_pressure == DummyPressure::NearestWall;
        if dummies_stand_in {
            buffers.dummies.find(particles, &buffers.neighbours);
            buffers.dummies.assign_roles(
                particles,
                domain,
                &buffers.global_row,
                model.density,
                model.body_force(time),
                &mut buffers.in_laplacian,
                &mut buffers.dirichlet,
            );
        }
        // Sources (HS + ECS) and the initial guess (the previous pressure).
        buffers.rhs_base.clear();
        buffers.initial_guess.clear();
        for i in 0..n_owned {
            if buffers.global_row[i].is_some() {
                let source = ppe_source(
                    model,
                    dt,
                    buffers.rate_star[i],
                    buffers.pnd_k[i],
                    buffers.rate_k[i],
                    particles.pnd[i],
                );
                // the assembled matrix is A = -L (src/ppe/assembly.rs): -L p = -s_i
                buffers.rhs_base.push(-source);
                buffers.initial_guess.push(particles.pressure[i]);
            }
        }
        let corrective_fallbacks = fill_correctives(
            model,
            particles,
            &buffers.neighbours,
            &buffers.global_row,
            &buffers.in_laplacian,
            &mut buffers.correctives,
        );
        let buffers = &mut self.buffers;
        let roles = ParticleRoles {
            global_row: &buffers.global_row,
            in_laplacian: &buffers.in_laplacian,
            dirichlet_value: &buffers.dirichlet,
            stand_in_column: dummies_stand_in.then(|| buffers.dummies.stand_in_columns()),
        };
        let system = assemble_system(
            comm,
            &particles.position,
            &buffers.neighbours,
            &self.model.laplacian,
            &buffers.correctives,
            &roles,
            0.0,
            &buffers.rhs_base,
            &mut buffers.rows,
        )?;
        phases.add("assembly", start.elapsed().as_secs_f64());
        let mut solution = DistVector::new(comm, system.row_particles.len())?;
        solution.set_local(&buffers.initial_guess)?;
        let solver = &mut self.solver;
        let initial_guess = &buffers.initial_guess;
        // Timed in two phases: `ksp_setup` (KSPSetUp: the BoomerAMG hierarchy when it is
        // rebuilt) and `solve` (the rest: operator, Krylov iterations, and the first attempt
        // when a kept hierarchy failed and the solve was retried).
        let solve_started = std::time::Instant::now();
        let report = (|| -> petsc::Result<SolveReport> {
            solver.set_operator(&system.matrix)?;
            match solver.solve(&system.rhs, &mut solution) {
                // a preconditioner kept from an earlier step may fail where a fresh one
                // would not: solve once more from the same guess with a rebuilt one
                Err(petsc::Error::Diverged { .. }) if solver.preconditioner_reused() => {
                    solution.set_local(initial_guess)?;
                    solver.rebuild_preconditioner();
                    solver.set_operator(&system.matrix)?;
                    solver.solve(&system.rhs, &mut solution)
                }
                result => result,
            }
        })()?;
        let setup_seconds = report.setup_seconds;
        phases.add("ksp_setup", setup_seconds);
        phases.add(
            "solve",
            solve_started.elapsed().as_secs_f64() - setup_seconds,
        );
        let values = solution.to_local_vec()?;
        for p in particles.pressure[..n_owned].iter_mut() {
            *p = 0.0;
        }
        for (&i, &p) in system.row_particles.iter().zip(&values) {
            particles.pressure[i] = p;
        }
        let unknowns = system.matrix.global_rows();
        phases.time("halo_and_migration", || {
            let mut pressure = std::mem::take(&mut particles.pressure);
            domain.refresh_halo_f64(particles, &mut pressure);
            particles.pressure = pressure;
            let mut surface: Vec<f64> = self
                .buffers
                .surface
                .iter()
                .map(|&s| if s { 1.0 } else { 0.0 })
                .collect();
            domain.refresh_halo_f64(particles, &mut surface);
            for (flag, value) in self.buffers.surface.iter_mut().zip(&surface) {
                *flag = *value > 0.5;
            }
            if dummies_stand_in {
                self.buffers.dummies.copy_pressures(particles, domain);
            }
        });
        Ok((report, unknowns, corrective_fallbacks))
    }

    /// `u^{k+1} = u* - (dt/rho) <grad p>`, `r^{k+1} = r* + dt (u^{k+1} - u*)` for the owned
    /// fluid particles. The gradient's neighbours: fluid, inflow and wall particles, without
    /// surface-flagged walls when `gradient_skips_surface_walls` (method.md: they bend the
    /// fit at the corners), dummies only as mirrors (`dummy_pressure`). Returns the GC fallbacks.
    fn correct(&mut self, particles: &mut Particles, dt: f64) -> usize {
        let model = &self.model;
        let buffers = &self.buffers;
        let kinds = &particles.kind;
        let surface = &buffers.surface;
        let include = |j: usize| match kinds[j] {
            ParticleKind::Fluid | ParticleKind::Inflow => true,
            ParticleKind::Wall => !(model.gradient_skips_surface_walls && surface[j]),
            ParticleKind::Dummy => {
                model.dummy_pressure == DummyPressure::NearestWall
                    && buffers
                        .dummies
                        .in_gradient(j, model.gradient_skips_surface_walls)
            }
            ParticleKind::Dirichlet => false,
        };
        // what each pair term subtracts: p_i (GC, MPS) or p_min (their `-pmin` forms)
        let reference = match model.gradient {
            GradientScheme::Gc | GradientScheme::Mps => PressureReference::Own,
            GradientScheme::GcPmin | GradientScheme::MpsPmin => PressureReference::Minimum,
        };
        let mut fallbacks = 0;
        let mut corrections: Vec<(usize, Vector)> = Vec::new();
        let moving = (0..particles.n_owned).filter(|&i| moves(kinds[i]));
        for i in moving {
            let nb = buffers.neighbours.of(i);
            let gradient = match model.gradient {
                GradientScheme::Gc | GradientScheme::GcPmin => {
                    let g = gc_gradient(
                        &model.corrector,
                        i,
                        nb,
                        &particles.position,
                        &particles.pressure,
                        include,
                        reference,
                    );
                    fallbacks += usize::from(g.fallback.is_some());
                    g.value
                }
                GradientScheme::Mps | GradientScheme::MpsPmin => mps_gradient(
                    &model.kernel,
                    model.lattice.n0,
                    i,
                    nb,
                    &particles.position,
                    &particles.pressure,
                    include,
                    reference,
                ),
            };
            corrections.push((i, -(dt / model.density) * gradient));
        }
        for (i, delta_u) in corrections {
            particles.velocity[i] += delta_u;
            particles.position[i] += dt * delta_u;
        }
        fallbacks
    }
}
