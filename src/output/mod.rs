//! What a run shows and writes: progress lines, probes, state dumps, snapshots (VTU/PVTU/
//! PVD for ParaView) and PNG plots.
pub mod dump;
pub mod plot;
pub mod plot_data;
mod plot_draw;
pub mod probes;
pub mod progress;
pub mod vtk;
pub mod wave_gauge;

/// Writes `line` and a newline to stderr in one `write` call, so that under `mpirun`, where
/// every rank's stderr is forwarded to one stream, another rank's output cannot land inside
/// it (`eprintln!` writes a formatted line piece by piece). A closed stderr is ignored.
pub fn stderr_line(line: &str) {
    write_line(std::io::stderr().lock(), line);
}

/// `line` and a newline in one `write_all`, errors ignored.
fn write_line(mut out: impl std::io::Write, line: &str) {
    let mut bytes = Vec::with_capacity(line.len() + 1);
    bytes.extend_from_slice(line.as_bytes());
    bytes.push(b'\n');
    let _ = out.write_all(&bytes);
}

/// Writes `line` and a newline to stdout, ignoring a closed stdout: a run piped into `head`
/// or `less` goes on to its end (Rust programs ignore SIGPIPE, and PETSc's signal handler is
/// off, `-no_signal_handler`: the write fails instead, where `println!` would panic).
pub fn stdout_line(line: &str) {
    write_line(std::io::stdout().lock(), line);
}

/// `println!` through [`stdout_line`]: a closed stdout is ignored.
#[macro_export]
macro_rules! say {
    () => {
        $crate::output::stdout_line("")
    };
    ($($arg:tt)*) => {
        $crate::output::stdout_line(&format!($($arg)*))
    };
}
