//! A granular slope (`kind = "slope"` with a `medium`, docs/terrain.md, "A granular
//! slope"): resistive force theory on the slope's plane, depth along its normal, the
//! angles in its frame. A resting mesh sinks along the normal by the weight's normal
//! component; past the drag's angle the quasi-static mode refuses it by name.

mod common;

use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::{EngineConfig, Terrain, TerrainSpec};

fn slope(angle: f64) -> Terrain {
    TerrainSpec::from_toml(&format!(
        "kind = \"slope\"\nangle_deg = {angle}\nuphill_deg = 30\nmedium = \"poppy_seeds\""
    ))
    .unwrap()
    .build()
    .unwrap()
}

#[test]
fn a_resting_mesh_on_a_sand_slope_sinks_by_the_weights_normal_part() {
    // 5 deg of poppy seeds (zeta = 0.4 N/cm^3): the mesh lies flat on its 36 CM corners
    // in the slope's plane and they carry m g cos a along its normal, so each sinks
    // d = m g cos a / (zeta alpha_z(0, pi/2) 36 A) = 2.746 mm x cos 5 deg = 2.7358 mm
    // (the level bed's 2.746 mm; the pull along the slope, m g sin a, is the drag's:
    // tan 5 deg = 0.087 < 0.136 holds it).
    let t = slope(5.0);
    assert!(t.name().contains("slope of 5 deg") && t.name().contains("poppy_seeds"));
    assert_eq!(t.kind(), "slope");
    let mass = 9.0 * 0.45 + 12.0 * 0.20;
    let level = mass * wormesh_core::GRAVITY / (0.4e6 * 36.0 * 16e-4);
    let d = level * 5f64.to_radians().cos();
    assert!((d - 2.7358e-3).abs() < 1e-7, "{d}");
    // The quasi-static mode stands every CM at d (its vertical balance leaves out the
    // moment of the drag, at the bottoms, about the centre of mass above them).
    let cms = common::resting(&t, &EngineConfig::default(), 1.0)
        .map(|r| r.0)
        .unwrap();
    for (c, &(mean, max)) in cms.iter().enumerate() {
        assert!(
            (mean - d).abs() < 1e-9 && (max - d).abs() < 1e-9,
            "shape: CM {c} {mean} / {max} m vs {d} m"
        );
    }
    // The inertial mode has that moment: the mesh tilts, the downhill CMs carry more and
    // the uphill ones less (each CM's deepest corner measured 2.65-2.88 mm, their mean
    // 2.766), the corners' depths averaging d; so the CMs' deepest corners average at
    // least d (one-sided), within 2 %.
    let cms = common::resting(&t, &EngineConfig::inertial(), 0.25)
        .map(|r| r.0)
        .unwrap();
    let mean = cms.iter().map(|c| c.0).sum::<f64>() / 9.0;
    assert!(
        mean >= d - 1e-9 && mean < 1.02 * d,
        "inertial: {mean} m vs {d} m"
    );
    for (c, &(m, _)) in cms.iter().enumerate() {
        assert!((m - d).abs() < 0.1 * d, "inertial: CM {c} {m} m vs {d} m");
    }
    // rapier (the world in the slope's frame, gravity leaning downhill): the flexible
    // mesh's CMs within 5 % of it, their mean within 2 % (measured 2.61-2.77 mm, mean
    // 2.70).
    let cms = common::resting(&t, &EngineConfig::rapier(Drive::Servo), 0.5)
        .map(|r| r.0)
        .unwrap();
    let mean = cms.iter().map(|c| c.0).sum::<f64>() / 9.0;
    assert!((mean - d).abs() < 0.02 * d, "rapier: {mean} m vs {d} m");
    for (c, &(m, _)) in cms.iter().enumerate() {
        assert!((m - d).abs() < 0.05 * d, "rapier: CM {c} {m} m vs {d} m");
    }
}

#[test]
fn a_sand_slope_steeper_than_the_drag_holds_is_refused_by_the_quasi_static_mode() {
    // The drag is 0.136 of the support (alpha_x(0, 0) / alpha_z(0, pi/2)): a slope of
    // tan a >= 0.136 (7.74 deg) slides the whole mesh in this model.
    let err = common::resting(&slope(10.0), &EngineConfig::default(), 1.0).unwrap_err();
    assert!(err.contains("7.74") && err.contains("slope"), "{err}");
    // Spec errors: a friction with a medium on a slope; a granular patch on a slope.
    for (text, field) in [
        (
            "kind = \"slope\"\nangle_deg = 5\nmedium = \"poppy_seeds\"\nfriction = 0.3",
            "friction",
        ),
        (
            "kind = \"slope\"\nangle_deg = 5\nzeta_n_per_cm3 = 0.5\nstiffness_n_per_mm = 3",
            "stiffness_n_per_mm",
        ),
    ] {
        let err = TerrainSpec::from_toml(text)
            .unwrap()
            .build()
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{text}: {err}");
    }
}
