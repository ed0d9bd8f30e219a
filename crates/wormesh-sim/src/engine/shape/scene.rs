//! The shape engine's [`Scene`]: the body model's modules placed by the body pose, and
//! the contacts' forces at that pose. In the quasi-static mode they are the normal forces
//! of the vertical balance at the instant and the friction forces of the friction balance
//! solved at the instant, as a step solves it at its midpoint (without the momentum: the
//! step's forces differ from these by the body's mass times its acceleration, a small
//! part of m g); in the inertial mode the contact law at the points' penetrations and
//! velocities, as the inertial step applies them.

use super::{friction_contacts, planar_pull, Part, ShapeBody};
use crate::contact::dissipation::{drift_velocities, min_dissipation};
use crate::contact::stance::{stand_with_rates, ContactBody, Stance};
use crate::scene::{Scene, SceneContact};
use crate::terrain::Terrain;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use wormesh_core::kinematics::Pose2;
use wormesh_core::schedule::GaitSchedule;

/// Smallest slip regularisation of the scene's friction balance, m/s (the quasi-static
/// mode's default, [`super::QuasiStaticConfig`]).
const EPS_MIN: f64 = 1e-9;

/// The inertial mode's body velocity for [`ShapeBody::scene_with`], world frame: the
/// centre of mass's (m/s) and the angular velocity (rad/s).
pub(super) type Motion = (Vector3<f64>, Vector3<f64>);

impl ShapeBody<'_> {
    /// Fills `out` with the body at `t` whose centre of mass is at (pose.x, pose.y, `z`)
    /// with orientation `rot`, and the contact forces there: with the inertial mode's
    /// `motion` the contact law's at the points' penetrations and velocities; without,
    /// the quasi-static balance's at the instant.
    pub(super) fn scene_with(
        &mut self,
        schedule: &dyn GaitSchedule,
        (pose, rot, z): (Pose2, Rotation3<f64>, f64),
        motion: Option<Motion>,
        t: f64,
        out: &mut Scene,
    ) {
        out.clear(t);
        let mut sample = std::mem::take(&mut self.cm_sample);
        self.models.eval(schedule, t, Part::Modules, &mut sample);
        let placement = Isometry3::from_parts(
            Translation3::new(pose.x, pose.y, z),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        let formation = self.models.formation();
        out.add_mesh(
            formation,
            (&sample.cm_poses, &sample.jm_poses, &sample.jm_angles),
            &placement,
        );
        self.models.eval(schedule, t, Part::Points, &mut sample);
        let terrain = self.terrain;
        let elements = &self.models.layout.elements;
        match motion {
            Some((v, omega)) => {
                let c = Vector3::new(pose.x, pose.y, z);
                inertial_contacts(
                    terrain,
                    (&sample.points, &sample.point_rates),
                    elements,
                    (c, rot, v, omega),
                    out,
                );
            }
            None => {
                let (roll, pitch, _) = rot.euler_angles();
                let body = ContactBody {
                    mass: self.models.mass(),
                    points: &sample.points,
                    elements,
                };
                let rates = Some(sample.point_rates.as_slice());
                let at = (pose.x, pose.y, pose.theta);
                if let Some((s, u_dot)) =
                    stand_with_rates(terrain, &body, rates, at, Some((z, roll, pitch)))
                {
                    let drifts = drift_velocities(
                        &sample.points,
                        &sample.point_rates,
                        pose.theta,
                        &s,
                        &u_dot,
                    );
                    let at = (pose.x, pose.y);
                    let friction = friction_forces(terrain, &body, (&s, &drifts), at);
                    for ((n, o), f) in s.normals.iter().zip(&s.offsets).zip(friction) {
                        if *n <= 0.0 {
                            continue;
                        }
                        let point = Vector3::new(pose.x + o.x, pose.y + o.y, s.z + o.z);
                        let [gx, gy] = terrain.gradient(point.x, point.y);
                        let normal = Vector3::new(-gx, -gy, 1.0).normalize();
                        out.contacts.push(SceneContact {
                            point,
                            force: normal * *n + Vector3::new(f.x, f.y, 0.0),
                        });
                    }
                }
            }
        }
        self.cm_sample = sample;
    }
}

/// The friction force of every contact point (world axes, N; zero on unloaded points) in
/// the quasi-static friction balance (without momentum) of stance `s` with point drifts
/// `drifts`, the body's centre of mass at (x, y) m: the least-dissipation twist's slips
/// through the contact law (zeros when the balance has no solution).
fn friction_forces(
    terrain: &Terrain,
    body: &ContactBody,
    (s, drifts): (&Stance, &[Vector3<f64>]),
    (x, y): (f64, f64),
) -> Vec<Vector2<f64>> {
    let contacts = friction_contacts(terrain, body, s, drifts, (x, y));
    let pull = planar_pull(terrain, body.mass, s, (x, y));
    let Some((nu, _)) = min_dissipation(&contacts, pull, None, Vector3::zeros(), EPS_MIN) else {
        return vec![Vector2::zeros(); contacts.len()];
    };
    contacts
        .iter()
        .map(|c| {
            if c.load > 0.0 {
                c.law.tangential(c.element, c.load, c.slip(&nu), EPS_MIN).0
            } else {
                Vector2::zeros()
            }
        })
        .collect()
}

/// The contacts of the inertial mode: every penetrating point's normal force (with its
/// damping) and friction at its velocity, as the inertial step applies them; the body's
/// centre of mass `c`, orientation `rot`, velocity `v` and angular velocity `omega`.
fn inertial_contacts(
    terrain: &Terrain,
    (points, rates): (&[Vector3<f64>], &[Vector3<f64>]),
    elements: &[crate::contact::Element],
    (c, rot, v, omega): (Vector3<f64>, Rotation3<f64>, Vector3<f64>, Vector3<f64>),
    out: &mut Scene,
) {
    let eps = terrain.slip_scale();
    let plane = terrain.ground().plane_height().is_some();
    for ((p, pr), &e) in points.iter().zip(rates).zip(elements) {
        let o = rot * p;
        let pos = c + o;
        let vel = v + omega.cross(&o) + rot * pr;
        let depth = terrain.height(pos.x, pos.y) - pos.z;
        if depth <= 0.0 {
            continue;
        }
        let force = super::inertial::point_force(terrain, (e, depth, plane, eps), &pos, &vel);
        if force.normal <= 0.0 {
            continue;
        }
        let force = force.force;
        out.contacts.push(SceneContact { point: pos, force });
    }
}

#[cfg(test)]
mod tests {
    use super::super::{QuasiStatic, QuasiStaticConfig, ShapeConfig};
    use super::*;
    use crate::contact::stance::orientation;
    use crate::engine::Engine;
    use crate::simulation::ContactStats;
    use crate::TerrainSpec;
    use wormesh_core::{Formation, Gait};

    fn sums(scene: &Scene) -> Vector3<f64> {
        scene.contacts.iter().map(|c| c.force).sum()
    }

    #[test]
    fn quasi_static_contacts_carry_the_weight_and_balance_their_friction() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let weight = f.mass() * wormesh_core::GRAVITY;
        for (toml, pull) in [
            ("", 0.0),
            ("kind = \"slope\"\nangle_deg = 5\nuphill_deg = 90", 5.0),
        ] {
            let ground = TerrainSpec::from_toml(toml).unwrap().build().unwrap();
            let mut engine = QuasiStatic::new(&f, &ground, &QuasiStaticConfig::default());
            let dt = g.period() / 200.0;
            engine.start(&g, dt).unwrap();
            let mut stats = ContactStats::default();
            let mut scene = Scene::default();
            let mut slipping = 0.0_f64;
            for i in 0..60 {
                engine.step(&g, i as f64 * dt, dt, &mut stats).unwrap();
                assert!(engine.scene(&g, (i + 1) as f64 * dt, &mut scene));
                let total = sums(&scene);
                let a = f64::to_radians(pull);
                assert!(
                    (total.z - weight * a.cos()).abs() < 1e-6 * weight,
                    "{total}"
                );
                // Friction holds gravity's pull along the slope (+y uphill), no more.
                assert!(total.x.abs() < 1e-3 * weight, "{toml}: {total}");
                assert!(
                    (total.y - weight * a.sin()).abs() < 1e-3 * weight,
                    "{toml}: {total}"
                );
                for c in &scene.contacts {
                    let tangential = c.force.xy().norm();
                    assert!(tangential <= 0.5 * c.force.z * (1.0 + 1e-9) + 1e-12);
                    slipping = slipping.max(tangential);
                    // On the ground: no deeper than the steps' deepest contact (and a
                    // little, the sample being at a step's end, not its midpoint).
                    let deepest = 1.2 * stats.max_depth;
                    assert!(c.point.z <= 1e-12 && -c.point.z < deepest, "{}", c.point.z);
                }
            }
            assert!(slipping > 1e-3, "no friction at all: {slipping} N");
        }
    }

    #[test]
    fn with_the_body_at_rest_the_contact_law_carries_the_weight() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let ground = TerrainSpec::default().build().unwrap();
        let mut body = ShapeBody::new(&f, &ground, &ShapeConfig::default());
        let s = body.initial_stance(&g).unwrap();
        let rot = orientation(0.0, s.roll, s.pitch);
        let mut scene = Scene::default();
        let rest = (Vector3::zeros(), Vector3::zeros());
        body.scene_with(
            &g,
            (Pose2::default(), rot, s.z),
            Some(rest),
            0.0,
            &mut scene,
        );
        let weight = f.mass() * wormesh_core::GRAVITY;
        let total = sums(&scene);
        // The shape moves at t = 0 (its rates damp and rub the contacts a little).
        assert!(
            (total.z - weight).abs() < 0.05 * weight,
            "{total} against {weight} N"
        );
        assert!(!scene.contacts.is_empty() && scene.boxes.len() == 9 + 12);
    }
}
