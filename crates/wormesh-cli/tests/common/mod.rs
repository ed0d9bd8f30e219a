//! Helpers for the CLI tests: run `wormesh` and read its JSON.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// A fresh scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wormesh-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Runs `wormesh` with `args` in `dir`.
pub fn wormesh(dir: &PathBuf, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wormesh"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run wormesh")
}

/// Runs `wormesh`, expects success and one JSON object on stdout.
pub fn json(dir: &PathBuf, args: &[&str]) -> serde_json::Value {
    let out = wormesh(dir, args);
    assert!(
        out.status.success(),
        "wormesh {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// Runs `wormesh`, expects failure, returns stderr.
pub fn failure(dir: &PathBuf, args: &[&str]) -> String {
    let out = wormesh(dir, args);
    assert!(!out.status.success(), "wormesh {args:?} should fail");
    assert!(out.stdout.is_empty() || !String::from_utf8_lossy(&out.stdout).contains("v_x"));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A number from a JSON object.
pub fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}
