//! # wormesh-sim
//!
//! Contact simulation of WORMESH-II mesh robots. The shape-driven engine moves the body
//! from its prescribed shape (the core's closed mesh shape) and the ground forces alone:
//! compliant normal contacts, Coulomb friction, gravity (docs/simulation.md).
#![warn(missing_docs)]

pub mod body_model;
pub mod engine;
pub mod support;
pub mod terrain;

pub use body_model::BodyModel;
pub use engine::{Mode, SimConfig, SimError, Simulation};
pub use terrain::{Terrain, TerrainSpec};
