//! The actuation of the driven hinges: ideal servos, or the firmware nodes on the
//! simulated CAN bus through DC motors and the JM's differential ([`crate::hardware`]).
//!
//! Firmware drive: one node per CM ([`crate::hardware::MeshBus`]) runs its PID loops on the
//! motors of the active JMs it owns. The ideal differential turns the two motor angles
//! into each universal joint's pitch = (phi_1 + phi_2) / (4 * 4.8) and yaw =
//! (phi_2 - phi_1) / (4 * 4.8) (per joint: half the per-JM angles of
//! [`MotorWave::ideal_joint_angles`]). The gear train between the motors and the hinges is
//! a stiff spring-damper (the engine's servo gains); its torque on the hinges, reflected
//! through the differential, is the motors' load (virtual work). Inactive JMs keep the
//! servo model (pitch held, yaw held softly: docs/model.md, "1. The robot").

use crate::hardware::{BusConfig, DcMotor, MeshBus, MotorParams};
use crate::simulation::SimError;
use wormesh_core::formation::HingeKind;
use wormesh_core::gait::{MotorWave, GEAR_RATIO};
use wormesh_core::{Formation, Gait};

/// Nominal firmware tick, s (the step is split into whole ticks no longer than this).
const TICK: f64 = 1e-3;

/// What drives the pitch and yaw hinges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Drive {
    /// Position servos on the gait's joint angles (Eq. 1).
    #[default]
    Servo,
    /// The firmware core on every CM node, DC motors and the differential.
    Firmware,
}

impl Drive {
    /// `servo` or `firmware`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Servo => "servo",
            Self::Firmware => "firmware",
        }
    }
}

/// The state of one driven hinge as the drive sees it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HingeState {
    /// JM index.
    pub jm: usize,
    /// Pitch or yaw.
    pub kind: HingeKind,
    /// Angle, rad.
    pub q: f64,
    /// Rate, rad/s.
    pub rate: f64,
}

/// The firmware nodes and their motors.
pub(crate) struct Firmware {
    bus: MeshBus,
    /// The gait last sent to the nodes.
    sent: Gait,
    /// (node, slot) of each JM's motors; None for JMs no node drives.
    slots: Vec<Option<(usize, usize)>>,
    stiffness: f64,
    damping: f64,
}

/// d(joint angle)/d(motor angle) of the differential per universal joint.
const PER_MOTOR: f64 = 0.25 / GEAR_RATIO;

impl Firmware {
    /// The nodes of `formation` running `gait`; the gear train's stiffness and damping,
    /// N m/rad and N m s/rad.
    pub fn new(
        formation: &Formation,
        gait: &Gait,
        bus: BusConfig,
        motor: MotorParams,
        stiffness: f64,
        damping: f64,
    ) -> Result<Self, SimError> {
        // The load inertia comes from the bodies now.
        let motor = MotorParams {
            load_inertia: 0.0,
            ..motor
        };
        let bus = MeshBus::new(formation, gait, bus, motor).map_err(|e| SimError::Config {
            field: "gait".into(),
            value: gait.name.clone(),
            allowed: format!("a gait the CAN bus can carry ({e})"),
        })?;
        let slots = (0..formation.jms().len())
            .map(|k| gait.wave(k).and(bus.slot_of(k)))
            .collect();
        Ok(Self {
            bus,
            sent: gait.clone(),
            slots,
            stiffness,
            damping,
        })
    }

    /// The gait last sent to the nodes.
    pub fn sent(&self) -> &Gait {
        &self.sent
    }

    /// Sends a change to `gait` over the bus, blended over `blend` s (through the flat
    /// pose when the active chains change).
    pub fn change_to(
        &mut self,
        formation: &Formation,
        gait: &Gait,
        blend: f64,
        through_flat: bool,
    ) -> Result<(), SimError> {
        self.bus
            .change_to(formation, gait, blend, through_flat)
            .map_err(|e| SimError::Config {
                field: "gait".into(),
                value: gait.name.clone(),
                allowed: format!("a gait the CAN bus can carry ({e})"),
            })?;
        self.sent = gait.clone();
        Ok(())
    }

    /// Halts the nodes (the safe state: waves stopped, motors braked); repeated calls
    /// change nothing.
    pub fn halt(&mut self) {
        if !self.bus.halted() {
            self.bus.halt();
        }
    }

    /// Drives the motors of the JMs `gait` makes active (the others are held by the mesh).
    pub fn drive_active_of(&mut self, gait: &Gait) {
        self.slots = (0..self.slots.len())
            .map(|k| gait.wave(k).and(self.bus.slot_of(k)))
            .collect();
    }

    /// Whether JM `jm`'s pitch and yaw come from its motors.
    pub fn drives(&self, jm: usize) -> bool {
        self.slots.get(jm).is_some_and(|s| s.is_some())
    }

    /// The geared angle and rate of a `kind` hinge of JM `jm` from its motors (rad, rad/s).
    pub fn command(&self, jm: usize, kind: HingeKind) -> Option<(f64, f64)> {
        let (n, s) = self.slots.get(jm).copied().flatten()?;
        let [m1, m2] = &self.bus.motors[n][s];
        let (angles, rates) = (
            MotorWave::ideal_joint_angles(m1.angle, m2.angle),
            MotorWave::ideal_joint_angles(m1.rate, m2.rate),
        );
        // Per universal joint: half of the JM's angle.
        match kind {
            HingeKind::Pitch => Some((0.5 * angles.0, 0.5 * rates.0)),
            HingeKind::Yaw => Some((0.5 * angles.1, 0.5 * rates.1)),
            HingeKind::Roll => None,
        }
    }

    /// What the mechanism makes of the gait's motor wave (Eq. 1 at motor level, the ideal
    /// differential) for a `kind` hinge of JM `jm` at time `t` s, rad: the reference of
    /// the drive's tracking error.
    pub fn mechanism_target(gait: &Gait, jm: usize, kind: HingeKind, t: f64) -> f64 {
        // Firmware::new has refused a gait without a motor level (MeshBus::new).
        let Ok(Some(wave)) = gait.motor_wave(jm) else {
            return 0.0;
        };
        let (phi_1, phi_2) = wave.targets(gait.w, t);
        let (pitch, yaw) = MotorWave::ideal_joint_angles(phi_1, phi_2);
        match kind {
            HingeKind::Pitch => 0.5 * pitch,
            HingeKind::Yaw => 0.5 * yaw,
            HingeKind::Roll => 0.0,
        }
    }

    /// Runs the nodes and motors over `dt` s against the hinges in `hinges` (frozen over
    /// the step): the gear train's reaction loads the motors at every tick.
    pub fn advance(&mut self, dt: f64, hinges: &[HingeState]) {
        let ticks = (dt / TICK).ceil().max(1.0) as usize;
        self.bus.config.tick = dt / ticks as f64;
        for _ in 0..ticks {
            for loads in &mut self.bus.loads {
                *loads = [[0.0; 2]; 2];
            }
            for h in hinges {
                let kind = h.kind;
                let (Some((n, s)), Some((q, rate))) = (self.slots[h.jm], self.command(h.jm, kind))
                else {
                    continue;
                };
                // Torque of the gear train on the hinge; by virtual work the motors carry
                // PER_MOTOR of it each (pitch on both, yaw with opposite signs).
                let torque = self.stiffness * (q - h.q) + self.damping * (rate - h.rate);
                let share = PER_MOTOR * torque * GEAR_RATIO;
                let sign = if kind == HingeKind::Yaw { -1.0 } else { 1.0 };
                self.bus.loads[n][s][0] += sign * share;
                self.bus.loads[n][s][1] += share;
            }
            self.bus.step();
        }
    }

    /// The motors of every JM a node drives: (JM index, its two motors).
    pub fn motors(&self) -> impl Iterator<Item = (usize, &[DcMotor; 2])> + '_ {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.map(|(n, s)| (k, &self.bus.motors[n][s])))
    }

    /// The bus (nodes, motors).
    #[cfg(test)]
    pub fn bus(&self) -> &MeshBus {
        &self.bus
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unloaded_motors_give_the_gaits_joint_angles() {
        // The differential's geared motor angles against Eq. 1 for table3 (Delta 0.25 pi)
        // written for the ideal differential.
        let f = Formation::imc();
        let mut spec = wormesh_core::gait::presets::spec("gait", "table3").unwrap();
        spec.set("mechanism=ideal").unwrap();
        let g = Gait::resolve(&spec, &f).unwrap();
        let mut fw = Firmware::new(
            &f,
            &g,
            BusConfig::default(),
            MotorParams::default(),
            300.0,
            3.0,
        )
        .unwrap();
        let mut worst: f64 = 0.0;
        let mut amplitude: f64 = 0.0;
        for step in 0..2000 {
            fw.advance(0.004, &[]);
            let t = fw.bus().time();
            if step < 500 {
                continue;
            }
            for k in (0..f.jms().len()).filter(|&k| fw.drives(k)) {
                if let wormesh_core::gait::JointTargets::Active { pitch, yaw } = g.targets(k, t) {
                    let (p, _) = fw.command(k, HingeKind::Pitch).unwrap();
                    let (y, _) = fw.command(k, HingeKind::Yaw).unwrap();
                    worst = worst.max((p - pitch).abs()).max((y - yaw).abs());
                    let ideal = Firmware::mechanism_target(&g, k, HingeKind::Yaw, t);
                    assert!((ideal - yaw).abs() < 1e-9 * amplitude.max(1.0));
                    amplitude = amplitude.max(pitch.abs()).max(yaw.abs());
                }
            }
        }
        assert!(amplitude > 0.01, "{amplitude}");
        assert!(
            worst < 0.05 * amplitude,
            "worst {worst} rad against amplitude {amplitude} rad"
        );
    }
}
