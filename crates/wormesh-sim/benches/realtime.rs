//! Real-time factor of the engines on the 3x3 composition (fig9a, one thread): one wave
//! cycle (4 s simulated) per iteration, both shape-engine modes and the joint-level
//! (rapier) engine with servos and with the firmware drive, fig9a with soft passive yaw
//! joints, and the one-off body model (mesh shape over a cycle, Fourier fit). The set-up
//! of each run (the body model, the rapier world) is outside the timed cycle.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::{BodyModel, EngineConfig, RunConfig, Simulation, Terrain, TerrainSpec};

fn one_cycle(c: &mut Criterion, name: &str, f: &Formation, g: &Gait, t: &Terrain, e: EngineConfig) {
    let run = RunConfig {
        cycles: 1.0,
        dt: None,
    };
    c.bench_function(name, |b| {
        b.iter_batched(
            || Simulation::new(f, Box::new(g.clone()), t, &e, run).expect("setup"),
            |mut sim| {
                sim.run(|_| true).expect("stable");
                sim
            },
            BatchSize::PerIteration,
        )
    });
}

fn bench(c: &mut Criterion) {
    let f = Formation::imc();
    let terrain = TerrainSpec::default().build().expect("default terrain");
    for name in ["fig9a", "table3"] {
        let g = Gait::preset(name, &f).expect("preset");
        c.bench_function(&format!("body_model_{name}_64_samples"), |b| {
            b.iter(|| BodyModel::build(&f, &g, 64, 20))
        });
        let mut engines = vec![("quasi-static", EngineConfig::default())];
        // 80 000 steps a cycle at 0.5 ms: the inertial mode is measured on fig9a only.
        if name == "fig9a" {
            engines.push(("inertial", EngineConfig::inertial()));
        }
        for (mode, engine) in engines {
            let id = format!("simulate_one_cycle_{name}_{mode}");
            one_cycle(c, &id, &f, &g, &terrain, engine);
        }
    }
    let g = Gait::preset("fig9a", &f).expect("preset");
    for drive in [Drive::Servo, Drive::Firmware] {
        let id = format!("simulate_one_cycle_fig9a_rapier_{}", drive.name());
        one_cycle(c, &id, &f, &g, &terrain, EngineConfig::rapier(drive));
    }
    // With the passive yaw joints Y_Pi at 2 N m/rad (`[passive_yaw]`): in the shape
    // engine their strain joins the closure; in rapier every JM end gets a yaw hinge.
    let soft = Formation::from_toml("[passive_yaw]\nstiffness_nm_per_rad = 2\n").expect("spec");
    let g = Gait::preset("fig9a", &soft).expect("preset");
    for (mode, engine) in [
        ("quasi-static", EngineConfig::default()),
        ("rapier_servo", EngineConfig::rapier(Drive::Servo)),
    ] {
        let id = format!("simulate_one_cycle_fig9a_passive_yaw_{mode}");
        one_cycle(c, &id, &soft, &g, &terrain, engine);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
