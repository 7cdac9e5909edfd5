//! `[geometry]`: the shape of the problem, an internally tagged enum on `kind`.
//!
//! Lengths are in metres. Coordinates: x to the right, y up; gravity acts in -y.

use serde::{Deserialize, Serialize};

/// The problem's shape, chosen by `kind`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Geometry {
    /// A rectangular tank with a water column (§4.1, §4.2; also a dam break).
    Tank(TankGeometry),
    /// A vertical jet falling onto a horizontal plate (§4.3, §4.4).
    Jet(JetGeometry),
    /// The classic dam break: a water column of width a and height 2a collapsing in a tank
    /// (Martin & Moyce 1952; Koshizuka & Oka 1996). Built as a [`TankGeometry`].
    DamBreak(DamBreakGeometry),
    /// Monaghan's (1994) elliptical drop: a free circular patch stretched by a linear
    /// velocity field, with an exact solution (not in the paper; a check of the projection).
    EllipticalDrop(EllipticalDropGeometry),
    /// The unit-square diffusion test of §4.5.
    UnitSquare(UnitSquareGeometry),
    /// A 5-point finite-difference Poisson problem with a manufactured solution.
    GridPoisson(GridPoissonGeometry),
}

/// An axis-aligned box `[min, max]` (both ends included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingBox {
    pub min: [f64; 2],
    pub max: [f64; 2],
}

impl BoundingBox {
    /// Whether `point` lies inside or on the box, up to a relative tolerance of 1e-9 of its
    /// size.
    pub fn contains(&self, point: [f64; 2]) -> bool {
        (0..2).all(|axis| {
            let slack = 1e-9
                * (self.max[axis] - self.min[axis])
                    .abs()
                    .max(f64::MIN_POSITIVE);
            point[axis] >= self.min[axis] - slack && point[axis] <= self.max[axis] + slack
        })
    }
}

/// A tank whose inner walls span `[0, length] x [0, height]`; the water column fills
/// `[0, water_column_width] x [0, water_depth]`. Wall and dummy particle layers lie outside
/// that box (below the bottom, left of x = 0, right of x = length).
///
/// The paper's Fig. 1 (§4.1, §4.2): 600 mm long, water depth 100 mm; the tank height is not
/// given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankGeometry {
    /// Inner length of the tank (m). Required. Paper: 0.6.
    pub length: f64,
    /// Height of the still water (m). Required; must be <= `height`. Paper: 0.1.
    pub water_depth: f64,
    /// Inner height of the side walls (m). Required. Paper: not given.
    pub height: f64,
    /// Width of the water column from the left wall (m); less than `length` makes a dam break.
    /// Default: `length` (the tank is full across).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub water_column_width: Option<f64>,
    /// Layers of wall particles (PPE unknowns). Default: 1.
    #[serde(default = "default_wall_layers")]
    pub wall_layers: u32,
    /// Layers of dummy particles behind the wall layers (count in the PND, not unknowns).
    /// Default: 2.
    #[serde(default = "default_dummy_layers")]
    pub dummy_layers: u32,
}

impl TankGeometry {
    /// The water column's width: `water_column_width`, or `length` when not given.
    pub fn water_column_width(&self) -> f64 {
        self.water_column_width.unwrap_or(self.length)
    }
}

/// The dam break of Martin & Moyce (1952) and Koshizuka & Oka (1996): the water column
/// `[0, column_width] x [0, column_height]` against the left wall of a tank whose inner box
/// is `[0, tank_length] x [0, tank_height]`, released at t = 0. Martin & Moyce's n^2 = 2 is
/// `column_height = 2 column_width`; Koshizuka & Oka: a = 0.146 m, tank 4a long.
///
/// The particles are those of the tank ([`DamBreakGeometry::tank`]): the same lattice,
/// walls and dummies. What makes it a dam break beyond that is the measurement
/// (`src/scenarios/dambreak_front.rs`): the surge front and the column height against time,
/// non-dimensional with a.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreakGeometry {
    /// Width a of the water column (m). Required. Koshizuka & Oka: 0.146; Martin & Moyce:
    /// 2.25 in = 0.05715 and 4.5 in.
    pub column_width: f64,
    /// Height of the water column (m). Default: 2 `column_width` (Martin & Moyce's n^2 = 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column_height: Option<f64>,
    /// Inner length of the tank (m); must be > `column_width`. Required. Koshizuka & Oka:
    /// 4a = 0.584.
    pub tank_length: f64,
    /// Inner height of the side walls (m); must be >= the column height. Default: the
    /// column height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tank_height: Option<f64>,
    /// Layers of wall particles (PPE unknowns). Default: 1.
    #[serde(default = "default_wall_layers")]
    pub wall_layers: u32,
    /// Layers of dummy particles behind the wall layers. Default: 2.
    #[serde(default = "default_dummy_layers")]
    pub dummy_layers: u32,
}

impl DamBreakGeometry {
    /// The column height: `column_height`, or 2 `column_width`.
    pub fn column_height(&self) -> f64 {
        self.column_height.unwrap_or(2.0 * self.column_width)
    }

    /// The tank height: `tank_height`, or the column height.
    pub fn tank_height(&self) -> f64 {
        self.tank_height.unwrap_or_else(|| self.column_height())
    }

    /// The same problem as a tank with a narrow water column.
    pub fn tank(&self) -> TankGeometry {
        TankGeometry {
            length: self.tank_length,
            water_depth: self.column_height(),
            height: self.tank_height(),
            water_column_width: Some(self.column_width),
            wall_layers: self.wall_layers,
            dummy_layers: self.dummy_layers,
        }
    }
}

/// A jet of width `jet_width` moving down at `jet_velocity` from an inflow boundary at
/// `y = plate_distance` onto a plate whose surface is `y = 0`, from `x = -plate_length/2` to
/// `x = +plate_length/2`. The jet's axis is `x = 0`, so the stagnation point is `(0, 0)`.
/// The inflow is `inflow_layers` layers of particles above `y = plate_distance` that move at
/// the jet velocity and feed the fluid; particles past the plate's ends leave (outflow).
///
/// Paper: §4.3 W = 0.2, D = 2.5 W, U = 1.32; §4.4 W = 0.2, D = 1.0 W, U = 1.0. The plate
/// length and the number of inflow layers are not given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JetGeometry {
    /// Jet width W (m). Required. Paper: 0.2.
    pub jet_width: f64,
    /// Distance D from the inflow boundary to the plate surface (m). Required.
    /// Paper: 0.5 (§4.3), 0.2 (§4.4).
    pub plate_distance: f64,
    /// Total plate length, centred on the jet axis (m); must be >= `jet_width`. Required.
    /// Paper: not given.
    pub plate_length: f64,
    /// Jet velocity U (m/s), downwards. Required. Paper: 1.32 (§4.3), 1.0 (§4.4).
    pub jet_velocity: f64,
    /// Layers of inflow particles. Default: 4 (covers the kernel radius 2.4 d0).
    #[serde(default = "default_inflow_layers")]
    pub inflow_layers: u32,
    /// Layers of plate wall particles (PPE unknowns). Default: 1.
    #[serde(default = "default_wall_layers")]
    pub wall_layers: u32,
    /// Layers of plate dummy particles below the wall layers. Default: 2.
    #[serde(default = "default_dummy_layers")]
    pub dummy_layers: u32,
    /// How the inflow particles' pressure is held. Default: `"solved"`. Paper: not given.
    #[serde(default)]
    pub inflow_pressure: InflowPressure,
    /// Where the inflow's new rows are created. Default: `"lattice"`. Paper: not given.
    #[serde(default)]
    pub inflow_rows: InflowRows,
}

/// Where a jet's new inflow rows are placed (see [`JetGeometry::inflow_rows`]). The paper
/// (§4.4) displaces "the initial 5 layers of inflow boundary particles" and does not say
/// whether that disorder reaches past the first rows the inflow releases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InflowRows {
    /// On the lattice columns at the nominal row height: a disorder of the initial inflow
    /// layers leaves with the first rows released (the jet's front) and the rest of the jet
    /// is regular.
    #[default]
    Lattice,
    /// Each new row repeats the displacements of the row released `inflow_layers` rows before
    /// it, as when every inflow particle is recycled to the top once released: the initial
    /// disorder of the inflow layers is fed into the jet for the whole run.
    Recycled,
}

/// The pressure of the jet's inflow particles (see [`JetGeometry::inflow_pressure`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InflowPressure {
    /// PPE unknowns like the fluid: the inflow carries the pressure of the flow it feeds
    /// (at D = W, inside the stagnation field, 200-300 Pa in its lowest rows on the axis).
    #[default]
    Solved,
    /// Dirichlet p = 0, as at a free jet's exit. Close to the plate the inflow still adds
    /// head: it moves at U where the flow below it is slower, and p jumps across its lower
    /// face (README, "Steady pressure").
    Zero,
}

/// Monaghan's (1994) elliptical drop: at t = 0 a circular patch of fluid of radius `radius`
/// centred on the origin, no walls, no gravity, inviscid, moving with the divergence-free
/// linear field `u = (A0 x, -A0 y)`, `A0 = stretch_rate`. It stays an ellipse whose semi-axes
/// and pressure field are known exactly (`src/scenarios/elliptical_drop.rs`): a check of the
/// free-surface projection, HL against CHL, against an exact solution.
///
/// The fluid particles are the lattice nodes `(i d0, j d0)` with `i^2 + j^2 <= (radius/d0)^2`
/// (about `pi (radius/d0)^2` of them, one at the centre).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EllipticalDropGeometry {
    /// Radius R of the patch at t = 0 (m). Required. Monaghan: 1.0.
    pub radius: f64,
    /// Stretch rate A0 (1/s), > 0: the patch stretches along x and thins along y.
    /// Required. The flow is the same in A0 t for every A0 (p scales with A0^2).
    pub stretch_rate: f64,
}

/// The §4.5 diffusion test: the square `[0, side]^2`, particles at the lattice nodes
/// `(i D, j D)`, `i, j = 0..divisions`, `D = side / divisions`; the nodes on the sides are
/// Dirichlet particles (`phi = x` on `y = 0`, corner `(side, 0)` included; 0 on the other
/// sides) with no outer layers; `phi = 0` inside at t = 0. Solves
/// `d phi/dt = diffusivity * lap phi`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitSquareGeometry {
    /// Side length L (m). Default: 1.0 (the paper's unit square).
    #[serde(default = "default_unit_side")]
    pub side: f64,
    /// Divisions per side N = L/D (particles per side: N + 1). Required. Paper: 10, 100.
    pub divisions: u32,
    /// Diffusion coefficient (m^2/s). Default: 1.0 (the paper gives none; the steady state
    /// does not depend on it).
    #[serde(default = "default_diffusivity")]
    pub diffusivity: f64,
}

impl UnitSquareGeometry {
    /// Particle spacing D = side / divisions.
    pub fn spacing(&self) -> f64 {
        self.side / f64::from(self.divisions)
    }
}

/// A manufactured solution of `lap u = f` on `[0, side]^2` with Dirichlet data from `u`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ManufacturedSolution {
    /// `u = sin(pi x/side) sin(pi y/side)`, `f = -2 (pi/side)^2 u`: second-order error.
    SinSin,
    /// `u = x^2 + y^2`, `f = 4`: the 5-point stencil is exact, so the error is the solver's.
    Quadratic,
}

/// `n x n` cells of size `h = side / cells` on `[0, side]^2`, unknowns at the
/// `(cells - 1)^2` interior nodes, the 5-point Laplacian, Dirichlet values from the exact
/// solution on the boundary nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridPoissonGeometry {
    /// Cells per side n (>= 2). Required.
    pub cells: u32,
    /// Side length (m). Default: 1.0.
    #[serde(default = "default_unit_side")]
    pub side: f64,
    /// The manufactured solution. Default: `"sin-sin"`.
    #[serde(default = "default_manufactured_solution")]
    pub solution: ManufacturedSolution,
}

impl GridPoissonGeometry {
    /// Grid spacing h = side / cells.
    pub fn spacing(&self) -> f64 {
        self.side / f64::from(self.cells)
    }
}

impl Geometry {
    /// The `kind` string as written in the case file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Geometry::Tank(_) => "tank",
            Geometry::Jet(_) => "jet",
            Geometry::DamBreak(_) => "dam-break",
            Geometry::EllipticalDrop(_) => "elliptical-drop",
            Geometry::UnitSquare(_) => "unit-square",
            Geometry::GridPoisson(_) => "grid-poisson",
        }
    }

    /// Whether the problem is solved with particles (all but `grid-poisson`).
    pub fn uses_particles(&self) -> bool {
        !matches!(self, Geometry::GridPoisson(_))
    }

    /// Whether the problem is a free-surface flow (tank, jet, drop) rather than a scalar
    /// field.
    pub fn is_flow(&self) -> bool {
        matches!(
            self,
            Geometry::Tank(_)
                | Geometry::Jet(_)
                | Geometry::DamBreak(_)
                | Geometry::EllipticalDrop(_)
        )
    }

    /// The tank of a tank or dam-break geometry (walls on three sides, open above).
    pub fn as_tank(&self) -> Option<TankGeometry> {
        match self {
            Geometry::Tank(tank) => Some(tank.clone()),
            Geometry::DamBreak(dam) => Some(dam.tank()),
            _ => None,
        }
    }

    /// Top-level sections of the case file this geometry does not use (and rejects).
    pub fn unused_sections(&self) -> &'static [&'static str] {
        match self {
            Geometry::Tank(_)
            | Geometry::Jet(_)
            | Geometry::DamBreak(_)
            | Geometry::EllipticalDrop(_) => &[],
            Geometry::UnitSquare(_) => &["physics"],
            Geometry::GridPoisson(_) => &["physics", "particles", "scheme", "time", "initial"],
        }
    }

    /// The region where probes may sit: the tank's inner box, the jet's box between plate
    /// and inflow over the plate's length, the drop's initial circle's bounding square, the
    /// square.
    pub fn bounding_box(&self) -> BoundingBox {
        match self {
            Geometry::Tank(tank) => BoundingBox {
                min: [0.0, 0.0],
                max: [tank.length, tank.height],
            },
            Geometry::DamBreak(dam) => BoundingBox {
                min: [0.0, 0.0],
                max: [dam.tank_length, dam.tank_height()],
            },
            Geometry::Jet(jet) => BoundingBox {
                min: [-0.5 * jet.plate_length, 0.0],
                max: [0.5 * jet.plate_length, jet.plate_distance],
            },
            Geometry::EllipticalDrop(drop) => BoundingBox {
                min: [-drop.radius, -drop.radius],
                max: [drop.radius, drop.radius],
            },
            Geometry::UnitSquare(square) => BoundingBox {
                min: [0.0, 0.0],
                max: [square.side, square.side],
            },
            Geometry::GridPoisson(grid) => BoundingBox {
                min: [0.0, 0.0],
                max: [grid.side, grid.side],
            },
        }
    }
}

fn default_wall_layers() -> u32 {
    1
}

fn default_dummy_layers() -> u32 {
    2
}

fn default_inflow_layers() -> u32 {
    4
}

fn default_unit_side() -> f64 {
    1.0
}

fn default_diffusivity() -> f64 {
    1.0
}

fn default_manufactured_solution() -> ManufacturedSolution {
    ManufacturedSolution::SinSin
}
