//! # wormesh-robot
//!
//! The host side of the robot's CAN bus (docs/can-protocol.md): a gait as the messages
//! the firmware nodes run ([`gait_messages`], the same frames the simulated bus of
//! `wormesh-sim` carries), the bus [`Master`] (gait, changes, beacons, the halt), the bus
//! itself ([`Transport`]: a [`Loopback`] for dry runs and tests, Linux SocketCAN behind
//! the cargo feature `socketcan`), and the closed loop on the robot ([`follow`]) with
//! its pose sources ([`pose_source`]).
//!
//! ```
//! use wormesh_core::{Formation, Gait};
//! use wormesh_robot::{candump, gait_frames, Loopback, Transport};
//!
//! let imc = Formation::imc();
//! let table3 = Gait::preset("table3", &imc).unwrap();
//! let mut bus = Loopback::default();
//! for frame in gait_frames(&imc, &table3, 1).unwrap() {
//!     bus.send(&frame).unwrap();
//! }
//! // The global frame (w, beta), then one per JM.
//! assert_eq!(bus.frames.len(), 1 + imc.jms().len());
//! assert!(candump(&bus.frames[0]).starts_with("080#"));
//! ```
#![warn(missing_docs)]

pub mod follow;
mod frames;
mod master;
pub mod pose_source;
#[cfg(feature = "socketcan")]
mod socket;
mod transport;

pub use frames::{
    encode, gait_frames, gait_messages, RobotError, PROTOCOL_MAX, PROTOCOL_RESOLUTION,
};
pub use master::{Master, REPEAT_PERIOD};
#[cfg(feature = "socketcan")]
pub use socket::SocketCan;
pub use transport::{candump, Loopback, Transport};
