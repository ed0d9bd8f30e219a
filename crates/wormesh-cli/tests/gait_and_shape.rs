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
