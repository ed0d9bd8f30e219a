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

pub use mechanism::{Mechanism, MotorWave, YawLead, GEAR_RATIO};
pub use spec::{AmplitudeSpec, AngleValue, GaitSpec, SETTABLE};
pub use wave::Wave;

use crate::error::SpecError;
use crate::formation::{Direction, Formation};
use std::f64::consts::{PI, TAU};

/// The smallest temporal frequency w, rad/s: a period of 73 days (a smaller, subnormal w
/// made the period infinite).
pub const MIN_W: f64 = 1e-6;
/// The largest temporal frequency w, rad/s.
pub const MAX_W: f64 = 100.0;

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
    /// The JMs' names (`Mjy1`), for the errors of the motor level.
    jm_names: Vec<String>,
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
        if !(MIN_W..=MAX_W).contains(&w) {
            return Err(SpecError::out_of_range(
                "w",
                w,
                format!(
                    "a temporal frequency in [{MIN_W:e}, {MAX_W}] rad/s (a period of at most \
                     {:.0} days)",
                    TAU / MIN_W / 86_400.0
                ),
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
        if !formation.jms().iter().any(|m| m.direction == active) {
            let other = active.other();
            return Err(SpecError::out_of_range(
                "active",
                format!("\"{}\"", active.letter()),
                format!(
                    "a direction with JMs: formation `{}` has no JM along {}_b, only along {}_b \
                     (`active = \"{}\"`)",
                    formation.name,
                    active.letter().to_ascii_uppercase(),
                    other.letter().to_ascii_uppercase(),
                    other.letter(),
                ),
            ));
        }
        let positions: std::collections::BTreeSet<usize> = formation
            .jms()
            .iter()
            .filter(|m| m.direction == active)
            .map(|m| m.position)
            .collect();
        for key in spec.jm.keys() {
            let known_position = key.parse::<usize>().ok().filter(|p| positions.contains(p));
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
                let list: Vec<String> = positions.iter().map(usize::to_string).collect();
                let positions = format!(
                    "a position along the {}-chains of formation `{}` ({})",
                    active.letter().to_ascii_uppercase(),
                    formation.name,
                    list.join(", ")
                );
                let mut expected = vec![positions.as_str()];
                expected.extend(names.iter().map(String::as_str));
                return Err(SpecError::unknown(
                    "active JM or position",
                    format!("jm.{key}"),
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
            jm_names: formation.jms().iter().map(|m| m.name.clone()).collect(),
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

    /// The motor-level wave of JM `jm`: per-JM amplitudes through the gait's mechanism,
    /// the sign of Delta from sigma ([`YawLead`]). `Ok(None)` only for inactive JMs.
    ///
    /// An error when the mechanism cannot make the JM's wave: a sigma other than 0.5 pi
    /// and 1.5 pi (naming `sigma`), or with the linear mechanism A_h > A_v (naming the JM,
    /// its A_h and A_v, and the most the mechanism makes).
    pub fn motor_wave(&self, jm: usize) -> Result<Option<MotorWave>, SpecError> {
        let Some(w) = self.wave(jm) else {
            return Ok(None);
        };
        let lead = YawLead::of_sigma(self.sigma)?;
        let (a_v, a_h) = (2.0 * w.a_v, 2.0 * w.a_h);
        match self.delta(jm) {
            // Keep the Delta the gait was written with (exact, not re-derived).
            Some(d) => {
                let a = match self.mechanism {
                    Mechanism::Linear => a_v,
                    Mechanism::Ideal => a_v.hypot(a_h),
                };
                Ok(Some(MotorWave::new(a, d, w.phase, lead)))
            }
            None => MotorWave::for_wave(self.mechanism, a_v, a_h, w.phase, lead)
                .map(Some)
                .ok_or_else(|| self.beyond_mechanism(jm, w)),
        }
    }

    /// The error of a JM whose A_h the (linear) mechanism cannot make.
    fn beyond_mechanism(&self, jm: usize, w: &Wave) -> SpecError {
        let name = self.jm_names.get(jm).map(String::as_str).unwrap_or("?");
        let shown = |a: f64| {
            format!(
                "{} ({:.2} deg per joint)",
                crate::angle::format_pi(self.basis.from_joint(a)),
                a.to_degrees()
            )
        };
        SpecError::out_of_range(
            format!("{name}.A_h"),
            format!("{} with A_v = {}", shown(w.a_h), shown(w.a_v)),
            format!(
                "at most A_h = A_v = {} at the motor level with the {} mechanism \
                 (A_h = Delta A_v / (pi/2), Delta <= pi/2): lower A_h, raise A_v, or use \
                 `mechanism = \"ideal\"` (A = hypot(A_v, A_h), Delta = 2 atan2(A_h, A_v), any A_h)",
                shown(w.a_v),
                self.mechanism.name(),
            ),
        )
    }

    /// Motor angle targets (phi_1, phi_2) of JM `jm` at time `t` s, rad; `Ok(None)` for
    /// inactive JMs, an error as [`Gait::motor_wave`].
    pub fn motor_targets(&self, jm: usize, t: f64) -> Result<Option<(f64, f64)>, SpecError> {
        Ok(self.motor_wave(jm)?.map(|m| m.targets(self.w, t)))
    }

    /// Whether every active JM has a motor wave ([`Gait::motor_wave`]): the check before
    /// anything runs at the motor level (the CAN frames, the firmware drive, motor columns).
    pub fn check_motor_level(&self) -> Result<(), SpecError> {
        for jm in 0..self.waves.len() {
            self.motor_wave(jm)?;
        }
        Ok(())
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
        let m = g.motor_wave(first).unwrap().unwrap();
        assert!((m.a_m - 4.8 * 0.24 * PI).abs() < 1e-12 && (m.delta - 0.4 * PI).abs() < 1e-12);
    }

    fn gait(preset: &str, sets: &[&str], f: &Formation) -> Result<Gait, SpecError> {
        let mut s = presets::spec("gait", preset).unwrap();
        for set in sets {
            s.set(set).unwrap();
        }
        Gait::resolve(&s, f)
    }

    /// The ideal differential of the motor targets against Eq. 1, per JM: the largest
    /// difference of pitch and yaw over a cycle.
    fn ideal_differential_error(g: &Gait) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 0..g.waves.len() {
            let Some(w) = g.wave(k) else { continue };
            for i in 0..40 {
                let t = g.period() * i as f64 / 40.0;
                let (p1, p2) = g.motor_targets(k, t).unwrap().unwrap();
                let (pitch, yaw) = MotorWave::ideal_joint_angles(p1, p2);
                let (want_p, want_y) = w.angles(g.w, g.sigma, t);
                worst = worst
                    .max((pitch - 2.0 * want_p).abs())
                    .max((yaw - 2.0 * want_y).abs());
            }
        }
        worst
    }

    #[test]
    fn ideal_motor_targets_give_the_gait_wave_with_sigma_half_pi() {
        let f = imc();
        for preset in ["table3", "table4", "fig9a"] {
            let g = gait(preset, &["mechanism=ideal"], &f).unwrap();
            assert!(ideal_differential_error(&g) < 1e-12, "{preset}");
        }
    }

    #[test]
    fn ideal_motor_targets_give_the_gait_wave_with_sigma_three_halves_pi() {
        // Today the motor path ignored sigma: 1.5 pi sent the frames of 0.5 pi.
        let f = imc();
        for preset in ["table3", "table4", "fig9a"] {
            let g = gait(preset, &["mechanism=ideal", "sigma=1.5pi"], &f).unwrap();
            assert!(ideal_differential_error(&g) < 1e-12, "{preset}");
            let half = gait(preset, &["mechanism=ideal"], &f).unwrap();
            for k in 0..g.waves.len() {
                if let (Some(a), Some(b)) = (g.motor_wave(k).unwrap(), half.motor_wave(k).unwrap())
                {
                    assert!((a.delta + b.delta).abs() < 1e-15, "Delta negated");
                    assert_eq!(a.a_m, b.a_m);
                }
            }
        }
    }

    #[test]
    fn linear_motor_waves_lead_the_yaw_by_sigma() {
        // The linear mechanism's amplitudes are not the ideal differential's, but the yaw
        // of its motor wave has the gait's phase sigma for both sigmas.
        let f = imc();
        for sigma in [0.5 * PI, 1.5 * PI] {
            let g = gait("table3", &[&format!("sigma={sigma}")], &f).unwrap();
            for k in (0..g.waves.len()).filter(|&k| g.wave(k).is_some()) {
                let w = g.wave(k).unwrap();
                let mut dot = 0.0;
                let mut norm = (0.0, 0.0);
                for i in 0..64 {
                    let t = g.period() * i as f64 / 64.0;
                    let (p1, p2) = g.motor_targets(k, t).unwrap().unwrap();
                    let yaw = MotorWave::ideal_joint_angles(p1, p2).1;
                    let want = (g.w * t + w.phase + sigma).sin();
                    dot += yaw * want;
                    norm.0 += yaw * yaw;
                    norm.1 += want * want;
                }
                let correlation = dot / (norm.0 * norm.1).sqrt();
                assert!(
                    (correlation - 1.0).abs() < 1e-9,
                    "sigma {sigma}: {correlation}"
                );
            }
        }
    }

    #[test]
    fn any_other_sigma_is_a_motor_level_error() {
        let f = imc();
        let g = gait("table3", &["sigma=0.25pi"], &f).unwrap();
        let err = g.check_motor_level().unwrap_err().to_string();
        assert!(
            err.contains("`sigma`") && err.contains("0.25pi") && err.contains("0.5pi or 1.5pi"),
            "{err}"
        );
        // The joint level is fine.
        assert!(g
            .wave(f.jms().iter().position(|m| m.name == "Mjx1").unwrap())
            .is_some());
    }

    #[test]
    fn a_h_above_a_v_with_the_linear_mechanism_is_a_motor_level_error() {
        // Today: `None`, which the CAN frames sent as a_m = 0 for every JM.
        let f = imc();
        let g = gait("fig9a", &["A_h=5deg"], &f).unwrap();
        let err = g.check_motor_level().unwrap_err().to_string();
        assert!(
            err.contains("`Mjy1.A_h`")
                && err.contains("5.00 deg per joint")
                && err.contains("A_v = pi/40 (4.50 deg per joint)")
                && err.contains("at most A_h = A_v")
                && err.contains("mechanism = \"ideal\""),
            "{err}"
        );
        let k = f.jms().iter().position(|m| m.name == "Mjy1").unwrap();
        assert!(g.motor_wave(k).is_err() && g.motor_targets(k, 1.0).is_err());
        // Inactive JMs have no motor wave and no error.
        let x = f.jms().iter().position(|m| m.name == "Mjx1").unwrap();
        assert_eq!(g.motor_wave(x), Ok(None));
        // The ideal mechanism makes it.
        let g = gait("fig9a", &["A_h=5deg", "mechanism=ideal"], &f).unwrap();
        assert!(g.check_motor_level().is_ok());
        assert!(ideal_differential_error(&g) < 1e-12);
    }

    #[test]
    fn a_tiny_w_is_an_error_not_an_infinite_period() {
        // Found by tests/fuzz_specs.rs: w = 1e-320 gave period = inf and NaN positions.
        let f = imc();
        let s = GaitSpec::from_toml("preset = \"fig9a\"\nw = 1e-320").unwrap();
        let err = Gait::resolve(&s, &f).unwrap_err().to_string();
        assert!(
            err.contains("`w`") && err.contains("[1e-6, 100] rad/s"),
            "{err}"
        );
        assert!(gait("fig9a", &["w=1e-6"], &f).unwrap().period().is_finite());
    }

    #[test]
    fn a_formation_without_active_jms_is_an_error_naming_active() {
        // Today: v_x NaN in `predict` and trajectory.csv.
        let f = Formation::from_toml("rows = 1\ncolumns = 3").unwrap();
        let err = gait("fig9a", &[], &f).unwrap_err().to_string();
        assert!(
            err.contains("`active`") && err.contains("\"y\"") && err.contains("active = \"x\""),
            "{err}"
        );
        assert!(gait("fig9a", &["active=x"], &f).is_ok());
    }

    #[test]
    fn a_position_the_chains_do_not_have_lists_the_ones_they_have() {
        // Today: "unknown ... `2` ...: expected one of a position along the chains (1, 2, ...)".
        let f = Formation::from_toml("rows = 2\ncolumns = 4").unwrap();
        let s = GaitSpec::from_toml("preset = \"fig9a\"\n[jm.2]\nA_h = \"pi/64\"").unwrap();
        let err = Gait::resolve(&s, &f).unwrap_err().to_string();
        assert!(
            err.contains("`jm.2`") && err.contains("(1)") && !err.contains("1, 2"),
            "{err}"
        );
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
