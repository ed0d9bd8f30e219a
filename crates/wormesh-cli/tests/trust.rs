//! Results that never pass for other results: every output folder says what made it, a
//! rerun with other settings never overwrites it silently, names never leave `--out`,
//! work is bounded before it starts, a closed standard output ends the program quietly.

mod common;
use common::*;

#[test]
fn runs_with_overrides_write_their_own_folder_and_summary_names_them() {
    // Regression: `--set sigma=1.5pi` wrote into out/simulate/table4 again, and its
    // summary still said "gait": "table4".
    let dir = scratch("trust-overrides");
    let plain = json(
        &dir,
        &["simulate", "--gait", "fig9a", "--cycles", "1", "--json"],
    );
    let flipped = json(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--set",
            "sigma=1.5pi",
            "--cycles",
            "1",
            "--json",
        ],
    );
    assert_eq!(plain["gait"], "fig9a");
    assert_eq!(flipped["gait"], "fig9a (sigma=1.5pi)");
    assert!(dir.join("out/simulate/fig9a/summary.json").is_file());
    assert!(dir
        .join("out/simulate/fig9a_sigma=1.5pi/summary.json")
        .is_file());
    // The summary records the resolved values and what made it.
    let sigma = num(&flipped["inputs"]["gait"], "sigma_rad");
    assert!(
        (sigma - 1.5 * std::f64::consts::PI).abs() < 1e-12,
        "{sigma}"
    );
    let command = flipped["provenance"]["command"].as_array().unwrap();
    assert!(command.iter().any(|a| a == "sigma=1.5pi"), "{command:?}");
    assert!(flipped["provenance"]["wormesh"].is_string());
    // The banner prints the resolved values, not the preset's description.
    let out = wormesh(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--set",
            "A_h=pi/30",
            "--cycles",
            "1",
            "--out",
            "b",
        ],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("A_h pi/30") && !text.contains("A_h = pi/60"),
        "{text}"
    );
}

#[test]
fn a_rerun_with_other_settings_does_not_overwrite_silently() {
    let dir = scratch("trust-rerun");
    let args = [
        "simulate", "--gait", "pedal", "--cycles", "1", "--out", "o", "--json",
    ];
    let first = json(&dir, &args);
    let again = json(&dir, &args);
    assert_eq!(first["v_y_mm_s"], again["v_y_mm_s"]);
    let err = failure(
        &dir,
        &["simulate", "--gait", "pedal", "--cycles", "2", "--out", "o"],
    );
    assert!(
        err.contains("run.cycles") && err.contains("--force"),
        "{err}"
    );
    let err = failure(&dir, &["predict", "--gait", "pedal", "--out", "o"]);
    assert!(err.contains("wormesh simulate"), "{err}");
    let forced = json(
        &dir,
        &[
            "simulate", "--gait", "pedal", "--cycles", "2", "--out", "o", "--force", "--json",
        ],
    );
    assert_eq!(num(&forced, "sim_s"), 8.0);
}

#[test]
fn a_gait_name_never_becomes_a_path_outside_out() {
    let dir = scratch("trust-names");
    std::fs::write(
        dir.join("g.toml"),
        "preset = \"fig9a\"\nname = \"../../x\\ny\"\n",
    )
    .unwrap();
    json(&dir, &["predict", "--gait", "g.toml", "--json"]);
    assert!(dir.join("out/predict/x_y/summary.json").is_file());
    assert!(!dir.join("../x").exists() && !dir.parent().unwrap().join("x").exists());
    std::fs::write(
        dir.join("h.toml"),
        "preset = \"fig9a\"\nname = \"/tmp/abs\"\n",
    )
    .unwrap();
    json(&dir, &["predict", "--gait", "h.toml", "--json"]);
    assert!(dir.join("out/predict/tmp_abs").is_dir());
}

#[test]
fn work_is_bounded_before_it_starts() {
    let dir = scratch("trust-bounds");
    // --dt 1e-9 once wrote trajectory.csv at 10 MB/s; 1e-300 never ended.
    for dt in ["1e-9", "1e-300"] {
        let err = failure(&dir, &["simulate", "--gait", "fig9a", "--dt", dt]);
        assert!(err.contains("dt") && err.contains("allowed"), "{dt}: {err}");
    }
    assert!(!dir.join("out").exists());
    let err = failure(
        &dir,
        &[
            "simulate",
            "--gait",
            "fig9a",
            "--cycles",
            "3",
            "--skip-cycles",
            "3",
        ],
    );
    assert!(
        err.contains("--skip-cycles") && err.contains("fewer than"),
        "{err}"
    );
    let err = failure(
        &dir,
        &[
            "predict",
            "--gait",
            "fig9a",
            "--cycles",
            "1e6",
            "--samples-per-cycle",
            "1000",
        ],
    );
    assert!(err.contains("trajectory samples"), "{err}");
    let err = failure(&dir, &["calibrate", "prototype", "--evaluations", "0"]);
    assert!(err.contains("--evaluations"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_closed_standard_output_ends_quietly_and_a_full_disk_is_an_error() {
    use std::process::{Command, Stdio};
    let dir = scratch("trust-pipe");
    // `| head -1`: the reader stops after one line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_wormesh"))
        .args(["gait", "show", "table4"])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    if std::path::Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_wormesh"))
            .args(["presets"])
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains("standard output") && !err.contains("panicked"),
            "{err}"
        );
    }
}

#[test]
fn every_command_speaks_json_and_takes_the_gait_as_a_positional() {
    let dir = scratch("trust-json");
    let v = json(&dir, &["presets", "--json"]);
    assert_eq!(v.as_array().unwrap().len(), 7);
    let v = json(&dir, &["gait", "show", "table4", "--json"]);
    assert_eq!(v["name"], "table4");
    assert_eq!(v["jms"].as_array().unwrap().len(), 6);
    std::fs::write(dir.join("chain.toml"), "rows = 1\ncolumns = 3\n").unwrap();
    let v = json(
        &dir,
        &[
            "export",
            "urdf",
            "-f",
            "chain.toml",
            "-o",
            "c.urdf",
            "--json",
        ],
    );
    assert_eq!(v["urdf"], "c.urdf");
    let out = wormesh(
        &dir,
        &["gait", "targets", "table2", "--samples", "4", "-o", "-"],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.starts_with("t_s,") && text.lines().count() == 5,
        "{text}"
    );
    let out = wormesh(&dir, &["robot", "monitor", "--dry-run", "--seconds", "1"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("would listen on can0"));
}

#[test]
fn reproduce_strict_fails_when_a_claim_is_not_held() {
    let dir = scratch("trust-strict");
    let out = wormesh(
        &dir,
        &[
            "reproduce",
            "--engine",
            "shape",
            "--strict",
            "--json",
            "--out",
            "r",
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let not_held: Vec<&str> = v["claims"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["held"] == false)
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    // C6 and C7 are not reached by the default engine (docs/simulation.md).
    assert!(!not_held.is_empty());
    assert!(
        !out.status.success() && err.contains("claims not held"),
        "{err}"
    );
}

#[test]
fn a_formation_too_large_for_the_shape_solver_is_refused_up_front() {
    // Regression: an 8x8 mesh was accepted and `shape` ran for minutes (64x64: 13.9 GB).
    let dir = scratch("trust-size");
    std::fs::write(dir.join("big.toml"), "rows = 8\ncolumns = 8\n").unwrap();
    for cmd in ["shape", "simulate"] {
        let err = failure(&dir, &[cmd, "--gait", "fig9a", "--formation", "big.toml"]);
        assert!(
            err.contains("64 CMs") && err.contains("at most 36"),
            "{cmd}: {err}"
        );
    }
    // The kinematic model takes it.
    json(
        &dir,
        &[
            "predict",
            "--gait",
            "fig9a",
            "--formation",
            "big.toml",
            "--json",
        ],
    );
}
