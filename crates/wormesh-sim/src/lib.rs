//! # wormesh-sim
//!
//! Contact simulation of WORMESH-II mesh robots (docs/simulation.md). The shape-driven
//! engine moves the body from its prescribed shape (the core's closed mesh shape) and the
//! ground forces alone: compliant normal contacts, Coulomb friction, gravity. The
//! joint-level engine ([`Simulation::joint_level`], [`engine::rapier`]) simulates every
//! module as a rigid body in rapier3d, its joints driven by servos or by the firmware
//! nodes on a simulated CAN bus ([`drive`]).
//!
//! ```
//! use wormesh_core::analysis::summarize;
//! use wormesh_core::{Formation, Gait};
//! use wormesh_sim::{BodyModel, SimConfig, Simulation, TerrainSpec};
//!
//! let imc = Formation::imc();
//! let gait = Gait::preset("fig9e", &imc).unwrap();
//! let ground = TerrainSpec::default().build().unwrap();
//! let model = BodyModel::build(&imc, &gait, 64, 20);
//! let config = SimConfig { cycles: 2.0, ..SimConfig::default() };
//! let mut sim = Simulation::new(&imc, &gait, ground.as_ref(), &model, config).unwrap();
//! while !sim.done() {
//!     sim.step().unwrap();
//! }
//! let s = summarize(&sim.trajectory, gait.period(), 1).unwrap();
//! // Fig. 9e (beta = pi): transverse motion only, towards x < 0 for sigma = 0.5 pi (C2).
//! assert!(s.v_x < 0.0 && s.v_y.abs() < 0.05 * s.v_x.abs());
//! ```
#![warn(missing_docs)]

pub mod body_model;
pub mod drive;
pub mod engine;
pub mod support;
pub mod terrain;

pub use body_model::BodyModel;
pub use engine::{JointStats, Mode, SimConfig, SimError, Simulation};
pub use terrain::{Terrain, TerrainSpec};
