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
//! `(Dn/Dt)^k` (it compensates the PND's error). `*` is the paper's k+1/2: r* and u* after the
//! explicit step; `k` is the step's start, n^k and (Dn/Dt)^k at r^k with u^k (the caller,
//! src/fluid/step.rs). Without HS the standard MPS source (Koshizuka & Oka 1996)
//! `s_i = -(rho/dt^2) (n*_i - n0)/n0` is used. The ECS form
//! is restored from the literature's description (the paper's text lost eqs. 10-11); it is the
//! working definition, as method.md says. Sign: the paper prints eq. 3 as `+(rho/(n0 dt))
//! (Dn/Dt)*`, a sign that depends on how its sums are written; the sign here is fixed
//! physically (a tank at rest holds `p ~ rho g h`, tests/tanks.rs). A compressed particle
//! (n > n0, Dn/Dt > 0) gets a negative source, so `-lap p > 0` and its pressure rises.

use super::model::FluidModel;
use crate::case::HsDivergence;
use crate::operators::divergence::corrected_divergence;
use crate::operators::pnd::pnd_rate;
use crate::particles::Vector;

/// `(Dn/Dt)*_i` as HS reads it (`hs_divergence`): the PND rate of eq. 2 (the paper's), or
/// `-n0 (div u*)_i` from the corrected velocity divergence (src/operators/divergence.rs), so
/// that `s_i = (rho/dt) div u*` either way. Over every neighbour (fluid, inflow, and the
/// walls and dummies at rest), as eq. 2. With the second, also whether B_i was rejected
/// there and the MPS divergence used (to be counted); never with the PND rate.
pub fn hs_rate(
    model: &FluidModel,
    i: usize,
    neighbours: &[u32],
    positions: &[Vector],
    velocities: &[Vector],
) -> (f64, bool) {
    match model.hs_divergence {
        HsDivergence::PndRate => (
            pnd_rate(i, neighbours, positions, velocities, &model.kernel),
            false,
        ),
        HsDivergence::CorrectedVelocity => {
            let divergence =
                corrected_divergence(&model.corrector, i, neighbours, positions, velocities);
            (
                -model.lattice.n0 * divergence.value,
                divergence.fallback.is_some(),
            )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::operators::clouds::LatticeCloud;
    use crate::particles::DIM;
    use std::path::Path;

    /// The model of the coarse elliptical drop (d0 = 0.05 m), with `hs_divergence` as given.
    fn drop_model(hs_divergence: &str) -> FluidModel {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/elliptical-drop-coarse.toml");
        let text = std::fs::read_to_string(&path).expect("case file");
        let text = text.replace(
            "\nhs = true\n",
            &format!("\nhs = true\nhs_divergence = \"{hs_divergence}\"\n"),
        );
        FluidModel::from_case(&Case::from_str(&text, &path).expect("valid case"))
    }

    #[test]
    fn the_source_is_rho_over_dt_times_the_divergence_either_way() {
        let dt = 1e-3;
        for divergence in ["pnd-rate", "corrected-velocity"] {
            let model = drop_model(divergence);
            let cloud = LatticeCloud::square(6, model.d0);
            let list = cloud.neighbour_list(model.kernel.re);
            // a uniform expansion u = 0.5 x: div u = DIM / 2, exact for both readings on the
            // regular lattice but for the PND rate's lattice constant
            let velocities: Vec<Vector> = cloud.positions.iter().map(|x| 0.5 * x).collect();
            let centre = cloud.find_node(&[0; DIM]).unwrap();
            let (rate, fell_back) = hs_rate(
                &model,
                centre,
                list.of(centre),
                &cloud.positions,
                &velocities,
            );
            assert!(!fell_back, "{divergence}: B_i rejected on the lattice");
            let n0 = model.lattice.n0;
            // ECS off by n^k = n0 and (Dn/Dt)^k = 0: the HS term alone
            let source = ppe_source(&model, dt, rate, n0, 0.0, n0);
            let divergence_read = -rate / n0;
            assert!(
                (source - model.density / dt * divergence_read).abs() < 1e-9 * source.abs(),
                "{divergence}: {source} vs {}",
                model.density / dt * divergence_read
            );
            if divergence == "corrected-velocity" {
                assert!(
                    (divergence_read - 0.5 * DIM as f64).abs() < 1e-12,
                    "{divergence_read}"
                );
            } else {
                // -(1/n0) Dn/Dt of a uniform expansion on the lattice: the right sign, not
                // the exact scale (1.53 times it at re = 2.4 d0: docs/jets.md, noise-scale)
                assert!(divergence_read > 0.5 * DIM as f64, "{divergence_read}");
            }
        }
    }

    /// method.md's HS + ECS source written out here from its formula, term by term, for
    /// comparison with [`ppe_source`]: `(HS, ECS alpha term, ECS beta term)`.
    fn method_md_terms(
        rho: f64,
        n0: f64,
        dt: f64,
        rate_star: f64,
        pnd_k: f64,
        rate_k: f64,
    ) -> (f64, f64, f64) {
        let alpha = ((pnd_k - n0) / n0).abs();
        let beta = ((dt / n0) * rate_k).abs();
        (
            -(rho / (n0 * dt)) * rate_star,
            -alpha * (rho / (n0 * dt)) * rate_k,
            -beta * (rho / (dt * dt)) * (pnd_k - n0) / n0,
        )
    }

    /// n^k = 1.05 n0 (and 0.95 n0) with a non-zero (Dn/Dt)^k of either sign: the ECS terms
    /// are the ones method.md gives, with alpha and beta taken as absolute values; each term
    /// is of the HS term's order here, so a wrong sign or a dropped absolute value shows.
    #[test]
    fn the_ecs_terms_are_method_md_s() {
        let mut model = drop_model("pnd-rate");
        assert!(model.hs && model.ecs, "the drop case runs HS + ECS");
        let (rho, n0, dt) = (model.density, model.lattice.n0, 1e-3);
        let rate_star = -3.0;
        for (pnd_ratio, rate_k) in [(1.05, 2.0), (1.05, -2.0), (0.95, 2.0), (0.95, -2.0)] {
            let pnd_k = pnd_ratio * n0;
            let (hs, ecs_alpha, ecs_beta) = method_md_terms(rho, n0, dt, rate_star, pnd_k, rate_k);
            // both ECS terms are a few per cent of the HS term, far above rounding
            for term in [ecs_alpha, ecs_beta] {
                assert!(term.abs() > 1e-2 * hs.abs(), "{term} vs HS {hs}");
            }
            let expected = hs + ecs_alpha + ecs_beta;
            // n* is not read by HS (1.5 n0: any value)
            let source = ppe_source(&model, dt, rate_star, pnd_k, rate_k, 1.5 * n0);
            assert!(
                (source - expected).abs() <= 1e-12 * expected.abs(),
                "n^k = {pnd_ratio} n0, (Dn/Dt)^k = {rate_k}: {source} vs {expected}"
            );
            // a compressed, compressing particle gets a more negative source (higher
            // pressure) than HS alone, an expanded, expanding one a less negative one
            if pnd_ratio > 1.0 && rate_k > 0.0 {
                assert!(ecs_alpha < 0.0 && ecs_beta < 0.0);
            }
            if pnd_ratio < 1.0 && rate_k < 0.0 {
                assert!(ecs_alpha > 0.0 && ecs_beta > 0.0);
            }
            // ECS off: the HS term alone
            model.ecs = false;
            let hs_only = ppe_source(&model, dt, rate_star, pnd_k, rate_k, 1.5 * n0);
            model.ecs = true;
            assert!(
                (hs_only - hs).abs() <= 1e-12 * hs.abs(),
                "ECS off: {hs_only} vs {hs}"
            );
        }
    }

    /// HS off: the standard MPS source `-(rho/dt^2) (n* - n0)/n0`, from n* alone (neither
    /// (Dn/Dt)*, n^k nor (Dn/Dt)^k, with ECS on or off).
    #[test]
    fn without_hs_the_source_is_the_standard_mps_one() {
        let mut model = drop_model("pnd-rate");
        model.hs = false;
        let (rho, n0, dt) = (model.density, model.lattice.n0, 1e-3);
        for pnd_star_ratio in [1.03, 0.98] {
            let pnd_star = pnd_star_ratio * n0;
            let expected = -(rho / (dt * dt)) * (pnd_star_ratio - 1.0);
            for ecs in [true, false] {
                model.ecs = ecs;
                for (rate_star, pnd_k, rate_k) in [(-3.0, 1.05 * n0, 2.0), (0.0, n0, 0.0)] {
                    let source = ppe_source(&model, dt, rate_star, pnd_k, rate_k, pnd_star);
                    assert!(
                        (source - expected).abs() <= 1e-12 * expected.abs(),
                        "n* = {pnd_star_ratio} n0, ECS {ecs}: {source} vs {expected}"
                    );
                }
            }
            // compressed (n* > n0): negative source, the pressure rises
            assert_eq!(expected < 0.0, pnd_star_ratio > 1.0);
        }
    }
}
