//! What a run records of itself for whoever reads its results later: `summary.json`'s
//! `provenance` (build, libraries, hosts, command line, start time) and the case file as run,
//! copied byte for byte into the output directory (`case-as-run.toml`), so that a directory of
//! results says how to make it again even after the case file has been edited.

use super::Failure;
use crate::checkpoint::BuildIdentity;
use crate::domain::exchange::all_gather_varcount;
use crate::petsc::Petsc;
use crate::summary::Provenance;
use mpi::topology::SimpleCommunicator;
use std::path::Path;
use std::time::SystemTime;

/// The copy of the case file in the output directory. Not `case.toml`: a file of the user's
/// by that name in the output directory must not be overwritten.
pub const CASE_COPY: &str = "case-as-run.toml";

/// The start of a run, taken before anything else (rank 0's clock and command line).
pub struct RunStart {
    started_utc: String,
    command_line: Vec<String>,
}

impl RunStart {
    pub fn now() -> RunStart {
        RunStart {
            started_utc: humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
            command_line: std::env::args().collect(),
        }
    }

    /// The provenance of this run. Collective (the ranks' host names are gathered), so every
    /// rank calls it at the same point.
    pub fn provenance(
        self,
        world: &SimpleCommunicator,
        petsc: &Petsc,
    ) -> Result<Provenance, Failure> {
        let (petsc_version, hypre) = petsc.library_versions()?;
        let executable = std::env::current_exe()
            .map(|path| path.display().to_string())
            .unwrap_or_else(|_| "?".to_string());
        Ok(Provenance {
            started_utc: self.started_utc,
            command_line: self.command_line,
            executable,
            executable_hash: format!("{:016x}", BuildIdentity::current().executable_hash),
            hosts: hosts(world),
            mpi_library: mpi::environment::library_version()
                .map(|text| {
                    let first = text.lines().next().unwrap_or("");
                    first
                        .trim_matches(|c: char| c == '\0' || c.is_whitespace())
                        .to_string()
                })
                .unwrap_or_else(|_| "?".to_string()),
            petsc: petsc_version,
            hypre,
            case_copy: CASE_COPY.to_string(),
        })
    }
}

/// Every rank's MPI processor name, each once, in the order of the first rank on it.
fn hosts(world: &SimpleCommunicator) -> Vec<String> {
    let mut name = mpi::environment::processor_name().unwrap_or_else(|_| "?".to_string());
    name.retain(|c| c != '\n');
    name.push('\n');
    let all = all_gather_varcount(world, name.as_bytes());
    let mut hosts: Vec<String> = Vec::new();
    for host in String::from_utf8_lossy(&all).lines() {
        if !hosts.iter().any(|known| known == host) {
            hosts.push(host.to_string());
        }
    }
    hosts
}

/// Writes `text`, the case file as it was read, to `out_dir/case-as-run.toml` (through a
/// temporary file and a rename: a rerun from that copy into the same directory rewrites it
/// with its own bytes).
pub fn write_case_copy(out_dir: &Path, text: &str) -> Result<(), Failure> {
    let path = out_dir.join(CASE_COPY);
    let temporary = out_dir.join(format!("{CASE_COPY}.tmp"));
    std::fs::write(&temporary, text)
        .and_then(|()| std::fs::rename(&temporary, &path))
        .map_err(|e| {
            Failure::Io(format!(
                "{}: cannot write the case's copy: {e}",
                path.display()
            ))
        })
}
