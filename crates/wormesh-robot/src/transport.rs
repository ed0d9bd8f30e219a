//! The CAN bus as the host sees it.

use crate::RobotError;
use embedded_can::{Frame, Id};
use std::collections::VecDeque;
use std::time::Duration;
use wormesh_firmware::can::CanFrame;

/// A CAN bus the host can use.
pub trait Transport {
    /// Sends one frame.
    fn send(&mut self, frame: &CanFrame) -> Result<(), RobotError>;
    /// Receives one frame, waiting at most `timeout`; None on timeout.
    fn recv(&mut self, timeout: Duration) -> Result<Option<CanFrame>, RobotError>;
}

/// A loopback bus: what is sent is received (tests, dry runs).
#[derive(Debug, Default)]
pub struct Loopback {
    /// Frames in flight.
    pub frames: VecDeque<CanFrame>,
}

impl Transport for Loopback {
    fn send(&mut self, frame: &CanFrame) -> Result<(), RobotError> {
        self.frames.push_back(*frame);
        Ok(())
    }
    fn recv(&mut self, _timeout: Duration) -> Result<Option<CanFrame>, RobotError> {
        Ok(self.frames.pop_front())
    }
}

/// A frame in candump's notation, `020#0100A0...`.
pub fn candump(frame: &impl Frame) -> String {
    let id = match frame.id() {
        Id::Standard(s) => format!("{:03X}", s.as_raw()),
        Id::Extended(e) => format!("{:08X}", e.as_raw()),
    };
    let data: String = frame.data().iter().map(|b| format!("{b:02X}")).collect();
    format!("{id}#{data}")
}
