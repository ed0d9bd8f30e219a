//! # wormesh-export
//!
//! What wormesh writes: trajectories as CSV ([`trajectory`]), summaries as JSON with the
//! provenance of every result ([`summary`]), plots in PNG and SVG ([`plot`]), and the robot
//! as a MuJoCo model ([`mjcf`]) or a URDF ([`urdf`]). Millimetres and degrees here, at the
//! edge; SI everywhere before.
//!
//! ```
//! use wormesh_core::{Formation, Gait};
//! use wormesh_export::mjcf;
//!
//! let imc = Formation::imc();
//! let fig9a = Gait::preset("fig9a", &imc).unwrap();
//! let xml = mjcf::mjcf(&imc, Some(&fig9a), 0.5).unwrap();
//! assert!(xml.starts_with("<mujoco model=\"wormesh IMC 3x3\">"));
//! assert_eq!(xml.matches("<weld ").count(), 4); // the mesh's four independent loops
//! ```
#![warn(missing_docs)]

pub mod mjcf;
pub mod plot;
pub mod replay;
pub mod summary;
pub mod table;
pub mod trajectory;
pub mod urdf;
mod xml;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// An output that could not be written.
#[derive(Debug, Error)]
pub enum ExportError {
    /// A file or folder could not be written.
    #[error("writing {path}: {error}")]
    Io {
        /// The path.
        path: PathBuf,
        /// Why (in the message, so not also a source: the chain names it once).
        error: std::io::Error,
    },
    /// A model that the format cannot describe (a URDF of a looped mesh, say).
    #[error("{0}")]
    Unsupported(String),
    /// A plot that could not be drawn.
    #[error("plot {title}: {message}")]
    Plot {
        /// The plot's title.
        title: String,
        /// What went wrong.
        message: String,
    },
}

impl ExportError {
    /// An I/O error at `path`.
    pub fn io(path: &Path, error: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            error,
        }
    }
}

/// Writes `text` to `path`, creating its folder.
pub fn write_file(path: &Path, text: &str) -> Result<(), ExportError> {
    create_parent(path)?;
    std::fs::write(path, text).map_err(|e| ExportError::io(path, e))
}

/// Creates the folder `path` will be written in.
pub fn create_parent(path: &Path) -> Result<(), ExportError> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => std::fs::create_dir_all(dir).map_err(|e| ExportError::io(dir, e)),
        None => Ok(()),
    }
}

/// Metres to millimetres (and -0 to 0, so that outputs show 0).
pub fn mm(v: f64) -> f64 {
    v * 1e3 + 0.0
}
