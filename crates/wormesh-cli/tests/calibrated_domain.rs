//! Regression tests of issue 13's "the calibrated model is used far outside its data with
//! no warning": `wormesh predict --model` warns on stderr, naming the parameter, its value
//! and the fitted range, when the gait is outside the model's domain; `--strict` refuses;
//! a model file without a domain warns that its domain is unknown.

mod common;
use common::{failure, json, scratch, wormesh};
use std::path::Path;

/// A model file (polynomial features, zero coefficients) with a domain: A_v
/// 0.015-0.26 pi, yaw 0-0.26 pi per JM, beta over a turn in 24 steps, both sigmas.
fn model_with_domain(dir: &Path) {
    let betas: Vec<f64> = (0..24)
        .map(|k| std::f64::consts::TAU * k as f64 / 24.0)
        .collect();
    let pi = std::f64::consts::PI;
    let model = serde_json::json!({
        "source": "test",
        "features": {"kind": "polynomial"},
        "f1": vec![0.0; 35],
        "f2": vec![0.0; 24],
        "held_out_mean_error": null,
        "held_out_max_error": null,
        "domain": {
            "a_v": [0.015 * pi, 0.26 * pi],
            "yaw": [0.0, 0.26 * pi],
            "betas": betas,
            "sigmas": [0.5 * pi, 1.5 * pi],
            "jms_per_chain": 2,
            "formation": "IMC 3x3",
            "engine": "shape engine, quasi-static",
            "w": 0.05 * pi,
            "rate_independent": true,
        },
    });
    std::fs::write(dir.join("m.json"), model.to_string()).unwrap();
    // The same coefficients in a file from before domains were recorded.
    let old = serde_json::json!({
        "source": "old",
        "f1": vec![0.0; 35],
        "f2": vec![0.0; 24],
    });
    std::fs::write(dir.join("old.json"), old.to_string()).unwrap();
}

fn stderr(dir: &std::path::PathBuf, args: &[&str]) -> String {
    let out = wormesh(dir, args);
    assert!(
        out.status.success(),
        "wormesh {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn predict_model_warns_when_the_gait_is_outside_the_model_domain() {
    let dir = scratch("domain-warn");
    model_with_domain(&dir);
    // Inside: no warning.
    for gait in ["fig9a", "table3", "table4"] {
        let err = stderr(&dir, &["predict", "--gait", gait, "--model", "m.json"]);
        assert!(!err.contains("warning"), "{gait}: {err}");
    }
    // Outside: the parameter, its value and the range.
    let err = stderr(
        &dir,
        &[
            "predict",
            "--gait",
            "table3",
            "--set",
            "A_v=0.3pi",
            "--model",
            "m.json",
            "--out",
            "big",
        ],
    );
    assert!(
        err.contains("warning")
            && err.contains("A_v of Mjx1")
            && err.contains("0.3pi per JM")
            && err.contains("0.015pi-0.26pi"),
        "{err}"
    );
    let err = stderr(
        &dir,
        &[
            "predict",
            "--gait",
            "fig9a",
            "--set",
            "sigma=0.3pi",
            "--model",
            "m.json",
            "--out",
            "sigma",
        ],
    );
    assert!(
        err.contains("sigma = 0.3pi") && err.contains("0.5pi, 1.5pi"),
        "{err}"
    );
    // The prediction is still made and written.
    let v = json(
        &dir,
        &[
            "predict",
            "--gait",
            "table3",
            "--set",
            "A_v=0.3pi",
            "--model",
            "m.json",
            "--out",
            "big",
            "--json",
        ],
    );
    assert!(v["motion"].is_object() || v["v_x_mm_s"].is_number(), "{v}");
}

#[test]
fn predict_model_strict_refuses_a_gait_outside_the_model_domain() {
    let dir = scratch("domain-strict");
    model_with_domain(&dir);
    let err = failure(
        &dir,
        &[
            "predict",
            "--gait",
            "table3",
            "--set",
            "A_h=0.3pi",
            "--model",
            "m.json",
            "--strict",
        ],
    );
    assert!(
        err.contains("error")
            && err.contains("|A_h sin(sigma)|")
            && err.contains("0.3pi per JM")
            && err.contains("0-0.26pi")
            && err.contains("--strict"),
        "{err}"
    );
    // Inside the domain --strict changes nothing.
    let v = json(
        &dir,
        &[
            "predict", "--gait", "table3", "--model", "m.json", "--strict", "--json",
        ],
    );
    assert!(
        v["model"].as_str().unwrap().starts_with("calibrated"),
        "{v}"
    );
    // --strict needs a model.
    let err = failure(&dir, &["predict", "--gait", "table3", "--strict"]);
    assert!(err.contains("--model"), "{err}");
}

#[test]
fn predict_model_without_a_domain_warns_that_it_is_unknown() {
    let dir = scratch("domain-unknown");
    model_with_domain(&dir);
    let err = stderr(
        &dir,
        &["predict", "--gait", "table3", "--model", "old.json"],
    );
    assert!(
        err.contains("warning") && err.contains("records no domain"),
        "{err}"
    );
    let err = failure(
        &dir,
        &[
            "predict", "--gait", "table3", "--model", "old.json", "--strict", "--out", "s",
        ],
    );
    assert!(err.contains("records no domain"), "{err}");
}

/// The test model of [`model_with_domain`] with `edit` applied, written to `name`.
fn edited_model(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) {
    let text = std::fs::read_to_string(dir.join("m.json")).unwrap();
    let mut model: serde_json::Value = serde_json::from_str(&text).unwrap();
    edit(&mut model);
    std::fs::write(dir.join(name), model.to_string()).unwrap();
}

#[test]
fn a_model_that_predicts_an_unphysical_velocity_is_refused_and_writes_nothing() {
    // Was: exit 0, `v_y -inf mm/s` printed and -inf in trajectory.csv (coefficients
    // 1e308), or 1e202 mm/s written as a number (coefficients 1e200).
    let dir = scratch("domain-inf");
    model_with_domain(&dir);
    edited_model(&dir, "huge.json", |m| {
        m["f1"] = serde_json::json!(vec![1e308; 35])
    });
    let err = failure(
        &dir,
        &[
            "predict",
            "--gait",
            "fig9a",
            "--model",
            "huge.json",
            "--out",
            "inf",
        ],
    );
    assert!(err.contains("beyond any physical range"), "{err}");
    assert!(!dir.join("inf/trajectory.csv").exists());
    assert!(!dir.join("inf/summary.json").exists());
}

#[test]
fn a_model_with_a_corrupt_domain_is_refused_naming_the_field() {
    // Was: a nonsense range in the warning (min above max), or --strict passing a gait
    // whose sigma the model never ran (empty sigmas).
    let dir = scratch("domain-corrupt");
    model_with_domain(&dir);
    let cases: [(&str, &str, serde_json::Value); 4] = [
        ("minmax.json", "a_v", serde_json::json!([0.8, 0.04])),
        ("sigmas.json", "sigmas", serde_json::json!([])),
        ("betas.json", "betas", serde_json::json!([1e308, -1e308])),
        ("w.json", "w", serde_json::json!(-1.0)),
    ];
    for (file, field, value) in cases {
        edited_model(&dir, file, |m| m["domain"][field] = value);
        let err = failure(
            &dir,
            &["predict", "--gait", "fig9a", "--model", file, "--strict"],
        );
        assert!(err.contains(&format!("`domain.{field}`")), "{file}: {err}");
    }
}

#[test]
fn a_predict_rerun_with_another_model_is_refused() {
    // Was: the same folder silently overwritten with the other model's results.
    let dir = scratch("domain-rerun");
    model_with_domain(&dir);
    edited_model(&dir, "other.json", |m| {
        m["f2"] = serde_json::json!(vec![1e-3; 24])
    });
    let args = |model: &'static str| {
        [
            "predict", "--gait", "fig9a", "--model", model, "--out", "run",
        ]
    };
    let out = wormesh(&dir, &args("m.json"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = wormesh(&dir, &args("m.json"));
    assert!(
        out.status.success(),
        "the same rerun: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let err = failure(&dir, &args("other.json"));
    assert!(err.contains("model") && err.contains("--force"), "{err}");
}

#[test]
fn calibrate_model_checks_engine_settings_and_output_before_claiming_the_folder() {
    // Was: a bad --substep wrote a failed run.json first, so the corrected command was
    // refused as "other settings"; `-o DIR/` claimed DIR's parent, and `-o` naming a
    // folder failed only after the whole fit.
    let dir = scratch("calibrate-early");
    let err = failure(
        &dir,
        &[
            "calibrate",
            "model",
            "--grid",
            "reduced",
            "--random-gaits",
            "0",
            "--engine",
            "rapier",
            "--substep",
            "0",
            "-o",
            "z/m.json",
        ],
    );
    assert!(err.contains("substep"), "{err}");
    assert!(!dir.join("z").exists(), "a folder was claimed");
    std::fs::create_dir_all(dir.join("a/b")).unwrap();
    for output in ["a/b", "a/b/"] {
        let err = failure(
            &dir,
            &[
                "calibrate",
                "model",
                "--grid",
                "reduced",
                "--random-gaits",
                "0",
                "-o",
                output,
            ],
        );
        assert!(
            err.contains("--output") && err.contains("not a folder"),
            "{output}: {err}"
        );
    }
    assert!(!dir.join("a/run.json").exists() && !dir.join("a/b/run.json").exists());
}
