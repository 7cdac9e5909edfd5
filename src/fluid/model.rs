//! The constants of a flow run, taken once from the case: kernel, lattice constants,
//! Laplacian, corrective matrices' criteria, physics and the scheme's switches.

use super::collision::CollisionParameters;
use super::shifting::Shifting;
use crate::case::{
    Case, CorrectionSupport, DummyPressure, Geometry, GradientScheme, Gravity, HsDivergence,
    InflowPressure, LaplacianNormalisation, WallSurface,
};
use crate::kernel::Wendland;
use crate::operators::corrective::{CorrectionCriteria, Corrector};
use crate::operators::laplacian::Laplacian;
use crate::operators::pnd::LatticeConstants;

/// Everything a projection step needs that does not change during a run.
#[derive(Clone, Debug)]
pub struct FluidModel {
    pub d0: f64,
    pub kernel: Wendland,
    /// n0, lambda and N0 (the neighbour count) of the full regular lattice (computed, never
    /// typed in).
    pub lattice: LatticeConstants,
    /// The PPE Laplacian of the case.
    pub laplacian: Laplacian,
    /// The standard MPS Laplacian, used for viscosity `nu lap u`.
    pub viscous_laplacian: Laplacian,
    pub corrector: Corrector,
    pub density: f64,
    pub kinematic_viscosity: f64,
    pub gravity: Gravity,
    /// The tank's motion, felt as a body force along x in its frame (sloshing).
    pub excitation: Option<crate::case::Excitation>,
    pub hs: bool,
    /// How HS reads div u* (the PND rate, the paper's, or the corrected velocity divergence).
    pub hs_divergence: HsDivergence,
    pub ecs: bool,
    pub gradient: GradientScheme,
    pub surface_pnd_ratio: f64,
    pub surface_neighbour_ratio: Option<f64>,
    pub correction_support: CorrectionSupport,
    pub gradient_skips_surface_walls: bool,
    pub wall_surface: WallSurface,
    pub dummy_pressure: DummyPressure,
    /// How a jet's inflow particles are held (`Solved` for every other geometry).
    pub inflow_pressure: InflowPressure,
    /// The collision stabiliser, if on.
    pub collision: Option<CollisionParameters>,
    /// The particle-shifting stabiliser, if on.
    pub shifting: Option<Shifting>,
    pub courant: f64,
    pub dt_max: f64,
}

impl FluidModel {
    /// The body force per unit mass at `time` (m/s^2): gravity's `g_d(t)` and the
    /// excitation's `-X''(t)` along x ([`crate::case::body_force`]).
    pub fn body_force(&self, time: f64) -> crate::particles::Vector {
        let [x, y] = crate::case::body_force(&self.gravity, self.excitation.as_ref(), time);
        crate::particles::Vector::new(x, y)
    }

    /// The skin of the halo beyond re: one d0, which holds every pair within re at r* while
    /// each particle moves at most half of it in the explicit update ([`super::step`]).
    pub fn halo_skin(&self) -> f64 {
        self.d0
    }

    /// The width of the halo a step's neighbour searches need: re and the skin.
    pub fn halo_width(&self) -> f64 {
        self.kernel.re + self.halo_skin()
    }

    /// The model of a validated flow case (tank or jet).
    pub fn from_case(case: &Case) -> FluidModel {
        let d0 = case.spacing().expect("validated: flow cases have d0");
        let kernel = Wendland::new(case.particles.re_over_d0 * d0);
        let lattice = LatticeConstants::from_lattice(&kernel, d0);
        let scheme = &case.scheme;
        let corrector = Corrector::new(kernel, &lattice, CorrectionCriteria::default());
        let time = case
            .time
            .as_ref()
            .expect("validated: flow cases have [time]");
        FluidModel {
            d0,
            kernel,
            lattice,
            laplacian: match scheme.laplacian_normalisation {
                LaplacianNormalisation::None => Laplacian::new(scheme.laplacian, kernel, &lattice),
                LaplacianNormalisation::Lattice => {
                    Laplacian::new(scheme.laplacian, kernel, &lattice)
                        .lattice_normalised(d0, &corrector.reference.chl_corrective)
                }
                LaplacianNormalisation::HlScale => {
                    Laplacian::new(scheme.laplacian, kernel, &lattice)
                        .at_hl_scale(d0, &corrector.reference.chl_corrective)
                }
            },
            viscous_laplacian: Laplacian::new(
                crate::operators::LaplacianScheme::Mps,
                kernel,
                &lattice,
            ),
            corrector,
            density: case.physics.density,
            kinematic_viscosity: case.physics.kinematic_viscosity,
            gravity: case.physics.gravity.clone(),
            excitation: case.physics.excitation.clone(),
            hs: scheme.hs,
            hs_divergence: scheme.hs_divergence,
            ecs: scheme.ecs,
            gradient: scheme.gradient,
            surface_pnd_ratio: scheme.surface_pnd_ratio,
            surface_neighbour_ratio: scheme.surface_neighbour_ratio,
            correction_support: scheme.correction_support,
            gradient_skips_surface_walls: scheme.gradient_skips_surface_walls,
            wall_surface: scheme.wall_surface,
            dummy_pressure: scheme.dummy_pressure,
            inflow_pressure: match &case.geometry {
                Geometry::Jet(jet) => jet.inflow_pressure,
                _ => InflowPressure::Solved,
            },
            collision: scheme.collision.as_ref().map(|c| CollisionParameters {
                distance: c.distance_over_d0 * d0,
                restitution: c.restitution,
                fluid_pairs: c.fluid_pairs,
            }),
            shifting: scheme.shifting.as_ref().map(|s| Shifting {
                coefficient: s.coefficient,
                speed_floor: s.speed_floor,
                max_shift: s.max_shift_over_d0 * d0,
                surface_tangential: s.surface_tangential,
            }),
            courant: time.courant,
            dt_max: time.dt_max,
        }
    }

    /// The time step of eq. 28: `dt = min(kappa d0 / u_max, dt_max)`, kappa = `courant` (the
    /// paper's 0.2). Choices the paper leaves open: `u_max` is the largest `|u^k|` at the
    /// step's start over every owned particle of all ranks (fluid and inflow; walls and
    /// dummies are at rest), taken by the caller (src/scenarios/flow.rs; the last steps are
    /// cut to end at `time.end` without a sliver: src/scenarios/flow_clock.rs); `u_max = 0`
    /// gives `dt_max`.
    pub fn time_step(&self, max_speed: f64) -> f64 {
        if max_speed > 0.0 {
            (self.courant * self.d0 / max_speed).min(self.dt_max)
        } else {
            self.dt_max
        }
    }

    /// The scheme's name, e.g. `MPS-HS-CHL-ECS-GC`.
    pub fn scheme_name(&self) -> String {
        let mut name = String::from("MPS");
        if self.hs {
            name.push('-');
            name.push_str(self.hs_divergence.scheme_token());
        }
        name.push('-');
        name.push_str(&self.laplacian.scheme.name().to_uppercase());
        if self.ecs {
            name.push_str("-ECS");
        }
        name.push_str(match self.gradient {
            GradientScheme::Gc => "-GC",
            GradientScheme::GcPmin => "-GC(p_min)",
            GradientScheme::Mps | GradientScheme::MpsPmin => "",
        });
        name
    }
}
