//! Granular ground by resistive force theory (terrain `kind = "granular"`,
//! docs/simulation.md, "Granular media"), against the sources: the published generic
//! fit of Li, Zhang & Goldman (Science 2013) evaluated by hand at sampled angles, a
//! horizontal plate pressed down, a vertical plate dragged sideways, a mesh at rest
//! sinking until the lift carries its weight; and the engines running on it.

mod common;

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_6};
use wormesh_core::{Formation, Gait};
use wormesh_sim::contact::rft::{alpha_x, alpha_z, plate_stress};
use wormesh_sim::contact::stance::{stand, ContactBody};
use wormesh_sim::contact::Element;
use wormesh_sim::engine::shape::QuasiStaticConfig;
use wormesh_sim::{EngineConfig, RunConfig, Simulation, Terrain, TerrainSpec};

fn granular(text: &str) -> Terrain {
    TerrainSpec::from_toml(&format!("kind = \"granular\"\n{text}"))
        .unwrap()
        .build()
        .unwrap()
}

#[test]
fn the_generic_fit_at_sampled_angles() {
    // alpha_z = A00 + A10 cos 2b + B11 sin(2b + g) + B01 sin g + B-11 sin(-2b + g),
    // alpha_x = C11 cos(2b + g) + C01 cos g + C-11 cos(-2b + g) + D10 sin 2b, by hand:
    let cases = [
        // (beta, gamma): horizontal plate pressed straight down, the fit's normalisation
        // 0.206 + 0.169 + 0.212 + 0.358 + 0.055 = 1; no horizontal part (cos pi/2 = 0).
        (0.0, FRAC_PI_2, 1.0, 0.0),
        // Pulled straight up: 0.375 - 0.625 = -0.25, a small pull back down.
        (0.0, -FRAC_PI_2, -0.25, 0.0),
        // Dragged sideways: 0.206 + 0.169 = 0.375 of lift; -0.124 + 0.253 + 0.007 = 0.136.
        (0.0, 0.0, 0.375, 0.136),
        // A vertical plate dragged sideways: 0.206 - 0.169 = 0.037 (sines of pi, -pi are
        // zero); -0.124 * -1 + 0.253 + 0.007 * -1 = 0.370 (cos pi = -1, sin pi = 0).
        (FRAC_PI_2, 0.0, 0.037, 0.370),
        // 45 deg plate dragged sideways: 0.206 + 0 + 0.212 - 0.055 = 0.363;
        // 0 + 0.253 + 0 + 0.088 = 0.341.
        (FRAC_PI_4, 0.0, 0.363, 0.341),
        // beta = gamma = 30 deg: 2b + g = 90 deg, -2b + g = -30 deg.
        // alpha_z = 0.206 + 0.169/2 + 0.212 + 0.358/2 - 0.055/2 = 0.654;
        // alpha_x = 0 + (0.253 + 0.007 + 0.088) sqrt(3)/2 = 0.348 * 0.8660254 = 0.3013768.
        (FRAC_PI_6, FRAC_PI_6, 0.654, 0.301_376_84),
    ];
    for (b, g, z, x) in cases {
        assert!(
            (alpha_z(b, g) - z).abs() < 1e-9,
            "alpha_z({b}, {g}) = {}",
            alpha_z(b, g)
        );
        assert!(
            (alpha_x(b, g) - x).abs() < 1e-7,
            "alpha_x({b}, {g}) = {}",
            alpha_x(b, g)
        );
    }
}

#[test]
fn a_horizontal_plate_pressed_down_and_a_vertical_plate_dragged() {
    // zeta = 0.5 N/cm^3 = 5e5 N/m^3, a 10 x 10 cm plate 2 cm deep.
    let (zeta, area, depth) = (5e5, 0.01, 0.02);
    // Pressed down: zeta alpha_z(0, pi/2) A d = 0.5 N/cm^3 * 1 * 100 cm^2 * 2 cm = 100 N
    // up, nothing sideways.
    let (against, up) = plate_stress(zeta, 0.0, FRAC_PI_2, area, depth);
    assert!(
        (up - 100.0).abs() < 1e-9 && against.abs() < 1e-9,
        "{up} {against}"
    );
    // Vertical plate dragged at fixed depth: 0.5 * 0.370 * 100 * 2 = 37 N against the
    // motion, 0.5 * 0.037 * 200 = 3.7 N up.
    let (against, up) = plate_stress(zeta, FRAC_PI_2, 0.0, area, depth);
    assert!(
        (against - 37.0).abs() < 1e-9 && (up - 3.7).abs() < 1e-9,
        "{against} {up}"
    );
    // Above the surface: nothing.
    assert_eq!(plate_stress(zeta, 0.0, FRAC_PI_2, area, -1e-3), (0.0, 0.0));
}

#[test]
fn the_contact_law_of_a_cm_corner() {
    let t = granular("zeta_n_per_cm3 = 0.5");
    let law = t.contact();
    let m = wormesh_core::formation::Morphology::default();
    let (cm, jm) = (Element::cm_bottom(&m), Element::jm_box(&m));
    // A CM corner stands for a quarter of the 80 mm bottom: 16 cm^2. 3 mm deep, pressed:
    // 0.5 * 1 * 16 * 0.3 = 2.4 N.
    assert!((law.normal_force(cm, 3e-3, 0.0) - 2.4).abs() < 1e-9);
    // A JM box end: half its 70 x 50 mm bottom, 17.5 cm^2: 0.5 * 17.5 * 0.3 = 2.625 N.
    assert!((law.normal_force(jm, 3e-3, 0.0) - 2.625).abs() < 1e-9);
    // The drag at fixed depth is alpha_x(0, 0) / alpha_z(0, pi/2) = 0.136 of it.
    assert!((t.friction(0.3, -2.0) - 0.136).abs() < 1e-12);
    let load = 0.136 * 2.4;
    let u = nalgebra::Vector2::new(2e-3, 0.0);
    let (f, _) = law.tangential(cm, load, u, law.slip_scale(1e-12, 0.0));
    assert!((f.x + 0.3264).abs() < 1e-9 && f.y.abs() < 1e-15, "{f}");
    // Moving down at 45 deg as well: 2D-RFT's alpha_x(0, pi/4) = 0.136 cos 45 deg.
    let (f, _) = law.tangential(cm, load, u, law.slip_scale(1e-12, -2e-3));
    assert!((f.x + 0.3264 * FRAC_PI_4.cos()).abs() < 1e-9, "{f}");
    // Presets and errors name the field.
    assert!(granular("medium = \"glass_beads\"")
        .name()
        .contains("glass_beads"));
    for (text, field) in [
        ("", "medium"),
        ("medium = \"sugar\"", "medium"),
        ("zeta_n_per_cm3 = 0", "zeta_n_per_cm3"),
        ("medium = \"poppy_seeds\"\nfriction = 0.3", "friction"),
        (
            "medium = \"poppy_seeds\"\nstiffness_n_per_mm = 3",
            "stiffness_n_per_mm",
        ),
    ] {
        let err = TerrainSpec::from_toml(&format!("kind = \"granular\"\n{text}"))
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{text}: {err}");
    }
    let err = TerrainSpec::from_toml("zeta_n_per_cm3 = 1")
        .unwrap()
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("zeta_n_per_cm3") && err.contains("granular"),
        "{err}"
    );
}

#[test]
fn a_mesh_at_rest_sinks_until_the_lift_carries_its_weight() {
    // The 3x3 mesh lying flat on its 36 CM bottom corners (80 mm CMs 150 mm apart; the
    // JM boxes, 50 mm high, stay 15 mm above): 9 x 0.45 kg + 12 x 0.20 kg = 6.45 kg.
    let zeta = 0.4e6;
    let t = granular("zeta_n_per_cm3 = 0.4");
    let mut points = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            let (cx, cy) = (0.15 * (i as f64 - 1.0), 0.15 * (j as f64 - 1.0));
            for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                points.push(nalgebra::Vector3::new(
                    cx + 0.04 * sx,
                    cy + 0.04 * sy,
                    -0.04,
                ));
            }
        }
    }
    let elements = vec![Element::cm_bottom(&Default::default()); points.len()];
    let mass = 9.0 * 0.45 + 12.0 * 0.20;
    let body = ContactBody {
        mass,
        points: &points,
        elements: &elements,
    };
    let s = stand(&t, &body, (0.0, 0.0, 0.2), None).unwrap();
    // RFT lift zeta * 1 * (9 * 64 cm^2) * d = m g: d = 6.45 * 9.81 / (0.4e6 * 0.0576).
    let expected = mass * wormesh_core::GRAVITY / (zeta * 9.0 * 0.08 * 0.08);
    assert!((expected - 2.746e-3).abs() < 1e-6, "{expected}");
    assert!(
        (s.max_depth - expected).abs() < 1e-9,
        "{} vs {expected}",
        s.max_depth
    );
    assert!(s.roll.abs() < 1e-9 && s.pitch.abs() < 1e-9);
}

fn fig9a(terrain: &Terrain, engine: &EngineConfig, cycles: f64) -> (f64, f64) {
    let (d, tr) = common::fig9a_travel(terrain, engine, cycles);
    let _ = tr;
    (d[0].hypot(d[1]) / (cycles - 1.0), d[1].atan2(d[0]))
}

#[test]
fn fig9a_moves_on_granular_ground_on_both_shape_modes() {
    let sand = granular("medium = \"poppy_seeds\"");
    let flat = TerrainSpec::default().build().unwrap();
    let (v_flat, dir_flat) = fig9a(&flat, &EngineConfig::default(), 3.0);
    let (v_sand, dir_sand) = fig9a(&sand, &EngineConfig::default(), 3.0);
    // The same kind of motion: forwards, a similar direction; the drag is Coulomb-like
    // (in ratio to the support), so the quasi-static speed changes only through the
    // softer support and the momentum.
    assert!(
        v_sand > 0.5 * v_flat && v_sand < 1.5 * v_flat,
        "{v_sand} vs {v_flat}"
    );
    assert!(
        (dir_sand - dir_flat).abs() < 0.3,
        "{dir_sand} vs {dir_flat}"
    );
    let (v_inertial, _) = fig9a(&sand, &EngineConfig::Inertial(Default::default()), 2.0);
    assert!(
        v_inertial > 0.3 * v_sand && v_inertial < 3.0 * v_sand,
        "{v_inertial} vs {v_sand}"
    );
    // The slow limit (no momentum) too.
    let slow = EngineConfig::QuasiStatic(QuasiStaticConfig {
        momentum: false,
        ..Default::default()
    });
    let (v_slow, _) = fig9a(&sand, &slow, 3.0);
    assert!(v_slow > 0.5 * v_flat, "{v_slow}");
}

#[test]
fn rapier_accepts_granular_ground_and_reports_its_sinkage() {
    // Once refused; now forces at the elements in place of rigid contact
    // (tests/rapier_granular.rs checks the physics). Half a second of fig9a in glass beads
    // sinks the mesh by its elements, not zero.
    let imc = Formation::imc();
    let gait = Gait::preset("fig9a", &imc).unwrap();
    let sand = granular("medium = \"glass_beads\"");
    let mut sim = Simulation::new(
        &imc,
        Box::new(gait),
        &sand,
        &EngineConfig::Rapier(Default::default()),
        RunConfig {
            cycles: 1.0,
            dt: None,
        },
    )
    .expect("rapier accepts granular ground");
    for _ in 0..30 {
        sim.step().unwrap();
    }
    assert!(
        sim.stats.max_depth > 0.5e-3 && sim.stats.max_depth < 3e-3,
        "{}",
        sim.stats.max_depth
    );
    assert!(sim.stats.contacts_range.1 >= 30, "{:?}", sim.stats);
}

#[test]
fn a_formation_with_other_cm_sizes_sinks_by_its_own_area() {
    // A 3x3 mesh of 100 mm CMs (0.45 kg each), 70 mm JMs (0.20 kg, 50 mm high) at rest
    // on poppy seeds (zeta = 0.4 N/cm^3): it lies flat on its 36 CM corners, each
    // carrying a quarter of a 100 mm bottom, so all 9 CMs sink to
    // d = m g / (zeta alpha_z(0, pi/2) 9 s^2) = 6.45 * 9.81 / (0.4e6 * 1 * 0.09)
    // = 1.7577 mm (the IMC's 80 mm CMs: 2.746 mm), on both modes of the shape engine
    // and on rapier.
    let big = Formation::from_toml(
        "name = \"big\"\nrows = 3\ncolumns = 3\ncm_size_mm = 100.0\njm_length_mm = 70.0\n",
    )
    .unwrap();
    let sand = granular("medium = \"poppy_seeds\"");
    let mass = 9.0 * 0.45 + 12.0 * 0.20;
    let d = mass * wormesh_core::GRAVITY / (0.4e6 * 9.0 * 0.1 * 0.1);
    assert!((d - 1.7577e-3).abs() < 1e-7, "{d}");
    let spec = common::spec("fig9a", &["A_v=0", "A_h=0"]);
    let gait = Gait::resolve(&spec, &big).unwrap();
    // (engine, cycles, tolerance on the CMs' mean sinkage, m): both shape modes stand
    // on the balance (measured to 1e-16 m); rapier's flexible mesh settles onto it and
    // shares the load unevenly (measured: mean 1.770 mm, 0.7 % deep; each CM 1.753-1.804
    // mm, its deepest corner over the run 1.83 mm): 2 % on the mean, 5 % each CM.
    for (engine, cycles, tolerance) in [
        (EngineConfig::default(), 1.0, 1e-9),
        (EngineConfig::inertial(), 0.25, 1e-9),
        (
            EngineConfig::rapier(wormesh_sim::engine::rapier::Drive::Servo),
            0.5,
            0.02 * d,
        ),
    ] {
        let run = RunConfig { cycles, dt: None };
        let mut sim = Simulation::new(&big, Box::new(gait.clone()), &sand, &engine, run).unwrap();
        sim.run(|_| true).unwrap();
        let cms = sim.stats.cm_sinkage();
        assert_eq!(cms.len(), 9);
        let mean = cms.iter().map(|c| c.0).sum::<f64>() / 9.0;
        assert!(
            (mean - d).abs() < tolerance,
            "{}: mean sinkage {mean} m vs {d} m",
            engine.label()
        );
        for (k, &(m, _)) in cms.iter().enumerate() {
            assert!(
                (m - d).abs() < 0.05 * d,
                "{}: CM {k} {m} m vs {d} m",
                engine.label()
            );
        }
    }
}
