//! The shape-driven engine: the body's shape is prescribed by the gait (the core's closed
//! mesh shape, [`body_model`]), and its motion over the ground follows from the contact
//! forces alone: quasi-static ([`QuasiStatic`]: force and moment balance at every step)
//! or inertial ([`Inertial`]: Newton-Euler of the composite body).

pub mod body_model;
pub mod cycle_reuse;
mod inertial;
mod quasi_static;
mod scene;

pub use body_model::{BodyModel, BodyModels, BodySample, Part};
pub use inertial::Inertial;
pub use quasi_static::QuasiStatic;

use crate::contact::dissipation::FrictionContact;
use crate::contact::stance::{stand, ContactBody, Stance};
use crate::simulation::{Diagnostics, SimError};
use crate::terrain::Terrain;
use nalgebra::{Rotation3, Vector2, Vector3};
use wormesh_core::kinematics::Pose2;
use wormesh_core::schedule::GaitSchedule;
use wormesh_core::Formation;

/// Settings of the shape engine's body models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeConfig {
    /// Shape instants solved per cycle of a gait.
    pub shape_samples: usize,
    /// Fourier harmonics of a gait's body model.
    pub harmonics: usize,
}

impl Default for ShapeConfig {
    fn default() -> Self {
        Self {
            shape_samples: 64,
            harmonics: 20,
        }
    }
}

/// Settings of the quasi-static mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuasiStaticConfig {
    /// The body models.
    pub shape: ShapeConfig,
    /// Smallest friction regularisation of the friction balance, m/s.
    pub eps_min: f64,
    /// Reuse a steady gait's steps from the cycle before once a whole cycle has repeated
    /// (level ground of uniform friction only; [`cycle_reuse`]).
    pub reuse_cycles: bool,
    /// Carry the body's planar momentum from step to step: the friction balance becomes
    /// the backward Euler step of the planar motion
    /// ([`crate::contact::dissipation::Momentum`]). Off, the mode is the slow limit of
    /// the gait (rate-independent: any w gives the same path per cycle).
    pub momentum: bool,
}

impl Default for QuasiStaticConfig {
    fn default() -> Self {
        Self {
            shape: ShapeConfig::default(),
            eps_min: 1e-9,
            reuse_cycles: true,
            momentum: true,
        }
    }
}

/// What both modes hold: the body models of the run, the ground, and the samples the
/// models are evaluated into.
struct ShapeBody<'a> {
    models: BodyModels<'a>,
    terrain: &'a Terrain,
    /// The contact points (and inertia) of the current step.
    sample: BodySample,
    /// The CM centres of the trajectory sample.
    cm_sample: BodySample,
}

impl<'a> ShapeBody<'a> {
    fn new(formation: &'a Formation, terrain: &'a Terrain, config: &ShapeConfig) -> Self {
        Self {
            models: BodyModels::new(formation, config.shape_samples, config.harmonics),
            terrain,
            sample: BodySample::default(),
            cm_sample: BodySample::default(),
        }
    }

    /// The stable stance of the body at t = 0 on the ground at the origin, heading 0.
    fn initial_stance(&mut self, schedule: &dyn GaitSchedule) -> Result<Stance, SimError> {
        self.models
            .eval(schedule, 0.0, Part::Points, &mut self.sample);
        let body = ContactBody {
            mass: self.models.mass(),
            points: &self.sample.points,
            elements: &self.models.layout.elements,
        };
        stand(self.terrain, &body, (0.0, 0.0, 0.0), None).ok_or_else(|| {
            SimError::unstable(
                0.0,
                "no vertical balance at the start: no height, roll and pitch of the \
                     mesh's first shape on the ground at the origin carries its weight with \
                     no moment",
            )
        })
    }

    /// The trajectory sample: the CMs of the shape at `t` placed by the body pose (planar
    /// pose and full orientation); returns the body heading.
    fn place_cms(
        &mut self,
        schedule: &dyn GaitSchedule,
        (pose, rot): (Pose2, Rotation3<f64>),
        t: f64,
        points: &mut Vec<[f64; 2]>,
    ) -> f64 {
        self.models
            .eval(schedule, t, Part::Cms, &mut self.cm_sample);
        points.clear();
        points.push([pose.x, pose.y]);
        for c in &self.cm_sample.cms {
            let o = rot * c;
            points.push([pose.x + o.x, pose.y + o.y]);
        }
        pose.theta
    }

    fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            closure_residual: Some(self.models.closure_residual()),
            ..Diagnostics::default()
        }
    }
}

/// The contacts of the quasi-static friction balance of stance `s`, with the points'
/// drifts `drifts` (m/s) and the centre of mass at (x, y) m: their friction loads mu N,
/// levers and drifts.
fn friction_contacts<'a>(
    terrain: &'a Terrain,
    body: &ContactBody,
    s: &Stance,
    drifts: &[Vector3<f64>],
    (x, y): (f64, f64),
) -> Vec<FrictionContact<'a>> {
    s.normals
        .iter()
        .zip(&s.offsets)
        .zip(drifts)
        .zip(body.elements)
        .map(|(((&n, o), d), &element)| FrictionContact {
            load: n * terrain.friction(x + o.x, y + o.y),
            lever: Vector2::new(o.x, o.y),
            drift: Vector2::new(d.x, d.y),
            element,
            vertical: d.z,
            law: terrain.contact_at(x + o.x, y + o.y),
        })
        .collect()
}

/// The planar load (F_X, F_Y N, M_z N m) the friction of stance `s` carries, the centre
/// of mass at (x, y) m: gravity's pull along a slope, at the centre of mass; on a height
/// field the normal forces' horizontal parts, at their contacts.
fn planar_pull(terrain: &Terrain, mass: f64, s: &Stance, (x, y): (f64, f64)) -> Vector3<f64> {
    let g = terrain.gravity();
    let mut pull = Vector3::new(g.x, g.y, 0.0) * mass;
    if terrain.ground().plane_height().is_none() {
        for (&n, o) in s.normals.iter().zip(&s.offsets) {
            let [fx, fy] = terrain.normal_push(x + o.x, y + o.y, n);
            pull += Vector3::new(fx, fy, o.x * fy - o.y * fx);
        }
    }
    pull
}
