//! The gaits a controller chooses from: a lattice over the parameters of Eq. 1.
//!
//! Eq. 9 splits the mesh's motion by parameter: the speed along the active chains comes
//! from A_v and beta, the speed across them from A_h and sigma, the turning rate from the
//! A_h gradient along the chains, and either the X- or the Y-chains can be active. A
//! lattice point fixes all of them: the active chains, beta, sigma, a pitch amplitude
//! A_v (the same for every JM), a mean yaw amplitude A_h and its gradient g. JM position p
//! of n along a chain gets A_h (1 + g c_p), with c_p running linearly from -1 (p = 1) to
//! +1 (p = n). Amplitudes per universal joint (joint basis), rad.

use crate::error::ControlError;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use wormesh_core::{Direction, Formation, Gait, GaitSpec, SpecError};

/// One gait of the lattice, by its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitParams {
    /// The active chains: `'x'` or `'y'`.
    pub active: char,
    /// Phase shift beta, rad.
    pub beta: f64,
    /// Phase difference sigma, rad (0.5 pi or 1.5 pi: what the mechanism makes).
    pub sigma: f64,
    /// Pitch amplitude of every active JM, rad per joint.
    pub a_v: f64,
    /// Mean yaw amplitude over the chain's positions, rad per joint.
    pub a_h: f64,
    /// Gradient g of the yaw amplitude along the chains, in [-1, 1].
    pub gradient: f64,
}

impl GaitParams {
    /// The active chains as a [`Direction`]; an error for a letter other than x or y.
    pub fn direction(&self) -> Result<Direction, ControlError> {
        match self.active {
            'x' => Ok(Direction::X),
            'y' => Ok(Direction::Y),
            other => Err(ControlError::invalid(
                "active",
                other,
                "\"x\" or \"y\" (the active chains)",
            )),
        }
    }

    /// The yaw amplitude of JM position `p` (1-based) of `n` along a chain, rad.
    pub fn a_h_at(&self, p: usize, n: usize) -> f64 {
        let c = if n > 1 {
            2.0 * (p as f64 - 1.0) / (n as f64 - 1.0) - 1.0
        } else {
            0.0
        };
        self.a_h * (1.0 + self.gradient * c)
    }

    /// The gait at temporal frequency `w` rad/s on `formation` (resolved as any spec is:
    /// joint limits checked).
    pub fn gait(&self, formation: &Formation, w: f64) -> Result<Gait, ControlError> {
        let direction = self.direction()?;
        let mut spec = GaitSpec {
            name: Some(self.label()),
            description: Some(format!("controller gait: {}", self.label())),
            ..GaitSpec::default()
        };
        let number = |v: f64| format!("{v:e}");
        let mut set = |s: String| spec.set(&s).map_err(ControlError::Gait);
        set(format!("active={}", self.active))?;
        set(format!("w={}", number(w)))?;
        set(format!("beta={}", number(self.beta)))?;
        set(format!("sigma={}", number(self.sigma)))?;
        set(format!("A_v={}", number(self.a_v)))?;
        let positions = positions(formation, direction);
        let n = positions.last().copied().unwrap_or(1);
        for p in positions {
            set(format!("A_h{p}={}", number(self.a_h_at(p, n))))?;
        }
        let gait = Gait::resolve(&spec, formation).map_err(ControlError::Gait)?;
        gait.check_motor_level().map_err(ControlError::Gait)?;
        Ok(gait)
    }

    /// A short name: chains, beta and sigma in pi, amplitudes in degrees, gradient.
    pub fn label(&self) -> String {
        format!(
            "{}-chains beta {:.2}pi sigma {:.1}pi A_v {:.1}deg A_h {:.1}deg g {:+.2}",
            self.active.to_ascii_uppercase(),
            self.beta / PI,
            self.sigma / PI,
            self.a_v.to_degrees(),
            self.a_h.to_degrees(),
            self.gradient
        )
    }
}

/// The JM positions (1, 2, ...) along the chains of direction `d` in `formation`.
pub fn positions(formation: &Formation, d: Direction) -> Vec<usize> {
    let mut p: Vec<usize> = formation
        .jms()
        .iter()
        .filter(|m| m.direction == d)
        .map(|m| m.position)
        .collect();
    p.sort_unstable();
    p.dedup();
    p
}

/// The parameter values a controller's gaits are drawn from (every combination).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lattice {
    /// Temporal frequency of every gait, rad/s.
    pub w: f64,
    /// The largest pitch amplitude, rad per joint.
    pub a_v_max: f64,
    /// Phase shifts beta, rad.
    pub betas: Vec<f64>,
    /// Amplitude scales in (0, 1]: A_v = scale a_v_max.
    pub scales: Vec<f64>,
    /// Ratios A_h / A_v in [0, 1] (0: the pedal wave, no sigma or gradient).
    pub ratios: Vec<f64>,
    /// Gradients g of A_h along the chains, in [-1, 1].
    pub gradients: Vec<f64>,
}

/// Most gaits a lattice may hold (each is measured once when a table is made).
pub const MAX_LATTICE: usize = 20_000;

impl Lattice {
    /// The default: w = 0.5 pi rad/s (the paper's simulations), A_v up to Table 3's
    /// 0.12 pi per joint, beta every pi/4 but 0 (where the pedal wave is not
    /// quasi-static), four amplitude scales, A_h / A_v of 0 (pedal), 0.25 and 0.5
    /// (Table 3), five gradients (Table 4's is 0.6).
    pub fn standard() -> Self {
        Self {
            w: 0.5 * PI,
            a_v_max: 0.12 * PI,
            betas: (1..8).map(|k| k as f64 * 0.25 * PI).collect(),
            scales: vec![1.0, 0.7, 0.45, 0.25],
            ratios: vec![0.0, 0.25, 0.5],
            gradients: vec![-0.8, -0.4, 0.0, 0.4, 0.8],
        }
    }

    /// A small lattice for quick tables and tests.
    pub fn coarse() -> Self {
        Self {
            betas: vec![0.5 * PI, PI, 1.5 * PI],
            scales: vec![1.0, 0.45],
            ratios: vec![0.0, 0.5],
            gradients: vec![-0.8, 0.0, 0.8],
            ..Self::standard()
        }
    }

    /// The lattice named `name` (`standard` or `coarse`).
    pub fn named(name: &str) -> Result<Self, ControlError> {
        match name {
            "standard" => Ok(Self::standard()),
            "coarse" => Ok(Self::coarse()),
            other => Err(ControlError::invalid(
                "--lattice",
                other,
                "`standard` or `coarse`",
            )),
        }
    }

    /// Checks every value against its range and the lattice's size.
    pub fn check(&self) -> Result<(), ControlError> {
        let all = |field: &str, values: &[f64], lo: f64, hi: f64, allowed: &str| {
            if values.is_empty() {
                return Err(ControlError::invalid(field, "[]", allowed));
            }
            match values
                .iter()
                .find(|v| !(v.is_finite() && (lo..=hi).contains(*v)))
            {
                Some(v) => Err(ControlError::invalid(field, v, allowed)),
                None => Ok(()),
            }
        };
        all(
            "w",
            &[self.w],
            1e-3,
            20.0,
            "a frequency in [1e-3, 20] rad/s",
        )?;
        all(
            "a_v_max",
            &[self.a_v_max],
            1e-3,
            0.5 * PI,
            "an amplitude in (0, pi/2] rad",
        )?;
        all(
            "betas",
            &self.betas,
            0.0,
            2.0 * PI,
            "phase shifts in [0, 2 pi] rad",
        )?;
        all("scales", &self.scales, 1e-3, 1.0, "scales in (0, 1]")?;
        all(
            "ratios",
            &self.ratios,
            0.0,
            1.0,
            "A_h / A_v ratios in [0, 1]",
        )?;
        all(
            "gradients",
            &self.gradients,
            -1.0,
            1.0,
            "gradients in [-1, 1]",
        )?;
        let size = self.size();
        if size > MAX_LATTICE {
            return Err(ControlError::invalid(
                "lattice",
                format!("{size} gaits"),
                &format!("at most {MAX_LATTICE} gaits"),
            ));
        }
        Ok(())
    }

    /// The number of lattice points for one set of chains.
    pub fn size(&self) -> usize {
        let yawed = self.ratios.iter().filter(|r| **r > 0.0).count();
        let pedal = self.ratios.len() - yawed;
        self.betas.len() * self.scales.len() * (pedal + 2 * yawed * self.gradients.len())
    }

    /// Every lattice point for the chains `formation` has, in a fixed order (chains,
    /// beta, scale, ratio, sigma, gradient).
    pub fn params(&self, formation: &Formation) -> Vec<GaitParams> {
        let mut out = Vec::new();
        for (active, d) in [('y', Direction::Y), ('x', Direction::X)] {
            if positions(formation, d).is_empty() {
                continue;
            }
            for &beta in &self.betas {
                for &scale in &self.scales {
                    let a_v = scale * self.a_v_max;
                    for &ratio in &self.ratios {
                        let one = |sigma: f64, gradient: f64| GaitParams {
                            active,
                            beta,
                            sigma,
                            a_v,
                            a_h: ratio * a_v,
                            gradient,
                        };
                        if ratio == 0.0 {
                            out.push(one(0.5 * PI, 0.0));
                            continue;
                        }
                        for sigma in [0.5 * PI, 1.5 * PI] {
                            for &g in &self.gradients {
                                out.push(one(sigma, g));
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

impl From<SpecError> for ControlError {
    fn from(e: SpecError) -> Self {
        ControlError::Gait(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yaw_gradient_runs_from_the_first_position_to_the_last() {
        let p = GaitParams {
            active: 'y',
            beta: PI,
            sigma: 0.5 * PI,
            a_v: 0.3,
            a_h: 0.1,
            gradient: 0.6,
        };
        assert!((p.a_h_at(1, 2) - 0.04).abs() < 1e-15);
        assert!((p.a_h_at(2, 2) - 0.16).abs() < 1e-15);
        assert!((p.a_h_at(2, 3) - 0.1).abs() < 1e-15);
        assert_eq!(p.a_h_at(1, 1), 0.1);
        // Table 4 (module basis A_v 0.24 pi, A_h 0.192 pi on the first JMs and 0.048 pi
        // on the second) is g = -0.6 with A_h / A_v = 0.5; joint amplitudes are half.
        let f = Formation::imc();
        let table4 = GaitParams {
            a_v: 0.12 * PI,
            a_h: 0.06 * PI,
            beta: 1.5 * PI,
            gradient: -0.6,
            ..p
        }
        .gait(&f, 0.5 * PI)
        .unwrap();
        let t = Gait::preset("table4", &f).unwrap();
        for k in 0..f.jms().len() {
            match (table4.wave(k), t.wave(k)) {
                (Some(a), Some(b)) => {
                    assert!((a.a_v - b.a_v).abs() < 1e-12 && (a.a_h - b.a_h).abs() < 1e-12)
                }
                (a, b) => assert_eq!(a.is_none(), b.is_none()),
            }
        }
    }

    #[test]
    fn every_standard_lattice_gait_resolves_and_the_mechanism_makes_it() {
        let f = Formation::imc();
        let l = Lattice::standard();
        l.check().unwrap();
        let params = l.params(&f);
        assert_eq!(params.len(), 2 * l.size());
        for p in &params {
            let g = p.gait(&f, l.w).unwrap();
            assert_eq!(g.active, p.direction().unwrap());
        }
    }

    #[test]
    fn a_lattice_out_of_range_is_refused_naming_the_field() {
        let mut l = Lattice::coarse();
        l.gradients.push(1.5);
        let e = l.check().unwrap_err().to_string();
        assert!(e.contains("gradients") && e.contains("1.5"), "{e}");
        let mut l = Lattice::coarse();
        l.w = f64::NAN;
        assert!(l.check().unwrap_err().to_string().contains("`w`"));
        assert!(Lattice::named("fine").is_err());
    }
}
