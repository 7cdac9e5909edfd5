//! Free-surface flow by the semi-implicit projection MPS-HS-(HL|CHL)-ECS-GC.
pub mod collision;
mod correctives;
pub mod dummies;
pub mod model;
pub mod report;
pub mod shifting;
pub mod sources;
pub mod step;

pub use model::FluidModel;
pub use report::{StepFailure, StepReport};
pub use step::ProjectionStep;
