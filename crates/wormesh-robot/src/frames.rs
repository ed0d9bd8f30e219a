//! A gait as the firmware's CAN messages: the global wave (w, beta) and every JM's motor
//! wave through the mechanism (docs/can-protocol.md).

use thiserror::Error;
use wormesh_core::{Formation, Gait, SpecError};
use wormesh_firmware::can::{self, CanFrame, Message};

/// The resolution of the protocol's w (rad/s) and A_m (rad): u16 in steps of 1e-3.
pub const PROTOCOL_RESOLUTION: f64 = 1e-3;
/// The largest w (rad/s) and A_m (rad) the protocol carries: 65535 steps of 1e-3.
pub const PROTOCOL_MAX: f64 = 65.535;

/// What the host side of the bus cannot do.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RobotError {
    /// The protocol addresses at most 64 JMs.
    #[error("the formation has {0} JMs: the CAN protocol addresses at most {max}", max = can::id::MAX)]
    TooManyJms(usize),
    /// The gait has no motor level (a sigma or an A_h the mechanism cannot make).
    #[error("the gait cannot run on the motors: {0}")]
    Spec(#[from] SpecError),
    /// A gait value outside what the protocol carries (checked before encoding).
    #[error("`{field}` = {value} cannot be sent on the CAN bus: allowed {allowed}")]
    OutOfRange {
        /// The field (`w`, `Mjy1 A_m`).
        field: String,
        /// The value, with its unit.
        value: String,
        /// The protocol's range and resolution.
        allowed: String,
    },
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
    /// The pose source failed or said nothing.
    #[error("{0}")]
    Pose(String),
}

/// Checks that `value` (a w in rad/s or an A_m in rad) is one the protocol carries: at
/// least its resolution 1e-3 (else it would be sent as 0; an A_m may be exactly 0) and at
/// most 65.535.
fn check_milli(field: &str, value: f64, unit: &str, zero_ok: bool) -> Result<(), RobotError> {
    let fits = value.is_finite()
        && value <= PROTOCOL_MAX
        && (value >= PROTOCOL_RESOLUTION || (zero_ok && value == 0.0));
    if fits {
        return Ok(());
    }
    Err(RobotError::OutOfRange {
        field: field.into(),
        value: format!("{value} {unit}"),
        allowed: format!(
            "{}[{PROTOCOL_RESOLUTION}, {PROTOCOL_MAX}] {unit}: the protocol sends it as a u16 in steps of {PROTOCOL_RESOLUTION} \
             {unit} (docs/can-protocol.md), so a smaller value would arrive as 0",
            if zero_ok { "0 or " } else { "" }
        ),
    })
}

/// The messages of a gait (version `version`): the global wave, then one per JM (JMs the
/// gait leaves inactive get a zero wave).
///
/// An error, before anything is encoded, when the gait has no motor level
/// ([`Gait::check_motor_level`]: a sigma other than 0.5 pi and 1.5 pi, or A_h > A_v with
/// the linear mechanism) or a value is outside the protocol (w or A_m below its
/// resolution 1e-3 or above 65.535). An active JM never gets a zero wave it was not given.
pub fn gait_messages(
    formation: &Formation,
    gait: &Gait,
    version: u8,
) -> Result<Vec<Message>, RobotError> {
    if formation.jms().len() > can::id::MAX as usize {
        return Err(RobotError::TooManyJms(formation.jms().len()));
    }
    check_milli("w", gait.w, "rad/s", false)?;
    let mut messages = vec![Message::GaitGlobal {
        version,
        w: gait.w as f32,
        beta: gait.beta as f32,
    }];
    for (k, jm) in formation.jms().iter().enumerate() {
        let (a_m, delta, psi) = match gait.motor_wave(k)? {
            Some(m) => {
                check_milli(&format!("{} A_m", jm.name), m.a_m, "rad", true)?;
                (m.a_m as f32, m.delta as f32, m.psi as f32)
            }
            None => (0.0, 0.0, 0.0),
        };
        messages.push(Message::GaitJm {
            version,
            jm: k as u8,
            a_m,
            delta,
            psi,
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
        let m = g.motor_wave(jms[slot] as usize).unwrap().unwrap();
        let t = node.targets();
        let want = m.a_m * m.psi.sin();
        assert!(
            (t[slot][0] as f64 - want).abs() < 2e-3,
            "{} vs {want}",
            t[slot][0]
        );
        assert_eq!(candump(&encode(&Message::Stop).unwrap()), "010#00");
    }

    fn gait(preset: &str, sets: &[&str], f: &Formation) -> Gait {
        let mut s = wormesh_core::gait::presets::spec("gait", preset).unwrap();
        for set in sets {
            s.set(set).unwrap();
        }
        Gait::resolve(&s, f).unwrap()
    }

    fn jm_waves(messages: &[Message]) -> Vec<(f32, f32, f32)> {
        messages
            .iter()
            .filter_map(|m| match *m {
                Message::GaitJm {
                    a_m, delta, psi, ..
                } => Some((a_m, delta, psi)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn sigma_three_halves_pi_sends_the_motor_phase_difference_reversed() {
        // Today `--set sigma=1.5pi` sent the frames of sigma = 0.5 pi.
        let f = Formation::imc();
        let half = gait_messages(&f, &gait("table3", &[], &f), 1).unwrap();
        let flipped = gait_messages(&f, &gait("table3", &["sigma=1.5pi"], &f), 1).unwrap();
        assert_ne!(gait_frames(&f, &gait("table3", &[], &f), 1).unwrap(), {
            gait_frames(&f, &gait("table3", &["sigma=1.5pi"], &f), 1).unwrap()
        });
        let mut active = 0;
        for ((a, d, _), (b, e, _)) in jm_waves(&half).into_iter().zip(jm_waves(&flipped)) {
            assert_eq!(a, b);
            assert_eq!(d, -e);
            if a > 0.0 {
                active += 1;
                assert!(d > 0.0);
            }
        }
        assert_eq!(active, 6);
    }

    #[test]
    fn any_other_sigma_is_an_error_naming_sigma() {
        let f = Formation::imc();
        let err = gait_messages(&f, &gait("table3", &["sigma=0"], &f), 1)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`sigma`") && err.contains("0.5pi or 1.5pi"),
            "{err}"
        );
    }

    #[test]
    fn gait_messages_refuse_a_h_above_a_v_instead_of_zero_motors() {
        // Today: `a_m: 0.0` for every JM and exit 0 (`send-gait --gait fig9a --set A_h=5deg`).
        let f = Formation::imc();
        let err = gait_messages(&f, &gait("fig9a", &["A_h=5deg"], &f), 1).unwrap_err();
        assert!(matches!(err, RobotError::Spec(_)), "{err:?}");
        let err = err.to_string();
        assert!(
            err.contains("`Mjy1.A_h`") && err.contains("A_v = pi/40") && err.contains("ideal"),
            "{err}"
        );
        // With the ideal mechanism every active JM gets a non-zero wave.
        let m = gait_messages(&f, &gait("fig9a", &["A_h=5deg", "mechanism=ideal"], &f), 1).unwrap();
        let active = jm_waves(&m).iter().filter(|w| w.0 > 0.0).count();
        assert_eq!(active, 6);
    }

    #[test]
    fn w_below_the_protocol_resolution_is_an_error_naming_w() {
        let f = Formation::imc();
        for (w, field) in [("0.0004", "`w`"), ("66", "`w`")] {
            let err = gait_messages(&f, &gait("table3", &[&format!("w={w}")], &f), 1)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(field) && err.contains(w) && err.contains("[0.001, 65.535] rad/s"),
                "{err}"
            );
            assert!(!err.contains("GaitGlobal"), "a struct dump: {err}");
        }
        assert!(gait_messages(&f, &gait("table3", &["w=0.001"], &f), 1).is_ok());
    }

    #[test]
    fn a_motor_amplitude_below_the_protocol_resolution_is_an_error_naming_the_jm() {
        // A_v = 1e-4 rad per JM: A_m = 4.8e-4 rad, which would arrive as 0.
        let f = Formation::imc();
        let g = gait("table3", &["A_v=1e-4", "Delta=0"], &f);
        let err = gait_messages(&f, &g, 1).unwrap_err().to_string();
        assert!(
            err.contains("`Mjx1 A_m`") && err.contains("0 or [0.001, 65.535] rad"),
            "{err}"
        );
        // A zero amplitude is sent as zero.
        let g = gait("table3", &["A_v=0", "Delta=0"], &f);
        assert!(gait_messages(&f, &g, 1).is_ok());
    }
}
