//! Particle operators of the MPS-HS-(HL|CHL)-ECS-GC method (see method.md).
//!
//! Every operator works on one target particle `i`, its neighbour list (`0 < r_ij <= re`, from
//! [`crate::neighbours`]) and the position/value arrays of the particle store (owned + halo),
//! with `r_ij = r_j - r_i`. Functions that fill rows write into caller-provided buffers.

pub mod accuracy;
pub mod clouds;
pub mod corrective;
pub mod divergence;
pub mod gradient;
pub mod laplacian;
pub mod lattice;
pub mod pnd;
pub use laplacian::LaplacianScheme;
