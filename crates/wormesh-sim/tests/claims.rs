//! The paper's claims (DESIGN.md section 5, C1-C5), mirror symmetry, convergence and
//! determinism of the shape-driven engine on the 3x3 composition with default parameters.

use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::{BodyModel, Mode, SimConfig, Simulation, TerrainSpec};

fn spec(preset: &str, sets: &[&str]) -> GaitSpec {
    let mut s = wormesh_core::gait::presets::spec("gait", preset).unwrap();
    for a in sets {
        s.set(a).unwrap();
    }
    s
}

fn run_with(spec: &GaitSpec, cycles: f64, dt_scale: f64) -> (MotionSummary, Trajectory) {
    let g = Gait::resolve(spec, &Formation::imc()).unwrap();
    let config = SimConfig {
        cycles,
        dt: Some(g.period() / 200.0 * dt_scale),
        ..SimConfig::default()
    };
    run_config(spec, config, TerrainSpec::default())
}

fn run_config(
    spec: &GaitSpec,
    config: SimConfig,
    terrain: TerrainSpec,
) -> (MotionSummary, Trajectory) {
    let f = Formation::imc();
    let g = Gait::resolve(spec, &f).unwrap();
    let terrain = terrain.build().unwrap();
    let model = BodyModel::build(&f, &g, 64, 20);
    let mut sim = Simulation::new(&f, &g, terrain.as_ref(), &model, config).unwrap();
    while !sim.done() {
        sim.step().unwrap();
    }
    (
        summarize(&sim.trajectory, g.period(), 1).unwrap(),
        sim.trajectory,
    )
}

fn run(preset: &str, sets: &[&str]) -> MotionSummary {
    run_with(&spec(preset, sets), 3.0, 1.0).0
}

fn displacement(s: &MotionSummary, body: &str) -> f64 {
    s.per_cycle_displacement
        .iter()
        .find(|(n, _)| n == body)
        .unwrap()
        .1
}

#[test]
fn c1_pedal_moves_along_the_chains() {
    let s = run("pedal", &[]);
    assert!(s.v_y.abs() > 1e-4, "{s:?}");
    assert!(s.v_x.abs() < 0.05 * s.v_y.abs(), "{s:?}");
}

#[test]
fn c2_beta_pi_moves_across_the_chains() {
    for name in ["table2", "fig9e"] {
        let s = run(name, &[]);
        assert!(s.v_x.abs() > 1e-4, "{name}: {s:?}");
        assert!(s.v_y.abs() < 0.05 * s.v_x.abs(), "{name}: {s:?}");
        // sigma = 0.5 pi moves towards x < 0 (the paper's Fig. 9 statement).
        assert!(s.v_x < 0.0, "{name}");
    }
}

#[test]
fn c3_flipping_sigma_flips_v_x() {
    for name in ["fig9a", "table3"] {
        let a = run(name, &[]);
        let b = run(name, &["sigma=1.5pi"]);
        assert!(a.v_x * b.v_x < 0.0, "{name}: {} vs {}", a.v_x, b.v_x);
    }
}

#[test]
fn c4_omnidirectional_and_more_a_h_turns_transverse() {
    let a = run("table3", &[]);
    assert!(a.v_x.abs() > 1e-4 && a.v_y.abs() > 1e-4, "{a:?}");
    let b = run("table3", &["Delta=0.4pi"]);
    let from_chains = |s: &MotionSummary| s.v_x.abs().atan2(s.v_y.abs());
    assert!(
        from_chains(&b) > from_chains(&a),
        "{} vs {}",
        from_chains(&b),
        from_chains(&a)
    );
}

#[test]
fn c5_unequal_a_h_turns_and_the_larger_side_travels_further() {
    let s = run("table4", &[]);
    assert!(s.heading_per_cycle.abs() > 1e-3, "{s:?}");
    assert!(s.turning_radius.is_some());
    // Y-chains: first JMs (A_h 0.192 pi) at the M1j ends, second (0.048 pi) at the M3j ends.
    for j in 1..=3 {
        let (first, last) = (
            displacement(&s, &format!("M1{j}")),
            displacement(&s, &format!("M3{j}")),
        );
        assert!(first > last, "column {j}: {first} vs {last}");
    }
    // The turning rate grows with the difference.
    let smaller = run("table4", &["Delta1=0.25pi"]);
    assert!(smaller.heading_per_cycle.abs() < s.heading_per_cycle.abs());
}

#[test]
fn pitch_only_beta_pi_does_not_drift() {
    let pedal = run("pedal", &[]);
    let reference = displacement(&pedal, "COM");
    let s = run("pedal", &["beta=pi"]);
    let period = Gait::preset("pedal", &Formation::imc()).unwrap().period();
    for v in [s.v_x, s.v_y] {
        assert!(
            (v * period).abs() < 1e-3 * reference,
            "{v} m/s vs {reference} m per cycle"
        );
    }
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
        let config = SimConfig {
            cycles: 3.0,
            eps_min: eps,
            ..SimConfig::default()
        };
        run_config(&pedal, config, TerrainSpec::default()).0.v_y
    };
    let (a, b, c) = (at(1e-9), at(5e-10), at(1e-7));
    assert!((a - b).abs() < 1e-4 * a.abs(), "{a} vs {b}");
    assert!((a - c).abs() < 2e-3 * a.abs(), "{a} vs {c}");
}

#[test]
fn inertial_mode_converges_in_the_slip_scale_and_agrees_with_quasi_static() {
    let inertial = |name: &str, slip: f64| {
        let config = SimConfig {
            mode: Mode::Inertial,
            cycles: 3.0,
            ..SimConfig::default()
        };
        let terrain = TerrainSpec {
            slip_scale_mm_s: Some(slip),
            ..TerrainSpec::default()
        };
        run_config(&spec(name, &[]), config, terrain).0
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
