//! chlmps: a distributed solver for incompressible free-surface flow with the moving particle
//! semi-implicit (MPS) method, in the MPS-HS-CHL-ECS-GC form of Khayyer, Gotoh et al. (2015).
#![deny(unsafe_code)]

pub mod boundary;
pub mod case;
pub mod checkpoint;
pub mod cli;
pub mod domain;
pub mod first_rank;
pub mod fluid;
pub mod geometry;
pub mod kernel;
pub mod neighbours;
pub mod operators;
pub mod output;
pub mod paper;
pub mod particles;
pub mod petsc;
pub mod ppe;
pub mod scenarios;
pub mod summary;
pub mod timing;
