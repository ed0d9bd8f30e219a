//! A run one gait cycle at a time, the next cycle's gait chosen between cycles: the
//! seam of the Python package's Gymnasium environment (`wormesh.gym.MeshEnv`, one step a
//! cycle) and of any learner or optimiser that steers a mesh cycle by cycle.
//!
//! One [`Simulation`] runs the whole episode on a [`GaitSequence`], so a change of gait
//! is blended phase-continuously over a window (as the closed loop of [`crate::follow`]
//! does), and the shape engine's body model of a gait, built once (about 23 ms for
//! fig9a), serves every cycle the gait is kept. The gait is chosen either directly
//! ([`CycleRun::step`]) or as a velocity command that the [`GaitController`] turns into a
//! gait of its table ([`CycleRun::step_velocity`]).

use crate::control_table::mesh_pose;
use crate::error::StudyError;
use wormesh_control::{GaitController, Plan, Stride};
use wormesh_core::kinematics::Pose2;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait, GaitSequence};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain};

/// What a cycle-stepped run is made of: it owns the formation and the ground the
/// simulation borrows.
#[derive(Debug)]
pub struct World {
    /// The formation.
    pub formation: Formation,
    /// The ground.
    pub terrain: Terrain,
}

self_cell::self_cell!(
    struct Cell {
        owner: World,
        #[covariant]
        dependent: Simulation,
    }
);

/// How a cycle-stepped run is set up.
#[derive(Debug, Clone)]
pub struct CycleSettings {
    /// The engine.
    pub engine: EngineConfig,
    /// Most cycles the run takes (1..=100000).
    pub max_cycles: usize,
    /// Window of a gait change, as a fraction of a cycle (0.05..=1, as `follow --blend`).
    pub blend: f64,
    /// Time step, s (None: the engine's default for the first gait).
    pub dt: Option<f64>,
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            engine: EngineConfig::default(),
            max_cycles: 1000,
            blend: 0.1,
            dt: None,
        }
    }
}

/// One cycle of a cycle-stepped run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleStep {
    /// The mesh pose at the cycle's start (ground frame: the start COM, axes of the body
    /// frame at the start; the mesh frame's heading), m and rad.
    pub start: Pose2,
    /// The mesh pose at its end.
    pub end: Pose2,
    /// The stride of the cycle in the body frame at its start, m and rad.
    pub stride: Stride,
    /// The gait changed at the cycle's start (its first `blend` of a cycle blended).
    pub changed: bool,
}

/// A run stepped one gait cycle at a time.
pub struct CycleRun {
    cell: Cell,
    gait: Gait,
    per_cycle: usize,
    window: f64,
    max_cycles: usize,
    controller: Option<(GaitController, usize)>,
    last_plan: Option<Plan>,
}

impl std::fmt::Debug for CycleRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CycleRun")
            .field("gait", &self.gait.name)
            .field("cycles", &self.cycles())
            .field("max_cycles", &self.max_cycles)
            .finish()
    }
}

impl CycleRun {
    /// A run of `world` starting in `gait`, its cycles `gait`'s period long.
    pub fn new(world: World, gait: Gait, settings: &CycleSettings) -> Result<Self, StudyError> {
        if !(1..=100_000).contains(&settings.max_cycles) {
            return Err(StudyError::out_of_range(
                "max_cycles",
                settings.max_cycles,
                "1..=100000",
            ));
        }
        let range = wormesh_control::pilot::BLEND_RANGE;
        if !(settings.blend.is_finite() && range.contains(&settings.blend)) {
            return Err(StudyError::out_of_range(
                "blend",
                settings.blend,
                "a fraction of a cycle in [0.05, 1]",
            ));
        }
        settings.engine.check(&world.formation)?;
        let run = RunConfig {
            cycles: settings.max_cycles as f64,
            dt: settings.dt,
        };
        let start = Box::new(GaitSequence::new(gait.clone()));
        let engine = &settings.engine;
        let cell = Cell::try_new(world, |w| {
            Simulation::new(&w.formation, start, &w.terrain, engine, run)
        })?;
        let sim = cell.borrow_dependent();
        let per_cycle = (gait.period() / sim.dt()).round() as usize;
        if sim.total_steps() as f64 > crate::jobs::MAX_SAMPLES {
            return Err(StudyError::out_of_range(
                "max_cycles",
                settings.max_cycles,
                &format!(
                    "at most {:.0} cycles of {per_cycle} steps with this engine ({:e} trajectory \
                     samples)",
                    crate::jobs::MAX_SAMPLES / per_cycle as f64,
                    crate::jobs::MAX_SAMPLES
                ),
            ));
        }
        Ok(Self {
            cell,
            window: settings.blend * gait.period(),
            gait,
            per_cycle,
            max_cycles: settings.max_cycles,
            controller: None,
            last_plan: None,
        })
    }

    /// A run of `world` steered by velocity commands through `controller`
    /// ([`CycleRun::step_velocity`]), starting in the gait the controller plans for
    /// standing still.
    pub fn with_controller(
        world: World,
        controller: GaitController,
        settings: &CycleSettings,
    ) -> Result<Self, StudyError> {
        let plan = controller.plan(Stride::default(), None);
        let gait = controller.gait(plan.index).clone();
        let mut run = Self::new(world, gait, settings)?;
        run.controller = Some((controller, plan.index));
        run.last_plan = Some(plan);
        Ok(run)
    }

    fn sim(&self) -> &Simulation<'_> {
        self.cell.borrow_dependent()
    }

    /// The formation.
    pub fn formation(&self) -> &Formation {
        &self.cell.borrow_owner().formation
    }

    /// The gait in effect (the last one asked for).
    pub fn gait(&self) -> &Gait {
        &self.gait
    }

    /// The period of a cycle, s.
    pub fn period(&self) -> f64 {
        self.gait.period()
    }

    /// Cycles run so far.
    pub fn cycles(&self) -> usize {
        self.sim().steps_done() / self.per_cycle
    }

    /// Most cycles the run takes.
    pub fn max_cycles(&self) -> usize {
        self.max_cycles
    }

    /// Whether the run has taken its most cycles.
    pub fn done(&self) -> bool {
        self.sim().done()
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.sim().time()
    }

    /// The time step, s.
    pub fn dt(&self) -> f64 {
        self.sim().dt()
    }

    /// The mesh pose now (ground frame; the mesh frame's heading: the least-squares fit
    /// of the flat layout to the CMs, as `follow` measures it), m and rad.
    pub fn pose(&self) -> Pose2 {
        let tr = &self.sim().trajectory;
        mesh_pose(self.formation(), tr, tr.len() - 1)
    }

    /// The trajectory so far (COM and every CM, ground frame), SI.
    pub fn trajectory(&self) -> &Trajectory {
        &self.sim().trajectory
    }

    /// The controller's plan of the last cycle (velocity-commanded runs).
    pub fn plan(&self) -> Option<&Plan> {
        self.last_plan.as_ref()
    }

    /// The controller of a velocity-commanded run.
    pub fn controller(&self) -> Option<&GaitController> {
        self.controller.as_ref().map(|c| &c.0)
    }

    /// Runs one cycle in `next` (None, or a gait of the same motion: the gait in effect
    /// goes on). A new gait is blended in over the run's window from the cycle's start;
    /// it keeps the run's period (`w`), so that every cycle is as long.
    pub fn step(&mut self, next: Option<&Gait>) -> Result<CycleStep, StudyError> {
        if self.done() {
            return Err(StudyError::out_of_range(
                "cycle",
                self.cycles() + 1,
                &format!(
                    "at most max_cycles = {} cycles in one run (start a new one)",
                    self.max_cycles
                ),
            ));
        }
        let changed = match next {
            Some(g) if !g.same_motion(&self.gait) => {
                if (g.w - self.gait.w).abs() > 1e-12 * self.gait.w {
                    return Err(StudyError::out_of_range(
                        "w",
                        format!("{} rad/s", g.w),
                        &format!(
                            "the run's w = {} rad/s: a cycle-stepped run keeps its period",
                            self.gait.w
                        ),
                    ));
                }
                let (t, window) = (self.time(), self.window);
                self.cell.with_dependent_mut(|_, sim| {
                    let sequence = sim.schedule_mut().as_sequence_mut().ok_or_else(|| {
                        StudyError::Invalid("the run's schedule takes no gait changes".into())
                    })?;
                    sequence.change_to(g.clone(), t, window)?;
                    Ok::<_, StudyError>(())
                })?;
                self.gait = g.clone();
                true
            }
            _ => false,
        };
        let start = self.pose();
        let steps = self.per_cycle;
        self.cell.with_dependent_mut(|_, sim| {
            for _ in 0..steps {
                if sim.done() {
                    break;
                }
                sim.step()?;
            }
            Ok::<_, StudyError>(())
        })?;
        let end = self.pose();
        Ok(CycleStep {
            start,
            end,
            stride: Stride::between(&start, &end),
            changed,
        })
    }

    /// Runs one cycle of the gait the controller chooses for the body-frame velocity
    /// `v` = (v_x m/s, v_y m/s, omega rad/s): the stride `v` times the period.
    pub fn step_velocity(&mut self, v: [f64; 3]) -> Result<CycleStep, StudyError> {
        if let Some((field, value)) = ["v_x", "v_y", "omega"]
            .iter()
            .zip(v)
            .find(|(_, x)| !x.is_finite())
        {
            return Err(StudyError::out_of_range(field, value, "a finite velocity"));
        }
        let period = self.period();
        let Some((controller, current)) = &self.controller else {
            return Err(StudyError::Invalid(
                "a velocity command needs a run made with a controller (CycleRun::with_controller)"
                    .into(),
            ));
        };
        let wanted = Stride {
            dx: v[0] * period,
            dy: v[1] * period,
            dtheta: v[2] * period,
        };
        let plan = controller.plan(wanted, Some(*current));
        let gait = controller.gait(plan.index).clone();
        let step = self.step(Some(&gait))?;
        if let Some((_, current)) = &mut self.controller {
            *current = plan.index;
        }
        self.last_plan = Some(plan);
        Ok(step)
    }
}

/// The gait parameters an action sets ([`gait_with`]), in this order.
pub const PARAMS: [&str; 4] = ["A_v", "A_h", "beta", "sigma"];

/// The range of each of [`PARAMS`] for `gait` on `formation`, in the gait's own basis
/// (`A_v`, `A_h`: 0 to the joint limits of the formation's morphology, rad; `beta`,
/// `sigma`: 0 to 2 pi, rad).
pub fn param_bounds(formation: &Formation, gait: &Gait) -> [(f64, f64); 4] {
    let m = &formation.morphology;
    let tau = std::f64::consts::TAU;
    [
        (0.0, gait.basis.from_joint(m.pitch_limit)),
        (0.0, gait.basis.from_joint(m.yaw_limit)),
        (0.0, tau),
        (0.0, tau),
    ]
}

/// `spec` with every active JM's `A_v`, `A_h` and the `beta`, `sigma` of `values` (in
/// [`PARAMS`]' order, the spec's basis, rad), resolved on `formation`. Per-JM amplitudes
/// and a `Delta` of the spec give way to the values set; a value out of
/// [`param_bounds`] is refused by name.
pub fn gait_with(
    spec: &wormesh_core::GaitSpec,
    formation: &Formation,
    values: [f64; 4],
) -> Result<Gait, StudyError> {
    let mut spec = wormesh_core::gait::inherit(spec)?;
    for amplitude in spec.jm.values_mut() {
        amplitude.a_v = None;
        amplitude.a_h = None;
        amplitude.delta = None;
    }
    spec.all.delta = None;
    let base = Gait::resolve(&spec, formation)?;
    let bounds = param_bounds(formation, &base);
    for ((name, value), (lo, hi)) in PARAMS.iter().zip(values).zip(bounds) {
        if !(value.is_finite() && value >= lo && value <= hi) {
            return Err(StudyError::out_of_range(
                name,
                value,
                &format!("[{lo}, {hi}] rad"),
            ));
        }
        spec.set(&format!("{name}={value}"))?;
    }
    Ok(Gait::resolve(&spec, formation)?)
}

/// The values of [`PARAMS`] of `gait` (its basis, rad; the amplitudes of its first active
/// JM).
pub fn params_of(formation: &Formation, gait: &Gait) -> [f64; 4] {
    let first = (0..formation.jms().len()).find_map(|k| gait.wave(k));
    let (a_v, a_h) = first.map_or((0.0, 0.0), |w| (w.a_v, w.a_h));
    [
        gait.basis.from_joint(a_v),
        gait.basis.from_joint(a_h),
        gait.beta,
        gait.sigma,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inputs;
    use wormesh_core::analysis::summarize;
    use wormesh_core::gait::JointTargets;

    fn world() -> World {
        World {
            formation: Formation::imc(),
            terrain: inputs::terrain(None).expect("default ground"),
        }
    }

    fn gait(name: &str, sets: &[&str]) -> Gait {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let spec = inputs::gait_spec(name, &sets).expect("gait spec");
        Gait::resolve(&spec, &Formation::imc()).expect("gait")
    }

    fn short() -> CycleSettings {
        CycleSettings {
            max_cycles: 6,
            ..CycleSettings::default()
        }
    }

    #[test]
    fn cycles_of_one_gait_are_the_simulation_of_that_gait() {
        // Stepping fig9a one cycle at a time is the same run as `simulate` of it: the
        // same trajectory sample for sample, so the same summary.
        let g = gait("fig9a", &[]);
        let mut run = CycleRun::new(world(), g.clone(), &short()).expect("run");
        for k in 0..3 {
            let step = run
                .step(if k == 1 { Some(&g) } else { None })
                .expect("cycle");
            assert!(!step.changed, "the same gait is no change");
        }
        assert_eq!(run.cycles(), 3);
        let imc = Formation::imc();
        let ground = inputs::terrain(None).expect("ground");
        let config = RunConfig {
            cycles: 3.0,
            dt: None,
        };
        let engine = EngineConfig::default();
        let mut sim =
            Simulation::new(&imc, Box::new(g.clone()), &ground, &engine, config).expect("sim");
        sim.run(|_| true).expect("run");
        assert_eq!(run.trajectory().xy, sim.trajectory.xy);
        let a = summarize(run.trajectory(), g.period(), 1).expect("summary");
        let b = summarize(&sim.trajectory, g.period(), 1).expect("summary");
        assert_eq!(a.v_x, b.v_x);
        assert_eq!(a.v_y, b.v_y);
    }

    #[test]
    fn a_change_of_gait_is_blended_and_changes_the_motion() {
        // fig9a moves obliquely (-x and +y: omnidirectional); with beta = pi (fig9e's)
        // the mesh moves sideways only, along -x (C2).
        let mut run = CycleRun::new(world(), gait("fig9a", &[]), &short()).expect("run");
        let first = run.step(None).expect("cycle");
        let second = run.step(None).expect("cycle");
        let oblique = second.stride.dy.atan2(second.stride.dx).to_degrees();
        assert!((110.0..160.0).contains(&oblique), "{second:?}");
        let sideways = gait("fig9a", &["beta=pi"]);
        let changed = run.step(Some(&sideways)).expect("cycle");
        assert!(changed.changed);
        assert_eq!(run.gait().beta, sideways.beta);
        let after = run.step(None).expect("cycle");
        assert!(
            after.stride.dx < 0.0 && after.stride.dx.abs() > 5.0 * after.stride.dy.abs(),
            "beta = pi moves along -x: {after:?}"
        );
        // Poses chain: each cycle starts where the last ended.
        assert_eq!(first.end, second.start);
        assert_eq!(changed.end, after.start);
        // No jump in the trajectory at the change: the largest COM step over the change
        // cycle is of the order of the steady cycles'.
        let tr = run.trajectory();
        let step = |k: usize| {
            let (a, b) = (tr.row(k)[0], tr.row(k + 1)[0]);
            (b[0] - a[0]).hypot(b[1] - a[1])
        };
        let n = run.per_cycle;
        let steady = (0..2 * n).map(step).fold(0.0, f64::max);
        let blended = (2 * n..3 * n).map(step).fold(0.0, f64::max);
        assert!(blended < 3.0 * steady, "{blended} vs {steady}");
    }

    #[test]
    fn a_run_is_deterministic() {
        let make = || {
            let mut run = CycleRun::new(world(), gait("table3", &[]), &short()).expect("run");
            let other = gait("table3", &["sigma=1.5pi"]);
            let mut poses = Vec::new();
            for k in 0..3 {
                poses.push(run.step((k == 1).then_some(&other)).expect("cycle").end);
            }
            poses
        };
        assert_eq!(make(), make());
    }

    #[test]
    fn bad_settings_and_steps_are_refused_by_name() {
        let g = gait("fig9a", &[]);
        let bad = |s: CycleSettings| {
            CycleRun::new(world(), g.clone(), &s)
                .expect_err("refused")
                .to_string()
        };
        let e = bad(CycleSettings {
            max_cycles: 0,
            ..short()
        });
        assert!(e.contains("`max_cycles` = 0"), "{e}");
        let e = bad(CycleSettings {
            blend: 2.0,
            ..short()
        });
        assert!(e.contains("`blend` = 2"), "{e}");
        let mut run = CycleRun::new(
            world(),
            g.clone(),
            &CycleSettings {
                max_cycles: 1,
                ..short()
            },
        )
        .expect("run");
        let e = run
            .step(Some(&gait("fig9a", &["w=1"])))
            .expect_err("another period")
            .to_string();
        assert!(e.contains("`w` = 1 rad/s"), "{e}");
        run.step(None).expect("the one cycle");
        assert!(run.done());
        let e = run.step(None).expect_err("past the end").to_string();
        assert!(e.contains("max_cycles = 1"), "{e}");
        let e = run
            .step_velocity([0.0, 1e-3, 0.0])
            .expect_err("no controller")
            .to_string();
        assert!(e.contains("controller"), "{e}");
    }

    #[test]
    fn a_velocity_command_moves_the_mesh_its_way() {
        let controller = GaitController::new(
            &Formation::imc(),
            wormesh_control::VelocityTable::builtin().expect("table"),
            wormesh_control::ControllerSettings::default(),
        )
        .expect("controller");
        let mut run = CycleRun::with_controller(world(), controller, &short()).expect("run");
        let e = run
            .step_velocity([f64::NAN, 0.0, 0.0])
            .expect_err("NaN")
            .to_string();
        assert!(e.contains("`v_x` = NaN"), "{e}");
        // Along +X_b at 1 mm/s: over two cycles the mesh moves mostly along +x.
        let mut dx = 0.0;
        let mut dy = 0.0;
        for _ in 0..3 {
            let s = run.step_velocity([1e-3, 0.0, 0.0]).expect("cycle");
            dx += s.stride.dx;
            dy += s.stride.dy;
        }
        assert!(dx > 2.0 * dy.abs() && dx > 0.0, "dx {dx}, dy {dy}");
        assert!(run.plan().is_some());
    }

    #[test]
    fn actions_set_the_parameters_within_the_limits() {
        let imc = Formation::imc();
        let spec = inputs::gait_spec("table3", &[]).expect("spec");
        let table3 = Gait::resolve(&spec, &imc).expect("gait");
        let now = params_of(&imc, &table3);
        // table3 gives Delta = 0.25pi: A_h = 0.12pi by the linear mechanism.
        assert!(
            (now[1] - 0.12 * std::f64::consts::PI).abs() < 1e-12,
            "{now:?}"
        );
        let again = gait_with(&spec, &imc, now).expect("the same values");
        // The same joint waves (set as A_h now, not through Delta).
        for k in 0..imc.jms().len() {
            for t in [0.0, 3.0, 17.0] {
                let (a, b) = (again.targets(k, t), table3.targets(k, t));
                match (a, b) {
                    (
                        JointTargets::Active { pitch, yaw },
                        JointTargets::Active { pitch: p, yaw: y },
                    ) => assert!((pitch - p).abs() < 1e-12 && (yaw - y).abs() < 1e-12),
                    (a, b) => assert_eq!(a, b),
                }
            }
        }
        let mut faster = now;
        faster[2] = 1.0;
        let g = gait_with(&spec, &imc, faster).expect("beta = 1");
        assert_eq!(g.beta, 1.0);
        assert_eq!(params_of(&imc, &g)[2], 1.0);
        let bounds = param_bounds(&imc, &table3);
        let mut over = now;
        over[0] = bounds[0].1 * 1.01;
        let e = gait_with(&spec, &imc, over).expect_err("beyond the pitch limit");
        assert!(e.to_string().contains("`A_v` ="), "{e}");
        let mut top = now;
        top[0] = bounds[0].1;
        top[1] = bounds[1].1;
        gait_with(&spec, &imc, top).expect("the limits themselves");
    }
}
