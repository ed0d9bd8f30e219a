//! How friction sets the horizontal motion of the mesh in the quasi-static mode: the
//! planar twist of least dissipation, the balance of the friction forces and moments.

use super::stance::{orientation, orientation_derivatives, Stance};
use super::{ContactModel, Element};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

/// One loaded contact of the friction balance.
#[derive(Debug, Clone, Copy)]
pub struct FrictionContact<'a> {
    /// Friction load mu N, N.
    pub load: f64,
    /// Horizontal offset from the centre of mass (world axes), m.
    pub lever: Vector2<f64>,
    /// Horizontal velocity of the point from the shape's motion and the tilt, m/s.
    pub drift: Vector2<f64>,
    /// What the point stands for.
    pub element: Element,
    /// Vertical velocity of the point, m/s (the granular drag falls with it).
    pub vertical: f64,
    /// The contact law where the point is (the terrain's at its position).
    pub law: &'a dyn ContactModel,
}

impl FrictionContact<'_> {
    /// The point's slip for the body twist `nu` = (V_X, V_Y, omega), m/s.
    pub fn slip(&self, nu: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(nu[0] - nu[2] * self.lever.y, nu[1] + nu[2] * self.lever.x) + self.drift
    }
}

/// World velocity of each contact point from the shape's motion and the tilt rates
/// (the body's planar twist excluded), m/s.
pub fn drift_velocities(
    points: &[Vector3<f64>],
    rates: &[Vector3<f64>],
    theta: f64,
    stance: &Stance,
    u_dot: &Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let r = orientation(theta, stance.roll, stance.pitch).into_inner();
    let (dr_roll, dr_pitch) = orientation_derivatives(theta, stance.roll, stance.pitch);
    points
        .iter()
        .zip(rates)
        .map(|(p, v)| {
            r * v + (dr_roll * p) * u_dot[1] + (dr_pitch * p) * u_dot[2] + Vector3::z() * u_dot[0]
        })
        .collect()
}

/// The body's planar momentum over a step, for an implicit (backward Euler) step of the
/// friction balance: the planar twist costs K (nu - target) of force and moment, K =
/// diag(m, m, I_zz) / dt.
#[derive(Debug, Clone, Copy)]
pub struct Momentum {
    /// diag(m, m, I_zz) / dt: kg/s, kg/s, kg m^2/s.
    pub metric: Vector3<f64>,
    /// The twist the momentum alone would keep (V_X, V_Y, omega): m/s, m/s, rad/s.
    pub target: Vector3<f64>,
}

/// The planar twist (V_X, V_Y, omega) that minimises the dissipation of the contact
/// model's friction less the power of an external planar load `load` = (F_X, F_Y, M_z)
/// on the body (gravity's pull along a slope), D - load . nu with D = sum_i mu_i N_i
/// |u_i| for Coulomb, u_i = V + omega z x r_i + s_i: the quasi-static balance of the
/// friction forces and moments with the load (a convex problem, bounded while the load
/// is within what friction holds). With `momentum`, the kinetic term
/// 1/2 (nu - target)^T K (nu - target) is added: the balance is then the backward
/// Euler step of the body's planar momentum, K (nu - target) = friction + load
/// (strictly convex, so its solution is unique and continuous in the loads). The
/// non-smooth |u| is regularised at a slip scale eps taken down to `eps_min` m/s,
/// warm-started from `guess`.
pub fn min_dissipation(
    contacts: &[FrictionContact],
    load: Vector3<f64>,
    momentum: Option<&Momentum>,
    guess: Vector3<f64>,
    eps_min: f64,
) -> Option<(Vector3<f64>, f64)> {
    // Only loaded contacts take part.
    let loaded: Vec<&FrictionContact> = contacts.iter().filter(|c| c.load > 0.0).collect();
    let total: f64 = loaded.iter().map(|c| c.load).sum();
    if total <= 0.0 {
        return None;
    }
    let kinetic = |nu: &Vector3<f64>| -> f64 {
        momentum.map_or(0.0, |k| {
            let d = nu - k.target;
            0.5 * d.dot(&k.metric.component_mul(&d))
        })
    };
    let cost = |nu: &Vector3<f64>, eps: f64| -> f64 {
        loaded
            .iter()
            .map(|c| {
                c.law.dissipation(
                    c.element,
                    c.load,
                    c.slip(nu),
                    c.law.slip_scale(eps, c.vertical),
                )
            })
            .sum::<f64>()
            - load.dot(nu)
            + kinetic(nu)
    };
    let newton =
        |mut nu: Vector3<f64>, eps: f64, max_iter: usize| -> Option<(Vector3<f64>, bool)> {
            let mut c0 = cost(&nu, eps);
            for _ in 0..max_iter {
                let mut grad = -load;
                let mut hess = Matrix3::zeros();
                if let Some(k) = momentum {
                    grad += k.metric.component_mul(&(nu - k.target));
                    hess += Matrix3::from_diagonal(&k.metric);
                }
                for c in &loaded {
                    let (force, jacobian) = c.law.tangential(
                        c.element,
                        c.load,
                        c.slip(&nu),
                        c.law.slip_scale(eps, c.vertical),
                    );
                    // dD/du = -force, d2D/du2 = -jacobian; d u / d nu = [[1, 0, -r_y],
                    // [0, 1, r_x]].
                    add_projected(&mut grad, &mut hess, c.lever, -force, -jacobian);
                }
                if grad.norm() < 1e-12 * total {
                    return Some((nu, true));
                }
                let trace = hess.trace().max(1e-300);
                let step = (hess + Matrix3::identity() * (1e-14 * trace))
                    .lu()
                    .solve(&(-grad))?;
                let mut alpha = 1.0;
                let mut moved = false;
                for _ in 0..50 {
                    let trial = nu + step * alpha;
                    let c1 = cost(&trial, eps);
                    if c1 <= c0 + 1e-4 * alpha * grad.dot(&step) {
                        nu = trial;
                        c0 = c1;
                        moved = true;
                        break;
                    }
                    alpha *= 0.5;
                }
                if !moved || (step * alpha).norm() < 1e-16 {
                    return Some((nu, moved));
                }
            }
            Some((nu, false))
        };
    // Straight at the smallest regularisation from the warm start; if Newton does not
    // settle there, continuation from a smooth problem down to it.
    let (mut nu, settled) = newton(guess, eps_min, 30)?;
    if !settled {
        nu = guess;
        let mut eps = 1e-4_f64.max(eps_min);
        loop {
            nu = newton(nu, eps, 60)?.0;
            if eps <= eps_min {
                break;
            }
            eps = (eps * 0.01).max(eps_min);
        }
    }
    nu.iter()
        .all(|v| v.is_finite())
        .then(|| (nu, cost(&nu, 0.0) + load.dot(&nu) - kinetic(&nu)))
}

/// The friction's margin against a planar load `load` = (F_X, F_Y N, M_z N m) along the
/// twist direction `nu` (V_X, V_Y m/s, omega rad/s; scaled to unit norm here), W per unit
/// twist: the rate-independent dissipation of a body moving that way less the load's
/// power, sum_i D_i(V + omega z x r_i) - load . nu (the drifts left out). Negative: the
/// friction cannot hold the load against a motion that way, so the slow limit's
/// balance ([`min_dissipation`] without momentum) has no minimum, its cost falling
/// without bound along `nu`: the mesh slides. None for a zero or non-finite `nu`.
pub fn holding_margin(
    contacts: &[FrictionContact],
    load: Vector3<f64>,
    nu: Vector3<f64>,
) -> Option<f64> {
    // Scaled first: a twist that ran off may be too large to square.
    let scale = nu.amax();
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let d = (nu / scale).normalize();
    let held: f64 = contacts
        .iter()
        .filter(|c| c.load > 0.0)
        .map(|c| {
            let slip = Vector2::new(d[0] - d[2] * c.lever.y, d[1] + d[2] * c.lever.x);
            c.law.dissipation(c.element, c.load, slip, 0.0)
        })
        .sum();
    Some(held - load.dot(&d))
}

/// Adds B^T g and B^T h B to `grad` and `hess`, B = d u / d nu = [[1, 0, -r_y], [0, 1,
/// r_x]] the slip's Jacobian for a contact at lever `r` (h symmetric).
fn add_projected(
    grad: &mut Vector3<f64>,
    hess: &mut Matrix3<f64>,
    r: Vector2<f64>,
    g: Vector2<f64>,
    h: Matrix2<f64>,
) {
    let (a, b, c) = (h[(0, 0)], 0.5 * (h[(0, 1)] + h[(1, 0)]), h[(1, 1)]);
    grad[0] += g.x;
    grad[1] += g.y;
    grad[2] += -r.y * g.x + r.x * g.y;
    let h02 = -a * r.y + b * r.x;
    let h12 = -b * r.y + c * r.x;
    let h22 = a * r.y * r.y - 2.0 * b * r.x * r.y + c * r.x * r.x;
    hess[(0, 0)] += a;
    hess[(0, 1)] += b;
    hess[(1, 0)] += b;
    hess[(1, 1)] += c;
    hess[(0, 2)] += h02;
    hess[(2, 0)] += h02;
    hess[(1, 2)] += h12;
    hess[(2, 1)] += h12;
    hess[(2, 2)] += h22;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Coulomb;

    const LAW: Coulomb = Coulomb {
        stiffness: 2e4,
        damping: 0.0,
    };

    fn contacts(
        loads: &[f64],
        levers: &[(f64, f64)],
        drifts: &[(f64, f64)],
    ) -> Vec<FrictionContact<'static>> {
        (0..loads.len())
            .map(|i| FrictionContact {
                load: loads[i],
                lever: Vector2::new(levers[i].0, levers[i].1),
                drift: Vector2::new(drifts[i].0, drifts[i].1),
                element: Element::cm_bottom(&Default::default()),
                vertical: 0.0,
                law: &LAW,
            })
            .collect()
    }

    #[test]
    fn friction_balance_of_a_pivot_and_of_symmetric_drifts() {
        // Two equal contacts drifting in opposite directions along x: the body stays.
        let c = contacts(
            &[1.0, 1.0],
            &[(0.0, 0.1), (0.0, -0.1)],
            &[(0.01, 0.0), (-0.01, 0.0)],
        );
        let (nu, _) = min_dissipation(&c, Vector3::zeros(), None, Vector3::zeros(), 1e-12).unwrap();
        // Opposite drifts at +-y: a pure rotation cancels both exactly (omega = 0.1).
        assert!(
            nu[0].abs() < 1e-9 && nu[1].abs() < 1e-9 && (nu[2] - 0.1).abs() < 1e-6,
            "{nu}"
        );
        // A heavily loaded contact sticks: the body moves so that it does not slip.
        let c = contacts(
            &[10.0, 1.0, 1.0],
            &[(0.0, 0.0), (0.1, 0.0), (-0.1, 0.0)],
            &[(0.002, 0.0), (0.0, 0.0), (0.0, 0.0)],
        );
        let (nu, _) = min_dissipation(&c, Vector3::zeros(), None, Vector3::zeros(), 1e-12).unwrap();
        assert!((nu[0] + 0.002).abs() < 1e-9 && nu[1].abs() < 1e-9, "{nu}");
    }

    #[test]
    fn a_load_beyond_what_friction_holds_has_a_negative_margin_along_the_run_off() {
        // Two contacts 0.1 m either side of the centre, 1 N of friction load each: they
        // hold up to 2 N along X (margin 2 - F along +X), and a moment of at most
        // 2 x 0.1 N m about the vertical.
        let c = contacts(&[1.0, 1.0], &[(0.0, 0.1), (0.0, -0.1)], &[(0.0, 0.0); 2]);
        let along_x = Vector3::new(1.0, 0.0, 0.0);
        let held = Vector3::new(1.5, 0.0, 0.0);
        let margin = holding_margin(&c, held, along_x).unwrap();
        assert!((margin - 0.5).abs() < 1e-12, "{margin}");
        // Held: the slow limit's balance is finite and its margin positive.
        let (nu, _) = min_dissipation(&c, held, None, Vector3::zeros(), 1e-9).unwrap();
        assert!(nu.norm() < 1e-6, "{nu}");
        // 2.5 N: the balance runs off along +X, and the margin there says so.
        let pushed = Vector3::new(2.5, 0.0, 0.0);
        let (nu, _) = min_dissipation(&c, pushed, None, Vector3::zeros(), 1e-9).unwrap();
        let margin = holding_margin(&c, pushed, nu).unwrap();
        assert!(margin < 0.0 && nu[0] > 1.0, "{nu}, margin {margin}");
        // A moment alone beyond 0.2 N m: the same.
        let twisted = Vector3::new(0.0, 0.0, 0.25);
        let spin = Vector3::new(0.0, 0.0, 1.0);
        let margin = holding_margin(&c, twisted, spin).unwrap();
        assert!((margin + 0.05).abs() < 1e-12, "{margin}");
        // No direction, no margin (a twist too large to square is still one).
        assert!(holding_margin(&c, pushed, Vector3::zeros()).is_none());
        let huge = Vector3::new(1e200, 0.0, 0.0);
        assert!(holding_margin(&c, pushed, huge).unwrap() < 0.0);
    }
}
