//! The joint-level (rapier) engine: mirror symmetry, determinism, joint tracking and loop
//! closure, agreement with the shape engine, the firmware drive against the servos, and
//! gait changes during a run. (The paper's claims C1-C7 are checked on every engine by
//! wormesh-study's tests.)

mod common;

use common::{displacement, run_preset};
use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::{Drive, RapierConfig};
use wormesh_sim::{EngineConfig, JointStats, RunConfig, Simulation, TerrainSpec};

fn servos() -> EngineConfig {
    EngineConfig::rapier(Drive::Servo)
}

fn run(preset: &str, sets: &[&str]) -> MotionSummary {
    run_preset(&servos(), preset, sets, 3.0)
}

/// A run with its joint statistics.
fn run_joints(preset: &str, sets: &[&str], drive: Drive) -> (MotionSummary, JointStats) {
    let f = Formation::imc();
    let g = Gait::resolve(&common::spec(preset, sets), &f).unwrap();
    let period = g.period();
    let terrain = TerrainSpec::default().build().unwrap();
    let run = RunConfig {
        cycles: 3.0,
        dt: None,
    };
    let engine = EngineConfig::rapier(drive);
    let mut sim = Simulation::new(&f, Box::new(g), &terrain, &engine, run).unwrap();
    sim.run(|_| true).unwrap();
    let s = summarize(&sim.trajectory, period, 1).unwrap();
    (s, sim.diagnostics().joints.unwrap())
}

#[test]
fn pitch_only_beta_pi_drifts_under_2_percent_of_the_stride() {
    // The solver's sweep order breaks the mesh's mirror symmetry; substeps of 1/240 s
    // keep the drift below 2 % of the pedal stride per cycle (docs/simulation.md).
    common::pitch_only_beta_pi_does_not_drift(&servos(), 3.0, 0.02);
}

#[test]
fn alternating_build_order_keeps_fig9e_on_its_line_within_1_percent() {
    // beta = pi: transverse motion only. Built with every chain the same way round, the
    // solver drifted fig9e along the chains by 8 % of its speed at these substeps.
    let s = run("fig9e", &[]);
    assert!(s.v_y.abs() < 0.01 * s.v_x.abs(), "{s:?}");
}

#[test]
fn sigma_flipped_fig9a_mirrors_within_5_percent() {
    let (a, b) = (run("fig9a", &[]), run("fig9a", &["sigma=1.5pi"]));
    let speed = a.v_x.hypot(a.v_y);
    assert!(
        (a.v_x + b.v_x).hypot(a.v_y - b.v_y) < 0.05 * speed,
        "{a:?} vs {b:?}"
    );
}

#[test]
fn servos_track_within_half_a_degree_and_welds_close_within_a_millimetre() {
    for name in ["fig9a", "table3"] {
        let (_, j) = run_joints(name, &[], Drive::Servo);
        let rms = j.tracking_rms.expect("measured after the first cycle");
        assert!(rms.to_degrees() < 0.5 && rms > 0.0, "{name}: {j:?}");
        assert!(j.loop_gap_max < 1e-3, "{name}: {j:?}");
    }
}

#[test]
fn rapier_agrees_with_the_shape_engine_on_fig9a_within_25_percent() {
    let r = run("fig9a", &[]);
    let q = run_preset(&EngineConfig::default(), "fig9a", &[], 3.0);
    let speed = q.v_x.hypot(q.v_y);
    assert!(
        (r.v_x - q.v_x).hypot(r.v_y - q.v_y) < 0.25 * speed,
        "{r:?} vs {q:?}"
    );
    // Both move the same chain ends the same way (Fig. 9a: equal A_h, nearly equal ends).
    let (a, b) = (displacement(&r, "M11"), displacement(&r, "M33"));
    assert!((a - b).abs() < 0.1 * a, "{a} vs {b}");
}

#[test]
fn two_runs_are_bit_identical() {
    let f = Formation::imc();
    let g = Gait::preset("table4", &f).unwrap();
    let terrain = TerrainSpec::default().build().unwrap();
    let go = || {
        let run = RunConfig {
            cycles: 0.5,
            dt: None,
        };
        let mut sim = Simulation::new(&f, Box::new(g.clone()), &terrain, &servos(), run).unwrap();
        sim.run(|_| true).unwrap();
        sim.trajectory
    };
    assert_eq!(go(), go());
}

#[test]
fn firmware_drive_moves_table3_within_20_percent_of_the_servos() {
    // The same joint motion for both: the ideal differential (what the mechanism makes of
    // the motor wave; the preset's linear approximation overstates A_h by 21 %).
    let sets = ["mechanism=ideal"];
    let (servo, js) = run_joints("table3", &sets, Drive::Servo);
    let (firmware, jf) = run_joints("table3", &sets, Drive::Firmware);
    let speed = servo.v_x.hypot(servo.v_y);
    let gap = (firmware.v_x - servo.v_x).hypot(firmware.v_y - servo.v_y);
    eprintln!(
        "table3: servo ({:.3}, {:.3}) mm/s, tracking {:.3} deg; firmware ({:.3}, {:.3}) mm/s, tracking {:.3} deg; difference {:.1} %",
        servo.v_x * 1e3,
        servo.v_y * 1e3,
        js.tracking_rms.unwrap_or(f64::NAN).to_degrees(),
        firmware.v_x * 1e3,
        firmware.v_y * 1e3,
        jf.tracking_rms.unwrap_or(f64::NAN).to_degrees(),
        100.0 * gap / speed
    );
    assert!(gap < 0.2 * speed, "{servo:?} vs {firmware:?}");
    assert!(
        jf.tracking_rms.is_some_and(|r| r.to_degrees() < 1.0),
        "{jf:?}"
    );
}

#[test]
fn a_nan_solver_substep_is_refused_with_its_name() {
    let f = Formation::imc();
    let g = Gait::preset("fig9a", &f).unwrap();
    let terrain = TerrainSpec::default().build().unwrap();
    let bad = EngineConfig::Rapier(RapierConfig {
        substep: f64::NAN,
        ..RapierConfig::default()
    });
    let err = Simulation::new(&f, Box::new(g), &terrain, &bad, RunConfig::default())
        .err()
        .expect("NaN substep refused");
    assert!(err.to_string().contains("substep"), "{err}");
}

#[test]
fn a_change_of_active_chains_runs_smoothly() {
    common::a_change_of_active_chains_runs_smoothly(&servos(), 0.1);
}
