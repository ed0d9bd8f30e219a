//! Errors of bad input: every one names the field, the value and what is allowed.

use thiserror::Error;

/// A specification (formation, gait, override) that cannot be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SpecError {
    /// The TOML text does not parse.
    #[error("malformed TOML in {what}: {message}")]
    Toml {
        /// Which document (e.g. "gait file").
        what: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value is outside its allowed range (or not a finite number).
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The field's name as written in the spec.
        field: String,
        /// The value as given.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A name that is not known (module, joint, preset, parameter).
    #[error("unknown {kind} `{name}` in `{field}`: expected one of {expected}")]
    UnknownName {
        /// What kind of name (e.g. "preset").
        kind: String,
        /// The field in which it appeared.
        field: String,
        /// The name as given.
        name: String,
        /// The names that are known.
        expected: String,
    },
    /// A value that does not parse (e.g. an angle expression).
    #[error("`{field}` = {value:?} is not valid: expected {expected}")]
    Invalid {
        /// The field's name.
        field: String,
        /// The value as given.
        value: String,
        /// What was expected, in words.
        expected: String,
    },
    /// The formation's CMs do not form one connected mesh.
    #[error("formation `cells` is not connected: CM {cell} cannot be reached from CM {root}; every CM must have a grid neighbour path to every other")]
    Disconnected {
        /// A CM that cannot be reached.
        cell: String,
        /// The CM the search started from.
        root: String,
    },
}

impl SpecError {
    /// Shorthand for [`SpecError::OutOfRange`].
    pub fn out_of_range(
        field: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Self::OutOfRange {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`SpecError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl Into<String>,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.into(),
            expected: expected.into(),
        }
    }

    /// Shorthand for [`SpecError::UnknownName`].
    pub fn unknown(
        kind: impl Into<String>,
        field: impl Into<String>,
        name: impl Into<String>,
        expected: &[&str],
    ) -> Self {
        Self::UnknownName {
            kind: kind.into(),
            field: field.into(),
            name: name.into(),
            expected: expected.join(", "),
        }
    }
}

/// Checks that `value` is finite and within `[lo, hi]`.
pub fn check_range(
    field: &str,
    value: f64,
    lo: f64,
    hi: f64,
    unit: &str,
) -> Result<f64, SpecError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SpecError::out_of_range(
            field,
            value,
            format!("a finite number in [{lo}, {hi}] {unit}"),
        ))
    }
}
