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

/// Decodes a PNG and checks that it is a plot: the print width (720 px for an 85 mm
/// column, `wormesh_export::plot::WIDTH_PX`) and at least 400 px tall, and not blank
/// (over 2 % of the pixels differ from the background, and several colours are used).
pub fn assert_png_plot(path: &std::path::Path) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG pixels");
    assert!(
        info.width == 720 && info.height >= 400,
        "{}: {} x {}",
        path.display(),
        info.width,
        info.height
    );
    let channels = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let background = pixels[0];
    let ink = pixels.iter().filter(|p| *p != &background).count();
    assert!(
        ink * 50 > pixels.len(),
        "{}: only {ink} of {} pixels drawn",
        path.display(),
        pixels.len()
    );
    let mut colours: Vec<&[u8]> = pixels.clone();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 5,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
}

/// The keys every `--json` summary of motion has (`predict`, `simulate`).
pub const MOTION_KEYS: [&str; 7] = [
    "v_x_mm_s",
    "v_y_mm_s",
    "omega_deg_s",
    "heading_deg_per_cycle",
    "turning_radius_mm",
    "cycles",
    "period_s",
];
