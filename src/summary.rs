//! `summary.json`: what a run did and found, written once, by rank 0, at the end.

use crate::petsc::SolveReport;
use crate::timing::PhaseTimes;
use serde::Serialize;
use std::path::Path;

/// Minimum, median and maximum of the KSP iterations over a run's solves.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationStats {
    pub solves: usize,
    pub min: i32,
    pub median: f64,
    pub max: i32,
    pub total: i64,
}

impl IterationStats {
    /// Statistics of `iterations` (all zero for no solve).
    pub fn from_iterations(iterations: &[i32]) -> IterationStats {
        if iterations.is_empty() {
            return IterationStats {
                solves: 0,
                min: 0,
                median: 0.0,
                max: 0,
                total: 0,
            };
        }
        let mut sorted = iterations.to_vec();
        sorted.sort_unstable();
        let n = sorted.len();
        let median = if n % 2 == 1 {
            f64::from(sorted[n / 2])
        } else {
            0.5 * (f64::from(sorted[n / 2 - 1]) + f64::from(sorted[n / 2]))
        };
        IterationStats {
            solves: n,
            min: sorted[0],
            median,
            max: sorted[n - 1],
            total: sorted.iter().map(|&i| i64::from(i)).sum(),
        }
    }
}

/// The pressure (or Poisson) solver as it actually ran, after the options were read.
#[derive(Clone, Debug, Serialize)]
pub struct SolverSummary {
    pub options_prefix: String,
    pub ksp_type: String,
    pub pc_type: String,
    pub rtol: f64,
    pub iterations: IterationStats,
    /// How many times the preconditioner was built (fewer than the solves when reused).
    pub preconditioner_builds: usize,
    pub last_solve: Option<SolveReport>,
}

/// What ran, where and when: enough to tell two runs' builds, libraries and inputs apart
/// and to run the case again (its file as run is copied beside the results).
#[derive(Clone, Debug, Serialize)]
pub struct Provenance {
    /// When rank 0 started the run, UTC, RFC 3339 to the second.
    pub started_utc: String,
    /// Rank 0's command line, as the shell handed it over (mpirun gives every rank the same).
    pub command_line: Vec<String>,
    pub executable: String,
    /// FNV-1a hash of the executable's bytes, as a checkpoint records it: any rebuild that
    /// changes the binary changes it (no git needed).
    pub executable_hash: String,
    /// The MPI processor names of the ranks, each once, in the order of their first rank.
    pub hosts: Vec<String>,
    /// `MPI_Get_library_version`, first line.
    pub mpi_library: String,
    /// `PetscGetVersion`.
    pub petsc: String,
    /// The hypre of PETSc's build.
    pub hypre: String,
    /// The copy of the case file in the output directory, byte for byte as it was read.
    pub case_copy: String,
}

/// The content of `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// `complete` for a run that reached its end; interrupted or failed runs say so.
    pub status: String,
    pub chlmps_version: String,
    pub provenance: Provenance,
    pub case_name: String,
    pub case_file: String,
    /// The discretisation, e.g. `MPS-HS-CHL-ECS-GC` or `5-point finite differences`.
    pub scheme: String,
    pub ranks: usize,
    pub steps: usize,
    pub simulated_time: f64,
    pub wall_time_total: f64,
    pub wall_time_phases: PhaseTimes,
    pub solver: SolverSummary,
    /// The case's result figures (errors against exact solutions, probe statistics).
    pub results: serde_json::Value,
    /// Options in PETSc's database that nothing read in the whole run (misspelt, or not used
    /// by the solver that ran), as `-name`.
    pub petsc_options_unused: Vec<String>,
}

impl Summary {
    /// Writes `dir/summary.json` through a temporary file and a rename, so that a reader never
    /// sees a torn file.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| std::io::Error::other(format!("cannot serialise the summary: {e}")))?;
        let temporary = dir.join("summary.json.tmp");
        std::fs::write(&temporary, text + "\n")?;
        std::fs::rename(&temporary, dir.join("summary.json"))
    }
}

#[cfg(test)]
mod tests {
    use super::IterationStats;

    #[test]
    fn iteration_statistics() {
        let stats = IterationStats::from_iterations(&[7, 3, 5, 9]);
        assert_eq!(
            (stats.min, stats.max, stats.solves, stats.total),
            (3, 9, 4, 24)
        );
        assert_eq!(stats.median, 6.0);
        assert_eq!(IterationStats::from_iterations(&[4, 1, 8]).median, 4.0);
    }
}
