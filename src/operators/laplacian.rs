//! Laplacian schemes: pair coefficients `a_ij` such that the Laplacian (the PPE matrix row) of
//! particle i is `<lap phi>_i = sum_j a_ij (phi_j - phi_i)`.
//!
//! With `s = r/re`, `w' = dw/dr`, `Q = r_ij^T C_i r_ij / r^2`, `D` = dimension:
//! ```text
//! Mps             a_ij = 2 D w / (lambda n0)                       (Koshizuka & Oka 1996)
//! Hl              a_ij = (w'' + (D - 3) w'/r) / n0                 (eq. 9; 2D: w'' - w'/r,
//!                                                                   3D: w'', K&G 2012)
//! Chl             a_ij = [(w'' - 4 w'/r) Q + (w'/r) tr C_i] / n0   (re-derived, method.md)
//! ChlNoEq25       a_ij = [(w'' - 3 w'/r) Q + (w'/r) tr C_i] / n0   (study variant)
//! ChlHessianOnly  a_ij = [(w'' - 1 w'/r) Q + (w'/r) tr C_i] / n0   (study variant)
//! ```
//! The CHL pieces: `-2 Q w'/r` from eq. 7 (`d phi_ij/dr ~ -2 phi_ij/r`), `-Q w'/r` from eq. 25
//! (`dC_ab/dx_ij ~ -C_ab x_ij / r^2`), and `C:grad grad w = (w'' - w'/r) Q + (w'/r) tr C`. The
//! paper's text lost eqs. 15-24; method.md shows the 4-form reproduces the paper's Table 2.
//! With `C_i = I` in 2D, `ChlNoEq25` equals `Hl`.
//!
//! Only Mps and Hl give a symmetric matrix (`a_ij = a_ji`); CHL rows use C_i, which differs from
//! C_j, so the CHL matrix is not symmetric (use GMRES or BiCGStab, not CG).
//!
//! The caller supplies C_i (from [`crate::operators::corrective::Corrector::chl`], or its chosen
//! fallback, e.g. the lattice C0) and a neighbour filter `include(j)`: an excluded neighbour gets
//! `a_ij = 0`, so the coefficients stay aligned with the neighbour list.

use crate::kernel::Wendland;
use crate::operators::pnd::LatticeConstants;
use crate::particles::{Matrix, Vector, DIM};

/// Which Laplacian discretisation builds the PPE.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LaplacianScheme {
    /// Standard MPS, `2 D w / (lambda n0)`.
    Mps,
    /// Higher order Laplacian, eq. 9.
    Hl,
    /// Corrected higher order Laplacian, the paper's 4-form.
    Chl,
    /// CHL without the eq. 25 term (4 -> 3): study variant.
    ChlNoEq25,
    /// CHL with only `C:grad grad w` (4 -> 1): study variant.
    ChlHessianOnly,
}

impl LaplacianScheme {
    /// Every scheme, in the order of the method's tables.
    pub const ALL: [LaplacianScheme; 5] = [
        LaplacianScheme::Mps,
        LaplacianScheme::Hl,
        LaplacianScheme::Chl,
        LaplacianScheme::ChlNoEq25,
        LaplacianScheme::ChlHessianOnly,
    ];

    /// True when `a_ij = a_ji` (Mps and Hl).
    pub fn is_symmetric(self) -> bool {
        matches!(self, LaplacianScheme::Mps | LaplacianScheme::Hl)
    }

    /// True when the row needs the corrective matrix C_i.
    pub fn needs_corrective_matrix(self) -> bool {
        !self.is_symmetric()
    }

    /// The name used in case files and reports (the serde name).
    pub fn name(self) -> &'static str {
        match self {
            LaplacianScheme::Mps => "mps",
            LaplacianScheme::Hl => "hl",
            LaplacianScheme::Chl => "chl",
            LaplacianScheme::ChlNoEq25 => "chl-no-eq25",
            LaplacianScheme::ChlHessianOnly => "chl-hessian-only",
        }
    }

    /// The multiplier `k` of `w'/r Q` in the CHL forms: 4 (paper), 3 (no eq. 25), 1.
    fn chl_factor(self) -> f64 {
        match self {
            LaplacianScheme::Chl => 4.0,
            LaplacianScheme::ChlNoEq25 => 3.0,
            LaplacianScheme::ChlHessianOnly => 1.0,
            LaplacianScheme::Mps | LaplacianScheme::Hl => 0.0,
        }
    }
}

/// A Laplacian scheme with its kernel and lattice constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Laplacian {
    pub scheme: LaplacianScheme,
    pub kernel: Wendland,
    pub n0: f64,
    pub lambda: f64,
    /// A uniform factor on every `a_ij`: 1 (the paper's operators), or the lattice
    /// normalisation of [`Laplacian::lattice_normalised`].
    pub scale: f64,
}

impl Laplacian {
    pub fn new(scheme: LaplacianScheme, kernel: Wendland, lattice: &LatticeConstants) -> Self {
        Self {
            scheme,
            kernel,
            n0: lattice.n0,
            lambda: lattice.lambda,
            scale: 1.0,
        }
    }

    /// The same scheme scaled so that, at the centre of a full regular lattice of spacing d0
    /// with `C_i = corrective` (the lattice's C0), it gives the exact Laplacian `2D` of
    /// `phi = |r - r_i|^2`: `scale = 2D / sum_j a_ij |r_ij|^2`. This is what the standard MPS
    /// Laplacian's `lambda` does; for HL and CHL it removes the scale bias of method.md's lattice
    /// table (+2.043, +1.493 at re = 2.4 d0) and leaves the operator's shape, so Table 2's
    /// steady results do not change. Not in the paper: in a projection the PPE Laplacian must
    /// match the divergence of the gradient that corrects the velocity, and a Laplacian 2.5-3
    /// times too large leaves a residual velocity of the order of `2 g dt` in a tank at rest,
    /// which compresses the bottom rows until they blow up (HL and CHL near 0.5 s at rest).
    pub fn lattice_normalised(mut self, d0: f64, corrective: &Matrix) -> Self {
        self.scale *= 2.0 * DIM as f64 / self.lattice_second_moment(d0, corrective);
        self
    }

    /// The same scheme at HL's scale on the lattice: [`Laplacian::lattice_normalised`] times
    /// HL's [`Laplacian::lattice_scale`]. HL itself is returned as it is: its factor, so
    /// computed, is `(2D / m) (m / 2D)`, which rounds to `1 - 1.1e-16`, and that last bit alone
    /// moved a §4.4 jet's noise at D by 1-2 % (docs/jets.md, the noise-scale table).
    pub fn at_hl_scale(self, d0: f64, corrective: &Matrix) -> Self {
        if self.scheme == LaplacianScheme::Hl {
            return self;
        }
        let hl = Laplacian {
            scheme: LaplacianScheme::Hl,
            scale: 1.0,
            ..self
        };
        let hl_scale = hl.lattice_scale(d0, corrective);
        let mut normalised = self.lattice_normalised(d0, corrective);
        normalised.scale *= hl_scale;
        normalised
    }

    /// This operator's scale c on the full regular lattice of spacing d0 with
    /// `C_i = corrective`: `sum_j a_ij |r_ij|^2 / 2D`, its Laplacian of `|r - r_i|^2` over the
    /// exact `2D` (HL 3.04, CHL 2.49 at re = 2.4 d0; method.md's lattice table plus 1).
    pub fn lattice_scale(&self, d0: f64, corrective: &Matrix) -> f64 {
        self.lattice_second_moment(d0, corrective) / (2.0 * DIM as f64)
    }

    /// `sum_j a_ij |r_ij|^2` at the centre of the full regular lattice (`2D` when exact).
    fn lattice_second_moment(&self, d0: f64, corrective: &Matrix) -> f64 {
        let m = (self.kernel.re / d0).ceil() as i64;
        let trace = corrective.trace();
        let mut second_moment = 0.0;
        for offset in crate::operators::clouds::cube_offsets(m) {
            let r_ij = crate::operators::clouds::lattice_position(&offset, d0);
            let r2 = r_ij.norm_squared();
            if r2 > 0.0 && r2.sqrt() <= self.kernel.re {
                second_moment += self.pair_coefficient(&r_ij, corrective, trace) * r2;
            }
        }
        second_moment
    }

    /// `a_ij` for the pair vector `r_ij = r_j - r_i` (`0 < |r_ij|`), with C_i and `tr C_i`
    /// (both ignored by Mps and Hl).
    #[inline]
    pub fn pair_coefficient(&self, r_ij: &Vector, corrective: &Matrix, trace: f64) -> f64 {
        let r2 = r_ij.norm_squared();
        let r = r2.sqrt();
        let kernel = &self.kernel;
        self.scale
            * match self.scheme {
                LaplacianScheme::Mps => 2.0 * DIM as f64 * kernel.w(r) / (self.lambda * self.n0),
                LaplacianScheme::Hl => {
                    let pair = if DIM == 2 {
                        kernel.hl_pair(r)
                    } else {
                        kernel.d2w_dr2(r) + (DIM as f64 - 3.0) * kernel.dw_dr_over_r(r)
                    };
                    pair / self.n0
                }
                LaplacianScheme::Chl
                | LaplacianScheme::ChlNoEq25
                | LaplacianScheme::ChlHessianOnly => {
                    let q = r_ij.dot(&(corrective * r_ij)) / r2;
                    let w2 = kernel.d2w_dr2(r);
                    let w1_over_r = kernel.dw_dr_over_r(r);
                    ((w2 - self.scheme.chl_factor() * w1_over_r) * q + w1_over_r * trace) / self.n0
                }
            }
    }

    /// Fills `coefficients[k] = a_{i, neighbours[k]}` (0 where `include(j)` is false) and returns
    /// their sum (the row's diagonal is minus this sum). `coefficients` is cleared and refilled;
    /// it allocates only if its capacity is smaller than `neighbours.len()`.
    pub fn fill_row(
        &self,
        i: usize,
        neighbours: &[u32],
        positions: &[Vector],
        corrective: &Matrix,
        include: impl Fn(usize) -> bool,
        coefficients: &mut Vec<f64>,
    ) -> f64 {
        coefficients.clear();
        let xi = positions[i];
        let trace = corrective.trace();
        let mut sum = 0.0;
        for &j in neighbours {
            let j = j as usize;
            let a = if include(j) {
                self.pair_coefficient(&(positions[j] - xi), corrective, trace)
            } else {
                0.0
            };
            coefficients.push(a);
            sum += a;
        }
        sum
    }

    /// `<lap phi>_i = sum_j a_ij (phi_j - phi_i)` over the included neighbours.
    pub fn apply(
        &self,
        i: usize,
        neighbours: &[u32],
        positions: &[Vector],
        values: &[f64],
        corrective: &Matrix,
        include: impl Fn(usize) -> bool,
    ) -> f64 {
        let xi = positions[i];
        let phi_i = values[i];
        let trace = corrective.trace();
        let mut sum = 0.0;
        for &j in neighbours {
            let j = j as usize;
            if include(j) {
                let a = self.pair_coefficient(&(positions[j] - xi), corrective, trace);
                sum += a * (values[j] - phi_i);
            }
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operators::clouds::LatticeCloud;
    use crate::operators::corrective::{CorrectionCriteria, Corrector};

    fn assert_table(ratio: f64, expected: [f64; 5]) {
        // the live computation that `chlmps operators` prints
        let errors = crate::operators::lattice::lattice_row(ratio).errors;
        for ((scheme, error), want) in errors.iter().zip(expected) {
            println!("re = {ratio} d0, {:>16}: {error:+.4}", scheme.name());
            assert!(
                (error - want).abs() < 5e-4,
                "re = {ratio} d0, {}: {error:+.5} vs {want:+.3}",
                scheme.name()
            );
        }
    }

    #[test]
    fn lattice_table_at_re_2_4() {
        if DIM == 2 {
            assert_table(2.4, [0.000, 2.043, 1.493, 0.993, -0.007]);
        }
    }

    #[test]
    fn lattice_table_at_re_9_6() {
        if DIM == 2 {
            assert_table(9.6, [0.000, 1.049, 1.500, 1.000, 0.000]);
        }
    }

    #[test]
    fn at_hl_scale_every_scheme_has_hls_lattice_scale_and_hl_is_unchanged() {
        let kernel = Wendland::new(2.4);
        let lattice = LatticeConstants::from_lattice(&kernel, 1.0);
        let corrector = Corrector::new(kernel, &lattice, CorrectionCriteria::default());
        let c0 = corrector.reference.chl_corrective;
        let hl = Laplacian::new(LaplacianScheme::Hl, kernel, &lattice);
        let hl_scale = hl.lattice_scale(1.0, &c0);
        if DIM == 2 {
            assert!(
                (hl_scale - 3.043).abs() < 1e-3,
                "HL's lattice scale {hl_scale}"
            );
        }
        assert_eq!(
            hl.at_hl_scale(1.0, &c0).scale,
            1.0,
            "HL is unchanged, to the last bit"
        );
        for scheme in LaplacianScheme::ALL {
            let at_hl = Laplacian::new(scheme, kernel, &lattice).at_hl_scale(1.0, &c0);
            let scale = at_hl.lattice_scale(1.0, &c0);
            assert!(
                (scale - hl_scale).abs() < 1e-9 * hl_scale,
                "{scheme:?}: {scale}"
            );
        }
    }

    #[test]
    fn no_eq25_with_identity_is_hl() {
        let kernel = Wendland::new(2.4);
        let lattice = LatticeConstants::from_lattice(&kernel, 1.0);
        let hl = Laplacian::new(LaplacianScheme::Hl, kernel, &lattice);
        let variant = Laplacian::new(LaplacianScheme::ChlNoEq25, kernel, &lattice);
        let identity = Matrix::identity();
        for k in 1..24 {
            let r_ij = Vector::from_fn(|d, _| 0.1 * k as f64 * (1.0 - 0.3 * d as f64));
            let a = hl.pair_coefficient(&r_ij, &identity, identity.trace());
            let b = variant.pair_coefficient(&r_ij, &identity, identity.trace());
            assert!((a - b).abs() < 1e-12 * a.abs().max(1.0), "{a} vs {b}");
        }
    }

    #[test]
    fn symmetric_schemes_have_symmetric_pairs() {
        let kernel = Wendland::new(2.4);
        let lattice = LatticeConstants::from_lattice(&kernel, 1.0);
        let r_ij = Vector::from_fn(|d, _| 0.8 + 0.5 * d as f64);
        let c_i = Matrix::from_fn(|a, b| if a == b { 0.9 + 0.2 * a as f64 } else { 0.1 });
        let c_j = Matrix::identity() * 0.65;
        for scheme in LaplacianScheme::ALL {
            let laplacian = Laplacian::new(scheme, kernel, &lattice);
            let a_ij = laplacian.pair_coefficient(&r_ij, &c_i, c_i.trace());
            let a_ji = laplacian.pair_coefficient(&(-r_ij), &c_j, c_j.trace());
            assert_eq!(
                (a_ij - a_ji).abs() < 1e-14,
                scheme.is_symmetric(),
                "{scheme:?}"
            );
        }
    }

    #[test]
    fn fill_row_matches_apply_and_reuses_the_buffer() {
        let d0 = 0.1;
        let kernel = Wendland::new(2.4 * d0);
        let lattice = LatticeConstants::from_lattice(&kernel, d0);
        let corrector = Corrector::new(kernel, &lattice, CorrectionCriteria::default());
        let mut cloud = LatticeCloud::square(5, d0);
        cloud.perturb(0.1 * d0, 9);
        let list = cloud.neighbour_list(kernel.re);
        let values: Vec<f64> = cloud.positions.iter().map(|x| x[0].sin() + x[1]).collect();
        let mut coefficients = Vec::with_capacity(64);
        let pointer = coefficients.as_ptr();
        let excluded = 7;
        for scheme in LaplacianScheme::ALL {
            let laplacian = Laplacian::new(scheme, kernel, &lattice);
            for i in 0..cloud.positions.len() {
                let nb = list.of(i);
                let c_i = corrector
                    .chl(i, nb, &cloud.positions, |_| true)
                    .unwrap_or(corrector.reference.chl_corrective);
                let include = |j: usize| j != excluded;
                let sum =
                    laplacian.fill_row(i, nb, &cloud.positions, &c_i, include, &mut coefficients);
                assert_eq!(coefficients.len(), nb.len());
                let from_row: f64 = nb
                    .iter()
                    .zip(&coefficients)
                    .map(|(&j, a)| a * (values[j as usize] - values[i]))
                    .sum();
                let direct = laplacian.apply(i, nb, &cloud.positions, &values, &c_i, include);
                assert!((from_row - direct).abs() < 1e-9 * direct.abs().max(1.0));
                assert!((sum - coefficients.iter().sum::<f64>()).abs() < 1e-12 * sum.abs());
                if let Some(k) = nb.iter().position(|&j| j as usize == excluded) {
                    assert_eq!(coefficients[k], 0.0);
                }
            }
        }
        assert_eq!(coefficients.as_ptr(), pointer);
    }

    #[test]
    fn names_are_the_serde_names() {
        use serde::de::value::Error;
        use serde::de::IntoDeserializer;
        use serde::Deserialize;
        for scheme in LaplacianScheme::ALL {
            let parsed = LaplacianScheme::deserialize(
                IntoDeserializer::<Error>::into_deserializer(scheme.name()),
            )
            .unwrap();
            assert_eq!(parsed, scheme);
        }
    }
}
