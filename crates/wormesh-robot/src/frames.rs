//! A gait as the firmware's CAN messages: the global wave (w, beta) and every JM's motor
//! wave through the mechanism (docs/can-protocol.md).

use thiserror::Error;
use wormesh_core::{Formation, Gait};
use wormesh_firmware::can::{self, CanFrame, Message};

/// What the host side of the bus cannot do.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RobotError {
    /// The protocol addresses at most 64 JMs.
    #[error("the formation has {0} JMs: the CAN protocol addresses at most {max}", max = can::id::MAX)]
    TooManyJms(usize),
    /// A value the protocol cannot carry.
    #[error("{message} cannot be sent ({reason}): motor amplitudes must be within 0..65.535 rad, w within 0..65.535 rad/s")]
    Encode {
        /// The message, as debug text.
        message: String,
        /// The encoder's reason.
        reason: String,
    },
    /// The bus failed.
    #[error("CAN bus: {0}")]
    Bus(String),
}

/// The messages of a gait (version `version`): the global wave, then one per JM (JMs the
/// gait leaves inactive get a zero wave).
pub fn gait_messages(
    formation: &Formation,
    gait: &Gait,
    version: u8,
) -> Result<Vec<Message>, RobotError> {
    if formation.jms().len() > can::id::MAX as usize {
        return Err(RobotError::TooManyJms(formation.jms().len()));
    }
    let mut messages = vec![Message::GaitGlobal {
        version,
        w: gait.w as f32,
        beta: gait.beta as f32,
    }];
    for k in 0..formation.jms().len() {
        let m = gait.motor_wave(k);
        messages.push(Message::GaitJm {
            version,
            jm: k as u8,
            a_m: m.map(|m| m.a_m as f32).unwrap_or(0.0),
            delta: m.map(|m| m.delta as f32).unwrap_or(0.0),
            psi: m.map(|m| m.psi as f32).unwrap_or(0.0),
        });
    }
    Ok(messages)
}

/// The CAN frames of [`gait_messages`].
pub fn gait_frames(
    formation: &Formation,
    gait: &Gait,
    version: u8,
) -> Result<Vec<CanFrame>, RobotError> {
    gait_messages(formation, gait, version)?
        .iter()
        .map(encode)
        .collect()
}

/// One message as a frame.
pub fn encode(m: &Message) -> Result<CanFrame, RobotError> {
    m.encode().map_err(|e| RobotError::Encode {
        message: format!("{m:?}"),
        reason: format!("{e:?}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{candump, Loopback, Transport};
    use std::time::Duration;

    #[test]
    fn a_gait_crosses_a_loopback_bus_and_drives_a_node() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let mut bus = Loopback::default();
        for frame in gait_frames(&f, &g, 3).unwrap() {
            bus.send(&frame).unwrap();
        }
        bus.send(&encode(&Message::Start { version: 3 }).unwrap())
            .unwrap();
        // The node of CM 0 drives the JMs that leave M11.
        let jms: Vec<u8> = f
            .jms()
            .iter()
            .enumerate()
            .filter(|(_, m)| m.from == 0)
            .map(|(k, _)| k as u8)
            .collect();
        let mut node = wormesh_firmware::Node::new(wormesh_firmware::NodeConfig {
            node: 0,
            jms: [jms.first().copied(), jms.get(1).copied()],
            ..Default::default()
        });
        while let Some(frame) = bus.recv(Duration::ZERO).unwrap() {
            node.on_message(&Message::decode(&frame).unwrap());
        }
        assert_eq!(node.state(), wormesh_firmware::NodeState::Synchronising);
        // Its targets are the gait's motor waves (to the protocol's resolution): the
        // active X JM that leaves M11 (Mjx1) at phase 0.
        let slot = jms
            .iter()
            .position(|&k| g.wave(k as usize).is_some())
            .unwrap();
        let m = g.motor_wave(jms[slot] as usize).unwrap();
        let t = node.targets();
        let want = m.a_m * m.psi.sin();
        assert!(
            (t[slot][0] as f64 - want).abs() < 2e-3,
            "{} vs {want}",
            t[slot][0]
        );
        assert_eq!(candump(&encode(&Message::Stop).unwrap()), "010#00");
    }
}
