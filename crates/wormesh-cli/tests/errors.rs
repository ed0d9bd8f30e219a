//! Bad input: a clear message naming the field and the value, and a non-zero exit.

mod common;
use common::*;

fn predict_fails(test: &str, files: &[(&str, &str)], args: &[&str], wants: &[&str]) {
    let dir = scratch(test);
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    let mut all = vec!["predict"];
    all.extend_from_slice(args);
    let err = failure(&dir, &all);
    for want in wants {
        assert!(err.contains(want), "`{want}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn malformed_gait_toml() {
    predict_fails(
        "toml",
        &[("g.toml", "beta = = 1\n")],
        &["--gait", "g.toml"],
        &["malformed TOML", "g.toml"],
    );
}

#[test]
fn unknown_gait_field() {
    predict_fails(
        "field",
        &[("g.toml", "preset = \"fig9a\"\nbeeta = 1\n")],
        &["--gait", "g.toml"],
        &["beeta"],
    );
}

#[test]
fn nan_in_a_gait_and_in_a_formation() {
    predict_fails(
        "nan-gait",
        &[],
        &["--gait", "fig9a", "--set", "beta=nan"],
        &["beta", "nan"],
    );
    predict_fails(
        "nan-gait-file",
        &[("g.toml", "preset = \"fig9a\"\nsigma = nan\n")],
        &["--gait", "g.toml"],
        &["sigma", "NaN"],
    );
    predict_fails(
        "nan-formation",
        &[("f.toml", "cm_size_mm = nan\n")],
        &["--gait", "fig9a", "--formation", "f.toml"],
        &["cm_size_mm", "NaN", "allowed"],
    );
}

#[test]
fn unknown_preset_jm_and_parameter_names() {
    predict_fails("preset", &[], &["--gait", "fig10"], &["fig10", "fig9a"]);
    predict_fails(
        "jm",
        &[],
        &["--gait", "fig9a", "--set", "Mjx9.A_h=0.1"],
        &["Mjx9", "Mjy1"],
    );
    predict_fails(
        "param",
        &[],
        &["--gait", "fig9a", "--set", "gamma=0.1"],
        &["gamma", "A_h"],
    );
    predict_fails(
        "file-preset",
        &[("g.toml", "preset = \"tabel2\"\n")],
        &["--gait", "g.toml"],
        &["tabel2", "table2"],
    );
}

#[test]
fn amplitude_beyond_the_joint_limit() {
    predict_fails(
        "limit",
        &[],
        &["--gait", "table3", "--set", "A_v=0.8pi"],
        &["A_v", "0.8pi", "72.00 deg per joint", "60.0 deg"],
    );
    predict_fails(
        "delta",
        &[],
        &["--gait", "table2", "--set", "Delta=0.75pi"],
        &["Delta", "0.75pi", "[0, 0.5pi]"],
    );
}

#[test]
fn disconnected_formation() {
    predict_fails(
        "disconnected",
        &[("f.toml", "layout = \"\"\"\n##.\n...\n.##\n\"\"\"\n")],
        &["--gait", "fig9a", "--formation", "f.toml"],
        &["not connected", "M32", "M11"],
    );
}

#[test]
fn bad_cycles_are_rejected() {
    predict_fails(
        "cycles",
        &[],
        &["--gait", "fig9a", "--cycles", "NaN"],
        &["--cycles", "NaN"],
    );
    predict_fails(
        "cycles0",
        &[],
        &["--gait", "fig9a", "--cycles", "0"],
        &["--cycles", "0"],
    );
}

#[test]
fn an_angle_with_a_space_inside_a_number_is_refused_not_joined() {
    // `0.0 5` was read as 0.05.
    predict_fails(
        "spaced",
        &[],
        &["--gait", "fig9a", "--set", "A_h=0.0 5"],
        &["--set A_h", "0.0 5"],
    );
}

#[test]
fn export_mjcf_refuses_overrides_without_a_gait() {
    // `--set` without `--gait` was ignored, and the model written.
    let dir = scratch("export-set");
    let err = failure(&dir, &["export", "mjcf", "--set", "A_h=1", "-o", "m.xml"]);
    assert!(err.contains("--gait"), "{err}");
    assert!(!dir.join("m.xml").exists());
}

#[test]
fn a_thread_count_rayon_cannot_use_is_refused_before_any_work() {
    // rayon ignored `abc` and `-1` (one thread per core) and panicked on 99999999.
    let dir = scratch("threads");
    for value in ["abc", "-1", "99999999", "1e3"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_wormesh"))
            .args(["predict", "--gait", "fig9a", "--json"])
            .env("RAYON_NUM_THREADS", value)
            .current_dir(&dir)
            .output()
            .expect("run wormesh");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{value}: {err}");
        assert!(
            err.contains("RAYON_NUM_THREADS") && err.contains(value),
            "{err}"
        );
        assert!(out.stdout.is_empty(), "{value}");
    }
}

#[test]
fn a_file_output_that_exists_is_replaced_only_with_force() {
    // `export mjcf`, `export urdf`, `gait targets` and `calibrate prototype` replaced a
    // user's file silently.
    let dir = scratch("exists");
    std::fs::write(dir.join("chain.toml"), "rows = 1\ncolumns = 3\n").unwrap();
    for (file, args) in [
        ("m.xml", &["export", "mjcf"][..]),
        ("c.urdf", &["export", "urdf", "-f", "chain.toml"][..]),
        ("t.csv", &["gait", "targets", "table2"][..]),
        (
            "p.toml",
            &["calibrate", "prototype", "--evaluations", "1"][..],
        ),
    ] {
        std::fs::write(dir.join(file), "precious\n").unwrap();
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["-o", file]);
        let err = failure(&dir, &a);
        assert!(err.contains(file) && err.contains("--force"), "{err}");
        assert_eq!(
            std::fs::read_to_string(dir.join(file)).unwrap(),
            "precious\n"
        );
        if file != "p.toml" {
            a.push("--force");
            let out = wormesh(&dir, &a);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert_ne!(
                std::fs::read_to_string(dir.join(file)).unwrap(),
                "precious\n"
            );
        }
    }
}
