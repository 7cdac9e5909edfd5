//! The case file: a TOML description of one run, read once at start-up.
//!
//! ```toml
//! [case]
//! name = "hydrostatic"
//!
//! [geometry]
//! kind = "tank"
//! length = 0.6
//! water_depth = 0.1
//! height = 0.2
//!
//! [particles]
//! d0 = 0.01
//!
//! [time]
//! end = 0.4
//! dt_max = 2e-5
//! ```
//!
//! [`Case::load`] reads, parses (serde, unknown fields rejected everywhere) and validates;
//! every error names the file, line, column, field path and reason (see [`CaseError`]).
//! The sections and their defaults are documented on the types: [`Case`], [`Geometry`],
//! [`Physics`], [`Particles`], [`Scheme`], [`TimeControl`], [`Initial`], [`Probe`],
//! [`Output`], [`Petsc`].

mod error;
mod geometry;
mod load;
mod physics;
mod schema;
mod source_map;
mod summary;
mod validate;

#[cfg(test)]
mod tests_errors;
#[cfg(test)]
mod tests_examples;

pub use error::{CaseError, CaseErrorKind, CaseIssue, Location};
pub use geometry::{
    BoundingBox, DamBreakGeometry, EllipticalDropGeometry, Geometry, GridPoissonGeometry,
    InflowPressure, InflowRows, JetGeometry, ManufacturedSolution, TankGeometry,
    UnitSquareGeometry,
};
pub use physics::{
    body_force, ConstantGravity, Excitation, ExponentialGravity, Gravity, Physics,
    SinusoidalGravity, SwayExcitation, EARTH_GRAVITY,
};
pub use schema::pressure_matrix_is_symmetric;
pub use schema::{
    Case, CaseInfo, Collision, CorrectionSupport, Disorder, DisorderDirection,
    DisorderDistribution, DummyPressure, GradientScheme, HsDivergence, Initial,
    LaplacianNormalisation, Output, Particles, Petsc, Probe, ProbeQuantity, ProbeSampling, Scheme,
    Shifting, TimeControl, TimeMode, WallSurface,
};
pub use validate::FieldProblem;

use std::path::Path;

impl Case {
    /// Reads, parses and validates the case file at `path`.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        Case::load_with_text(path).map(|(case, _)| case)
    }

    /// [`Case::load`], and the file's text as it was read.
    pub fn load_with_text(path: &Path) -> Result<(Case, String), CaseError> {
        let text = Case::read_text(path)?;
        let case = Case::from_str(&text, path)?;
        Ok((case, text))
    }

    /// The text of the case file at `path` (not parsed).
    pub fn read_text(path: &Path) -> Result<String, CaseError> {
        std::fs::read_to_string(path)
            .map_err(|error| CaseError::unreadable(&path.display().to_string(), &error))
    }

    /// Parses and validates `text`; `path_for_messages` names the file in errors.
    pub fn from_str(text: &str, path_for_messages: &Path) -> Result<Case, CaseError> {
        load::parse_and_validate(text, &path_for_messages.display().to_string())
    }

    /// Range and consistency problems of this case (what [`Case::load`] checks after
    /// parsing, except which sections the file writes). Empty when the case is valid.
    pub fn problems(&self) -> Vec<FieldProblem> {
        validate::problems(self)
    }

    /// Lattice spacing: d0 for particle geometries, h for `grid-poisson`.
    pub fn spacing(&self) -> Option<f64> {
        match &self.geometry {
            Geometry::GridPoisson(grid) => Some(grid.spacing()),
            Geometry::UnitSquare(square) => Some(self.particles.d0.unwrap_or(square.spacing())),
            Geometry::Tank(_)
            | Geometry::Jet(_)
            | Geometry::DamBreak(_)
            | Geometry::EllipticalDrop(_) => self.particles.d0,
        }
    }

    /// Kernel radius re = re_over_d0 * d0 (m), for particle geometries.
    pub fn influence_radius(&self) -> Option<f64> {
        if !self.geometry.uses_particles() {
            return None;
        }
        self.spacing().map(|d0| d0 * self.particles.re_over_d0)
    }

    /// The case with every default written out, as TOML (for the run's record); sections
    /// the geometry does not use are left out, so the text loads again.
    pub fn to_toml_string(&self) -> String {
        let mut table = toml::Table::try_from(self).expect("a Case always serializes to TOML");
        for section in self.geometry.unused_sections() {
            table.remove(*section);
        }
        toml::to_string(&table).expect("a TOML table always serializes")
    }
}
