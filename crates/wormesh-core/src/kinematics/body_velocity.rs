//! Eqs. 5-9: side velocities V_L, V_R, V_F, V_M, V_B and the body twist, the ICR and the
//! turning radius.
//!
//! Sign note. We keep the paper's Fig. 7 geometry as docs/model.md reads it (first ends at
//! y = -b, last ends at y = +a, chains F, M, B at x = +c, 0, -c) and a counter-clockwise
//! omega, the one Eq. 2 integrates. A rigid planar motion then gives
//! V_L = v_x + b omega and V_R = v_x - a omega: the printed Eq. 8 has the opposite sign of
//! omega in its first two rows (and Eq. 9 in omega), which is a clockwise omega there.
//! v_x and v_y are those of Eq. 9 exactly; omega = (V_L - V_R) / (a + b).

use super::pose::Twist;

/// The side velocities of Eqs. 6-7 in the local frame, m/s.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SideVelocities {
    /// V_L: x velocity of the first ends (P1, P3, P5), m/s.
    pub v_l: f64,
    /// V_R: x velocity of the last ends (P2, P4, P6), m/s.
    pub v_r: f64,
    /// y velocity of each active chain, ordered F, M, B (decreasing x), m/s.
    pub v_chains: Vec<f64>,
}

/// The distances of Fig. 7, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Centre of mass to the last ends, along y.
    pub a: f64,
    /// Centre of mass to the first ends, along y.
    pub b: f64,
    /// Chain spacing from the middle chain, along x.
    pub c: f64,
}

/// Eq. 9: the twist from the side velocities.
///
/// a + b is the mean length of the active chains (at least one CM spacing) for every
/// gait [`crate::Gait::resolve`] accepts. Without an active chain (a + b = 0, or not a
/// finite positive number) v_x and omega are zero, not NaN; without chains v_y is zero.
pub fn twist_from_sides(sides: &SideVelocities, g: &Geometry) -> Twist {
    let n = sides.v_chains.len().max(1) as f64;
    let span = g.a + g.b;
    let (v_x, omega) = if span > 0.0 && span.is_finite() {
        (
            (g.a * sides.v_l + g.b * sides.v_r) / span,
            (sides.v_l - sides.v_r) / span,
        )
    } else {
        (0.0, 0.0)
    };
    Twist {
        v_x,
        v_y: sides.v_chains.iter().sum::<f64>() / n,
        omega,
    }
}

/// Eq. 8: the side velocities of a twist, for `chains` chains spread evenly over
/// x in [-c, +c] (F, M, B at +c, 0, -c for three).
pub fn sides_from_twist(t: &Twist, g: &Geometry, chains: usize) -> SideVelocities {
    let x = |k: usize| {
        if chains <= 1 {
            0.0
        } else {
            g.c - 2.0 * g.c * k as f64 / (chains - 1) as f64
        }
    };
    SideVelocities {
        v_l: t.v_x + g.b * t.omega,
        v_r: t.v_x - g.a * t.omega,
        v_chains: (0..chains).map(|k| t.v_y + x(k) * t.omega).collect(),
    }
}

/// Eq. 5: the ICR in the local frame, m (None when omega = 0).
pub fn icr(t: &Twist) -> Option<[f64; 2]> {
    (t.omega != 0.0).then(|| [-t.v_y / t.omega, t.v_x / t.omega])
}

/// The turning radius |v| / |omega| of the centre of mass, m (None when omega = 0).
pub fn turning_radius(t: &Twist) -> Option<f64> {
    (t.omega != 0.0).then(|| t.v_x.hypot(t.v_y) / t.omega.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq9_inverts_eq8_for_consistent_side_velocities() {
        let g = Geometry {
            a: 0.15,
            b: 0.12,
            c: 0.15,
        };
        for twist in [
            Twist {
                v_x: 0.004,
                v_y: 0.0015,
                omega: 0.002,
            },
            Twist {
                v_x: -0.002,
                v_y: 0.0,
                omega: -0.01,
            },
            Twist {
                v_x: 0.0,
                v_y: 0.003,
                omega: 0.0,
            },
        ] {
            let sides = sides_from_twist(&twist, &g, 3);
            let back = twist_from_sides(&sides, &g);
            assert!((back.v_x - twist.v_x).abs() < 1e-15);
            assert!((back.v_y - twist.v_y).abs() < 1e-15);
            assert!((back.omega - twist.omega).abs() < 1e-15);
        }
    }

    #[test]
    fn eq9_without_active_chains_is_a_zero_twist_not_nan() {
        // Today: a + b = 0 gave v_x = omega = NaN.
        let g = Geometry {
            a: 0.0,
            b: 0.0,
            c: 0.0,
        };
        let t = twist_from_sides(&SideVelocities::default(), &g);
        assert_eq!((t.v_x, t.v_y, t.omega), (0.0, 0.0, 0.0));
    }

    #[test]
    fn eq8_is_a_rigid_motion_and_the_icr_is_still() {
        // By hand: v_x = 1, v_y = 2, omega = 0.5, a = 2, b = 1, c = 1:
        // V_L = 1 + 1 * 0.5 = 1.5, V_R = 1 - 2 * 0.5 = 0, V_F = 2.5, V_M = 2, V_B = 1.5.
        let g = Geometry {
            a: 2.0,
            b: 1.0,
            c: 1.0,
        };
        let t = Twist {
            v_x: 1.0,
            v_y: 2.0,
            omega: 0.5,
        };
        let s = sides_from_twist(&t, &g, 3);
        assert_eq!((s.v_l, s.v_r), (1.5, 0.0));
        assert_eq!(s.v_chains, vec![2.5, 2.0, 1.5]);
        let c = icr(&t).unwrap();
        // Velocity of the point at the ICR: v + omega x r = 0.
        assert!((t.v_x - t.omega * c[1]).abs() < 1e-15);
        assert!((t.v_y + t.omega * c[0]).abs() < 1e-15);
        assert!((turning_radius(&t).unwrap() - 5f64.sqrt() / 0.5).abs() < 1e-15);
        assert!(turning_radius(&Twist { omega: 0.0, ..t }).is_none());
    }
}
