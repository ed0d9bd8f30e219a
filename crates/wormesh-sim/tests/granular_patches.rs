//! Granular patches (terrain `[[patch]] medium`, docs/terrain.md, "Granular patches"): a
//! patch of sand on the floor, a rigid slab (`[[patch]] friction`) on sand. Each contact
//! point takes the law of the last patch it lies over, else the base's. A patch over all
//! the ground is that ground; a patch far away is not there; a resting mesh partly over
//! sand, or on sand with a slab under it, stands where the hand balance of its springs
//! puts it; spec errors name the field.

mod common;

use wormesh_core::analysis::{summarize, MotionSummary};
use wormesh_core::{Formation, Gait};
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::engine::shape::QuasiStaticConfig;
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain, TerrainSpec};

fn terrain(text: &str) -> Terrain {
    TerrainSpec::from_toml(text).unwrap().build().unwrap()
}

/// The quasi-static mode solving every step (uniform ground would reuse the cycle
/// before, patched ground not).
fn solving_every_step() -> EngineConfig {
    EngineConfig::QuasiStatic(QuasiStaticConfig {
        reuse_cycles: false,
        ..Default::default()
    })
}

/// fig9a on `terrain` with `engine` for `cycles` cycles: the motion (all cycles) and the
/// deepest contact, m.
fn fig9a(terrain: &Terrain, engine: &EngineConfig, cycles: f64) -> (MotionSummary, f64) {
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).unwrap();
    let period = gait.period();
    let run = RunConfig { cycles, dt: None };
    let mut sim = Simulation::new(&imc, Box::new(gait), terrain, engine, run).unwrap();
    sim.run(|_| true).unwrap();
    (
        summarize(&sim.trajectory, period, 0).unwrap(),
        sim.stats.max_depth,
    )
}

/// The relative difference of `a` and `b` (velocities m/s, turning rate rad/s).
fn differ(a: &MotionSummary, b: &MotionSummary) -> f64 {
    let v = a.v_x.hypot(a.v_y);
    ((a.v_x - b.v_x).hypot(a.v_y - b.v_y) / v).max((a.omega - b.omega).abs())
}

/// The centre of `f`'s CMs laid flat, m (where the mesh's centre of mass starts).
fn centroid(f: &Formation) -> [f64; 2] {
    let n = f.cells().len();
    let s = (0..n).fold([0.0, 0.0], |a, c| {
        let p = f.flat_position(c);
        [a[0] + p[0], a[1] + p[1]]
    });
    [s[0] / n as f64, s[1] / n as f64]
}

/// The IMC's weight, N.
fn weight() -> f64 {
    (9.0 * 0.45 + 12.0 * 0.20) * wormesh_core::GRAVITY
}

#[test]
fn a_sand_patch_over_all_the_ground_is_uniform_sand() {
    let sand = terrain("kind = \"granular\"\nmedium = \"poppy_seeds\"");
    let patch = terrain(
        "friction = 0.5\n[[patch]]\nx_mm = [-5000, 5000]\ny_mm = [-5000, 5000]\n\
         medium = \"poppy_seeds\"",
    );
    assert!(
        patch.name().contains("1 granular patch (poppy_seeds)"),
        "{}",
        patch.name()
    );
    // The shape engine, both modes: the same laws at every point, to the last bit.
    for (engine, cycles) in [(solving_every_step(), 2.0), (EngineConfig::inertial(), 1.0)] {
        let (a, da) = fig9a(&sand, &engine, cycles);
        let (b, db) = fig9a(&patch, &engine, cycles);
        assert!(
            differ(&a, &b) <= 1e-12,
            "{}: {a:?} vs {b:?}",
            engine.label()
        );
        assert!((da - db).abs() <= 1e-12, "{}: {da} vs {db}", engine.label());
        assert!(da > 5e-3, "{}: sinks into the sand, {da}", engine.label());
    }
    // rapier: the floor's rigid contacts all dropped by the hook, RFT at every element,
    // the same substeps: it moves alike (measured: bit for bit; bound 1e-12).
    let rapier = EngineConfig::rapier(Drive::Servo);
    let (a, da) = fig9a(&sand, &rapier, 2.0);
    let (b, db) = fig9a(&patch, &rapier, 2.0);
    assert!(differ(&a, &b) <= 1e-12, "rapier: {a:?} vs {b:?}");
    assert!((da - db).abs() <= 1e-12, "rapier: {da} vs {db}");
}

#[test]
fn a_sand_patch_far_away_is_the_plain_floor() {
    let floor = terrain("friction = 0.5");
    let far = terrain(
        "friction = 0.5\n[[patch]]\nx_mm = [10000, 11000]\ny_mm = [-500, 500]\n\
         medium = \"glass_beads\"",
    );
    for (engine, cycles) in [(solving_every_step(), 2.0), (EngineConfig::inertial(), 1.0)] {
        let (a, da) = fig9a(&floor, &engine, cycles);
        let (b, db) = fig9a(&far, &engine, cycles);
        assert_eq!(
            (a.v_x, a.v_y, a.omega),
            (b.v_x, b.v_y, b.omega),
            "{}",
            engine.label()
        );
        assert_eq!(da, db, "{}", engine.label());
    }
    // rapier: a medium anywhere makes it step once per substep (forces at the elements
    // between them) where the plain floor takes its substeps in one step: the same
    // physics stepped otherwise (rapier's collision detection once per substep, not
    // once per step): measured 1.4e-4 relative over 2 cycles; bound 1e-3.
    let rapier = EngineConfig::rapier(Drive::Servo);
    let (a, _) = fig9a(&floor, &rapier, 2.0);
    let (b, _) = fig9a(&far, &rapier, 2.0);
    assert!(differ(&a, &b) <= 1e-3, "rapier: {a:?} vs {b:?}");
}

/// The hand balance of the rigid 3x3 mesh lying flat on springs: its 36 CM corners at
/// y = +-0.19, +-0.11, +-0.04 m (six corners at each: CM rows 0.15 m apart, corners
/// 0.04 m off their centres), stiffness `k(y)` N/m, the centre of mass at y = 0. Each
/// corner sinks d(y) = z + t y; the corners that touch carry the weight with no moment,
/// z S0 + t S1 = W and z S1 + t S2 = 0 (S_n = 6 sum k y^n over the touching ones), and
/// the corners that would sink by a negative depth are taken off until none does.
/// Returns (z m, t rad).
fn hand_balance(k: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let ys = [-0.19, -0.11, -0.04, 0.04, 0.11, 0.19];
    let mut touching = [true; 6];
    loop {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (y, _) in ys.iter().zip(touching).filter(|p| p.1) {
            s0 += 6.0 * k(*y);
            s1 += 6.0 * k(*y) * y;
            s2 += 6.0 * k(*y) * y * y;
        }
        let z = weight() / (s0 - s1 * s1 / s2);
        let t = -z * s1 / s2;
        let lifted: Vec<bool> = ys.iter().map(|y| z + t * y > 0.0).collect();
        if lifted.iter().zip(touching).all(|(a, b)| *a == b) {
            return (z, t);
        }
        for (t, l) in touching.iter_mut().zip(lifted) {
            *t = l;
        }
    }
}

#[test]
fn a_resting_mesh_partly_over_sand_sinks_there_and_rests_on_the_floor_elsewhere() {
    // Poppy seeds (0.4 N/cm^3) under the north row of CMs (their centres at y = 0.15 m,
    // the patch from y = 75 mm), the floor (20 N/mm a corner) under the rest. By hand
    // (hand_balance): a sand corner is a spring of zeta A = 0.4e6 x 16e-4 = 640 N/m, a
    // floor corner 2e4; the mesh tips north by t = 1.275e-3 rad, its south corners at
    // y = -0.19 m lift off, and the deepest corners of the south, middle and north rows
    // sink 0.0736, 0.265 and 0.456 mm: the sand row sinks six times as deep as the south
    // row, a sixth of uniform sand's 2.746 mm (the floor carries the rigid mesh).
    let patched = terrain(
        "friction = 0.5\n[[patch]]\nx_mm = [-1000, 1000]\ny_mm = [75, 1000]\n\
         medium = \"poppy_seeds\"",
    );
    let k = |y: f64| if y > 0.075 { 0.4e6 * 16e-4 } else { 2e4 };
    let (z, t) = hand_balance(&k);
    assert!((t - 1.2749e-3).abs() < 1e-6, "{t}");
    let rows = [z - 0.11 * t, z + 0.04 * t, z + 0.19 * t];
    assert!((rows[2] - 0.4561e-3).abs() < 1e-7, "{rows:?}");
    let imc = Formation::imc();
    let centre = centroid(&imc);
    let row_of = |c: usize| {
        let y = imc.flat_position(c)[1] - centre[1];
        ((y / 0.15).round() as i64 + 1) as usize
    };
    // Both shape modes stand on that balance (measured 0.0735, 0.2650, 0.4565 mm on
    // both: the tilt moves each corner's lever by its height below the centre of mass
    // times t, which the hand balance leaves out, 0.2 % here): to 0.5 %.
    for (engine, cycles) in [
        (EngineConfig::default(), 1.0),
        (EngineConfig::inertial(), 0.25),
    ] {
        let cms = common::resting(&patched, &engine, cycles).unwrap().0;
        for (c, &(mean, max)) in cms.iter().enumerate() {
            let want = rows[row_of(c)];
            assert!(
                (mean - want).abs() < 5e-3 * want && (max - want).abs() < 5e-3 * want,
                "{}: CM {c} (row {}) {mean} / {max} m vs {want} m",
                engine.label(),
                row_of(c)
            );
        }
    }
    // rapier's mesh is flexible (passive rolls, servo compliance): the north row sinks
    // into the sand further than the rigid mesh would, and the CMs on the floor less.
    // One-sided: the sand CMs deeper than the rigid balance and not as deep as sand under
    // the whole mesh (2.746 mm); the floor CMs no deeper than the rigid balance's rows
    // (measured: north 0.79-0.82 mm, middle 0.20-0.23, south 0.047-0.054).
    let cms = common::resting(&patched, &EngineConfig::rapier(Drive::Servo), 0.5)
        .unwrap()
        .0;
    let uniform = weight() / (0.4e6 * 36.0 * 16e-4);
    for (c, &(mean, _)) in cms.iter().enumerate() {
        let row = row_of(c);
        if row == 2 {
            assert!(
                mean > rows[2] && mean < uniform,
                "rapier: sand CM {c}: {mean} m"
            );
        } else {
            assert!(
                mean < rows[row],
                "rapier: floor CM {c} (row {row}): {mean} m"
            );
        }
    }
}

#[test]
fn a_rigid_slab_on_sand_holds_the_mesh_up() {
    // A slab (`[[patch]] friction`) under all of the mesh on poppy seeds is the floor:
    // each CM sinks m g / (36 k) = 6.45 x 9.81 / (36 x 2e4) = 0.0879 mm, not 2.746.
    let all = terrain(
        "kind = \"granular\"\nmedium = \"poppy_seeds\"\n[[patch]]\nx_mm = [-1000, 1000]\n\
         y_mm = [-1000, 1000]\nfriction = 0.5",
    );
    let floor = weight() / (36.0 * 2e4);
    for (engine, cycles) in [
        (EngineConfig::default(), 1.0),
        (EngineConfig::inertial(), 0.25),
    ] {
        for (c, &(mean, max)) in common::resting(&all, &engine, cycles)
            .unwrap()
            .0
            .iter()
            .enumerate()
        {
            assert!(
                (mean - floor).abs() < 1e-3 * floor && (max - floor).abs() < 1e-3 * floor,
                "{}: CM {c} {mean} / {max} m vs {floor} m",
                engine.label()
            );
        }
    }
    // rapier: the hook keeps the rigid contacts over the slab, no element force there
    // (its floor gives 0.070-0.076 mm, tests/sinkage.rs).
    let rapier = common::resting(&all, &EngineConfig::rapier(Drive::Servo), 0.5)
        .unwrap()
        .0;
    for (c, &(mean, _)) in rapier.iter().enumerate() {
        assert!(
            mean > 0.75 * floor && mean < 1.25 * floor,
            "rapier: CM {c} {mean} m vs {floor} m"
        );
    }
    // A slab under the centre CM alone, 1e5 N/mm a corner (rigid): the flat mesh stands
    // on its 4 corners and the 32 sand corners, d = W / (4 k_slab + 32 zeta A) =
    // 63.27 / (4e8 + 20480) = 0.158 um, every CM: held at zero sinkage. With the
    // default 20 N/mm, d = 63.27 / (8e4 + 20480) = 0.630 mm (both modes).
    let centre = |stiffness: f64| {
        terrain(&format!(
            "kind = \"granular\"\nmedium = \"poppy_seeds\"\nstiffness_n_per_mm = {stiffness}\n\
             [[patch]]\nx_mm = [-60, 60]\ny_mm = [-60, 60]\nfriction = 0.5"
        ))
    };
    let sand = 0.4e6 * 16e-4;
    let cases = [
        (EngineConfig::default(), 1e5, 1.0),
        (EngineConfig::default(), 20.0, 1.0),
        (EngineConfig::inertial(), 20.0, 0.25),
    ];
    for (engine, stiffness, cycles) in cases {
        let d = weight() / (4.0 * stiffness * 1e3 + 32.0 * sand);
        for (c, &(mean, max)) in common::resting(&centre(stiffness), &engine, cycles)
            .unwrap()
            .0
            .iter()
            .enumerate()
        {
            assert!(
                (mean - d).abs() < 1e-3 * d && (max - d).abs() < 1e-3 * d,
                "{} at {stiffness} N/mm: CM {c} {mean} / {max} m vs {d} m",
                engine.label()
            );
        }
    }
    // rapier, 20 N/mm under the centre CM: the flexible mesh's outer CMs sink into the
    // sand around it, so the centre CM carries less than on the rigid mesh and sinks
    // less than its 0.630 mm, the others deeper than it (one-sided; measured: the
    // centre 0.40 mm, the others 0.91-1.07 mm).
    let cms = common::resting(&centre(20.0), &EngineConfig::rapier(Drive::Servo), 0.5)
        .unwrap()
        .0;
    let imc = Formation::imc();
    let o = centroid(&imc);
    let middle = (0..9)
        .find(|&c| {
            let p = imc.flat_position(c);
            (p[0] - o[0]).hypot(p[1] - o[1]) < 1e-9
        })
        .expect("a centre CM");
    for (c, &(mean, _)) in cms.iter().enumerate() {
        if c == middle {
            assert!(mean < 0.630e-3, "rapier: the centre CM sinks {mean} m");
        } else {
            assert!(mean > cms[middle].0, "rapier: CM {c} {mean} m");
        }
    }
}

#[test]
fn granular_patch_specs_name_what_is_wrong() {
    for (text, words) in [
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]",
            &["patch 1: friction", "missing", "medium"][..],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nfriction = 0.3\nmedium = \"poppy_seeds\"",
            &["patch 1: friction", "given with medium", "not both"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = \"sugar\"",
            &["patch 1: medium", "sugar", "poppy_seeds", "glass_beads"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = { medium = \"sugar\" }",
            &["patch 1: medium.medium", "sugar", "poppy_seeds"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = { zeta_n_per_cm3 = 500 }",
            &["patch 1: medium.zeta_n_per_cm3", "500", "100"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = { sand = 1 }",
            &["patch 1: medium", "sand", "zeta_n_per_cm3"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = 3",
            &["patch 1: medium", "3", "poppy_seeds"],
        ),
        (
            "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = {}",
            &["patch 1: medium.medium", "missing", "zeta_n_per_cm3"],
        ),
        (
            "kind = \"slope\"\nangle_deg = 5\n[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\n\
             medium = \"poppy_seeds\"",
            &["patch 1: medium", "slope", "level ground"],
        ),
        (
            "kind = \"gravel\"\n[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = \"poppy_seeds\"",
            &["patch 1: medium", "gravel"],
        ),
        (
            "kind = \"granular\"\nmedium = \"poppy_seeds\"\nstiffness_n_per_mm = 30",
            &["stiffness_n_per_mm", "no friction patch"],
        ),
        (
            "kind = \"granular\"\nmedium = \"poppy_seeds\"\nfriction = 0.3",
            &["friction", "granular"],
        ),
    ] {
        let err = TerrainSpec::from_toml(text)
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        for w in words {
            assert!(err.contains(w), "{text}: `{w}` not in {err}");
        }
    }
    // Both forms of a medium, on a floor and on sand; a slab on sand.
    for text in [
        "[[patch]]\nx_mm = [0, 1]\ny_mm = [0, 1]\nmedium = { medium = \"glass_beads\", \
         zeta_n_per_cm3 = 0.7 }",
        "kind = \"granular\"\nmedium = \"poppy_seeds\"\n[[patch]]\nx_mm = [0, 1]\n\
         y_mm = [0, 1]\nmedium = \"glass_beads\"",
        "kind = \"granular\"\nmedium = \"poppy_seeds\"\nstiffness_n_per_mm = 30\n[[patch]]\n\
         x_mm = [0, 1]\ny_mm = [0, 1]\nfriction = 0.6",
    ] {
        TerrainSpec::from_toml(text)
            .unwrap()
            .build()
            .unwrap_or_else(|e| panic!("{text}: {e}"));
    }
    let t = terrain(
        "[[patch]]\nx_mm = [0, 1000]\ny_mm = [0, 1000]\nmedium = { zeta_n_per_cm3 = 0.7 }\n\
         [[patch]]\nx_mm = [500, 1000]\ny_mm = [0, 1000]\nfriction = 0.9",
    );
    // The last patch listed wins where they overlap, as for friction patches.
    assert!(t.granular_at(0.2, 0.5) && !t.granular_at(0.7, 0.5) && !t.granular_at(-0.1, 0.5));
    assert_eq!(t.friction(0.7, 0.5), 0.9);
    assert!((t.friction(0.2, 0.5) - 0.136).abs() < 1e-12);
}

/// The COM's mean speed, m/s, over the whole cycles of `path` (the COM's, one sample a
/// step, `per_cycle` samples a cycle of `period` s) whose every sample has x in `x` m.
fn speed_within(path: &[[f64; 2]], per_cycle: usize, period: f64, x: [f64; 2]) -> f64 {
    let inside = |p: &[f64; 2]| p[0] > x[0] && p[0] < x[1];
    let speeds: Vec<f64> = (0..path.len().saturating_sub(1) / per_cycle)
        .map(|c| &path[c * per_cycle..=(c + 1) * per_cycle])
        .filter(|cycle| cycle.iter().all(inside))
        .map(|cycle| {
            let (a, b) = (cycle[0], cycle[per_cycle]);
            (b[0] - a[0]).hypot(b[1] - a[1]) / period
        })
        .collect();
    assert!(speeds.len() >= 4, "{} cycles within {x:?}", speeds.len());
    speeds.iter().sum::<f64>() / speeds.len() as f64
}

#[test]
fn the_sand_patch_example_runs_and_slows_the_mesh_in_the_sand() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/sand-patch.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let t = terrain(&text);
    assert!(t.name().contains("granular patch"), "{}", t.name());
    // fig9a crosses the band (X_g -1.1 to -0.4 m) on the default engine.
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).unwrap();
    let period = gait.period();
    let run = RunConfig {
        cycles: 50.0,
        dt: None,
    };
    let engine = EngineConfig::default();
    let mut sim = Simulation::new(&imc, Box::new(gait), &t, &engine, run).unwrap();
    let per_cycle = (period / sim.dt()).round() as usize;
    sim.run(|_| true).unwrap();
    let com = sim.trajectory.path("COM").unwrap();
    // Whole cycles with all of the mesh (0.2 m about its COM, CMs included) on the floor,
    // and all of it in the sand: as fast as on the floor alone and on the sand alone.
    let floor = speed_within(&com, per_cycle, period, [-0.4 + 0.25, 1.0]);
    let sand = speed_within(&com, per_cycle, period, [-1.1 + 0.25, -0.4 - 0.25]);
    let alone = |text: &str| {
        let (s, _) = fig9a(&terrain(text), &engine, 3.0);
        s.v_x.hypot(s.v_y)
    };
    let (on_floor, on_sand) = (
        alone("friction = 0.5"),
        alone("kind = \"granular\"\nmedium = \"poppy_seeds\""),
    );
    // Measured: 5.481 and 5.092 mm/s, within 0.01 % and 0.07 % of the uniform grounds.
    assert!(sand < 0.97 * floor, "sand {sand} against floor {floor} m/s");
    assert!(
        (floor - on_floor).abs() < 0.01 * on_floor,
        "{floor} against {on_floor}"
    );
    assert!(
        (sand - on_sand).abs() < 0.02 * on_sand,
        "{sand} against {on_sand}"
    );
}
