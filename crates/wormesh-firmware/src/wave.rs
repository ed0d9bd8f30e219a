//! The motor-level wave of one JM (the two-motor mechanism, docs/model.md, "3. The joint mechanism"):
//! phi_1 = A_m sin(theta + psi), phi_2 = A_m sin(theta + psi + Delta), with the wave phase
//! theta = w t kept by the node and locked to the bus master.

use core::f32::consts::TAU;

/// One JM's motor wave.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JmWave {
    /// Motor amplitude A_m, rad (motor shaft).
    pub a_m: f32,
    /// Phase difference Delta of motor 2, rad.
    pub delta: f32,
    /// Phase psi of motor 1, rad.
    pub psi: f32,
}

impl JmWave {
    /// Motor angle targets (phi_1, phi_2) at wave phase `theta`, rad.
    pub fn targets(&self, theta: f32) -> (f32, f32) {
        let x = theta + self.psi;
        (
            self.a_m * libm::sinf(x),
            self.a_m * libm::sinf(x + self.delta),
        )
    }
}

/// Wraps an angle to [0, 2 pi).
pub fn wrap(a: f32) -> f32 {
    let r = a % TAU;
    if r < 0.0 {
        r + TAU
    } else {
        r
    }
}

/// Wraps an angle difference to [-pi, pi).
pub fn wrap_diff(a: f32) -> f32 {
    wrap(a + core::f32::consts::PI) - core::f32::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use wormesh_core::gait::{Mechanism, MotorWave};

    #[test]
    fn matches_the_core_mechanism() {
        let core = MotorWave::for_joint(
            Mechanism::Ideal,
            0.24 * core::f64::consts::PI,
            0.12 * core::f64::consts::PI,
            1.5 * core::f64::consts::PI,
        )
        .unwrap();
        let fw = JmWave {
            a_m: core.a_m as f32,
            delta: core.delta as f32,
            psi: core.psi as f32,
        };
        let w = 0.05 * core::f64::consts::PI;
        for k in 0..50 {
            let t = k as f64 * 0.77;
            let (a, b) = core.targets(w, t);
            let (c, d) = fw.targets(wrap((w * t) as f32));
            assert!(
                (a as f32 - c).abs() < 1e-4 && (b as f32 - d).abs() < 1e-4,
                "t = {t}"
            );
        }
    }
}
