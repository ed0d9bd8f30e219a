//! The node of one CM: the state machine (idle, synchronising, running, fault), the wave
//! phase locked to the master's beacons, the motors' PID loops and the bus watchdog.

use crate::can::{FaultCode, Message, StateCode};
use crate::hbridge::{self, Command};
use crate::pid::{Pid, PidGains};
use crate::wave::{wrap, wrap_diff, JmWave};

/// Why a node is in fault (motors braked until the next valid start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Nothing heard for longer than the watchdog period.
    BusSilent,
    /// Start before the whole gait of that version arrived.
    IncompleteGait,
}

/// The node's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeState {
    /// No gait running: motors coast.
    Idle,
    /// Running the gait while its phase locks to the master.
    Synchronising,
    /// Running the gait, phase locked.
    Running,
    /// Faulted: motors braked.
    Fault(Fault),
    /// Halted by the master (the safe state): waves stopped, motors braked, until the
    /// next start.
    Halted,
}

/// Settings of a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeConfig {
    /// This node's index on the bus (0..64).
    pub node: u8,
    /// The JMs whose two motors this node drives (at most two).
    pub jms: [Option<u8>; 2],
    /// Silence after which the node faults and brakes, s.
    pub watchdog_s: f32,
    /// Motor PID gains.
    pub pid: PidGains,
    /// Share of a beacon's phase error corrected at once.
    pub sync_kp: f32,
    /// Share of a beacon's phase error fed to the rate trim.
    pub sync_ki: f32,
    /// Phase error below which three beacons in a row lock the node, rad.
    pub lock_threshold: f32,
    /// PWM timer period.
    pub pwm_top: u16,
    /// Duty below which the H-bridge coasts.
    pub dead_band: f32,
}

impl Default for NodeConfig {
    fn default() -> Self {
        Self {
            node: 0,
            jms: [None, None],
            watchdog_s: 1.0,
            pid: PidGains::default(),
            sync_kp: 0.5,
            sync_ki: 0.1,
            lock_threshold: 0.005,
            pwm_top: 1000,
            dead_band: 0.01,
        }
    }
}

/// A gait change in progress: the waves changed from, blended out over `length` s from
/// local time `start`.
#[derive(Debug, Clone, Copy)]
struct Blend {
    from: [JmWave; 2],
    start: f32,
    length: f32,
    through_flat: bool,
}

/// Smoothstep 3u^2 - 2u^3 on [0, 1] (the host's gait schedules blend by the same weight).
fn smooth(u: f32) -> f32 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// One CM's firmware state.
#[derive(Debug, Clone)]
pub struct Node {
    /// Settings.
    pub config: NodeConfig,
    state: NodeState,
    global: Option<(u8, f32, f32)>,
    waves: [Option<(u8, JmWave)>; 2],
    /// A gait of another version than the running one, received while running.
    next_global: Option<(u8, f32, f32)>,
    next_waves: [Option<(u8, JmWave)>; 2],
    blend: Option<Blend>,
    phase: f32,
    trim: f32,
    now: f32,
    last_frame: f32,
    last_beacon: Option<f32>,
    locked: u8,
    running: Option<u8>,
    pids: [[Pid; 2]; 2],
}

impl Node {
    /// A node at rest.
    pub fn new(config: NodeConfig) -> Self {
        Self {
            config,
            state: NodeState::Idle,
            global: None,
            waves: [None, None],
            next_global: None,
            next_waves: [None, None],
            blend: None,
            phase: 0.0,
            trim: 0.0,
            now: 0.0,
            last_frame: 0.0,
            last_beacon: None,
            locked: 0,
            running: None,
            pids: [[Pid::new(config.pid); 2]; 2],
        }
    }

    /// The state.
    pub fn state(&self) -> NodeState {
        self.state
    }

    /// The wave phase, rad in [0, 2 pi).
    pub fn phase(&self) -> f32 {
        self.phase
    }

    /// The clock-rate trim the phase lock has learnt (a fraction).
    pub fn rate_trim(&self) -> f32 {
        self.trim
    }

    /// Local time, s.
    pub fn now(&self) -> f32 {
        self.now
    }

    fn complete(
        &self,
        global: &Option<(u8, f32, f32)>,
        waves: &[Option<(u8, JmWave)>; 2],
        version: u8,
    ) -> bool {
        let global = matches!(global, Some((v, _, _)) if *v == version);
        let jms = self
            .config
            .jms
            .iter()
            .zip(waves)
            .all(|(jm, w)| jm.is_none() || matches!(w, Some((v, _)) if *v == version));
        global && jms
    }

    fn gait_complete(&self, version: u8) -> bool {
        self.complete(&self.global, &self.waves, version)
    }

    fn driving(&self) -> bool {
        matches!(self.state, NodeState::Synchronising | NodeState::Running)
    }

    /// Whether a frame of gait `version` goes to the next gait (received while another
    /// version runs) rather than the current one.
    fn for_next(&self, version: u8) -> bool {
        self.driving() && self.running != Some(version)
    }

    fn start(&mut self, version: u8) {
        if self.gait_complete(version) {
            self.running = Some(version);
            self.state = NodeState::Synchronising;
            self.locked = 0;
            self.blend = None;
            for p in self.pids.iter_mut().flatten() {
                p.reset();
            }
        } else {
            self.state = NodeState::Fault(Fault::IncompleteGait);
        }
    }

    /// A change to gait `version` while running: the next gait becomes the current one
    /// at once, its targets blended in from the old ones'. An incomplete next gait is
    /// not started (the master repeats its frames); a node not running starts it.
    fn change(&mut self, version: u8, blend_ms: u16, through_flat: bool) {
        if !self.driving() {
            self.start(version);
            return;
        }
        if self.running == Some(version)
            || !self.complete(&self.next_global, &self.next_waves, version)
        {
            return;
        }
        let from = [0, 1].map(|s| self.waves[s].map(|w| w.1).unwrap_or_default());
        self.global = self.next_global.take();
        self.waves = core::mem::take(&mut self.next_waves);
        self.running = Some(version);
        self.blend = (blend_ms > 0).then_some(Blend {
            from,
            start: self.now,
            length: f32::from(blend_ms) * 1e-3,
            through_flat,
        });
    }

    /// Takes one message off the bus (at the node's local time).
    pub fn on_message(&mut self, msg: &Message) {
        self.last_frame = self.now;
        match *msg {
            Message::GaitGlobal { version, w, beta } => {
                if self.for_next(version) {
                    self.next_global = Some((version, w, beta));
                } else {
                    self.global = Some((version, w, beta));
                }
            }
            Message::GaitJm {
                version,
                jm,
                a_m,
                delta,
                psi,
            } => {
                let next = self.for_next(version);
                for (slot, mine) in self.config.jms.iter().enumerate() {
                    if *mine == Some(jm) {
                        let wave = Some((version, JmWave { a_m, delta, psi }));
                        if next {
                            self.next_waves[slot] = wave;
                        } else {
                            self.waves[slot] = wave;
                        }
                    }
                }
            }
            // (A repeat of the running gait's start changes nothing.)
            Message::Start { version } if !(self.driving() && self.running == Some(version)) => {
                self.start(version)
            }
            // Only a start leaves the safe state (not a change still in flight).
            Message::Change {
                version,
                blend_ms,
                through_flat,
            } if self.state != NodeState::Halted => self.change(version, blend_ms, through_flat),
            Message::Halt if !matches!(self.state, NodeState::Fault(_)) => {
                self.state = NodeState::Halted;
                self.running = None;
                self.blend = None;
            }
            Message::Stop if !matches!(self.state, NodeState::Fault(_)) => {
                self.state = NodeState::Idle;
                self.running = None;
            }
            Message::Beacon { turns, .. } => self.on_beacon(Message::beacon_phase(turns)),
            _ => {}
        }
    }

    fn on_beacon(&mut self, master: f32) {
        let e = wrap_diff(master - self.phase);
        let w = self.global.map(|g| g.1).unwrap_or(0.0);
        let driving = matches!(self.state, NodeState::Synchronising | NodeState::Running);
        if !driving || self.last_beacon.is_none() || w <= 0.0 {
            // Not running yet: adopt the master's phase.
            self.phase = wrap(master);
        } else {
            self.phase = wrap(self.phase + self.config.sync_kp * e);
            let interval = self.now - self.last_beacon.unwrap_or(self.now);
            if interval > 0.0 {
                self.trim = (self.trim + self.config.sync_ki * e / (w * interval)).clamp(-0.2, 0.2);
            }
        }
        self.last_beacon = Some(self.now);
        if libm::fabsf(e) < self.config.lock_threshold {
            self.locked = self.locked.saturating_add(1);
        } else {
            self.locked = 0;
        }
        if self.state == NodeState::Synchronising && self.locked >= 3 {
            self.state = NodeState::Running;
        }
    }

    /// The motor angle targets of both JMs (motor 1, motor 2) at the current phase, rad;
    /// during a gait change, the old and the new gait's blended.
    pub fn targets(&self) -> [[f32; 2]; 2] {
        let mut t = [[0.0; 2]; 2];
        let weights = self.blend.map(|b| {
            let u = (self.now - b.start) / b.length;
            if b.through_flat {
                (1.0 - smooth(2.0 * u), smooth(2.0 * u - 1.0))
            } else {
                (1.0 - smooth(u), smooth(u))
            }
        });
        for (slot, w) in self.waves.iter().enumerate() {
            if let Some((_, wave)) = w {
                let (a, b) = wave.targets(self.phase);
                t[slot] = [a, b];
                if let (Some((w0, w1)), Some(blend)) = (weights, self.blend) {
                    let (c, d) = blend.from[slot].targets(self.phase);
                    t[slot] = [w0 * c + w1 * a, w0 * d + w1 * b];
                }
            }
        }
        t
    }

    /// Whether a gait change is being blended in.
    pub fn changing(&self) -> bool {
        self.blend.is_some()
    }

    /// Advances the local clock by `dt` s with the motors at `angles` (rad) and returns
    /// the H-bridge commands.
    pub fn tick(&mut self, dt: f32, angles: [[f32; 2]; 2]) -> [[Command; 2]; 2] {
        self.now += dt;
        if self.blend.is_some_and(|b| self.now - b.start >= b.length) {
            self.blend = None;
        }
        if self.now - self.last_frame > self.config.watchdog_s {
            self.state = NodeState::Fault(Fault::BusSilent);
        }
        if let Some((_, w, _)) = self.global {
            if matches!(self.state, NodeState::Synchronising | NodeState::Running) {
                self.phase = wrap(self.phase + w * dt * (1.0 + self.trim));
            }
        }
        let top = self.config.pwm_top;
        let coast = Command {
            mode: hbridge::Mode::Coast,
            pwm: 0,
        };
        match self.state {
            NodeState::Fault(_) | NodeState::Halted => [[hbridge::brake(top); 2]; 2],
            NodeState::Idle => [[coast; 2]; 2],
            NodeState::Synchronising | NodeState::Running => {
                let targets = self.targets();
                let mut out = [[coast; 2]; 2];
                for slot in 0..2 {
                    if self.waves[slot].is_none() || self.config.jms[slot].is_none() {
                        continue;
                    }
                    for m in 0..2 {
                        let duty = self.pids[slot][m].update(targets[slot][m], angles[slot][m], dt);
                        out[slot][m] = hbridge::command(duty, self.config.dead_band, top);
                    }
                }
                out
            }
        }
    }

    /// The heartbeat message (uptime from the local clock).
    pub fn heartbeat(&self) -> Message {
        let state = match self.state {
            NodeState::Idle => StateCode::Idle,
            NodeState::Synchronising => StateCode::Synchronising,
            NodeState::Running => StateCode::Running,
            NodeState::Fault(_) => StateCode::Fault,
            NodeState::Halted => StateCode::Halted,
        };
        Message::Heartbeat {
            node: self.config.node,
            state,
            uptime_ms: (self.now * 1000.0) as u32,
        }
    }

    /// The fault message, if faulted.
    pub fn fault(&self) -> Option<Message> {
        match self.state {
            NodeState::Fault(f) => Some(Message::Fault {
                node: self.config.node,
                code: match f {
                    Fault::BusSilent => FaultCode::BusSilent,
                    Fault::IncompleteGait => FaultCode::IncompleteGait,
                },
                detail: 0,
            }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hbridge::Mode;

    fn node() -> Node {
        let mut n = Node::new(NodeConfig {
            node: 1,
            jms: [Some(0), None],
            ..NodeConfig::default()
        });
        n.on_message(&Message::GaitGlobal {
            version: 7,
            w: 1.5,
            beta: 0.0,
        });
        n.on_message(&Message::GaitJm {
            version: 7,
            jm: 0,
            a_m: 2.0,
            delta: 0.5,
            psi: 0.0,
        });
        n
    }

    #[test]
    fn start_needs_the_whole_gait_of_its_version() {
        let mut n = node();
        n.on_message(&Message::Start { version: 8 });
        assert_eq!(n.state(), NodeState::Fault(Fault::IncompleteGait));
        assert_eq!(n.tick(0.001, [[0.0; 2]; 2])[0][0].mode, Mode::Brake);
        n.on_message(&Message::Start { version: 7 });
        assert_eq!(n.state(), NodeState::Synchronising);
    }

    /// Sends gait `version` (A_m `a_m`) to a node.
    fn send_gait(n: &mut Node, version: u8, a_m: f32) {
        n.on_message(&Message::GaitGlobal {
            version,
            w: 1.5,
            beta: 0.0,
        });
        n.on_message(&Message::GaitJm {
            version,
            jm: 0,
            a_m,
            delta: 0.5,
            psi: 1.0,
        });
    }

    #[test]
    fn a_gait_change_while_running_blends_the_targets_without_a_jump() {
        let mut n = node();
        n.on_message(&Message::Start { version: 7 });
        let dt = 0.001;
        for _ in 0..500 {
            n.tick(dt, [[0.0; 2]; 2]);
        }
        // The next gait's frames do not touch the running one's targets.
        let before = n.targets();
        send_gait(&mut n, 8, 0.5);
        assert_eq!(n.targets(), before);
        // An incomplete or repeated change is ignored; a complete one blends over 1 s.
        n.on_message(&Message::Change {
            version: 9,
            blend_ms: 1000,
            through_flat: false,
        });
        assert!(!n.changing() && n.state() != NodeState::Fault(Fault::IncompleteGait));
        n.on_message(&Message::Change {
            version: 8,
            blend_ms: 1000,
            through_flat: false,
        });
        assert!(n.changing());
        let mut last = n.targets();
        let mut worst: f32 = 0.0;
        for k in 0..1500 {
            if k % 400 == 399 {
                // The master repeats the change (and keeps the watchdog fed): no restart.
                n.on_message(&Message::Change {
                    version: 8,
                    blend_ms: 1000,
                    through_flat: false,
                });
            }
            n.tick(dt, [[0.0; 2]; 2]);
            let t = n.targets();
            worst = worst
                .max((t[0][0] - last[0][0]).abs())
                .max((t[0][1] - last[0][1]).abs());
            last = t;
        }
        // Steady rates are A_m w = 3 rad/s (3e-3 rad a tick); a jump would be ~2 rad.
        assert!(worst < 6e-3, "{worst} rad in one tick");
        assert!(!n.changing());
        let new = JmWave {
            a_m: 0.5,
            delta: 0.5,
            psi: 1.0,
        }
        .targets(n.phase());
        assert!((last[0][0] - new.0).abs() < 1e-6 && (last[0][1] - new.1).abs() < 1e-6);
        assert_eq!(n.state(), NodeState::Synchronising);
    }

    #[test]
    fn a_change_through_the_flat_pose_is_zero_half_way() {
        let mut n = node();
        n.on_message(&Message::Start { version: 7 });
        send_gait(&mut n, 8, 1.0);
        n.on_message(&Message::Change {
            version: 8,
            blend_ms: 400,
            through_flat: true,
        });
        for _ in 0..200 {
            n.tick(0.001, [[0.0; 2]; 2]);
        }
        let t = n.targets();
        assert!(t[0][0].abs() < 1e-5 && t[0][1].abs() < 1e-5, "{t:?}");
    }

    #[test]
    fn halt_stops_the_wave_and_brakes_until_the_next_start_not_a_change() {
        let mut n = node();
        n.on_message(&Message::Start { version: 7 });
        for _ in 0..300 {
            n.tick(0.001, [[0.0; 2]; 2]);
        }
        n.on_message(&Message::Halt);
        assert_eq!(n.state(), NodeState::Halted);
        let phase = n.phase();
        for _ in 0..300 {
            // The master repeats the halt (and keeps the watchdog fed).
            n.on_message(&Message::Halt);
            let c = n.tick(0.001, [[0.0; 2]; 2]);
            assert!(c.iter().flatten().all(|c| c.mode == Mode::Brake));
        }
        assert_eq!(n.phase(), phase, "the wave stopped");
        // A change still in flight does not leave the safe state; a start does.
        send_gait(&mut n, 8, 1.0);
        n.on_message(&Message::Change {
            version: 8,
            blend_ms: 100,
            through_flat: false,
        });
        assert_eq!(n.state(), NodeState::Halted);
        assert!(matches!(
            n.heartbeat(),
            Message::Heartbeat {
                state: StateCode::Halted,
                ..
            }
        ));
        n.on_message(&Message::Start { version: 8 });
        assert_eq!(n.state(), NodeState::Synchronising);
    }

    #[test]
    fn silence_longer_than_the_watchdog_brakes_the_motors() {
        let mut n = node();
        n.on_message(&Message::Start { version: 7 });
        for _ in 0..900 {
            let c = n.tick(0.001, [[0.0; 2]; 2]);
            assert_ne!(c[0][0].mode, Mode::Brake);
        }
        for _ in 0..200 {
            n.tick(0.001, [[0.0; 2]; 2]);
        }
        assert_eq!(n.state(), NodeState::Fault(Fault::BusSilent));
        assert!(n
            .tick(0.001, [[0.0; 2]; 2])
            .iter()
            .flatten()
            .all(|c| c.mode == Mode::Brake));
        assert!(matches!(
            n.fault(),
            Some(Message::Fault {
                code: FaultCode::BusSilent,
                ..
            })
        ));
    }

    #[test]
    fn beacons_lock_the_phase() {
        let mut n = node();
        n.on_message(&Message::Start { version: 7 });
        let mut master = 0.0f32;
        // The node's clock runs 2 % fast.
        for k in 0..20_000 {
            n.tick(0.00102, [[0.0; 2]; 2]);
            master = wrap(master + 1.5 * 0.001);
            if k % 100 == 0 {
                n.on_message(&Message::beacon(k as u16, master));
            }
        }
        assert_eq!(n.state(), NodeState::Running);
        assert!(
            wrap_diff(n.phase() - master).abs() < 0.002,
            "{}",
            wrap_diff(n.phase() - master)
        );
        assert!((n.rate_trim() + 0.0196).abs() < 0.002, "{}", n.rate_trim());
    }
}
