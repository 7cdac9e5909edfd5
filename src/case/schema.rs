//! The case file's sections other than `[geometry]` and `[physics]`.

use serde::{Deserialize, Serialize};

use super::geometry::Geometry;
use super::physics::Physics;
use crate::operators::LaplacianScheme;

/// A whole case file. Sections a geometry does not use must be left out (the loader says
/// so); after [`Case::load`](super::Case::load), `particles.d0` and `time` are `Some` for
/// every particle geometry (tank, jet, dam-break, elliptical-drop, unit-square).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// `[case]`. Required.
    pub case: CaseInfo,
    /// `[geometry]`. Required.
    pub geometry: Geometry,
    /// `[physics]` (tank, jet). Default: see [`Physics`].
    #[serde(default)]
    pub physics: Physics,
    /// `[particles]` (tank, jet, unit-square). Default: see [`Particles`].
    #[serde(default)]
    pub particles: Particles,
    /// `[scheme]` (tank, jet, unit-square). Default: see [`Scheme`].
    #[serde(default)]
    pub scheme: Scheme,
    /// `[time]`: required for tank, jet and unit-square, left out for grid-poisson.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<TimeControl>,
    /// `[initial]`. Default: a regular lattice (no disorder).
    #[serde(default)]
    pub initial: Initial,
    /// `[[probes]]`. Default: none.
    #[serde(default)]
    pub probes: Vec<Probe>,
    /// `[output]`. Default: see [`Output`].
    #[serde(default)]
    pub output: Output,
    /// `[petsc]`. Default: no options.
    #[serde(default)]
    pub petsc: Petsc,
}

/// `[case]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseInfo {
    /// Short name, used in output file names: letters, digits, `-`, `_`, `.`. Required.
    pub name: String,
    /// Free text. Default: empty.
    #[serde(default)]
    pub description: String,
}

/// `[particles]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Particles {
    /// Initial particle spacing d0 (m), > 0. Required for tank and jet; for unit-square it is
    /// `side / divisions` and may be left out (if given it must equal that). Paper: 0.01,
    /// 0.005, 0.0025 (§4.1, §4.2), 0.0025 (§4.3), 0.00125, 0.002, 0.0025 (§4.4).
    /// Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub d0: Option<f64>,
    /// Kernel radius over spacing, re/d0 (eq. 26), > 1. Default: 2.4 (the paper's).
    pub re_over_d0: f64,
}

impl Default for Particles {
    fn default() -> Particles {
        Particles {
            d0: None,
            re_over_d0: 2.4,
        }
    }
}

/// Gradient used in the velocity correction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GradientScheme {
    /// Gradient correction (eqs. 12–13), falling back to MPS where B_i is singular.
    Gc,
    /// The plain MPS gradient with `p_j - p_i`.
    Mps,
    /// Koshizuka & Oka's stabilised MPS gradient with `p_j - p_min` (repulsive pairs).
    MpsPmin,
    /// GC with `p_j - p_min` (not the paper's): exact on the lattice, repulsive off it.
    GcPmin,
}

/// A uniform scale on the PPE Laplacian (see [`Scheme::laplacian_normalisation`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LaplacianNormalisation {
    /// The operator as the paper defines it.
    None,
    /// Scaled to be exact for `|r - r_i|^2` at the centre of the full regular lattice.
    Lattice,
    /// Scaled to HL's scale on that lattice (HL's `sum_j a_ij |r_ij|^2` there, 3.04 times
    /// the exact one at re = 2.4 d0): HL unchanged, CHL by 3.04 / 2.49 = 1.22. Not the
    /// paper's: a study of the operators at one scale without the normalisation's
    /// overcorrection (docs/sloshing.md).
    HlScale,
}

/// Which neighbours build the CHL correction matrix C_i at walls (method.md, "Stability of
/// the tank tests"). The paper is silent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CorrectionSupport {
    /// Fluid, wall and dummy neighbours (full support at walls).
    WithDummies,
    /// As `Truncated`, but the lattice value C0 where the support is partial
    /// (`n_i < surface_pnd_ratio * n0` over those neighbours).
    LatticeWherePartial,
    /// The Laplacian row's own support only: fluid, wall and inflow neighbours, and the
    /// dummies only where they stand in for a wall particle (`dummy_pressure =
    /// "nearest-wall"`). The truncated support at walls with `dummy_pressure = "none"`;
    /// unstable at tank walls in the prototype, what §4.5's Table 2 needs where there are no
    /// dummies.
    Truncated,
}

/// How the HS source reads the divergence of u* (see [`Scheme::hs_divergence`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HsDivergence {
    /// `div u* = -(1/n0) (Dn/Dt)*`, the PND rate of eq. 2 (the paper's HS, eq. 3).
    PndRate,
    /// `div u*` = the trace of the GC-corrected velocity gradient (not the paper's).
    CorrectedVelocity,
}

impl HsDivergence {
    /// HS's token in a scheme name (`MPS-HS-CHL-ECS-GC`, `MPS-HS(div u)-CHL-ECS-GC`).
    pub fn scheme_token(self) -> &'static str {
        match self {
            HsDivergence::PndRate => "HS",
            HsDivergence::CorrectedVelocity => "HS(div u)",
        }
    }
}

/// Which wall particles the free-surface criteria may flag (see [`Scheme::wall_surface`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallSurface {
    /// Wall particles are flagged by the same criteria as fluid particles.
    SameAsFluid,
    /// A wall particle is flagged only if it also has no fluid or inflow particle within re:
    /// wetted wall particles stay PPE unknowns (this alone does not keep the jets' sheet
    /// off the plate without collisions: README, "Jets").
    DryOnly,
}

/// What the dummy particles (the outer wall layers) carry (see [`Scheme::dummy_pressure`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DummyPressure {
    /// No pressure: dummies count in the PND (and in C_i, by `correction_support`) only.
    None,
    /// The pressure of the nearest wall particle: dummies also take part in the Laplacian
    /// (as that wall particle's unknown) and in the gradient, so the rows and gradients next
    /// to a wall see a full support with a zero normal pressure gradient across the wall
    /// layers (a mirror, Neumann-like wall).
    NearestWall,
}

/// `[scheme]`: the method's options. The defaults are MPS-HS-CHL-ECS-GC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scheme {
    /// The PPE (and diffusion) Laplacian. Default: `"chl"`.
    pub laplacian: LaplacianScheme,
    /// A uniform scale on the PPE Laplacian: `"none"` (the paper's operator) or `"lattice"`
    /// (scaled to be exact for a quadratic on the full regular lattice, as MPS's lambda does;
    /// removes HL's and CHL's scale bias; Table 2's steady results do not change). Default:
    /// `"none"`.
    pub laplacian_normalisation: LaplacianNormalisation,
    /// Higher-order source term (HS, eq. 3). Default: true.
    pub hs: bool,
    /// How the HS source reads `div u*`: `"pnd-rate"` (the paper's, `-(1/n0) Dn/Dt`, eqs.
    /// 2-3) or `"corrected-velocity"` (not the paper's: the trace of GC's velocity gradient,
    /// exact for linear fields on any arrangement; src/operators/divergence.rs; its B_i is
    /// built from every neighbour, dummies and surface walls included, whatever
    /// `correction_support` and `gradient_skips_surface_walls` say). Needs `hs = true`.
    /// Default: `"pnd-rate"`.
    pub hs_divergence: HsDivergence,
    /// Error-compensating source terms (ECS). Default: true.
    pub ecs: bool,
    /// Gradient for the velocity correction. Default: `"gc"`.
    pub gradient: GradientScheme,
    /// Free surface when `n* < surface_pnd_ratio * n0`, in (0, 1]. Default: 0.97.
    pub surface_pnd_ratio: f64,
    /// Second surface criterion: when set, a particle is free surface only if also its
    /// neighbour count is below `surface_neighbour_ratio * N0` (N0 = the lattice's count,
    /// 20 at re = 2.4 d0), in (0, 1]. Default: none (the PND criterion alone).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface_neighbour_ratio: Option<f64>,
    /// Neighbours that build C_i at walls. Default: `"with-dummies"`.
    pub correction_support: CorrectionSupport,
    /// Leave surface-flagged wall particles out of the gradient (method.md: removes a corner
    /// blow-up). Default: true.
    pub gradient_skips_surface_walls: bool,
    /// Which wall particles may be free surface: `"same-as-fluid"` (the criteria above) or
    /// `"dry-only"` (also no fluid or inflow particle within re; a dry wall patch keeps its
    /// p = 0 anchor). The paper is silent. Default: `"same-as-fluid"`.
    pub wall_surface: WallSurface,
    /// What dummy particles carry: `"none"` (they count in the PND and C_i only; method.md)
    /// or `"nearest-wall"` (the pressure of the nearest wall particle, in the Laplacian and
    /// the gradient). The paper is silent. Default: `"none"`.
    pub dummy_pressure: DummyPressure,
    /// Particle collision stabiliser. Default: none (off); `[scheme.collision]` turns it on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision: Option<Collision>,
    /// Particle shifting stabiliser (Fickian, Lind et al. 2012). Default: none (off);
    /// `[scheme.shifting]` turns it on. See [`Shifting`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shifting: Option<Shifting>,
}

/// Whether the pressure matrix is symmetric, which picks CG over GMRES: its Laplacian's pair
/// coefficients are (standard MPS and HL; not CHL, whose C_i differs from C_j), and no dummy
/// stands in for its wall particle's unknown (`dummy_pressure = "nearest-wall"` puts a fluid
/// row's dummy coefficients in the wall particle's column, which the wall's row does not
/// return: CG would be handed a non-symmetric matrix).
pub fn pressure_matrix_is_symmetric(laplacian: LaplacianScheme, dummies: DummyPressure) -> bool {
    laplacian.is_symmetric() && dummies == DummyPressure::None
}

impl Scheme {
    /// [`pressure_matrix_is_symmetric`] for this scheme.
    pub fn pressure_matrix_is_symmetric(&self) -> bool {
        pressure_matrix_is_symmetric(self.laplacian, self.dummy_pressure)
    }
}

impl Default for Scheme {
    fn default() -> Scheme {
        Scheme {
            laplacian: LaplacianScheme::Chl,
            laplacian_normalisation: LaplacianNormalisation::None,
            hs: true,
            hs_divergence: HsDivergence::PndRate,
            ecs: true,
            gradient: GradientScheme::Gc,
            surface_pnd_ratio: 0.97,
            surface_neighbour_ratio: None,
            correction_support: CorrectionSupport::WithDummies,
            gradient_skips_surface_walls: true,
            wall_surface: WallSurface::SameAsFluid,
            dummy_pressure: DummyPressure::None,
            collision: None,
            shifting: None,
        }
    }
}

/// `[scheme.collision]`: pairs closer than `distance_over_d0 * d0` exchange momentum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Collision {
    /// Collision distance over d0, in (0, 1]. Default: 0.8.
    pub distance_over_d0: f64,
    /// Coefficient of restitution, in [0, 1]. Default: 0.2.
    pub restitution: f64,
    /// Whether two fluid particles (or a fluid and an inflow particle) collide. Default:
    /// true. false: only a fluid particle closing in on a wall or dummy particle does, so the
    /// walls are kept clear while the fluid's own rearrangement is left to the pressure (the
    /// paper's jets have no collisions at all).
    pub fluid_pairs: bool,
}

impl Default for Collision {
    fn default() -> Collision {
        Collision {
            distance_over_d0: 0.8,
            restitution: 0.2,
            fluid_pairs: true,
        }
    }
}

/// `[scheme.shifting]`: after the velocity correction each fluid particle moves by
/// `dr_i = -D_i grad C_i`, `grad C_i = (1/n0) sum_j (-w'(r)/r) r_ij` (the gradient of n/n0),
/// `D_i = A h U_i dt`, `h = re/2`, `U_i = max(|u_i|, speed_floor)` (Lind, Xu, Stansby &
/// Rogers 2012, J. Comput. Phys. 231:1499), the surface-normal part removed in the surface
/// band, at most `max_shift_over_d0 * d0` per step. Velocities are kept.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Shifting {
    /// A of `D = A h U dt`, > 0. Lind et al.: 1 to 6. Default: 2.
    pub coefficient: f64,
    /// Lower bound of the speed U (m/s), >= 0; 0 is Lind's form (the particle's own speed).
    /// Default: 0.
    pub speed_floor: f64,
    /// Largest shift in one step over d0, in (0, 0.5]. Default: 0.01.
    pub max_shift_over_d0: f64,
    /// Remove the component along the surface normal (`-grad C / |grad C|`) for surface
    /// particles and their neighbours (Lind et al. 2012, sec. 3.2). Default: true.
    pub surface_tangential: bool,
}

impl Default for Shifting {
    fn default() -> Shifting {
        Shifting {
            coefficient: 2.0,
            speed_floor: 0.0,
            max_shift_over_d0: 0.01,
            surface_tangential: true,
        }
    }
}

/// How a run ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeMode {
    /// Run to `end`.
    Transient,
    /// Run until steady (see `steady_tolerance`), or to `end` at the latest: the diffusion
    /// problem only (a flow case with it is refused).
    Steady,
}

/// `[time]`. Step (eq. 28): `dt = min(courant * d0 / u_max, dt_max)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeControl {
    /// End time (s), > 0; in steady mode the latest end. Required.
    pub end: f64,
    /// Largest time step (s), > 0 and <= `end`. Required. Paper: 2e-5 (§4.1, §4.2), 2e-4
    /// (§4.3, §4.4).
    pub dt_max: f64,
    /// Courant ratio kappa, in (0, 0.5) (the halo's bound on a step's explicit move, d0 / 2).
    /// Default: 0.2 (the paper's).
    #[serde(default = "default_courant")]
    pub courant: f64,
    /// Flow runs: a step that starts (or a run that ends) with a particle faster than this
    /// multiple of the case's reference speed u_ref (the jet's U, sqrt(2 g_max h) for a tank
    /// or dam break, A0 R for the drop; `chlmps check` prints it) stops the run as a
    /// blow-up; > 0. Default: 50, far above any speed of these flows (the fastest run of the
    /// README's tables that it leaves alone reaches 35 U), far below a runaway's (a §4.4 jet
    /// with its collisions at 0.6 d0 reached 712 U, its time step cut 70-fold, its pressure
    /// at D 10^7 Pa).
    #[serde(default = "default_speed_limit_over_u_ref")]
    pub speed_limit_over_u_ref: f64,
    /// Transient or steady. Default: `"transient"`.
    #[serde(default = "default_time_mode")]
    pub mode: TimeMode,
    /// Steady mode only: stop when the largest change of phi over a step, divided by dt,
    /// falls below this (per second), > 0.
    /// Default: 1e-8.
    #[serde(default = "default_steady_tolerance")]
    pub steady_tolerance: f64,
}

/// `[initial]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Initial {
    /// Random displacement of the fluid particles at t = 0. Default: none (amplitude 0).
    pub disorder: Disorder,
}

/// How each displacement component is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisorderDistribution {
    /// Uniform in `[-amplitude, +amplitude]`.
    Uniform,
    /// Exactly `+amplitude` or `-amplitude`, the sign drawn at random.
    FixedMagnitudeRandomSign,
}

/// Which components are displaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DisorderDirection {
    /// x and y, drawn independently (§4.1, §4.2).
    Both,
    /// x only.
    Horizontal,
    /// y only (§4.4).
    Vertical,
}

/// `[initial] disorder = { ... }`: fluid particles only (never wall or dummy particles).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Disorder {
    /// Displacement amplitude over d0, in [0, 0.5). Default: 0. Paper: 0.05 (§4.1, §4.2),
    /// 0.2 (§4.4).
    pub amplitude_over_d0: f64,
    /// Distribution of each component. Default: `"uniform"`.
    pub distribution: DisorderDistribution,
    /// Displaced components. Default: `"both"`.
    pub direction: DisorderDirection,
    /// Seed of the random generator. Default: 0.
    pub seed: u64,
    /// Jet only: displace only the first N inflow layers, counted from the plate side, in
    /// 1..=`inflow_layers` (§4.4: 5). Default: none (every fluid particle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layers: Option<u32>,
}

impl Default for Disorder {
    fn default() -> Disorder {
        Disorder {
            amplitude_over_d0: 0.0,
            distribution: DisorderDistribution::Uniform,
            direction: DisorderDirection::Both,
            seed: 0,
            layers: None,
        }
    }
}

/// What a probe records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProbeQuantity {
    /// Pressure (Pa). Flow geometries.
    Pressure,
    /// PND over n0. Flow geometries.
    PndRatio,
    /// The speed |u| (m/s) of the particle sampled, or of the kernel-weighted or fitted
    /// velocity. Flow geometries.
    Velocity,
    /// A wave gauge: the free surface's height above the floor (m) at the probe's x (its y
    /// is not read). Tanks and dam breaks. Two readings, by `sampling`:
    /// - `"nearest-fluid"` (the default): the top (centre + d0/2) of the highest fluid
    ///   particle within d0 of that x whose PND is at least 0.4 n0 (a particle thrown off
    ///   the surface, alone or in a pair, has less). It moves with the top particle, and
    ///   jumps by up to about d0 when another particle becomes the column's top.
    /// - `"kernel-average"`: the height where the fluid (n >= 0.4 n0) and floor summed
    ///   along the vertical line at x, by the kernel in y and over the columns within d0
    ///   (tapering to 3 d0), fall to what the tank's lattice has at its surface
    ///   (src/output/wave_gauge.rs): continuous, the top particle's reading on a flat
    ///   lattice, and on a wall's face blind to where the column next to the wall stands
    ///   within d0 of it.
    SurfaceHeight,
    /// The solved scalar phi (unit-square, grid-poisson).
    Scalar,
}

/// How a probe turns particles into a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProbeSampling {
    /// The fluid particle (or grid node) nearest to the position; ties go to the lowest index.
    NearestFluid,
    /// The nearest particle of any kind but dummy.
    Nearest,
    /// The wall particle nearest to the position: the MPS reading of a wall pressure sensor.
    /// On a tank bottom it sits on the first wall row, exactly `water_depth / d0` rows below
    /// the free-surface row that holds p = 0, so at rest it reads `rho g h` with the water
    /// depth h.
    NearestWall,
    /// Kernel-weighted mean over fluid and wall particles within re.
    KernelAverage,
    /// First-order (linear) moving-least-squares fit over fluid and non-surface wall
    /// particles within re, evaluated at the probe: exact for a linear (hydrostatic) field,
    /// so a probe on the tank bottom reads the pressure at its own depth.
    LinearFit,
}

/// `[x, y]`: exactly two numbers. (`[f64; 2]`'s own deserializer, through toml's array,
/// refuses one number but takes the first two of three and drops the rest.)
fn two_numbers<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<[f64; 2], D::Error> {
    let numbers = Vec::<f64>::deserialize(deserializer)?;
    <[f64; 2]>::try_from(numbers.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(numbers.len(), &"an array of length 2"))
}

/// `[[probes]]`: a point recorded every `output.probe_interval`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Unique name (letters, digits, `-`, `_`, `.`). Required.
    pub name: String,
    /// `[x, y]` (m), inside the geometry's bounding box. Required.
    #[serde(deserialize_with = "two_numbers")]
    pub position: [f64; 2],
    /// What to record. Required.
    pub quantity: ProbeQuantity,
    /// How to sample. Default: `"nearest-fluid"`.
    #[serde(default = "default_probe_sampling")]
    pub sampling: ProbeSampling,
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Output {
    /// Simulated seconds between outputs (status line, snapshots), >= 0; 0 = none.
    /// Default: 0.
    pub interval: f64,
    /// Write particle snapshots at every output and at the end of the run (needs
    /// `interval > 0`). Default: false.
    pub snapshots: bool,
    /// Simulated seconds between probe records, >= 0; 0 = every step. Default: 0. A record
    /// is taken after the first step that reaches `interval` past the last one (so its times
    /// drift by up to a step each), and the run's end only when it falls on that schedule:
    /// `probe_interval = 0` records every step, the end included.
    pub probe_interval: f64,
    /// Write `checkpoint.bin` every this many steps (flow cases), and at the end; 0 = not
    /// by steps. Default: 0.
    pub checkpoint_steps: u64,
    /// Write `checkpoint.bin` every this many minutes of wall time (flow cases), and at the
    /// end, >= 0; 0 = not by time. Default: 0. (SIGINT/SIGTERM always write one.)
    pub checkpoint_minutes: f64,
}

impl Default for Output {
    fn default() -> Output {
        Output {
            interval: 0.0,
            snapshots: false,
            probe_interval: 0.0,
            checkpoint_steps: 0,
            checkpoint_minutes: 0.0,
        }
    }
}

/// `[petsc]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Petsc {
    /// PETSc options, e.g. `"-ppe_ksp_type gmres -ppe_pc_type bjacobi"`. Default: empty.
    pub options: String,
}

fn default_courant() -> f64 {
    0.2
}

fn default_speed_limit_over_u_ref() -> f64 {
    50.0
}

fn default_time_mode() -> TimeMode {
    TimeMode::Transient
}

fn default_steady_tolerance() -> f64 {
    1e-8
}

fn default_probe_sampling() -> ProbeSampling {
    ProbeSampling::NearestFluid
}
