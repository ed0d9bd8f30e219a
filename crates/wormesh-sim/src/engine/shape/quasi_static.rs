//! Quasi-static mode: at every step the body stands in vertical balance on its compliant
//! contacts (height, roll, pitch), and its planar twist minimises the Coulomb dissipation
//! (the horizontal force and moment balance). Midpoint rule in time, exact SE(2) steps.

use super::{ContactStats, Engine, SimError};
use crate::body_model::{BodyModel, Frame};
use crate::support::{drift_velocities, min_dissipation, orientation, stand_with_rates};
use crate::terrain::Terrain;
use nalgebra::{Rotation3, Vector2, Vector3};
use wormesh_core::kinematics::{Pose2, Twist};

pub(super) struct QuasiStatic<'a> {
    model: &'a BodyModel,
    terrain: &'a dyn Terrain,
    eps_min: f64,
    frame: Frame,
    cm_frame: Frame,
    pose: Pose2,
    stance: (f64, f64, f64),
    mid_stance: Option<(f64, f64, f64)>,
    /// World twist of the last step (V_X, V_Y, omega).
    twist: Vector3<f64>,
}

impl<'a> QuasiStatic<'a> {
    pub(super) fn new(model: &'a BodyModel, terrain: &'a dyn Terrain, eps_min: f64) -> Self {
        Self {
            model,
            terrain,
            eps_min,
            frame: Frame::default(),
            cm_frame: Frame::default(),
            pose: Pose2::default(),
            stance: (0.0, 0.0, 0.0),
            mid_stance: None,
            twist: Vector3::zeros(),
        }
    }

    fn unstable(t: f64, reason: &str) -> SimError {
        SimError::Unstable {
            t,
            reason: reason.into(),
        }
    }

    /// Planar pose (X, Y, heading of the body frame) and the body's full orientation.
    fn pose(&self) -> (Pose2, Rotation3<f64>) {
        (
            self.pose,
            orientation(self.pose.theta, self.stance.1, self.stance.2),
        )
    }
}

impl Engine for QuasiStatic<'_> {
    fn start(&mut self) -> Result<(), SimError> {
        let s = super::initial_stance(self.model, self.terrain)?;
        self.stance = (s.z, s.roll, s.pitch);
        Ok(())
    }

    fn sample(&mut self, t: f64, points: &mut Vec<[f64; 2]>) -> f64 {
        let pose = self.pose();
        super::shape_sample(self.model, &mut self.cm_frame, pose, t, points)
    }

    fn step(&mut self, t: f64, dt: f64, stats: &mut ContactStats) -> Result<(), SimError> {
        let t_mid = t + 0.5 * dt;
        let theta_mid = self.pose.theta + 0.5 * dt * self.twist[2];
        let x_mid = self.pose.x + 0.5 * dt * self.twist[0];
        let y_mid = self.pose.y + 0.5 * dt * self.twist[1];
        self.model.eval_points(t_mid, &mut self.frame);
        let guess = self.mid_stance.unwrap_or(self.stance);
        let solve = |guess| {
            stand_with_rates(
                self.terrain,
                self.model.mass,
                &self.frame.points,
                Some(&self.frame.point_rates),
                x_mid,
                y_mid,
                theta_mid,
                guess,
            )
        };
        // From the last stance; failing that, from level ground.
        let (s, u_dot) = solve(Some(guess))
            .or_else(|| solve(None))
            .ok_or_else(|| Self::unstable(t_mid, "no vertical balance (the mesh cannot stand)"))?;
        self.mid_stance = Some((s.z, s.roll, s.pitch));
        let drifts = drift_velocities(
            &self.frame.points,
            &self.frame.point_rates,
            theta_mid,
            &s,
            &u_dot,
        );
        let mut weights = Vec::with_capacity(s.normals.len());
        let mut levers = Vec::with_capacity(s.normals.len());
        let mut drift2 = Vec::with_capacity(s.normals.len());
        for (i, &n) in s.normals.iter().enumerate() {
            let o = s.offsets[i];
            weights.push(n * self.terrain.friction(x_mid + o.x, y_mid + o.y));
            levers.push(Vector2::new(o.x, o.y));
            drift2.push(Vector2::new(drifts[i].x, drifts[i].y));
        }
        let (nu, _) = min_dissipation(&weights, &levers, &drift2, self.twist, self.eps_min)
            .ok_or_else(|| Self::unstable(t_mid, "no friction balance (no loaded contact)"))?;
        let slips: Vec<f64> = (0..weights.len())
            .map(|i| {
                let r = levers[i];
                (Vector2::new(nu[0] - nu[2] * r.y, nu[1] + nu[2] * r.x) + drift2[i]).norm()
            })
            .collect();
        stats.record(&s.normals, &slips, nu[0].hypot(nu[1]), s.max_depth);
        // The twist in the body's heading frame at the midpoint, applied from the start pose.
        let (sn, cs) = theta_mid.sin_cos();
        let body = Twist {
            v_x: cs * nu[0] + sn * nu[1],
            v_y: -sn * nu[0] + cs * nu[1],
            omega: nu[2],
        };
        let rel = theta_mid - self.pose.theta;
        let (sr, cr) = rel.sin_cos();
        // Express the midpoint-frame twist in the start frame for Pose2::advanced.
        let start_twist = Twist {
            v_x: cr * body.v_x - sr * body.v_y,
            v_y: sr * body.v_x + cr * body.v_y,
            omega: body.omega,
        };
        self.pose = self.pose.advanced(&start_twist, dt);
        self.twist = nu;
        if s.max_depth > 0.5 * self.model.cm_size {
            return Err(Self::unstable(
                t_mid,
                "contacts sink deeper than half a CM: the ground is too soft",
            ));
        }
        // The stance at the end of the step, for the recorded orientation: the midpoint's
        // carried on by its rate (the next step solves its own midpoint).
        let half = 0.5 * dt;
        self.stance = (
            s.z + half * u_dot[0],
            s.roll + half * u_dot[1],
            s.pitch + half * u_dot[2],
        );
        if !self.pose.x.is_finite() || !self.pose.theta.is_finite() {
            return Err(Self::unstable(t + dt, "non-finite pose"));
        }
        Ok(())
    }
}
