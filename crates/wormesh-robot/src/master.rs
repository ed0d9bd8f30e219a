//! The bus master, the host's side of the protocol (docs/can-protocol.md, "Timing"): it
//! broadcasts the gait and its start (or a change, or the halt) and repeats them every
//! second, so that a node that lost a frame catches up, and sends the wave-phase beacon
//! at its rate. The same master drives the simulated bus and the real one.

use crate::frames::gait_messages;
use crate::RobotError;
use wormesh_core::{Formation, Gait};
use wormesh_firmware::can::Message;
use wormesh_firmware::wave::wrap;

/// Period of the repeats of the gait, start, change or halt, s.
pub const REPEAT_PERIOD: f64 = 1.0;

/// The master of a mesh's bus, on its own clock (s from its creation).
#[derive(Debug, Clone)]
pub struct Master {
    beacon_period: f64,
    time: f64,
    phase: f64,
    w: f64,
    seq: u16,
    next_beacon: f64,
    next_repeat: f64,
    /// What is repeated: the gait's frames and its start or change, or the halt.
    repeated: Vec<Message>,
    version: u8,
    halted: bool,
}

impl Master {
    /// A master that starts `gait` (version 1) on `formation`'s nodes, beacons every
    /// `beacon_period` s; an error when the gait's frames cannot be sent.
    pub fn new(formation: &Formation, gait: &Gait, beacon_period: f64) -> Result<Self, RobotError> {
        if !(beacon_period.is_finite() && beacon_period > 0.0 && beacon_period <= REPEAT_PERIOD) {
            return Err(RobotError::OutOfRange {
                field: "beacon period".into(),
                value: format!("{beacon_period} s"),
                allowed: format!("(0, {REPEAT_PERIOD}] s"),
            });
        }
        let mut repeated = gait_messages(formation, gait, 1)?;
        repeated.push(Message::Start { version: 1 });
        Ok(Self {
            beacon_period,
            time: 0.0,
            phase: 0.0,
            w: gait.w,
            seq: 0,
            next_beacon: 0.0,
            next_repeat: 0.0,
            repeated,
            version: 1,
            halted: false,
        })
    }

    /// Changes the mesh to `gait` from now on: its frames under the next version and a
    /// change blended over `blend` s (through the flat pose when `through_flat`), sent at
    /// once and repeated; the phase runs on at the new gait's rate. An error when the
    /// gait's frames cannot be sent, the blend is longer than the protocol's 65.535 s,
    /// or the master has halted.
    pub fn change_to(
        &mut self,
        formation: &Formation,
        gait: &Gait,
        blend: f64,
        through_flat: bool,
    ) -> Result<(), RobotError> {
        if self.halted {
            return Err(RobotError::Bus(
                "the mesh was halted (the safe state): a gait change would restart it".into(),
            ));
        }
        let blend_ms = (blend * 1e3).round();
        if !(0.0..=f64::from(u16::MAX)).contains(&blend_ms) {
            return Err(RobotError::OutOfRange {
                field: "blend".into(),
                value: format!("{blend} s"),
                allowed: "0 to 65.535 s in 1 ms steps".into(),
            });
        }
        // Versions 1..=255 in turn (0 is never used).
        let version = self.version % 255 + 1;
        let mut frames = gait_messages(formation, gait, version)?;
        frames.push(Message::Change {
            version,
            blend_ms: blend_ms as u16,
            through_flat,
        });
        self.repeated = frames;
        self.version = version;
        self.w = gait.w;
        self.next_repeat = self.time;
        Ok(())
    }

    /// The safe state: from now on the master sends [`Message::Halt`] (repeated, with the
    /// beacons that keep the nodes' watchdogs fed) instead of the gait.
    pub fn halt(&mut self) {
        self.halted = true;
        self.repeated = vec![Message::Halt];
        self.w = 0.0;
        self.next_repeat = self.time;
    }

    /// Whether the master has halted the mesh.
    pub fn halted(&self) -> bool {
        self.halted
    }

    /// The version of the gait it sends.
    pub fn version(&self) -> u8 {
        self.version
    }

    /// Its clock, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The wave phase it beacons, rad in [0, 2 pi).
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Appends to `out` what is due now: the repeats once a second, the beacon at its
    /// rate.
    pub fn due(&mut self, out: &mut Vec<Message>) {
        if self.time >= self.next_repeat {
            out.extend_from_slice(&self.repeated);
            self.next_repeat += REPEAT_PERIOD;
        }
        if self.time >= self.next_beacon {
            out.push(Message::beacon(self.seq, self.phase as f32));
            self.seq = self.seq.wrapping_add(1);
            self.next_beacon += self.beacon_period;
        }
    }

    /// Advances its clock by `dt` s (the phase at the running gait's rate).
    pub fn advance(&mut self, dt: f64) {
        self.time += dt;
        self.phase = wrap((self.phase + self.w * dt) as f32) as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(master: &mut Master, seconds: f64, dt: f64) -> Vec<Message> {
        let mut out = Vec::new();
        for _ in 0..(seconds / dt).round() as usize {
            master.due(&mut out);
            master.advance(dt);
        }
        out
    }

    #[test]
    fn the_gait_and_start_repeat_every_second_and_beacons_come_at_their_rate() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let mut m = Master::new(&f, &g, 0.1).unwrap();
        let sent = run(&mut m, 2.0, 1e-3);
        let starts = sent
            .iter()
            .filter(|s| **s == Message::Start { version: 1 })
            .count();
        let beacons = sent
            .iter()
            .filter(|s| matches!(s, Message::Beacon { .. }))
            .count();
        assert_eq!((starts, beacons), (2, 20));
        // The phase beaconed is w t.
        assert!((m.phase() - (g.w * 2.0) % std::f64::consts::TAU).abs() < 1e-4);
    }

    #[test]
    fn a_halt_replaces_the_gait_and_refuses_a_later_change() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let mut m = Master::new(&f, &g, 0.1).unwrap();
        run(&mut m, 0.5, 1e-3);
        m.change_to(&f, &g, 0.2, false).unwrap();
        assert_eq!(m.version(), 2);
        m.halt();
        let phase = m.phase();
        let sent = run(&mut m, 2.0, 1e-3);
        assert_eq!(sent.iter().filter(|s| **s == Message::Halt).count(), 2);
        assert!(!sent
            .iter()
            .any(|s| matches!(s, Message::Start { .. } | Message::Change { .. })));
        assert!(sent.iter().any(|s| matches!(s, Message::Beacon { .. })));
        assert_eq!(m.phase(), phase, "the wave stopped");
        let e = m.change_to(&f, &g, 0.2, false).unwrap_err();
        assert!(e.to_string().contains("halted"), "{e}");
    }
}
