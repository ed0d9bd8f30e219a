//! The travelling waves of Eq. 1.

/// One JM's wave (Eq. 1): pitch phi_v = A_v sin(w t + phase), yaw
/// phi_h = A_h sin(w t + sigma + phase), with phase = beta (i - 1).
///
/// Amplitudes are per universal joint (each of the JM's two joints turns by phi, so the
/// CM-to-CM angle is 2 phi; docs/model.md, "2. The gait"), rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    /// Pitch amplitude per universal joint, rad.
    pub a_v: f64,
    /// Yaw amplitude per universal joint, rad.
    pub a_h: f64,
    /// Phase beta (i - 1), rad.
    pub phase: f64,
}

impl Wave {
    /// Pitch and yaw per universal joint at time `t` s (Eq. 1), rad.
    pub fn angles(&self, w: f64, sigma: f64, t: f64) -> (f64, f64) {
        self.angles_at(w * t, sigma)
    }

    /// Pitch and yaw per universal joint at master phase `theta` (Eq. 1's w t), rad.
    pub fn angles_at(&self, theta: f64, sigma: f64) -> (f64, f64) {
        let x = theta + self.phase;
        (self.a_v * x.sin(), self.a_h * (x + sigma).sin())
    }

    /// Pitch and yaw rates per universal joint at time `t` s, rad/s.
    pub fn rates(&self, w: f64, sigma: f64, t: f64) -> (f64, f64) {
        let x = w * t + self.phase;
        (self.a_v * w * x.cos(), self.a_h * w * (x + sigma).cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn eq1_at_chosen_times() {
        // Second JM of a fig9a chain: A_v = pi/40, A_h = pi/60, beta = 1.5 pi, w = 0.5 pi.
        let wave = Wave {
            a_v: PI / 40.0,
            a_h: PI / 60.0,
            phase: 1.5 * PI,
        };
        let (w, sigma) = (0.5 * PI, 0.5 * PI);
        // t = 0: pitch = A_v sin(1.5 pi) = -A_v; yaw = A_h sin(2 pi) = 0.
        let (p, y) = wave.angles(w, sigma, 0.0);
        assert!((p + PI / 40.0).abs() < 1e-15 && y.abs() < 1e-15);
        // t = 1 s: w t = pi/2, pitch = A_v sin(2 pi) = 0; yaw = A_h sin(2.5 pi) = A_h.
        let (p, y) = wave.angles(w, sigma, 1.0);
        assert!(p.abs() < 1e-15 && (y - PI / 60.0).abs() < 1e-15);
        // t = 1/3 s: w t = pi/6, pitch = A_v sin(5 pi/3) = -A_v sqrt(3)/2.
        let (p, _) = wave.angles(w, sigma, 1.0 / 3.0);
        assert!((p + PI / 40.0 * 3f64.sqrt() / 2.0).abs() < 1e-15);
        let (dp, _) = wave.rates(w, sigma, 1.0);
        assert!((dp - PI / 40.0 * w).abs() < 1e-15);
    }
}
