//! The engines' scenes (`Engine::scene`): every module as a box where the trajectory
//! puts its CM, the hinges, contacts carrying the weight, the firmware's motors.

use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::scene::Module;
use wormesh_sim::{EngineConfig, RunConfig, Scene, Simulation, TerrainSpec};

fn check(engine: EngineConfig, boxes: usize, motors: bool) {
    let f = Formation::imc();
    let g = Gait::preset("table3", &f).unwrap();
    let ground = TerrainSpec::default().build().unwrap();
    let run = RunConfig {
        cycles: 0.2,
        dt: None,
    };
    let mut sim = Simulation::new(&f, Box::new(g), &ground, &engine, run).unwrap();
    for _ in 0..60 {
        sim.step().unwrap();
    }
    let mut scene = Scene::default();
    assert!(sim.scene(&mut scene), "{}", engine.label());
    assert_eq!(scene.boxes.len(), boxes, "{}", engine.label());
    assert_eq!(scene.hinges.len(), 6 * 12);
    assert!((scene.t - sim.time()).abs() < 1e-12);
    let row = sim.trajectory.row(sim.trajectory.len() - 1);
    for b in &scene.boxes {
        if let Module::Cm(c) = b.module {
            let p = b.pose.translation.vector;
            let gap = (p.x - row[1 + c][0]).hypot(p.y - row[1 + c][1]);
            assert!(
                gap < 1e-9,
                "{}: CM {c} {gap} m from its trajectory",
                engine.label()
            );
        }
    }
    // The contacts carry the weight (within the rapier solver's step-to-step swing).
    let load: f64 = scene.contacts.iter().map(|c| c.force.z).sum();
    let weight = f.mass() * 9.81;
    assert!(
        (load - weight).abs() < 0.3 * weight,
        "{}: {load} N against {weight} N",
        engine.label()
    );
    assert_eq!(!scene.motors.is_empty(), motors, "{}", engine.label());
}

#[test]
fn every_engine_fills_its_scene() {
    check(EngineConfig::default(), 9 + 12, false);
    check(EngineConfig::inertial(), 9 + 12, false);
    check(EngineConfig::rapier(Drive::Servo), 9 + 24, false);
    check(EngineConfig::rapier(Drive::Firmware), 9 + 24, true);
}
