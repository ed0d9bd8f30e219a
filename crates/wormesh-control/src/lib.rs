//! # wormesh-control
//!
//! Steering the mesh (docs/control.md). The paper's mesh moves "in any direction without
//! changing the joint sequence": Eq. 9 gives the speed across the active chains from
//! A_h and sigma, the speed along them from A_v and beta, the turning rate from the A_h
//! gradient, and either the X- or the Y-chains can be active. This crate inverts that
//! map and closes the loop, with no engine in it:
//!
//! * [`lattice`]: the gaits a controller chooses from;
//! * [`table`]: their motion over a cycle, measured with an engine or computed by a
//!   kinematic model (a [`VelocityTable`]);
//! * [`controller`]: from a wanted stride to a gait ([`GaitController`]);
//! * [`path`] and [`follower`]: paths and the cross-track law ([`Follower`]);
//! * [`mocap`]: the pose feedback as a motion-capture system gives it;
//! * [`pose_feed`]: poses from an external source (the robot's motion capture);
//! * [`pilot`]: the decision of each cycle, the same on a simulation and on the robot.
//!
//! The closed loop with an engine is `wormesh_study::follow`; on the robot,
//! `wormesh_robot::follow`.
#![warn(missing_docs)]

pub mod controller;
pub mod error;
pub mod follower;
pub mod lattice;
pub mod mocap;
pub mod path;
pub mod pilot;
pub mod pose_feed;
pub mod table;

pub use controller::{ControllerSettings, GaitController, Plan};
pub use error::ControlError;
pub use follower::{Follower, FollowerSettings, HeadingMode, Order};
pub use lattice::{GaitParams, Lattice};
pub use mocap::{MocapConfig, MotionCapture};
pub use path::Path;
pub use pilot::{Decision, GaitChange, Pilot};
pub use pose_feed::PoseFeed;
pub use table::{Stride, VelocityTable};
