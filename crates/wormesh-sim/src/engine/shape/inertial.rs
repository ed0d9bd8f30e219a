//! Inertial mode: Newton-Euler of the composite body with its prescribed internal motion.
//!
//! State: centre of mass c, its velocity v, orientation R and angular velocity omega
//! (world). The shape gives the contact points p_i(t), the composite inertia I(t) and the
//! internal angular momentum h(t) in the body frame (origin at the centre of mass):
//!   m v' = sum F_i + m g,
//!   I_w omega' = sum (R p_i) x F_i - omega x (I_w omega + R h) - R I' R^T omega - R h',
//! with I_w = R I R^T. Contacts: spring-damper normal force, regularised Coulomb
//! friction. Step: linearly implicit Euler in the velocity-dependent forces (friction and
//! contact damping), explicit in the springs, then positions from the new velocities.

use super::{ContactStats, Engine, SimError};
use crate::body_model::{BodyModel, Frame};
use crate::support::orientation;
use crate::terrain::Terrain;
use nalgebra::{Matrix2, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use wormesh_core::kinematics::Pose2;

pub(super) struct Inertial<'a> {
    model: &'a BodyModel,
    terrain: &'a dyn Terrain,
    frame: Frame,
    cm_frame: Frame,
    c: Vector3<f64>,
    v: Vector3<f64>,
    q: UnitQuaternion<f64>,
    omega: Vector3<f64>,
}

fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

impl<'a> Inertial<'a> {
    pub(super) fn new(model: &'a BodyModel, terrain: &'a dyn Terrain) -> Self {
        Self {
            model,
            terrain,
            frame: Frame::default(),
            cm_frame: Frame::default(),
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
    fn start(&mut self) -> Result<(), SimError> {
        let s = super::initial_stance(self.model, self.terrain)?;
        self.c = Vector3::new(0.0, 0.0, s.z);
        self.q = UnitQuaternion::from_rotation_matrix(&orientation(0.0, s.roll, s.pitch));
        Ok(())
    }

    fn sample(&mut self, t: f64, points: &mut Vec<[f64; 2]>) -> f64 {
        let pose = self.pose();
        super::shape_sample(self.model, &mut self.cm_frame, pose, t, points)
    }

    fn step(&mut self, t: f64, dt: f64, stats: &mut ContactStats) -> Result<(), SimError> {
        self.model.eval_points(t, &mut self.frame);
        self.model.eval_inertia(t, &mut self.frame);
        let m = self.model.mass;
        let law = self.terrain.contact();
        let eps = self.terrain.slip_scale();
        let r = self.q.to_rotation_matrix().into_inner();
        let inertia = r * self.frame.inertia * r.transpose();
        let h = r * self.frame.internal_momentum;
        // Generalised force Q and its derivative in (v, omega).
        let mut force = Vector3::new(0.0, 0.0, -9.81 * m);
        let mut torque = -self.omega.cross(&(inertia * self.omega + h))
            - r * self.frame.inertia_rate * r.transpose() * self.omega
            - r * self.frame.internal_momentum_rate;
        let mut dq = Matrix6::zeros();
        let mut normals = Vec::with_capacity(self.frame.points.len());
        let mut slips = Vec::with_capacity(self.frame.points.len());
        let mut depth_max: f64 = 0.0;
        for (p, pr) in self.frame.points.iter().zip(&self.frame.point_rates) {
            let o = r * p;
            let pos = self.c + o;
            let vel = self.v + self.omega.cross(&o) + r * pr;
            let depth = self.terrain.height(pos.x, pos.y) - pos.z;
            if depth <= 0.0 {
                normals.push(0.0);
                slips.push(0.0);
                continue;
            }
            depth_max = depth_max.max(depth);
            let n = law.normal_force(depth, -vel.z);
            let mu = self.terrain.friction(pos.x, pos.y);
            let u = nalgebra::Vector2::new(vel.x, vel.y);
            let rho = (u.norm_squared() + eps * eps).sqrt();
            let ft = -u * (mu * n / rho);
            let f = Vector3::new(ft.x, ft.y, n);
            force += f;
            torque += o.cross(&f);
            normals.push(n);
            slips.push(u.norm());
            // dF/dV at the contact: friction (horizontal) and damping (vertical).
            let dfu = -(Matrix2::identity() - u * u.transpose() / (rho * rho)) * (mu * n / rho);
            let mut df = Matrix3::zeros();
            df.fixed_view_mut::<2, 2>(0, 0).copy_from(&dfu);
            if n > 0.0 {
                df[(2, 2)] = -law.damping;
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
        stats.record(&normals, &slips, speed, depth_max);
        let runaway = self.v.norm() > 10.0
            || self.omega.norm() > 100.0
            || depth_max > 0.5 * self.model.cm_size;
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
