//! Friction patches (terrain `[[patch]]`, docs/simulation.md, "Friction patches"): the
//! paper's reading of its curved Fig. 9a path ("non-uniform ground friction"). On uniform
//! ground the sigma = pi/2 symmetry keeps fig9a straight on the quasi-static engine; a
//! patch of other friction under part of the mesh breaks it and the path curves.

mod common;
use wormesh_core::analysis::summarize;
use wormesh_core::{Formation, Gait};
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain, TerrainSpec};

/// fig9a's heading change per cycle on `terrain`, rad (quasi-static, 3 cycles).
fn turn(terrain: &Terrain) -> f64 {
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).unwrap();
    let period = gait.period();
    let config = RunConfig {
        cycles: 3.0,
        dt: None,
    };
    let mut sim = Simulation::new(
        &imc,
        Box::new(gait),
        terrain,
        &EngineConfig::default(),
        config,
    )
    .unwrap();
    sim.run(|_| true).unwrap();
    summarize(&sim.trajectory, period, 0)
        .unwrap()
        .heading_per_cycle
}

/// mu = 0.3 with a patch of 0.8 over the half plane Y_g > 0 (2 m each way).
fn half_grippy() -> Terrain {
    TerrainSpec::from_toml(
        "friction = 0.3\n[[patch]]\nx_mm = [-2000, 2000]\ny_mm = [0, 2000]\nfriction = 0.8",
    )
    .unwrap()
    .build()
    .unwrap()
}

#[test]
fn a_friction_patch_under_half_the_mesh_curves_fig9a() {
    let uniform = TerrainSpec::from_toml("friction = 0.3")
        .unwrap()
        .build()
        .unwrap();
    assert!(turn(&uniform).abs() < 1e-9, "straight on uniform ground");
    let t = half_grippy();
    assert!(t.name().contains("1 friction patch"), "{}", t.name());
    assert_eq!((t.friction(0.0, 0.5), t.friction(0.0, -0.5)), (0.8, 0.3));
    // Measured -0.447 deg per cycle (docs/simulation.md): a clear curve.
    let curve = turn(&t).to_degrees();
    assert!(curve < -0.1, "{curve} deg per cycle");
}

#[test]
fn the_rapier_engine_refuses_friction_patches_by_name() {
    let err = common::rapier_refusal(&half_grippy());
    assert!(err.contains("friction patches"), "{err}");
}

#[test]
fn patch_specs_name_what_is_wrong() {
    for (text, needle) in [
        (
            "[[patch]]\nx_mm = [0, -1]\ny_mm = [0, 1]\nfriction = 0.5",
            "patch 1: x_mm",
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, nan]\nfriction = 0.5",
            "patch 1: y_mm",
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nfriction = 20",
            "patch 1: friction",
        ),
    ] {
        let err = TerrainSpec::from_toml(text)
            .unwrap()
            .build()
            .expect_err("refused")
            .to_string();
        assert!(err.contains(needle), "{text}: {err}");
    }
    assert!(TerrainSpec::from_toml("[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmu = 0.5").is_err());
}
