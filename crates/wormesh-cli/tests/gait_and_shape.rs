//! `wormesh presets`, `wormesh gait show` and `wormesh shape` through the CLI.

mod common;
use common::*;

#[test]
fn presets_lists_every_paper_gait() {
    let dir = scratch("presets");
    let out = wormesh(&dir, &["presets"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for name in [
        "fig9a", "fig9d", "fig9e", "pedal", "table2", "table3", "table4",
    ] {
        assert!(
            text.lines().any(|l| l.starts_with(name)),
            "{name} missing:\n{text}"
        );
    }
}

#[test]
fn gait_show_prints_table_2_with_joint_and_motor_level() {
    let dir = scratch("show");
    let out = wormesh(&dir, &["gait", "show", "--gait", "table2"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let row = text
        .lines()
        .find(|l| l.contains("Mjx2"))
        .expect("a row for Mjx2");
    // A_v 0.24pi, i*beta = pi, Delta 0.25pi, A_h 0.12pi; 21.6 deg per joint; A_m = 4.8 * 43.2 deg.
    for want in ["0.24pi", "1pi", "0.25pi", "0.12pi", "21.60 deg", "207.36"] {
        assert!(row.contains(want), "{want} not in {row}");
    }
}

#[test]
fn every_preset_reports_a_closed_shape() {
    let dir = scratch("shape");
    for name in [
        "fig9a", "fig9d", "fig9e", "pedal", "table2", "table3", "table4",
    ] {
        let v = json(&dir, &["shape", "--gait", name, "--samples", "8", "--json"]);
        assert_eq!(v["closure_equations"], 24);
        assert!(num(&v, "residual_mm") < 1e-6, "{name}: {v}");
        assert_eq!(v["closed"], true, "{name}");
    }
}

#[test]
fn gait_targets_writes_joint_and_motor_angles() {
    let dir = scratch("targets");
    let out = wormesh(
        &dir,
        &[
            "gait",
            "targets",
            "--gait",
            "table2",
            "--samples",
            "16",
            "-o",
            "t.csv",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("t.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 6 * 6);
    assert!(header.contains(&"PX_11_deg") && header.contains(&"Mjx6_phi2_deg"));
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // t = 0: yaw of JM 1 = A_h sin(sigma) = 0.06 pi per joint = 10.8 deg.
    let yaw = header.iter().position(|h| *h == "YX_11_deg").unwrap();
    assert!((first[yaw] - 10.8).abs() < 1e-6, "{}", first[yaw]);
    assert_eq!(text.lines().count(), 17);
}

#[test]
fn robot_dry_run_prints_the_gait_frames_and_the_real_bus_needs_the_feature() {
    let dir = scratch("robot");
    let out = wormesh(
        &dir,
        &[
            "robot",
            "send-gait",
            "--gait",
            "table2",
            "--gait-version",
            "4",
            "--dry-run",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // The global frame and one per JM (12), candump style, decoded.
    assert_eq!(text.lines().count(), 13, "{text}");
    assert!(text.lines().next().unwrap().starts_with("080#04"), "{text}");
    assert!(text.contains("GaitJm { version: 4, jm: 11"));
    let out = wormesh(&dir, &["robot", "stop", "--dry-run"]);
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("010#00"));
    if !cfg!(feature = "socketcan") {
        let err = failure(&dir, &["robot", "start", "--interface", "can7"]);
        assert!(
            err.contains("can7") && err.contains("--features socketcan"),
            "{err}"
        );
    }
}
