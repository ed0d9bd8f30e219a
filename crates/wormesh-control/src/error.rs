//! What can go wrong in the control crate: each error names the field, the value and
//! what is allowed.

use wormesh_core::SpecError;

/// An error of the controller, a path or the feedback model.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// A value out of its range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    Invalid {
        /// The field.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A lattice gait that the formation or the mechanism refuses.
    #[error("{0}")]
    Gait(SpecError),
    /// A file that is not what it should be.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl ControlError {
    /// A value out of range.
    pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        Self::Invalid {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// An error of the file `file`.
    pub fn file(file: &str, message: impl Into<String>) -> Self {
        Self::File {
            file: file.to_string(),
            message: message.into(),
        }
    }
}
