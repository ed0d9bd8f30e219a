//! The gait spec (TOML) and its overrides: a preset to start from, global wave values,
//! and per-position (`[jm.1]`) or per-JM (`[jm.Mjy3]`) amplitudes.
//!
//! Angles are expressions (`0.5pi`, `pi/60`, `30deg`, radians as a number); `w` is in
//! rad/s and takes the same expressions (`0.05pi`).

use crate::angle::parse_angle;
use crate::error::SpecError;
use serde::Deserialize;
use std::collections::BTreeMap;

/// An angle as written: a number (radians) or an expression.
///
/// In TOML a number or a string; anything else (`w = true`) is an error that says what
/// an angle is (and [`GaitSpec::from_toml`] names the field and the line).
#[derive(Debug, Clone, PartialEq)]
pub enum AngleValue {
    /// Radians.
    Number(f64),
    /// An expression such as `0.5pi`.
    Text(String),
}

impl<'de> Deserialize<'de> for AngleValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = AngleValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "an angle: a number in radians or a string such as \"0.5pi\", \"pi/60\", \"30deg\"",
                )
            }
            fn visit_f64<E>(self, v: f64) -> Result<AngleValue, E> {
                Ok(AngleValue::Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<AngleValue, E> {
                Ok(AngleValue::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<AngleValue, E> {
                Ok(AngleValue::Number(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<AngleValue, E> {
                Ok(AngleValue::Text(v.to_string()))
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl AngleValue {
    /// The value in radians; `field` names it in the error.
    pub fn radians(&self, field: &str) -> Result<f64, SpecError> {
        match self {
            Self::Number(v) if v.is_finite() => Ok(*v),
            Self::Number(v) => Err(SpecError::out_of_range(field, v, "a finite angle")),
            Self::Text(t) => parse_angle(field, t),
        }
    }
}

/// Amplitudes of one level (all JMs, a position along the chains, or one JM).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AmplitudeSpec {
    /// Pitch amplitude A_v, in the gait's basis.
    #[serde(rename = "A_v")]
    pub a_v: Option<AngleValue>,
    /// Yaw amplitude A_h, in the gait's basis.
    #[serde(rename = "A_h")]
    pub a_h: Option<AngleValue>,
    /// Motor phase difference Delta; sets A_h (and, for the ideal mechanism, A_v).
    #[serde(rename = "Delta")]
    pub delta: Option<AngleValue>,
}

impl AmplitudeSpec {
    /// Lays `other` over `self`: a value set in `other` replaces this one. Setting A_h
    /// drops this level's Delta and setting Delta drops its A_h, so the newer one rules.
    pub fn overlay(&mut self, other: &AmplitudeSpec) {
        if other.a_v.is_some() {
            self.a_v.clone_from(&other.a_v);
        }
        if other.a_h.is_some() {
            self.a_h.clone_from(&other.a_h);
            if other.delta.is_none() {
                self.delta = None;
            }
        }
        if other.delta.is_some() {
            self.delta.clone_from(&other.delta);
            if other.a_h.is_none() {
                self.a_h = None;
            }
        }
    }
}

/// A gait spec as written in TOML. Every field is optional; `preset` names a base.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(from = "RawGaitSpec")]
pub struct GaitSpec {
    /// A preset to start from (see [`super::presets`]).
    pub preset: Option<String>,
    /// A name for reports.
    pub name: Option<String>,
    /// One line describing the gait.
    pub description: Option<String>,
    /// Amplitude basis: `joint` (per universal joint) or `module` (per JM, CM to CM).
    pub basis: Option<String>,
    /// Active chains: `x` or `y`.
    pub active: Option<String>,
    /// Motor-to-joint mapping used for Delta: `linear` (the paper's) or `ideal`.
    pub mechanism: Option<String>,
    /// Temporal frequency w of Eq. 1, rad/s.
    pub w: Option<AngleValue>,
    /// Phase shift beta between consecutive JMs of a chain, rad.
    pub beta: Option<AngleValue>,
    /// Phase difference sigma between the vertical and horizontal waves, rad.
    pub sigma: Option<AngleValue>,
    /// Amplitudes of every active JM (the top-level `A_v`, `A_h`, `Delta`).
    pub all: AmplitudeSpec,
    /// Amplitudes by position along the chains (`"1"`, `"2"`) or by JM name (`"Mjy3"`).
    pub jm: BTreeMap<String, AmplitudeSpec>,
}

/// The TOML form of [`GaitSpec`]: every field explicit (no `#[serde(flatten)]`, which
/// loses the line of an unknown key and the list of the allowed ones).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGaitSpec {
    preset: Option<String>,
    name: Option<String>,
    description: Option<String>,
    basis: Option<String>,
    active: Option<String>,
    mechanism: Option<String>,
    w: Option<AngleValue>,
    beta: Option<AngleValue>,
    sigma: Option<AngleValue>,
    #[serde(rename = "A_v")]
    a_v: Option<AngleValue>,
    #[serde(rename = "A_h")]
    a_h: Option<AngleValue>,
    #[serde(rename = "Delta")]
    delta: Option<AngleValue>,
    #[serde(default)]
    jm: BTreeMap<String, AmplitudeSpec>,
}

impl From<RawGaitSpec> for GaitSpec {
    fn from(r: RawGaitSpec) -> Self {
        Self {
            preset: r.preset,
            name: r.name,
            description: r.description,
            basis: r.basis,
            active: r.active,
            mechanism: r.mechanism,
            w: r.w,
            beta: r.beta,
            sigma: r.sigma,
            all: AmplitudeSpec {
                a_v: r.a_v,
                a_h: r.a_h,
                delta: r.delta,
            },
            jm: r.jm,
        }
    }
}

/// The names `--set` takes, for error messages.
pub const SETTABLE: &[&str] = &[
    "w",
    "beta",
    "sigma",
    "A_v",
    "A_h",
    "Delta",
    "A_v<k>",
    "A_h<k>",
    "Delta<k>",
    "<JM>.A_v",
    "<JM>.A_h",
    "<JM>.Delta",
    "basis",
    "active",
    "mechanism",
    "name",
];

impl AngleValue {
    /// The TOML value that reads back as this angle.
    fn to_toml(&self) -> toml::Value {
        match self {
            Self::Number(v) => toml::Value::Float(*v),
            Self::Text(t) => toml::Value::String(t.clone()),
        }
    }
}

impl AmplitudeSpec {
    /// Writes the amplitudes set into `table` (`A_v`, `A_h`, `Delta`).
    fn write_toml(&self, table: &mut toml::Table) {
        for (key, value) in [
            ("A_v", &self.a_v),
            ("A_h", &self.a_h),
            ("Delta", &self.delta),
        ] {
            if let Some(v) = value {
                table.insert(key.into(), v.to_toml());
            }
        }
    }
}

impl GaitSpec {
    /// The spec as gait TOML, which [`GaitSpec::from_toml`] reads back as this spec.
    pub fn to_toml(&self) -> String {
        let mut t = toml::Table::new();
        let text = [
            ("preset", &self.preset),
            ("name", &self.name),
            ("description", &self.description),
            ("basis", &self.basis),
            ("active", &self.active),
            ("mechanism", &self.mechanism),
        ];
        for (key, value) in text {
            if let Some(v) = value {
                t.insert(key.into(), toml::Value::String(v.clone()));
            }
        }
        for (key, value) in [("w", &self.w), ("beta", &self.beta), ("sigma", &self.sigma)] {
            if let Some(v) = value {
                t.insert(key.into(), v.to_toml());
            }
        }
        self.all.write_toml(&mut t);
        if !self.jm.is_empty() {
            let mut jms = toml::Table::new();
            for (key, amplitudes) in &self.jm {
                let mut one = toml::Table::new();
                amplitudes.write_toml(&mut one);
                jms.insert(key.clone(), toml::Value::Table(one));
            }
            t.insert("jm".into(), toml::Value::Table(jms));
        }
        t.to_string()
    }

    /// Parses a gait spec from TOML text.
    ///
    /// A syntax error, an unknown field (with the allowed ones) or a value of the wrong
    /// type is an error at its line ([`crate::error::parse_toml`]).
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        crate::error::parse_toml("gait spec", text)
    }

    /// Lays `other` over `self` (values set in `other` win).
    pub fn overlay(&mut self, other: &GaitSpec) {
        macro_rules! take {
            ($($f:ident),*) => {$( if other.$f.is_some() { self.$f.clone_from(&other.$f); } )*};
        }
        take!(name, description, basis, active, mechanism, w, beta, sigma);
        self.all.overlay(&other.all);
        for (key, amp) in &other.jm {
            self.jm.entry(key.clone()).or_default().overlay(amp);
        }
        self.preset = None;
    }

    /// Applies one `NAME=VALUE` override (the CLI's `--set`).
    ///
    /// NAME is `w`, `beta`, `sigma`, `A_v`, `A_h`, `Delta` (every active JM), the same with
    /// a position (`A_h1`: first JMs of every chain), `<JM>.A_h` (`Mjy3.A_h`), or one of
    /// `basis`, `active`, `mechanism`, `name`.
    pub fn set(&mut self, assignment: &str) -> Result<(), SpecError> {
        let (name, value) = assignment.split_once('=').ok_or_else(|| {
            SpecError::invalid("--set", assignment, "NAME=VALUE, e.g. sigma=1.5pi")
        })?;
        let (name, value) = (name.trim(), value.trim());
        let field = format!("--set {name}");
        let text = || Some(value.to_string());
        let angle = || -> Result<Option<AngleValue>, SpecError> {
            parse_angle(&field, value)?;
            Ok(Some(AngleValue::Text(value.to_string())))
        };
        match name {
            "w" => self.w = angle()?,
            "beta" => self.beta = angle()?,
            "sigma" => self.sigma = angle()?,
            "basis" => self.basis = text(),
            "active" => self.active = text(),
            "mechanism" => self.mechanism = text(),
            "name" => self.name = text(),
            _ => {
                let (level, amp) = match name.split_once('.') {
                    Some((jm, amp)) => (Some(jm.to_string()), amp),
                    None => {
                        let digits = name.trim_start_matches(|c: char| !c.is_ascii_digit());
                        let amp = &name[..name.len() - digits.len()];
                        let level = (!digits.is_empty()).then(|| digits.to_string());
                        (level, amp)
                    }
                };
                let mut one = AmplitudeSpec::default();
                match amp {
                    "A_v" => one.a_v = angle()?,
                    "A_h" => one.a_h = angle()?,
                    "Delta" => one.delta = angle()?,
                    _ => {
                        return Err(SpecError::unknown(
                            "gait parameter",
                            "--set",
                            name,
                            SETTABLE,
                        ))
                    }
                }
                match level {
                    None => self.all.overlay(&one),
                    Some(key) => self.jm.entry(key).or_default().overlay(&one),
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_written_as_toml_reads_back_as_itself() {
        let mut g = crate::gait::inherit(&GaitSpec {
            preset: Some("table3".into()),
            ..GaitSpec::default()
        })
        .unwrap();
        g.set("name=table3 \"fast\"").unwrap();
        g.set("sigma=1.5pi").unwrap();
        g.set("A_h2=pi/64").unwrap();
        g.set("Mjy3.Delta=0.1pi").unwrap();
        g.beta = Some(AngleValue::Number(0.1 + 0.2));
        let text = g.to_toml();
        assert_eq!(GaitSpec::from_toml(&text).unwrap(), g, "{text}");
        assert_eq!(GaitSpec::default().to_toml(), "");
    }

    #[test]
    fn set_overrides_global_position_and_named_values() {
        let mut g = GaitSpec::default();
        g.set("sigma=1.5pi").unwrap();
        g.set("A_h=pi/60").unwrap();
        g.set("A_h2=pi/64").unwrap();
        g.set("Mjy3.Delta=0.1pi").unwrap();
        assert_eq!(g.sigma, Some(AngleValue::Text("1.5pi".into())));
        assert_eq!(g.all.a_h, Some(AngleValue::Text("pi/60".into())));
        assert_eq!(g.jm["2"].a_h, Some(AngleValue::Text("pi/64".into())));
        assert_eq!(g.jm["Mjy3"].delta, Some(AngleValue::Text("0.1pi".into())));
    }

    #[test]
    fn set_rejects_unknown_names_and_bad_values() {
        let mut g = GaitSpec::default();
        let err = g.set("gamma=1").unwrap_err().to_string();
        assert!(err.contains("gamma"), "{err}");
        let err = g.set("beta=fast").unwrap_err().to_string();
        assert!(err.contains("beta") && err.contains("fast"), "{err}");
        assert!(g.set("beta").is_err());
    }

    #[test]
    fn a_gait_file_typo_gets_its_line_and_the_allowed_fields() {
        // Today (flattened struct): line 1, column 1 and no list of fields.
        let err = GaitSpec::from_toml("preset = \"fig9a\"\n\nbeeta = 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("line 3") && err.contains("`beeta`") && err.contains("`beta`"),
            "{err}"
        );
        for field in ["A_v", "A_h", "Delta", "sigma", "jm", "preset", "mechanism"] {
            assert!(err.contains(&format!("`{field}`")), "{field}: {err}");
        }
        let err = GaitSpec::from_toml("w = 1\n[jm.2]\nA_hh = 0.1\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("line 3")
                && err.contains("`[jm.2]`")
                && err.contains("`A_hh`")
                && err.contains("`A_h`"),
            "{err}"
        );
    }

    #[test]
    fn a_boolean_angle_names_its_field() {
        // Today: "data did not match any variant of untagged enum AngleValue".
        let err = GaitSpec::from_toml("w = true\n").unwrap_err().to_string();
        assert!(
            err.contains("`w`") && err.contains("line 1") && err.contains("an angle"),
            "{err}"
        );
        assert!(!err.contains("untagged"), "{err}");
        let err = GaitSpec::from_toml("w = 1\n[jm.1]\nA_v = [1]\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`jm.1.A_v`") && err.contains("line 3"),
            "{err}"
        );
    }

    #[test]
    fn malformed_gait_toml_says_so_with_its_line() {
        let err = GaitSpec::from_toml("w = 1\nbeta = = 1\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("malformed TOML") && err.contains("line 2"),
            "{err}"
        );
    }

    #[test]
    fn newer_a_h_replaces_delta_at_the_same_level() {
        let mut g = GaitSpec::from_toml("Delta = \"0.25pi\"").unwrap();
        g.set("A_h=0.1pi").unwrap();
        assert!(g.all.delta.is_none());
        g.set("Delta=0.2pi").unwrap();
        assert!(g.all.a_h.is_none());
    }
}
