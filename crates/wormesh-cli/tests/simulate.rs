//! `wormesh simulate` through the CLI: summary keys, outputs, determinism, errors, Ctrl-C.

mod common;
use common::*;

#[test]
fn json_has_predict_keys_and_engine_keys_and_writes_outputs() {
    let dir = scratch("sim-keys");
    let v = json(
        &dir,
        &["simulate", "--gait", "table3", "--cycles", "2", "--json"],
    );
    for key in MOTION_KEYS.iter().copied().chain([
        "engine",
        "sim_s",
        "wall_s",
        "slip",
        "per_cycle_displacement_mm",
    ]) {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["engine"], "shape");
    assert_eq!(num(&v, "sim_s"), 80.0);
    assert!(num(&v["per_cycle_displacement_mm"], "M22") > 0.0);
    assert!(num(&v, "v_x_mm_s") < 0.0 && num(&v, "v_y_mm_s") > 0.0);
    let out = dir.join("out/simulate/table3");
    assert_png_plot(&out.join("paths.png"));
    assert!(out.join("paths.svg").is_file());
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .starts_with("t_s,heading_deg,COM_x_mm"));
    assert_eq!(csv.lines().count(), 1 + 2 * 200 + 1);
}

#[test]
fn rapier_engine_writes_the_same_outputs_and_its_joint_figures() {
    let dir = scratch("sim-rapier");
    let v = json(
        &dir,
        &[
            "simulate", "--gait", "fig9a", "--engine", "rapier", "--cycles", "2", "--json",
        ],
    );
    for key in MOTION_KEYS.iter().copied().chain([
        "engine",
        "sim_s",
        "slip",
        "per_cycle_displacement_mm",
        "closure_residual_mm",
        "joint_tracking_rms_deg",
        "loop_gap_max_mm",
    ]) {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["engine"], "rapier");
    assert_eq!(v["drive"], "servo");
    assert_eq!(num(&v["engine_settings"], "substep_s"), 1.0 / 240.0);
    // Fig. 9a: towards -x and +y (sigma = 0.5 pi, beta = 1.5 pi), as the shape engine.
    assert!(
        num(&v, "v_x_mm_s") < 0.0 && num(&v, "v_y_mm_s") > 0.0,
        "{v}"
    );
    assert!(num(&v, "joint_tracking_rms_deg") < 0.5, "{v}");
    assert!(num(&v, "loop_gap_max_mm") < 1.0, "{v}");
    // Its own default folder beside the shape engine's.
    let out = dir.join("out/simulate/fig9a-rapier");
    assert_png_plot(&out.join("paths.png"));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    // 1/60 s steps: 240 per 4 s cycle.
    assert_eq!(csv.lines().count(), 1 + 2 * 240 + 1);
}

#[test]
fn firmware_drive_moves_table3_within_20_percent_of_the_servos() {
    let dir = scratch("sim-firmware");
    let run = |extra: &[&str]| {
        let mut a = vec!["simulate", "--gait", "table3", "--cycles", "3", "--json"];
        a.extend_from_slice(extra);
        json(&dir, &a)
    };
    let firmware = run(&["--engine", "rapier-firmware", "--out", "f"]);
    // The servos on the joint angles the mechanism makes of the same motor wave.
    let servo = run(&[
        "--engine",
        "rapier",
        "--set",
        "mechanism=ideal",
        "--out",
        "s",
    ]);
    assert_eq!(firmware["drive"], "firmware");
    let v = |j: &serde_json::Value| [num(j, "v_x_mm_s"), num(j, "v_y_mm_s")];
    let (f, s) = (v(&firmware), v(&servo));
    let gap = (f[0] - s[0]).hypot(f[1] - s[1]);
    assert!(gap < 0.2 * s[0].hypot(s[1]), "{f:?} vs {s:?}");
    assert!(num(&firmware, "joint_tracking_rms_deg") < 1.0, "{firmware}");
}

#[test]
fn two_runs_write_identical_csv() {
    let dir = scratch("sim-determinism");
    for out in ["a", "b"] {
        json(
            &dir,
            &[
                "simulate", "--gait", "table4", "--cycles", "2", "--json", "--out", out,
            ],
        );
    }
    let a = std::fs::read(dir.join("a/trajectory.csv")).unwrap();
    let b = std::fs::read(dir.join("b/trajectory.csv")).unwrap();
    assert!(a.len() > 1000);
    assert_eq!(a, b);
}

#[test]
fn table4_turns_and_its_larger_a_h_ends_travel_further() {
    let dir = scratch("sim-c5");
    let v = json(
        &dir,
        &["simulate", "--gait", "table4", "--cycles", "3", "--json"],
    );
    assert!(num(&v, "heading_deg_per_cycle").abs() > 1.0, "{v}");
    assert!(num(&v, "turning_radius_mm") > 0.0);
    assert!(
        num(&v, "first_ends_mm_per_cycle") > num(&v, "last_ends_mm_per_cycle"),
        "{v}"
    );
}

#[test]
fn inertial_mode_runs_the_fast_steering_gait() {
    let dir = scratch("sim-inertial");
    let v = json(
        &dir,
        &[
            "simulate",
            "--gait",
            "table4",
            "--engine",
            "shape-inertial",
            "--cycles",
            "2",
            "--json",
        ],
    );
    assert_eq!(v["engine"], "shape-inertial");
    assert!(num(&v, "heading_deg_per_cycle").abs() > 1.0, "{v}");
}

#[test]
fn bad_engine_dt_solver_and_terrain_are_errors() {
    let dir = scratch("sim-errors");
    let err = failure(&dir, &["simulate", "--gait", "fig9a", "--engine", "bullet"]);
    assert!(
        err.contains("bullet") && err.contains("shape-inertial") && err.contains("rapier-firmware"),
        "{err}"
    );
    let err = failure(&dir, &["simulate", "--gait", "fig9a", "--dt", "2"]);
    assert!(err.contains("dt") && err.contains("0.5000"), "{err}");
    let err = failure(
        &dir,
        &["simulate", "--gait", "fig9a", "--engine", "kinematics"],
    );
    assert!(err.contains("wormesh predict"), "{err}");
    let err = failure(&dir, &["simulate", "--gait", "fig9a", "--iterations", "4"]);
    assert!(err.contains("--engine rapier"), "{err}");
    let err = failure(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--engine",
            "rapier",
            "--substep",
            "0",
        ],
    );
    assert!(
        err.contains("substep") && err.contains("[1e-5, 1e-1] s"),
        "{err}"
    );
    std::fs::write(dir.join("t.toml"), "friction = nan\n").unwrap();
    let err = failure(
        &dir,
        &["simulate", "--gait", "fig9a", "--terrain", "t.toml"],
    );
    assert!(err.contains("friction") && err.contains("NaN"), "{err}");
}

#[test]
fn an_unstable_run_stops_with_a_message_and_keeps_its_trajectory() {
    let dir = scratch("sim-unstable");
    // Ground far too soft for the mesh: it sinks by more than half a CM.
    std::fs::write(dir.join("mud.toml"), "stiffness_n_per_mm = 0.01\n").unwrap();
    let err = failure(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--terrain",
            "mud.toml",
            "--out",
            "o",
        ],
    );
    assert!(
        err.contains("unstable") && err.contains("o/trajectory.csv"),
        "{err}"
    );
    assert!(!err.contains("NaN") && !err.contains("panicked"), "{err}");
    // The trajectory up to the failure: the header and the samples before it, each whole
    // and finite.
    let csv = std::fs::read_to_string(dir.join("o/trajectory.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(
        !rows.is_empty() && err.contains(&format!("({} samples)", rows.len())),
        "{err}\n{csv}"
    );
    let cols = csv.lines().next().unwrap().split(',').count();
    for row in rows {
        let values: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            values.len() == cols && values.iter().all(|v| v.is_finite()),
            "{row}"
        );
    }
    // The folder says the run failed, and holds no summary of an earlier run.
    let record = std::fs::read_to_string(dir.join("o/run.json")).unwrap();
    assert!(
        record.contains("\"failed\"") && record.contains("unstable"),
        "{record}"
    );
    assert!(!dir.join("o/summary.json").exists());
}

#[cfg(unix)]
/// Stops a long inertial run with `signal` after 2.5 s and checks what it kept.
fn a_signal_keeps_the_finished_rows(signal: &str) {
    use std::process::{Command, Stdio};
    let dir = scratch(&format!("sim-signal{signal}"));
    let child = Command::new(env!("CARGO_BIN_EXE_wormesh"))
        .args([
            "simulate",
            "--gait",
            "fig9a",
            "--engine",
            "shape-inertial",
            "--cycles",
            "1000",
            "--out",
            "o",
        ])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(2500));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    // The shells' code for a run stopped by SIGINT, finished results kept.
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let record = std::fs::read_to_string(dir.join("o/run.json")).unwrap();
    assert!(record.contains("\"interrupted\""), "{record}");
    let csv = std::fs::read_to_string(dir.join("o/trajectory.csv")).unwrap();
    assert!(csv.lines().count() > 100, "{} lines", csv.lines().count());
    // Every written row is complete.
    let cols = csv.lines().next().unwrap().split(',').count();
    assert!(csv.lines().all(|l| l.split(',').count() == cols));
}

#[cfg(unix)]
#[test]
fn ctrl_c_keeps_the_finished_rows() {
    a_signal_keeps_the_finished_rows("-INT");
}

#[cfg(unix)]
#[test]
fn sigterm_is_handled_like_ctrl_c() {
    // Regression: SIGTERM (a batch system's stop) killed the run without a summary.
    a_signal_keeps_the_finished_rows("-TERM");
}

#[test]
fn the_summary_records_each_cms_sinkage_and_the_terrain_with_its_mask() {
    let dir = scratch("sim-mask");
    let terrain = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/grippy-mask.toml"
    );
    let v = json(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--cycles",
            "1",
            "--terrain",
            terrain,
            "--json",
        ],
    );
    // Every CM by name; its mean at most its largest, the largest CM's the run's deepest
    // contact (fig9a sinks a corner CM deepest, not a JM box).
    let cms = v["sinkage_per_cm_mm"]
        .as_object()
        .expect("sinkage_per_cm_mm");
    assert_eq!(cms.len(), 9, "{cms:?}");
    let mut deepest: f64 = 0.0;
    for (name, c) in cms {
        let (mean, max) = (num(c, "mean"), num(c, "max"));
        assert!(mean > 0.0 && mean <= max, "{name}: {mean} {max}");
        deepest = deepest.max(max);
    }
    assert_eq!(deepest, num(&v, "max_sinkage_mm"));
    // The terrain: its kind, friction and the patch's mask (32 x 32 pixels of 25 mm, the
    // L of 12 x 20 + 12 x 8 = 336 white pixels).
    let t = &v["inputs"]["terrain"];
    assert_eq!(t["kind"], "flat");
    assert_eq!(num(t, "friction"), 0.3);
    let p = &t["patches"][0];
    assert!(
        p["mask"].as_str().unwrap().ends_with("grippy-mask.png"),
        "{p}"
    );
    assert_eq!(
        (num(p, "mask_pixels"), num(p, "mask_cell_m")),
        (336.0, 0.025)
    );
    assert_eq!(p["x_m"], serde_json::json!([-0.4, 0.4]));
}

#[test]
fn a_rapier_mesh_that_comes_apart_stops_with_a_message_and_keeps_its_trajectory() {
    // Half-second steps of one 0.1 s substep on a 1e5 N/mm undamped ground: the welds
    // let go (791 mm apart by the end) and the run used to finish with exit 0.
    let dir = scratch("rapier-torn");
    std::fs::write(
        dir.join("t.toml"),
        "stiffness_n_per_mm = 100000\ndamping_n_s_per_m = 0\n",
    )
    .unwrap();
    let err = failure(
        &dir,
        &[
            "simulate",
            "--gait",
            "table2",
            "--engine",
            "rapier",
            "--dt",
            "0.5",
            "--substep",
            "0.1",
            "--iterations",
            "1",
            "-t",
            "t.toml",
            "--cycles",
            "1",
            "--out",
            "o",
        ],
    );
    assert!(
        err.contains("came apart") && err.contains("mm apart"),
        "{err}"
    );
    assert!(err.contains("trajectory up to there"), "{err}");
    assert!(dir.join("o").join("trajectory.csv").is_file());
    assert!(!dir.join("o").join("summary.json").exists());
}

#[test]
fn a_one_cycle_rapier_run_reports_no_tracking_figure_rather_than_zero() {
    // Tracking is measured after the first cycle (the servos' ramp): a run of one cycle
    // reported 0.000 deg, a figure nothing had measured.
    let dir = scratch("rapier-one-cycle");
    let v = json(
        &dir,
        &[
            "simulate", "--gait", "fig9a", "--engine", "rapier", "--cycles", "1", "--json",
            "--out", "o",
        ],
    );
    assert!(v["joint_tracking_rms_deg"].is_null(), "{v}");
    assert!(v["joint_tracking_max_deg"].is_null(), "{v}");
    assert!(num(&v, "loop_gap_max_mm") > 0.0, "{v}");
}
