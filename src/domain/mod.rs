//! The decomposition of the particles over ranks: the only module that moves particles
//! between ranks. Physics code sees a [`Domain`]: owned particles first, halo copies after
//! them, refreshed when a stage needs them, and global reductions; it never calls MPI.
//!
//! [`SingleRank`] is the decomposition of a one-rank run (no halo, reductions are the local
//! values). [`MpiDomain`] splits the particles over the ranks of a communicator by recursive
//! coordinate bisection ([`bisection`], [`quantiles`]) and moves them with all-to-all
//! messages ([`exchange`]); on one rank it does exactly what [`SingleRank`] does (and sorts
//! the owned particles by global id).

pub mod bisection;
pub mod exchange;
mod mpi_domain;
pub mod quantiles;
#[cfg(test)]
mod tests_bisection;

pub use bisection::{AxisRule, Bisection};
pub use mpi_domain::{DomainReport, MpiDomain, SavedLayout, Start};

use crate::particles::{Particles, Vector};
use crate::petsc::Index;

/// One rank's best answer to a probe: the distance of the particle it found, its global id
/// and the sampled value. The global answer is the nearest, ties to the lowest global id, so
/// that it does not depend on where particles are stored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub distance: f64,
    pub global_id: u64,
    pub value: f64,
}

/// The nearest of `candidates` (ties: lowest global id).
pub fn nearest_candidate(candidates: impl IntoIterator<Item = Candidate>) -> Option<Candidate> {
    candidates.into_iter().min_by(|a, b| {
        a.distance
            .total_cmp(&b.distance)
            .then(a.global_id.cmp(&b.global_id))
    })
}

/// The owned particles `0..n_owned` of `particles`, sorted by global id, without halo.
pub fn owned_sorted_by_id(particles: &Particles) -> Particles {
    let mut order: Vec<usize> = particles.owned().collect();
    order.sort_by_key(|&i| particles.global_id[i]);
    let mut sorted = Particles::with_capacity(order.len());
    for i in order {
        let k = sorted.push(
            particles.position[i],
            particles.velocity[i],
            particles.kind[i],
            particles.global_id[i],
        );
        sorted.pressure[k] = particles.pressure[i];
        sorted.pnd[k] = particles.pnd[i];
    }
    sorted
}

/// The exit code of a job aborted by [`Domain::any_failure`]: that of a diverged run (the
/// failures it meets are a step's), which `chlmps run` takes from here.
pub const STRANDED_EXIT_CODE: i32 = 4;

/// [`Domain::failure_report`]: the failure every rank reports.
#[derive(Clone, Debug, PartialEq)]
pub struct FailureReport {
    /// The lowest rank that failed.
    pub rank: usize,
    /// Its failure.
    pub reason: String,
    /// Ranks whose particle dump could not be written.
    pub missing_dumps: usize,
}

/// What the physics needs of the decomposition.
pub trait Domain {
    /// Moves particles to their owners and rebuilds the halo copies (positions, velocities,
    /// kind, global id, pressure, PND) of every particle within `halo_width` of this rank's
    /// subdomain. Called once per step, at its start; the owned particles may be reordered.
    fn migrate_and_build_halo(&mut self, particles: &mut Particles, halo_width: f64);
    /// Refreshes the positions and velocities of the halo copies built by the last
    /// [`Domain::migrate_and_build_halo`], in the same order (mid-step, after the explicit
    /// update). Owned particles keep their order.
    fn refresh_halo_motion(&mut self, particles: &mut Particles);
    /// Refreshes the halo entries `particles.len() - n_owned ..` of a per-particle array
    /// whose owned entries are up to date.
    fn refresh_halo_f64(&mut self, particles: &Particles, values: &mut [f64]);
    /// Refreshes the halo entries of a per-particle global-row array.
    fn refresh_halo_rows(&mut self, particles: &Particles, rows: &mut [Option<Index>]);
    /// The first global row of this rank when it owns `local_rows` rows (exclusive scan).
    fn row_offset(&self, local_rows: usize) -> usize;
    /// Global maximum.
    fn max(&self, value: f64) -> f64;
    /// Global sum.
    fn sum(&self, value: f64) -> f64;
    /// Element-wise global sum of `values` (the same length on every rank), in place.
    fn sum_each(&self, values: &mut [f64]);
    /// Whether any rank says yes.
    fn any(&self, flag: bool) -> bool {
        self.max(if flag { 1.0 } else { 0.0 }) > 0.5
    }
    /// Whether any rank has failed this step: a collective call that every rank makes at the
    /// same point of each step, `failure` being this rank's own, the whole message it would
    /// report. A failure raised on one rank alone (a PETSc error inside a collective
    /// operation, a neighbour search refusing a position) leaves the others waiting in a
    /// collective call this rank has left, where they would wait for ever: so a rank with a
    /// failure waits for the others at most `patience`, then prints its failure, says that
    /// the other ranks did not come, and aborts the MPI job with [`STRANDED_EXIT_CODE`]
    /// (it does not return). A rank without one waits as long as it takes: either its peers
    /// come, or the abort ends it. (This default, for decompositions without peers, is the
    /// plain reduction.)
    fn any_failure(&self, failure: Option<&str>, _patience: std::time::Duration) -> bool {
        self.any(failure.is_some())
    }
    /// After [`Domain::any_failure`] said yes, on every rank (collective, over the same
    /// communicator as that check, whose order of calls a failed step cannot have upset): the
    /// lowest rank with a failure, its message, and how many ranks could not write their
    /// dump.
    fn failure_report(&self, local: Option<&str>, dump_written: bool) -> FailureReport {
        FailureReport {
            rank: 0,
            reason: local.unwrap_or_default().to_owned(),
            missing_dumps: usize::from(!dump_written),
        }
    }
    /// The number of ranks.
    fn ranks(&self) -> usize;
    /// Whether this rank evaluates the point-wise fits of a probe at `point` (over its owned
    /// and halo particles): exactly one rank says yes for any point.
    fn owns_point(&self, _point: &Vector) -> bool {
        true
    }
    /// The global [`nearest_candidate`] of every rank's `local` one, on every rank.
    fn nearest(&self, local: Option<Candidate>) -> Option<Candidate> {
        local
    }
    /// Every rank's owned particles, sorted by global id, on rank 0 (`None` elsewhere).
    fn gather_owned(&self, particles: &Particles) -> Option<Particles> {
        Some(owned_sorted_by_id(particles))
    }
}

/// A one-rank run: every particle is owned.
#[derive(Default)]
pub struct SingleRank;

impl Domain for SingleRank {
    fn migrate_and_build_halo(&mut self, particles: &mut Particles, _halo_width: f64) {
        particles.truncate_halo();
    }
    fn refresh_halo_motion(&mut self, _particles: &mut Particles) {}
    fn refresh_halo_f64(&mut self, _particles: &Particles, _values: &mut [f64]) {}
    fn refresh_halo_rows(&mut self, _particles: &Particles, _rows: &mut [Option<Index>]) {}
    fn row_offset(&self, _local_rows: usize) -> usize {
        0
    }
    fn max(&self, value: f64) -> f64 {
        value
    }
    fn sum(&self, value: f64) -> f64 {
        value
    }
    fn sum_each(&self, _values: &mut [f64]) {}
    fn ranks(&self) -> usize {
        1
    }
}
