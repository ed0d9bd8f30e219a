//! `wormesh predict` through the CLI: its JSON keys and figures, calibrated models.

mod common;
use common::*;

#[test]
fn json_has_the_documented_keys() {
    let dir = scratch("keys");
    let v = json(&dir, &["predict", "--gait", "fig9a", "--json"]);
    for key in MOTION_KEYS {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert!(
        v["turning_radius_mm"].is_null(),
        "fig9a is straight in the kinematic model"
    );
    assert_eq!(num(&v, "period_s"), 4.0);
    assert!(dir.join("out/predict/fig9a/trajectory.csv").is_file());
}

#[test]
fn c5_table4_turns_and_the_larger_a_h_side_travels_further() {
    let dir = scratch("c5");
    let v = json(&dir, &["predict", "--gait", "table4", "--json"]);
    assert!(num(&v, "omega_deg_s").abs() > 0.0);
    assert!(num(&v, "turning_radius_mm") > 0.0);
    // First JMs carry A_h = 0.192 pi, second 0.048 pi: first ends travel further.
    assert!(num(&v, "first_ends_mm_per_cycle") > num(&v, "last_ends_mm_per_cycle"));
    // The turning rate grows with the A_h difference.
    let w = json(
        &dir,
        &[
            "predict",
            "--gait",
            "table4",
            "--set",
            "Delta2=0.2pi",
            "--json",
        ],
    );
    assert!(num(&w, "omega_deg_s").abs() < num(&v, "omega_deg_s").abs());
}

#[test]
fn c2_table2_moves_only_across_the_chains() {
    let dir = scratch("c2");
    let v = json(&dir, &["predict", "--gait", "table2", "--json"]);
    assert_eq!(num(&v, "v_y_mm_s"), 0.0);
    assert!(num(&v, "v_x_mm_s") < 0.0);
}

#[test]
fn c1_pedal_moves_only_along_the_chains() {
    let dir = scratch("c1");
    let v = json(&dir, &["predict", "--gait", "pedal", "--json"]);
    assert_eq!(num(&v, "v_x_mm_s"), 0.0);
    assert!(num(&v, "v_y_mm_s") > 0.0);
}

#[test]
fn c3_flipping_sigma_in_a_gait_file_flips_v_x() {
    let dir = scratch("c3");
    std::fs::write(
        dir.join("flipped.toml"),
        "preset = \"table3\"\nsigma = \"1.5pi\"\n",
    )
    .unwrap();
    let a = json(&dir, &["predict", "--gait", "table3", "--json"]);
    let b = json(&dir, &["predict", "--gait", "flipped.toml", "--json"]);
    assert!(num(&a, "v_x_mm_s") != 0.0);
    assert_eq!(num(&a, "v_x_mm_s"), -num(&b, "v_x_mm_s"));
    assert_eq!(num(&a, "v_y_mm_s"), num(&b, "v_y_mm_s"));
}

#[test]
fn set_overrides_angles_with_pi_expressions() {
    let dir = scratch("set");
    let a = json(
        &dir,
        &["predict", "--gait", "fig9a", "--set", "beta=pi", "--json"],
    );
    assert_eq!(num(&a, "v_y_mm_s"), 0.0);
    let b = json(
        &dir,
        &["predict", "--gait", "fig9a", "--set", "A_h=pi/30", "--json"],
    );
    let c = json(&dir, &["predict", "--gait", "fig9a", "--json"]);
    assert!((num(&b, "v_x_mm_s") - 2.0 * num(&c, "v_x_mm_s")).abs() < 1e-12);
}

#[test]
fn two_runs_write_identical_trajectories() {
    let dir = scratch("determinism");
    for out in ["a", "b"] {
        json(
            &dir,
            &["predict", "--gait", "table4", "--json", "--out", out],
        );
    }
    let a = std::fs::read(dir.join("a/trajectory.csv")).unwrap();
    let b = std::fs::read(dir.join("b/trajectory.csv")).unwrap();
    assert!(!a.is_empty());
    assert_eq!(a, b);
}

#[test]
fn other_formations_predict_too() {
    let dir = scratch("formations");
    std::fs::write(dir.join("2x4.toml"), "rows = 2\ncolumns = 4\n").unwrap();
    std::fs::write(
        dir.join("plus.toml"),
        "layout = \"\"\"\n.#.\n###\n.#.\n\"\"\"\n",
    )
    .unwrap();
    let v = json(
        &dir,
        &[
            "predict",
            "--gait",
            "table3",
            "--formation",
            "2x4.toml",
            "--json",
        ],
    );
    assert!(num(&v, "v_x_mm_s") < 0.0 && num(&v, "v_y_mm_s") > 0.0);
    let v = json(
        &dir,
        &[
            "predict",
            "--gait",
            "fig9e",
            "--formation",
            "plus.toml",
            "--json",
        ],
    );
    assert_eq!(num(&v, "v_y_mm_s"), 0.0);
}
