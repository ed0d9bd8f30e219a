//! The mesh in rapier3d: bodies, hinges and the loop-closing welds.
//!
//! Each CM is the root of its own multibody (reduced coordinates), which holds the near
//! half of every JM at that CM: the passive roll hinge, the universal joint's yaw and
//! pitch hinges (the exported MJCF's layout, [`wormesh_core::formation::EndHinge`]), then
//! half of the JM link. The two halves of a JM are welded at its middle by an impulse
//! joint; these welds close the mesh's loops. Small multibodies keep the mass matrices
//! cheap (their cost grows with the cube of the degrees of freedom).

use super::RapierConfig;
use rapier3d_f64::prelude::*;
use wormesh_core::formation::{Direction, HingeKind};
use wormesh_core::gait::JointTargets;
use wormesh_core::{Formation, Gait};

/// Mass of each of the two small bodies between the hinges of a JM end, kg (taken from
/// the JM's mass).
const HINGE_BODY_MASS: f64 = 0.005;
/// Radius of gyration of those bodies, m.
const HINGE_BODY_RADIUS: f64 = 0.005;

/// One hinge of the mesh.
#[derive(Debug, Clone)]
pub(super) struct Hinge {
    /// Its multibody joint.
    pub handle: MultibodyJointHandle,
    /// The JM it belongs to.
    pub jm: usize,
    /// Roll, yaw or pitch.
    pub kind: HingeKind,
    /// Whether it follows the gait (pitch and yaw of an active JM, pitch of an inactive
    /// one held at zero) rather than being a spring (rolls, inactive yaw).
    pub driven: bool,
    /// Motor stiffness, N m/rad.
    pub stiffness: f64,
    /// Motor damping, N m s/rad.
    pub damping: f64,
}

impl Hinge {
    /// Angle and rate of the hinge in `world`, rad and rad/s.
    pub fn state(&self, world: &PhysicsWorld) -> Option<(f64, f64)> {
        let (mb, link) = world.multibody_joints.get(self.handle)?;
        let l = mb.link(link)?;
        let rate = mb.joint_velocity(l).iter().next().copied()?;
        Some((l.joint().coords()[3], rate))
    }

    /// Sets the hinge's motor in `world`: angle `target` rad, rate `rate` rad/s.
    pub fn set_motor(&self, world: &mut PhysicsWorld, target: f64, rate: f64) {
        if let Some(l) = world
            .multibody_joints
            .get_mut(self.handle)
            .and_then(|(mb, link)| mb.link_mut(link))
        {
            l.joint
                .data
                .set_motor(JointAxis::AngX, target, rate, self.stiffness, self.damping);
        }
    }

    /// The gait's angle of this hinge at time `t` s, rad (springs: 0).
    pub fn target(&self, gait: &Gait, t: f64) -> f64 {
        match (gait.targets(self.jm, t), self.kind) {
            (JointTargets::Active { pitch, .. }, HingeKind::Pitch) => pitch,
            (JointTargets::Active { yaw, .. }, HingeKind::Yaw) => yaw,
            _ => 0.0,
        }
    }
}

/// A weld closing a JM at its middle: the anchor points in each half's frame.
#[derive(Debug, Clone)]
pub(super) struct Weld {
    pub bodies: [RigidBodyHandle; 2],
    pub anchors: [Vector; 2],
}

/// The mesh's handles.
#[derive(Debug, Clone)]
pub(super) struct Mesh {
    /// CM bodies, in formation order.
    pub cms: Vec<RigidBodyHandle>,
    /// Every hinge.
    pub hinges: Vec<Hinge>,
    /// The loop-closing welds, one per JM.
    pub welds: Vec<Weld>,
    /// The ground's collider.
    pub ground: ColliderHandle,
}

fn vector(a: [f64; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

/// The order in which the JMs are built: chain by chain, every other chain of a direction
/// from its far end (a boustrophedon). Rapier's Gauss-Seidel sweeps follow the build
/// order, and a sweep that always runs the same way along the chains drifts the mesh that
/// way; alternating the direction cancels most of it (docs/simulation.md, solver study).
fn build_order(formation: &Formation) -> Vec<usize> {
    let mut order = Vec::with_capacity(formation.jms().len());
    let mut flip = [false, false];
    for chain in formation.chains() {
        let f = &mut flip[chain.direction as usize];
        if *f {
            order.extend(chain.jms.iter().rev());
        } else {
            order.extend(chain.jms.iter());
        }
        *f = !*f;
    }
    order
}

/// Builds the flat mesh of `formation` standing on the ground plane z = 0 of friction
/// `friction`, hinges set up for `gait`.
pub(super) fn build(
    world: &mut PhysicsWorld,
    formation: &Formation,
    gait: &Gait,
    friction: f64,
    config: &RapierConfig,
) -> Mesh {
    let m = &formation.morphology;
    let (h, l, hj) = (m.cm_size, m.jm_length, m.jm_height);
    // The robot touches the ground only (neighbouring modules never collide).
    let robot = InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
    let floor = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
    let ground_body = world.bodies.insert(RigidBodyBuilder::fixed());
    let ground = world.colliders.insert_with_parent(
        ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z))
            .friction(friction)
            .collision_groups(floor),
        ground_body,
        &mut world.bodies,
    );
    let body = |world: &mut PhysicsWorld, at: Vector, collider: Option<ColliderBuilder>| {
        let mut b = RigidBodyBuilder::dynamic().translation(at).can_sleep(false);
        if collider.is_none() {
            let i = 0.4 * HINGE_BODY_MASS * HINGE_BODY_RADIUS * HINGE_BODY_RADIUS;
            b = b.additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                HINGE_BODY_MASS,
                Vector::splat(i),
            ));
        }
        let handle = world.bodies.insert(b);
        if let Some(c) = collider {
            world.colliders.insert_with_parent(
                c.friction(friction).collision_groups(robot),
                handle,
                &mut world.bodies,
            );
        }
        handle
    };
    let z0 = 0.5 * h;
    let centre = |c: usize| {
        let p = formation.flat_position(c);
        Vector::new(p[0], p[1], z0)
    };
    let cms: Vec<RigidBodyHandle> = (0..formation.cells().len())
        .map(|c| {
            let cube = ColliderBuilder::cuboid(0.5 * h, 0.5 * h, 0.5 * h).mass(m.cm_mass);
            body(world, centre(c), Some(cube))
        })
        .collect();
    let half_mass = 0.5 * m.jm_mass - 2.0 * HINGE_BODY_MASS;
    let mut hinges = Vec::new();
    let mut welds = Vec::new();
    for k in build_order(formation) {
        let jm = &formation.jms()[k];
        let active = gait.wave(k).is_some();
        let mut halves = Vec::new();
        for (end, cell) in [(0, jm.from), (1, jm.to)] {
            let reversed = end == 1;
            let d = vector(jm.direction.unit()) * if reversed { -1.0 } else { 1.0 };
            let hinge_at = centre(cell) + d * (0.5 * h);
            let b1 = body(world, hinge_at, None);
            let b2 = body(world, hinge_at, None);
            let e = 0.25 * l;
            let size = |along: f64, across: f64| match jm.direction {
                Direction::X => (along, across, across),
                Direction::Y => (across, along, across),
            };
            let (sx, sy, sz) = size(e, 0.5 * hj);
            let half = body(
                world,
                hinge_at + d * e,
                Some(ColliderBuilder::cuboid(sx, sy, sz).mass(half_mass)),
            );
            let chain = [
                (cms[cell], b1, d * (0.5 * h), Vector::ZERO),
                (b1, b2, Vector::ZERO, Vector::ZERO),
                (b2, half, Vector::ZERO, -d * e),
            ];
            for (spec, (parent, child, a1, a2)) in jm.end_hinges(end, reversed).iter().zip(chain) {
                let (driven, limit, (stiffness, damping)) = match spec.kind {
                    HingeKind::Roll => (
                        false,
                        m.roll_limit,
                        (m.roll_stiffness, config.passive_damping),
                    ),
                    HingeKind::Yaw if !active => (
                        false,
                        m.yaw_limit,
                        (m.yaw_hold_stiffness, config.passive_damping),
                    ),
                    HingeKind::Yaw => (
                        true,
                        m.yaw_limit,
                        (config.servo_stiffness, config.servo_damping),
                    ),
                    HingeKind::Pitch => (
                        true,
                        m.pitch_limit,
                        (config.servo_stiffness, config.servo_damping),
                    ),
                };
                let mut joint = RevoluteJointBuilder::new(vector(spec.axis))
                    .local_anchor1(a1)
                    .local_anchor2(a2)
                    .motor_model(MotorModel::ForceBased)
                    .motor_position(0.0, stiffness, damping);
                // Stops on the springs; the servos' targets are within their range (the
                // gait is checked against it), and each limit costs a constraint row.
                if !driven {
                    joint = joint.limits([-limit, limit]);
                }
                // The child is new and free, so the insertion cannot fail: it joins the
                // CM's multibody.
                if let Some(handle) = world.multibody_joints.insert(parent, child, joint, true) {
                    hinges.push(Hinge {
                        handle,
                        jm: k,
                        kind: spec.kind,
                        driven,
                        stiffness,
                        damping,
                    });
                }
            }
            halves.push((half, d * e));
        }
        let weld = FixedJointBuilder::new()
            .local_anchor1(halves[0].1)
            .local_anchor2(halves[1].1);
        world
            .impulse_joints
            .insert(halves[0].0, halves[1].0, weld, true);
        welds.push(Weld {
            bodies: [halves[0].0, halves[1].0],
            anchors: [halves[0].1, halves[1].1],
        });
    }
    Mesh {
        cms,
        hinges,
        welds,
        ground,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_other_chain_is_built_from_its_far_end() {
        let imc = Formation::imc();
        let order = build_order(&imc);
        // Y-chains (columns) Mjy1-2, Mjy3-4, Mjy5-6 then the X-chains (rows).
        assert_eq!(order, vec![0, 1, 3, 2, 4, 5, 6, 7, 9, 8, 10, 11]);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..imc.jms().len()).collect::<Vec<_>>());
    }
}
