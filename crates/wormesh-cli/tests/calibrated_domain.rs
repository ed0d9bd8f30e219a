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
