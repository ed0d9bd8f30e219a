//! The paper's claims (DESIGN.md section 5, C1-C5) and the symmetry checks, written once
//! for every engine: each takes the engine's `run(preset, sets)`.

#![allow(dead_code)] // each test file uses its own selection

use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::trajectory::Trajectory;
use wormesh_core::{Formation, Gait, GaitSpec};
use wormesh_sim::{SimConfig, Simulation, TerrainSpec};

/// A run of a preset with `NAME=VALUE` settings.
pub type Run<'a> = &'a dyn Fn(&str, &[&str]) -> MotionSummary;

pub fn spec(preset: &str, sets: &[&str]) -> GaitSpec {
    let mut s = wormesh_core::gait::presets::spec("gait", preset).unwrap();
    for a in sets {
        s.set(a).unwrap();
    }
    s
}

/// Runs `spec` on the IMC with `config` (any mode) over `terrain`.
pub fn run_config(
    spec: &GaitSpec,
    config: SimConfig,
    terrain: TerrainSpec,
) -> (MotionSummary, Trajectory) {
    let f = Formation::imc();
    let g = Gait::resolve(spec, &f).unwrap();
    let terrain = terrain.build().unwrap();
    let model = config.body_model(&f, &g);
    let mut sim = Simulation::with(&f, &g, terrain.as_ref(), model.as_ref(), config).unwrap();
    while !sim.done() {
        sim.step().unwrap();
    }
    (
        summarize(&sim.trajectory, g.period(), 1).unwrap(),
        sim.trajectory,
    )
}

pub fn displacement(s: &MotionSummary, body: &str) -> f64 {
    s.per_cycle_displacement
        .iter()
        .find(|(n, _)| n == body)
        .unwrap()
        .1
}

/// C1: the pedal wave moves along the chains only.
pub fn c1_pedal_moves_along_the_chains(run: Run) {
    let s = run("pedal", &[]);
    assert!(s.v_y.abs() > 1e-4, "{s:?}");
    assert!(s.v_x.abs() < 0.05 * s.v_y.abs(), "{s:?}");
}

/// C2: beta = pi moves across the chains only, towards x < 0 for sigma = 0.5 pi.
pub fn c2_beta_pi_moves_across_the_chains(run: Run) {
    for name in ["table2", "fig9e"] {
        let s = run(name, &[]);
        assert!(s.v_x.abs() > 1e-4, "{name}: {s:?}");
        assert!(s.v_y.abs() < 0.05 * s.v_x.abs(), "{name}: {s:?}");
        // sigma = 0.5 pi moves towards x < 0 (the paper's Fig. 9 statement).
        assert!(s.v_x < 0.0, "{name}");
    }
}

/// C3: flipping sigma flips v_x.
pub fn c3_flipping_sigma_flips_v_x(run: Run) {
    for name in ["fig9a", "table3"] {
        let a = run(name, &[]);
        let b = run(name, &["sigma=1.5pi"]);
        assert!(a.v_x * b.v_x < 0.0, "{name}: {} vs {}", a.v_x, b.v_x);
    }
}

/// C4: omnidirectional motion; more A_h turns it towards the transverse.
pub fn c4_omnidirectional_and_more_a_h_turns_transverse(run: Run) {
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

/// C5: unequal A_h turns; the side with the larger A_h travels further.
pub fn c5_unequal_a_h_turns_and_the_larger_side_travels_further(run: Run) {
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

/// Mirror symmetry: the pitch-only beta = pi gait drifts less than `tolerance` of the
/// pedal gait's travel per cycle.
pub fn pitch_only_beta_pi_does_not_drift(run: Run, tolerance: f64) {
    let pedal = run("pedal", &[]);
    let reference = displacement(&pedal, "COM");
    let s = run("pedal", &["beta=pi"]);
    let period = Gait::preset("pedal", &Formation::imc()).unwrap().period();
    for v in [s.v_x, s.v_y] {
        assert!(
            (v * period).abs() < tolerance * reference,
            "{v} m/s vs {reference} m per cycle"
        );
    }
}

/// The #[test] functions of C1-C5 for an engine's `run(preset, sets)`.
macro_rules! claim_tests {
    ($run:expr) => {
        #[test]
        fn c1_pedal_moves_along_the_chains() {
            common::c1_pedal_moves_along_the_chains(&$run);
        }

        #[test]
        fn c2_beta_pi_moves_across_the_chains() {
            common::c2_beta_pi_moves_across_the_chains(&$run);
        }

        #[test]
        fn c3_flipping_sigma_flips_v_x() {
            common::c3_flipping_sigma_flips_v_x(&$run);
        }

        #[test]
        fn c4_omnidirectional_and_more_a_h_turns_transverse() {
            common::c4_omnidirectional_and_more_a_h_turns_transverse(&$run);
        }

        #[test]
        fn c5_unequal_a_h_turns_and_the_larger_side_travels_further() {
            common::c5_unequal_a_h_turns_and_the_larger_side_travels_further(&$run);
        }
    };
}
pub(crate) use claim_tests;
