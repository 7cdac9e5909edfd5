//! The message layer of [`super::MpiDomain`]: variable-count all-to-all exchanges of flat
//! records, and the packing of particles into them.
//!
//! A particle travels as `RECORD_F64` doubles (position, velocity, pressure, PND) and
//! `RECORD_U64` integers (global id, kind). Every exchange is one `MPI_Alltoallv` (plus one
//! `MPI_Alltoall` of the counts when they are not known yet): collective, so a rank with
//! nothing to send or receive takes part with zero counts and nobody waits on anybody.

use crate::particles::{ParticleKind, Particles, Vector, DIM};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;

/// Doubles per particle: position, velocity, pressure, PND.
pub const RECORD_F64: usize = 2 * DIM + 2;
/// Integers per particle: global id, kind.
pub const RECORD_U64: usize = 2;

/// Who gets which records: `order` lists local indices grouped by destination rank,
/// `send_counts[r]` of them for rank r, and `recv_counts[r]` records come from rank r.
#[derive(Clone, Debug)]
pub struct Plan {
    pub order: Vec<usize>,
    pub send_counts: Vec<usize>,
    pub recv_counts: Vec<usize>,
}

impl Plan {
    /// Nothing to or from any of `ranks` ranks.
    pub fn empty(ranks: usize) -> Plan {
        Plan {
            order: Vec::new(),
            send_counts: vec![0; ranks],
            recv_counts: vec![0; ranks],
        }
    }

    /// A plan from the destinations of `order` (grouped by rank, `counts[r]` each), with the
    /// receive counts learnt from the other ranks (one all-to-all).
    pub fn exchange_counts(
        comm: &SimpleCommunicator,
        order: Vec<usize>,
        send_counts: Vec<usize>,
    ) -> Plan {
        let send: Vec<Count> = send_counts.iter().map(|&c| to_count(c)).collect();
        let mut recv: Vec<Count> = vec![0; send.len()];
        comm.all_to_all_into(&send[..], &mut recv[..]);
        Plan {
            order,
            send_counts,
            recv_counts: recv.iter().map(|&c| c as usize).collect(),
        }
    }

    /// Records this rank receives.
    pub fn n_recv(&self) -> usize {
        self.recv_counts.iter().sum()
    }
}

fn to_count(value: usize) -> Count {
    Count::try_from(value).expect("message larger than an MPI count")
}

fn displacements(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let start = *acc;
            *acc += c;
            Some(start)
        })
        .collect()
}

/// Sends `width` values per entry of `plan.order`, written by `pack(index, out)`, and returns
/// the received values, grouped by source rank in increasing rank order.
pub fn exchange<T>(
    comm: &SimpleCommunicator,
    plan: &Plan,
    width: usize,
    mut pack: impl FnMut(usize, &mut Vec<T>),
) -> Vec<T>
where
    T: Equivalence + Copy + Default,
{
    let mut send = Vec::with_capacity(plan.order.len() * width);
    for &i in &plan.order {
        pack(i, &mut send);
    }
    debug_assert_eq!(send.len(), plan.order.len() * width);
    let send_counts: Vec<Count> = plan
        .send_counts
        .iter()
        .map(|&c| to_count(c * width))
        .collect();
    let recv_counts: Vec<Count> = plan
        .recv_counts
        .iter()
        .map(|&c| to_count(c * width))
        .collect();
    let (send_displs, recv_displs) = (displacements(&send_counts), displacements(&recv_counts));
    let mut recv = vec![T::default(); plan.n_recv() * width];
    {
        let send_part = Partition::new(&send[..], &send_counts[..], &send_displs[..]);
        let mut recv_part = PartitionMut::new(&mut recv[..], &recv_counts[..], &recv_displs[..]);
        comm.all_to_all_varcount_into(&send_part, &mut recv_part);
    }
    recv
}

/// Every rank's `values`, concatenated in rank order (all-gather of the counts, then of the
/// values).
pub fn all_gather_varcount<T>(comm: &SimpleCommunicator, values: &[T]) -> Vec<T>
where
    T: Equivalence + Copy + Default,
{
    let counts = all_gather_counts(comm, values.len());
    let counts: Vec<Count> = counts.into_iter().map(to_count).collect();
    let displs = displacements(&counts);
    let total = counts.iter().map(|&c| c as usize).sum();
    let mut all = vec![T::default(); total];
    {
        let mut part = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
        comm.all_gather_varcount_into(values, &mut part);
    }
    all
}

/// Rank `root`'s `values` on every rank, whatever length the others' had (the length
/// first, then the values). Collective.
pub fn broadcast_vec<T>(comm: &SimpleCommunicator, root: i32, values: &mut Vec<T>)
where
    T: Equivalence + Copy + Default,
{
    let root = comm.process_at_rank(root);
    let mut length = values.len() as u64;
    root.broadcast_into(&mut length);
    values.resize(length as usize, T::default());
    root.broadcast_into(&mut values[..]);
}

/// Gathers every rank's `values` (`counts[r]` records of `width` values from rank r) to
/// rank 0, in rank order; `None` on the other ranks.
pub fn gather_to_root<T>(
    comm: &SimpleCommunicator,
    values: &[T],
    counts: &[usize],
    width: usize,
) -> Option<Vec<T>>
where
    T: Equivalence + Copy + Default,
{
    let root = comm.process_at_rank(0);
    if comm.rank() != 0 {
        root.gather_varcount_into(values);
        return None;
    }
    let counts: Vec<Count> = counts.iter().map(|&c| to_count(c * width)).collect();
    let displs = displacements(&counts);
    let mut all = vec![T::default(); counts.iter().map(|&c| c as usize).sum()];
    {
        let mut part = PartitionMut::new(&mut all[..], &counts[..], &displs[..]);
        root.gather_varcount_into_root(values, &mut part);
    }
    Some(all)
}

/// Every rank's `count`, in rank order.
pub fn all_gather_counts(comm: &SimpleCommunicator, count: usize) -> Vec<usize> {
    let mut all = vec![0u64; comm.size() as usize];
    comm.all_gather_into(&(count as u64), &mut all[..]);
    all.into_iter().map(|c| c as usize).collect()
}

/// The integer code of a kind on the wire.
pub fn kind_code(kind: ParticleKind) -> u64 {
    match kind {
        ParticleKind::Fluid => 0,
        ParticleKind::Wall => 1,
        ParticleKind::Dummy => 2,
        ParticleKind::Inflow => 3,
        ParticleKind::Dirichlet => 4,
    }
}

/// The kind of a wire code (codes come only from [`kind_code`]).
pub fn kind_of(code: u64) -> ParticleKind {
    match code {
        0 => ParticleKind::Fluid,
        1 => ParticleKind::Wall,
        2 => ParticleKind::Dummy,
        3 => ParticleKind::Inflow,
        4 => ParticleKind::Dirichlet,
        other => panic!("particle kind code {other} received: corrupted message"),
    }
}

/// Appends particle `i`'s doubles.
pub fn pack_f64(particles: &Particles, i: usize, out: &mut Vec<f64>) {
    out.extend(particles.position[i].iter());
    out.extend(particles.velocity[i].iter());
    out.push(particles.pressure[i]);
    out.push(particles.pnd[i]);
}

/// Appends particle `i`'s integers.
pub fn pack_u64(particles: &Particles, i: usize, out: &mut Vec<u64>) {
    out.push(particles.global_id[i]);
    out.push(kind_code(particles.kind[i]));
}

/// One received particle: `(position, velocity, pressure, pnd, kind, global id)`.
pub type Unpacked = (Vector, Vector, f64, f64, ParticleKind, u64);

/// The `k`-th particle of received buffers.
pub fn unpack(doubles: &[f64], integers: &[u64], k: usize) -> Unpacked {
    let d = &doubles[k * RECORD_F64..(k + 1) * RECORD_F64];
    let n = &integers[k * RECORD_U64..(k + 1) * RECORD_U64];
    (
        Vector::from_column_slice(&d[..DIM]),
        Vector::from_column_slice(&d[DIM..2 * DIM]),
        d[2 * DIM],
        d[2 * DIM + 1],
        kind_of(n[1]),
        n[0],
    )
}

/// Exchanges whole particles along `plan` and returns them as `(doubles, integers)`.
pub fn exchange_particles(
    comm: &SimpleCommunicator,
    plan: &Plan,
    particles: &Particles,
) -> (Vec<f64>, Vec<u64>) {
    let doubles = exchange(comm, plan, RECORD_F64, |i, out| pack_f64(particles, i, out));
    let integers = exchange(comm, plan, RECORD_U64, |i, out| pack_u64(particles, i, out));
    (doubles, integers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip() {
        for kind in [
            ParticleKind::Fluid,
            ParticleKind::Wall,
            ParticleKind::Dummy,
            ParticleKind::Inflow,
            ParticleKind::Dirichlet,
        ] {
            assert_eq!(kind_of(kind_code(kind)), kind);
        }
    }

    #[test]
    fn particles_round_trip_through_records() {
        let mut p = Particles::new();
        p.push(
            Vector::new(1.0, 2.0),
            Vector::new(3.0, 4.0),
            ParticleKind::Wall,
            42,
        );
        p.pressure[0] = 5.0;
        p.pnd[0] = 6.0;
        let (mut d, mut n) = (Vec::new(), Vec::new());
        pack_f64(&p, 0, &mut d);
        pack_u64(&p, 0, &mut n);
        let (r, u, pressure, pnd, kind, id) = unpack(&d, &n, 0);
        assert_eq!((r, u), (p.position[0], p.velocity[0]));
        assert_eq!(
            (pressure, pnd, kind, id),
            (5.0, 6.0, ParticleKind::Wall, 42)
        );
    }
}
