//! Height fields and gravel (terrain `kind = "heightfield"` / `"gravel"`, docs/simulation.md,
//! "Height fields") on the shape engine: a level field is flat ground, a tilted-plane
//! field moves the mesh as the exact slope does (the small-slope contact law against the
//! slope's rotated frame), gravel slows the mesh without stopping it; on the rapier
//! engine (its height-field collider) a level field moves the mesh as the plane does, a
//! tilted one as the slope does, and the mesh stops at the field's edge.

mod common;

use wormesh_core::{Formation, Gait};
use wormesh_sim::contact::stance::{stand, ContactBody};
use wormesh_sim::contact::Coulomb;
use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::engine::shape::{BodyModel, BodySample};
use wormesh_sim::{
    EngineConfig, HeightField, RunConfig, SimError, Simulation, Terrain, TerrainSpec,
};

/// The default contact law and friction on `ground`.
fn on(ground: HeightField) -> Terrain {
    Terrain::new(
        Box::new(ground),
        0.5,
        Box::new(Coulomb {
            stiffness: 2e4,
            damping: 40.0,
        }),
        1e-5,
    )
}

/// A square field 1.6 m a side, nodes 10 mm apart, of heights `h(x, y)` m.
fn field(h: impl Fn(f64, f64) -> f64) -> HeightField {
    let (n, cell) = (161, 0.01);
    let o = -0.8;
    let heights = (0..n * n)
        .map(|k| h(o + (k % n) as f64 * cell, o + (k / n) as f64 * cell))
        .collect();
    HeightField::new("test", [o, o], cell, (n, n), heights).unwrap()
}

/// fig9a's COM travel over cycles 2..=3 (m), and the trajectory's points.
fn travel(terrain: &Terrain, engine: &EngineConfig) -> ([f64; 2], Vec<[f64; 2]>) {
    let (d, tr) = common::fig9a_travel(terrain, engine, 3.0);
    (d, tr.xy)
}

#[test]
fn a_level_height_field_is_flat_ground() {
    let flat = TerrainSpec::default().build().unwrap();
    let (_, a) = travel(&flat, &EngineConfig::default());
    let (_, b) = travel(&on(field(|_, _| 0.0)), &EngineConfig::default());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst} m");
}

#[test]
fn a_tilted_plane_field_moves_the_mesh_as_the_slope_does() {
    // 5 degrees rising towards +Y_g, as a height field and as the exact slope.
    let tan = 5f64.to_radians().tan();
    let slope = TerrainSpec::from_toml("kind = \"slope\"\nangle_deg = 5\nuphill_deg = 90")
        .unwrap()
        .build()
        .unwrap();
    let flat = TerrainSpec::default().build().unwrap();
    for engine in [
        EngineConfig::default(),
        EngineConfig::inertial(),
        EngineConfig::rapier(Drive::Servo),
    ] {
        let (f, _) = travel(&on(field(|_, y| tan * y)), &engine);
        let (s, _) = travel(&slope, &engine);
        let (l, _) = travel(&flat, &engine);
        // What the slope changes, from either model, within 10 %: the field's distances
        // are horizontal (the slope's lie in its plane, cos 5 deg = 0.996) and its
        // friction stays horizontal.
        let (df, ds) = ([f[0] - l[0], f[1] - l[1]], [s[0] - l[0], s[1] - l[1]]);
        let change = ds[0].hypot(ds[1]);
        assert!(change > 1e-3, "{engine:?}: the slope changes {change} m");
        let gap = (df[0] - ds[0]).hypot(df[1] - ds[1]);
        assert!(gap < 0.1 * change, "{gap} m against a change of {change} m");
    }
}

#[test]
fn gravel_slows_the_mesh_but_it_still_walks() {
    let gravel =
        TerrainSpec::from_toml("kind = \"gravel\"\nseed = 3\nrms_mm = 2\ncorrelation_mm = 20")
            .unwrap()
            .build()
            .unwrap();
    assert!(
        gravel.name().contains("gravel (seed 3"),
        "{}",
        gravel.name()
    );
    let flat = TerrainSpec::default().build().unwrap();
    let (g, _) = travel(&gravel, &EngineConfig::default());
    let (l, _) = travel(&flat, &EngineConfig::default());
    let (sg, sl) = (g[0].hypot(g[1]), l[0].hypot(l[1]));
    assert!(
        sg > 0.3 * sl && sg < 1.2 * sl,
        "{sg} against {sl} m over two cycles"
    );
    assert!(sg != sl);
}

#[test]
fn a_level_height_field_is_flat_ground_to_the_rapier_engine() {
    // The grid's triangles against the half-space: the same ground, other contacts.
    let rapier = EngineConfig::rapier(Drive::Servo);
    let flat = TerrainSpec::default().build().unwrap();
    let (a, _) = travel(&flat, &rapier);
    let (b, _) = travel(&on(field(|_, _| 0.0)), &rapier);
    let stride = a[0].hypot(a[1]);
    let gap = (a[0] - b[0]).hypot(a[1] - b[1]);
    assert!(stride > 0.02, "{stride} m over two cycles");
    assert!(gap < 0.03 * stride, "{gap} m against {stride} m");
}

#[test]
fn the_rapier_mesh_stops_at_the_edge_of_its_height_field() {
    // A field 0.5 m a side: fig9a walks off it within a few cycles.
    let (n, cell, o) = (51, 0.01, -0.25);
    let small = HeightField::new("small", [o, o], cell, (n, n), vec![0.0; n * n]).unwrap();
    let imc = wormesh_core::Formation::imc();
    let gait = wormesh_core::Gait::preset("fig9a", &imc).unwrap();
    let terrain = on(small);
    let run = wormesh_sim::RunConfig {
        cycles: 20.0,
        dt: None,
    };
    let rapier = EngineConfig::rapier(Drive::Servo);
    let mut sim = wormesh_sim::Simulation::new(&imc, Box::new(gait), &terrain, &rapier, run)
        .expect("a level field is accepted");
    let err = sim.run(|_| true).expect_err("walks off the field");
    let text = err.to_string();
    assert!(text.contains("edge of the height field"), "{text}");
    assert!(
        sim.trajectory.len() > 10,
        "the steps before the edge are kept"
    );
}

#[test]
fn height_field_specs_name_what_is_wrong() {
    for (text, needle) in [
        ("kind = \"heightfield\"\ncell_mm = 5", "`file`"),
        (
            "kind = \"heightfield\"\nfile = \"nowhere.csv\"\ncell_mm = 5",
            "nowhere.csv",
        ),
        ("kind = \"gravel\"\nangle_deg = 3", "angle_deg"),
        ("kind = \"gravel\"\ncell_mm = 0.01", "cell_mm"),
        ("kind = \"gravel\"\nsize_mm = 100000", "size_mm"),
        ("kind = \"flat\"\nseed = 2", "seed"),
    ] {
        let err = TerrainSpec::from_toml(text)
            .unwrap()
            .build()
            .expect_err("refused")
            .to_string();
        assert!(err.contains(needle), "{text}: {err}");
    }
    // A CSV beside the terrain file.
    let dir = std::env::temp_dir().join(format!("wormesh-hf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("g.csv"), "0, 1, 2\n3, 4, 5\n").unwrap();
    let mut spec =
        TerrainSpec::from_toml("kind = \"heightfield\"\nfile = \"g.csv\"\ncell_mm = 10").unwrap();
    spec.dir = Some(dir.clone());
    let t = spec.build().unwrap();
    assert!(
        (t.height(0.0, 0.0) - 0.0025).abs() < 1e-12,
        "{}",
        t.height(0.0, 0.0)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_gravel_example_builds_with_its_stated_statistics() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/gravel.toml");
    let t = TerrainSpec::from_toml(&std::fs::read_to_string(path).unwrap())
        .unwrap()
        .build()
        .unwrap();
    assert!(
        t.name().contains("2 mm RMS, 20 mm correlation"),
        "{}",
        t.name()
    );
    // Heights vary on the scale of the RMS across the mesh's footprint.
    let h: Vec<f64> = (0..50)
        .map(|k| t.height(-0.25 + 0.01 * k as f64, 0.1))
        .collect();
    let spread =
        h.iter().cloned().fold(f64::MIN, f64::max) - h.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.002 && spread < 0.02, "{spread} m");
}

#[test]
fn a_png_height_field_is_read_beside_the_terrain_file_with_its_scale() {
    let dir = std::env::temp_dir().join(format!("wormesh-hf-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 2 x 2 8-bit samples: the top row (north, +Y) white, the bottom black.
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, 2, 2);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(&[255, 255, 0, 0]).unwrap();
    }
    std::fs::write(dir.join("g.png"), &bytes).unwrap();
    let spec = |extra: &str| {
        let mut s = TerrainSpec::from_toml(&format!(
            "kind = \"heightfield\"\nfile = \"g.png\"\ncell_mm = 100\n{extra}"
        ))
        .unwrap();
        s.dir = Some(dir.clone());
        s.build()
    };
    let t = spec("height_scale_mm = 10").unwrap();
    // Centred: the north row at Y = +50 mm is 10 mm high, the south one at -50 mm is 0.
    assert!((t.height(0.0, 0.05) - 0.01).abs() < 1e-12 && t.height(0.0, -0.05).abs() < 1e-12);
    let e = spec("").expect_err("no scale").to_string();
    assert!(e.contains("height_scale_mm"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The repository's gravel example (`examples/gravel.toml`, 2 mm RMS), with its RMS
/// height set to `rms_mm` mm.
fn gravel_example(rms_mm: f64) -> Terrain {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/gravel.toml");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.contains("rms_mm = 2.0"),
        "the example's RMS field moved"
    );
    let text = text.replace("rms_mm = 2.0", &format!("rms_mm = {rms_mm:?}"));
    TerrainSpec::from_toml(&text).unwrap().build().unwrap()
}

/// A run of `preset` with `sets` over `cycles` cycles on `terrain`: the COM's travel
/// over the cycles after the first (m), the last sample's time (s), and the error that
/// stopped it, if one did.
fn walk(
    preset: &str,
    sets: &[&str],
    terrain: &Terrain,
    engine: &EngineConfig,
    cycles: f64,
) -> ([f64; 2], f64, Option<SimError>) {
    let imc = Formation::imc();
    let gait = Gait::resolve(&common::spec(preset, sets), &imc).unwrap();
    let period = gait.period();
    let config = RunConfig { cycles, dt: None };
    let mut sim = Simulation::new(&imc, Box::new(gait), terrain, engine, config).unwrap();
    let error = sim.run(|_| true).err();
    let tr = &sim.trajectory;
    let end = tr.t.last().copied().unwrap_or(0.0);
    let from = tr.t.iter().position(|&t| t >= period - 1e-9).unwrap();
    let (a, b) = (tr.row(from)[0], tr.row(tr.len() - 1)[0]);
    ([b[0] - a[0], b[1] - a[1]], end, error)
}

/// The default engine's run of `preset` with `sets` on the gravel example through
/// `cycles` cycles of 4 s, and its travel against the inertial mode's over cycles 2 to
/// `cycles` (the two agree on the floor; on gravel the path depends on the ground met,
/// so the bound is `tolerance` of the inertial travel).
fn walks_as_the_inertial_mode(preset: &str, sets: &[&str], cycles: f64, tolerance: f64) {
    let gravel = gravel_example(2.0);
    let (d, end, error) = walk(preset, sets, &gravel, &EngineConfig::default(), cycles);
    assert!(error.is_none(), "{preset} {sets:?}: {error:?}");
    assert!(
        end >= cycles * 4.0 - 1e-6,
        "{preset} {sets:?} ends at {end} s"
    );
    let (i, _, error) = walk(preset, sets, &gravel, &EngineConfig::inertial(), cycles);
    assert!(error.is_none(), "{preset} {sets:?} inertial: {error:?}");
    let gap = (d[0] - i[0]).hypot(d[1] - i[1]);
    let inertial = i[0].hypot(i[1]);
    assert!(
        gap < tolerance * inertial,
        "{preset} {sets:?}: {d:?} m against the inertial mode's {i:?} m"
    );
}

#[test]
fn the_quasi_static_stance_holds_at_the_kinks_of_the_gravel_example() {
    // Bilinear heights have kinks at the cell edges, where the stance's Newton method
    // once cycled: fig9a stopped at t = 16.05 s ("no vertical balance") on the
    // repository's own gravel example (then a 1e-3 tolerance on height fields let it
    // through; now the balance is met there to 1e-9 of the weight).
    let t = gravel_example(2.0);
    let (d, tr) = common::fig9a_travel(&t, &EngineConfig::default(), 5.0);
    let period = 4.0;
    assert!(tr.t.last().copied().unwrap_or(0.0) >= 5.0 * period - 1e-6);
    // It walks about as far as on the level (21.9 mm a cycle), over cycles 2-5.
    let per_cycle = 1e3 * d[0].hypot(d[1]) / 4.0;
    assert!(
        per_cycle > 15.0 && per_cycle < 30.0,
        "{per_cycle} mm a cycle"
    );
}

#[test]
fn the_stance_on_the_gravel_example_balances_to_its_tolerance_everywhere() {
    // The pedal wave's and the sweep's best gait's bodies at 16 phases, stood at 60
    // places and headings on the gravel example from level ground: every stance carries
    // the weight with no moment to 1e-9 of the weight (N, N m per m). Before the balance
    // was continuous at the cell edges (the line search took the potential with the
    // heights following the points, whose slope is not the balance's), Newton's method
    // could cycle between two stances there and stop the run ("no vertical balance":
    // the pedal wave at t = 17.89 s, the sweep's best at 13.83 s).
    let gravel = gravel_example(2.0);
    let imc = Formation::imc();
    let weight = imc.mass() * wormesh_core::GRAVITY;
    let mut sample = BodySample::default();
    let mut worst: f64 = 0.0;
    for (preset, sets) in [
        ("pedal", &[][..]),
        ("fig9a", &["beta=1.833pi", "A_h=pi/30"][..]),
    ] {
        let gait = Gait::resolve(&common::spec(preset, sets), &imc).unwrap();
        let model = BodyModel::build(&imc, &gait, 64, 20);
        for k in 0..16 {
            model.eval_points(k as f64 * gait.period() / 16.0, &mut sample);
            let body = ContactBody {
                mass: imc.mass(),
                points: &sample.points,
                elements: &model.layout.elements,
            };
            for j in 0..60 {
                let a = j as f64;
                let at = (0.4 * (a * 0.37).sin(), 0.4 * (a * 0.61).cos(), a * 0.53);
                let s = stand(&gravel, &body, at, None)
                    .unwrap_or_else(|| panic!("{preset} phase {k}/16 at {at:?}: no stance"));
                let sum: f64 = s.normals.iter().sum();
                let (mx, my) = s
                    .normals
                    .iter()
                    .zip(&s.offsets)
                    .fold((0.0, 0.0), |(x, y), (n, o)| (x + n * o.y, y - n * o.x));
                worst = worst.max(((sum - weight).hypot(mx).hypot(my)) / weight);
            }
        }
    }
    assert!(worst < 1e-8, "residual {worst} of the weight");
}

#[test]
fn the_pedal_wave_walks_through_the_gravel_example_as_the_inertial_mode_does() {
    // It stopped at t = 17.89 s (cycle 4.5) with "no vertical balance"; over cycles
    // 2-5 it now walks 2.20 mm/s against the inertial mode's 2.22.
    walks_as_the_inertial_mode("pedal", &[], 5.0, 0.1);
}

#[test]
fn the_sweeps_best_gait_walks_through_the_gravel_example_as_the_inertial_mode_does() {
    // beta = 1.833 pi, A_h = pi/30 on fig9a stopped at t = 13.83 s (cycle 3.5) with
    // "no vertical balance"; over cycles 2-4 it now walks within a few % of the inertial
    // mode.
    walks_as_the_inertial_mode("fig9a", &["beta=1.833pi", "A_h=pi/30"], 4.0, 0.1);
}

#[test]
fn the_slow_limit_on_4_mm_gravel_stops_as_a_slide_and_says_so() {
    // On gravel of 4 mm RMS the ground under fig9a's few loaded modules slopes enough
    // that their normal forces push the mesh harder than friction holds: the slow limit
    // (massless) has no balance there, and its friction balance ran off to a twist of
    // 1e154 m/s that the run took as a step. It stops at t = 10.37 s naming the slide,
    // the modules that stand and the engines that follow a slide.
    let rough = gravel_example(4.0);
    let (_, end, error) = walk("fig9a", &[], &rough, &EngineConfig::slow_limit(), 3.0);
    let Some(SimError::Unstable { t, reason }) = error else {
        panic!("the slow limit ran through: {error:?}");
    };
    assert!(
        (t - 10.37).abs() < 0.05 && end < t,
        "stopped at {t} s, last sample {end} s"
    );
    for words in [
        "the mesh slides",
        "slow limit",
        "shape-inertial",
        "normal forces M",
    ] {
        assert!(reason.contains(words), "{reason}");
    }
    // With the body's momentum the default engine rocks through, as far as the inertial
    // mode (31.7 and 32.0 mm over cycles 2-3; across the gait they part: 0.9 and 6.6 mm).
    let (d, _, error) = walk("fig9a", &[], &rough, &EngineConfig::default(), 3.0);
    assert!(error.is_none(), "{error:?}");
    let (i, _, error) = walk("fig9a", &[], &rough, &EngineConfig::inertial(), 3.0);
    assert!(error.is_none(), "{error:?}");
    let (far, inertial) = (d[0].hypot(d[1]), i[0].hypot(i[1]));
    assert!(
        (far - inertial).abs() < 0.1 * inertial,
        "{d:?} m against {i:?} m"
    );
    let gap = (d[0] - i[0]).hypot(d[1] - i[1]);
    assert!(gap < 0.25 * inertial, "{d:?} m against {i:?} m");
}
