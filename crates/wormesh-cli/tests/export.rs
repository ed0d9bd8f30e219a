//! `wormesh export`: MJCF structure and URDF (read back with the urdf-rs crate).

mod common;
use common::*;

#[test]
fn urdf_of_a_single_chain_loads_with_urdf_rs() {
    let dir = scratch("urdf");
    std::fs::write(dir.join("chain.toml"), "rows = 1\ncolumns = 3\n").unwrap();
    let out = wormesh(
        &dir,
        &[
            "export",
            "urdf",
            "--formation",
            "chain.toml",
            "-o",
            "chain.urdf",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let robot = urdf_rs::read_file(dir.join("chain.urdf")).expect("a valid URDF");
    // 2 JMs x (pitch, yaw, roll) x 2 ends.
    assert_eq!(robot.joints.len(), 12);
    assert_eq!(robot.links.len(), 3 + 2 * 5);
    for name in ["PX_11", "PX_12", "YX_21", "RX_22"] {
        assert!(
            robot.joints.iter().any(|j| j.name == name),
            "{name} missing"
        );
    }
    // Every link but the root is a child exactly once: a tree.
    let mut children: Vec<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    children.sort_unstable();
    children.dedup();
    assert_eq!(children.len(), robot.links.len() - 1);
}

#[test]
fn urdf_of_a_looped_mesh_is_a_clear_error() {
    let dir = scratch("urdf-loop");
    let err = failure(&dir, &["export", "urdf", "-o", "imc.urdf"]);
    assert!(err.contains("closed loop") && err.contains("mjcf"), "{err}");
    assert!(!dir.join("imc.urdf").exists());
}

#[test]
fn mjcf_has_every_joint_actuator_and_loop_weld() {
    let dir = scratch("mjcf");
    let out = wormesh(
        &dir,
        &["export", "mjcf", "--gait", "fig9a", "-o", "imc.xml"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let xml = std::fs::read_to_string(dir.join("imc.xml")).unwrap();
    assert_eq!(xml.matches("<joint name=").count(), 12 * 6);
    assert_eq!(xml.matches("<position ").count(), 12 * 4);
    assert_eq!(xml.matches("<weld ").count(), 4, "4 independent loops");
    assert_eq!(xml.matches("<freejoint").count(), 1);
    // The inactive X JMs hold yaw softly (0.5 N m/rad), the active ones servo at 30.
    assert!(xml.contains(r#"<position name="YX_11" joint="YX_11" kp="0.5""#));
    assert!(xml.contains(r#"<position name="YY_11" joint="YY_11" kp="30""#));
    let csv = std::fs::read_to_string(dir.join("imc.targets.csv")).unwrap();
    assert_eq!(csv.lines().count(), 201);
    assert_eq!(csv.lines().next().unwrap().split(',').count(), 1 + 48);
}

#[test]
fn mjcf_on_a_slope_takes_the_slopes_gravity() {
    let dir = scratch("mjcf-slope");
    let slope = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/slope.toml");
    let out = wormesh(
        &dir,
        &[
            "export",
            "mjcf",
            "--terrain",
            slope.to_str().unwrap(),
            "-o",
            "m.xml",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let xml = std::fs::read_to_string(dir.join("m.xml")).unwrap();
    // 5 degrees rising towards +Y_g: g sin 5 = 0.855 m/s^2 towards -Y_g.
    let option = xml.lines().find(|l| l.contains("<option ")).unwrap();
    assert!(option.contains(r#"gravity="0 -0.85"#), "{option}");
}
