//! The shape-driven engine on the 3x3 composition with default parameters: mirror
//! symmetry, convergence in the time step and the friction regularisation, agreement of
//! its two modes, determinism, and gait changes during a run. (The paper's claims C1-C7
//! are checked on every engine by wormesh-study's tests.)

mod common;

use common::{displacement, run_config, spec};
use wormesh_core::analysis::MotionSummary;
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::engine::shape::QuasiStaticConfig;
use wormesh_sim::{EngineConfig, RunConfig, TerrainSpec};

fn run_with(spec: &GaitSpec, cycles: f64, dt_scale: f64) -> (MotionSummary, Trajectory) {
    let g = Gait::resolve(spec, &Formation::imc()).unwrap();
    let run = RunConfig {
        cycles,
        dt: Some(g.period() / 200.0 * dt_scale),
    };
    run_config(spec, &EngineConfig::default(), run, TerrainSpec::default())
}

fn run(preset: &str, sets: &[&str]) -> MotionSummary {
    run_with(&spec(preset, sets), 3.0, 1.0).0
}

#[test]
fn pitch_only_beta_pi_does_not_drift() {
    common::pitch_only_beta_pi_does_not_drift(&EngineConfig::default(), 3.0, 1e-3);
}

#[test]
fn sigma_flipped_gaits_give_mirrored_trajectories() {
    let (_, a) = run_with(&spec("fig9a", &[]), 2.0, 1.0);
    let (_, b) = run_with(&spec("fig9a", &["sigma=1.5pi"]), 2.0, 1.0);
    // Y-chains: the mirror is X_g -> -X_g, and the CM M_ij maps to M_i(4-j).
    let scale =
        a.xy.iter()
            .map(|p| p[0].abs().max(p[1].abs()))
            .fold(0.0, f64::max);
    for k in 0..a.len() {
        for (n, name) in a.bodies.iter().enumerate() {
            let mirror = if name == "COM" {
                "COM".to_string()
            } else {
                let (i, j) = (&name[1..2], name[2..3].parse::<usize>().unwrap());
                format!("M{i}{}", 4 - j)
            };
            let m = b.bodies.iter().position(|x| *x == mirror).unwrap();
            let (p, q) = (a.row(k)[n], b.row(k)[m]);
            assert!(
                (p[0] + q[0]).abs() < 1e-9 * scale && (p[1] - q[1]).abs() < 1e-9 * scale,
                "{name} at {k}: {p:?} vs {q:?}"
            );
        }
        assert!((a.heading[k] + b.heading[k]).abs() < 1e-9, "heading at {k}");
    }
}

#[test]
fn halving_dt_changes_per_cycle_travel_by_under_2_percent() {
    for name in [
        "fig9a", "fig9d", "fig9e", "pedal", "table2", "table3", "table4",
    ] {
        let (a, _) = run_with(&spec(name, &[]), 3.0, 1.0);
        let (b, _) = run_with(&spec(name, &[]), 3.0, 0.5);
        let (da, db) = (displacement(&a, "COM"), displacement(&b, "COM"));
        assert!((da - db).abs() < 0.02 * db, "{name}: {da} vs {db}");
    }
}

#[test]
fn two_runs_are_bit_identical() {
    let (_, a) = run_with(&spec("table4", &[]), 2.0, 1.0);
    let (_, b) = run_with(&spec("table4", &[]), 2.0, 1.0);
    assert_eq!(a, b);
}

#[test]
fn exact_coulomb_settles_the_pedal_gait() {
    // Quasi-static: the friction regularisation taken to 1e-9 m/s is exact; halving it
    // (and going far coarser) leaves the pedal speed unchanged.
    let pedal = spec("pedal", &[]);
    let at = |eps: f64| {
        let engine = EngineConfig::QuasiStatic(QuasiStaticConfig {
            eps_min: eps,
            ..QuasiStaticConfig::default()
        });
        let run = RunConfig {
            cycles: 3.0,
            dt: None,
        };
        run_config(&pedal, &engine, run, TerrainSpec::default())
            .0
            .v_y
    };
    let (a, b, c) = (at(1e-9), at(5e-10), at(1e-7));
    assert!((a - b).abs() < 1e-4 * a.abs(), "{a} vs {b}");
    assert!((a - c).abs() < 2e-3 * a.abs(), "{a} vs {c}");
}

#[test]
fn inertial_mode_converges_in_the_slip_scale_and_agrees_with_quasi_static() {
    let inertial = |name: &str, slip: f64| {
        let terrain = TerrainSpec {
            slip_scale_mm_s: Some(slip),
            ..TerrainSpec::default()
        };
        let run = RunConfig {
            cycles: 3.0,
            dt: None,
        };
        run_config(&spec(name, &[]), &EngineConfig::inertial(), run, terrain).0
    };
    // Halving the default slip scale (0.01 mm/s) changes the pedal speed by under 2 %.
    let (a, b) = (inertial("pedal", 0.01), inertial("pedal", 0.005));
    assert!(
        (a.v_y - b.v_y).abs() < 0.02 * b.v_y.abs(),
        "{} vs {}",
        a.v_y,
        b.v_y
    );
    // Sidewinding gaits: the two modes agree within 2 % of the speed.
    for name in ["fig9a", "table2"] {
        let i = inertial(name, 0.01);
        let q = run(name, &[]);
        let speed = q.v_x.hypot(q.v_y);
        assert!(
            (i.v_x - q.v_x).hypot(i.v_y - q.v_y) < 0.02 * speed,
            "{name}: {i:?} vs {q:?}"
        );
    }
}

#[test]
fn a_change_of_active_chains_runs_smoothly_quasi_static() {
    common::a_change_of_active_chains_runs_smoothly(&EngineConfig::default(), 0.05);
}

#[test]
fn both_modes_dissipate_the_same_friction_power_on_fig9a() {
    // Friction power in the ground (force times slip, summed over the contacts): the
    // quasi-static mode's mu N |u| and the inertial mode's regularised force agree.
    let f = Formation::imc();
    let power = |engine: &EngineConfig| {
        let g = Gait::preset("fig9a", &f).unwrap();
        let terrain = TerrainSpec::default().build().unwrap();
        let run = RunConfig {
            cycles: 2.0,
            dt: None,
        };
        let mut sim = wormesh_sim::Simulation::new(&f, Box::new(g), &terrain, engine, run).unwrap();
        sim.run(|_| true).unwrap();
        sim.stats.mean_ground_power().unwrap()
    };
    let (q, i) = (
        power(&EngineConfig::default()),
        power(&EngineConfig::inertial()),
    );
    // Bounded by mu m g times the body speed's scale (~5 mm/s): tens of mW.
    assert!(q > 0.01 && q < 1.0, "{q} W");
    assert!((q - i).abs() < 0.03 * q, "{q} vs {i} W");
}
