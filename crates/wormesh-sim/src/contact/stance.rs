//! Contact mechanics shared by the engines: how the mesh stands on the ground (normal
//! forces from compliant contacts) and how Coulomb friction sets its horizontal motion.

use crate::terrain::Terrain;
use nalgebra::{Matrix2, Matrix3, Rotation3, Vector2, Vector3};

/// Orientation of the body: heading theta about Z, then pitch about y, then roll about x
/// (R = Rz(theta) Ry(pitch) Rx(roll)).
pub fn orientation(theta: f64, roll: f64, pitch: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll, pitch, theta)
}

/// The result of standing the mesh on the ground.
#[derive(Debug, Clone, Default)]
pub struct Stance {
    /// Height of the centre of mass, m.
    pub z: f64,
    /// Roll, rad.
    pub roll: f64,
    /// Pitch, rad.
    pub pitch: f64,
    /// Normal force of each contact point, N.
    pub normals: Vec<f64>,
    /// World offsets of the contact points from the centre of mass, m.
    pub offsets: Vec<Vector3<f64>>,
    /// Largest penetration, m.
    pub max_depth: f64,
    /// Newton iterations.
    pub iterations: usize,
}

/// The factors of R = Rz(theta) Ry(pitch) Rx(roll) and the derivatives of Ry and Rx
/// (first and second) by their angles.
struct Factors {
    rz: Matrix3<f64>,
    ry: Matrix3<f64>,
    rx: Matrix3<f64>,
    drx: Matrix3<f64>,
    dry: Matrix3<f64>,
    ddrx: Matrix3<f64>,
    ddry: Matrix3<f64>,
}

impl Factors {
    fn new(theta: f64, roll: f64, pitch: f64) -> Self {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        Self {
            rz: Rotation3::from_axis_angle(&Vector3::z_axis(), theta).into_inner(),
            ry: Rotation3::from_axis_angle(&Vector3::y_axis(), pitch).into_inner(),
            rx: Rotation3::from_axis_angle(&Vector3::x_axis(), roll).into_inner(),
            drx: Matrix3::new(0.0, 0.0, 0.0, 0.0, -sr, -cr, 0.0, cr, -sr),
            dry: Matrix3::new(-sp, 0.0, cp, 0.0, 0.0, 0.0, -cp, 0.0, -sp),
            ddrx: Matrix3::new(0.0, 0.0, 0.0, 0.0, -cr, sr, 0.0, -sr, -cr),
            ddry: Matrix3::new(-cp, 0.0, -sp, 0.0, 0.0, 0.0, sp, 0.0, -cp),
        }
    }
}

/// Derivatives of R = Rz(theta) Ry(pitch) Rx(roll) by roll and by pitch.
fn orientation_derivatives(theta: f64, roll: f64, pitch: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let f = Factors::new(theta, roll, pitch);
    (f.rz * f.ry * f.drx, f.rz * f.dry * f.rx)
}

/// Second derivatives of R: (d2/droll2, d2/droll dpitch, d2/dpitch2).
fn orientation_second_derivatives(theta: f64, roll: f64, pitch: f64) -> [Matrix3<f64>; 3] {
    let f = Factors::new(theta, roll, pitch);
    [
        f.rz * f.ry * f.ddrx,
        f.rz * f.dry * f.drx,
        f.rz * f.ddry * f.rx,
    ]
}

/// The potential energy of the body's vertical degrees of freedom u = (z, roll, pitch):
/// V(u) = m g z + sum 1/2 k d_i^2 over penetrating points (depth d_i = ground - point).
/// Its minima are the stable stances (gradient zero: the normal forces carry the weight
/// with no moment about the centre of mass).
struct Potential<'a> {
    terrain: &'a dyn Terrain,
    weight: f64,
    points: &'a [Vector3<f64>],
    x: f64,
    y: f64,
    theta: f64,
}

impl Potential<'_> {
    fn value(&self, u: &Vector3<f64>) -> f64 {
        let k = self.terrain.contact().stiffness;
        let r = orientation(self.theta, u[1], u[2]);
        let mut v = self.weight * u[0];
        for p in self.points {
            let o = r * p;
            let d = self.terrain.height(self.x + o.x, self.y + o.y) - (u[0] + o.z);
            if d > 0.0 {
                v += 0.5 * k * d * d;
            }
        }
        v
    }

    /// The gradient, and with `rates` also its partial derivative in time.
    fn gradient(
        &self,
        u: &Vector3<f64>,
        rates: Option<&[Vector3<f64>]>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let k = self.terrain.contact().stiffness;
        let r = orientation(self.theta, u[1], u[2]).into_inner();
        let (dr_roll, dr_pitch) = orientation_derivatives(self.theta, u[1], u[2]);
        let mut g = Vector3::new(self.weight, 0.0, 0.0);
        let mut gt = Vector3::zeros();
        for (i, p) in self.points.iter().enumerate() {
            let o = r * p;
            let d = self.terrain.height(self.x + o.x, self.y + o.y) - (u[0] + o.z);
            if d <= 0.0 {
                continue;
            }
            let a = Vector3::new(1.0, (dr_roll * p).z, (dr_pitch * p).z);
            g -= a * (k * d);
            if let Some(rates) = rates {
                let v = rates[i];
                let d_dot = -(r * v).z;
                let a_dot = Vector3::new(0.0, (dr_roll * v).z, (dr_pitch * v).z);
                gt -= a * (k * d_dot) + a_dot * (k * d);
            }
        }
        (g, gt)
    }

    /// The Hessian: sum k a a^T - sum k d d2(o_z)/du2 over penetrating points.
    fn hessian(&self, u: &Vector3<f64>) -> Matrix3<f64> {
        let k = self.terrain.contact().stiffness;
        let r = orientation(self.theta, u[1], u[2]).into_inner();
        let (dr_roll, dr_pitch) = orientation_derivatives(self.theta, u[1], u[2]);
        let [rr, rp, pp] = orientation_second_derivatives(self.theta, u[1], u[2]);
        let mut m = Matrix3::zeros();
        for p in self.points {
            let o = r * p;
            let d = self.terrain.height(self.x + o.x, self.y + o.y) - (u[0] + o.z);
            if d <= 0.0 {
                continue;
            }
            let a = Vector3::new(1.0, (dr_roll * p).z, (dr_pitch * p).z);
            m += a * a.transpose() * k;
            let (hrr, hrp, hpp) = ((rr * p).z, (rp * p).z, (pp * p).z);
            m -= Matrix3::new(0.0, 0.0, 0.0, 0.0, hrr, hrp, 0.0, hrp, hpp) * (k * d);
        }
        m
    }
}

/// Solves the vertical balance of the body at horizontal position (x, y) and heading
/// theta: the stable stance (height, roll, pitch) nearest `guess`, a local minimum of
/// the potential energy, where the normal forces carry the weight with no moment about
/// the centre of mass.
pub fn stand(
    terrain: &dyn Terrain,
    mass: f64,
    points: &[Vector3<f64>],
    x: f64,
    y: f64,
    theta: f64,
    guess: Option<(f64, f64, f64)>,
) -> Option<Stance> {
    stand_with_rates(terrain, mass, points, None, x, y, theta, guess).map(|s| s.0)
}

/// [`stand`], and the rates (z', roll', pitch') of the stance for contact point rates
/// `rates` (body frame), by implicit differentiation of the balance.
#[allow(clippy::too_many_arguments)]
pub fn stand_with_rates(
    terrain: &dyn Terrain,
    mass: f64,
    points: &[Vector3<f64>],
    rates: Option<&[Vector3<f64>]>,
    x: f64,
    y: f64,
    theta: f64,
    guess: Option<(f64, f64, f64)>,
) -> Option<(Stance, Vector3<f64>)> {
    let law = terrain.contact();
    let weight = mass * 9.81;
    let pot = Potential {
        terrain,
        weight,
        points,
        x,
        y,
        theta,
    };
    let mut u = match guess {
        Some((z, roll, pitch)) => Vector3::new(z, roll, pitch),
        None => {
            let r = orientation(theta, 0.0, 0.0);
            let lowest = points
                .iter()
                .map(|p| (r * p).z)
                .fold(f64::INFINITY, f64::min);
            Vector3::new(-lowest, 0.0, 0.0)
        }
    };
    let tolerance = 1e-12 * weight;
    let mut iterations = 0;
    let mut g = pot.gradient(&u, None).0;
    while g.norm() > tolerance && iterations < 200 {
        iterations += 1;
        if (g[0] - weight).abs() < 1e-300 {
            // Nothing touches: lower the body until it does.
            u[0] -= weight / (law.stiffness * points.len() as f64) + 1e-4;
            g = pot.gradient(&u, None).0;
            continue;
        }
        let hess = pot.hessian(&u);
        // Newton where the Hessian is positive definite, else a shifted one (descent).
        let step = match hess.cholesky() {
            Some(c) => c.solve(&(-g)),
            None => {
                let shift = hess.symmetric_eigenvalues().min().abs() * 1.1 + 1e-9 * hess.norm();
                (hess + Matrix3::identity() * shift)
                    .cholesky()?
                    .solve(&(-g))
            }
        };
        let v0 = pot.value(&u);
        let slope = g.dot(&step);
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let trial = u + step * alpha;
            let gt = pot.gradient(&trial, None).0;
            if pot.value(&trial) <= v0 + 1e-4 * alpha * slope || gt.norm() < 0.5 * g.norm() {
                u = trial;
                g = gt;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let balanced = g.norm() <= 1e-9 * weight;
    if !balanced || !u.iter().all(|v| v.is_finite()) {
        return None;
    }
    let u_dot = match rates {
        Some(_) => {
            let (_, gt) = pot.gradient(&u, rates);
            pot.hessian(&u).lu().solve(&(-gt))?
        }
        None => Vector3::zeros(),
    };
    let r = orientation(theta, u[1], u[2]);
    let mut stance = Stance {
        z: u[0],
        roll: u[1],
        pitch: u[2],
        iterations,
        ..Default::default()
    };
    for p in points {
        let o = r * p;
        let depth = terrain.height(x + o.x, y + o.y) - (u[0] + o.z);
        stance.normals.push(law.normal_force(depth, 0.0));
        stance.max_depth = stance.max_depth.max(depth);
        stance.offsets.push(o);
    }
    Some((stance, u_dot))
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

/// The planar twist (V_X, V_Y, omega) that minimises the Coulomb dissipation
/// D = sum_i mu_i N_i |u_i|, u_i = V + omega z x r_i + s_i: the quasi-static balance of
/// friction forces and moments (a convex problem). The non-smooth |u| is replaced by
/// sqrt(|u|^2 + eps^2) with eps taken down to `eps_min` m/s, warm-started from `guess`.
pub fn min_dissipation(
    weights: &[f64],
    levers: &[Vector2<f64>],
    drifts: &[Vector2<f64>],
    guess: Vector3<f64>,
    eps_min: f64,
) -> Option<(Vector3<f64>, f64)> {
    // Only loaded contacts take part.
    let loaded: Vec<(f64, Vector2<f64>, Vector2<f64>)> = (0..weights.len())
        .filter(|&i| weights[i] > 0.0)
        .map(|i| (weights[i], levers[i], drifts[i]))
        .collect();
    let total: f64 = loaded.iter().map(|c| c.0).sum();
    if total <= 0.0 {
        return None;
    }
    let slip = |nu: &Vector3<f64>, c: &(f64, Vector2<f64>, Vector2<f64>)| -> Vector2<f64> {
        Vector2::new(nu[0] - nu[2] * c.1.y, nu[1] + nu[2] * c.1.x) + c.2
    };
    let cost = |nu: &Vector3<f64>, eps: f64| -> f64 {
        loaded
            .iter()
            .map(|c| c.0 * (slip(nu, c).norm_squared() + eps * eps).sqrt())
            .sum()
    };
    let newton =
        |mut nu: Vector3<f64>, eps: f64, max_iter: usize| -> Option<(Vector3<f64>, bool)> {
            for _ in 0..max_iter {
                let mut grad = Vector3::zeros();
                let mut hess = Matrix3::zeros();
                for c in &loaded {
                    let u = slip(&nu, c);
                    let rho = (u.norm_squared() + eps * eps).sqrt();
                    let r = c.1;
                    // d u / d nu = [[1, 0, -r_y], [0, 1, r_x]].
                    let g2 = u * (c.0 / rho);
                    let h2 = (Matrix2::identity() - u * u.transpose() / (rho * rho)) * (c.0 / rho);
                    let b = nalgebra::Matrix2x3::new(1.0, 0.0, -r.y, 0.0, 1.0, r.x);
                    grad += b.transpose() * g2;
                    hess += b.transpose() * h2 * b;
                }
                if grad.norm() < 1e-12 * total {
                    return Some((nu, true));
                }
                let trace = hess.trace().max(1e-300);
                let step = (hess + Matrix3::identity() * (1e-14 * trace))
                    .lu()
                    .solve(&(-grad))?;
                let c0 = cost(&nu, eps);
                let mut alpha = 1.0;
                let mut moved = false;
                for _ in 0..50 {
                    let trial = nu + step * alpha;
                    if cost(&trial, eps) <= c0 + 1e-4 * alpha * grad.dot(&step) {
                        nu = trial;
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
        .then(|| (nu, cost(&nu, 0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::TerrainSpec;

    #[test]
    fn analytic_hessian_matches_finite_differences() {
        let t = TerrainSpec::default().build().unwrap();
        let pts: Vec<Vector3<f64>> = (0..12)
            .map(|i| {
                let a = i as f64;
                Vector3::new(
                    0.1 * (a * 1.3).sin(),
                    0.12 * (a * 0.7).cos(),
                    -0.04 - 0.003 * (a * 2.1).sin(),
                )
            })
            .collect();
        let pot = Potential {
            terrain: t.as_ref(),
            weight: 20.0,
            points: &pts,
            x: 0.0,
            y: 0.0,
            theta: 0.4,
        };
        let u = Vector3::new(0.0405, 0.01, -0.02);
        let h = 1e-7;
        let an = pot.hessian(&u);
        for c in 0..3 {
            let mut up = u;
            up[c] += h;
            let mut um = u;
            um[c] -= h;
            let fd = (pot.gradient(&up, None).0 - pot.gradient(&um, None).0) / (2.0 * h);
            assert!(
                (fd - an.column(c)).norm() < 1e-4 * an.norm(),
                "{fd} vs {}",
                an.column(c)
            );
        }
    }

    #[test]
    fn a_flat_square_stands_level_and_carries_its_weight() {
        let t = TerrainSpec::default().build().unwrap();
        let pts: Vec<Vector3<f64>> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .map(|&(x, y)| Vector3::new(0.1 * x, 0.1 * y, -0.04))
            .collect();
        let s = stand(t.as_ref(), 2.0, &pts, 0.0, 0.0, 0.3, None).unwrap();
        let sum: f64 = s.normals.iter().sum();
        assert!((sum - 2.0 * 9.81).abs() < 1e-8);
        assert!(s.roll.abs() < 1e-12 && s.pitch.abs() < 1e-12);
        // Sinkage: 19.62 N over 4 points at 2e4 N/m: 0.245 mm.
        assert!((s.max_depth - 19.62 / 4.0 / 2e4).abs() < 1e-9);
    }

    #[test]
    fn friction_balance_of_a_pivot_and_of_symmetric_drifts() {
        // Two equal contacts drifting in opposite directions along x: the body stays.
        let w = [1.0, 1.0];
        let r = [Vector2::new(0.0, 0.1), Vector2::new(0.0, -0.1)];
        let d = [Vector2::new(0.01, 0.0), Vector2::new(-0.01, 0.0)];
        let (nu, _) = min_dissipation(&w, &r, &d, Vector3::zeros(), 1e-12).unwrap();
        // Opposite drifts at +-y: a pure rotation cancels both exactly (omega = 0.1).
        assert!(
            nu[0].abs() < 1e-9 && nu[1].abs() < 1e-9 && (nu[2] - 0.1).abs() < 1e-6,
            "{nu}"
        );
        // A heavily loaded contact sticks: the body moves so that it does not slip.
        let w = [10.0, 1.0, 1.0];
        let r = [
            Vector2::new(0.0, 0.0),
            Vector2::new(0.1, 0.0),
            Vector2::new(-0.1, 0.0),
        ];
        let d = [
            Vector2::new(0.002, 0.0),
            Vector2::new(0.0, 0.0),
            Vector2::new(0.0, 0.0),
        ];
        let (nu, _) = min_dissipation(&w, &r, &d, Vector3::zeros(), 1e-12).unwrap();
        assert!((nu[0] + 0.002).abs() < 1e-9 && nu[1].abs() < 1e-9, "{nu}");
    }
}
