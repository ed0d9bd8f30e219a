//! The mesh in 3D at one instant: every module as a box, the JMs' hinges as axes, the
//! contacts and their forces, the motors (docs/replay.md). Engines fill it
//! ([`crate::Engine::scene`]); the replay's recording and animation read it.
//!
//! Frame: the terrain's (on a slope, the slope's plane is z = 0), SI.

use nalgebra::{Isometry3, Vector3};
use wormesh_core::formation::{Direction, HingeKind};
use wormesh_core::shape::{hinges, JmAngles};
use wormesh_core::Formation;

/// Which module a box is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Module {
    /// A CM (index into [`Formation::cells`]).
    Cm(usize),
    /// A JM's link (index into [`Formation::jms`]).
    Jm(usize),
    /// One half of a JM's link (the joint-level engine's bodies): JM index, end (0 at CM A).
    JmHalf(usize, usize),
}

/// A module's box.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneBox {
    /// The module.
    pub module: Module,
    /// Its centre and orientation.
    pub pose: Isometry3<f64>,
    /// Half its extents along its own axes, m.
    pub half: Vector3<f64>,
}

/// One hinge of a JM (docs/model.md, "1. The robot").
#[derive(Debug, Clone, PartialEq)]
pub struct SceneHinge {
    /// The JM.
    pub jm: usize,
    /// Roll, yaw or pitch.
    pub kind: HingeKind,
    /// 0 at CM A's end of the JM, 1 at CM B's.
    pub end: usize,
    /// A point on the axis, m.
    pub point: Vector3<f64>,
    /// The axis (unit).
    pub axis: Vector3<f64>,
    /// Its angle, rad.
    pub angle: f64,
}

/// A loaded contact with the ground.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneContact {
    /// Where, m.
    pub point: Vector3<f64>,
    /// The ground's force on the robot there, N.
    pub force: Vector3<f64>,
}

/// One DC motor of a JM (the firmware drive).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMotor {
    /// The JM.
    pub jm: usize,
    /// Motor 1 or 2 (0, 1).
    pub motor: usize,
    /// Shaft angle, rad.
    pub angle: f64,
    /// Winding current, A.
    pub current: f64,
}

/// The mesh at one instant (terrain frame, SI).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Time, s.
    pub t: f64,
    /// The centre of mass, m.
    pub com: Vector3<f64>,
    /// Every module's box.
    pub boxes: Vec<SceneBox>,
    /// The JMs' hinges.
    pub hinges: Vec<SceneHinge>,
    /// Loaded contacts (empty where the source gives none).
    pub contacts: Vec<SceneContact>,
    /// Motors (the firmware drive only).
    pub motors: Vec<SceneMotor>,
}

impl Scene {
    /// Empties it for time `t`.
    pub fn clear(&mut self, t: f64) {
        self.t = t;
        self.com = Vector3::zeros();
        self.boxes.clear();
        self.hinges.clear();
        self.contacts.clear();
        self.motors.clear();
    }

    /// Adds the mesh of a shape: CM poses `cms`, JM link poses `jms` and hinge angles
    /// `angles` in the body frame (as [`wormesh_core::shape::MeshShape`] holds them),
    /// placed by `placement` (body frame to terrain frame); sets the centre of mass to the
    /// body frame's origin.
    pub fn add_mesh(
        &mut self,
        formation: &Formation,
        (cms, jms, angles): (&[Isometry3<f64>], &[Isometry3<f64>], &[JmAngles]),
        placement: &Isometry3<f64>,
    ) {
        let m = &formation.morphology;
        let h = 0.5 * m.cm_size;
        self.com = placement.translation.vector;
        for (c, pose) in cms.iter().enumerate() {
            self.boxes.push(SceneBox {
                module: Module::Cm(c),
                pose: placement * pose,
                half: Vector3::new(h, h, h),
            });
        }
        let (l, w) = (0.5 * m.jm_length, 0.5 * m.jm_height);
        for (k, (jm, pose)) in formation.jms().iter().zip(jms).enumerate() {
            self.boxes.push(SceneBox {
                module: Module::Jm(k),
                pose: placement * pose,
                half: jm_half_extents(jm.direction, l, w),
            });
            let (Some(q), Some(from)) = (angles.get(k), cms.get(jm.from)) else {
                continue;
            };
            for (i, (kind, axis, point, angle)) in hinges(m, jm.direction, q, &(placement * from))
                .into_iter()
                .enumerate()
            {
                self.hinges.push(SceneHinge {
                    jm: k,
                    kind,
                    end: i / 3,
                    point,
                    axis,
                    angle,
                });
            }
        }
    }

    /// The lowest and highest corner of any box, m (zeros for an empty scene).
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for b in &self.boxes {
            for p in b.corners() {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
        if self.boxes.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        (lo, hi)
    }
}

impl SceneBox {
    /// Its eight corners, m: bit 0 of the index the sign along its x, bit 1 along y,
    /// bit 2 along z.
    pub fn corners(&self) -> [Vector3<f64>; 8] {
        std::array::from_fn(|i| {
            let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
            let local = Vector3::new(s(0) * self.half.x, s(1) * self.half.y, s(2) * self.half.z);
            self.pose * nalgebra::Point3::from(local)
        })
        .map(|p| p.coords)
    }
}

/// Half extents of a JM's link box in its pose's axes: `l` along the JM, `w` across.
pub fn jm_half_extents(direction: Direction, l: f64, w: f64) -> Vector3<f64> {
    match direction {
        Direction::X => Vector3::new(l, w, w),
        Direction::Y => Vector3::new(w, l, w),
    }
}

/// A module's name: the formation's CM name (`M11`), JM name (`Mjy1`), or a JM half's
/// (`Mjy1/a`, `Mjy1/b`).
pub fn module_name(formation: &Formation, module: Module) -> String {
    let jm_name = |k: usize| {
        formation
            .jms()
            .get(k)
            .map_or_else(|| format!("jm{k}"), |j| j.name.clone())
    };
    match module {
        Module::Cm(c) => formation
            .cells()
            .get(c)
            .map_or_else(|| format!("cm{c}"), |c| c.name()),
        Module::Jm(k) => jm_name(k),
        Module::JmHalf(k, end) => format!("{}/{}", jm_name(k), if end == 0 { 'a' } else { 'b' }),
    }
}

/// The hinge's name within its JM: `roll_1`, `yaw_1`, `pitch_1`, `pitch_2`, `yaw_2`,
/// `roll_2` (1 at CM A's end).
pub fn hinge_name(kind: HingeKind, end: usize) -> String {
    let k = match kind {
        HingeKind::Roll => "roll",
        HingeKind::Yaw => "yaw",
        HingeKind::Pitch => "pitch",
    };
    format!("{k}_{}", end + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wormesh_core::shape::ShapeSolver;
    use wormesh_core::Gait;

    #[test]
    fn a_flat_mesh_is_one_box_per_module_with_six_hinges_per_jm() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let shape = ShapeSolver::new(&f, &g).solve(0.0);
        let mut scene = Scene::default();
        let lift = Isometry3::translation(0.0, 0.0, 0.05);
        scene.add_mesh(&f, (&shape.cms, &shape.jms, &shape.angles), &lift);
        assert_eq!(scene.boxes.len(), 9 + 12);
        assert_eq!(scene.hinges.len(), 6 * 12);
        assert_eq!(scene.com, Vector3::new(0.0, 0.0, 0.05));
        // Each JM's link box ends where its CMs' faces are (flat at t = 0 within the
        // gait's initial angles): box centre between the CMs.
        for (k, jm) in f.jms().iter().enumerate() {
            let centre = scene.boxes[9 + k].pose.translation.vector;
            let a = scene.boxes[jm.from].pose.translation.vector;
            let b = scene.boxes[jm.to].pose.translation.vector;
            let gap = (a + b) * 0.5 - centre;
            assert!(gap.norm() < 0.2 * f.morphology.spacing(), "{k}: {gap}");
        }
        let (lo, hi) = scene.bounds();
        assert!(hi[0] - lo[0] > 2.0 * f.morphology.spacing());
        assert_eq!(
            module_name(&f, Module::JmHalf(0, 1)),
            format!("{}/b", f.jms()[0].name)
        );
        assert_eq!(hinge_name(HingeKind::Pitch, 1), "pitch_2");
    }
}
