//! Dummy particles at the pressure of their nearest wall particle (`[scheme] dummy_pressure =
//! "nearest-wall"`; the default `"none"` leaves dummies out of the Laplacian and the gradient).
//!
//! ```text
//! p_d = p_w(d) + rho g(t) . (r_d - r_w(d)),
//!       w(d) = the wall particle nearest to dummy d (ties: the smaller global id)
//! ```
//! The paper says nothing of its wall model; this is the mirror (Neumann-like) treatment of
//! many MPS codes: the outer wall layers repeat the pressure of the wall layer, plus the
//! hydrostatic difference of the step's body force (g_d(t) of the explicit step; zero in the
//! jets), so a row or a gradient next to a wall sees a full support and only the hydrostatic
//! pressure gradient across the wall layers. In the PPE the dummy's coefficient goes to its
//! wall particle's unknown (where that wall particle is free surface, p = 0 there) and the
//! hydrostatic offset to the right-hand side; after the solve the
//! dummy takes the wall particle's pressure and joins the GC gradient like a wall particle
//! (left out, as surface walls are, when its wall particle is free surface and
//! `gradient_skips_surface_walls`). A dummy with no wall particle within re takes no part.
//!
//! Every wall particle a dummy can name lies within re of it, so within the halo of the rank
//! that owns the dummy; the owners decide and the halo copies are refreshed from them.

use crate::domain::Domain;
use crate::neighbours::NeighbourList;
use crate::particles::{ParticleKind, Particles, Vector};
use crate::petsc::Index;

/// How a dummy takes part, as carried in a per-particle `f64` array through the halo.
const NOT_A_PART: f64 = 0.0;
const STANDS_IN_FOR_AN_UNKNOWN: f64 = 1.0;
const STANDS_IN_FOR_A_SURFACE_WALL: f64 = 2.0;

/// The dummies' wall particles and roles of one step.
#[derive(Default)]
pub struct DummyMirrors {
    /// For each owned particle: the local index of its wall particle if it is a dummy.
    wall_of: Vec<Option<usize>>,
    /// For every particle (owned, then halo): how it takes part (a dummy) or `NOT_A_PART`.
    part: Vec<f64>,
    /// For every particle: the global row a dummy stands in for.
    stand_in: Vec<Option<Index>>,
    /// For every particle: a dummy's hydrostatic offset on its wall particle's pressure.
    offset: Vec<f64>,
}

impl DummyMirrors {
    /// Finds the wall particle of every owned dummy among its neighbours.
    pub fn find(&mut self, particles: &Particles, neighbours: &NeighbourList) {
        let kinds = &particles.kind;
        let positions = &particles.position;
        self.wall_of.clear();
        self.wall_of.extend((0..particles.n_owned).map(|i| {
            if kinds[i] != ParticleKind::Dummy {
                return None;
            }
            neighbours
                .of(i)
                .iter()
                .map(|&j| j as usize)
                .filter(|&j| kinds[j] == ParticleKind::Wall)
                .min_by(|&a, &b| {
                    let (ra, rb) = (
                        (positions[a] - positions[i]).norm_squared(),
                        (positions[b] - positions[i]).norm_squared(),
                    );
                    ra.total_cmp(&rb)
                        .then(particles.global_id[a].cmp(&particles.global_id[b]))
                })
        }));
    }

    /// Once the global rows of owned and halo particles are known: the column each dummy
    /// stands in for, its offset (`rho g . (r_d - r_w)`, `gravity` the step's body force) as
    /// its Dirichlet value, and whether it takes part in the Laplacian (`in_laplacian` is set
    /// for the dummies that do), on owned and halo particles alike.
    #[allow(clippy::too_many_arguments)]
    pub fn assign_roles(
        &mut self,
        particles: &Particles,
        domain: &mut dyn Domain,
        global_row: &[Option<Index>],
        density: f64,
        gravity: Vector,
        in_laplacian: &mut [bool],
        dirichlet_value: &mut [f64],
    ) {
        let n_all = particles.len();
        self.part.clear();
        self.part.resize(n_all, NOT_A_PART);
        self.stand_in.clear();
        self.stand_in.resize(n_all, None);
        self.offset.clear();
        self.offset.resize(n_all, 0.0);
        for (i, wall) in self.wall_of.iter().enumerate() {
            if let Some(w) = *wall {
                self.stand_in[i] = global_row[w];
                self.part[i] = match global_row[w] {
                    Some(_) => STANDS_IN_FOR_AN_UNKNOWN,
                    None => STANDS_IN_FOR_A_SURFACE_WALL,
                };
                self.offset[i] =
                    density * gravity.dot(&(particles.position[i] - particles.position[w]));
            }
        }
        domain.refresh_halo_f64(particles, &mut self.part);
        domain.refresh_halo_rows(particles, &mut self.stand_in);
        domain.refresh_halo_f64(particles, &mut self.offset);
        for (j, &part) in self.part.iter().enumerate() {
            if part != NOT_A_PART {
                in_laplacian[j] = true;
                dirichlet_value[j] = self.offset[j];
            }
        }
    }

    /// The columns dummies stand in for (every particle; `None` for non-dummies).
    pub fn stand_in_columns(&self) -> &[Option<Index>] {
        &self.stand_in
    }

    /// After the solve, with the halo's pressures refreshed: each owned dummy takes its wall
    /// particle's pressure, and the halo copies are refreshed again.
    pub fn copy_pressures(&self, particles: &mut Particles, domain: &mut dyn Domain) {
        for (i, wall) in self.wall_of.iter().enumerate() {
            if let Some(w) = *wall {
                particles.pressure[i] = particles.pressure[w] + self.offset[i];
            }
        }
        let mut pressure = std::mem::take(&mut particles.pressure);
        domain.refresh_halo_f64(particles, &mut pressure);
        particles.pressure = pressure;
    }

    /// Whether dummy `j` joins the gradient.
    pub fn in_gradient(&self, j: usize, skip_surface_walls: bool) -> bool {
        let part = self.part.get(j).copied().unwrap_or(NOT_A_PART);
        part == STANDS_IN_FOR_AN_UNKNOWN
            || (part == STANDS_IN_FOR_A_SURFACE_WALL && !skip_surface_walls)
    }
}
