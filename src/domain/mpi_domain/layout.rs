//! How an [`MpiDomain`] lays the particles out at the start of a run: balanced afresh, or
//! in the cuts of the checkpoint it restarts from.

use super::{all_gather_counts, imbalance, sort_owned_by_id, MpiDomain, Plan, Start};
use crate::domain::bisection::Bisection;
use crate::domain::exchange::broadcast_vec;
use crate::particles::Particles;

/// A checkpoint's decomposition ([`MpiDomain::lay_out`]).
pub struct SavedLayout<'a> {
    /// The checkpoint file (for messages).
    pub file: &'a str,
    /// The rank count that wrote it.
    pub ranks: usize,
    /// Its cuts ([`Bisection::encode`]) and the imbalance right after its last balance.
    pub cuts: &'a [f64],
    pub settled: f64,
}

impl MpiDomain {
    /// Sends each rank its share of `particles`, which rank 0 alone holds (all owned, no
    /// halo; the other ranks' stores empty): rank 0 computes balanced cuts from them for a
    /// halo of `halo_width` (the cuts keep it small) and broadcasts the tree, or, under
    /// [`Start::AllOnFirstRank`], everything stays on rank 0; each particle goes to its owner
    /// as in a migration, and each rank holds its share sorted by global id. (Until
    /// 2026-12-21 every rank built the whole state and kept its share of the same tree: the
    /// shares, and so the runs, are the same bit for bit.) Collective.
    pub fn distribute_from_first(
        &mut self,
        particles: &mut Particles,
        start: Start,
        halo_width: f64,
    ) {
        let size = self.counts.len();
        self.band = halo_width;
        self.layout = match start {
            Start::Balanced => {
                let mut cuts = if self.rank() == 0 {
                    self.balanced_layout(particles).encode()
                } else {
                    Vec::new()
                };
                broadcast_vec(&self.comm, 0, &mut cuts);
                Bisection::decode(size, &cuts).expect("rank 0's tree decodes on every rank")
            }
            Start::AllOnFirstRank => Bisection::all_on_first(size),
        };
        self.scatter_from_first(particles);
        self.settle(start);
    }

    /// Sends every particle of rank 0 (the other ranks' stores empty) to its owner in this
    /// domain's layout, as in a migration; each rank's share becomes the start
    /// ([`MpiDomain::take_shares`]). Collective.
    fn scatter_from_first(&mut self, particles: &mut Particles) {
        assert!(
            self.rank() == 0 || particles.is_empty(),
            "only rank 0 holds the particles before they are distributed"
        );
        // the scatter is the start, not a migration of the run: the report does not count it
        let migrated = self.migrated;
        self.migrate(particles);
        self.migrated = migrated;
        self.take_shares(particles);
    }

    /// The balanced cuts of `particles` (all owned) for this domain's ranks, rule and band.
    fn balanced_layout(&self, particles: &Particles) -> Bisection {
        let points = &particles.position[..particles.n_owned];
        let velocities = &particles.velocity[..particles.n_owned];
        let weights = vec![1; points.len()];
        let ranks = self.counts.len();
        Bisection::balanced_in_flow(points, velocities, &weights, ranks, self.rule, self.band)
    }

    /// The imbalance a fresh start settles at: the measured one for balanced cuts, 1 for the
    /// imbalanced test start.
    fn settle(&mut self, start: Start) {
        self.settled = if start == Start::Balanced {
            imbalance(&self.counts)
        } else {
            1.0
        };
    }

    /// Sends each rank its share of `particles`, which rank 0 alone holds (all owned; the
    /// other ranks' stores empty), as rank 0 built them or read them from a checkpoint: in
    /// the `saved` layout of a checkpoint written on this rank count, so that a restart
    /// decomposes as the run did and continues bit for bit (whatever the rule; the next
    /// rebalance follows it), otherwise balanced as `start` says, for a halo of
    /// `halo_width` ([`MpiDomain::distribute_from_first`]). Collective. Err (naming the
    /// checkpoint) if a layout for this rank count is not a tree of cuts.
    pub fn lay_out(
        &mut self,
        particles: &mut Particles,
        saved: Option<SavedLayout>,
        start: Start,
        halo_width: f64,
    ) -> Result<(), String> {
        match saved {
            Some(saved) if saved.ranks == self.counts.len() => {
                let layout = Bisection::decode(saved.ranks, saved.cuts).ok_or_else(|| {
                    format!(
                        "{}: its decomposition ({} numbers) is not a tree of cuts for its {} \
                         ranks",
                        saved.file,
                        saved.cuts.len(),
                        saved.ranks
                    )
                })?;
                self.resume(particles, layout, saved.settled);
            }
            _ => self.distribute_from_first(particles, start, halo_width),
        }
        Ok(())
    }

    /// This rank's share in `particles` (all owned, no halo) becomes the start: sorted by
    /// global id, with the counts of every rank and no halo yet. Collective.
    fn take_shares(&mut self, particles: &mut Particles) {
        sort_owned_by_id(particles);
        self.counts = all_gather_counts(&self.comm, particles.n_owned);
        self.initial_counts = self.counts.clone();
        self.halo = Plan::empty(self.counts.len());
    }

    /// The cuts ([`Bisection::encode`]) and the imbalance right after the last balance (for
    /// a checkpoint).
    pub fn layout(&self) -> (Vec<f64>, f64) {
        (self.layout.encode(), self.settled)
    }

    /// Sends each rank its share of `particles` (all on rank 0, as read from a checkpoint)
    /// in `layout`, with `settled` the imbalance after the last balance, so that a restart on
    /// the same rank count decomposes as the run did. Each rank then holds its particles
    /// sorted by global id, as the run that wrote the checkpoint did after its last step.
    /// Collective.
    fn resume(&mut self, particles: &mut Particles, layout: Bisection, settled: f64) {
        assert_eq!(
            layout.ranks(),
            self.counts.len(),
            "a layout for another rank count"
        );
        self.layout = layout;
        self.scatter_from_first(particles);
        // (on 1 rank there are no cuts to keep)
        self.layout_from_checkpoint = self.counts.len() > 1;
        self.settled = settled;
    }
}
