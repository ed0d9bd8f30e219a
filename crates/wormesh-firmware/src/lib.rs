//! # wormesh-firmware
//!
//! The control module (CM) firmware core of WORMESH-II ("System integration", Fig. 5):
//! per joint module motor, the motor angle target from the gait through the two-motor
//! mechanism, a PID position loop to a signed PWM duty and H-bridge mode (BD6221),
//! potentiometer counts to angle; the node state machine with its watchdog; the CAN
//! protocol that carries gaits, start and stop, time synchronisation, telemetry,
//! heartbeat and faults (docs/can-protocol.md).
//!
//! `#![no_std]` and no heap: it builds for a microcontroller as it does for the host,
//! where the simulator runs the same code. Units: rad, s, f32.
#![no_std]
#![warn(missing_docs)]

pub mod can;
pub mod hbridge;
pub mod node;
pub mod pid;
pub mod pot;
pub mod wave;

pub use can::{CanFrame, DecodeError, Message};
pub use node::{Fault, Node, NodeConfig, NodeState};
pub use pid::Pid;
