//! The two-motor joint mechanism (Figs. 3-4; "Experiment with prototype"; docs/model.md,
//! "3. The joint mechanism"): motor amplitude A_m and phase difference Delta to joint
//! amplitudes A_v, A_h.
//!
//! Motor angles phi_1 = A_m sin(w t + psi), phi_2 = A_m sin(w t + psi + Delta); the joint
//! amplitude is A = A_m / 4.8. Amplitudes A, A_v, A_h here are per JM (the CM-to-CM angle,
//! the basis of Tables 2-4): our reading of the paper's "A_v = A".
//!
//! The differential makes pitch = (phi_1 + phi_2) / 2 and yaw = (phi_2 - phi_1) / 2 (per
//! JM, over 4.8): with psi = phase - Delta / 2 the yaw leads the pitch by a quarter turn,
//! sigma = pi/2, for Delta > 0. Negating Delta (the motors' phase difference reversed)
//! negates the yaw: sigma = 3 pi/2 ([`YawLead`]). No other sigma can be made.

use crate::angle::format_pi;
use crate::error::SpecError;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Gear ratio between motor and joint, A = A_m / 4.8 (paper, "Experiment with prototype").
pub const GEAR_RATIO: f64 = 4.8;

/// Which mapping between motor and joint level a result used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mechanism {
    /// The paper's approximation: A_v = A, A_h = Delta A_v / (0.5 pi), 0 <= Delta <= pi/2.
    #[default]
    Linear,
    /// The ideal differential: A_v = A cos(Delta/2), A_h = A sin(Delta/2), 0 <= Delta <= pi.
    Ideal,
}

impl Mechanism {
    /// `linear` or `ideal`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Ideal => "ideal",
        }
    }

    /// Parses `linear` / `ideal`.
    pub fn parse(field: &str, s: &str) -> Result<Self, SpecError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "linear" => Ok(Self::Linear),
            "ideal" => Ok(Self::Ideal),
            _ => Err(SpecError::unknown(
                "mechanism",
                field,
                s,
                &["linear", "ideal"],
            )),
        }
    }

    /// The largest Delta the mapping covers, rad.
    pub fn max_delta(self) -> f64 {
        match self {
            Self::Linear => FRAC_PI_2,
            Self::Ideal => PI,
        }
    }

    /// Joint amplitudes (A_v, A_h) from the amplitude A = A_m / 4.8 and Delta.
    pub fn joint_from_motor(self, a: f64, delta: f64) -> (f64, f64) {
        match self {
            Self::Linear => (a, delta * a / FRAC_PI_2),
            Self::Ideal => (a * (0.5 * delta).cos(), a * (0.5 * delta).sin()),
        }
    }

    /// The amplitude A = A_m / 4.8 and Delta that give joint amplitudes (A_v, A_h) >= 0.
    ///
    /// Linear: Delta = 0.5 pi A_h / A_v (needs A_h <= A_v, or A_v = 0 only with A_h = 0).
    /// Ideal: A = hypot(A_v, A_h), Delta = 2 atan2(A_h, A_v).
    pub fn motor_from_joint(self, a_v: f64, a_h: f64) -> Option<(f64, f64)> {
        match self {
            Self::Linear => {
                if a_v <= 0.0 {
                    (a_h == 0.0).then_some((0.0, 0.0))
                } else {
                    let delta = FRAC_PI_2 * a_h / a_v;
                    (delta <= FRAC_PI_2 + 1e-12).then_some((a_v, delta))
                }
            }
            Self::Ideal => Some((a_v.hypot(a_h), 2.0 * a_h.atan2(a_v))),
        }
    }
}

/// The yaw lead sigma of Eq. 1 the two-motor mechanism can make: a quarter turn
/// (sigma = pi/2, Delta >= 0) or three quarters (sigma = 3 pi/2, Delta negated).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YawLead {
    /// sigma = 0.5 pi: motor 2 leads motor 1 by |Delta|.
    #[default]
    Quarter,
    /// sigma = 1.5 pi: motor 2 lags motor 1 by |Delta| (the motor wave's Delta < 0).
    ThreeQuarters,
}

impl YawLead {
    /// Tolerance on sigma, rad (`270deg` and `1.5pi` differ in the last bits).
    const TOLERANCE: f64 = 1e-9;

    /// The lead of a gait's sigma (rad, any multiple of 2 pi); any other value than
    /// 0.5 pi and 1.5 pi is an error naming `sigma`, its value and the allowed values.
    pub fn of_sigma(sigma: f64) -> Result<Self, SpecError> {
        let r = sigma.rem_euclid(TAU);
        if (r - FRAC_PI_2).abs() < Self::TOLERANCE {
            Ok(Self::Quarter)
        } else if (r - 3.0 * FRAC_PI_2).abs() < Self::TOLERANCE {
            Ok(Self::ThreeQuarters)
        } else {
            Err(SpecError::out_of_range(
                "sigma",
                if sigma.is_finite() {
                    format_pi(sigma)
                } else {
                    sigma.to_string()
                },
                "0.5pi or 1.5pi at the motor level: the two-motor mechanism makes the yaw lead \
                 the pitch by a quarter turn (Delta >= 0) or, with Delta negated, three quarters; \
                 other values only at the joint level (`predict`, `simulate` with the shape \
                 engines or the rapier servos)",
            ))
        }
    }

    /// +1 for [`YawLead::Quarter`], -1 for [`YawLead::ThreeQuarters`]: the sign of the
    /// motor wave's Delta.
    pub fn sign(self) -> f64 {
        match self {
            Self::Quarter => 1.0,
            Self::ThreeQuarters => -1.0,
        }
    }

    /// sigma, rad: 0.5 pi or 1.5 pi.
    pub fn sigma(self) -> f64 {
        match self {
            Self::Quarter => FRAC_PI_2,
            Self::ThreeQuarters => 3.0 * FRAC_PI_2,
        }
    }
}

/// The motor-level description of one JM's wave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorWave {
    /// Motor amplitude A_m, rad (motor shaft).
    pub a_m: f64,
    /// Phase difference Delta between motor 2 and motor 1, rad: >= 0 for sigma = 0.5 pi,
    /// <= 0 for sigma = 1.5 pi.
    pub delta: f64,
    /// Phase psi of motor 1, rad.
    pub psi: f64,
}

impl MotorWave {
    /// The motor wave that realises a JM wave of pitch phase `phase` (= beta (k-1)) with
    /// joint amplitudes (A_v, A_h) under `mechanism`.
    ///
    /// psi = phase - Delta/2: the ideal differential's pitch, (phi_1 + phi_2)/2, then has
    /// the gait's phase and its yaw, (phi_2 - phi_1)/2, leads it by sigma = pi/2 (for
    /// sigma = 1.5 pi: [`MotorWave::for_wave`]). None when the mechanism cannot make the
    /// amplitudes (linear: A_h > A_v).
    pub fn for_joint(mechanism: Mechanism, a_v: f64, a_h: f64, phase: f64) -> Option<Self> {
        Self::for_wave(mechanism, a_v, a_h, phase, YawLead::Quarter)
    }

    /// The motor wave that realises a JM wave of pitch phase `phase`, joint amplitudes
    /// (A_v, A_h) per JM and yaw lead `lead` under `mechanism`; None when the mechanism
    /// cannot make the amplitudes (linear: A_h > A_v).
    pub fn for_wave(
        mechanism: Mechanism,
        a_v: f64,
        a_h: f64,
        phase: f64,
        lead: YawLead,
    ) -> Option<Self> {
        let (a, delta) = mechanism.motor_from_joint(a_v, a_h)?;
        Some(Self::new(a, delta, phase, lead))
    }

    /// The motor wave of amplitude A = A_m / 4.8 (per JM), motor phase difference
    /// magnitude `delta` >= 0 and pitch phase `phase`, with the sign of Delta of `lead`:
    /// Delta = +-delta, psi = phase - Delta / 2.
    pub fn new(a: f64, delta: f64, phase: f64, lead: YawLead) -> Self {
        let delta = lead.sign() * delta;
        Self {
            a_m: a * GEAR_RATIO,
            delta,
            psi: phase - 0.5 * delta,
        }
    }

    /// Motor angle targets (phi_1, phi_2) at time `t` s for temporal frequency `w` rad/s.
    pub fn targets(&self, w: f64, t: f64) -> (f64, f64) {
        let x = w * t + self.psi;
        (self.a_m * x.sin(), self.a_m * (x + self.delta).sin())
    }

    /// Joint angles (pitch, yaw) per JM of the ideal differential from motor angles:
    /// pitch = (phi_1 + phi_2) / (2 * 4.8), yaw = (phi_2 - phi_1) / (2 * 4.8).
    pub fn ideal_joint_angles(phi_1: f64, phi_2: f64) -> (f64, f64) {
        (
            0.5 * (phi_1 + phi_2) / GEAR_RATIO,
            0.5 * (phi_2 - phi_1) / GEAR_RATIO,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_approximation_reproduces_tables_2_to_4() {
        let a_v = 0.24 * PI;
        for (delta, a_h) in [(0.25, 0.12), (0.4, 0.192), (0.1, 0.048)] {
            let (v, h) = Mechanism::Linear.joint_from_motor(a_v, delta * PI);
            assert!((v - a_v).abs() < 1e-15);
            assert!((h - a_h * PI).abs() < 1e-12, "Delta {delta}pi: {h}");
        }
    }

    #[test]
    fn ideal_differential_ratio_is_tan_half_delta() {
        for delta in [0.1, 0.25, 0.4, 0.5, 0.9] {
            let d = delta * PI;
            let (v, h) = Mechanism::Ideal.joint_from_motor(1.3, d);
            assert!((h / v - (0.5 * d).tan()).abs() < 1e-12);
            assert!((v.hypot(h) - 1.3).abs() < 1e-12);
        }
        // Delta = 0: pure pitch; Delta = pi: pure yaw.
        let (v, h) = Mechanism::Ideal.joint_from_motor(1.0, 0.0);
        assert_eq!((v, h), (1.0, 0.0));
        let (v, h) = Mechanism::Ideal.joint_from_motor(1.0, PI);
        assert!(v.abs() < 1e-15 && (h - 1.0).abs() < 1e-15);
    }

    #[test]
    fn motor_and_joint_levels_round_trip() {
        for m in [Mechanism::Linear, Mechanism::Ideal] {
            let (a_v, a_h) = (0.24 * PI, 0.12 * PI);
            let (a, d) = m.motor_from_joint(a_v, a_h).unwrap();
            let (v, h) = m.joint_from_motor(a, d);
            assert!((v - a_v).abs() < 1e-12 && (h - a_h).abs() < 1e-12, "{m:?}");
        }
        assert!(Mechanism::Linear.motor_from_joint(0.1, 0.2).is_none());
    }

    /// The ideal mechanism's joint angles from the motor targets of `m` follow the gait
    /// wave with yaw lead `sigma`.
    fn assert_gives_the_wave(
        m: &MotorWave,
        (a_v, a_h, phase, w): (f64, f64, f64, f64),
        sigma: f64,
    ) {
        for k in 0..20 {
            let t = k as f64 * 1.7;
            let (p1, p2) = m.targets(w, t);
            let (pitch, yaw) = MotorWave::ideal_joint_angles(p1, p2);
            let x = w * t + phase;
            assert!((pitch - a_v * x.sin()).abs() < 1e-12);
            assert!((yaw - a_h * (x + sigma).sin()).abs() < 1e-12);
        }
    }

    #[test]
    fn ideal_motor_targets_give_the_gait_wave_with_sigma_half_pi() {
        let (a_v, a_h, phase, w) = (0.24 * PI, 0.12 * PI, 1.5 * PI, 0.05 * PI);
        let m = MotorWave::for_joint(Mechanism::Ideal, a_v, a_h, phase).unwrap();
        assert_gives_the_wave(&m, (a_v, a_h, phase, w), FRAC_PI_2);
    }

    #[test]
    fn ideal_motor_targets_give_the_gait_wave_with_sigma_three_halves_pi() {
        let (a_v, a_h, phase, w) = (0.24 * PI, 0.12 * PI, 1.5 * PI, 0.05 * PI);
        let lead = YawLead::of_sigma(1.5 * PI).unwrap();
        let m = MotorWave::for_wave(Mechanism::Ideal, a_v, a_h, phase, lead).unwrap();
        assert!(m.delta < 0.0);
        assert_gives_the_wave(&m, (a_v, a_h, phase, w), 1.5 * PI);
    }

    #[test]
    fn only_a_quarter_or_three_quarter_yaw_lead_is_a_motor_wave() {
        assert_eq!(YawLead::of_sigma(0.5 * PI), Ok(YawLead::Quarter));
        assert_eq!(
            YawLead::of_sigma(270f64.to_radians()),
            Ok(YawLead::ThreeQuarters)
        );
        assert_eq!(YawLead::of_sigma(-0.5 * PI), Ok(YawLead::ThreeQuarters));
        for sigma in [0.0, PI, 0.25 * PI, f64::NAN] {
            let err = YawLead::of_sigma(sigma).unwrap_err().to_string();
            assert!(
                err.contains("`sigma`") && err.contains("0.5pi or 1.5pi"),
                "{err}"
            );
        }
    }
}
