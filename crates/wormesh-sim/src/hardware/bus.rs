//! The CM nodes of a formation on a simulated CAN bus: a master (the host) broadcasts the
//! gait, the start and a phase beacon every 100 ms; each frame reaches each node after a
//! latency unless lost; each node's clock runs at its own rate; each node drives the
//! motors of its JMs (the JMs that leave it along +X_b and +Y_b) through the DC motor
//! model.

use super::motor::{DcMotor, MotorParams};
use std::collections::VecDeque;
use wormesh_core::{Formation, Gait};
use wormesh_firmware::can::{CanFrame, Message};
use wormesh_firmware::{Node, NodeConfig};
use wormesh_robot::{Master, RobotError};

/// Bus and clock settings.
#[derive(Debug, Clone, PartialEq)]
pub struct BusConfig {
    /// Latency of every frame, s.
    pub latency: f64,
    /// Probability that a node misses a frame.
    pub loss: f64,
    /// Clock rate error of each node (0.02 = 2 % fast), by node index; missing ones 0.
    pub drift: Vec<f64>,
    /// Beacon period of the master, s.
    pub beacon_period: f64,
    /// Firmware tick, s (true time).
    pub tick: f64,
    /// Seed of the loss process.
    pub seed: u64,
}

impl Default for BusConfig {
    fn default() -> Self {
        Self {
            latency: 2e-4,
            loss: 0.0,
            drift: Vec::new(),
            beacon_period: 0.1,
            tick: 1e-3,
            seed: 1,
        }
    }
}

/// The mesh's nodes, motors and bus.
pub struct MeshBus {
    /// Settings.
    pub config: BusConfig,
    /// One node per CM.
    pub nodes: Vec<Node>,
    /// Motors per node: [slot][motor].
    pub motors: Vec<[[DcMotor; 2]; 2]>,
    /// Load torque on each motor, joint side (as [`DcMotor::step`] takes it), N m:
    /// [node][slot][motor]; zero unless a body model sets it.
    pub loads: Vec<[[f64; 2]; 2]>,
    queue: VecDeque<(f64, CanFrame)>,
    /// The host's side: the gait, its changes and the beacons, on the master's clock.
    master: Master,
    rng: u64,
    /// Frames sent by the master.
    pub sent: u64,
    /// Frames lost (per receiving node).
    pub lost: u64,
    silent: bool,
}

impl MeshBus {
    /// The nodes of `formation` running `gait` (motor level through its mechanism); an
    /// error when the gait's frames cannot be sent.
    pub fn new(
        formation: &Formation,
        gait: &Gait,
        config: BusConfig,
        motor: MotorParams,
    ) -> Result<Self, RobotError> {
        let mut nodes = Vec::new();
        for (c, _) in formation.cells().iter().enumerate() {
            let mut jms = [None, None];
            let mut n = 0;
            for (k, jm) in formation.jms().iter().enumerate() {
                if jm.from == c && n < 2 {
                    jms[n] = Some(k as u8);
                    n += 1;
                }
            }
            nodes.push(Node::new(NodeConfig {
                node: c as u8,
                jms,
                ..NodeConfig::default()
            }));
        }
        let motors = vec![[[DcMotor::new(motor); 2]; 2]; nodes.len()];
        let loads = vec![[[0.0; 2]; 2]; nodes.len()];
        // The gait (version 1) then the start; the master repeats both every second, so
        // a node that lost a frame catches up (a running node ignores the repeats).
        let master = Master::new(formation, gait, config.beacon_period)?;
        Ok(Self {
            rng: config.seed.max(1),
            config,
            nodes,
            motors,
            loads,
            queue: VecDeque::new(),
            master,
            sent: 0,
            lost: 0,
            silent: false,
        })
    }

    /// Changes the mesh to `gait` from now on: its frames under the next version and a
    /// change blended over `blend` s (through the flat pose when `through_flat`), sent at
    /// the next tick and repeated every second like the start; the master's phase runs
    /// on at the new gait's rate. An error when the gait's frames cannot be sent or the
    /// blend is longer than the protocol's 65.535 s.
    pub fn change_to(
        &mut self,
        formation: &Formation,
        gait: &Gait,
        blend: f64,
        through_flat: bool,
    ) -> Result<(), RobotError> {
        self.master.change_to(formation, gait, blend, through_flat)
    }

    /// Brings the mesh to its safe state: the master sends the halt (waves stopped,
    /// motors braked) instead of the gait from the next tick.
    pub fn halt(&mut self) {
        self.master.halt();
    }

    /// Whether the mesh was halted.
    pub fn halted(&self) -> bool {
        self.master.halted()
    }

    fn send(&mut self, m: Message) {
        if let Ok(f) = m.encode() {
            self.queue
                .push_back((self.master.time() + self.config.latency, f));
            self.sent += 1;
        }
    }

    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Stops the master from sending (to test the watchdog).
    pub fn silence(&mut self) {
        self.silent = true;
    }

    /// The (node, slot) driving JM `jm`, if any node drives it.
    pub fn slot_of(&self, jm: usize) -> Option<(usize, usize)> {
        self.nodes.iter().enumerate().find_map(|(n, node)| {
            let s = node.config.jms.iter().position(|j| *j == Some(jm as u8))?;
            Some((n, s))
        })
    }

    /// True time, s.
    pub fn time(&self) -> f64 {
        self.master.time()
    }

    /// The master's wave phase, rad.
    pub fn master_phase(&self) -> f64 {
        self.master.phase()
    }

    /// Advances one firmware tick.
    pub fn step(&mut self) {
        let dt = self.config.tick;
        if !self.silent {
            let mut due = Vec::new();
            self.master.due(&mut due);
            for m in due {
                self.send(m);
            }
        }
        // Deliver what is due, each node losing frames on its own.
        while let Some(&(due, frame)) = self.queue.front() {
            if due > self.master.time() {
                break;
            }
            self.queue.pop_front();
            let Ok(msg) = Message::decode(&frame) else {
                continue;
            };
            for n in 0..self.nodes.len() {
                if self.uniform() < self.config.loss {
                    self.lost += 1;
                    continue;
                }
                self.nodes[n].on_message(&msg);
            }
        }
        for n in 0..self.nodes.len() {
            let drift = self.config.drift.get(n).copied().unwrap_or(0.0);
            let m = &self.motors[n];
            let angles = [
                [m[0][0].angle as f32, m[0][1].angle as f32],
                [m[1][0].angle as f32, m[1][1].angle as f32],
            ];
            let commands = self.nodes[n].tick((dt * (1.0 + drift)) as f32, angles);
            for (s, cmds) in commands.iter().enumerate() {
                for (m, c) in cmds.iter().enumerate() {
                    self.motors[n][s][m].step(*c, self.loads[n][s][m], dt);
                }
            }
        }
        self.master.advance(dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wormesh_firmware::hbridge::Mode;
    use wormesh_firmware::wave::wrap_diff;
    use wormesh_firmware::NodeState;

    #[test]
    fn phases_stay_within_2_degrees_with_2_percent_drift_and_10_percent_loss_for_10_minutes() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let drift: Vec<f64> = (0..9).map(|k| -0.02 + 0.04 * k as f64 / 8.0).collect();
        let config = BusConfig {
            loss: 0.10,
            drift,
            ..BusConfig::default()
        };
        let mut bus = MeshBus::new(&f, &g, config, MotorParams::default()).unwrap();
        let mut worst: f32 = 0.0;
        for k in 0..600_000 {
            bus.step();
            // After five seconds of start-up, every node against every other.
            if k > 5000 && k % 50 == 0 {
                let phases: Vec<f32> = bus.nodes.iter().map(|n| n.phase()).collect();
                for a in &phases {
                    for b in &phases {
                        worst = worst.max(wrap_diff(a - b).abs());
                    }
                }
            }
        }
        assert!(bus.lost > 0);
        let states: Vec<NodeState> = bus.nodes.iter().map(|n| n.state()).collect();
        assert!(
            states.iter().all(|s| *s == NodeState::Running),
            "{states:?}, worst {}",
            worst.to_degrees()
        );
        eprintln!(
            "phase spread over 10 min: {:.4} deg, {} frames lost",
            worst.to_degrees(),
            bus.lost
        );
        assert!(
            worst.to_degrees() < 2.0,
            "worst phase spread {:.3} deg",
            worst.to_degrees()
        );
    }

    #[test]
    fn a_silent_bus_brakes_every_node() {
        let f = Formation::imc();
        let g = Gait::preset("fig9a", &f).unwrap();
        let mut bus = MeshBus::new(&f, &g, BusConfig::default(), MotorParams::default()).unwrap();
        for _ in 0..2000 {
            bus.step();
        }
        assert!(bus.nodes.iter().all(|n| n.state() == NodeState::Running));
        bus.silence();
        for _ in 0..1100 {
            bus.step();
        }
        for n in &mut bus.nodes {
            assert!(matches!(n.state(), NodeState::Fault(_)));
            assert!(n
                .tick(0.001, [[0.0; 2]; 2])
                .iter()
                .flatten()
                .all(|c| c.mode == Mode::Brake));
        }
    }

    #[test]
    fn motors_track_the_gait_through_the_firmware() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let mut bus = MeshBus::new(&f, &g, BusConfig::default(), MotorParams::default()).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            bus.step();
            if k > 2000 {
                for (n, node) in bus.nodes.iter().enumerate() {
                    for (motors, targets) in bus.motors[n].iter().zip(node.targets()) {
                        for (motor, target) in motors.iter().zip(targets) {
                            worst = worst.max((motor.angle - target as f64).abs());
                        }
                    }
                }
            }
        }
        eprintln!(
            "worst joint tracking error {:.3} deg",
            (worst / 4.8).to_degrees()
        );
        // Motor-shaft error; the joint error is 4.8 times smaller.
        assert!(
            worst / 4.8 < 1f64.to_radians(),
            "joint error {:.3} deg",
            (worst / 4.8).to_degrees()
        );
    }
}
