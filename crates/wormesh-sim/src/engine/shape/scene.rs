//! The shape engine's [`Scene`]: the body model's modules placed by the body pose, and
//! the contacts of the vertical balance at that pose (normal forces only: the friction
//! balance is not kept between steps).

use super::{Part, ShapeBody};
use crate::contact::stance::{stand, ContactBody};
use crate::scene::{Scene, SceneContact};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use wormesh_core::kinematics::Pose2;
use wormesh_core::schedule::GaitSchedule;

impl ShapeBody<'_> {
    /// Fills `out` with the body at `t` whose centre of mass is at (pose.x, pose.y, `z`)
    /// with orientation `rot`.
    pub(super) fn scene(
        &mut self,
        schedule: &dyn GaitSchedule,
        (pose, rot, z): (Pose2, Rotation3<f64>, f64),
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
        let (roll, pitch, _) = rot.euler_angles();
        let body = ContactBody {
            mass: self.models.mass(),
            points: &sample.points,
            elements: &self.models.layout.elements,
        };
        let terrain = self.terrain;
        if let Some(s) = stand(
            terrain,
            &body,
            (pose.x, pose.y, pose.theta),
            Some((z, roll, pitch)),
        ) {
            for (n, o) in s.normals.iter().zip(&s.offsets) {
                if *n <= 0.0 {
                    continue;
                }
                let point = Vector3::new(pose.x + o.x, pose.y + o.y, s.z + o.z);
                let [gx, gy] = terrain.gradient(point.x, point.y);
                let normal = Vector3::new(-gx, -gy, 1.0).normalize();
                out.contacts.push(SceneContact {
                    point,
                    force: normal * *n,
                });
            }
        }
        self.cm_sample = sample;
    }
}
