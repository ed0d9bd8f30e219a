//! `wormesh goto`, `follow` and `control`: the JSON keys, negative coordinates, the
//! waypoint example, reruns, and bad input named before any work.

mod common;
use common::{assert_png_plot, failure, json, num, scratch, wormesh};

fn examples() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

#[test]
fn goto_a_negative_goal_reports_every_key_and_writes_its_files() {
    let dir = scratch("goto-negative");
    let s = json(&dir, &["goto", "-150", "0", "--json", "--out", "g"]);
    for key in [
        "reached",
        "final_error_mm",
        "cross_track_rms_mm",
        "cross_track_max_mm",
        "heading_rms_deg",
        "time_s",
        "mean_speed_mm_s",
        "gait_changes",
        "measured",
        "provenance",
    ] {
        assert!(s.get(key).is_some(), "`{key}` missing in {s}");
    }
    assert_eq!(s["reached"], true, "{s}");
    assert!(num(&s, "final_error_mm") <= 10.0, "{s}");
    assert!(
        s["heading_rms_deg"].is_null(),
        "goto without --heading leaves it free"
    );
    assert!(s["measured"]
        .as_str()
        .unwrap()
        .contains("once a gait cycle"));
    // The COM went towards -X_g: the last row of cycles.csv is near (-150, 0).
    let cycles = std::fs::read_to_string(dir.join("g/cycles.csv")).unwrap();
    let last: Vec<&str> = cycles.lines().last().unwrap().split(',').collect();
    let x: f64 = last[2].parse().unwrap();
    assert!((x + 150.0).abs() < 10.0, "{x}");
    assert_png_plot(&dir.join("g/path.png"));
    // The same run again is deterministic; another goal into the folder is refused.
    let again = json(&dir, &["goto", "-150", "0", "--json", "--out", "g"]);
    assert_eq!(again["final_error_mm"], s["final_error_mm"]);
    let e = failure(&dir, &["goto", "-100", "0", "--json", "--out", "g"]);
    assert!(e.contains("other settings") && e.contains("--force"), "{e}");
}

#[test]
fn follow_takes_the_waypoint_example_with_its_headings() {
    let dir = scratch("follow-waypoints");
    let file = examples().join("waypoints.toml");
    let s = json(
        &dir,
        &[
            "follow",
            "--path",
            file.to_str().unwrap(),
            "--json",
            "--out",
            "w",
        ],
    );
    assert_eq!(s["reached"], true, "{s}");
    assert_eq!(s["heading"], "waypoints");
    assert!(num(&s, "final_error_mm") <= 10.0, "{s}");
    assert!(num(&s, "final_heading_error_deg").abs() <= 3.5, "{s}");
    assert!((num(&s, "path_length_mm") - 700.0).abs() < 1e-6);
}

#[test]
fn bad_steering_input_names_the_field_before_any_work() {
    let dir = scratch("steer-errors");
    let path = dir.join("p.toml");
    std::fs::write(&path, "[[waypoint]]\nx_mm = 100\n").unwrap();
    let p = path.to_str().unwrap();
    for (args, needles) in [
        (vec!["follow", "--path", "spiral"], vec!["--path", "square"]),
        (vec!["follow", "--path", p], vec!["p.toml", "y_mm"]),
        (
            vec!["follow", "--path", "square", "--heading", "waypoints"],
            vec!["heading_deg"],
        ),
        (
            vec!["goto", "100", "0", "--controller", "magic"],
            vec!["--controller", "table:FILE"],
        ),
        (
            vec!["goto", "100", "0", "--controller", "table:nope.json"],
            vec!["nope.json"],
        ),
        (
            vec!["goto", "100", "0", "--max-cycles", "0"],
            vec!["--max-cycles", "1..=100000"],
        ),
        (
            vec!["goto", "100", "0", "--mocap-rate", "0"],
            vec!["--mocap-rate", "0.1"],
        ),
        (vec!["goto", "100", "0", "--blend", "2"], vec!["--blend"]),
        (vec!["goto", "NaN", "0"], vec!["X_MM"]),
        (vec!["goto", "1e9", "0"], vec!["X_MM", "1e6"]),
        (
            vec!["goto", "100", "0", "--heading", "1e300"],
            vec!["--heading", "360"],
        ),
        (
            vec!["goto", "100", "0", "--mocap-latency", "5"],
            vec!["--mocap-latency", "cycle"],
        ),
        (
            vec!["goto", "100", "0", "--mocap-rate", "1000"],
            vec!["--mocap-rate", "time step"],
        ),
        (
            vec!["goto", "100", "0", "--max-cycles", "100000"],
            vec!["--max-cycles", "cycles of"],
        ),
        (
            vec!["goto", "100", "0", "--formation", "wormesh2-prototype"],
            vec!["formation", "control table"],
        ),
        (
            vec!["goto", "100", "0", "--pose-timeout", "0.1"],
            vec!["--pose-timeout", "latency plus its sample interval"],
        ),
        (
            vec!["goto", "100", "0", "--pose-timeout", "inf"],
            vec!["--pose-timeout", "[0.05, 60]"],
        ),
        (
            vec!["goto", "100", "0", "--mocap-dropout", "-1"],
            vec!["--mocap-dropout", "[0, 1e6]"],
        ),
    ] {
        let out = wormesh(&dir, &args);
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        for n in needles {
            assert!(e.contains(n), "{args:?}: `{n}` not in {e}");
        }
    }
    // Nothing was claimed by the refused runs.
    assert!(!dir.join("out").exists());
}

#[test]
fn control_table_writes_a_table_that_follow_takes() {
    let dir = scratch("control-table");
    let out = wormesh(
        &dir,
        &[
            "control",
            "table",
            "--lattice",
            "coarse",
            "-o",
            "t.json",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let made: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 2 chain sets x 3 betas x 2 scales x (1 pedal + 2 sigmas x 3 gradients).
    assert_eq!(made["gaits"], 84);
    // An existing file is not replaced without --force.
    let e = failure(
        &dir,
        &["control", "table", "--lattice", "coarse", "-o", "t.json"],
    );
    assert!(e.contains("--force"), "{e}");
    let s = json(
        &dir,
        &[
            "goto",
            "0",
            "120",
            "--controller",
            "table:t.json",
            "--json",
            "--out",
            "c",
        ],
    );
    assert_eq!(s["reached"], true, "{s}");
    assert_eq!(s["controller"], "table:t.json");
}

#[test]
fn goto_with_the_pose_feedback_gone_silent_ends_in_the_safe_state_with_an_error() {
    let dir = scratch("goto-silent");
    let out = wormesh(
        &dir,
        &[
            "goto",
            "300",
            "0",
            "--mocap-dropout",
            "6",
            "--json",
            "--out",
            "g",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("safe state") && err.contains("results so far kept"),
        "{err}"
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the summary");
    assert!(
        s["halted"].as_str().unwrap().contains("--pose-timeout 1 s"),
        "{s}"
    );
    assert_eq!(s["reached"], false);
    assert!(num(&s, "halt_drift_mm") < 1e-6, "{s}");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("g/run.json")).unwrap()).unwrap();
    assert_eq!(run["status"], "failed", "{run}");
}
