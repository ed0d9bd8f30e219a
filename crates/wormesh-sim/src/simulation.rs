//! A simulation run: an [`Engine`] driven through a [`GaitSchedule`] step by step, its
//! trajectory and contact statistics recorded.

use crate::engine::{Engine, EngineConfig};
use crate::scene::Scene;
use crate::terrain::Terrain;
use thiserror::Error;
use wormesh_core::schedule::GaitSchedule;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::Formation;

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

impl SimError {
    /// Shorthand for [`SimError::Unstable`].
    pub fn unstable(t: f64, reason: impl Into<String>) -> Self {
        Self::Unstable {
            t,
            reason: reason.into(),
        }
    }
}

/// Most time steps per wave cycle.
pub const MAX_STEPS_PER_CYCLE: f64 = 1e6;

/// How long a run is and its time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// Wave cycles to simulate (of the schedule's first gait).
    pub cycles: f64,
    /// Time step, s; None: the engine's default for the first gait's period.
    pub dt: Option<f64>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            cycles: 5.0,
            dt: None,
        }
    }
}

/// Statistics of the contacts over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactStats {
    /// Sum over steps of the load-weighted mean slip speed of the contacts, m/s * steps.
    slip_sum: f64,
    /// Sum over steps of the body speed, m/s * steps.
    speed_sum: f64,
    /// Sum over steps of the power friction dissipates in the ground, W * steps.
    power_sum: f64,
    /// Smallest and largest normal force of a loaded contact point, N.
    pub normal_range: (f64, f64),
    /// Largest penetration, m.
    pub max_depth: f64,
    /// Fewest and most contact points carrying load at once.
    pub contacts_range: (usize, usize),
    /// Steps taken.
    pub steps: usize,
    /// Sum over steps of each CM's sinkage ([`StepStats::cm_depths`]), m * steps.
    cm_depth_sum: Vec<f64>,
    /// Each CM's largest sinkage over the steps, m (formation order; empty when the
    /// engine does not tell).
    pub cm_max_depth: Vec<f64>,
    /// Steps that reported the CMs' sinkage.
    cm_steps: usize,
}

/// What one step adds to [`ContactStats`].
#[derive(Debug, Clone, PartialEq)]
pub struct StepStats {
    /// Load-weighted mean slip speed of the contacts, m/s; None with no load.
    pub mean_slip: Option<f64>,
    /// The body's horizontal speed, m/s.
    pub speed: f64,
    /// Smallest and largest normal force of a loaded contact point, N.
    pub normal_range: Option<(f64, f64)>,
    /// Contact points carrying load.
    pub loaded: usize,
    /// Deepest penetration, m.
    pub depth: f64,
    /// Power friction dissipates at the contacts (force times slip speed, summed), W.
    pub power: f64,
    /// Each CM's sinkage, m, in formation order: the depth of its deepest bottom contact
    /// point below the ground surface (0 when none touches); empty when the engine does
    /// not tell.
    pub cm_depths: Vec<f64>,
}

impl StepStats {
    /// The figures of one step: every contact point's normal force and slip speed (N,
    /// m/s), the body's horizontal speed (m/s) and the deepest penetration (m).
    pub fn of(normals: &[f64], slips: &[f64], speed: f64, depth: f64) -> Self {
        let total: f64 = normals.iter().sum();
        let mean_slip = (total > 0.0)
            .then(|| normals.iter().zip(slips).map(|(n, s)| n * s).sum::<f64>() / total);
        let mut normal_range: Option<(f64, f64)> = None;
        let mut loaded = 0;
        for &n in normals.iter().filter(|n| **n > 0.0) {
            loaded += 1;
            let (lo, hi) = normal_range.unwrap_or((n, n));
            normal_range = Some((lo.min(n), hi.max(n)));
        }
        Self {
            mean_slip,
            speed,
            normal_range,
            loaded,
            depth,
            power: 0.0,
            cm_depths: Vec::new(),
        }
    }

    /// The same with the contacts' friction power `power` W.
    pub fn with_power(self, power: f64) -> Self {
        Self { power, ..self }
    }

    /// The same with each CM's sinkage `cm_depths` m (formation order).
    pub fn with_cm_depths(self, cm_depths: Vec<f64>) -> Self {
        Self { cm_depths, ..self }
    }
}

impl Default for ContactStats {
    fn default() -> Self {
        Self {
            slip_sum: 0.0,
            speed_sum: 0.0,
            power_sum: 0.0,
            normal_range: (f64::INFINITY, 0.0),
            max_depth: 0.0,
            contacts_range: (usize::MAX, 0),
            steps: 0,
            cm_depth_sum: Vec::new(),
            cm_max_depth: Vec::new(),
            cm_steps: 0,
        }
    }
}

impl ContactStats {
    /// Records one step: the normal force and slip speed of every contact point (N, m/s),
    /// the body's horizontal speed (m/s) and the deepest penetration (m).
    pub fn record(&mut self, normals: &[f64], slips: &[f64], speed: f64, depth: f64) {
        self.record_step(&StepStats::of(normals, slips, speed, depth));
    }

    /// Records one step from its summary (an engine that reuses a step's solution
    /// records the same figures again).
    pub fn record_step(&mut self, step: &StepStats) {
        if let Some(mean) = step.mean_slip {
            self.slip_sum += mean;
        }
        self.speed_sum += step.speed;
        self.power_sum += step.power;
        if let Some((lo, hi)) = step.normal_range {
            self.normal_range.0 = self.normal_range.0.min(lo);
            self.normal_range.1 = self.normal_range.1.max(hi);
        }
        self.contacts_range.0 = self.contacts_range.0.min(step.loaded);
        self.contacts_range.1 = self.contacts_range.1.max(step.loaded);
        self.max_depth = self.max_depth.max(step.depth);
        self.steps += 1;
        if !step.cm_depths.is_empty() {
            let n = step.cm_depths.len();
            if self.cm_depth_sum.len() != n {
                self.cm_depth_sum = vec![0.0; n];
                self.cm_max_depth = vec![0.0; n];
                self.cm_steps = 0;
            }
            for (k, &d) in step.cm_depths.iter().enumerate() {
                self.cm_depth_sum[k] += d;
                self.cm_max_depth[k] = self.cm_max_depth[k].max(d);
            }
            self.cm_steps += 1;
        }
    }

    /// Each CM's mean and largest sinkage over the steps (m; formation order), the
    /// depth of its deepest bottom contact below the ground surface at each step; empty
    /// when the engine does not tell.
    pub fn cm_sinkage(&self) -> Vec<(f64, f64)> {
        let n = self.cm_steps.max(1) as f64;
        self.cm_depth_sum
            .iter()
            .zip(&self.cm_max_depth)
            .map(|(sum, &max)| (sum / n, max))
            .collect()
    }

    /// Mean power friction dissipated in the ground over the steps, W.
    pub fn mean_ground_power(&self) -> Option<f64> {
        (self.steps > 0).then(|| self.power_sum / self.steps as f64)
    }

    /// Mean slip speed of the contacts (load-weighted) relative to the mean body speed;
    /// None when the body does not move (mean speed below 1 um/s).
    pub fn slip_ratio(&self) -> Option<f64> {
        (self.steps > 0 && self.speed_sum / self.steps as f64 > 1e-6)
            .then(|| self.slip_sum / self.speed_sum)
    }
}

/// Joint tracking and loop closure of the joint-level engine over a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointStats {
    /// RMS error of the driven joints of the active JMs against the gait (Eq. 1), rad,
    /// after the first cycle (the servos' ramp); None for a run that ended within it,
    /// where nothing was measured.
    pub tracking_rms: Option<f64>,
    /// Largest such error, rad; None as `tracking_rms`.
    pub tracking_max: Option<f64>,
    /// RMS gap of the loop-closing welds, m.
    pub loop_gap_rms: f64,
    /// Largest gap of a loop-closing weld, m.
    pub loop_gap_max: f64,
}

/// What an engine reports of its own accuracy.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagnostics {
    /// Largest loop-closure gap of the mesh, m: the solved shapes' residual (shape engine)
    /// or the loop welds' largest gap (rapier).
    pub closure_residual: Option<f64>,
    /// Joint tracking and weld gaps (joint-level engines).
    pub joints: Option<JointStats>,
    /// Steps taken from a steady gait's cycle before instead of solved again (the
    /// quasi-static mode on level ground of uniform friction).
    pub reused_steps: Option<usize>,
}

/// A simulation run: drive it with [`Simulation::step`] until [`Simulation::done`].
///
/// ```
/// use wormesh_core::analysis::summarize;
/// use wormesh_core::{Formation, Gait};
/// use wormesh_sim::{EngineConfig, RunConfig, Simulation, TerrainSpec};
///
/// let imc = Formation::imc();
/// let gait = Gait::preset("fig9e", &imc).unwrap();
/// let ground = TerrainSpec::default().build().unwrap();
/// let run = RunConfig { cycles: 2.0, dt: None };
/// let mut sim =
///     Simulation::new(&imc, Box::new(gait), &ground, &EngineConfig::default(), run).unwrap();
/// while !sim.done() {
///     sim.step().unwrap();
/// }
/// let period = sim.schedule().first().period();
/// let s = summarize(&sim.trajectory, period, 1).unwrap();
/// // Fig. 9e (beta = pi): transverse motion only, towards x < 0 for sigma = 0.5 pi (C2).
/// assert!(s.v_x < 0.0 && s.v_y.abs() < 0.05 * s.v_x.abs());
/// ```
pub struct Simulation<'a> {
    formation: &'a Formation,
    schedule: Box<dyn GaitSchedule + 'a>,
    engine: Box<dyn Engine + 'a>,
    dt: f64,
    steps: usize,
    step: usize,
    points: Vec<[f64; 2]>,
    /// Ground-frame trajectory of the centre of mass and every CM so far; the headings
    /// are those of the gait frame of the chains active at each instant.
    pub trajectory: Trajectory,
    /// Contact statistics so far.
    pub stats: ContactStats,
}

impl<'a> Simulation<'a> {
    /// Sets up a run of `schedule` (a [`wormesh_core::Gait`] or a
    /// [`wormesh_core::GaitSequence`]) on `formation` over `terrain` with one of the
    /// toolkit's engines.
    pub fn new(
        formation: &'a Formation,
        schedule: Box<dyn GaitSchedule + 'a>,
        terrain: &'a Terrain,
        engine: &EngineConfig,
        run: RunConfig,
    ) -> Result<Self, SimError> {
        let engine = engine.build(formation, terrain)?;
        Self::with_engine(formation, schedule, engine, run)
    }

    /// Sets up a run of `schedule` on `formation` with any [`Engine`].
    pub fn with_engine(
        formation: &'a Formation,
        schedule: Box<dyn GaitSchedule + 'a>,
        mut engine: Box<dyn Engine + 'a>,
        run: RunConfig,
    ) -> Result<Self, SimError> {
        let period = schedule.first().period();
        if !(run.cycles.is_finite() && run.cycles > 0.0 && run.cycles <= 1e5) {
            return Err(SimError::Config {
                field: "cycles".into(),
                value: run.cycles.to_string(),
                allowed: "a number in (0, 1e5]".into(),
            });
        }
        let dt = run.dt.unwrap_or_else(|| engine.default_dt(period));
        // At most a million steps a cycle (the quasi-static default takes 200).
        let smallest = period / MAX_STEPS_PER_CYCLE;
        if !(dt.is_finite() && dt >= smallest && dt <= period / 8.0) {
            return Err(SimError::Config {
                field: "dt".into(),
                value: format!("{dt} s"),
                allowed: format!(
                    "a time step in [{smallest:.3e}, {:.4}] s (a millionth to an eighth of the period)",
                    period / 8.0
                ),
            });
        }
        // Whole steps per cycle keep samples on cycle boundaries.
        let per_cycle = (period / dt).round().max(8.0);
        let dt = period / per_cycle;
        let steps = (run.cycles * per_cycle).round() as usize;
        engine.start(schedule.as_ref(), dt)?;
        let mut bodies = vec!["COM".to_string()];
        bodies.extend(formation.cells().iter().map(|c| c.name()));
        let mut sim = Self {
            formation,
            schedule,
            engine,
            dt,
            steps,
            step: 0,
            points: Vec::new(),
            trajectory: Trajectory::new(bodies),
            stats: ContactStats::default(),
        };
        sim.record(0.0)?;
        Ok(sim)
    }

    /// Samples the engine at `t` into the trajectory; a non-finite sample is refused
    /// (the trajectory holds only finite positions).
    fn record(&mut self, t: f64) -> Result<(), SimError> {
        let theta = self
            .engine
            .sample(self.schedule.as_ref(), t, &mut self.points);
        let heading = theta + self.schedule.segment(t).direction().gait_angle();
        if !(heading.is_finite()
            && self
                .points
                .iter()
                .all(|p| p[0].is_finite() && p[1].is_finite()))
        {
            return Err(SimError::unstable(t, "non-finite position"));
        }
        self.trajectory.push(t, heading, &self.points);
        Ok(())
    }

    /// The mesh in 3D now (the engine's [`Engine::scene`]): false when the engine cannot
    /// tell.
    pub fn scene(&mut self, scene: &mut Scene) -> bool {
        let t = self.time();
        self.engine.scene(self.schedule.as_ref(), t, scene)
    }

    /// The engine's name.
    pub fn engine_name(&self) -> String {
        self.engine.name()
    }

    /// What the engine reports of its accuracy so far.
    pub fn diagnostics(&self) -> Diagnostics {
        self.engine.diagnostics()
    }

    /// The schedule being followed.
    pub fn schedule(&self) -> &dyn GaitSchedule {
        self.schedule.as_ref()
    }

    /// The schedule, to change gaits during the run (a controller's seam).
    pub fn schedule_mut(&mut self) -> &mut (dyn GaitSchedule + 'a) {
        self.schedule.as_mut()
    }

    /// The time step, s (a whole fraction of the first gait's period).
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
        self.engine
            .step(self.schedule.as_ref(), t, self.dt, &mut self.stats)?;
        self.step += 1;
        self.record(self.time())
    }

    /// Runs the remaining steps, calling `each` after every step (to stream output or
    /// stop early: `each` returning false ends the run there).
    pub fn run(&mut self, mut each: impl FnMut(&Self) -> bool) -> Result<(), SimError> {
        while !self.done() {
            self.step()?;
            if !each(self) {
                break;
            }
        }
        Ok(())
    }
}
