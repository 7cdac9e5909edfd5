//! [`MpiDomain`]: the particles of a run split over the ranks of a communicator by recursive
//! coordinate bisection (or in slabs along x), balanced by particle count.
//!
//! The tree of cuts ([`super::bisection`]) is known to every rank, so the owner of a position
//! and the ranks that need its halo copy are found by a walk down the tree without a message.
//! Bisection cuts a long, shallow domain (the tank is 0.6 m by 0.1 m of water, the jet's
//! plate is wide and thin) across its long axis, as slabs do, until its pieces are about
//! square, then both ways: on many ranks a rank's halo stays a thin rim around its box
//! instead of a full column of the domain. On 2 ranks the two make the same single cut for
//! the case files in `cases/` at t = 0 (not always later, nor at every resolution).
//!
//! Each step ([`Domain::migrate_and_build_halo`]):
//! 1. particles that crossed a cut go to their new owner (one all-to-all);
//! 2. the owned counts are gathered; if max/mean passes the threshold (1.1 by default, and
//!    5 % worse than right after the last balance, so that a split that cannot be better,
//!    whole lattice columns on few ranks, is not redone every step) the tree is rebuilt from
//!    the weighted quantiles of a gathered sample of positions ([`super::bisection`]) and the
//!    particles migrate again;
//! 3. the owned particles are sorted by global id, so the storage order (and with it every
//!    neighbour sum) does not depend on the history of the migration;
//! 4. every owned particle within `halo_width` of another rank's non-empty box is sent to it
//!    as a halo copy; copies arrive grouped by source rank, each group in the
//!    source's order. The refreshes resend the same list.

use super::bisection::{AxisRule, Bisection, SplitReport};
mod layout;

use super::exchange::{
    all_gather_counts, all_gather_varcount, broadcast_vec, exchange, exchange_particles,
    gather_to_root, pack_f64, pack_u64, unpack, Plan, RECORD_F64, RECORD_U64,
};
use super::quantiles::{imbalance, regular_sample};
use super::{
    nearest_candidate, owned_sorted_by_id, Candidate, Domain, FailureReport, STRANDED_EXIT_CODE,
};
use crate::particles::{Particles, Vector, DIM};
use crate::petsc::Index;
pub use layout::SavedLayout;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::Serialize;
use std::time::{Duration, Instant};

/// How the particles are laid out before the first step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// Balanced from the start.
    Balanced,
    /// Every particle on rank 0 (a test of the balancing: the first step must fix it).
    AllOnFirstRank,
}

/// Samples per rank for the quantile search: the cuts are exact below this many owned
/// particles per rank. Above it each rank samples every k-th of its particles in (x, y)
/// order, so the x cuts are within `n_owned / SAMPLE` particles of exact and the other axes'
/// cuts and extents are those of an even thinning of the rank's particles.
const SAMPLE: usize = 4096;

/// What the decomposition did over a run, for `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DomainReport {
    /// `recursive coordinate bisection` or `slabs along x`.
    pub decomposition: String,
    pub ranks: usize,
    /// Owned particles per rank at the end, and right after the initial layout.
    pub particles_per_rank: Vec<usize>,
    pub initial_particles_per_rank: Vec<usize>,
    /// Halo copies per rank in the last halo built (a jet's open boundaries drop the halo
    /// at the end of a step, so the particles' own count would read 0 there).
    pub halo_per_rank: Vec<usize>,
    /// The cuts at the end, in the tree's pre-order (axis, position in m).
    pub cuts: Vec<SplitReport>,
    /// max/mean of the owned particles at the end.
    pub imbalance: f64,
    pub rebalance_threshold: f64,
    /// How many times the cuts moved, and at which steps (1-based; at most the first 100).
    pub rebalances: usize,
    pub rebalance_steps: Vec<usize>,
    /// Particles sent to another owner, over all ranks and steps.
    pub migrated_particles: usize,
    /// Wall time in migration and balancing, and in building and refreshing the halo
    /// (seconds, the maximum over ranks).
    pub migration_seconds: f64,
    pub halo_seconds: f64,
}

/// The decomposition over a communicator (see the module docs).
pub struct MpiDomain {
    comm: SimpleCommunicator,
    /// A communicator of its own for [`Domain::any_failure`], whose non-blocking reduction
    /// can then never be matched with a collective call of the particle exchange.
    failure_comm: SimpleCommunicator,
    layout: Bisection,
    /// Whether `layout` is a checkpoint's, not yet rebalanced (it may not follow `rule`).
    layout_from_checkpoint: bool,
    rule: AxisRule,
    /// The halo width of the last layout or halo built: the band in which a cut's crossing
    /// particles are counted ([`Bisection::balanced`]).
    band: f64,
    threshold: f64,
    /// Imbalance right after the last balance.
    settled: f64,
    /// Owned particles per rank after the last migration.
    counts: Vec<usize>,
    halo: Plan,
    steps: usize,
    initial_counts: Vec<usize>,
    rebalance_steps: Vec<usize>,
    rebalances: usize,
    migrated: usize,
    migration_seconds: f64,
    halo_seconds: f64,
}

impl MpiDomain {
    /// A decomposition over a duplicate of `comm` (its messages never meet PETSc's), whose
    /// cuts follow `rule`, with the rebalance threshold max/mean = 1.1.
    pub fn new(comm: &SimpleCommunicator, rule: AxisRule) -> MpiDomain {
        let size = comm.size() as usize;
        MpiDomain {
            comm: comm.duplicate(),
            failure_comm: comm.duplicate(),
            layout: Bisection::all_on_first(size),
            layout_from_checkpoint: false,
            rule,
            band: 0.0,
            threshold: 1.1,
            settled: 1.0,
            counts: vec![0; size],
            halo: Plan::empty(size),
            steps: 0,
            initial_counts: vec![0; size],
            rebalance_steps: Vec::new(),
            rebalances: 0,
            migrated: 0,
            migration_seconds: 0.0,
            halo_seconds: 0.0,
        }
    }

    /// The same with another rebalance threshold (max/mean owned particles).
    pub fn with_threshold(mut self, threshold: f64) -> MpiDomain {
        self.threshold = threshold;
        self
    }

    /// Owned particles over all ranks after the last migration (no message).
    pub fn total_owned(&self) -> usize {
        self.counts.iter().sum()
    }

    fn rank(&self) -> usize {
        self.comm.rank() as usize
    }

    /// Sends the owned particles outside this rank's box to their owners and appends the
    /// ones that arrive (halo dropped). Collective.
    fn migrate(&mut self, particles: &mut Particles) {
        particles.truncate_halo();
        let rank = self.rank();
        let size = self.counts.len();
        let owner: Vec<usize> = particles
            .owned()
            .map(|i| self.layout.owner(&particles.position[i]))
            .collect();
        let mut order: Vec<usize> = particles.owned().filter(|&i| owner[i] != rank).collect();
        order.sort_by_key(|&i| owner[i]);
        let mut send_counts = vec![0; size];
        for &i in &order {
            send_counts[owner[i]] += 1;
        }
        self.migrated += order.len();
        let plan = Plan::exchange_counts(&self.comm, order, send_counts);
        let (doubles, integers) = exchange_particles(&self.comm, &plan, particles);
        particles.retain_owned(|i| owner[i] == rank);
        for k in 0..plan.n_recv() {
            let (r, u, pressure, pnd, kind, id) = unpack(&doubles, &integers, k);
            let i = particles.push(r, u, kind, id);
            particles.pressure[i] = pressure;
            particles.pnd[i] = pnd;
        }
    }

    /// Rebuilds the tree from the global weighted quantiles of a sample of the owned
    /// particles' positions and velocities (each rank's, sorted by position, every k-th).
    /// Collective; every rank computes the same tree from the same gathered sample.
    fn rebalance(&mut self, particles: &Particles) {
        let mut states: Vec<[f64; 2 * DIM]> = particles
            .owned()
            .map(|i| {
                let (r, u) = (particles.position[i], particles.velocity[i]);
                std::array::from_fn(|k| if k < DIM { r[k] } else { u[k - DIM] })
            })
            .collect();
        // (x, y, u, v) order: the sample does not depend on where migration left the
        // particles
        states.sort_by(|a, b| {
            a.iter()
                .zip(b.iter())
                .map(|(p, q)| p.total_cmp(q))
                .find(|order| order.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let (sample, weights) = regular_sample(&states, SAMPLE);
        let numbers: Vec<f64> = sample.iter().flatten().copied().collect();
        let numbers = all_gather_varcount(&self.comm, &numbers);
        let weights = all_gather_varcount(&self.comm, &weights);
        let (points, velocities): (Vec<Vector>, Vec<Vector>) = numbers
            .chunks_exact(2 * DIM)
            .map(|state| {
                let (r, u) = state.split_at(DIM);
                (Vector::from_column_slice(r), Vector::from_column_slice(u))
            })
            .unzip();
        let ranks = self.counts.len();
        self.layout = Bisection::balanced_in_flow(
            &points,
            &velocities,
            &weights,
            ranks,
            self.rule,
            self.band,
        );
        self.layout_from_checkpoint = false;
    }

    /// Sends copies of the owned particles near other ranks' boxes. Collective.
    fn build_halo(&mut self, particles: &mut Particles, width: f64) {
        let rank = self.rank();
        let size = self.counts.len();
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut receivers = Vec::new();
        for i in particles.owned() {
            let point = &particles.position[i];
            self.layout
                .halo_ranks(point, rank, &self.counts, width, &mut receivers);
            pairs.extend(receivers.iter().map(|&r| (r, i)));
        }
        pairs.sort_unstable();
        let mut send_counts = vec![0; size];
        for &(r, _) in &pairs {
            send_counts[r] += 1;
        }
        let order = pairs.into_iter().map(|(_, i)| i).collect();
        self.halo = Plan::exchange_counts(&self.comm, order, send_counts);
        let (doubles, integers) = exchange_particles(&self.comm, &self.halo, particles);
        for k in 0..self.halo.n_recv() {
            let (r, u, pressure, pnd, kind, id) = unpack(&doubles, &integers, k);
            particles.push_halo(r, u, pressure, pnd, kind, id);
        }
    }

    /// Resends `width` values per halo copy, written by `pack`, and hands each received
    /// chunk to `store(halo index, chunk)`.
    fn refresh<T>(
        &self,
        particles: &Particles,
        width: usize,
        pack: impl FnMut(usize, &mut Vec<T>),
        mut store: impl FnMut(usize, &[T]),
    ) where
        T: Equivalence + Copy + Default,
    {
        assert_eq!(
            particles.n_halo(),
            self.halo.n_recv(),
            "the halo changed since migrate_and_build_halo"
        );
        let received = exchange(&self.comm, &self.halo, width, pack);
        for (k, chunk) in received.chunks_exact(width).enumerate() {
            store(particles.n_owned + k, chunk);
        }
    }

    /// What the decomposition did (collective: gathers from every rank).
    pub fn report(&self, particles: &Particles) -> DomainReport {
        let max = |v: f64| self.max(v);
        DomainReport {
            decomposition: if self.layout_from_checkpoint {
                format!("{} (the checkpoint's cuts, kept)", self.rule.describe())
            } else {
                self.rule.describe().to_string()
            },
            ranks: self.counts.len(),
            particles_per_rank: all_gather_counts(&self.comm, particles.n_owned),
            initial_particles_per_rank: self.initial_counts.clone(),
            halo_per_rank: all_gather_counts(&self.comm, self.halo.n_recv()),
            cuts: self.layout.report(),
            imbalance: imbalance(&all_gather_counts(&self.comm, particles.n_owned)),
            rebalance_threshold: self.threshold,
            rebalances: self.rebalances,
            rebalance_steps: self.rebalance_steps.clone(),
            migrated_particles: self.sum(self.migrated as f64) as usize,
            migration_seconds: max(self.migration_seconds),
            halo_seconds: max(self.halo_seconds),
        }
    }
}

/// Sorts the owned particles (no halo present) by global id, if they are not already.
fn sort_owned_by_id(particles: &mut Particles) {
    debug_assert_eq!(particles.n_halo(), 0);
    if !particles.global_id.is_sorted() {
        *particles = owned_sorted_by_id(particles);
    }
}

impl Domain for MpiDomain {
    fn migrate_and_build_halo(&mut self, particles: &mut Particles, halo_width: f64) {
        let start = Instant::now();
        self.steps += 1;
        self.band = halo_width;
        self.migrate(particles);
        self.counts = all_gather_counts(&self.comm, particles.n_owned);
        let now = imbalance(&self.counts);
        if now > self.threshold && now > 1.05 * self.settled {
            self.rebalance(particles);
            self.migrate(particles);
            self.counts = all_gather_counts(&self.comm, particles.n_owned);
            self.settled = imbalance(&self.counts);
            self.rebalances += 1;
            if self.rebalance_steps.len() < 100 {
                self.rebalance_steps.push(self.steps);
            }
        }
        sort_owned_by_id(particles);
        let migrated = Instant::now();
        self.migration_seconds += (migrated - start).as_secs_f64();
        self.build_halo(particles, halo_width);
        self.halo_seconds += migrated.elapsed().as_secs_f64();
    }

    fn refresh_halo_motion(&mut self, particles: &mut Particles) {
        let start = Instant::now();
        let mut received = Vec::with_capacity(particles.n_halo());
        self.refresh(
            particles,
            2 * DIM,
            |i, out| {
                out.extend(particles.position[i].iter());
                out.extend(particles.velocity[i].iter());
            },
            |k, chunk: &[f64]| received.push((k, chunk.to_vec())),
        );
        for (k, chunk) in received {
            particles.position[k] = Vector::from_column_slice(&chunk[..DIM]);
            particles.velocity[k] = Vector::from_column_slice(&chunk[DIM..]);
        }
        self.halo_seconds += start.elapsed().as_secs_f64();
    }

    fn refresh_halo_f64(&mut self, particles: &Particles, values: &mut [f64]) {
        let start = Instant::now();
        let mut received = Vec::with_capacity(particles.n_halo());
        self.refresh(
            particles,
            1,
            |i, out| out.push(values[i]),
            |k, chunk: &[f64]| received.push((k, chunk[0])),
        );
        for (k, value) in received {
            values[k] = value;
        }
        self.halo_seconds += start.elapsed().as_secs_f64();
    }

    fn refresh_halo_rows(&mut self, particles: &Particles, rows: &mut [Option<Index>]) {
        let start = Instant::now();
        let mut received = Vec::with_capacity(particles.n_halo());
        self.refresh(
            particles,
            1,
            |i, out| out.push(rows[i].map_or(-1i64, i64::from)),
            |k, chunk: &[i64]| received.push((k, chunk[0])),
        );
        for (k, row) in received {
            rows[k] = (row >= 0).then(|| Index::try_from(row).expect("row fits an Index"));
        }
        self.halo_seconds += start.elapsed().as_secs_f64();
    }

    fn row_offset(&self, local_rows: usize) -> usize {
        all_gather_counts(&self.comm, local_rows)[..self.rank()]
            .iter()
            .sum()
    }

    fn max(&self, value: f64) -> f64 {
        let mut result = 0.0;
        self.comm
            .all_reduce_into(&value, &mut result, SystemOperation::max());
        result
    }

    fn sum(&self, value: f64) -> f64 {
        let mut result = 0.0;
        self.comm
            .all_reduce_into(&value, &mut result, SystemOperation::sum());
        result
    }

    fn sum_each(&self, values: &mut [f64]) {
        let local = values.to_vec();
        self.comm
            .all_reduce_into(&local[..], values, SystemOperation::sum());
    }

    fn ranks(&self) -> usize {
        self.counts.len()
    }

    /// A non-blocking max-reduction of the failure flags (`MPI_Iallreduce`; every rank uses
    /// the non-blocking form, which does not match a blocking one). A rank without a failure
    /// waits for it to complete; a rank with one tests it every millisecond until `patience`
    /// has passed, then aborts the job (`MPI_Abort` ends every rank, those waiting in a
    /// collective call included). The request is never left incomplete: the abort comes
    /// first.
    fn any_failure(&self, failure: Option<&str>, patience: Duration) -> bool {
        let mine = i32::from(failure.is_some());
        let mut any = 0i32;
        mpi::request::scope(|scope| {
            let mut request = self.failure_comm.immediate_all_reduce_into(
                scope,
                &mine,
                &mut any,
                SystemOperation::max(),
            );
            let Some(message) = failure else {
                request.wait();
                return;
            };
            let started = Instant::now();
            loop {
                match request.test() {
                    Ok(_) => return,
                    Err(pending) => request = pending,
                }
                if started.elapsed() >= patience {
                    // not eprintln!: a closed stderr must not panic here, with the request
                    // still pending, before the abort; and one write, so the line stays whole
                    crate::output::stderr_line(&format!(
                        "error (rank {}): {message}; the other ranks did not reach the end of \
                         this step within {} s (--peer-timeout): they are presumably waiting \
                         for this rank in a collective call it has left; aborting the MPI job \
                         (exit {STRANDED_EXIT_CODE})",
                        self.rank(),
                        patience.as_secs_f64()
                    ));
                    self.failure_comm.abort(STRANDED_EXIT_CODE);
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        });
        any > 0
    }

    /// Over the failure check's communicator: the lowest failed rank (min-reduction), the
    /// missing dumps (sum), then that rank's message (two broadcasts: length, bytes).
    fn failure_report(&self, local: Option<&str>, dump_written: bool) -> FailureReport {
        let size = self.counts.len();
        let mine = if local.is_some() { self.rank() } else { size };
        let mut first = size;
        self.failure_comm
            .all_reduce_into(&mine, &mut first, SystemOperation::min());
        let mut missing_dumps = 0usize;
        self.failure_comm.all_reduce_into(
            &usize::from(!dump_written),
            &mut missing_dumps,
            SystemOperation::sum(),
        );
        let mut bytes = Vec::new();
        if first < size {
            bytes = local.map(|m| m.as_bytes().to_vec()).unwrap_or_default();
            broadcast_vec(&self.failure_comm, first as i32, &mut bytes);
        }
        FailureReport {
            rank: first.min(size - 1),
            reason: String::from_utf8_lossy(&bytes).into_owned(),
            missing_dumps,
        }
    }

    fn owns_point(&self, point: &Vector) -> bool {
        self.layout.owner(point) == self.rank()
    }

    fn nearest(&self, local: Option<Candidate>) -> Option<Candidate> {
        let size = self.counts.len();
        let mine = local.map_or([0.0, 0.0, 0.0], |c| [1.0, c.distance, c.value]);
        let mut all = vec![0.0; 3 * size];
        self.comm.all_gather_into(&mine[..], &mut all[..]);
        let mut ids = vec![0u64; size];
        self.comm
            .all_gather_into(&local.map_or(0, |c| c.global_id), &mut ids[..]);
        nearest_candidate(
            all.chunks_exact(3)
                .zip(ids)
                .filter(|(c, _)| c[0] > 0.5)
                .map(|(c, global_id)| Candidate {
                    distance: c[1],
                    global_id,
                    value: c[2],
                }),
        )
    }

    fn gather_owned(&self, particles: &Particles) -> Option<Particles> {
        let counts = all_gather_counts(&self.comm, particles.n_owned);
        let (mut doubles, mut integers) = (Vec::new(), Vec::new());
        for i in particles.owned() {
            pack_f64(particles, i, &mut doubles);
            pack_u64(particles, i, &mut integers);
        }
        let doubles = gather_to_root(&self.comm, &doubles, &counts, RECORD_F64);
        let integers = gather_to_root(&self.comm, &integers, &counts, RECORD_U64);
        let (doubles, integers) = (doubles?, integers?);
        let total = counts.iter().sum();
        let mut all = Particles::with_capacity(total);
        for k in 0..total {
            let (r, u, pressure, pnd, kind, id) = unpack(&doubles, &integers, k);
            let i = all.push(r, u, kind, id);
            all.pressure[i] = pressure;
            all.pnd[i] = pnd;
        }
        Some(owned_sorted_by_id(&all))
    }
}
