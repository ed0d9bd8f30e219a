//! Helpers of the engine tests: a preset with `NAME=VALUE` settings run on the 3x3
//! composition, summarised over the cycles after the first.

#![allow(dead_code)] // each test file uses its own selection

use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait, GaitSequence, GaitSpec};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain, TerrainSpec};

pub fn spec(preset: &str, sets: &[&str]) -> GaitSpec {
    let mut s = wormesh_core::gait::presets::spec("gait", preset).unwrap();
    for a in sets {
        s.set(a).unwrap();
    }
    s
}

/// Runs `spec` on the IMC with `engine` over `terrain`.
pub fn run_config(
    spec: &GaitSpec,
    engine: &EngineConfig,
    run: RunConfig,
    terrain: TerrainSpec,
) -> (MotionSummary, Trajectory) {
    let f = Formation::imc();
    let g = Gait::resolve(spec, &f).unwrap();
    let period = g.period();
    let terrain = terrain.build().unwrap();
    let mut sim = Simulation::new(&f, Box::new(g), &terrain, engine, run).unwrap();
    sim.run(|_| true).unwrap();
    (
        summarize(&sim.trajectory, period, 1).unwrap(),
        sim.trajectory,
    )
}

/// `cycles` cycles of a preset on `engine`, default terrain and step.
pub fn run_preset(
    engine: &EngineConfig,
    preset: &str,
    sets: &[&str],
    cycles: f64,
) -> MotionSummary {
    let run = RunConfig { cycles, dt: None };
    run_config(&spec(preset, sets), engine, run, TerrainSpec::default()).0
}

pub fn displacement(s: &MotionSummary, body: &str) -> f64 {
    s.travel(body).unwrap()
}

/// Mirror symmetry: the pitch-only beta = pi gait drifts less than `tolerance` of the
/// pedal gait's travel per cycle.
pub fn pitch_only_beta_pi_does_not_drift(engine: &EngineConfig, cycles: f64, tolerance: f64) {
    let pedal = run_preset(engine, "pedal", &[], cycles);
    let reference = displacement(&pedal, "COM");
    let s = run_preset(engine, "pedal", &["beta=pi"], cycles);
    let period = Gait::preset("pedal", &Formation::imc()).unwrap().period();
    for v in [s.v_x, s.v_y] {
        assert!(
            (v * period).abs() < tolerance * reference,
            "{v} m/s vs {reference} m per cycle"
        );
    }
}

/// fig9a, then (from t = 3 cycles) its twin on the X-chains, through the flat pose over
/// one cycle: the trajectory of every body stays continuous, and after the change the
/// mesh moves as the X-chain gait alone does (its travel per cycle within 5 %).
pub fn a_change_of_active_chains_runs_smoothly(engine: &EngineConfig, tolerance: f64) {
    let f = Formation::imc();
    let a = Gait::preset("fig9a", &f).unwrap();
    let b = Gait::resolve(&spec("fig9a", &["active=x"]), &f).unwrap();
    let period = a.period();
    let mut schedule = GaitSequence::new(a);
    schedule.change_to(b.clone(), 3.0 * period, period).unwrap();
    let terrain = TerrainSpec::default().build().unwrap();
    let run = RunConfig {
        cycles: 7.0,
        dt: None,
    };
    let mut sim = Simulation::new(&f, Box::new(schedule), &terrain, engine, run).unwrap();
    sim.run(|_| true).unwrap();
    let tr = &sim.trajectory;
    let step = (0..tr.len() - 1)
        .flat_map(|k| tr.row(k).iter().zip(tr.row(k + 1)))
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    // The CMs move at most a few mm/s and swing a few tens of mm per cycle: no sample
    // jumps by more than 1 mm.
    assert!(step < 1e-3, "largest step between samples {step} m");
    // The last three cycles against the X-chain gait on its own (after its first cycle).
    let mut tail = tr.clone();
    let keep = tr.t.iter().position(|&t| t >= 4.0 * period - 1e-9).unwrap();
    tail.t.drain(..keep);
    tail.heading.drain(..keep);
    tail.xy.drain(..keep * tr.bodies.len());
    let after = summarize(&tail, period, 0).unwrap();
    let alone = run_preset(engine, "fig9a", &["active=x"], 4.0);
    let (x, y) = (displacement(&after, "COM"), displacement(&alone, "COM"));
    assert!((x - y).abs() < tolerance * y, "{x} vs {y} m per cycle");
}

/// The COM's net displacement over cycles 2..=`cycles` of fig9a on the 3x3 composition,
/// m, in the terrain's frame, and the trajectory.
pub fn fig9a_travel(
    terrain: &Terrain,
    engine: &EngineConfig,
    cycles: f64,
) -> ([f64; 2], Trajectory) {
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).unwrap();
    let period = gait.period();
    let config = RunConfig { cycles, dt: None };
    let mut sim = Simulation::new(&imc, Box::new(gait), terrain, engine, config).unwrap();
    sim.run(|_| true).unwrap();
    let tr = &sim.trajectory;
    let from = tr.t.iter().position(|&t| t >= period - 1e-9).unwrap();
    let (a, b) = (tr.row(from)[0], tr.row(tr.len() - 1)[0]);
    ([b[0] - a[0], b[1] - a[1]], sim.trajectory)
}

/// Each CM's (mean, largest) sinkage, m (along the ground's normal), and the run's
/// deepest contact, m, of the 3x3 mesh at rest (fig9a with zero amplitudes) on `terrain`
/// with `engine` over `cycles` cycles; the engine's refusal or stop as text.
pub fn resting(
    terrain: &Terrain,
    engine: &EngineConfig,
    cycles: f64,
) -> Result<(Vec<(f64, f64)>, f64), String> {
    let imc = Formation::imc();
    let gait = Gait::resolve(&spec("fig9a", &["A_v=0", "A_h=0"]), &imc).unwrap();
    let run = RunConfig { cycles, dt: None };
    let mut sim =
        Simulation::new(&imc, Box::new(gait), terrain, engine, run).map_err(|e| e.to_string())?;
    sim.run(|_| true).map_err(|e| e.to_string())?;
    Ok((sim.stats.cm_sinkage(), sim.stats.max_depth))
}
