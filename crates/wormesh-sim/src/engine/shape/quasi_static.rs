//! Quasi-static mode: at every step the body stands in vertical balance on its compliant
//! contacts (height, roll, pitch), and its planar twist minimises the friction's
//! dissipation (the horizontal force and moment balance). Midpoint rule in time, exact
//! SE(2) steps. On level ground of uniform friction a steady gait's steps repeat from
//! cycle to cycle once the motion is on its limit cycle, and are then reused
//! ([`super::cycle_reuse`]).

use super::body_model::Owner;
use super::cycle_reuse::{invariant_ground, CycleCache, StepSolution};
use super::{friction_contacts, planar_pull, BodyModels, Part, QuasiStaticConfig, ShapeBody};
use crate::contact::dissipation::{drift_velocities, holding_margin, min_dissipation, Momentum};
use crate::contact::stance::{orientation, stand_with_rates, ContactBody};
use crate::engine::Engine;
use crate::scene::Scene;
use crate::simulation::{ContactStats, Diagnostics, SimError, StepStats};
use crate::terrain::Terrain;
use nalgebra::{Rotation3, Vector3};
use wormesh_core::kinematics::{Pose2, Twist};
use wormesh_core::schedule::GaitSchedule;
use wormesh_core::Formation;

/// The shape engine's quasi-static mode.
pub struct QuasiStatic<'a> {
    body: ShapeBody<'a>,
    eps_min: f64,
    pose: Pose2,
    stance: (f64, f64, f64),
    /// The last step's midpoint stance and its rate, the next step's starting guess.
    mid_stance: Option<((f64, f64, f64), Vector3<f64>)>,
    /// World twist of the last step (V_X, V_Y, omega).
    twist: Vector3<f64>,
    /// Whether steps may be reused from the cycle before: the settings allow it and the
    /// ground is invariant under planar rigid motions (level, uniform friction).
    reuse: bool,
    /// The last cycle of steps of the steady gait in effect.
    cycles: CycleCache,
    /// Whether the steps carry the body's planar momentum.
    momentum: bool,
    /// The body's angular momentum about the vertical through its centre of mass at the
    /// last step's midpoint, kg m^2/s.
    spin: f64,
}

impl<'a> QuasiStatic<'a> {
    /// Steps per cycle by default (period / 200).
    pub const DEFAULT_STEPS_PER_CYCLE: f64 = 200.0;

    /// The engine for `formation` on `terrain`.
    pub fn new(formation: &'a Formation, terrain: &'a Terrain, config: &QuasiStaticConfig) -> Self {
        Self {
            body: ShapeBody::new(formation, terrain, &config.shape),
            eps_min: config.eps_min,
            pose: Pose2::default(),
            stance: (0.0, 0.0, 0.0),
            mid_stance: None,
            twist: Vector3::zeros(),
            reuse: config.reuse_cycles && invariant_ground(terrain),
            cycles: CycleCache::default(),
            momentum: config.momentum,
            spin: 0.0,
        }
    }

    /// The mode's name in reports, with the body's momentum or without (the slow limit).
    pub fn label(momentum: bool) -> &'static str {
        if momentum {
            "shape engine, quasi-static with momentum"
        } else {
            "shape engine, quasi-static slow limit"
        }
    }

    /// Steps taken from the cycle before so far.
    pub fn reused_steps(&self) -> usize {
        self.cycles.reused
    }

    /// Takes the step: the midpoint's twist `body` in the body's heading frame (and
    /// `world` in the ground's) from the start pose; the midpoint's stance and its rate.
    fn advance(
        &mut self,
        body: Twist,
        world: Vector3<f64>,
        theta_mid: f64,
        (mid, rate): ((f64, f64, f64), Vector3<f64>),
        dt: f64,
    ) {
        let rel = theta_mid - self.pose.theta;
        let (sr, cr) = rel.sin_cos();
        // Express the midpoint-frame twist in the start frame for Pose2::advanced.
        let start_twist = Twist {
            v_x: cr * body.v_x - sr * body.v_y,
            v_y: sr * body.v_x + cr * body.v_y,
            omega: body.omega,
        };
        self.pose = self.pose.advanced(&start_twist, dt);
        self.twist = world;
        self.mid_stance = Some((mid, rate));
        // The stance at the end of the step, for the recorded orientation: the midpoint's
        // carried on by its rate (the next step solves its own midpoint).
        let half = 0.5 * dt;
        self.stance = (
            mid.0 + half * rate[0],
            mid.1 + half * rate[1],
            mid.2 + half * rate[2],
        );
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
    fn name(&self) -> String {
        Self::label(self.momentum).into()
    }

    fn default_dt(&self, period: f64) -> f64 {
        period / Self::DEFAULT_STEPS_PER_CYCLE
    }

    fn start(&mut self, schedule: &dyn GaitSchedule, _dt: f64) -> Result<(), SimError> {
        // Friction holds the whole mesh against at most mu m g cos a: a steeper slope
        // slides it away, which no quasi-static step can follow.
        let terrain = self.body.terrain;
        if let Some(slope) = terrain.slope() {
            let mu = terrain.max_friction();
            if slope.angle.tan() >= mu {
                return Err(SimError::Config {
                    field: "terrain".into(),
                    value: terrain.name(),
                    allowed: format!(
                        "a slope that friction holds: tan(angle) < mu = {mu} (angle < {:.2} \
                         deg) for the quasi-static mode; on a steeper one the mesh slides \
                         (--engine shape-inertial or rapier follow it)",
                        mu.atan().to_degrees()
                    ),
                });
            }
        }
        let s = self.body.initial_stance(schedule)?;
        self.stance = (s.z, s.roll, s.pitch);
        Ok(())
    }

    fn sample(&mut self, schedule: &dyn GaitSchedule, t: f64, points: &mut Vec<[f64; 2]>) -> f64 {
        let pose = self.pose();
        self.body.place_cms(schedule, pose, t, points)
    }

    fn scene(&mut self, schedule: &dyn GaitSchedule, t: f64, scene: &mut Scene) -> bool {
        let (pose, rot) = self.pose();
        self.body
            .scene_with(schedule, (pose, rot, self.stance.0), None, t, scene);
        true
    }

    fn diagnostics(&self) -> Diagnostics {
        Diagnostics {
            reused_steps: Some(self.cycles.reused),
            ..self.body.diagnostics()
        }
    }

    fn step(
        &mut self,
        schedule: &dyn GaitSchedule,
        t: f64,
        dt: f64,
        stats: &mut ContactStats,
    ) -> Result<(), SimError> {
        let t_mid = t + 0.5 * dt;
        let theta_mid = self.pose.theta + 0.5 * dt * self.twist[2];
        let x_mid = self.pose.x + 0.5 * dt * self.twist[0];
        let y_mid = self.pose.y + 0.5 * dt * self.twist[1];
        let slot = self
            .reuse
            .then(|| self.cycles.slot_at(schedule, t_mid, dt))
            .flatten();
        if let Some(done) = slot.and_then(|(k, phase)| self.cycles.reusable(k, phase)) {
            stats.record_step(&done.stats);
            let [v_x, v_y, omega] = done.body;
            let (stance, rate, spin) = (done.stance, done.stance_rate, done.spin);
            let (sn, cs) = theta_mid.sin_cos();
            let world = Vector3::new(cs * v_x - sn * v_y, sn * v_x + cs * v_y, omega);
            let body = Twist { v_x, v_y, omega };
            self.advance(body, world, theta_mid, (stance, rate), dt);
            self.spin = spin;
            self.cycles.reused += 1;
            return Ok(());
        }
        let ShapeBody {
            models,
            terrain,
            sample,
            ..
        } = &mut self.body;
        let terrain: &Terrain = terrain;
        let part = if self.momentum {
            Part::Dynamics
        } else {
            Part::Points
        };
        models.eval(schedule, t_mid, part, sample);
        // The last midpoint's stance carried on by its rate over the step between them.
        let guess = match self.mid_stance {
            Some((m, rate)) => (m.0 + dt * rate[0], m.1 + dt * rate[1], m.2 + dt * rate[2]),
            None => self.stance,
        };
        let body = ContactBody {
            mass: models.mass(),
            points: &sample.points,
            elements: &models.layout.elements,
        };
        let rates = Some(sample.point_rates.as_slice());
        let at = (x_mid, y_mid, theta_mid);
        // From the last stance; failing that, from level ground.
        let (s, u_dot) = stand_with_rates(terrain, &body, rates, at, Some(guess))
            .or_else(|| stand_with_rates(terrain, &body, rates, at, None))
            .ok_or_else(|| {
                SimError::unstable(
                    t_mid,
                    "no vertical balance (the mesh cannot stand): no height, roll and pitch \
                     of the mesh on the ground here carries its weight with no moment, \
                     from the last stance or from level; it tips over or drops, which the \
                     quasi-static mode cannot follow (--engine shape-inertial or rapier can)",
                )
            })?;
        let drifts = drift_velocities(&sample.points, &sample.point_rates, theta_mid, &s, &u_dot);
        let contacts = friction_contacts(terrain, &body, &s, &drifts, (x_mid, y_mid));
        let pull = planar_pull(terrain, models.mass(), &s, (x_mid, y_mid));
        let holds: f64 = contacts.iter().map(|c| c.load).sum();
        if pull.xy().norm() > 0.0 && pull.xy().norm() >= holds {
            return Err(slide(t_mid, models, &s.normals, pull, holds, self.momentum));
        }
        // The planar momentum: the COM's velocity and the spin about the vertical,
        // I_zz omega + h_z (the shape's internal motion's part h), carried from the last
        // step.
        let (momentum, spin_of) = if self.momentum {
            let r = orientation(theta_mid, s.roll, s.pitch).into_inner();
            let i_zz = (r * sample.inertia * r.transpose())[(2, 2)];
            let h_z = (r * sample.internal_momentum)[2];
            let m = models.mass();
            let k = Momentum {
                metric: Vector3::new(m, m, i_zz) / dt,
                target: Vector3::new(self.twist[0], self.twist[1], (self.spin - h_z) / i_zz),
            };
            (Some(k), Some((i_zz, h_z)))
        } else {
            (None, None)
        };
        let (nu, _) = min_dissipation(&contacts, pull, momentum.as_ref(), self.twist, self.eps_min)
            .ok_or_else(|| SimError::unstable(t_mid, "no friction balance (no loaded contact)"))?;
        // Without momentum a load beyond what friction holds has no balance: the twist
        // of least cost runs off without bound along a direction the friction gives
        // way to, which certifies the slide (a bounded balance has no such direction).
        if !self.momentum && pull != Vector3::zeros() {
            if let Some(margin) = holding_margin(&contacts, pull, nu) {
                if margin < 0.0 {
                    return Err(slide(t_mid, models, &s.normals, pull, holds, false));
                }
            }
        }
        let slips: Vec<f64> = contacts.iter().map(|c| c.slip(&nu).norm()).collect();
        let power: f64 = contacts.iter().zip(&slips).map(|(c, s)| c.load * s).sum();
        let step_stats = StepStats::of(&s.normals, &slips, nu[0].hypot(nu[1]), s.max_depth)
            .with_power(power)
            .with_cm_depths(models.layout.cm_depths(&s.depths));
        stats.record_step(&step_stats);
        // The twist in the body's heading frame at the midpoint, applied from the start pose.
        let (sn, cs) = theta_mid.sin_cos();
        let body = Twist {
            v_x: cs * nu[0] + sn * nu[1],
            v_y: -sn * nu[0] + cs * nu[1],
            omega: nu[2],
        };
        if s.max_depth > 0.5 * models.cm_size() {
            return Err(SimError::unstable(
                t_mid,
                "contacts sink deeper than half a CM: the ground is too soft",
            ));
        }
        let mid = ((s.z, s.roll, s.pitch), u_dot);
        if let Some((i_zz, h_z)) = spin_of {
            self.spin = i_zz * nu[2] + h_z;
        }
        if let Some((k, phase)) = slot {
            let solution = StepSolution {
                phase,
                body: [body.v_x, body.v_y, body.omega],
                stance: mid.0,
                stance_rate: mid.1,
                stats: step_stats,
                spin: self.spin,
            };
            self.cycles.store(k, solution);
        }
        self.advance(body, nu, theta_mid, mid, dt);
        if !self.pose.x.is_finite() || !self.pose.theta.is_finite() {
            return Err(SimError::unstable(t + dt, "non-finite pose"));
        }
        Ok(())
    }
}

/// The error of a step whose planar load (`pull`: F_X, F_Y N, M_z N m) friction cannot
/// hold at `t` s: the mesh slides, which no quasi-static step follows (the slow limit,
/// massless, not even for an instant). Names the modules that stand on the ground
/// (their normal forces from `normals`, N, one a contact point) and the engines that
/// follow a slide.
fn slide(
    t: f64,
    models: &BodyModels,
    normals: &[f64],
    pull: Vector3<f64>,
    holds: f64,
    momentum: bool,
) -> SimError {
    let formation = models.formation();
    let mut loads: Vec<(String, f64)> = Vec::new();
    for (owner, &n) in models.layout.owners.iter().zip(normals) {
        if n <= 0.0 {
            continue;
        }
        let name = match *owner {
            Owner::Cm(c) => formation.cells().get(c).map(|c| c.name()),
            Owner::Jm(k) => formation.jms().get(k).map(|j| j.name.clone()),
        };
        let name = name.unwrap_or_else(|| "?".into());
        match loads.iter_mut().find(|(m, _)| *m == name) {
            Some(l) => l.1 += n,
            None => loads.push((name, n)),
        }
    }
    let standing: Vec<String> = loads.iter().map(|(m, n)| format!("{m} {n:.2} N")).collect();
    let mode = if momentum {
        "the quasi-static mode cannot follow a slide (--engine shape-inertial or rapier can)"
    } else {
        "the slow limit, massless, cannot follow a slide (--engine shape, with the body's \
         momentum, shape-inertial or rapier can)"
    };
    SimError::unstable(
        t,
        format!(
            "the mesh slides: the planar load on it (gravity along a slope, the push of the \
             normal forces on a height field's slopes: {:.3} N, {:.4} N m about the \
             vertical) is more than friction holds on the modules that stand ({holds:.3} N \
             at most; their normal forces {}); {mode}",
            pull.xy().norm(),
            pull[2],
            standing.join(", ")
        ),
    )
}
