//! A Krylov solver (KSP) with an options prefix and code defaults.

use super::{c_string, check, ffi, from_c, DistMatrix, DistVector, Error, Result};
use mpi::traits::AsRaw;
use serde::Serialize;

/// The preconditioner PCHYPRE runs when no `-pc_hypre_type` names one.
const PETSC_HYPRE_DEFAULT: &str = "boomeramg";

/// The code defaults of a solver, set before `KSPSetFromOptions` so that the options
/// database (case file, then command line) overrides every one of them.
#[derive(Clone, Debug, PartialEq)]
pub struct KrylovDefaults {
    /// KSP type: `cg` for a symmetric operator, `gmres` otherwise.
    pub ksp_type: &'static str,
    /// PC type: `hypre`.
    pub pc_type: &'static str,
    /// hypre's preconditioner when `pc_type` is `hypre`: `boomeramg`.
    pub hypre_type: Option<&'static str>,
    /// Relative tolerance on the residual norm the KSP monitors (PETSc's default norm of the
    /// method: preconditioned for left-preconditioned CG and GMRES): 1e-8.
    pub rtol: f64,
    /// Absolute tolerance: 1e-50, i.e. off; the relative tolerance decides.
    pub atol: f64,
    /// Divergence tolerance (residual growth factor): 1e5.
    pub dtol: f64,
    /// Iteration limit: 10 000; reaching it is a divergence (`KSP_DIVERGED_ITS`).
    pub max_iterations: i32,
}

impl KrylovDefaults {
    /// Defaults for a pressure Poisson matrix: BoomerAMG as preconditioner, CG if the matrix
    /// is symmetric (standard MPS and HL), GMRES if not (CHL: C_i differs from C_j, so CG's
    /// assumptions fail). PETSc's own default (GMRES with block Jacobi) needs thousands of
    /// iterations on a Poisson problem; BoomerAMG needs a handful.
    pub fn for_poisson(symmetric: bool) -> KrylovDefaults {
        KrylovDefaults {
            ksp_type: if symmetric { "cg" } else { "gmres" },
            pc_type: "hypre",
            hypre_type: Some("boomeramg"),
            rtol: 1e-8,
            atol: 1e-50,
            dtol: 1e5,
            max_iterations: 10_000,
        }
    }
}

/// What one solve did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolveReport {
    pub iterations: i32,
    pub residual_norm: f64,
    /// `KSPConvergedReason` as PETSc names it (e.g. `CONVERGED_RTOL`).
    pub reason: String,
    pub reason_code: i32,
    /// Whether this solve applied a preconditioner built for an earlier operator
    /// ([`Solver::enable_preconditioner_reuse`]).
    pub preconditioner_reused: bool,
    /// Wall seconds of `KSPSetUp` before the solve (the BoomerAMG hierarchy when it is
    /// built; next to nothing when it is kept).
    pub setup_seconds: f64,
}

/// The iterations a reused preconditioner may cost beyond those of the solve right after its
/// last rebuild before it is rebuilt: 2 (see [`Solver::enable_preconditioner_reuse`]).
pub const DEFAULT_REUSE_EXTRA_ITERATIONS: i32 = 2;

/// The state of preconditioner reuse across the solves of one [`Solver`].
#[derive(Clone, Debug, Default)]
struct ReuseState {
    /// `None`: the preconditioner is rebuilt for every operator (PETSc's behaviour).
    extra_iterations: Option<i32>,
    /// Iterations of the last solve with a freshly built preconditioner.
    fresh_iterations: Option<i32>,
    /// Iterations of the last solve.
    last_iterations: i32,
    /// Whether the operator set last is solved with the previous preconditioner.
    reusing: bool,
    /// A rebuild asked for by [`Solver::rebuild_preconditioner`].
    rebuild_requested: bool,
    /// Preconditioner builds so far.
    builds: usize,
    /// The iteration limit of the options, restored for solves with a fresh preconditioner.
    options_max_iterations: Option<ffi::PetscInt>,
}

/// The iteration limit of a solve with a kept preconditioner: `4 (fresh + extra)`, at least
/// `fresh + extra + 10`, where `fresh` is the count of the solve right after the last
/// rebuild. A kept hierarchy that no longer fits the matrix (a dam break's surface changes
/// fast) would otherwise let GMRES grind on for hundreds of iterations (766 measured, 22 s,
/// at 10^5 particles) before the next step rebuilds it; capped, the solve stops with
/// DIVERGED_ITS and the step solves again with a rebuilt one (src/fluid/step.rs).
fn reuse_iteration_cap(fresh: i32, extra: i32) -> ffi::PetscInt {
    let budget = fresh + extra;
    (4 * budget).max(budget + 10) as ffi::PetscInt
}

/// A KSP bound to one options prefix (e.g. `ppe_` for `-ppe_ksp_type`).
pub struct Solver {
    raw: ffi::KSP,
    /// The communicator, the defaults and the initial-guess flag the KSP was made with: a
    /// preconditioner rebuild starts from a new KSP made the same way (see
    /// [`Solver::set_operator`]).
    comm: mpi::ffi::MPI_Comm,
    defaults: KrylovDefaults,
    initial_guess_nonzero: bool,
    prefix: String,
    /// Row layout (every rank's first row, then the total) of the operator set last.
    operator_rows: Option<Vec<usize>>,
    reuse: ReuseState,
    /// Whether `KSPSetFromOptions` has accepted the options once (the first KSP): a later
    /// KSP reads the same options.
    options_accepted: bool,
}

impl Solver {
    /// Creates the KSP, sets `defaults`, then reads the options database under `prefix`
    /// (`KSPSetFromOptions`). Collective. Options that PETSc refuses (an unknown type, a value
    /// that does not parse) are [`Error::OptionsRejected`] on every rank of `comm`, without
    /// PETSc's traceback: the ranks agree on the outcome, so a caller can report it once.
    pub fn new<C: AsRaw<Raw = mpi::ffi::MPI_Comm>>(
        comm: &C,
        prefix: &str,
        defaults: &KrylovDefaults,
    ) -> Result<Solver> {
        let mut solver = Solver {
            raw: std::ptr::null_mut(),
            comm: comm.as_raw(),
            defaults: defaults.clone(),
            initial_guess_nonzero: false,
            prefix: prefix.to_string(),
            operator_rows: None,
            reuse: ReuseState::default(),
            options_accepted: false,
        };
        solver.create_ksp()?;
        Ok(solver)
    }

    /// Creates the KSP (destroying the one held before), sets the defaults, then reads the
    /// options database (`KSPSetFromOptions`). Collective.
    fn create_ksp(&mut self) -> Result<()> {
        // SAFETY: `raw` is null or a KSP made here, destroyed once; KSPDestroy nulls it.
        check("KSPDestroy", unsafe { ffi::KSPDestroy(&mut self.raw) })?;
        // SAFETY: `raw` receives a new KSP owned by `self` (destroyed on drop).
        check("KSPCreate", unsafe {
            ffi::KSPCreate(self.comm, &mut self.raw)
        })?;
        let solver = &*self;
        let (prefix, defaults) = (&solver.prefix, &solver.defaults);
        let prefix_c = c_string(prefix)?;
        let ksp_type = c_string(defaults.ksp_type)?;
        let pc_type = c_string(defaults.pc_type)?;
        let mut pc: ffi::PC = std::ptr::null_mut();
        // SAFETY: valid KSP; strings outlive the calls (PETSc copies them).
        unsafe {
            check(
                "KSPSetOptionsPrefix",
                ffi::KSPSetOptionsPrefix(solver.raw, prefix_c.as_ptr()),
            )?;
            check("KSPSetType", ffi::KSPSetType(solver.raw, ksp_type.as_ptr()))?;
            check(
                "KSPSetTolerances",
                ffi::KSPSetTolerances(
                    solver.raw,
                    defaults.rtol,
                    defaults.atol,
                    defaults.dtol,
                    defaults.max_iterations,
                ),
            )?;
            check("KSPGetPC", ffi::KSPGetPC(solver.raw, &mut pc))?;
            check("PCSetType", ffi::PCSetType(pc, pc_type.as_ptr()))?;
            // hypre's type is set here only if it is not PETSc's own default (BoomerAMG, which
            // PCHYPRE takes when no type is named), and only when the options do not name
            // one: once PCHYPRESetType has run, PETSc reads the options of that type alone and
            // `-<prefix>pc_hypre_type` would be left unused (measured: `-ppe_pc_hypre_type
            // euclid` ran BoomerAMG). Not probing for the default keeps the option out of the
            // "used" set, so that with another PC it is reported unused.
            if let Some(hypre_type) = defaults.hypre_type.filter(|&t| t != PETSC_HYPRE_DEFAULT) {
                let mut type_given = ffi::PETSC_FALSE;
                check(
                    "PetscOptionsHasName",
                    ffi::PetscOptionsHasName(
                        std::ptr::null_mut(),
                        prefix_c.as_ptr(),
                        c"-pc_hypre_type".as_ptr(),
                        &mut type_given,
                    ),
                )?;
                if type_given == ffi::PETSC_FALSE {
                    let hypre_type = c_string(hypre_type)?;
                    check(
                        "PCHYPRESetType",
                        ffi::PCHYPRESetType(pc, hypre_type.as_ptr()),
                    )?;
                }
            }
        }
        if self.options_accepted {
            // SAFETY: valid KSP.
            check("KSPSetFromOptions", unsafe {
                ffi::KSPSetFromOptions(self.raw)
            })?;
        } else {
            self.first_set_from_options()?;
            self.options_accepted = true;
        }
        self.apply_initial_guess_flag()
    }

    /// The first `KSPSetFromOptions` of this solver, with PETSc's error handler silenced (the
    /// error is bad input, reported once by the caller, not a failure with a traceback on
    /// every rank), and the ranks' outcomes agreed: if it failed anywhere, every rank returns
    /// [`Error::OptionsRejected`] (an allreduce of one integer, once per solver).
    fn first_set_from_options(&mut self) -> Result<()> {
        let silence = super::session::returning_handler_installed();
        if silence {
            // SAFETY: PetscReturnErrorHandler has the handler signature; popped below.
            check("PetscPushErrorHandler", unsafe {
                ffi::PetscPushErrorHandler(Some(ffi::PetscReturnErrorHandler), std::ptr::null_mut())
            })?;
        }
        // SAFETY: valid KSP.
        let outcome = check("KSPSetFromOptions", unsafe {
            ffi::KSPSetFromOptions(self.raw)
        });
        if silence {
            // SAFETY: pops the handler pushed above.
            check("PetscPopErrorHandler", unsafe {
                ffi::PetscPopErrorHandler()
            })?;
        }
        let failed_here = i32::from(outcome.is_err());
        let mut failed_anywhere = failed_here;
        // SAFETY: one i32 each way on the solver's communicator, on which every rank is
        // creating this solver.
        let code = unsafe {
            mpi::ffi::MPI_Allreduce(
                (&failed_here as *const i32).cast(),
                (&mut failed_anywhere as *mut i32).cast(),
                1,
                mpi::ffi::RSMPI_INT32_T,
                mpi::ffi::RSMPI_MAX,
                self.comm,
            )
        };
        if code != 0 {
            return Err(Error::Argument(format!(
                "MPI_Allreduce after KSPSetFromOptions failed with code {code}"
            )));
        }
        match outcome {
            Err(Error::Call { call, code, text }) => Err(Error::OptionsRejected {
                prefix: self.prefix.clone(),
                call,
                code,
                text,
            }),
            Err(other) => Err(other),
            Ok(()) if failed_anywhere != 0 => Err(Error::OptionsRejected {
                prefix: self.prefix.clone(),
                call: "KSPSetFromOptions",
                code: 0,
                text: "rejected on another rank".to_string(),
            }),
            Ok(()) => Ok(()),
        }
    }

    /// Keeps the preconditioner across operators while it stays good: after
    /// [`Solver::set_operator`] with a matrix of the same row layout, the preconditioner
    /// built for an earlier matrix is applied (`KSPSetReusePreconditioner`) unless the last
    /// solve took more than `extra_iterations` iterations beyond the solve right after the
    /// last rebuild. The Krylov method always runs on the new matrix, so the solution meets
    /// the same tolerance; only the iteration count can grow. The options database may
    /// override `extra_iterations` with `-<prefix>pc_reuse_extra_its N` (a negative `N`
    /// rebuilds for every operator). Meant for a sequence of slowly changing matrices (the
    /// PPE of successive time steps): BoomerAMG's setup costs several of its V-cycles.
    pub fn enable_preconditioner_reuse(&mut self, extra_iterations: i32) -> Result<()> {
        let name = c"-pc_reuse_extra_its";
        let prefix = c_string(&self.prefix)?;
        let mut value: ffi::PetscInt = extra_iterations;
        let mut set = ffi::PETSC_FALSE;
        // SAFETY: the global options database (null), valid strings and out-pointers.
        check("PetscOptionsGetInt", unsafe {
            ffi::PetscOptionsGetInt(
                std::ptr::null_mut(),
                prefix.as_ptr(),
                name.as_ptr(),
                &mut value,
                &mut set,
            )
        })?;
        self.reuse.extra_iterations = (value >= 0).then_some(value);
        Ok(())
    }

    /// Makes the next [`Solver::set_operator`] rebuild the preconditioner (e.g. after a solve
    /// with a reused one failed).
    pub fn rebuild_preconditioner(&mut self) {
        self.reuse.rebuild_requested = true;
    }

    /// Whether the last operator set is solved with a preconditioner built for an earlier one.
    pub fn preconditioner_reused(&self) -> bool {
        self.reuse.reusing
    }

    /// How many times the preconditioner has been built.
    pub fn preconditioner_builds(&self) -> usize {
        self.reuse.builds
    }

    /// Uses `matrix` as operator and preconditioner matrix. PETSc keeps its own reference,
    /// so the matrix may be dropped by the caller afterwards. Call again with each new matrix
    /// so that the preconditioner is rebuilt (or, with
    /// [`Solver::enable_preconditioner_reuse`], kept). The layout is the same on every rank,
    /// and so are the iteration counts, so every rank takes the same (collective) decisions.
    ///
    /// Every rebuild after the first operator starts from a new KSP, made as
    /// [`Solver::new`] made the first (defaults, then the options database), rather than
    /// setting the new operator into the old one: PETSc 3.18's GAMG cannot be set up again
    /// for a matrix whose coarse levels come out of another size, not even after
    /// `KSPReset` ("Cannot change local size of Amat after use" in `PCSetUp_GAMG`, at the
    /// first rebuild of a jet on 1 rank and of a tank on 2), and the PPE's matrix changes
    /// size whenever particles join or leave the free surface. BoomerAMG builds its
    /// hierarchy afresh either way, so its results are the same to the bit.
    pub fn set_operator(&mut self, matrix: &DistMatrix) -> Result<()> {
        let same_layout = self
            .operator_rows
            .as_ref()
            .is_some_and(|layout| layout == matrix.row_layout());
        let reuse = &mut self.reuse;
        reuse.reusing = same_layout
            && !reuse.rebuild_requested
            && match (reuse.extra_iterations, reuse.fresh_iterations) {
                (Some(extra), Some(fresh)) => reuse.last_iterations <= fresh + extra,
                _ => false,
            };
        reuse.rebuild_requested = false;
        if self.operator_rows.is_some() && !self.reuse.reusing {
            self.create_ksp()?;
        }
        if !same_layout {
            self.operator_rows = Some(matrix.row_layout().to_vec());
        }
        let reuse = &mut self.reuse;
        if !reuse.reusing {
            reuse.builds += 1;
        }
        let max_iterations = match (
            reuse.reusing,
            reuse.extra_iterations,
            reuse.fresh_iterations,
        ) {
            (true, Some(extra), Some(fresh)) => Some(reuse_iteration_cap(fresh, extra)),
            _ => reuse.options_max_iterations,
        };
        if let Some(max_iterations) = max_iterations {
            self.set_max_iterations(max_iterations)?;
        }
        let flag = if self.reuse.reusing {
            ffi::PETSC_TRUE
        } else {
            ffi::PETSC_FALSE
        };
        // SAFETY: valid KSP and Mat.
        unsafe {
            check(
                "KSPSetReusePreconditioner",
                ffi::KSPSetReusePreconditioner(self.raw, flag),
            )?;
            check(
                "KSPSetOperators",
                ffi::KSPSetOperators(self.raw, matrix.raw(), matrix.raw()),
            )
        }
    }

    /// Whether the solve starts from the values already in `x` (true) or from zero.
    pub fn set_initial_guess_nonzero(&mut self, nonzero: bool) -> Result<()> {
        self.initial_guess_nonzero = nonzero;
        self.apply_initial_guess_flag()
    }

    fn apply_initial_guess_flag(&mut self) -> Result<()> {
        let flag = if self.initial_guess_nonzero {
            ffi::PETSC_TRUE
        } else {
            ffi::PETSC_FALSE
        };
        // SAFETY: valid KSP.
        check("KSPSetInitialGuessNonzero", unsafe {
            ffi::KSPSetInitialGuessNonzero(self.raw, flag)
        })
    }

    /// Solves `A x = b`. Collective. A negative converged reason (diverged, iteration limit,
    /// breakdown, NaN) is [`Error::Diverged`].
    pub fn solve(&mut self, rhs: &DistVector, solution: &mut DistVector) -> Result<SolveReport> {
        let mut reason: ffi::KSPConvergedReason = 0;
        let mut iterations: ffi::PetscInt = 0;
        let mut residual_norm = 0.0;
        let mut reason_text: *const std::os::raw::c_char = std::ptr::null();
        let setup_started = std::time::Instant::now();
        // SAFETY: valid KSP with operators set.
        check("KSPSetUp", unsafe { ffi::KSPSetUp(self.raw) })?;
        let setup_seconds = setup_started.elapsed().as_secs_f64();
        // SAFETY: valid KSP and Vecs; out-pointers are valid.
        unsafe {
            check(
                "KSPSolve",
                ffi::KSPSolve(self.raw, rhs.raw(), solution.raw()),
            )?;
        }
        // the first solve has read every option it will (KSPSolve reads -ksp_view and
        // -ksp_converged_reason at its end)
        super::session::after_solve(self.comm)?;
        // SAFETY: valid KSP; out-pointers are valid.
        unsafe {
            check(
                "KSPGetConvergedReason",
                ffi::KSPGetConvergedReason(self.raw, &mut reason),
            )?;
            check(
                "KSPGetIterationNumber",
                ffi::KSPGetIterationNumber(self.raw, &mut iterations),
            )?;
            check(
                "KSPGetResidualNorm",
                ffi::KSPGetResidualNorm(self.raw, &mut residual_norm),
            )?;
            check(
                "KSPGetConvergedReasonString",
                ffi::KSPGetConvergedReasonString(self.raw, &mut reason_text),
            )?;
        }
        let reason_name = from_c(reason_text);
        let preconditioner_reused = self.reuse.reusing;
        self.reuse.last_iterations = iterations;
        if !preconditioner_reused {
            self.reuse.fresh_iterations = Some(iterations);
        }
        if reason < 0 {
            // a failed solve never counts as the reference of a fresh preconditioner
            self.reuse.fresh_iterations = None;
            return Err(Error::Diverged {
                prefix: self.prefix.clone(),
                reason: reason_name,
                reason_code: reason,
                iterations,
                residual_norm,
            });
        }
        Ok(SolveReport {
            iterations,
            residual_norm,
            reason: reason_name,
            reason_code: reason,
            preconditioner_reused,
            setup_seconds,
        })
    }

    /// The KSP type in use, after the options were read (e.g. `gmres`).
    pub fn ksp_type(&self) -> Result<String> {
        let mut name: ffi::KSPType = std::ptr::null();
        // SAFETY: valid KSP; the returned name is owned by PETSc.
        check("KSPGetType", unsafe {
            ffi::KSPGetType(self.raw, &mut name)
        })?;
        Ok(from_c(name))
    }

    /// The PC type in use (e.g. `hypre`), with hypre's own type appended
    /// (`hypre/boomeramg`) when the PC is hypre.
    pub fn pc_type(&self) -> Result<String> {
        let mut pc: ffi::PC = std::ptr::null_mut();
        let mut name: ffi::PCType = std::ptr::null();
        // SAFETY: valid KSP/PC; names are owned by PETSc.
        unsafe {
            check("KSPGetPC", ffi::KSPGetPC(self.raw, &mut pc))?;
            check("PCGetType", ffi::PCGetType(pc, &mut name))?;
        }
        let pc_name = from_c(name);
        if pc_name != "hypre" {
            return Ok(pc_name);
        }
        let mut hypre_name: *const std::os::raw::c_char = std::ptr::null();
        // SAFETY: valid hypre PC; the name is owned by PETSc.
        check("PCHYPREGetType", unsafe {
            ffi::PCHYPREGetType(pc, &mut hypre_name)
        })?;
        Ok(format!("hypre/{}", from_c(hypre_name)))
    }

    /// Sets the iteration limit, keeping the tolerances (the first call records the limit
    /// the options gave, which later calls restore).
    fn set_max_iterations(&mut self, max_iterations: ffi::PetscInt) -> Result<()> {
        let (mut rtol, mut atol, mut dtol, mut current) = (0.0, 0.0, 0.0, 0);
        // SAFETY: valid KSP and out-pointers.
        check("KSPGetTolerances", unsafe {
            ffi::KSPGetTolerances(self.raw, &mut rtol, &mut atol, &mut dtol, &mut current)
        })?;
        self.reuse.options_max_iterations.get_or_insert(current);
        if current == max_iterations {
            return Ok(());
        }
        // SAFETY: valid KSP.
        check("KSPSetTolerances", unsafe {
            ffi::KSPSetTolerances(self.raw, rtol, atol, dtol, max_iterations)
        })
    }

    /// The relative tolerance in use, after the options were read.
    pub fn rtol(&self) -> Result<f64> {
        let (mut rtol, mut atol, mut dtol, mut max_iterations) = (0.0, 0.0, 0.0, 0);
        // SAFETY: valid KSP and out-pointers.
        check("KSPGetTolerances", unsafe {
            ffi::KSPGetTolerances(
                self.raw,
                &mut rtol,
                &mut atol,
                &mut dtol,
                &mut max_iterations,
            )
        })?;
        Ok(rtol)
    }

    /// The options prefix of this solver.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }
}

impl Drop for Solver {
    fn drop(&mut self) {
        // SAFETY: `raw` is a KSP created by KSPCreate and destroyed once, here.
        unsafe {
            ffi::KSPDestroy(&mut self.raw);
        }
    }
}
