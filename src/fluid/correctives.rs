//! CHL's correction matrices C_i (eqs. 14-19; src/operators/corrective.rs) of a step's
//! unknowns, over the neighbours that `[scheme] correction_support` names (the paper is
//! silent on the support at walls).

use super::model::FluidModel;
use crate::case::CorrectionSupport;
use crate::neighbours::NeighbourList;
use crate::particles::{Matrix, Particles};
use crate::petsc::Index;

/// C_i of the owned unknowns (`global_row` set; CHL schemes only, the lattice C0 elsewhere),
/// by the case's `correction_support`, falling back to the lattice C0 where the moment matrix
/// is rejected. `in_row_support[j]`: whether particle j is in the Laplacian rows (fluid, wall,
/// inflow, and the dummies that stand in for a wall particle under `dummy_pressure =
/// "nearest-wall"`). Returns the number of fallbacks (partial support under
/// `lattice-where-partial` not counted).
pub(super) fn fill_correctives(
    model: &FluidModel,
    particles: &Particles,
    neighbours: &NeighbourList,
    global_row: &[Option<Index>],
    in_row_support: &[bool],
    correctives: &mut Vec<Matrix>,
) -> usize {
    let n_owned = particles.n_owned;
    let lattice_value = model.corrector.reference.chl_corrective;
    correctives.clear();
    correctives.resize(n_owned, lattice_value);
    if !model.laplacian.scheme.needs_corrective_matrix() {
        return 0;
    }
    let positions = &particles.position;
    let mut fallbacks = 0;
    for i in 0..n_owned {
        if global_row[i].is_none() {
            continue;
        }
        let nb = neighbours.of(i);
        let moment = match model.correction_support {
            CorrectionSupport::WithDummies => {
                model.corrector.chl_moment(i, nb, positions, |_| true)
            }
            // the row's own support
            CorrectionSupport::LatticeWherePartial | CorrectionSupport::Truncated => model
                .corrector
                .chl_moment(i, nb, positions, |j| in_row_support[j]),
        };
        // method.md's partial support `n_i < 0.97 n0` over the moment's neighbours: the
        // threshold is the surface criterion's `surface_pnd_ratio` (0.97 by default)
        let partial = moment.pnd < model.surface_pnd_ratio * model.lattice.n0;
        if model.correction_support == CorrectionSupport::LatticeWherePartial && partial {
            continue;
        }
        match model.corrector.invert_chl(&moment.matrix) {
            Ok(c_i) => correctives[i] = c_i,
            Err(_) => fallbacks += 1,
        }
    }
    fallbacks
}
