//! Real-time factor of the engines on the 3x3 composition (fig9a, one thread): one wave
//! cycle (4 s simulated) per iteration, both shape-engine modes and the joint-level
//! (rapier) engine with servos and with the firmware drive, and the one-off body model
//! (mesh shape over a cycle, Fourier fit).

use criterion::{criterion_group, criterion_main, Criterion};
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::{Drive, RapierConfig};
use wormesh_sim::{BodyModel, Mode, SimConfig, Simulation, TerrainSpec};

fn bench(c: &mut Criterion) {
    let f = Formation::imc();
    let terrain = TerrainSpec::default().build().expect("default terrain");
    for name in ["fig9a", "table3"] {
        let g = Gait::preset(name, &f).expect("preset");
        let model = BodyModel::build(&f, &g, 64, 20);
        c.bench_function(&format!("body_model_{name}_64_samples"), |b| {
            b.iter(|| BodyModel::build(&f, &g, 64, 20))
        });
        for mode in [Mode::QuasiStatic, Mode::Inertial] {
            if name == "table3" && mode == Mode::Inertial {
                continue; // 80 000 steps a cycle at 0.5 ms: measured on fig9a only.
            }
            let config = SimConfig {
                mode,
                cycles: 1.0,
                ..SimConfig::default()
            };
            c.bench_function(&format!("simulate_one_cycle_{name}_{}", mode.name()), |b| {
                b.iter(|| {
                    let mut sim = Simulation::new(&f, &g, terrain.as_ref(), &model, config.clone())
                        .expect("setup");
                    while !sim.done() {
                        sim.step().expect("stable");
                    }
                    sim.time()
                })
            });
        }
    }
    let g = Gait::preset("fig9a", &f).expect("preset");
    for drive in [Drive::Servo, Drive::Firmware] {
        let config = SimConfig {
            mode: Mode::Rapier,
            cycles: 1.0,
            rapier: RapierConfig {
                drive,
                ..RapierConfig::default()
            },
            ..SimConfig::default()
        };
        c.bench_function(
            &format!("simulate_one_cycle_fig9a_rapier_{}", drive.name()),
            |b| {
                b.iter(|| {
                    let mut sim = Simulation::joint_level(&f, &g, terrain.as_ref(), config.clone())
                        .expect("setup");
                    while !sim.done() {
                        sim.step().expect("stable");
                    }
                    sim.time()
                })
            },
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
