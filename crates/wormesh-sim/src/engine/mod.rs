//! The engines behind [`Simulation`] (docs/simulation.md). The shape-driven engine moves
//! the body from its prescribed shape and the ground forces alone, in two modes:
//! quasi-static (force and moment balance at every step) and inertial (Newton-Euler of the
//! composite body). The joint-level engine ([`Mode::Rapier`]) simulates every module as a
//! rigid body with servo or firmware-driven joints in rapier3d.

mod inertial;
mod quasi_static;
pub mod rapier;

use crate::body_model::{BodyModel, Frame};
use crate::terrain::Terrain;
use thiserror::Error;
use wormesh_core::kinematics::Pose2;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait};

/// How the body's motion is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Force and moment balance at every step (slow, friction-dominated motion).
    #[default]
    QuasiStatic,
    /// Newton-Euler of the composite body with its prescribed internal motion.
    Inertial,
    /// Joint-level rigid-body dynamics in rapier3d: every CM and JM link a body, driven
    /// joints, passive roll springs, closed loops ([`rapier`]).
    Rapier,
}

impl Mode {
    /// `quasi-static` or `inertial`.
    pub fn name(self) -> &'static str {
        match self {
            Self::QuasiStatic => "quasi-static",
            Self::Inertial => "inertial",
            Self::Rapier => "joint-level",
        }
    }
}

/// Settings of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Quasi-static, inertial or joint-level (rapier).
    pub mode: Mode,
    /// Settings of the joint-level engine (used by [`Mode::Rapier`] only).
    pub rapier: rapier::RapierConfig,
    /// Wave cycles to simulate.
    pub cycles: f64,
    /// Time step, s; None: period / 200 (quasi-static), 0.5 ms (inertial), 1/60 s
    /// (rapier, servo drive) or 1/240 s (rapier, firmware drive).
    pub dt: Option<f64>,
    /// Shape instants per cycle for the body model.
    pub shape_samples: usize,
    /// Fourier harmonics of the body model.
    pub harmonics: usize,
    /// Smallest friction regularisation of the quasi-static solve, m/s.
    pub eps_min: f64,
}

impl SimConfig {
    /// The body model this configuration needs for `gait` on `formation`: the shape-driven
    /// modes' (solved once per gait), none for the joint-level engine.
    pub fn body_model(&self, formation: &Formation, gait: &Gait) -> Option<BodyModel> {
        (self.mode != Mode::Rapier)
            .then(|| BodyModel::build(formation, gait, self.shape_samples, self.harmonics))
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            mode: Mode::QuasiStatic,
            rapier: rapier::RapierConfig::default(),
            cycles: 5.0,
            dt: None,
            shape_samples: 64,
            harmonics: 20,
            eps_min: 1e-9,
        }
    }
}

/// A run that could not go on.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// The simulation became unstable (non-finite or runaway state, no balance found).
    #[error("the simulation became unstable at t = {t:.4} s: {reason}")]
    Unstable {
        /// Simulated time, s.
        t: f64,
        /// What went wrong.
        reason: String,
    },
    /// A setting out of range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    Config {
        /// The setting.
        field: String,
        /// Its value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
}

/// Statistics of the contacts over a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStats {
    /// Sum over steps of the load-weighted mean slip speed of the contacts, m/s * steps.
    slip_sum: f64,
    /// Sum over steps of the body speed, m/s * steps.
    speed_sum: f64,
    /// Smallest and largest normal force of a loaded contact point, N.
    pub normal_range: (f64, f64),
    /// Largest penetration, m.
    pub max_depth: f64,
    /// Fewest and most contact points carrying load at once.
    pub contacts_range: (usize, usize),
    /// Steps taken.
    pub steps: usize,
}

impl ContactStats {
    fn new() -> Self {
        Self {
            normal_range: (f64::INFINITY, 0.0),
            contacts_range: (usize::MAX, 0),
            ..Default::default()
        }
    }

    fn record(&mut self, normals: &[f64], slips: &[f64], speed: f64, depth: f64) {
        let total: f64 = normals.iter().sum();
        if total > 0.0 {
            let mean: f64 = normals.iter().zip(slips).map(|(n, s)| n * s).sum::<f64>() / total;
            self.slip_sum += mean;
        }
        self.speed_sum += speed;
        let loaded = normals.iter().filter(|n| **n > 0.0).count();
        for &n in normals.iter().filter(|n| **n > 0.0) {
            self.normal_range.0 = self.normal_range.0.min(n);
            self.normal_range.1 = self.normal_range.1.max(n);
        }
        self.contacts_range.0 = self.contacts_range.0.min(loaded);
        self.contacts_range.1 = self.contacts_range.1.max(loaded);
        self.max_depth = self.max_depth.max(depth);
        self.steps += 1;
    }

    /// Mean slip speed of the contacts (load-weighted) relative to the mean body speed;
    /// None when the body does not move (mean speed below 1 um/s).
    pub fn slip_ratio(&self) -> Option<f64> {
        (self.steps > 0 && self.speed_sum / self.steps as f64 > 1e-6)
            .then(|| self.slip_sum / self.speed_sum)
    }
}

/// The stable stance of the body at t = 0 on the ground at the origin, heading 0.
fn initial_stance(
    model: &BodyModel,
    terrain: &dyn Terrain,
) -> Result<crate::support::Stance, SimError> {
    let mut frame = Frame::default();
    model.eval_points(0.0, &mut frame);
    crate::support::stand(terrain, model.mass, &frame.points, 0.0, 0.0, 0.0, None).ok_or_else(
        || SimError::Unstable {
            t: 0.0,
            reason: "no vertical balance at the start".into(),
        },
    )
}

/// Joint tracking and loop closure of the joint-level engine over a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointStats {
    /// RMS error of the driven joints of the active JMs against the gait (Eq. 1), rad,
    /// after the first cycle.
    pub tracking_rms: f64,
    /// Largest such error, rad.
    pub tracking_max: f64,
    /// RMS gap of the loop-closing welds, m.
    pub loop_gap_rms: f64,
    /// Largest gap of a loop-closing weld, m.
    pub loop_gap_max: f64,
}

/// One engine's state advanced step by step.
trait Engine {
    /// Advances by `dt` from time `t`.
    fn step(&mut self, t: f64, dt: f64, stats: &mut ContactStats) -> Result<(), SimError>;
    /// The trajectory sample at time `t`: fills `points` with the ground positions (X, Y)
    /// of the centre of mass then of every CM, m, and returns the body heading, rad.
    fn sample(&mut self, t: f64, points: &mut Vec<[f64; 2]>) -> f64;
    /// Sets up the state at t = 0.
    fn start(&mut self) -> Result<(), SimError>;
    /// Joint tracking and loop closure (joint-level engines only).
    fn joints(&self) -> Option<JointStats> {
        None
    }
}

/// The sample of a shape-driven engine: the body model's CMs placed by the body pose.
fn shape_sample(
    model: &BodyModel,
    frame: &mut Frame,
    (pose, rot): (Pose2, nalgebra::Rotation3<f64>),
    t: f64,
    points: &mut Vec<[f64; 2]>,
) -> f64 {
    model.eval_cms(t, frame);
    points.clear();
    points.push([pose.x, pose.y]);
    for c in &frame.cms {
        let o = rot * c;
        points.push([pose.x + o.x, pose.y + o.y]);
    }
    pose.theta
}

/// A simulation run: drive it with [`Simulation::step`] until [`Simulation::done`].
pub struct Simulation<'a> {
    formation: &'a Formation,
    gait: &'a Gait,
    engine: Box<dyn Engine + 'a>,
    /// Settings.
    pub config: SimConfig,
    dt: f64,
    steps: usize,
    step: usize,
    points: Vec<[f64; 2]>,
    /// Ground-frame trajectory of the centre of mass and every CM so far.
    pub trajectory: Trajectory,
    /// Contact statistics so far.
    pub stats: ContactStats,
}

impl<'a> Simulation<'a> {
    /// Sets up a run of `gait` on `formation` over `terrain` with body model `model` (the
    /// shape-driven engine's; [`Mode::Rapier`] builds its own bodies and ignores it).
    pub fn new(
        formation: &'a Formation,
        gait: &'a Gait,
        terrain: &'a dyn Terrain,
        model: &'a BodyModel,
        config: SimConfig,
    ) -> Result<Self, SimError> {
        Self::with(formation, gait, terrain, Some(model), config)
    }

    /// Sets up a run of the joint-level engine ([`Mode::Rapier`], whatever
    /// `config.mode` says): no body model needed.
    pub fn joint_level(
        formation: &'a Formation,
        gait: &'a Gait,
        terrain: &'a dyn Terrain,
        config: SimConfig,
    ) -> Result<Self, SimError> {
        let config = SimConfig {
            mode: Mode::Rapier,
            ..config
        };
        Self::with(formation, gait, terrain, None, config)
    }

    /// Sets up a run in any mode, with the body model [`SimConfig::body_model`] gives
    /// (None for [`Mode::Rapier`]).
    pub fn with(
        formation: &'a Formation,
        gait: &'a Gait,
        terrain: &'a dyn Terrain,
        model: Option<&'a BodyModel>,
        config: SimConfig,
    ) -> Result<Self, SimError> {
        let period = gait.period();
        if !(config.cycles.is_finite() && config.cycles > 0.0 && config.cycles <= 1e5) {
            return Err(SimError::Config {
                field: "cycles".into(),
                value: config.cycles.to_string(),
                allowed: "a number in (0, 1e5]".into(),
            });
        }
        let default_dt = match config.mode {
            Mode::QuasiStatic => period / 200.0,
            Mode::Inertial => 5e-4,
            Mode::Rapier => config.rapier.default_dt(period),
        };
        let dt = config.dt.unwrap_or(default_dt);
        if !(dt.is_finite() && dt > 0.0 && dt <= period / 8.0) {
            return Err(SimError::Config {
                field: "dt".into(),
                value: format!("{dt} s"),
                allowed: format!(
                    "a time step in (0, {:.4}] s (an eighth of the period)",
                    period / 8.0
                ),
            });
        }
        // Whole steps per cycle keep samples on cycle boundaries.
        let per_cycle = (period / dt).round().max(8.0);
        let dt = period / per_cycle;
        let steps = (config.cycles * per_cycle).round() as usize;
        let mut engine: Box<dyn Engine> = match (config.mode, model) {
            (Mode::QuasiStatic, Some(model)) => Box::new(quasi_static::QuasiStatic::new(
                model,
                terrain,
                config.eps_min,
            )),
            (Mode::Inertial, Some(model)) => Box::new(inertial::Inertial::new(model, terrain)),
            (Mode::Rapier, _) => Box::new(rapier::Rapier::new(
                formation,
                gait,
                terrain,
                &config.rapier,
                dt,
            )?),
            (mode, None) => {
                return Err(SimError::Config {
                    field: "mode".into(),
                    value: mode.name().into(),
                    allowed: "`joint-level` without a body model".into(),
                })
            }
        };
        engine.start()?;
        let mut bodies = vec!["COM".to_string()];
        bodies.extend(formation.cells().iter().map(|c| c.name()));
        let mut sim = Self {
            formation,
            gait,
            engine,
            config,
            dt,
            steps,
            step: 0,
            points: Vec::new(),
            trajectory: Trajectory::new(bodies),
            stats: ContactStats::new(),
        };
        sim.record(0.0);
        Ok(sim)
    }

    fn record(&mut self, t: f64) {
        let theta = self.engine.sample(t, &mut self.points);
        let heading = theta + self.gait.active.gait_angle();
        self.trajectory.push(t, heading, &self.points);
    }

    /// Joint tracking and loop closure so far (the joint-level engine only).
    pub fn joints(&self) -> Option<JointStats> {
        self.engine.joints()
    }

    /// The time step, s (a whole fraction of the period).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps of the whole run.
    pub fn total_steps(&self) -> usize {
        self.steps
    }

    /// Steps taken.
    pub fn steps_done(&self) -> usize {
        self.step
    }

    /// Whether the run is complete.
    pub fn done(&self) -> bool {
        self.step >= self.steps
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// The formation simulated.
    pub fn formation(&self) -> &Formation {
        self.formation
    }

    /// Advances one step and records the trajectory sample.
    pub fn step(&mut self) -> Result<(), SimError> {
        let t = self.time();
        self.engine.step(t, self.dt, &mut self.stats)?;
        self.step += 1;
        let t_new = self.time();
        self.record(t_new);
        let last = self.trajectory.row(self.trajectory.len() - 1);
        if !last.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
            return Err(SimError::Unstable {
                t: t_new,
                reason: "non-finite position".into(),
            });
        }
        Ok(())
    }
}
