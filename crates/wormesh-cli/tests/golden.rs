//! The JSON summaries of every preset on every engine and drive, recorded before the
//! library restructure (tests/golden/, made by the CLI of commit dc452d7 with the
//! commands below): the same numbers now, to a relative 1e-9 (and an absolute 1e-7 in the
//! summary's units, for values that are zero but for solver noise). A change of an
//! engine's physics or solvers re-records them on purpose (and says why in its commit):
//! the quasi-static stance's warm start and formulation were re-recorded with changes
//! below 1e-8 relative, the inertial mode's (whose first stance comes from the same
//! solver) below 3e-6. When the default quasi-static mode took the body's momentum
//! (2026-12-20), the files of before became the slow limit's (`*-shape-slow.json`,
//! unchanged) and `*-shape.json` were recorded anew by that commit's CLI. The rapier
//! files' `joint_tracking_*_deg` became null (2026-12-21): their one cycle is the servos'
//! ramp, in which nothing is measured, and the 0.0 recorded was no measurement.

mod common;
use common::*;

const PRESETS: [&str; 7] = [
    "fig9a", "fig9d", "fig9e", "pedal", "table2", "table3", "table4",
];

/// The command of a golden file's source.
fn command(preset: &str, source: &str) -> Vec<String> {
    let mut a: Vec<String> = match source {
        "kinematics" => vec!["predict", "--gait", preset, "--cycles", "2"],
        engine => vec![
            "simulate",
            "--gait",
            preset,
            "--engine",
            engine,
            "--cycles",
            "1",
            "--skip-cycles",
            "0",
        ],
    }
    .into_iter()
    .map(String::from)
    .collect();
    a.extend([
        "--json".into(),
        "--out".into(),
        format!("{preset}-{source}"),
    ]);
    a
}

/// Every number of `want` (recursively) equals the one at the same place in `got`.
fn same_numbers(
    path: &str,
    want: &serde_json::Value,
    got: &serde_json::Value,
    diffs: &mut Vec<String>,
) {
    use serde_json::Value;
    match (want, got) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            // Values of solver-noise size (a turn of 1e-10 deg/s where symmetry says zero)
            // are compared to an absolute 1e-7 in their units (mm, deg, s, N).
            if (a - b).abs() > 1e-9 * a.abs().max(b.abs()) + 1e-7 {
                diffs.push(format!("{path}: {a} recorded, {b} now"));
            }
        }
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                match b.get(k) {
                    Some(w) => same_numbers(&format!("{path}.{k}"), v, w, diffs),
                    None if v.is_number() || v.is_object() || v.is_array() => {
                        diffs.push(format!("{path}.{k}: missing now"))
                    }
                    None => {}
                }
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (k, (v, w)) in a.iter().zip(b).enumerate() {
                same_numbers(&format!("{path}[{k}]"), v, w, diffs);
            }
        }
        (Value::Null, Value::Null) | (Value::Bool(_), Value::Bool(_)) => {}
        (Value::String(_), _) => {}
        (a, b) => diffs.push(format!("{path}: {a} recorded, {b} now")),
    }
}

fn golden(source: &str) {
    let dir = scratch(&format!("golden-{source}"));
    let mut diffs = Vec::new();
    for preset in PRESETS {
        let file = format!(
            "{}/tests/golden/{preset}-{source}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let want: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let args = command(preset, source);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let got = json(&dir, &refs);
        same_numbers(preset, &want, &got, &mut diffs);
        for key in ["gait", "formation", "active", "mechanism", "terrain"] {
            if want.get(key).is_some() && want[key] != got[key] {
                diffs.push(format!(
                    "{preset}.{key}: {} recorded, {} now",
                    want[key], got[key]
                ));
            }
        }
    }
    assert!(diffs.is_empty(), "{source}:\n{}", diffs.join("\n"));
}

#[test]
fn kinematic_model_summaries_are_unchanged() {
    golden("kinematics");
}

#[test]
fn quasi_static_summaries_are_unchanged() {
    golden("shape");
}

#[test]
fn slow_limit_summaries_are_unchanged() {
    golden("shape-slow");
}

#[test]
fn inertial_summaries_are_unchanged() {
    golden("shape-inertial");
}

#[test]
fn rapier_servo_summaries_are_unchanged() {
    golden("rapier");
}

#[test]
fn rapier_firmware_summaries_are_unchanged() {
    golden("rapier-firmware");
}
