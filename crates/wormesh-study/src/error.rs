//! The errors of studies: each names what it was doing (the file, the gait, the sweep
//! point) and what is allowed.

use std::path::PathBuf;
use thiserror::Error;
use wormesh_core::schedule::ScheduleError;
use wormesh_core::SpecError;
use wormesh_export::ExportError;
use wormesh_sim::SimError;

/// A study that could not be done.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A spec (gait, formation, terrain, override) that cannot be used.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A run that could not go on.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A gait change that cannot be scheduled.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
    /// The controller, a path or the pose feedback refused its input.
    #[error(transparent)]
    Control(#[from] wormesh_control::ControlError),
    /// An output that could not be written.
    #[error(transparent)]
    Export(#[from] ExportError),
    /// A file that could not be read.
    #[error("reading {path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why (in the message, so not also a source: the chain names it once).
        error: std::io::Error,
    },
    /// A setting out of its range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The setting, as the user wrote it (`--cycles`).
        field: String,
        /// Its value.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A value that is not understood.
    #[error("{0}")]
    Invalid(String),
    /// The work was stopped before it finished; what was finished is kept.
    #[error("interrupted; {0}")]
    Interrupted(String),
    /// An error while doing something named.
    #[error("{what}: {error}")]
    In {
        /// What was being done (`gait file g.toml`, `sweep point beta=...`).
        what: String,
        /// The error (in the message, so not also a source: the chain names it once).
        error: Box<StudyError>,
    },
}

impl StudyError {
    /// Shorthand for [`StudyError::OutOfRange`].
    pub fn out_of_range(field: &str, value: impl ToString, allowed: &str) -> Self {
        Self::OutOfRange {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }
}

/// Adds what was being done to an error.
pub trait Context<T> {
    /// Wraps the error as [`StudyError::In`] `what`.
    fn context(self, what: impl FnOnce() -> String) -> Result<T, StudyError>;
}

impl<T, E: Into<StudyError>> Context<T> for Result<T, E> {
    fn context(self, what: impl FnOnce() -> String) -> Result<T, StudyError> {
        self.map_err(|e| StudyError::In {
            what: what(),
            error: Box::new(e.into()),
        })
    }
}
