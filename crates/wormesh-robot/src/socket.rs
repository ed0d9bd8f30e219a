//! Linux SocketCAN (cargo feature `socketcan`).

use crate::{RobotError, Transport};
use socketcan::{CanSocket, EmbeddedFrame, Socket};
use std::time::Duration;
use wormesh_firmware::can::CanFrame;

/// A SocketCAN interface (`can0`).
pub struct SocketCan(CanSocket);

impl SocketCan {
    /// Opens `interface`.
    pub fn open(interface: &str) -> Result<Self, RobotError> {
        CanSocket::open(interface)
            .map(Self)
            .map_err(|e| RobotError::Bus(format!("opening SocketCAN interface {interface}: {e}")))
    }
}

impl Transport for SocketCan {
    fn send(&mut self, frame: &CanFrame) -> Result<(), RobotError> {
        let f = socketcan::CanFrame::new(frame.id(), frame.data())
            .ok_or_else(|| RobotError::Bus("a frame SocketCAN cannot hold".into()))?;
        self.0
            .write_frame(&f)
            .map_err(|e| RobotError::Bus(format!("writing a CAN frame: {e}")))
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<CanFrame>, RobotError> {
        self.0
            .set_read_timeout(timeout)
            .map_err(|e| RobotError::Bus(format!("setting the read timeout: {e}")))?;
        match self.0.read_frame() {
            Ok(f) => Ok(CanFrame::new(
                EmbeddedFrame::id(&f),
                EmbeddedFrame::data(&f),
            )),
            Err(e)
                if e.kind() == std::io::ErrorKind::WouldBlock
                    || e.kind() == std::io::ErrorKind::TimedOut =>
            {
                Ok(None)
            }
            Err(e) => Err(RobotError::Bus(format!("reading a CAN frame: {e}"))),
        }
    }
}
