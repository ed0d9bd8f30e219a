//! The closed loop as `wormesh follow --path square` runs it on the shape engine (one
//! thread): the built-in table read, the controller, the 47 cycles with their gait
//! changes, and every output (`trajectory.csv`, `cycles.csv`, `summary.json`, the plot)
//! written to a scratch folder. Only the process start is outside.
//! `cargo bench -p wormesh-study --features bench --bench follow`; figures in docs/PERFORMANCE.md.

use criterion::{criterion_group, criterion_main, Criterion};
use wormesh_control::{HeadingMode, MocapConfig, Path, VelocityTable};
use wormesh_core::Formation;
use wormesh_export::summary::Provenance;
use wormesh_sim::{EngineConfig, TerrainSpec};
use wormesh_study::follow::{follow, Follow};
use wormesh_study::progress::{Cancel, Silent};

fn bench(c: &mut Criterion) {
    let out = std::env::temp_dir().join(format!("wormesh-bench-follow-{}", std::process::id()));
    let mut group = c.benchmark_group("follow");
    group.sample_size(10);
    group.bench_function("square_shape_engine_whole_run", |b| {
        b.iter(|| {
            let job = Follow {
                formation: Formation::imc(),
                terrain: TerrainSpec::default().build().expect("flat ground"),
                engine: EngineConfig::default(),
                table: VelocityTable::builtin().expect("the built-in table"),
                controller: "builtin".into(),
                path: Path::preset("square").expect("a preset"),
                heading: HeadingMode::Hold,
                mocap: MocapConfig::default(),
                pose_timeout: 1.0,
                max_cycles: 400,
                blend: 0.1,
                command: "follow".into(),
                out: out.clone(),
                force: true,
                provenance: Provenance::new(vec!["bench".into()]),
            };
            let done = follow(&job, &Silent, &Cancel::new()).expect("the square");
            assert!(done.summary.reached);
            done
        })
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);
