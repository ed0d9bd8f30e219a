//! Eqs. 3-4 made explicit: the side-velocity functions f1 (along the chains, from the
//! vertical wave) and f2 (across them, from the horizontal wave).
//!
//! The paper gives f1 and f2 only by their properties. [`NoSlip`] is our analytic
//! model (derivation and assumptions in docs/kinematics.md); [`SideVelocityModel`] is the
//! seam where a model calibrated from simulation replaces it.

use super::body_velocity::SideVelocities;
use crate::formation::{ChainEnd, Formation};
use crate::gait::Gait;
use std::f64::consts::PI;

/// The wave of one active chain, in the module basis (CM-to-CM angles).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainWave {
    /// Pitch amplitude of each JM along the chain (CM to CM), rad.
    pub a_v: Vec<f64>,
    /// Yaw amplitude of each JM along the chain (CM to CM), rad.
    pub a_h: Vec<f64>,
    /// Temporal frequency w, rad/s.
    pub w: f64,
    /// Phase shift beta, rad.
    pub beta: f64,
    /// Phase difference sigma, rad.
    pub sigma: f64,
    /// CM centre-to-centre spacing, m.
    pub spacing: f64,
}

impl ChainWave {
    /// The waves of the active chains of `gait` on `formation`, ordered F, M, B.
    pub fn of(formation: &Formation, gait: &Gait) -> Vec<ChainWave> {
        let g = formation.grounding(gait.active);
        g.chain_order
            .iter()
            .map(|&c| {
                let chain = &formation.chains()[c];
                let waves: Vec<_> = chain.jms.iter().filter_map(|&k| gait.wave(k)).collect();
                ChainWave {
                    a_v: waves.iter().map(|w| 2.0 * w.a_v).collect(),
                    a_h: waves.iter().map(|w| 2.0 * w.a_h).collect(),
                    w: gait.w,
                    beta: gait.beta,
                    sigma: gait.sigma,
                    spacing: formation.morphology.spacing(),
                }
            })
            .collect()
    }
}

/// sin(x), exactly 0 at multiples of pi (so beta = pi gives v_y = 0, not 1e-16).
fn sin_exact(x: f64) -> f64 {
    let k = x / PI;
    if (k - k.round()).abs() < 1e-12 {
        0.0
    } else {
        x.sin()
    }
}

/// A model of the side velocities of Eqs. 3-4.
pub trait SideVelocityModel {
    /// A name for reports.
    fn name(&self) -> String;

    /// Eq. 3: the mean velocity of a chain along itself (y), m/s.
    fn f1(&self, chain: &ChainWave) -> f64;

    /// Eq. 4: the transverse velocity (x) imposed by one end of a chain, m/s.
    fn f2(&self, chain: &ChainWave, end: ChainEnd) -> f64;

    /// Eqs. 6-7: V_L, V_R (mean over the chains' first and last ends) and each chain's
    /// V (F, M, B), m/s.
    fn side_velocities(&self, formation: &Formation, gait: &Gait) -> SideVelocities {
        let chains = ChainWave::of(formation, gait);
        let n = chains.len().max(1) as f64;
        SideVelocities {
            v_l: chains
                .iter()
                .map(|c| self.f2(c, ChainEnd::First))
                .sum::<f64>()
                / n,
            v_r: chains
                .iter()
                .map(|c| self.f2(c, ChainEnd::Last))
                .sum::<f64>()
                / n,
            v_chains: chains.iter().map(|c| self.f1(c)).collect(),
        }
    }
}

/// The analytic no-slip model (docs/kinematics.md):
///
/// f1 = -(w s / 4 pi) mean_k(A_v,k A_v,k+1) sin(beta), the area rule of the shape loop
/// traced by consecutive JM pitch angles;
/// f2 = -(w s / pi) A_h,end sin(sigma) for an end whose JM lifts it (A_v,end > 0), else 0:
/// the grounded end's swing relative to the body, undone by no slip.
///
/// Amplitudes per JM (CM to CM), s the CM spacing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSlip;

impl SideVelocityModel for NoSlip {
    fn name(&self) -> String {
        "no-slip (analytic)".into()
    }

    fn f1(&self, c: &ChainWave) -> f64 {
        let pairs = c.a_v.len().saturating_sub(1);
        if pairs == 0 {
            return 0.0;
        }
        let mean = c.a_v.windows(2).map(|p| p[0] * p[1]).sum::<f64>() / pairs as f64;
        -(c.w * c.spacing / (4.0 * PI)) * mean * sin_exact(c.beta)
    }

    fn f2(&self, c: &ChainWave, end: ChainEnd) -> f64 {
        let k = match end {
            ChainEnd::First => 0,
            ChainEnd::Last => c.a_h.len().saturating_sub(1),
        };
        match (c.a_v.get(k), c.a_h.get(k)) {
            (Some(&a_v), Some(&a_h)) if a_v > 0.0 => {
                -(c.w * c.spacing / PI) * a_h * sin_exact(c.sigma)
            }
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn chain(a_v: f64, a_h: f64, w: f64, beta: f64, sigma: f64) -> ChainWave {
        ChainWave {
            a_v: vec![a_v, a_v],
            a_h: vec![a_h, a_h],
            w,
            beta,
            sigma,
            spacing: 0.15,
        }
    }

    #[test]
    fn hand_values_for_table2_and_table3() {
        // Table 2: A_h = 0.12 pi per JM, w = 0.05 pi, sigma = 0.5 pi, s = 0.15 m:
        // f2 = -(0.05 pi * 0.15 / pi) * 0.12 pi = -0.0028274 m/s.
        let c = chain(0.24 * PI, 0.12 * PI, 0.05 * PI, PI, 0.5 * PI);
        assert!((NoSlip.f2(&c, ChainEnd::First) + 0.05 * 0.15 * 0.12 * PI).abs() < 1e-15);
        assert_eq!(NoSlip.f1(&c), 0.0);
        // Table 3: beta = 1.5 pi: f1 = (0.05 pi * 0.15 / 4 pi) (0.24 pi)^2 = 1.0659e-3 m/s.
        let c = chain(0.24 * PI, 0.12 * PI, 0.05 * PI, 1.5 * PI, 0.5 * PI);
        let want = 0.05 * 0.15 / 4.0 * (0.24 * PI) * (0.24 * PI);
        assert!((NoSlip.f1(&c) - want).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn f1_is_zero_at_pi_and_odd_about_it(a in 0.0..1.0f64, w in 0.01..10.0f64, d in 0.0..3.1f64) {
            prop_assert_eq!(NoSlip.f1(&chain(a, 0.1, w, PI, 0.5 * PI)), 0.0);
            let plus = NoSlip.f1(&chain(a, 0.1, w, PI + d, 0.5 * PI));
            let minus = NoSlip.f1(&chain(a, 0.1, w, PI - d, 0.5 * PI));
            // sin(pi + d) and sin(pi - d) round differently for small d: relative 1e-9.
            prop_assert!((plus + minus).abs() <= 1e-9 * plus.abs() + 1e-18);
        }

        #[test]
        fn f2_flips_with_sigma(a_v in 0.01..1.0f64, a_h in 0.0..1.0f64, w in 0.01..10.0f64, beta in 0.0..6.2f64) {
            for end in [ChainEnd::First, ChainEnd::Last] {
                let half = NoSlip.f2(&chain(a_v, a_h, w, beta, 0.5 * PI), end);
                let three_halves = NoSlip.f2(&chain(a_v, a_h, w, beta, 1.5 * PI), end);
                prop_assert!((half + three_halves).abs() <= 1e-15);
                prop_assert!(half <= 0.0, "sigma = 0.5 pi moves towards x < 0");
            }
        }

        #[test]
        fn both_are_linear_in_w(a_v in 0.01..1.0f64, a_h in 0.0..1.0f64, w in 0.01..10.0f64, k in 0.1..10.0f64, beta in 0.0..6.2f64) {
            let c1 = chain(a_v, a_h, w, beta, 0.5 * PI);
            let ck = chain(a_v, a_h, k * w, beta, 0.5 * PI);
            prop_assert!((NoSlip.f1(&ck) - k * NoSlip.f1(&c1)).abs() <= 1e-12 * (1e-9 + NoSlip.f1(&ck).abs()));
            let (f, fk) = (NoSlip.f2(&c1, ChainEnd::First), NoSlip.f2(&ck, ChainEnd::First));
            prop_assert!((fk - k * f).abs() <= 1e-12 * (1e-9 + fk.abs()));
        }

        #[test]
        fn f1_grows_with_a_v_and_f2_with_a_h(a in 0.01..1.0f64, grow in 1.0001..3.0f64, beta in 0.1..6.2f64, w in 0.01..10.0f64) {
            prop_assume!((beta - PI).abs() > 1e-3);
            let small = NoSlip.f1(&chain(a, 0.1, w, beta, 0.5 * PI)).abs();
            let large = NoSlip.f1(&chain(a * grow, 0.1, w, beta, 0.5 * PI)).abs();
            prop_assert!(large > small);
            let small = NoSlip.f2(&chain(0.5, a, w, beta, 0.5 * PI), ChainEnd::Last).abs();
            let large = NoSlip.f2(&chain(0.5, a * grow, w, beta, 0.5 * PI), ChainEnd::Last).abs();
            prop_assert!(large > small);
        }
    }
}
