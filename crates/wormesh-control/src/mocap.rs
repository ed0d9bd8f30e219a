//! The pose feedback as a motion-capture system gives it: samples at a fixed rate, each
//! available a latency after it was taken, with Gaussian noise on position and heading
//! (seeded: the same seed gives the same noise).

use crate::error::ControlError;
use rand::{RngExt, SeedableRng};
use rand_xorshift::XorShiftRng;
use std::collections::VecDeque;
use wormesh_core::kinematics::Pose2;

/// Rate, latency and noise of the pose feedback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapConfig {
    /// Samples per second, Hz.
    pub rate: f64,
    /// Delay from a sample's instant to its arrival, s.
    pub latency: f64,
    /// Standard deviation of each position coordinate, m.
    pub position_noise: f64,
    /// Standard deviation of the heading, rad.
    pub heading_noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// The instant from which no more samples are taken (the source goes silent), s.
    pub dropout: Option<f64>,
}

impl Default for MocapConfig {
    fn default() -> Self {
        Self {
            rate: 10.0,
            latency: 0.05,
            position_noise: 0.001,
            heading_noise: 0.5f64.to_radians(),
            seed: 1,
            dropout: None,
        }
    }
}

impl MocapConfig {
    /// Checks each setting against its range (`--mocap-*` names the field).
    pub fn check(&self) -> Result<(), ControlError> {
        let check = |field: &str, v: f64, lo: f64, hi: f64, allowed: &str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ControlError::invalid(field, v, allowed))
            }
        };
        check(
            "--mocap-rate",
            self.rate,
            0.1,
            10_000.0,
            "a rate in [0.1, 10000] Hz",
        )?;
        check(
            "--mocap-latency",
            self.latency,
            0.0,
            10.0,
            "a delay in [0, 10] s",
        )?;
        check(
            "--mocap-noise-mm",
            self.position_noise * 1e3,
            0.0,
            1000.0,
            "a standard deviation in [0, 1000] mm",
        )?;
        check(
            "--mocap-noise-deg",
            self.heading_noise.to_degrees(),
            0.0,
            180.0,
            "a standard deviation in [0, 180] deg",
        )?;
        match self.dropout {
            Some(d) => check("--mocap-dropout", d, 0.0, 1e6, "an instant in [0, 1e6] s"),
            None => Ok(()),
        }
    }
}

/// A measured pose: when it was taken and what it reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// The instant it was taken, s.
    pub t: f64,
    /// The pose it reads (noisy).
    pub pose: Pose2,
}

/// The motion-capture system of a run.
#[derive(Debug, Clone)]
pub struct MotionCapture {
    config: MocapConfig,
    rng: XorShiftRng,
    next: f64,
    pending: VecDeque<Measurement>,
    latest: Option<Measurement>,
}

impl MotionCapture {
    /// A system taking its first sample at t = 0.
    pub fn new(config: MocapConfig) -> Result<Self, ControlError> {
        config.check()?;
        Ok(Self {
            config,
            rng: XorShiftRng::seed_from_u64(config.seed),
            next: 0.0,
            pending: VecDeque::new(),
            latest: None,
        })
    }

    /// Whether a sample is due at time `t` s (never from the dropout on).
    pub fn due(&self, t: f64) -> bool {
        t + 1e-12 >= self.next && self.config.dropout.is_none_or(|d| t < d)
    }

    fn gaussian(&mut self) -> f64 {
        // Box-Muller; 1 - u is in (0, 1], so the logarithm is finite.
        let u: f64 = self.rng.random();
        let v: f64 = self.rng.random();
        (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// Takes the sample due at `t` s of the true pose `truth`.
    pub fn sample(&mut self, t: f64, truth: Pose2) {
        let c = self.config;
        let pose = Pose2 {
            x: truth.x + c.position_noise * self.gaussian(),
            y: truth.y + c.position_noise * self.gaussian(),
            theta: truth.theta + c.heading_noise * self.gaussian(),
        };
        self.pending.push_back(Measurement { t, pose });
        while self.next <= t + 1e-12 {
            self.next += 1.0 / c.rate;
        }
    }

    /// The newest measurement that has arrived by `now` s (taken at most `now - latency`).
    pub fn latest(&mut self, now: f64) -> Option<Measurement> {
        while let Some(m) = self.pending.front() {
            if m.t + self.config.latency > now + 1e-12 {
                break;
            }
            self.latest = self.pending.pop_front();
        }
        self.latest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Pose2 {
        Pose2 {
            x,
            y: 0.0,
            theta: 0.0,
        }
    }

    #[test]
    fn samples_arrive_a_latency_late_at_the_rate() {
        let mut m = MotionCapture::new(MocapConfig {
            position_noise: 0.0,
            heading_noise: 0.0,
            ..MocapConfig::default()
        })
        .unwrap();
        let dt = 0.02;
        let mut arrived = Vec::new();
        for k in 0..=50 {
            let t = k as f64 * dt;
            if m.due(t) {
                m.sample(t, at(t));
            }
            arrived.push(m.latest(t).map(|s| s.t));
        }
        // Ten samples a second; at t = 0.04 nothing has arrived, at 0.06 the first one.
        assert_eq!(arrived[2], None);
        assert_eq!(arrived[3], Some(0.0));
        assert!(
            (arrived[50].unwrap() - 0.9).abs() < 1e-9,
            "{:?}",
            arrived[50]
        );
    }

    #[test]
    fn the_noise_has_its_stated_spread_and_repeats_with_its_seed() {
        let run = |seed: u64| {
            let mut m = MotionCapture::new(MocapConfig {
                latency: 0.0,
                seed,
                ..MocapConfig::default()
            })
            .unwrap();
            (0..4000)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    m.sample(t, at(0.0));
                    m.latest(t).unwrap().pose.x
                })
                .collect::<Vec<_>>()
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert_ne!(a, run(8));
        let sd = (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
        assert!((sd - 0.001).abs() < 0.0001, "{sd}");
        let e = MotionCapture::new(MocapConfig {
            rate: 0.0,
            ..MocapConfig::default()
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("--mocap-rate"), "{e}");
    }
}
