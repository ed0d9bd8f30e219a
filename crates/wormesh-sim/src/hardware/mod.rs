//! The robot's hardware as the firmware drive sees it: DC motors behind gearboxes and the
//! CM nodes on a simulated CAN bus (latency, frame loss, per-node clock drift).

pub mod bus;
pub mod motor;

pub use bus::{BusConfig, MeshBus};
pub use motor::{DcMotor, MotorParams};
