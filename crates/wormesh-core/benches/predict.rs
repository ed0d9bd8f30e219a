//! Speed of the kinematic prediction (issue: 1000 s of a gait, trajectory included, in
//! under 1 ms) and of one mesh-shape solve.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use wormesh_core::kinematics::{predict, NoSlip};
use wormesh_core::shape::ShapeSolver;
use wormesh_core::{Formation, Gait};

fn bench_predict(c: &mut Criterion) {
    let f = Formation::imc();
    for name in ["fig9a", "table3"] {
        let g = Gait::preset(name, &f).expect("preset");
        let cycles = 1000.0 / g.period();
        c.bench_function(&format!("predict_1000s_{name}_20_samples_per_cycle"), |b| {
            b.iter(|| predict(black_box(&f), black_box(&g), &NoSlip, cycles, 20))
        });
    }
}

fn bench_shape(c: &mut Criterion) {
    let f = Formation::imc();
    for name in ["fig9a", "table3"] {
        let g = Gait::preset(name, &f).expect("preset");
        let dt = g.period() / 64.0;
        c.bench_function(&format!("shape_one_cycle_64_instants_{name}"), |b| {
            b.iter(|| {
                let mut s = ShapeSolver::new(&f, &g);
                for k in 0..64 {
                    black_box(s.solve(k as f64 * dt));
                }
            })
        });
    }
}

criterion_group!(benches, bench_predict, bench_shape);
criterion_main!(benches);
