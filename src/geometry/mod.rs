//! The initial particles of the flow cases: the tank of §4.1/§4.2 ([`tank`]) and the jet of
//! §4.3/§4.4 ([`jet`]), with the seeded initial disorder of the fluid ([`disorder`]).
//!
//! Every particle sits on a square lattice of pitch d0 (the case's `particles.d0`), so the
//! lattice constants (n0, lambda, C0) measured on a full lattice hold for the fluid, the
//! walls and the inflow alike. The whole initial state is built on every process
//! ([`build_initial`]): it is small, and building it whole makes the global ids and the
//! random draws of the disorder independent of the number of ranks; the domain
//! decomposition then keeps the particles each rank owns.
//!
//! Layout of the result: all particles owned (no halo), global id = index, `0..n`.

pub mod dambreak;
pub mod disorder;
pub mod elliptical_drop;
pub mod jet;
pub mod summary;
pub mod tank;

use std::fmt;

use crate::case::{Case, Geometry};
use crate::particles::{ParticleKind, Particles, Vector};

/// The particles of a case at t = 0, before any decomposition.
#[derive(Clone, Debug, PartialEq)]
pub struct InitialParticles {
    /// Every particle, all owned (`n_owned == len()`), global ids `0..n` in index order.
    pub particles: Particles,
    /// Lattice pitch d0 (m).
    pub d0: f64,
    /// Per particle: 0 for fluid; for wall and dummy particles the layer index counted
    /// outward from the fluid (0 = the wall layer next to the fluid); for inflow particles
    /// the layer index counted up from the bottom of the inflow (0 = the layer next to the
    /// jet's fluid).
    pub layer: Vec<u16>,
    /// Per particle: the disorder applied at t = 0 (m), zero where none was; the position is
    /// the lattice node plus this.
    pub displacement: Vec<Vector>,
}

/// Number of particles of each kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct KindCounts {
    pub fluid: usize,
    pub wall: usize,
    pub dummy: usize,
    pub inflow: usize,
    pub dirichlet: usize,
}

impl KindCounts {
    /// Counts the kinds in `kinds`.
    pub fn of(kinds: &[ParticleKind]) -> KindCounts {
        let mut counts = KindCounts::default();
        for kind in kinds {
            match kind {
                ParticleKind::Fluid => counts.fluid += 1,
                ParticleKind::Wall => counts.wall += 1,
                ParticleKind::Dummy => counts.dummy += 1,
                ParticleKind::Inflow => counts.inflow += 1,
                ParticleKind::Dirichlet => counts.dirichlet += 1,
            }
        }
        counts
    }

    /// All particles.
    pub fn total(&self) -> usize {
        self.fluid + self.wall + self.dummy + self.inflow + self.dirichlet
    }
}

impl fmt::Display for KindCounts {
    /// `918 (fluid 600, wall 102, dummy 216)`: the total, then every kind present.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let named = [
            ("fluid", self.fluid),
            ("wall", self.wall),
            ("dummy", self.dummy),
            ("inflow", self.inflow),
            ("dirichlet", self.dirichlet),
        ];
        let present: Vec<String> = named
            .iter()
            .filter(|(_, count)| *count > 0)
            .map(|(name, count)| format!("{name} {count}"))
            .collect();
        write!(f, "{} ({})", self.total(), present.join(", "))
    }
}

impl InitialParticles {
    /// Number of particles of each kind.
    pub fn kind_counts(&self) -> KindCounts {
        KindCounts::of(&self.particles.kind)
    }

    /// Index of the particle nearest to `point` among those whose kind passes `accept`, or
    /// `None` when no particle does. Distances within 1e-9 d0 of the smallest count as a tie
    /// and the lowest index wins (the rule of `ProbeSampling::NearestFluid`), so that a
    /// point half-way between lattice nodes, such as the tank's A on a cell-centred lattice,
    /// picks the same particle whatever the rounding of the coordinates.
    pub fn nearest(&self, point: Vector, accept: impl Fn(ParticleKind) -> bool) -> Option<usize> {
        let tolerance = 1e-9 * self.d0;
        let mut best: Option<(usize, f64)> = None;
        for index in self.particles.owned() {
            if !accept(self.particles.kind[index]) {
                continue;
            }
            let distance = (self.particles.position[index] - point).norm();
            if best.is_none_or(|(_, best_distance)| distance < best_distance - tolerance) {
                best = Some((index, distance));
            }
        }
        best.map(|(index, _)| index)
    }
}

/// Builds the initial particles of a tank or jet case (an error for other geometries, or
/// when `particles.d0` is missing or a length is not a whole number of d0), with the case's
/// `[initial] disorder` applied.
pub fn build_initial(case: &Case) -> Result<InitialParticles, String> {
    let kind = case.geometry.kind_name();
    let d0 = case
        .particles
        .d0
        .ok_or_else(|| format!("particles.d0 is required for geometry kind \"{kind}\""))?;
    if !(d0.is_finite() && d0 > 0.0) {
        return Err(format!("particles.d0 must be > 0, got {d0}"));
    }
    let mut initial = match &case.geometry {
        Geometry::Tank(tank) => tank::build(tank, d0)?,
        Geometry::Jet(jet) => jet::build(jet, d0)?,
        Geometry::DamBreak(dam) => dambreak::build(dam, d0)?,
        Geometry::EllipticalDrop(drop) => elliptical_drop::build(drop, d0),
        Geometry::UnitSquare(_) | Geometry::GridPoisson(_) => {
            return Err(format!(
                "geometry kind \"{kind}\" has no flow particles (build_initial covers the flow geometries)"
            ))
        }
    };
    let target = disorder::DisorderTarget::for_geometry(&case.geometry, &case.initial.disorder);
    disorder::apply(&case.initial.disorder, target, &mut initial);
    if let Geometry::EllipticalDrop(drop) = &case.geometry {
        // the linear field, set here rather than in `build`, at the displaced positions: a
        // disordered drop still starts on the exact solution's flow
        elliptical_drop::set_linear_velocity(drop, &mut initial);
    }
    Ok(initial)
}

/// `length / d0` as a whole count, or an error naming `field` when it is not one (relative
/// tolerance 1e-6, the case validation's rule).
pub(crate) fn whole_spacings(field: &str, length: f64, d0: f64) -> Result<usize, String> {
    let count = length / d0;
    if !(count.is_finite() && count >= 0.5) || (count - count.round()).abs() > 1e-6 * count {
        return Err(format!(
            "{field} = {length} m must be a positive whole number of particle spacings d0 = {d0} m (got {count:.4} d0)"
        ));
    }
    Ok(count.round() as usize)
}

/// A layer count as the `u16` of [`InitialParticles::layer`].
pub(crate) fn layer_count(field: &str, layers: u32) -> Result<u16, String> {
    u16::try_from(layers).map_err(|_| format!("{field} = {layers} is more than {}", u16::MAX))
}

/// Accumulates particles with consecutive global ids and their layer indices.
pub(crate) struct ParticleBuilder {
    particles: Particles,
    layer: Vec<u16>,
    d0: f64,
}

impl ParticleBuilder {
    pub(crate) fn with_capacity(capacity: usize, d0: f64) -> ParticleBuilder {
        ParticleBuilder {
            particles: Particles::with_capacity(capacity),
            layer: Vec::with_capacity(capacity),
            d0,
        }
    }

    /// Appends an owned particle whose global id is its index.
    pub(crate) fn push(
        &mut self,
        position: Vector,
        velocity: Vector,
        kind: ParticleKind,
        layer: u16,
    ) {
        let global_id = self.particles.len() as u64;
        self.particles.push(position, velocity, kind, global_id);
        self.layer.push(layer);
    }

    pub(crate) fn finish(self) -> InitialParticles {
        let count = self.particles.len();
        InitialParticles {
            particles: self.particles,
            d0: self.d0,
            layer: self.layer,
            displacement: vec![Vector::zeros(); count],
        }
    }
}

/// Wall for the first `wall_layers` layers (the PPE unknowns next to the fluid), dummy
/// beyond (they complete the fluid's kernel support but are not unknowns).
pub(crate) fn wall_or_dummy(layer: u16, wall_layers: u16) -> ParticleKind {
    if layer < wall_layers {
        ParticleKind::Wall
    } else {
        ParticleKind::Dummy
    }
}

/// The initial particles of a flow case built by rank 0 of `comm` alone ([`build_initial`]);
/// the other ranks get an empty store, to be filled by the distribution
/// ([`crate::domain::MpiDomain::distribute_from_first`]), so that one rank, not every rank,
/// holds the whole initial state. A build that fails fails on every rank, with rank 0's
/// message ([`crate::first_rank::share`]). Collective.
pub fn build_on_first_rank(
    comm: &mpi::topology::SimpleCommunicator,
    case: &Case,
) -> Result<Particles, String> {
    use mpi::traits::*;
    let built = (comm.rank() == 0).then(|| build_initial(case));
    // what the others need to know: whether it was built (nothing else to send), or why not
    let outcome = built.as_ref().map(|built| match built {
        Ok(_) => Ok(Vec::new()),
        Err(message) => Err(message.clone()),
    });
    crate::first_rank::share(comm, outcome)?;
    Ok(built.map_or_else(Particles::new, |built| {
        built.expect("shared as built").particles
    }))
}

#[cfg(test)]
pub(crate) mod test_support {
    use crate::case::{Case, JetGeometry, TankGeometry};
    use std::path::Path;

    /// The tank of the paper's Fig. 1 (600 mm long, 100 mm of water), 200 mm high, one wall
    /// and two dummy layers.
    pub fn paper_tank() -> TankGeometry {
        TankGeometry {
            length: 0.6,
            water_depth: 0.1,
            height: 0.2,
            water_column_width: None,
            wall_layers: 1,
            dummy_layers: 2,
        }
    }

    /// The §4.3 jet: W = 0.2 m, D = 2.5 W, plate 8 W, U = 1.32 m/s, four inflow layers.
    pub fn paper_jet() -> JetGeometry {
        JetGeometry {
            jet_width: 0.2,
            plate_distance: 0.5,
            plate_length: 1.6,
            jet_velocity: 1.32,
            inflow_layers: 4,
            wall_layers: 1,
            dummy_layers: 2,
            inflow_pressure: crate::case::InflowPressure::Solved,
            inflow_rows: crate::case::InflowRows::Lattice,
        }
    }

    /// A case file of `cases/` as the user would load it.
    pub fn load_case(name: &str) -> Case {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cases")
            .join(name);
        Case::load(&path).unwrap_or_else(|error| panic!("{name}: {error}"))
    }

    /// The smallest distance between any two of `positions` (brute force).
    pub fn min_pair_distance(positions: &[crate::particles::Vector]) -> f64 {
        let mut smallest = f64::INFINITY;
        for (k, a) in positions.iter().enumerate() {
            for b in &positions[k + 1..] {
                smallest = smallest.min((a - b).norm());
            }
        }
        smallest
    }
}
