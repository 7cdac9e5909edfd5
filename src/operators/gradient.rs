//! Pressure gradient for the velocity correction: GC (eqs. 12-13) and plain MPS.
//!
//! ```text
//! GC  (eq. 12)  <grad p>_i = (1/n0) sum_j (p_j - p_i)/r^2  B_i r_ij w_ij
//!     (eq. 13)  B_i = [ (1/n0) sum_j w_ij r_ij r_ij^T / r^2 ]^{-1}
//! MPS           <grad p>_i = (D/n0) sum_j (p_j - p_i)/r^2  r_ij w_ij
//! ```
//! GC is exact for linear p. Where B_i cannot be inverted (see
//! [`crate::operators::corrective`] for the criteria) the GC gradient falls back to the MPS one
//! and says so, so the caller can count fallbacks. On a full lattice `B_i = D I`, so both agree.
//!
//! Choices: the MPS form subtracts `p_i` ([`MpsReference::Own`]) or, for Koshizuka & Oka's
//! stabilised form, `p_min` ([`MpsReference::Minimum`]). The neighbour filter `include(j)` lets the caller leave out, e.g.,
//! surface-flagged wall particles, which method.md found to cause a corner blow-up; B_i is built
//! from the same filtered neighbours as the sum it corrects.

use crate::kernel::Wendland;
use crate::operators::corrective::{CorrectionFailure, Corrector};
use crate::particles::{Matrix, Vector, DIM};

/// A gradient and whether the GC correction was applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gradient {
    pub value: Vector,
    /// `None` when corrected by B_i; the reason when the MPS fallback was used.
    pub fallback: Option<CorrectionFailure>,
}

/// `sum_j (p_j - p_i) w r_ij / r^2` and `sum_j w r_ij r_ij^T / r^2` (both without 1/n0).
#[inline]
fn weighted_sums(
    kernel: &Wendland,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    values: &[f64],
    include: impl Fn(usize) -> bool,
) -> (Vector, Matrix) {
    let xi = positions[i];
    let pi = values[i];
    let mut sum = Vector::zeros();
    let mut moment = Matrix::zeros();
    for &j in neighbours {
        let j = j as usize;
        if !include(j) {
            continue;
        }
        let r_ij = positions[j] - xi;
        let r2 = r_ij.norm_squared();
        let weight = kernel.w(r2.sqrt()) / r2;
        sum += ((values[j] - pi) * weight) * r_ij;
        moment += weight * (r_ij * r_ij.transpose());
    }
    (sum, moment)
}

/// The pressure an MPS gradient subtracts from each neighbour's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MpsReference {
    /// `p_i`: the plain form `(D/n0) sum_j (p_j - p_i)/r^2 r_ij w_ij`.
    Own,
    /// `p_min`, the smallest pressure among particle i and its included neighbours: Koshizuka
    /// & Oka's stabilised form. Every pair term then pushes i away from j, which keeps
    /// particles from clumping (the tensile-type instability of the `p_j - p_i` forms); it is
    /// not exact for linear p.
    Minimum,
}

/// MPS gradient `(D/n0) sum_j (p_j - p_ref)/r^2 r_ij w_ij`, `p_ref` by `reference`.
#[allow(clippy::too_many_arguments)]
pub fn mps_gradient(
    kernel: &Wendland,
    n0: f64,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    values: &[f64],
    include: impl Fn(usize) -> bool,
    reference: MpsReference,
) -> Vector {
    let xi = positions[i];
    let p_ref = match reference {
        MpsReference::Own => values[i],
        MpsReference::Minimum => neighbours
            .iter()
            .map(|&j| j as usize)
            .filter(|&j| include(j))
            .map(|j| values[j])
            .fold(values[i], f64::min),
    };
    let mut sum = Vector::zeros();
    for &j in neighbours {
        let j = j as usize;
        if include(j) {
            let r_ij = positions[j] - xi;
            let r2 = r_ij.norm_squared();
            sum += ((values[j] - p_ref) * kernel.w(r2.sqrt()) / r2) * r_ij;
        }
    }
    sum * (DIM as f64 / n0)
}

/// GC gradient with a given B_i: `(1/n0) B_i sum_j (p_j - p_i)/r^2 r_ij w_ij`.
#[allow(clippy::too_many_arguments)]
pub fn corrected_gradient(
    kernel: &Wendland,
    n0: f64,
    corrective: &Matrix,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    values: &[f64],
    include: impl Fn(usize) -> bool,
) -> Vector {
    let (sum, _) = weighted_sums(kernel, i, neighbours, positions, values, include);
    corrective * sum / n0
}

/// GC gradient (eqs. 12-13) with B_i built in the same pass from the included neighbours, or
/// the MPS gradient when B_i is rejected by the corrector's criteria.
pub fn gc_gradient(
    corrector: &Corrector,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    values: &[f64],
    include: impl Fn(usize) -> bool,
) -> Gradient {
    let n0 = corrector.n0;
    let (sum, moment) = weighted_sums(&corrector.kernel, i, neighbours, positions, values, include);
    match corrector.invert_gc(&(moment / n0)) {
        Ok(b_i) => Gradient {
            value: b_i * sum / n0,
            fallback: None,
        },
        Err(reason) => Gradient {
            value: sum * (DIM as f64 / n0),
            fallback: Some(reason),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operators::clouds::LatticeCloud;

    fn linear_field(x: &Vector) -> f64 {
        -2.0 + Vector::from_fn(|d, _| 1.5 - 2.5 * d as f64).dot(x)
    }

    fn slope() -> Vector {
        Vector::from_fn(|d, _| 1.5 - 2.5 * d as f64)
    }

    #[test]
    fn gc_is_exact_for_linear_fields_on_perturbed_clouds() {
        let d0 = 0.02;
        let corrector = Corrector::for_lattice_tests(d0);
        for seed in [1u64, 2, 3] {
            let mut cloud = LatticeCloud::square(9, d0);
            cloud.perturb(0.2 * d0, seed);
            let list = cloud.neighbour_list(corrector.kernel.re);
            let values: Vec<f64> = cloud.positions.iter().map(linear_field).collect();
            let mut interior = 0;
            for (i, k) in cloud.lattice_index.iter().enumerate() {
                if k.iter().any(|&c| c.abs() > 5) {
                    continue;
                }
                let g = gc_gradient(&corrector, i, list.of(i), &cloud.positions, &values, |_| {
                    true
                });
                assert_eq!(g.fallback, None);
                let error = (g.value - slope()).norm() / slope().norm();
                assert!(error < 1e-10, "seed {seed}, particle {i}: {error:e}");
                // the uncorrected gradient is not exact there: the test can tell them apart
                let plain = mps_gradient(
                    &corrector.kernel,
                    corrector.n0,
                    i,
                    list.of(i),
                    &cloud.positions,
                    &values,
                    |_| true,
                    MpsReference::Own,
                );
                assert!((plain - slope()).norm() / slope().norm() > 1e-4);
                interior += 1;
            }
            assert_eq!(interior, 11usize.pow(DIM as u32));
        }
    }

    #[test]
    fn gc_equals_mps_on_the_full_lattice_and_is_exact_at_a_free_surface() {
        let d0 = 0.1;
        let corrector = Corrector::for_lattice_tests(d0);
        let mut cloud = LatticeCloud::square(5, d0);
        let full_list = cloud.neighbour_list(corrector.kernel.re);
        let values: Vec<f64> = cloud.positions.iter().map(linear_field).collect();
        let centre = cloud.find_node(&[0; DIM]).unwrap();
        let nb = full_list.of(centre);
        let gc = gc_gradient(&corrector, centre, nb, &cloud.positions, &values, |_| true);
        let plain = mps_gradient(
            &corrector.kernel,
            corrector.n0,
            centre,
            nb,
            &cloud.positions,
            &values,
            |_| true,
            MpsReference::Own,
        );
        assert!((gc.value - plain).norm() < 1e-12);
        assert!((plain - slope()).norm() < 1e-12);

        cloud.retain_nodes(|k| k[DIM - 1] <= 0);
        let list = cloud.neighbour_list(corrector.kernel.re);
        let values: Vec<f64> = cloud.positions.iter().map(linear_field).collect();
        let top = cloud.find_node(&[0; DIM]).unwrap();
        let g = gc_gradient(
            &corrector,
            top,
            list.of(top),
            &cloud.positions,
            &values,
            |_| true,
        );
        assert_eq!(g.fallback, None);
        assert!((g.value - slope()).norm() < 1e-10 * slope().norm());
        let b_i = corrector
            .gc(top, list.of(top), &cloud.positions, |_| true)
            .unwrap();
        let with_b = corrected_gradient(
            &corrector.kernel,
            corrector.n0,
            &b_i,
            top,
            list.of(top),
            &cloud.positions,
            &values,
            |_| true,
        );
        assert!((with_b - g.value).norm() < 1e-12);
    }

    #[test]
    fn falls_back_to_mps_when_neighbours_are_collinear() {
        let d0 = 1.0;
        let corrector = Corrector::for_lattice_tests(d0);
        let cloud = LatticeCloud::square(4, d0);
        let list = cloud.neighbour_list(corrector.kernel.re);
        let values: Vec<f64> = cloud.positions.iter().map(linear_field).collect();
        let centre = cloud.find_node(&[0; DIM]).unwrap();
        // keep only the neighbours on the x axis through the filter
        let on_axis = |j: usize| cloud.lattice_index[j][1..].iter().all(|&c| c == 0);
        let g = gc_gradient(
            &corrector,
            centre,
            list.of(centre),
            &cloud.positions,
            &values,
            on_axis,
        );
        assert_eq!(g.fallback, Some(CorrectionFailure::Singular));
        let plain = mps_gradient(
            &corrector.kernel,
            corrector.n0,
            centre,
            list.of(centre),
            &cloud.positions,
            &values,
            on_axis,
            MpsReference::Own,
        );
        assert_eq!(g.value, plain);
    }
}
