//! Errors of bad input: every one names the field (or the line of a spec file), the value
//! and what is allowed.

use serde::de::DeserializeOwned;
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
    /// The TOML text parses but does not fit the spec: an unknown field (the message lists
    /// the allowed ones) or a value of the wrong type (the message names the field).
    #[error("{what}, line {line}, column {column}: {message}")]
    Content {
        /// Which document (e.g. "gait spec").
        what: String,
        /// The line of the offending key or value, 1-based.
        line: usize,
        /// The column, 1-based.
        column: usize,
        /// What is wrong, naming the field and what is allowed.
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
    #[error("formation `{field}` is not connected: CM {cell} cannot be reached from CM {root}; every CM must have a grid neighbour path to every other")]
    Disconnected {
        /// The field that listed the CMs (`layout` or `cells`).
        field: String,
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

/// Parses the TOML text of a spec (`what`, e.g. "gait spec") into `T`.
///
/// A syntax error is [`SpecError::Toml`] with its line and column. An unknown field or a
/// value of the wrong type is [`SpecError::Content`] at the line of the key or value; an
/// unknown field's message lists the allowed fields, and a wrong value's message names
/// its field (`` `jm.1.A_v` ``).
pub fn parse_toml<T: DeserializeOwned>(what: &str, text: &str) -> Result<T, SpecError> {
    // First the syntax alone, so that a syntax error says so.
    if let Err(e) = text.parse::<toml::Table>() {
        let (line, column) = e
            .span()
            .map(|s| line_column(text, s.start))
            .unwrap_or((1, 1));
        return Err(SpecError::Toml {
            what: what.into(),
            message: format!("line {line}, column {column}: {}", one_line(e.message())),
        });
    }
    toml::from_str(text).map_err(|e| {
        let start = e.span().map(|s| s.start);
        let (line, column) = start.map(|s| line_column(text, s)).unwrap_or((1, 1));
        let message = one_line(e.message());
        let names_itself = message.starts_with("unknown field")
            || message.starts_with("duplicate")
            || message.starts_with("missing field");
        let (table, key) = start.map(|s| key_at(text, s)).unwrap_or((None, None));
        let message = match (table, key) {
            // An unknown field names itself: say in which table.
            (Some(t), _) if names_itself => format!("in `[{t}]`: {message}"),
            _ if names_itself => message,
            (Some(t), Some(k)) => format!("`{t}.{k}`: {message}"),
            (None, Some(k)) => format!("`{k}`: {message}"),
            (Some(t), None) => format!("`{t}`: {message}"),
            (None, None) if !message.contains('`') => {
                format!("{message} (at the top level of the file)")
            }
            (None, None) => message,
        };
        SpecError::Content {
            what: what.into(),
            line,
            column,
            message,
        }
    })
}

/// A parser message on one line.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Line and column (1-based) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, column)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The table (`jm.1`) and key (`A_v`) whose value is at byte `offset` of the TOML
/// `text`: the key of that line (or of the nearest line above it that has one, for a
/// value spread over lines) and the last `[table]` header above it. A best effort for
/// messages.
fn key_at(text: &str, offset: usize) -> (Option<String>, Option<String>) {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[offset..]
        .find('\n')
        .map(|i| offset + i)
        .unwrap_or(text.len());
    let mut lines: Vec<&str> = text[..line_start].lines().collect();
    lines.push(&text[line_start..line_end]);
    let mut key = None;
    let mut table = None;
    for line in lines.iter().rev() {
        let l = line.trim();
        if let Some(header) = table_header(l) {
            table = Some(header);
            break;
        }
        if key.is_none() {
            if let Some((k, _)) = l.split_once('=') {
                let k = k.trim().trim_matches('"').trim_matches('\'');
                if !k.is_empty() && !k.starts_with('#') {
                    key = Some(k.to_string());
                }
            }
        }
    }
    (table.filter(|t| !t.is_empty()), key)
}

/// The name of a `[table]` or `[[table]]` header line (a name starting with a letter, so
/// that the elements of a multi-line array, `[1, 2],`, are not taken for one).
fn table_header(line: &str) -> Option<String> {
    let inner = line.strip_prefix('[')?;
    let inner = inner.strip_prefix('[').unwrap_or(inner);
    let (name, _) = inner.split_once(']')?;
    let name = name.trim();
    let first = name.chars().next()?;
    let key_chars = |c: char| c.is_ascii_alphanumeric() || "_-.\"' ".contains(c);
    (first.is_ascii_alphabetic() || first == '_' || first == '"')
        .then_some(())
        .filter(|_| name.chars().all(key_chars))
        .map(|_| name.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_found_with_their_table() {
        let text = "w = 1\n[jm.1]\nA_v = true\n";
        let at = text.find("true").unwrap();
        assert_eq!(key_at(text, at), (Some("jm.1".into()), Some("A_v".into())));
        assert_eq!(line_column(text, at), (3, 7));
        let text = "cells = [\n  [1, 2],\n  [1, \"x\"],\n]\n";
        let at = text.find("\"x\"").unwrap();
        assert_eq!(key_at(text, at), (None, Some("cells".into())));
    }
}
