//! SIGINT, SIGTERM, SIGHUP (the terminal or ssh session gone; `mpirun` itself passes a
//! hang-up on to its ranks as SIGTERM), SIGUSR1 and SIGUSR2 (what batch schedulers send ahead
//! of a time limit, e.g. Slurm's `--signal=USR1@120`; `mpirun` forwards both) during a flow
//! run: the handler only sets a flag (signal-hook); the time loop reads it once per step and,
//! through a reduction over every rank, all ranks stop after the same step, write a
//! checkpoint and a summary with status `interrupted`. A second SIGINT or SIGTERM while the
//! flag is already set ends the process at once (the default action: Ctrl-C twice); a
//! repeated SIGHUP, SIGUSR1 or SIGUSR2 changes nothing (a scheduler's warning may come twice).
//! A signal this process ignores at start-up stays ignored: under `nohup` a hang-up does not
//! stop the run. PETSc's own signal handler is off (`-no_signal_handler`, src/cli/run.rs): it
//! would abort the job on SIGHUP without a checkpoint (before, SIGUSR1 and SIGUSR2 had no
//! handler and killed the process).

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGUSR1, SIGUSR2};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// Whether a stop was asked for, and by which signal.
#[derive(Clone)]
pub struct StopRequest {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl StopRequest {
    /// The signals that stop a flow run with a checkpoint.
    pub const SIGNALS: [i32; 5] = [SIGINT, SIGTERM, SIGHUP, SIGUSR1, SIGUSR2];

    /// Installs the handlers for [`StopRequest::SIGNALS`] (module docs), but for those the
    /// process ignores.
    pub fn install() -> std::io::Result<StopRequest> {
        let request = StopRequest::never();
        let ignored = ignored_signals();
        for signal in StopRequest::SIGNALS {
            if ignored & (1u64 << (signal - 1)) != 0 {
                continue;
            }
            if matches!(signal, SIGINT | SIGTERM) {
                signal_hook::flag::register_conditional_shutdown(signal, 1, request.stop.clone())?;
            }
            signal_hook::flag::register_usize(signal, request.signal.clone(), signal as usize)?;
            signal_hook::flag::register(signal, request.stop.clone())?;
        }
        Ok(request)
    }

    /// A request that is never set (no handler).
    pub fn never() -> StopRequest {
        StopRequest {
            stop: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// Whether this process received one of [`StopRequest::SIGNALS`].
    pub fn requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// The number of the signal received (0 if none, or on a rank that received none).
    pub fn signal_number(&self) -> i32 {
        self.signal.load(Ordering::SeqCst) as i32
    }

    /// The name of signal `number`.
    pub fn name_of(number: i32) -> &'static str {
        match number {
            SIGINT => "SIGINT",
            SIGTERM => "SIGTERM",
            SIGHUP => "SIGHUP",
            SIGUSR1 => "SIGUSR1",
            SIGUSR2 => "SIGUSR2",
            _ => "a signal",
        }
    }
}

/// The signals this process ignores, as the kernel's bit mask (bit `n - 1` for signal `n`):
/// the `SigIgn` line of `/proc/self/status` (Linux; none elsewhere).
fn ignored_signals() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            let line = status.lines().find(|l| l.starts_with("SigIgn:"))?;
            u64::from_str_radix(line.split_whitespace().nth(1)?, 16).ok()
        })
        .unwrap_or(0)
}
