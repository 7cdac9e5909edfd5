//! The PPE source term of a particle: HS (eq. 3) and ECS (Khayyer & Gotoh 2011, eqs. 10-11),
//! in the physical sign convention `lap p = (rho/dt) div u*` with `div u ~ -(1/n0) Dn/Dt`:
//!
//! ```text
//! s_i = -(rho/(n0 dt)) (Dn/Dt)*_i                                  HS
//!       - alpha_i (rho/(n0 dt)) (Dn/Dt)^k_i                        ECS, alpha_i = |(n^k_i - n0)/n0|
//!       - beta_i (rho/dt^2) (n^k_i - n0)/n0                        ECS, beta_i = |(dt/n0) (Dn/Dt)^k_i|
//! ```
//! `(Dn/Dt)*` is eq. 2's PND rate, or with `hs_divergence = "corrected-velocity"` (not the
//! paper's) `-n0` times the corrected divergence of u* ([`hs_rate`]); ECS keeps the PND rate
//! `(Dn/Dt)^k` (it compensates the PND's error). Without HS the standard MPS source `s_i = -(rho/dt^2) (n*_i - n0)/n0` is used. The ECS form
//! is restored from the literature's description (the paper's text lost eqs. 10-11); it is the
//! working definition, as method.md says. Sign check: a compressed particle (n > n0, Dn/Dt > 0)
//! gets a negative source, so `-lap p > 0` and its pressure rises.

use super::model::FluidModel;
use crate::case::HsDivergence;
use crate::operators::divergence::corrected_divergence;
use crate::operators::pnd::pnd_rate;
use crate::particles::Vector;

/// `(Dn/Dt)*_i` as HS reads it (`hs_divergence`): the PND rate of eq. 2 (the paper's), or
/// `-n0 (div u*)_i` from the corrected velocity divergence (src/operators/divergence.rs), so
/// that `s_i = (rho/dt) div u*` either way. Over every neighbour (fluid, inflow, and the
/// walls and dummies at rest), as eq. 2.
pub fn hs_rate(
    model: &FluidModel,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    velocities: &[Vector],
) -> f64 {
    match model.hs_divergence {
        HsDivergence::PndRate => pnd_rate(i, neighbours, positions, velocities, &model.kernel),
        HsDivergence::CorrectedVelocity => {
            -model.lattice.n0
                * corrected_divergence(&model.corrector, i, neighbours, positions, velocities)
        }
    }
}

/// The source `s_i` of one PPE row; `rate_star` = (Dn/Dt)*, `pnd_k` = n^k, `rate_k` =
/// (Dn/Dt)^k, `pnd_star` = n*.
pub fn ppe_source(
    model: &FluidModel,
    dt: f64,
    rate_star: f64,
    pnd_k: f64,
    rate_k: f64,
    pnd_star: f64,
) -> f64 {
    let n0 = model.lattice.n0;
    let rho = model.density;
    if !model.hs {
        return -(rho / (dt * dt)) * (pnd_star - n0) / n0;
    }
    let mut source = -(rho / (n0 * dt)) * rate_star;
    if model.ecs {
        let alpha = ((pnd_k - n0) / n0).abs();
        let beta = (dt / n0 * rate_k).abs();
        source -= alpha * (rho / (n0 * dt)) * rate_k;
        source -= beta * (rho / (dt * dt)) * (pnd_k - n0) / n0;
    }
    source
}
