//! A side-velocity model calibrated from simulation: f1 and f2 (Eqs. 3-4) as linear
//! combinations of features of the wave, fitted by least squares to an engine's results.
//!
//! With v the pitch amplitude and h = A_h sin(sigma) the signed yaw amplitude (per JM, CM
//! to CM), and everything in units of w s (linear in w, as Eqs. 3-4 require, and exactly so
//! for the quasi-static engine):
//!
//! * f1 / (w s) = sum_k sin(k beta) (a_k1 v^2 + a_k2 h^2 + a_k3 v^4 + a_k4 v^2 h^2 + a_k5 h^4),
//!   k = 1..5: odd about beta = pi and zero there, even in h (mirror symmetry);
//! * f2 / (w s) = h sum_k cos(k beta) (b_k1 + b_k2 v + b_k3 v^2 + b_k4 h^2), k = 0..5:
//!   even about beta = pi, odd in h (flips with sigma).
//!
//! For a chain, f1 takes v^2 = mean(A_v,i A_v,i+1) and h^2 the mean over the chain's JMs;
//! f2 takes the end JM's amplitudes.

use super::side_velocity::{ChainWave, SideVelocityModel};
use crate::formation::ChainEnd;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Harmonics of beta in f1 (k = 1..=F1_HARMONICS) and f2 (k = 0..=F2_HARMONICS).
pub const F1_HARMONICS: usize = 5;
/// Harmonics of beta in f2.
pub const F2_HARMONICS: usize = 5;
/// Number of f1 features.
pub const F1_FEATURES: usize = 7 * F1_HARMONICS;
/// Number of f2 features.
pub const F2_FEATURES: usize = 4 * (F2_HARMONICS + 1);

/// The f1 features at pitch amplitude `v`, signed yaw amplitude `h` and phase shift `beta`.
pub fn f1_features(v2: f64, h2: f64, beta: f64) -> [f64; F1_FEATURES] {
    let mut out = [0.0; F1_FEATURES];
    for k in 1..=F1_HARMONICS {
        let kb = k as f64 * beta;
        let s = kb.sin();
        // Zero at beta = pi but not odd about it (the engine is not, near beta = 0).
        let c = kb.cos() - (k as f64 * std::f64::consts::PI).cos();
        let base = 7 * (k - 1);
        out[base] = s * v2;
        out[base + 1] = s * h2;
        out[base + 2] = s * v2 * v2;
        out[base + 3] = s * v2 * h2;
        out[base + 4] = s * h2 * h2;
        out[base + 5] = c * v2;
        out[base + 6] = c * h2;
    }
    out
}

/// The f2 features of one chain end.
pub fn f2_features(v: f64, h: f64, beta: f64) -> [f64; F2_FEATURES] {
    let mut out = [0.0; F2_FEATURES];
    for k in 0..=F2_HARMONICS {
        let c = (k as f64 * beta).cos();
        let base = 4 * k;
        out[base] = h * c;
        out[base + 1] = h * c * v;
        out[base + 2] = h * c * v * v;
        out[base + 3] = h * c * h * h;
    }
    out
}

/// One observation of an engine: a uniform gait (all active JMs alike) and its motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Pitch amplitude per JM, rad.
    pub a_v: f64,
    /// Signed yaw amplitude per JM, A_h sin(sigma), rad.
    pub h: f64,
    /// Phase shift, rad.
    pub beta: f64,
    /// Temporal frequency, rad/s.
    pub w: f64,
    /// CM spacing, m.
    pub spacing: f64,
    /// Measured v_x, m/s.
    pub v_x: f64,
    /// Measured v_y, m/s.
    pub v_y: f64,
}

/// The calibrated model: coefficients of the features, and where they came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibrated {
    /// What the fit was made from.
    pub source: String,
    /// Coefficients of [`f1_features`].
    pub f1: Vec<f64>,
    /// Coefficients of [`f2_features`].
    pub f2: Vec<f64>,
    /// Mean error on held-out gaits, relative to their speed.
    pub held_out_mean_error: Option<f64>,
    /// Largest error on held-out gaits, relative to their speed.
    pub held_out_max_error: Option<f64>,
}

fn signed_yaw(a_h: f64, sigma: f64) -> f64 {
    a_h * sigma.sin()
}

impl Calibrated {
    /// Least-squares fit to `observations`.
    pub fn fit(source: &str, observations: &[Observation]) -> Self {
        let solve = |rows: Vec<Vec<f64>>, rhs: Vec<f64>, n: usize| -> Vec<f64> {
            if rows.is_empty() {
                return vec![0.0; n];
            }
            let a = DMatrix::from_fn(rows.len(), n, |r, c| rows[r][c]);
            let b = DVector::from_vec(rhs);
            a.svd(true, true)
                .solve(&b, 1e-12)
                .map(|x| x.iter().copied().collect())
                .unwrap_or_else(|_| vec![0.0; n])
        };
        let scale = |o: &Observation| o.w * o.spacing;
        let f1_rows = observations
            .iter()
            .map(|o| f1_features(o.a_v * o.a_v, o.h * o.h, o.beta).to_vec())
            .collect();
        let f1_rhs = observations.iter().map(|o| o.v_y / scale(o)).collect();
        let f2_rows = observations
            .iter()
            .map(|o| f2_features(o.a_v, o.h, o.beta).to_vec())
            .collect();
        let f2_rhs = observations.iter().map(|o| o.v_x / scale(o)).collect();
        Self {
            source: source.to_string(),
            f1: solve(f1_rows, f1_rhs, F1_FEATURES),
            f2: solve(f2_rows, f2_rhs, F2_FEATURES),
            held_out_mean_error: None,
            held_out_max_error: None,
        }
    }

    /// The model's (v_x, v_y) for a uniform gait, m/s.
    pub fn predict(&self, o: &Observation) -> (f64, f64) {
        let s = o.w * o.spacing;
        let dot = |c: &[f64], f: &[f64]| c.iter().zip(f).map(|(a, b)| a * b).sum::<f64>();
        (
            s * dot(&self.f2, &f2_features(o.a_v, o.h, o.beta)),
            s * dot(&self.f1, &f1_features(o.a_v * o.a_v, o.h * o.h, o.beta)),
        )
    }

    /// Whether the coefficient counts match this build's features and every coefficient
    /// is finite (a model read from a file must not turn a prediction into NaN or inf).
    pub fn is_compatible(&self) -> bool {
        self.f1.len() == F1_FEATURES
            && self.f2.len() == F2_FEATURES
            && self.f1.iter().chain(&self.f2).all(|c| c.is_finite())
    }
}

impl SideVelocityModel for Calibrated {
    fn name(&self) -> String {
        format!("calibrated ({})", self.source)
    }

    fn f1(&self, c: &ChainWave) -> f64 {
        let pairs = c.a_v.len().saturating_sub(1);
        if pairs == 0 {
            return 0.0;
        }
        let v2 = c.a_v.windows(2).map(|p| p[0] * p[1]).sum::<f64>() / pairs as f64;
        let h2 = c
            .a_h
            .iter()
            .map(|a| signed_yaw(*a, c.sigma).powi(2))
            .sum::<f64>()
            / c.a_h.len() as f64;
        let f = f1_features(v2, h2, c.beta);
        c.w * c.spacing * self.f1.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>()
    }

    fn f2(&self, c: &ChainWave, end: ChainEnd) -> f64 {
        let k = match end {
            ChainEnd::First => 0,
            ChainEnd::Last => c.a_h.len().saturating_sub(1),
        };
        match (c.a_v.get(k), c.a_h.get(k)) {
            (Some(&v), Some(&a_h)) => {
                let f = f2_features(v, signed_yaw(a_h, c.sigma), c.beta);
                c.w * c.spacing * self.f2.iter().zip(&f).map(|(a, b)| a * b).sum::<f64>()
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn fit_recovers_a_model_of_its_own_form() {
        // Synthetic engine: v_y = w s (0.3 v^2 sin(beta) - 0.1 h^2 sin(2 beta)),
        // v_x = -w s h (0.8 + 0.2 cos(beta)).
        let mut obs = Vec::new();
        for i in 0..12 {
            for (v, h) in [(0.2, 0.05), (0.4, 0.1), (0.6, 0.2), (0.3, 0.0), (0.5, 0.3)] {
                let beta = 2.0 * PI * i as f64 / 12.0;
                let (w, s) = (0.3, 0.15);
                obs.push(Observation {
                    a_v: v,
                    h,
                    beta,
                    w,
                    spacing: s,
                    v_y: w * s * (0.3 * v * v * beta.sin() - 0.1 * h * h * (2.0 * beta).sin()),
                    v_x: -w * s * h * (0.8 + 0.2 * beta.cos()),
                });
            }
        }
        let m = Calibrated::fit("synthetic", &obs);
        for o in &obs {
            let (vx, vy) = m.predict(o);
            assert!((vx - o.v_x).abs() < 1e-12 && (vy - o.v_y).abs() < 1e-12);
        }
        // Properties of Eqs. 3-4 by construction: f1 zero at beta = pi, f2 odd in h.
        let c = ChainWave {
            a_v: vec![0.4, 0.4],
            a_h: vec![0.1, 0.1],
            w: 0.3,
            beta: PI,
            sigma: 0.5 * PI,
            spacing: 0.15,
        };
        assert!(m.f1(&c).abs() < 1e-15);
        let flipped = ChainWave {
            sigma: 1.5 * PI,
            ..c.clone()
        };
        assert!((m.f2(&c, ChainEnd::First) + m.f2(&flipped, ChainEnd::First)).abs() < 1e-15);
        let json = toml::to_string(&m).unwrap();
        let back: Calibrated = toml::from_str(&json).unwrap();
        assert_eq!(back.f1.len(), F1_FEATURES);
    }
}
