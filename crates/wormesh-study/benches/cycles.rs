//! One gait cycle of a cycle-stepped run (`wormesh_study::cycles`, the step of the Python
//! package's `wormesh.gym.MeshEnv`): fig9a on the imc formation, the shape engine, the
//! gait kept (its body model built once, before the timing). One thread.
//! `cargo bench -p wormesh-study --features bench --bench cycles`; figures in docs/PERFORMANCE.md.

use criterion::{criterion_group, criterion_main, Criterion};
use wormesh_core::{Formation, Gait};
use wormesh_sim::TerrainSpec;
use wormesh_study::cycles::{CycleRun, CycleSettings, World};

fn bench(c: &mut Criterion) {
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).expect("a preset");
    let world = || World {
        formation: Formation::imc(),
        terrain: TerrainSpec::default().build().expect("flat ground"),
    };
    let settings = CycleSettings {
        max_cycles: 5_000,
        ..CycleSettings::default()
    };
    let mut run = CycleRun::new(world(), gait.clone(), &settings).expect("a run");
    let mut group = c.benchmark_group("cycles");
    // A steady gait settles on its limit cycle after two cycles and is then reused (the
    // quasi-static mode's cycle reuse): a run of 5,000 cycles, started afresh when it is
    // used up, times what an episode of a kept gait costs a step.
    group.bench_function("step_one_cycle_fig9a_shape_gait_kept", |b| {
        b.iter(|| {
            if run.done() {
                run = CycleRun::new(world(), gait.clone(), &settings).expect("a run");
            }
            run.step(Some(&gait)).expect("a cycle")
        })
    });
    group.sample_size(10);
    group.bench_function("new_run_fig9a_shape_with_body_model", |b| {
        b.iter(|| CycleRun::new(world(), gait.clone(), &settings).expect("a run"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
