//! The problems a case file can describe, each building its own data and running its own loop.
pub mod dambreak_front;
pub mod diffusion;
pub mod diffusion_exact;
pub mod elliptical_drop;
pub mod flow;
pub mod flow_meter;
pub mod flow_probes;
pub mod grid_poisson;
pub mod step_failure;
