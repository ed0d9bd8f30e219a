//! The gait: Eq. 1 travelling waves on the active chains, per-JM amplitudes (Tables 1-4),
//! and the motor level through the joint mechanism.
//!
//! A [`Gait`] is a [`GaitSpec`] resolved against a formation: every active JM gets its
//! [`Wave`]; the JMs of the inactive direction hold their pitch at zero and their yaw
//! softly (docs/model.md, sections 1-2).

pub mod mechanism;
pub mod presets;
mod spec;
mod wave;

pub use mechanism::{Mechanism, MotorWave, GEAR_RATIO};
pub use spec::{AmplitudeSpec, AngleValue, GaitSpec, SETTABLE};
pub use wave::Wave;

use crate::error::SpecError;
use crate::formation::{Direction, Formation};
use std::f64::consts::{PI, TAU};

/// The basis a gait states its amplitudes in (docs/model.md, "2. The gait").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// Per universal joint (Table 1, Fig. 9).
    Joint,
    /// Per JM, the CM-to-CM angle, twice the joint angle (Tables 2-4).
    Module,
}

impl Basis {
    /// Per-joint amplitude from an amplitude in this basis.
    pub fn to_joint(self, a: f64) -> f64 {
        match self {
            Self::Joint => a,
            Self::Module => 0.5 * a,
        }
    }

    /// An amplitude in this basis from a per-joint amplitude.
    pub fn from_joint(self, a: f64) -> f64 {
        match self {
            Self::Joint => a,
            Self::Module => 2.0 * a,
        }
    }

    /// `joint` or `module`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Joint => "joint",
            Self::Module => "module",
        }
    }
}

/// The commanded angles of one JM at an instant, per universal joint, rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointTargets {
    /// An active JM: both universal joints at this pitch and yaw (they turn the same way).
    Active {
        /// Pitch of each universal joint, rad.
        pitch: f64,
        /// Yaw of each universal joint, rad.
        yaw: f64,
    },
    /// An inactive JM: pitch held at zero, yaw held softly at zero.
    Inactive,
}

/// A gait resolved against a formation. Angles in rad, w in rad/s, amplitudes per joint.
#[derive(Debug, Clone)]
pub struct Gait {
    /// Name for reports.
    pub name: String,
    /// One line of description.
    pub description: String,
    /// The active chains.
    pub active: Direction,
    /// The basis the spec was written in (for display).
    pub basis: Basis,
    /// The mechanism mapping used for Delta.
    pub mechanism: Mechanism,
    /// Temporal frequency w, rad/s.
    pub w: f64,
    /// Phase shift beta, rad, in [0, 2 pi).
    pub beta: f64,
    /// Phase difference sigma, rad, in [0, 2 pi).
    pub sigma: f64,
    waves: Vec<Option<Wave>>,
    deltas: Vec<Option<f64>>,
}

fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if (TAU - r).abs() < 1e-12 {
        0.0
    } else {
        r
    }
}

impl Gait {
    /// Resolves a preset or TOML spec (after `preset` inheritance) against `formation`.
    pub fn resolve(spec: &GaitSpec, formation: &Formation) -> Result<Self, SpecError> {
        let spec = inherit(spec)?;
        let name = spec.name.clone().unwrap_or_else(|| "custom".into());
        let required = |v: &Option<AngleValue>, field: &str| -> Result<f64, SpecError> {
            v.as_ref()
                .ok_or_else(|| {
                    SpecError::invalid(field, "missing", "a value (or start from a `preset`)")
                })?
                .radians(field)
        };
        let w = required(&spec.w, "w")?;
        if !(w > 0.0 && w <= 100.0) {
            return Err(SpecError::out_of_range(
                "w",
                w,
                "a temporal frequency in (0, 100] rad/s",
            ));
        }
        let beta = wrap(required(&spec.beta, "beta")?);
        let sigma = match &spec.sigma {
            Some(v) => wrap(v.radians("sigma")?),
            None => 0.5 * PI,
        };
        let basis = match spec
            .basis
            .as_deref()
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            None | Some("joint") => Basis::Joint,
            Some("module") => Basis::Module,
            Some(other) => {
                return Err(SpecError::unknown(
                    "basis",
                    "basis",
                    other,
                    &["joint", "module"],
                ))
            }
        };
        let active = match spec
            .active
            .as_deref()
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            None | Some("y") => Direction::Y,
            Some("x") => Direction::X,
            Some(other) => {
                return Err(SpecError::unknown(
                    "direction",
                    "active",
                    other,
                    &["x", "y"],
                ))
            }
        };
        let mechanism = match &spec.mechanism {
            None => Mechanism::Linear,
            Some(m) => Mechanism::parse("mechanism", m)?,
        };
        for key in spec.jm.keys() {
            let known_position = key.parse::<usize>().ok().filter(|p| {
                formation
                    .jms()
                    .iter()
                    .any(|m| m.direction == active && m.position == *p)
            });
            let known_jm = formation
                .jm_by_name(key)
                .filter(|m| m.direction == active)
                .is_some();
            if known_position.is_none() && !known_jm {
                let names: Vec<String> = formation
                    .jms()
                    .iter()
                    .filter(|m| m.direction == active)
                    .map(|m| m.name.clone())
                    .collect();
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                let mut expected = vec!["a position along the chains (1, 2, ...)"];
                expected.extend(refs);
                return Err(SpecError::unknown(
                    "active JM or position",
                    "jm",
                    key,
                    &expected,
                ));
            }
        }
        let m = &formation.morphology;
        let mut waves = Vec::with_capacity(formation.jms().len());
        let mut deltas = Vec::with_capacity(formation.jms().len());
        for jm in formation.jms() {
            if jm.direction != active {
                waves.push(None);
                deltas.push(None);
                continue;
            }
            // Most specific wins: all JMs, then the position, then the JM by name.
            let position_key = jm.position.to_string();
            let levels = [
                ("".to_string(), Some(&spec.all)),
                (format!("jm.{position_key}."), spec.jm.get(&position_key)),
                (
                    format!("jm.{}.", jm.name),
                    spec.jm
                        .iter()
                        .find(|(k, _)| k.eq_ignore_ascii_case(&jm.name))
                        .map(|e| e.1),
                ),
            ];
            let (mut a_v, mut a_h, mut delta) = (None, None, None);
            for (prefix, level) in levels.iter().filter_map(|(p, l)| l.map(|l| (p, l))) {
                if let Some(v) = &level.a_v {
                    a_v = Some((v.radians(&format!("{prefix}A_v"))?, format!("{prefix}A_v")));
                }
                if let Some(v) = &level.a_h {
                    a_h = Some((v.radians(&format!("{prefix}A_h"))?, format!("{prefix}A_h")));
                    delta = None;
                }
                if let Some(v) = &level.delta {
                    let d = v.radians(&format!("{prefix}Delta"))?;
                    delta = Some((d, format!("{prefix}Delta")));
                    if level.a_h.is_none() {
                        a_h = None;
                    }
                }
            }
            let (mut a_v, mut field_v) = a_v.ok_or_else(|| {
                SpecError::invalid(
                    format!("A_v of {}", jm.name),
                    "missing",
                    "a pitch amplitude (or start from a `preset`)",
                )
            })?;
            let mut a_h_value = a_h.as_ref().map(|p| p.0).unwrap_or(0.0);
            let mut field_h = a_h.map(|p| p.1).unwrap_or_else(|| "A_h".into());
            if a_v < 0.0 {
                return Err(SpecError::out_of_range(
                    &field_v,
                    a_v,
                    "a non-negative amplitude",
                ));
            }
            let mut delta_value = None;
            if let Some((d, field_d)) = delta {
                let max = mechanism.max_delta();
                if !(0.0..=max + 1e-12).contains(&d) {
                    return Err(SpecError::out_of_range(
                        &field_d,
                        crate::angle::format_pi(d),
                        format!(
                            "[0, {}] for the {} mechanism",
                            crate::angle::format_pi(max),
                            mechanism.name()
                        ),
                    ));
                }
                let (v, h) = mechanism.joint_from_motor(a_v, d);
                a_v = v;
                a_h_value = h;
                field_h = format!("A_h (from {field_d} by the {} mechanism)", mechanism.name());
                field_v = format!("{field_v} (with {field_d})");
                delta_value = Some(d);
            }
            if a_h_value < 0.0 {
                return Err(SpecError::out_of_range(
                    &field_h,
                    a_h_value,
                    "a non-negative amplitude",
                ));
            }
            let (jv, jh) = (basis.to_joint(a_v), basis.to_joint(a_h_value));
            let limit = |field: &str, joint: f64, given: f64, lim: f64, what: &str| {
                if joint > lim + 1e-12 {
                    Err(SpecError::out_of_range(
                        field,
                        format!(
                            "{} ({:.2} deg per joint)",
                            crate::angle::format_pi(given),
                            joint.to_degrees()
                        ),
                        format!(
                            "at most the {what} limit {:.1} deg per universal joint ({:.1} deg in the {} basis)",
                            lim.to_degrees(),
                            basis.from_joint(lim).to_degrees(),
                            basis.name(),
                        ),
                    ))
                } else {
                    Ok(())
                }
            };
            limit(&field_v, jv, a_v, m.pitch_limit, "pitch")?;
            limit(&field_h, jh, a_h_value, m.yaw_limit, "yaw")?;
            waves.push(Some(Wave {
                a_v: jv,
                a_h: jh,
                phase: wrap(beta * (jm.position as f64 - 1.0)),
            }));
            deltas.push(delta_value);
        }
        Ok(Self {
            description: spec.description.clone().unwrap_or_else(|| name.clone()),
            name,
            active,
            basis,
            mechanism,
            w,
            beta,
            sigma,
            waves,
            deltas,
        })
    }

    /// A preset resolved against `formation`.
    pub fn preset(name: &str, formation: &Formation) -> Result<Self, SpecError> {
        Self::resolve(&presets::spec("gait", name)?, formation)
    }

    /// Period of one wave cycle, s.
    pub fn period(&self) -> f64 {
        TAU / self.w
    }

    /// The wave of JM `jm` (index into [`Formation::jms`]), `None` for inactive JMs.
    pub fn wave(&self, jm: usize) -> Option<&Wave> {
        self.waves.get(jm).and_then(Option::as_ref)
    }

    /// The Delta a JM's amplitudes were derived from, if they were.
    pub fn delta(&self, jm: usize) -> Option<f64> {
        self.deltas.get(jm).copied().flatten()
    }

    /// The commanded joint angles of JM `jm` at time `t` s (Eq. 1).
    pub fn targets(&self, jm: usize, t: f64) -> JointTargets {
        self.targets_at_phase(jm, self.w * t)
    }

    /// The commanded joint angles of JM `jm` at master phase `theta` (Eq. 1's w t), rad.
    pub fn targets_at_phase(&self, jm: usize, theta: f64) -> JointTargets {
        match self.wave(jm) {
            Some(wave) => {
                let (pitch, yaw) = wave.angles_at(theta, self.sigma);
                JointTargets::Active { pitch, yaw }
            }
            None => JointTargets::Inactive,
        }
    }

    /// Whether `other` commands the same motion (every wave parameter equal; names and
    /// descriptions aside): the key of the engines' per-gait caches.
    pub fn same_motion(&self, other: &Gait) -> bool {
        self.active == other.active
            && self.mechanism == other.mechanism
            && self.w.to_bits() == other.w.to_bits()
            && self.beta.to_bits() == other.beta.to_bits()
            && self.sigma.to_bits() == other.sigma.to_bits()
            && self.waves == other.waves
            && self.deltas == other.deltas
    }

    /// The motor-level wave of JM `jm`: per-JM amplitudes through the gait's mechanism.
    /// `None` for inactive JMs and for waves the mechanism cannot make (linear: A_h > A_v).
    pub fn motor_wave(&self, jm: usize) -> Option<MotorWave> {
        let w = self.wave(jm)?;
        let (a_v, a_h) = (2.0 * w.a_v, 2.0 * w.a_h);
        match self.delta(jm) {
            // Keep the Delta the gait was written with (exact, not re-derived).
            Some(d) => {
                let a = match self.mechanism {
                    Mechanism::Linear => a_v,
                    Mechanism::Ideal => a_v.hypot(a_h),
                };
                Some(MotorWave {
                    a_m: a * GEAR_RATIO,
                    delta: d,
                    psi: w.phase - 0.5 * d,
                })
            }
            None => MotorWave::for_joint(self.mechanism, a_v, a_h, w.phase),
        }
    }

    /// Motor angle targets (phi_1, phi_2) of JM `jm` at time `t` s, rad.
    pub fn motor_targets(&self, jm: usize, t: f64) -> Option<(f64, f64)> {
        self.motor_wave(jm).map(|m| m.targets(self.w, t))
    }
}

/// Applies `preset` inheritance: the preset's spec with `spec` laid over it.
pub fn inherit(spec: &GaitSpec) -> Result<GaitSpec, SpecError> {
    match &spec.preset {
        None => Ok(spec.clone()),
        Some(name) => {
            let mut base = presets::spec("preset", name)?;
            base.overlay(spec);
            Ok(base)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn imc() -> Formation {
        Formation::imc()
    }

    #[test]
    fn fig9a_matches_table_1() {
        let f = imc();
        let g = Gait::preset("fig9a", &f).unwrap();
        for jm in f.jms() {
            let k = f.jms().iter().position(|m| m == jm).unwrap();
            match (jm.direction, g.wave(k)) {
                (Direction::Y, Some(w)) => {
                    assert!((w.a_v - PI / 40.0).abs() < 1e-15);
                    assert!((w.a_h - PI / 60.0).abs() < 1e-15);
                    let want = if jm.position == 1 { 0.0 } else { 1.5 * PI };
                    assert!((w.phase - want).abs() < 1e-12, "{}", jm.name);
                }
                (Direction::X, None) => {}
                other => panic!("{}: {other:?}", jm.name),
            }
        }
    }

    #[test]
    fn table4_derives_a_h_from_delta_per_module() {
        let f = imc();
        let g = Gait::preset("table4", &f).unwrap();
        let first = f.jms().iter().position(|m| m.name == "Mjy1").unwrap();
        let second = f.jms().iter().position(|m| m.name == "Mjy2").unwrap();
        // Per JM 0.192pi and 0.048pi: per joint half of it.
        assert!((g.wave(first).unwrap().a_h - 0.096 * PI).abs() < 1e-12);
        assert!((g.wave(second).unwrap().a_h - 0.024 * PI).abs() < 1e-12);
        assert!((g.wave(first).unwrap().a_v - 0.12 * PI).abs() < 1e-12);
        let m = g.motor_wave(first).unwrap();
        assert!((m.a_m - 4.8 * 0.24 * PI).abs() < 1e-12 && (m.delta - 0.4 * PI).abs() < 1e-12);
    }

    #[test]
    fn amplitude_beyond_joint_limit_names_field_and_value() {
        let f = imc();
        let mut s = presets::spec("gait", "fig9a").unwrap();
        s.set("A_v=0.5pi").unwrap();
        let err = Gait::resolve(&s, &f).unwrap_err().to_string();
        assert!(
            err.contains("A_v") && err.contains("0.5pi") && err.contains("60.0 deg"),
            "{err}"
        );
    }

    #[test]
    fn unknown_jm_and_delta_out_of_range_are_errors() {
        let f = imc();
        let mut s = presets::spec("gait", "fig9a").unwrap();
        s.set("Mjx1.A_h=0.1").unwrap();
        let err = Gait::resolve(&s, &f).unwrap_err().to_string();
        assert!(err.contains("Mjx1") && err.contains("Mjy1"), "{err}");
        let mut s = presets::spec("gait", "table2").unwrap();
        s.set("Delta=0.8pi").unwrap();
        let err = Gait::resolve(&s, &f).unwrap_err().to_string();
        assert!(
            err.contains("Delta") && err.contains("0.8pi") && err.contains("0.5pi"),
            "{err}"
        );
    }

    #[test]
    fn preset_inheritance_overrides_values() {
        let f = imc();
        let s =
            GaitSpec::from_toml("preset = \"fig9a\"\nsigma = \"1.5pi\"\n[jm.2]\nA_h = \"pi/64\"")
                .unwrap();
        let g = Gait::resolve(&s, &f).unwrap();
        assert!((g.sigma - 1.5 * PI).abs() < 1e-12);
        assert!((g.beta - 1.5 * PI).abs() < 1e-12);
        let second = f.jms().iter().position(|m| m.name == "Mjy2").unwrap();
        assert!((g.wave(second).unwrap().a_h - PI / 64.0).abs() < 1e-15);
    }
}
