//! Trajectories as CSV: `t_s, heading_deg`, then `<body>_x_mm, <body>_y_mm` for the centre
//! of mass and every CM, ground frame (docs/outputs.md). Values are written with six
//! decimals (a micrometre, a microdegree, a microsecond).

use crate::{create_parent, ExportError};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use wormesh_core::trajectory::Trajectory;

/// Appends `v` with six decimals (`-12.345678`), as `{:.6}` does but without the cost of
/// exact decimal formatting: `v` is rounded to a multiple of 1e-6 first, and values near
/// half-way between two go through `{:.6}`, so the digits are always `{:.6}`'s.
pub fn push_fixed6(out: &mut String, v: f64) {
    let product = v * 1e6;
    let scaled = product.round();
    // Near a tie the product's own rounding may decide it the other way than v's exact
    // decimal value does (by at most 1e-4 below 1e12): there, and beyond, the standard
    // formatter decides.
    let near_tie = ((product - product.trunc()).abs() - 0.5).abs() < 1e-3;
    if scaled.is_nan() || scaled.abs() >= 1e12 || near_tie {
        let _ = write!(out, "{v:.6}");
        return;
    }
    let n = scaled as i64;
    let (sign, n) = if n < 0 { ("-", -n) } else { ("", n) };
    let _ = write!(out, "{sign}{}.{:06}", n / 1_000_000, n % 1_000_000);
}

/// Writes trajectory rows as they come, so a stopped run keeps what it simulated.
pub struct TrajectoryWriter {
    path: PathBuf,
    w: BufWriter<File>,
    written: usize,
    line: String,
}

impl TrajectoryWriter {
    /// A new CSV file at `path` (its folder created) with the header for `bodies`.
    pub fn create(path: &Path, bodies: &[String]) -> Result<Self, ExportError> {
        create_parent(path)?;
        let file = File::create(path).map_err(|e| ExportError::io(path, e))?;
        let mut header = String::from("t_s,heading_deg");
        for b in bodies {
            let _ = write!(header, ",{b}_x_mm,{b}_y_mm");
        }
        header.push('\n');
        let mut out = Self {
            path: path.to_path_buf(),
            w: BufWriter::with_capacity(1 << 16, file),
            written: 0,
            line: String::with_capacity(32 * (2 + 2 * bodies.len())),
        };
        out.w
            .write_all(header.as_bytes())
            .map_err(|e| ExportError::io(&out.path, e))?;
        Ok(out)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the samples of `tr` not written yet.
    pub fn write_new(&mut self, tr: &Trajectory) -> Result<(), ExportError> {
        for k in self.written..tr.len() {
            let line = &mut self.line;
            line.clear();
            push_fixed6(line, tr.t[k]);
            line.push(',');
            push_fixed6(line, tr.heading[k].to_degrees());
            for p in tr.row(k) {
                line.push(',');
                push_fixed6(line, p[0] * 1e3);
                line.push(',');
                push_fixed6(line, p[1] * 1e3);
            }
            line.push('\n');
            self.w
                .write_all(line.as_bytes())
                .map_err(|e| ExportError::io(&self.path, e))?;
        }
        self.written = tr.len();
        Ok(())
    }

    /// Flushes what is written to the file.
    pub fn flush(&mut self) -> Result<(), ExportError> {
        self.w.flush().map_err(|e| ExportError::io(&self.path, e))
    }
}

/// Writes a whole trajectory to `path`.
pub fn write_trajectory(path: &Path, tr: &Trajectory) -> Result<(), ExportError> {
    let mut w = TrajectoryWriter::create(path, &tr.bodies)?;
    w.write_new(tr)?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `push_fixed6` writes `v` as `{:.6}` does, to the digit, but for the sign of values
    /// that round to zero.
    fn assert_as_standard(v: f64) {
        let mut s = String::new();
        push_fixed6(&mut s, v);
        let want = format!("{v:.6}");
        assert_eq!(
            s.trim_start_matches('-'),
            want.trim_start_matches('-'),
            "{v:e}"
        );
    }

    #[test]
    fn six_decimals_as_the_standard_formatter_writes_them() {
        for v in [
            0.0, 1.0, -1.0, 0.5e-6, 123.456789, -0.001, 1e-7, -1e-7, 98765.4321, 1e12, -3.25e-4,
        ] {
            assert_as_standard(v);
        }
        let mut s = String::new();
        push_fixed6(&mut s, f64::NAN);
        assert_eq!(s, "NaN");
    }

    #[test]
    fn six_decimals_agree_with_the_standard_formatter_on_many_values() {
        // Values from 1e-9 to 1e7 (mm: a nanometre to 10 km), and exact half-way ties.
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        for i in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let magnitude = 10f64.powf(-9.0 + 16.0 * u);
            let v = if i % 2 == 0 { magnitude } else { -magnitude };
            let v = if i % 7 == 0 {
                (v * 1e6).trunc() / 1e6 + 5e-7
            } else {
                v
            };
            assert_as_standard(v);
        }
    }
}
