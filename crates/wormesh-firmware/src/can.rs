//! The CAN protocol of the mesh (docs/can-protocol.md): 11-bit identifiers, little-endian
//! payloads, fixed lengths. Decoding a malformed or unknown frame returns an error and
//! never panics.

use core::f32::consts::TAU;
use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// Identifier bases (standard 11-bit ids).
pub mod id {
    /// Start (data `[1, version]`), a gait change while running (`[2, version, blend
    /// ms (u16), flags]`), stop (`[0]`) and halt (`[3]`), broadcast.
    pub const START_STOP: u16 = 0x010;
    /// Time synchronisation beacon of the master, broadcast.
    pub const BEACON: u16 = 0x020;
    /// Faults: `0x040 + node`.
    pub const FAULT: u16 = 0x040;
    /// Global gait parameters, broadcast.
    pub const GAIT_GLOBAL: u16 = 0x080;
    /// Per-JM gait parameters: `0x0C0 + jm`.
    pub const GAIT_JM: u16 = 0x0C0;
    /// Per-JM telemetry: `0x100 + jm`.
    pub const TELEMETRY: u16 = 0x100;
    /// Heartbeat: `0x700 + node`.
    pub const HEARTBEAT: u16 = 0x700;
    /// Nodes and JMs per mesh (ids reserve 64 each).
    pub const MAX: u8 = 64;
}

/// A CAN frame (classic CAN, at most 8 data bytes), implementing `embedded_can::Frame`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CanFrame {
    id: Id,
    data: [u8; 8],
    len: u8,
    remote: bool,
}

impl Frame for CanFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        if data.len() > 8 {
            return None;
        }
        let mut d = [0u8; 8];
        d[..data.len()].copy_from_slice(data);
        Some(Self {
            id: id.into(),
            data: d,
            len: data.len() as u8,
            remote: false,
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        (dlc <= 8).then(|| Self {
            id: id.into(),
            data: [0; 8],
            len: dlc as u8,
            remote: true,
        })
    }

    fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    fn is_remote_frame(&self) -> bool {
        self.remote
    }

    fn id(&self) -> Id {
        self.id
    }

    fn dlc(&self) -> usize {
        self.len as usize
    }

    fn data(&self) -> &[u8] {
        if self.remote {
            &[]
        } else {
            &self.data[..self.len as usize]
        }
    }
}

impl CanFrame {
    /// A frame from raw parts (for transports and tests): standard id when `extended` is
    /// false; None if the id or length is out of range.
    pub fn from_raw(raw_id: u32, extended: bool, data: &[u8]) -> Option<Self> {
        let id: Id = if extended {
            ExtendedId::new(raw_id)?.into()
        } else {
            StandardId::new(u16::try_from(raw_id).ok()?)?.into()
        };
        Self::new(id, data)
    }
}

/// A node's state as it reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateCode {
    /// No gait or stopped.
    Idle = 0,
    /// Locking its wave phase to the master.
    Synchronising = 1,
    /// Driving the gait.
    Running = 2,
    /// Faulted, motors braked.
    Fault = 3,
    /// Halted by the master: waves stopped, motors braked, until the next start.
    Halted = 4,
}

/// Why a node faulted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultCode {
    /// No frame for longer than the watchdog period.
    BusSilent = 1,
    /// Start before the whole gait of one version arrived.
    IncompleteGait = 2,
    /// A motor's position error stayed too large.
    Tracking = 3,
}

/// A decoded message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    /// Start the gait of `version`.
    Start {
        /// Gait version to run.
        version: u8,
    },
    /// While running: change to the gait of `version` at once, blending the motor targets
    /// from the running gait's over `blend_ms` at the running wave phase (no target jumps).
    Change {
        /// Gait version to change to.
        version: u8,
        /// Length of the blend, ms.
        blend_ms: u16,
        /// Fade the old wave out in the first half and the new one in during the second
        /// (a change of the active chains passes through the flat pose).
        through_flat: bool,
    },
    /// Stop (coast the motors, keep the gait).
    Stop,
    /// The safe state: stop the waves and brake the motors until the next [`Message::Start`]
    /// (a gait change does not leave it).
    Halt,
    /// The master's wave phase.
    Beacon {
        /// Sequence number.
        seq: u16,
        /// Wave phase as a fraction of a turn, 2^-32 units (see [`Message::beacon`]).
        turns: u32,
    },
    /// Global gait parameters (Eq. 1: w and beta are global).
    GaitGlobal {
        /// Gait version.
        version: u8,
        /// Temporal frequency, rad/s (resolution 1e-3, at most 65.535).
        w: f32,
        /// Phase shift beta, rad (resolution 2 pi / 65536).
        beta: f32,
    },
    /// One JM's motor wave.
    GaitJm {
        /// Gait version.
        version: u8,
        /// JM index (0..64).
        jm: u8,
        /// Motor amplitude, rad (resolution 1e-3, at most 65.535).
        a_m: f32,
        /// Phase difference Delta, rad.
        delta: f32,
        /// Motor 1 phase psi, rad.
        psi: f32,
    },
    /// One JM's motor angles and duties.
    Telemetry {
        /// JM index.
        jm: u8,
        /// Node that drives it.
        node: u8,
        /// Motor angles, rad (resolution 1e-3, within +-32.767).
        phi: [f32; 2],
        /// Duties in [-1, 1] (resolution 1/127).
        duty: [f32; 2],
    },
    /// A node's heartbeat.
    Heartbeat {
        /// Node index.
        node: u8,
        /// State.
        state: StateCode,
        /// Uptime, ms.
        uptime_ms: u32,
    },
    /// A node's fault.
    Fault {
        /// Node index.
        node: u8,
        /// Reason.
        code: FaultCode,
        /// Detail (e.g. the JM).
        detail: u16,
    },
}

/// Why a frame did not decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// Extended identifiers are not used by this protocol.
    ExtendedId,
    /// Remote frames are not used by this protocol.
    Remote,
    /// No message has this identifier.
    UnknownId(u16),
    /// The data length does not fit the message.
    Length {
        /// The identifier.
        id: u16,
        /// The length received.
        got: u8,
        /// The length the message has.
        want: u8,
    },
    /// A field out of range (e.g. an unknown state code).
    Field {
        /// The identifier.
        id: u16,
        /// The byte offset of the field.
        offset: u8,
    },
    /// A value cannot be encoded (out of its range or not finite).
    Encode,
}

fn turn_u16(a: f32) -> u16 {
    let f = crate::wave::wrap(a) / TAU;
    (libm::roundf(f * 65536.0) as u32 & 0xFFFF) as u16
}

fn u16_turn(v: u16) -> f32 {
    v as f32 / 65536.0 * TAU
}

fn milli_u16(v: f32) -> Option<u16> {
    (v.is_finite() && (0.0..=65.535).contains(&v)).then(|| libm::roundf(v * 1000.0) as u16)
}

fn milli_i16(v: f32) -> Option<i16> {
    (v.is_finite() && (-32.767..=32.767).contains(&v)).then(|| libm::roundf(v * 1000.0) as i16)
}

fn duty_i8(v: f32) -> Option<i8> {
    (v.is_finite() && (-1.0..=1.0).contains(&v)).then(|| libm::roundf(v * 127.0) as i8)
}

fn le16(d: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([d[i], d[i + 1]])
}

impl Message {
    /// A beacon for wave phase `phase` rad.
    pub fn beacon(seq: u16, phase: f32) -> Self {
        let f = (crate::wave::wrap(phase) / TAU) as f64;
        Message::Beacon {
            seq,
            turns: (libm::round(f * 4294967296.0) as u64 & 0xFFFF_FFFF) as u32,
        }
    }

    /// The phase of a beacon, rad.
    pub fn beacon_phase(turns: u32) -> f32 {
        (turns as f64 / 4294967296.0 * core::f64::consts::TAU) as f32
    }

    /// Encodes into a frame; Err(Encode) when a value is out of its range.
    pub fn encode(&self) -> Result<CanFrame, DecodeError> {
        let mut d = [0u8; 8];
        let (id, len) = match *self {
            Message::Start { version } => {
                d[0] = 1;
                d[1] = version;
                (id::START_STOP, 2)
            }
            Message::Change {
                version,
                blend_ms,
                through_flat,
            } => {
                d[0] = 2;
                d[1] = version;
                d[2..4].copy_from_slice(&blend_ms.to_le_bytes());
                d[4] = u8::from(through_flat);
                (id::START_STOP, 5)
            }
            Message::Stop => (id::START_STOP, 1),
            Message::Halt => {
                d[0] = 3;
                (id::START_STOP, 1)
            }
            Message::Beacon { seq, turns } => {
                d[..2].copy_from_slice(&seq.to_le_bytes());
                d[2..6].copy_from_slice(&turns.to_le_bytes());
                (id::BEACON, 6)
            }
            Message::GaitGlobal { version, w, beta } => {
                d[0] = version;
                d[1..3].copy_from_slice(&milli_u16(w).ok_or(DecodeError::Encode)?.to_le_bytes());
                d[3..5].copy_from_slice(&turn_u16(beta).to_le_bytes());
                (id::GAIT_GLOBAL, 5)
            }
            Message::GaitJm {
                version,
                jm,
                a_m,
                delta,
                psi,
            } => {
                if jm >= id::MAX {
                    return Err(DecodeError::Encode);
                }
                d[0] = version;
                d[1..3].copy_from_slice(&milli_u16(a_m).ok_or(DecodeError::Encode)?.to_le_bytes());
                d[3..5].copy_from_slice(&turn_u16(delta).to_le_bytes());
                d[5..7].copy_from_slice(&turn_u16(psi).to_le_bytes());
                (id::GAIT_JM + jm as u16, 7)
            }
            Message::Telemetry {
                jm,
                node,
                phi,
                duty,
            } => {
                if jm >= id::MAX || node >= id::MAX {
                    return Err(DecodeError::Encode);
                }
                d[0] = node;
                for k in 0..2 {
                    let v = milli_i16(phi[k]).ok_or(DecodeError::Encode)?;
                    d[1 + 2 * k..3 + 2 * k].copy_from_slice(&v.to_le_bytes());
                    d[5 + k] = duty_i8(duty[k]).ok_or(DecodeError::Encode)? as u8;
                }
                (id::TELEMETRY + jm as u16, 7)
            }
            Message::Heartbeat {
                node,
                state,
                uptime_ms,
            } => {
                if node >= id::MAX {
                    return Err(DecodeError::Encode);
                }
                d[0] = state as u8;
                d[1..5].copy_from_slice(&uptime_ms.to_le_bytes());
                (id::HEARTBEAT + node as u16, 5)
            }
            Message::Fault { node, code, detail } => {
                if node >= id::MAX {
                    return Err(DecodeError::Encode);
                }
                d[0] = code as u8;
                d[1..3].copy_from_slice(&detail.to_le_bytes());
                (id::FAULT + node as u16, 3)
            }
        };
        let sid = StandardId::new(id).ok_or(DecodeError::Encode)?;
        CanFrame::new(sid, &d[..len]).ok_or(DecodeError::Encode)
    }

    /// Decodes a frame.
    pub fn decode(frame: &impl Frame) -> Result<Self, DecodeError> {
        let raw = match frame.id() {
            Id::Standard(s) => s.as_raw(),
            Id::Extended(_) => return Err(DecodeError::ExtendedId),
        };
        if frame.is_remote_frame() {
            return Err(DecodeError::Remote);
        }
        let d = frame.data();
        let len = d.len().min(8) as u8;
        let want = |n: u8| {
            if len == n {
                Ok(())
            } else {
                Err(DecodeError::Length {
                    id: raw,
                    got: len,
                    want: n,
                })
            }
        };
        let field = |offset: u8| DecodeError::Field { id: raw, offset };
        let in_block = |base: u16| raw >= base && raw < base + id::MAX as u16;
        if raw == id::START_STOP {
            return match d.first() {
                Some(1) => {
                    want(2)?;
                    Ok(Message::Start { version: d[1] })
                }
                Some(0) => {
                    want(1)?;
                    Ok(Message::Stop)
                }
                Some(3) => {
                    want(1)?;
                    Ok(Message::Halt)
                }
                Some(2) => {
                    want(5)?;
                    let through_flat = match d[4] {
                        0 => false,
                        1 => true,
                        _ => return Err(field(4)),
                    };
                    Ok(Message::Change {
                        version: d[1],
                        blend_ms: le16(d, 2),
                        through_flat,
                    })
                }
                Some(_) => Err(field(0)),
                None => Err(DecodeError::Length {
                    id: raw,
                    got: 0,
                    want: 1,
                }),
            };
        }
        if raw == id::BEACON {
            want(6)?;
            return Ok(Message::Beacon {
                seq: le16(d, 0),
                turns: u32::from_le_bytes([d[2], d[3], d[4], d[5]]),
            });
        }
        if raw == id::GAIT_GLOBAL {
            want(5)?;
            return Ok(Message::GaitGlobal {
                version: d[0],
                w: le16(d, 1) as f32 / 1000.0,
                beta: u16_turn(le16(d, 3)),
            });
        }
        if in_block(id::GAIT_JM) {
            want(7)?;
            return Ok(Message::GaitJm {
                version: d[0],
                jm: (raw - id::GAIT_JM) as u8,
                a_m: le16(d, 1) as f32 / 1000.0,
                delta: u16_turn(le16(d, 3)),
                psi: u16_turn(le16(d, 5)),
            });
        }
        if in_block(id::TELEMETRY) {
            want(7)?;
            if d[0] >= id::MAX {
                return Err(field(0));
            }
            let phi = |i: usize| i16::from_le_bytes([d[i], d[i + 1]]) as f32 / 1000.0;
            let duty = |i: usize| (d[i] as i8) as f32 / 127.0;
            let (d5, d6) = (duty(5), duty(6));
            if !(-1.0..=1.0).contains(&d5) {
                return Err(field(5));
            }
            if !(-1.0..=1.0).contains(&d6) {
                return Err(field(6));
            }
            return Ok(Message::Telemetry {
                jm: (raw - id::TELEMETRY) as u8,
                node: d[0],
                phi: [phi(1), phi(3)],
                duty: [d5, d6],
            });
        }
        if in_block(id::HEARTBEAT) {
            want(5)?;
            let state = match d[0] {
                0 => StateCode::Idle,
                1 => StateCode::Synchronising,
                2 => StateCode::Running,
                3 => StateCode::Fault,
                4 => StateCode::Halted,
                _ => return Err(field(0)),
            };
            return Ok(Message::Heartbeat {
                node: (raw - id::HEARTBEAT) as u8,
                state,
                uptime_ms: u32::from_le_bytes([d[1], d[2], d[3], d[4]]),
            });
        }
        if in_block(id::FAULT) {
            want(3)?;
            let code = match d[0] {
                1 => FaultCode::BusSilent,
                2 => FaultCode::IncompleteGait,
                3 => FaultCode::Tracking,
                _ => return Err(field(0)),
            };
            return Ok(Message::Fault {
                node: (raw - id::FAULT) as u8,
                code,
                detail: le16(d, 1),
            });
        }
        Err(DecodeError::UnknownId(raw))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// xorshift64*: a deterministic stream of test frames.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
    }

    #[test]
    fn a_million_random_frames_decode_without_panic() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut ok, mut err) = (0u32, 0u32);
        for _ in 0..1_000_000 {
            let r = rng.next();
            let extended = r & 0xF == 0;
            // Mostly ids near the protocol's, so that every decoder branch is exercised.
            let raw = if extended {
                (r >> 8) as u32 & 0x1FFF_FFFF
            } else {
                (r >> 8) as u32 & 0x7FF
            };
            let len = ((r >> 40) % 9) as usize;
            let bytes = rng.next().to_le_bytes();
            let frame = if r & 0x30 == 0x30 {
                CanFrame::new_remote(CanFrame::from_raw(raw, extended, &[]).unwrap().id(), len)
                    .unwrap()
            } else {
                CanFrame::from_raw(raw, extended, &bytes[..len]).unwrap()
            };
            match Message::decode(&frame) {
                Ok(m) => {
                    ok += 1;
                    // What decodes re-encodes to a frame that decodes the same.
                    if let Ok(f) = m.encode() {
                        assert_eq!(Message::decode(&f), Ok(m));
                    }
                }
                Err(_) => err += 1,
            }
        }
        assert!(ok > 1000 && err > 1000, "{ok} ok, {err} errors");
    }

    proptest! {
        #[test]
        fn gait_jm_round_trips_within_resolution(jm in 0u8..64, a in 0.0f32..65.0, d in 0.0f32..6.2, p in 0.0f32..6.2, v: u8) {
            let m = Message::GaitJm { version: v, jm, a_m: a, delta: d, psi: p };
            let back = Message::decode(&m.encode().unwrap()).unwrap();
            if let Message::GaitJm { version, jm: j, a_m, delta, psi } = back {
                prop_assert_eq!((version, j), (v, jm));
                prop_assert!((a_m - a).abs() <= 5e-4 + 1e-6 * a);
                prop_assert!(crate::wave::wrap_diff(delta - d).abs() < 2e-4);
                prop_assert!(crate::wave::wrap_diff(psi - p).abs() < 2e-4);
            } else {
                prop_assert!(false, "{back:?}");
            }
        }

        #[test]
        fn a_gait_change_round_trips(v: u8, blend_ms: u16, through_flat: bool) {
            let m = Message::Change { version: v, blend_ms, through_flat };
            prop_assert_eq!(Message::decode(&m.encode().unwrap()), Ok(m));
        }

        #[test]
        fn beacon_and_telemetry_round_trip(seq: u16, phase in 0.0f32..6.2, phi in -30.0f32..30.0, duty in -1.0f32..1.0) {
            let b = Message::decode(&Message::beacon(seq, phase).encode().unwrap()).unwrap();
            let Message::Beacon { seq: s, turns } = b else {
                return Err(TestCaseError::fail("a beacon decoded as another message"));
            };
            prop_assert_eq!(s, seq);
            prop_assert!(crate::wave::wrap_diff(Message::beacon_phase(turns) - phase).abs() < 1e-5);
            let t = Message::Telemetry { jm: 3, node: 1, phi: [phi, -phi], duty: [duty, -duty] };
            let back = Message::decode(&t.encode().unwrap()).unwrap();
            let Message::Telemetry { phi: p, duty: u, .. } = back else {
                return Err(TestCaseError::fail("telemetry decoded as another message"));
            };
            // Half a milliradian of resolution, plus f32 rounding of the values.
            prop_assert!((p[0] - phi).abs() <= 5e-4 + 1e-6 * phi.abs() && (u[1] + duty).abs() <= 4e-3);
        }
    }

    #[test]
    fn halt_is_its_own_one_byte_frame_and_a_halted_heartbeat_decodes() {
        let f = Message::Halt.encode().unwrap();
        assert_eq!((f.dlc(), f.data()[0]), (1, 3));
        assert_eq!(Message::decode(&f), Ok(Message::Halt));
        assert_ne!(
            Message::decode(&Message::Stop.encode().unwrap()),
            Ok(Message::Halt)
        );
        let h = Message::Heartbeat {
            node: 4,
            state: StateCode::Halted,
            uptime_ms: 7,
        };
        assert_eq!(Message::decode(&h.encode().unwrap()), Ok(h));
    }

    #[test]
    fn malformed_frames_name_what_is_wrong() {
        let f = CanFrame::from_raw(id::BEACON as u32, false, &[1, 2, 3]).unwrap();
        assert_eq!(
            Message::decode(&f),
            Err(DecodeError::Length {
                id: id::BEACON,
                got: 3,
                want: 6
            })
        );
        let f = CanFrame::from_raw(0x7FF, false, &[]).unwrap();
        assert_eq!(Message::decode(&f), Err(DecodeError::UnknownId(0x7FF)));
        let f = CanFrame::from_raw(id::HEARTBEAT as u32 + 2, false, &[9, 0, 0, 0, 0]).unwrap();
        assert_eq!(
            Message::decode(&f),
            Err(DecodeError::Field {
                id: id::HEARTBEAT + 2,
                offset: 0
            })
        );
        let f = CanFrame::from_raw(5, true, &[]).unwrap();
        assert_eq!(Message::decode(&f), Err(DecodeError::ExtendedId));
        assert_eq!(
            Message::GaitGlobal {
                version: 1,
                w: f32::NAN,
                beta: 0.0
            }
            .encode(),
            Err(DecodeError::Encode)
        );
    }
}
