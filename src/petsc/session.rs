//! PETSc start-up and shut-down.

use super::{c_string, check, ffi, from_c, Result};
use std::ffi::CStr;
use std::io::Write;
use std::os::raw::{c_char, c_int, c_void};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Options that PETSc 3.18 itself reads only in `PetscFinalize` (src/sys/objects/pinit.c), or
/// that it reads there as well as earlier: until the very end they may look unused, so
/// [`Petsc::unused_options`] never lists them. `-help` is absent: `chlmps run` prints the help
/// and stops before any solve.
const READ_AT_FINALIZE: &[&str] = &[
    "citations",
    "get_total_flops",
    "log",
    "log_all",
    "log_mpe",
    "log_summary",
    "log_view",
    "log_view_memory",
    "malloc_debug",
    "malloc_dump",
    "malloc_info",
    "malloc_test",
    "malloc_view",
    "memory_view",
    "mpi_linear_solver_server",
    "mpidump",
    "no_signal_handler",
    "nox",
    "nox_warning",
    "objects_dump",
    "options_left",
    "options_view",
    "saw_options",
    "tellmycell",
    "textbelt",
    "x_virtual",
];

/// When the warning about unused options is printed (see [`Petsc::warn_unused_options`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnusedOptionsWarning {
    /// Right after the first solve of the process (runs with one solver configuration: every
    /// later KSP reads the same options).
    AfterFirstSolve,
    /// Only at the end ([`Petsc::unused_options_at_end`]): runs whose later solvers read
    /// options the first does not (diffusion: CG for the symmetric Laplacians, GMRES for CHL).
    AtEnd,
}

/// The state of the unused-options warning of this process (PETSc's options database is
/// global too).
struct UnusedOptionsState {
    when: UnusedOptionsWarning,
    first_solve_seen: bool,
    warned: bool,
}

static UNUSED_OPTIONS: Mutex<UnusedOptionsState> = Mutex::new(UnusedOptionsState {
    when: UnusedOptionsWarning::AtEnd,
    first_solve_seen: false,
    warned: false,
});

/// Whether [`print_and_return`] is the error handler (not a debugging handler the options
/// asked for): only then may a solver silence the handler around `KSPSetFromOptions`.
static RETURNING_HANDLER: AtomicBool = AtomicBool::new(false);

pub(crate) fn returning_handler_installed() -> bool {
    RETURNING_HANDLER.load(Ordering::Relaxed)
}

/// The options in the global database that nothing has read so far (`PetscOptionsLeftGet`),
/// as `-name`, without [`READ_AT_FINALIZE`]. Local: no communication, no side effect on the
/// database (the used flags are only read).
pub(crate) fn options_left() -> Result<Vec<String>> {
    let mut count: ffi::PetscInt = 0;
    let mut names: *mut *mut c_char = std::ptr::null_mut();
    let mut values: *mut *mut c_char = std::ptr::null_mut();
    // SAFETY: the global database (null); PETSc allocates the two arrays, which
    // PetscOptionsLeftRestore frees.
    check("PetscOptionsLeftGet", unsafe {
        ffi::PetscOptionsLeftGet(std::ptr::null_mut(), &mut count, &mut names, &mut values)
    })?;
    let mut left = Vec::new();
    for k in 0..usize::try_from(count).unwrap_or(0) {
        // SAFETY: `names` holds `count` valid C strings (option names without the dash).
        let name = from_c(unsafe { *names.add(k) });
        if !READ_AT_FINALIZE.contains(&name.as_str()) {
            left.push(format!("-{name}"));
        }
    }
    // SAFETY: the arrays PetscOptionsLeftGet returned, freed once.
    check("PetscOptionsLeftRestore", unsafe {
        ffi::PetscOptionsLeftRestore(std::ptr::null_mut(), &mut count, &mut names, &mut values)
    })?;
    Ok(left)
}

/// The warning line about `unused` options.
fn unused_warning(unused: &[String]) -> String {
    format!(
        "warning: PETSc options that nothing read (misspelt, or not used by the solver that \
         ran; listed in summary.json's petsc_options_unused): {}",
        unused.join(" ")
    )
}

/// Called after every solve (by [`super::Solver::solve`]): after the first solve of the
/// process, with [`UnusedOptionsWarning::AfterFirstSolve`], rank 0 of `comm` warns about the
/// options still unused, once.
pub(crate) fn after_solve(comm: mpi::ffi::MPI_Comm) -> Result<()> {
    let mut state = UNUSED_OPTIONS.lock().unwrap_or_else(|e| e.into_inner());
    if state.first_solve_seen {
        return Ok(());
    }
    state.first_solve_seen = true;
    if state.when != UnusedOptionsWarning::AfterFirstSolve {
        return Ok(());
    }
    let unused = options_left()?;
    state.warned = true;
    let mut rank = 0;
    // SAFETY: `comm` is a live communicator of the solver that just solved.
    unsafe {
        mpi::ffi::MPI_Comm_rank(comm, &mut rank);
    }
    if rank == 0 && !unused.is_empty() {
        crate::output::stderr_line(&unused_warning(&unused));
    }
    Ok(())
}

/// A live PETSc session: created after MPI is initialised (by the `mpi` crate), finalised on
/// drop, which must happen before MPI is finalised. PETSc then leaves MPI finalisation to the
/// `mpi` crate.
pub struct Petsc {
    _not_send: std::marker::PhantomData<*const ()>,
}

impl Petsc {
    /// `PetscInitialize` with `args` as argv (`args[0]` the program name). Every PETSc option in
    /// `args` goes into PETSc's options database; later occurrences of an option win.
    ///
    /// The argv strings are leaked on purpose: PETSc keeps pointers to them for the whole run
    /// (`PetscGetArgs`).
    pub fn initialize(args: &[String]) -> Result<Petsc> {
        let mut pointers: Vec<*mut c_char> = Vec::with_capacity(args.len() + 1);
        for arg in args {
            pointers.push(c_string(arg)?.into_raw());
        }
        pointers.push(std::ptr::null_mut());
        let argv: &'static mut [*mut c_char] = Box::leak(pointers.into_boxed_slice());
        let mut argc = c_int::try_from(args.len())
            .map_err(|_| super::Error::Argument("too many arguments".into()))?;
        let mut argv_ptr: *mut *mut c_char = argv.as_mut_ptr();
        // SAFETY: argc/argv describe a NUL-terminated array of valid C strings that lives for
        // the rest of the process; MPI is already initialised by the caller.
        let code = unsafe {
            ffi::PetscInitialize(&mut argc, &mut argv_ptr, std::ptr::null(), std::ptr::null())
        };
        check("PetscInitialize", code)?;
        let petsc = Petsc {
            _not_send: std::marker::PhantomData,
        };
        let debugging = [
            "-on_error_abort",
            "-on_error_attach_debugger",
            "-start_in_debugger",
        ];
        if !debugging.iter().try_fold(false, |any, name| {
            Ok::<bool, super::Error>(any || petsc.has_option(name)?)
        })? {
            // SAFETY: `print_and_return` has the handler signature PETSc calls and stays
            // valid for the whole process.
            check("PetscPushErrorHandler", unsafe {
                ffi::PetscPushErrorHandler(Some(print_and_return), std::ptr::null_mut())
            })?;
            RETURNING_HANDLER.store(true, Ordering::Relaxed);
        }
        Ok(petsc)
    }

    /// The PETSc library this process runs with, as `PetscGetVersion` spells it (e.g.
    /// `Petsc Release Version 3.18.5, Mar 03, 2023`), and the hypre version of PETSc's
    /// build (`petscpkg_version.h`: PETSc links the hypre it was configured with).
    pub fn library_versions(&self) -> Result<(String, String)> {
        let mut buffer = [0 as c_char; 256];
        // SAFETY: PETSc writes at most `len` bytes, NUL-terminated, into the buffer.
        check("PetscGetVersion", unsafe {
            ffi::PetscGetVersion(buffer.as_mut_ptr(), buffer.len())
        })?;
        // the buffer is zeroed and PETSc terminates what it writes
        let petsc = from_c(buffer.as_ptr()).trim().to_string();
        let hypre = format!(
            "{}.{}.{}",
            ffi::PETSC_PKG_HYPRE_VERSION_MAJOR,
            ffi::PETSC_PKG_HYPRE_VERSION_MINOR,
            ffi::PETSC_PKG_HYPRE_VERSION_SUBMINOR
        );
        Ok((petsc, hypre))
    }

    /// When the warning about unused options is printed: after the first solve, or only by
    /// [`Petsc::unused_options_at_end`]. Set it before the first solve.
    pub fn warn_unused_options(&self, when: UnusedOptionsWarning) {
        UNUSED_OPTIONS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .when = when;
    }

    /// The options in the database that nothing has read so far, as `-name` (those that
    /// PETSc reads only when it finalises left out).
    pub fn unused_options(&self) -> Result<Vec<String>> {
        options_left()
    }

    /// The options nothing read during the whole run ([`Petsc::unused_options`]), with the
    /// warning printed by `print_warning` (rank 0) unless it was printed after the first
    /// solve.
    pub fn unused_options_at_end(&self, print_warning: bool) -> Result<Vec<String>> {
        let unused = options_left()?;
        let mut state = UNUSED_OPTIONS.lock().unwrap_or_else(|e| e.into_inner());
        if !state.warned && print_warning && !unused.is_empty() {
            crate::output::stderr_line(&unused_warning(&unused));
        }
        state.warned = true;
        Ok(unused)
    }

    /// Whether `name` (with its leading `-`, e.g. `-ppe_ksp_type`) is in the options database.
    pub fn has_option(&self, name: &str) -> Result<bool> {
        let name = c_string(name)?;
        let mut found: ffi::PetscBool = ffi::PETSC_FALSE;
        // SAFETY: a null options object means the global database; pointers are valid.
        let code = unsafe {
            ffi::PetscOptionsHasName(
                std::ptr::null_mut(),
                std::ptr::null(),
                name.as_ptr(),
                &mut found,
            )
        };
        check("PetscOptionsHasName", code)?;
        Ok(found == ffi::PETSC_TRUE)
    }
}

impl Drop for Petsc {
    fn drop(&mut self) {
        // SAFETY: the session was initialised by `initialize` and is finalised once.
        let code = unsafe { ffi::PetscFinalize() };
        if code != 0 {
            eprintln!("warning: PetscFinalize returned error code {code}");
        }
    }
}

/// Whether this rank prints the error being handled (see [`print_and_return`]).
static PRINTING_THIS_ERROR: AtomicBool = AtomicBool::new(true);

/// The error handler of a run (unless the options ask for PETSc's debugging handlers):
/// prints the error and its traceback as PETSc's default handler does, then returns the
/// error to the caller on every rank. PETSc's default (`PetscTraceBackErrorHandler`) prints
/// an error raised on a parallel communicator on its rank 0 only and ends the other ranks
/// with `exit`, so that mpirun reports "rank 1 exiting improperly" and kills rank 0 before it
/// can say at which step the run stopped and dump the particles (seen with `-ppe_pc_type ilu`
/// on 2 ranks: "Could not locate a solver type for factorization type ILU and matrix type
/// mpiaij"). Such an error is raised on every rank of the communicator, so returning it lets
/// every rank reach the step loop's collective failure check (src/scenarios/flow.rs). The
/// message and its traceback are printed by rank 0 of that communicator (by the raising rank
/// for a one-process communicator), each line prefixed with the world rank.
unsafe extern "C" fn print_and_return(
    comm: mpi::ffi::MPI_Comm,
    line: c_int,
    function: *const c_char,
    file: *const c_char,
    code: ffi::PetscErrorCode,
    kind: ffi::PetscErrorType,
    message: *const c_char,
    _context: *mut c_void,
) -> ffi::PetscErrorCode {
    let text = |pointer: *const c_char| {
        if pointer.is_null() {
            String::new()
        } else {
            // SAFETY: PETSc passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(pointer) }
                .to_string_lossy()
                .into_owned()
        }
    };
    let (mut rank_in_comm, mut world_rank) = (0, 0);
    // SAFETY: `comm` is the communicator PETSc raised the error on; the world communicator
    // is valid while MPI is (PETSc runs only between MPI's start and end).
    unsafe {
        mpi::ffi::MPI_Comm_rank(comm, &mut rank_in_comm);
        mpi::ffi::MPI_Comm_rank(mpi::ffi::RSMPI_COMM_WORLD, &mut world_rank);
    }
    // The frames after the first are raised on PETSC_COMM_SELF: they follow the first's
    // choice.
    if kind == ffi::PETSC_ERROR_INITIAL {
        PRINTING_THIS_ERROR.store(rank_in_comm == 0, Ordering::Relaxed);
    }
    if PRINTING_THIS_ERROR.load(Ordering::Relaxed) {
        let mut stderr = std::io::stderr().lock();
        if kind == ffi::PETSC_ERROR_INITIAL {
            let _ = writeln!(
                stderr,
                "[{world_rank}] PETSc error {code}: {}",
                text(message)
            );
        }
        let _ = writeln!(
            stderr,
            "[{world_rank}]   in {}() at {}:{line}",
            text(function),
            text(file)
        );
    }
    code
}
