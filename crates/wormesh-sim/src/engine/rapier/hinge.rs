//! One hinge of the mesh in rapier3d: an axis of the ball joint at a JM end, driven as
//! a servo or a passive spring through rapier's implicit multibody joint springs.

use super::RapierConfig;
use rapier3d_f64::prelude::*;
use wormesh_core::formation::{HingeKind, Morphology};
use wormesh_core::gait::JointTargets;
use wormesh_core::schedule::GaitSchedule;

/// Stiffness of the stops of the spring hinges, N m/rad.
const STOP_STIFFNESS: f64 = 300.0;

/// One hinge of the mesh: an axis of the ball joint at a JM end.
#[derive(Debug, Clone)]
pub(crate) struct Hinge {
    /// The multibody joint of its JM end (shared by the end's three hinges).
    pub handle: MultibodyJointHandle,
    /// The JM it belongs to.
    pub jm: usize,
    /// Roll, yaw or pitch.
    pub kind: HingeKind,
    /// Whether it follows the gait (pitch and yaw of an active JM, pitch of an inactive
    /// one held at zero) rather than being a spring (rolls, inactive yaw).
    pub driven: bool,
    /// Stiffness of its servo or spring, N m/rad (positive: the specs' ranges).
    pub stiffness: f64,
    /// Its damping, N m s/rad.
    pub damping: f64,
    /// The end's roll, yaw and pitch axes in the CM's frame, in the order they act.
    pub axes: [Vector; 3],
    /// Which of them this hinge is.
    pub index: usize,
    /// The index of the ball joint's axis it acts on and the hinge axis's sign along it.
    pub motor: (usize, f64),
    /// Its stop, rad (springs only).
    pub limit: Option<f64>,
}

/// The angles (a1, a2, a3) of `rot` = R(axes[0], a1) R(axes[1], a2) R(axes[2], a3) for
/// three orthogonal unit axes, rad.
pub(crate) fn angles(rot: Rotation, axes: &[Vector; 3]) -> [f64; 3] {
    let b = Matrix::from_cols(axes[0], axes[1], axes[2]);
    let r = b.transpose() * Matrix::from_quat(rot) * b;
    // In the axes' basis r = Rx(a1) Ry(a2) Rz(a3), angles negated if the basis is
    // left-handed.
    let s = b.determinant().signum();
    let (c0, c1, c2) = (r.x_axis, r.y_axis, r.z_axis);
    let a2 = c2.x.clamp(-1.0, 1.0).asin();
    let a1 = (-c2.y).atan2(c2.z);
    let a3 = (-c1.x).atan2(c0.x);
    [s * a1, s * a2, s * a3]
}

impl Hinge {
    /// Sets the hinge's role for a JM that is `active` (on the gait's chains) or not:
    /// pitch is always a servo (held at zero on inactive JMs), roll always a spring with
    /// its stop, yaw a servo on active JMs and a soft spring with its stop on inactive
    /// ones. The servos carry no stop: the gait's amplitudes are checked against the
    /// joint ranges when it is read.
    pub fn set_role(&mut self, active: bool, m: &Morphology, config: &RapierConfig) {
        let (limit, (stiffness, damping)) = match self.kind {
            HingeKind::Roll => (
                Some(m.roll_limit),
                (m.roll_stiffness, config.passive_damping),
            ),
            HingeKind::Yaw if !active => (
                Some(m.yaw_limit),
                (m.yaw_hold_stiffness, config.passive_damping),
            ),
            HingeKind::Yaw | HingeKind::Pitch => {
                (None, (config.servo_stiffness, config.servo_damping))
            }
        };
        self.limit = limit;
        self.driven = limit.is_none();
        self.stiffness = stiffness;
        self.damping = damping;
    }

    fn angle(&self, joint: &MultibodyJoint) -> f64 {
        angles(joint.joint_rot(), &self.axes)[self.index]
    }

    /// Angle and rate of the hinge in `world`, rad and rad/s (the rate: the end's
    /// relative angular velocity along the hinge's axis).
    pub fn state(&self, world: &PhysicsWorld) -> Option<(f64, f64)> {
        let (mb, link) = world.multibody_joints.get(self.handle)?;
        let l = mb.link(link)?;
        let (k, sign) = self.motor;
        let rate = mb.joint_velocity(l).get(k).copied()?;
        Some((self.angle(l.joint()), sign * rate))
    }

    /// Drives the hinge in `world` towards angle `target` rad at rate `rate` rad/s: a
    /// spring of `stiffness` and `damping` (servo or passive spring) integrated
    /// implicitly in the multibody's dynamics (no constraint row). The ball joint's
    /// coordinates integrate its angular velocity and drift from the hinge angles, so
    /// the spring's rest is the current coordinate plus the angle's error; the damping
    /// acts on the joint's rate, so the rest leads by `damping / stiffness * rate`.
    pub fn set_motor(&self, world: &mut PhysicsWorld, target: f64, rate: f64) {
        let Some(l) = world
            .multibody_joints
            .get_mut(self.handle)
            .and_then(|(mb, link)| mb.link_mut(link))
        else {
            return;
        };
        let (k, sign) = self.motor;
        let angle = self.angle(&l.joint);
        let offset = l.joint.coords()[3 + k] - sign * angle;
        let lead = self.damping / self.stiffness * rate;
        let (mut stiffness, mut rest) = (self.stiffness, target + lead);
        // Past its stop, a spring hinge also meets the stop's spring, whose rest is the
        // stop: a soft stop without a constraint row.
        if let Some(limit) = self.limit.filter(|&limit| angle.abs() > limit) {
            let stop = limit.copysign(angle);
            rest = (stiffness * rest + STOP_STIFFNESS * stop) / (stiffness + STOP_STIFFNESS);
            stiffness += STOP_STIFFNESS;
        }
        l.joint.set_spring(3 + k, stiffness, offset + sign * rest);
    }

    /// The schedule's angle of this hinge at time `t` s, rad (springs: 0).
    pub fn target(&self, schedule: &dyn GaitSchedule, t: f64) -> f64 {
        match (schedule.targets(self.jm, t), self.kind) {
            (JointTargets::Active { pitch, .. }, HingeKind::Pitch) => pitch,
            (JointTargets::Active { yaw, .. }, HingeKind::Yaw) => yaw,
            _ => 0.0,
        }
    }
}
