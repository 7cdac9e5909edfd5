//! A state dump: every owned particle as a CSV row, written when a run fails so that the
//! state that failed can be looked at, and the same format for the final state of a run.

use crate::particles::Particles;
use mpi::topology::SimpleCommunicator;
use mpi::traits::Communicator;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `dir/dump-step-STEP-rank-RANK.csv` and returns its path.
pub fn write_dump(
    dir: &Path,
    step: usize,
    rank: i32,
    particles: &Particles,
) -> std::io::Result<PathBuf> {
    let path = dir.join(format!("dump-step-{step}-rank-{rank}.csv"));
    write_particles_csv(&path, particles)?;
    Ok(path)
}

/// Writes the owned particles of `particles` to `path` as CSV (`global_id,kind,x,y,u,v,
/// pressure,pnd`), numbers in Rust's shortest round-trip form, so that the file holds the
/// state exactly.
pub fn write_particles_csv(path: &Path, particles: &Particles) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(file, "global_id,kind,x,y,u,v,pressure,pnd")?;
    for i in 0..particles.n_owned {
        let (r, u) = (particles.position[i], particles.velocity[i]);
        writeln!(
            file,
            "{},{:?},{:e},{:e},{:e},{:e},{:e},{:e}",
            particles.global_id[i],
            particles.kind[i],
            r.x,
            r.y,
            u.x,
            u.y,
            particles.pressure[i],
            particles.pnd[i]
        )?;
    }
    file.flush()
}

/// Diagnostics: `CHLMPS_DUMP_INTERVAL=SECONDS` (simulated time, > 0; rank 0's environment,
/// [`crate::first_rank::var`]) dumps every rank's particles that often during a flow run. A
/// value that is not such a number is warned about (by rank 0) and ignored. Collective.
pub fn interval_from_env(comm: &SimpleCommunicator) -> Option<f64> {
    let warn = comm.rank() == 0;
    let text = crate::first_rank::var(comm, "CHLMPS_DUMP_INTERVAL")?;
    let interval = text
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|v| *v > 0.0 && v.is_finite());
    if interval.is_none() && warn {
        crate::output::stderr_line(&format!(
            "warning: CHLMPS_DUMP_INTERVAL={text:?} is not a number of seconds above 0; no dumps"
        ));
    }
    interval
}
