//! Trajectories as CSV: `t_s, heading_deg`, then `<body>_x_mm, <body>_y_mm` for the centre
//! of mass and every CM, ground frame (docs/outputs.md).

use crate::{create_parent, ExportError};
use std::fs::File;
use std::path::{Path, PathBuf};
use wormesh_core::trajectory::Trajectory;

/// Writes trajectory rows as they come, so a stopped run keeps what it simulated.
pub struct TrajectoryWriter {
    path: PathBuf,
    w: csv::Writer<File>,
    written: usize,
}

impl TrajectoryWriter {
    /// A new CSV file at `path` (its folder created) with the header for `bodies`.
    pub fn create(path: &Path, bodies: &[String]) -> Result<Self, ExportError> {
        create_parent(path)?;
        let file = File::create(path).map_err(|e| ExportError::io(path, e))?;
        let w = csv::Writer::from_writer(file);
        let mut header = vec!["t_s".to_string(), "heading_deg".to_string()];
        for b in bodies {
            header.push(format!("{b}_x_mm"));
            header.push(format!("{b}_y_mm"));
        }
        let mut out = Self {
            path: path.to_path_buf(),
            w,
            written: 0,
        };
        out.w.write_record(&header).map_err(|e| out.error(e))?;
        Ok(out)
    }

    fn error(&self, e: csv::Error) -> ExportError {
        ExportError::io(&self.path, e.into())
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes the samples of `tr` not written yet.
    pub fn write_new(&mut self, tr: &Trajectory) -> Result<(), ExportError> {
        let mut record = Vec::with_capacity(2 + 2 * tr.bodies.len());
        for k in self.written..tr.len() {
            record.clear();
            record.push(format!("{:.6}", tr.t[k]));
            record.push(format!("{:.6}", tr.heading[k].to_degrees()));
            for p in tr.row(k) {
                record.push(format!("{:.6}", p[0] * 1e3));
                record.push(format!("{:.6}", p[1] * 1e3));
            }
            self.w.write_record(&record).map_err(|e| self.error(e))?;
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
