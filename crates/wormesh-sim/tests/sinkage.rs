//! Each CM's sinkage over a run (`ContactStats::cm_sinkage`, the summary's
//! `sinkage_per_cm_mm`): a mesh at rest on granular ground and on the floor, by hand, on
//! both modes of the shape engine and on the joint-level engine.

mod common;

use wormesh_sim::engine::rapier::Drive;
use wormesh_sim::{EngineConfig, Terrain, TerrainSpec};

fn granular(text: &str) -> Terrain {
    TerrainSpec::from_toml(&format!("kind = \"granular\"\n{text}"))
        .unwrap()
        .build()
        .unwrap()
}

#[test]
fn each_cm_of_a_mesh_at_rest_sinks_by_its_share_of_the_weight() {
    // The 3x3 mesh lying flat on its 36 CM bottom corners, every corner equally loaded
    // (the mesh is symmetric about its centre of mass): each CM sinks
    // d = m g / (zeta A_total), A_total = 9 x (80 mm)^2 = 0.0576 m^2, m = 6.45 kg:
    // 6.45 * 9.81 / (0.4e6 * 0.0576) = 2.746 mm, at every step (mean = largest).
    let zeta = 0.4e6;
    let mass = 9.0 * 0.45 + 12.0 * 0.20;
    let d = mass * wormesh_core::GRAVITY / (zeta * 9.0 * 0.08 * 0.08);
    let sand = granular("zeta_n_per_cm3 = 0.4");
    let (cms, deepest) = common::resting(&sand, &EngineConfig::default(), 1.0).unwrap();
    assert_eq!(cms.len(), 9);
    for (k, &(mean, max)) in cms.iter().enumerate() {
        assert!((mean - d).abs() < 1e-9, "CM {k}: mean {mean} vs {d}");
        assert!((max - d).abs() < 1e-9, "CM {k}: max {max} vs {d}");
    }
    assert!((deepest - d).abs() < 1e-9, "{deepest}");
    // Coulomb ground, 20 N/mm a corner: d = m g / (36 k) = 0.0879 mm; the inertial
    // mode starts in that balance and stays there (its contact damping holds it).
    let floor = TerrainSpec::default().build().unwrap();
    let d = mass * wormesh_core::GRAVITY / (36.0 * 2e4);
    let (cms, _) =
        common::resting(&floor, &EngineConfig::Inertial(Default::default()), 0.25).unwrap();
    for (k, &(mean, max)) in cms.iter().enumerate() {
        assert!((mean - d).abs() < 1e-3 * d, "CM {k}: mean {mean} vs {d}");
        assert!(
            max >= mean && (max - d).abs() < 1e-3 * d,
            "CM {k}: max {max} vs {d}"
        );
    }
}

#[test]
fn the_joint_level_engine_reports_every_cms_sinkage_at_rest() {
    // rapier's soft contacts are springs set from the terrain's stiffness per corner by
    // the natural frequency of the robot's weight over its CMs' 36 corners
    // (docs/simulation.md): at rest each CM sinks about m g / (36 k) = 0.0879 mm
    // (measured 0.070-0.076 mm: rapier's soft-contact solver is not that spring exactly;
    // the centre CM least).
    let floor = TerrainSpec::default().build().unwrap();
    let mass = 9.0 * 0.45 + 12.0 * 0.20;
    let d = mass * wormesh_core::GRAVITY / (36.0 * 2e4);
    let (cms, deepest) = common::resting(&floor, &EngineConfig::rapier(Drive::Servo), 0.5).unwrap();
    assert_eq!(cms.len(), 9);
    for (k, &(mean, max)) in cms.iter().enumerate() {
        assert!(
            mean > 0.75 * d && mean < 1.25 * d,
            "CM {k}: mean {mean} vs {d}"
        );
        assert!(
            max >= mean && max <= deepest,
            "CM {k}: max {max}, deepest {deepest}"
        );
    }
    let largest = cms.iter().map(|c| c.1).fold(0.0, f64::max);
    assert_eq!(largest, deepest, "the deepest contact is a CM's");
}
