//! Inertial mode: Newton-Euler of the composite body with its prescribed internal motion.
//!
//! State: centre of mass c, its velocity v, orientation R and angular velocity omega
//! (world). The shape gives the contact points p_i(t), the composite inertia I(t) and the
//! internal angular momentum h(t) in the body frame (origin at the centre of mass):
//!   m v' = sum F_i + m g,
//!   I_w omega' = sum (R p_i) x F_i - omega x (I_w omega + R h) - R I' R^T omega - R h',
//! with I_w = R I R^T. Contacts: the terrain's contact model (normal force from depth and
//! its rate, regularised friction). Step: linearly implicit Euler in the
//! velocity-dependent forces (friction and contact damping), explicit in the springs,
//! then positions from the new velocities.

use super::scene::Motion;
use super::{BodySample, Part, ShapeBody, ShapeConfig};
use crate::contact::stance::orientation;
use crate::contact::{ContactModel, Element};
use crate::engine::{Engine, RUNAWAY_SPEED, RUNAWAY_SPIN};
use crate::scene::Scene;
use crate::simulation::{ContactStats, Diagnostics, SimError, StepStats};
use crate::terrain::Terrain;
use nalgebra::{Matrix2, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector2, Vector3, Vector6};
use wormesh_core::kinematics::Pose2;
use wormesh_core::schedule::GaitSchedule;
use wormesh_core::Formation;

/// The shape engine's inertial mode.
pub struct Inertial<'a> {
    body: ShapeBody<'a>,
    c: Vector3<f64>,
    v: Vector3<f64>,
    q: UnitQuaternion<f64>,
    omega: Vector3<f64>,
}

fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// One contact point's force in the inertial mode: what the step sums and what its scene
/// shows (one computation, so the two cannot drift apart).
pub(super) struct PointForce<'t> {
    /// The point's law (the terrain's where the point is).
    pub law: &'t dyn ContactModel,
    /// Normal force, N (the contact damping included).
    pub normal: f64,
    /// The horizontal slip, m/s.
    pub slip: Vector2<f64>,
    /// The friction force, N, and its derivative in the slip, N s/m.
    pub friction: (Vector2<f64>, Matrix2<f64>),
    /// The whole force on the body, N: friction, normal and (off a plane) the push
    /// along the surface's normal.
    pub force: Vector3<f64>,
}

/// The force at a contact point of element `e` at `pos` m moving at `vel` m/s, `depth` m
/// below the ground (> 0), with the terrain's slip scale `eps` m/s; `plane`: the ground
/// is one plane (no sideways push).
pub(super) fn point_force<'t>(
    terrain: &'t Terrain,
    (e, depth, plane, eps): (Element, f64, bool, f64),
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
) -> PointForce<'t> {
    let law = terrain.contact_at(pos.x, pos.y);
    let normal = law.normal_force(e, depth, -vel.z);
    let mu = terrain.friction(pos.x, pos.y);
    let slip = Vector2::new(vel.x, vel.y);
    // The granular drag widens the slip scale with the point's vertical speed.
    let friction = law.tangential(e, mu * normal, slip, law.slip_scale(eps, vel.z));
    let mut force = Vector3::new(friction.0.x, friction.0.y, normal);
    if !plane {
        // Off a plane the contact pushes along the surface's normal.
        let [px, py] = terrain.normal_push(pos.x, pos.y, normal);
        force += Vector3::new(px, py, 0.0);
    }
    PointForce {
        law,
        normal,
        slip,
        friction,
        force,
    }
}

impl<'a> Inertial<'a> {
    /// The default time step, s (explicit contact springs: well below their period).
    pub const DEFAULT_DT: f64 = 5e-4;

    /// The engine for `formation` on `terrain`.
    pub fn new(formation: &'a Formation, terrain: &'a Terrain, config: &ShapeConfig) -> Self {
        Self {
            body: ShapeBody::new(formation, terrain, config),
            c: Vector3::zeros(),
            v: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
        }
    }

    /// Planar pose (X, Y, heading of the body frame) and the body's full orientation.
    fn pose(&self) -> (Pose2, Rotation3<f64>) {
        let r = self.q.to_rotation_matrix();
        let (_, _, yaw) = r.euler_angles();
        (
            Pose2 {
                x: self.c.x,
                y: self.c.y,
                theta: yaw,
            },
            r,
        )
    }
}

impl Engine for Inertial<'_> {
    fn name(&self) -> String {
        "shape engine, inertial".into()
    }

    fn default_dt(&self, _period: f64) -> f64 {
        Self::DEFAULT_DT
    }

    fn start(&mut self, schedule: &dyn GaitSchedule, _dt: f64) -> Result<(), SimError> {
        let s = self.body.initial_stance(schedule)?;
        self.c = Vector3::new(0.0, 0.0, s.z);
        self.q = UnitQuaternion::from_rotation_matrix(&orientation(0.0, s.roll, s.pitch));
        Ok(())
    }

    fn sample(&mut self, schedule: &dyn GaitSchedule, t: f64, points: &mut Vec<[f64; 2]>) -> f64 {
        let pose = self.pose();
        self.body.place_cms(schedule, pose, t, points)
    }

    fn scene(&mut self, schedule: &dyn GaitSchedule, t: f64, scene: &mut Scene) -> bool {
        let (pose, rot) = self.pose();
        let motion: Motion = (self.v, self.omega);
        self.body
            .scene_with(schedule, (pose, rot, self.c.z), Some(motion), t, scene);
        true
    }

    fn diagnostics(&self) -> Diagnostics {
        self.body.diagnostics()
    }

    fn step(
        &mut self,
        schedule: &dyn GaitSchedule,
        t: f64,
        dt: f64,
        stats: &mut ContactStats,
    ) -> Result<(), SimError> {
        let ShapeBody {
            models,
            terrain,
            sample,
            ..
        } = &mut self.body;
        let terrain: &Terrain = terrain;
        models.eval(schedule, t, Part::Dynamics, sample);
        let sample: &BodySample = sample;
        let m = models.mass();
        let eps = terrain.slip_scale();
        let r = self.q.to_rotation_matrix().into_inner();
        let inertia = r * sample.inertia * r.transpose();
        let h = r * sample.internal_momentum;
        // Generalised force Q and its derivative in (v, omega).
        let mut force = terrain.gravity() * m;
        let mut torque = -self.omega.cross(&(inertia * self.omega + h))
            - r * sample.inertia_rate * r.transpose() * self.omega
            - r * sample.internal_momentum_rate;
        let mut dq = Matrix6::zeros();
        let mut normals = Vec::with_capacity(sample.points.len());
        let mut slips = Vec::with_capacity(sample.points.len());
        let mut depth_max: f64 = 0.0;
        let mut depths = Vec::with_capacity(sample.points.len());
        let mut power = 0.0;
        let elements = &models.layout.elements;
        let plane = terrain.ground().plane_height().is_some();
        for ((p, pr), &e) in sample.points.iter().zip(&sample.point_rates).zip(elements) {
            let o = r * p;
            let pos = self.c + o;
            let vel = self.v + self.omega.cross(&o) + r * pr;
            let depth = terrain.height(pos.x, pos.y) - pos.z;
            depths.push(depth);
            if depth <= 0.0 {
                normals.push(0.0);
                slips.push(0.0);
                continue;
            }
            depth_max = depth_max.max(depth);
            let PointForce {
                law,
                normal: n,
                slip: u,
                friction: (ft, dfu),
                force: f,
            } = point_force(terrain, (e, depth, plane, eps), &pos, &vel);
            force += f;
            torque += o.cross(&f);
            normals.push(n);
            slips.push(u.norm());
            power += ft.norm() * u.norm();
            // With the contact damping (vertical).
            let mut df = Matrix3::zeros();
            df.fixed_view_mut::<2, 2>(0, 0).copy_from(&dfu);
            if n > 0.0 {
                df[(2, 2)] = -law.normal_damping(e, depth);
            }
            // dV/d(v, omega) = [I, -[o]x].
            let jv = Matrix3::identity();
            let jw = -skew(&o);
            let so = skew(&o);
            let mut add = |row: usize, col: usize, m: Matrix3<f64>| {
                let mut view = dq.fixed_view_mut::<3, 3>(row, col);
                view += m;
            };
            add(0, 0, df * jv);
            add(0, 3, df * jw);
            add(3, 0, so * df * jv);
            add(3, 3, so * df * jw);
        }
        let mut mass = Matrix6::zeros();
        mass.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * m));
        mass.fixed_view_mut::<3, 3>(3, 3).copy_from(&inertia);
        let rhs = Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z) * dt;
        let delta = (mass - dq * dt)
            .lu()
            .solve(&rhs)
            .ok_or_else(|| SimError::Unstable {
                t,
                reason: "singular dynamics (no inertia)".into(),
            })?;
        self.v += delta.fixed_rows::<3>(0);
        self.omega += delta.fixed_rows::<3>(3);
        self.c += self.v * dt;
        self.q = UnitQuaternion::from_scaled_axis(self.omega * dt) * self.q;
        let speed = self.v.xy().norm();
        stats.record_step(
            &StepStats::of(&normals, &slips, speed, depth_max)
                .with_power(power)
                .with_cm_depths(models.layout.cm_depths(&depths)),
        );
        let runaway = self.v.norm() > RUNAWAY_SPEED
            || self.omega.norm() > RUNAWAY_SPIN
            || depth_max > 0.5 * models.cm_size();
        if !self
            .c
            .iter()
            .chain(self.v.iter())
            .chain(self.omega.iter())
            .all(|x| x.is_finite())
            || runaway
        {
            return Err(SimError::Unstable {
                t: t + dt,
                reason: format!(
                    "runaway state (speed {:.3} m/s, spin {:.3} rad/s, sinkage {:.1} mm): try a smaller --dt",
                    self.v.norm(),
                    self.omega.norm(),
                    depth_max * 1e3
                ),
            });
        }
        Ok(())
    }
}
