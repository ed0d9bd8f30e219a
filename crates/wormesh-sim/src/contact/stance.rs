//! How the mesh stands on the ground: the vertical balance (height, roll, pitch) of the
//! body on its compliant contacts, a minimum of the potential energy.

use super::{ContactModel, Element, ElementKind};
use crate::terrain::Terrain;
use nalgebra::{Matrix3, Rotation3, Vector3};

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
    /// Penetration of each contact point, m (negative: above the ground).
    pub depths: Vec<f64>,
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
pub(crate) fn orientation_derivatives(
    theta: f64,
    roll: f64,
    pitch: f64,
) -> (Matrix3<f64>, Matrix3<f64>) {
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
/// V(u) = m g z + sum E(d_i) over penetrating points (depth d_i = h_i - point height, E
/// the contact model's stored energy, 1/2 k d^2 for a linear spring), with the ground
/// height h_i under each point held at a given value. Its minima are the stable stances
/// (gradient zero: the vertical normal forces carry the weight with no moment about the
/// centre of mass).
///
/// The balance sought is that gradient with each h_i the ground under the point where
/// the stance puts it, a continuous function of u on any ground (bilinear heights are
/// continuous, their slopes are not). It is not the gradient of V with h_i following
/// the points, whose value has kinks at the cell edges of a height field and whose
/// slope there is not the balance's: each Newton step's line search takes V with the
/// heights held where the step starts, whose gradient there is the balance's exactly.
struct Potential<'a> {
    terrain: &'a Terrain,
    /// The ground's height where it is one plane (no lookup per point).
    plane: Option<f64>,
    weight: f64,
    body: &'a ContactBody<'a>,
    x: f64,
    y: f64,
    theta: f64,
    /// Each point's contact law, where the terrain's depends on position (None: its one
    /// law): fixed for one solve, from where the point lies at its start.
    laws: Option<Vec<&'a dyn ContactModel>>,
}

/// The contact points of the body at one instant (body frame, origin at the centre of
/// mass), what each stands for, and the body's mass.
#[derive(Debug, Clone, Copy)]
pub struct ContactBody<'a> {
    /// Mass, kg.
    pub mass: f64,
    /// Contact point positions, m.
    pub points: &'a [Vector3<f64>],
    /// The element of each point.
    pub elements: &'a [Element],
}

/// The rows of the orientation and its derivatives that the vertical balance needs, at
/// one stance u = (z, roll, pitch): a point's world offset is R p, its height z + (R p)_z,
/// and d(R p)_z/d(roll, pitch) the rows of the derivatives times p.
struct Rows {
    /// R (the horizontal rows place the point on an uneven ground).
    r: Matrix3<f64>,
    /// Row z of dR/droll and dR/dpitch.
    d_roll: Vector3<f64>,
    d_pitch: Vector3<f64>,
}

impl Rows {
    fn new(theta: f64, u: &Vector3<f64>) -> Self {
        let (dr_roll, dr_pitch) = orientation_derivatives(theta, u[1], u[2]);
        Self {
            r: orientation(theta, u[1], u[2]).into_inner(),
            d_roll: dr_roll.row(2).transpose(),
            d_pitch: dr_pitch.row(2).transpose(),
        }
    }

    /// The point's height above the centre of mass, (R p)_z.
    fn height(&self, p: &Vector3<f64>) -> f64 {
        self.r[(2, 0)] * p.x + self.r[(2, 1)] * p.y + self.r[(2, 2)] * p.z
    }

    /// d(depth)/du with the sign of d(height)/du: (1, d(R p)_z/droll, d(R p)_z/dpitch).
    fn lever(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(1.0, self.d_roll.dot(p), self.d_pitch.dot(p))
    }
}

impl<'a> Potential<'a> {
    /// The ground position (x, y) m of the point at body offset `p`.
    fn at(&self, rows: &Rows, p: &Vector3<f64>) -> (f64, f64) {
        (
            self.x + rows.r[(0, 0)] * p.x + rows.r[(0, 1)] * p.y + rows.r[(0, 2)] * p.z,
            self.y + rows.r[(1, 0)] * p.x + rows.r[(1, 1)] * p.y + rows.r[(1, 2)] * p.z,
        )
    }

    /// The ground's height under the point at body offset `p` for the stance's
    /// orientation, m.
    fn ground(&self, rows: &Rows, p: &Vector3<f64>) -> f64 {
        match self.plane {
            Some(h) => h,
            None => {
                let (x, y) = self.at(rows, p);
                self.terrain.height(x, y)
            }
        }
    }

    /// The ground's height under every point at stance `u`, m, into `heights`.
    fn grounds(&self, u: &Vector3<f64>, heights: &mut Vec<f64>) {
        let rows = Rows::new(self.theta, u);
        heights.clear();
        heights.extend(self.body.points.iter().map(|p| self.ground(&rows, p)));
    }

    /// Penetration of the point at body offset `p` for stance height `z` over ground
    /// height `ground`, m.
    fn depth(rows: &Rows, p: &Vector3<f64>, z: f64, ground: f64) -> f64 {
        ground - (z + rows.height(p))
    }

    /// The contact law of point `k` (the terrain's one law when it is the same
    /// everywhere).
    fn law(&self, k: usize) -> &dyn ContactModel {
        match &self.laws {
            Some(laws) => laws[k],
            None => self.terrain.contact(),
        }
    }

    /// Each point's law where the terrain's depends on position, from where the point
    /// lies at stance `u`: fixed over one solve, so that the potential stays smooth in
    /// the stance while a point near a patch's edge tilts across it (the tilt moves a
    /// point sideways by its height times the tilt, well under a millimetre).
    fn laws_at(&self, u: &Vector3<f64>) -> Option<Vec<&'a dyn ContactModel>> {
        if self.terrain.uniform_contact() {
            return None;
        }
        let rows = Rows::new(self.theta, u);
        Some(
            self.body
                .points
                .iter()
                .map(|p| {
                    let (x, y) = self.at(&rows, p);
                    self.terrain.contact_at(x, y)
                })
                .collect(),
        )
    }

    /// The value and the gradient, the ground held at `heights` (one a point, m).
    fn value_gradient(&self, u: &Vector3<f64>, heights: &[f64]) -> (f64, Vector3<f64>) {
        let rows = Rows::new(self.theta, u);
        let mut v = self.weight * u[0];
        let mut g = Vector3::new(self.weight, 0.0, 0.0);
        let points = self.body.points.iter().zip(self.body.elements).zip(heights);
        for (k, ((p, &e), &h)) in points.enumerate() {
            let d = Self::depth(&rows, p, u[0], h);
            if d > 0.0 {
                let law = self.law(k);
                v += law.normal_energy(e, d);
                g -= rows.lever(p) * law.normal_force(e, d, 0.0);
            }
        }
        (v, g)
    }

    /// The gradient's partial derivative in time for contact point rates `rates` (body
    /// frame), the ground held at `heights`.
    fn gradient_rate(
        &self,
        u: &Vector3<f64>,
        heights: &[f64],
        rates: &[Vector3<f64>],
    ) -> Vector3<f64> {
        let rows = Rows::new(self.theta, u);
        let mut gt = Vector3::zeros();
        let points = self.body.points.iter().zip(self.body.elements).zip(heights);
        for (k, (((p, &e), &h), v)) in points.zip(rates).enumerate() {
            let d = Self::depth(&rows, p, u[0], h);
            if d <= 0.0 {
                continue;
            }
            let law = self.law(k);
            let d_dot = -rows.height(v);
            let a_dot = Vector3::new(0.0, rows.d_roll.dot(v), rows.d_pitch.dot(v));
            gt -= rows.lever(p) * (law.normal_stiffness(e, d) * d_dot)
                + a_dot * law.normal_force(e, d, 0.0);
        }
        gt
    }

    /// The Hessian: sum k a a^T - sum N d2(o_z)/du2 over penetrating points (k the
    /// contact stiffness, N the normal force), the ground held at `heights`.
    fn hessian(&self, u: &Vector3<f64>, heights: &[f64]) -> Matrix3<f64> {
        let rows = Rows::new(self.theta, u);
        let [rr, rp, pp] = orientation_second_derivatives(self.theta, u[1], u[2]);
        let (rr, rp, pp) = (rr.row(2), rp.row(2), pp.row(2));
        let mut m = Matrix3::zeros();
        let points = self.body.points.iter().zip(self.body.elements).zip(heights);
        for (k, ((p, &e), &h)) in points.enumerate() {
            let d = Self::depth(&rows, p, u[0], h);
            if d <= 0.0 {
                continue;
            }
            let a = rows.lever(p);
            let law = self.law(k);
            let k = law.normal_stiffness(e, d);
            let n = law.normal_force(e, d, 0.0);
            let (hrr, hrp, hpp) = ((rr * p)[0], (rp * p)[0], (pp * p)[0]);
            for i in 0..3 {
                for j in 0..3 {
                    m[(i, j)] += k * a[i] * a[j];
                }
            }
            m[(1, 1)] -= n * hrr;
            m[(1, 2)] -= n * hrp;
            m[(2, 1)] -= n * hrp;
            m[(2, 2)] -= n * hpp;
        }
        m
    }
}

/// The largest residual force and moment of a stance, relative to the weight (N, and
/// N m per m of lever), on every ground: the balance is continuous in the stance even
/// where a contact point crosses a cell edge of a height field, so Newton's method takes
/// it there as anywhere (see [`Potential`]).
pub const BALANCE_TOLERANCE: f64 = 1e-9;

/// Solves the vertical balance of `body` at horizontal position (x, y) and heading
/// theta: the stable stance (height, roll, pitch) nearest `guess`, a local minimum of the
/// potential energy, where the normal forces carry the weight with no moment about the
/// centre of mass.
pub fn stand(
    terrain: &Terrain,
    body: &ContactBody,
    (x, y, theta): (f64, f64, f64),
    guess: Option<(f64, f64, f64)>,
) -> Option<Stance> {
    stand_with_rates(terrain, body, None, (x, y, theta), guess).map(|s| s.0)
}

/// [`stand`], and the rates (z', roll', pitch') of the stance for contact point rates
/// `rates` (body frame), by implicit differentiation of the balance.
pub fn stand_with_rates(
    terrain: &Terrain,
    body: &ContactBody,
    rates: Option<&[Vector3<f64>]>,
    (x, y, theta): (f64, f64, f64),
    guess: Option<(f64, f64, f64)>,
) -> Option<(Stance, Vector3<f64>)> {
    let law = terrain.contact();
    // Gravity's part normal to the ground (all of it on level ground; m g cos a on a
    // slope, whose pull along it the friction balance carries).
    let weight = -body.mass * terrain.gravity().z;
    let points = body.points;
    let mut pot = Potential {
        terrain,
        plane: terrain.ground().plane_height(),
        weight,
        body,
        x,
        y,
        theta,
        laws: None,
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
    pot.laws = pot.laws_at(&u);
    let pot = pot;
    let tolerance = 1e-12 * weight;
    let mut iterations = 0;
    // The ground under each point where the current stance puts it.
    let mut heights = Vec::with_capacity(points.len());
    pot.grounds(&u, &mut heights);
    let (mut v0, mut g) = pot.value_gradient(&u, &heights);
    while g.norm() > tolerance && iterations < 200 {
        iterations += 1;
        if (g[0] - weight).abs() < 1e-300 {
            // Nothing touches: lower the body until it does.
            // A CM corner's stiffness for every point (the first point's when none is).
            let e = body
                .elements
                .iter()
                .find(|e| e.kind == ElementKind::CmBottom)
                .or(body.elements.first());
            let k = e.map_or(0.0, |&e| law.normal_stiffness(e, 0.0));
            if k <= 0.0 {
                return None;
            }
            u[0] -= weight / (k * points.len() as f64) + 1e-4;
            pot.grounds(&u, &mut heights);
            (v0, g) = pot.value_gradient(&u, &heights);
            continue;
        }
        let hess = pot.hessian(&u, &heights);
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
        // The line search on the potential with the ground held where the step starts
        // (smooth, and its gradient at the start is the balance's).
        let slope = g.dot(&step);
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..60 {
            let trial = u + step * alpha;
            let (vt, gt) = pot.value_gradient(&trial, &heights);
            if vt <= v0 + 1e-4 * alpha * slope || gt.norm() < 0.5 * g.norm() {
                u = trial;
                if pot.plane.is_some() {
                    (v0, g) = (vt, gt);
                } else {
                    pot.grounds(&u, &mut heights);
                    (v0, g) = pot.value_gradient(&u, &heights);
                }
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    // With the laws fixed for the solve and the heights held per step, the balance is
    // smooth in the stance on every ground (patch edges and cell edges included).
    let balanced = g.norm() <= BALANCE_TOLERANCE * weight;
    if !balanced || !u.iter().all(|v| v.is_finite()) {
        return None;
    }
    let u_dot = match rates {
        Some(rates) => {
            let gt = pot.gradient_rate(&u, &heights, rates);
            pot.hessian(&u, &heights).lu().solve(&(-gt))?
        }
        None => Vector3::zeros(),
    };
    let rows = Rows::new(theta, &u);
    let mut stance = Stance {
        z: u[0],
        roll: u[1],
        pitch: u[2],
        iterations,
        ..Default::default()
    };
    for (k, ((p, &e), &h)) in points.iter().zip(body.elements).zip(&heights).enumerate() {
        let o = rows.r * p;
        let depth = Potential::depth(&rows, p, u[0], h);
        stance.normals.push(pot.law(k).normal_force(e, depth, 0.0));
        stance.max_depth = stance.max_depth.max(depth);
        stance.depths.push(depth);
        stance.offsets.push(o);
    }
    Some((stance, u_dot))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::TerrainSpec;
    use wormesh_core::GRAVITY;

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
        let elements = vec![Element::cm_bottom(&Default::default()); pts.len()];
        let body = ContactBody {
            mass: 20.0 / GRAVITY,
            points: &pts,
            elements: &elements,
        };
        let pot = Potential {
            terrain: &t,
            plane: None,
            weight: 20.0,
            body: &body,
            x: 0.0,
            y: 0.0,
            theta: 0.4,
            laws: None,
        };
        let u = Vector3::new(0.0405, 0.01, -0.02);
        let h = 1e-7;
        let mut heights = Vec::new();
        pot.grounds(&u, &mut heights);
        let an = pot.hessian(&u, &heights);
        for c in 0..3 {
            let mut up = u;
            up[c] += h;
            let mut um = u;
            um[c] -= h;
            let fd = (pot.value_gradient(&up, &heights).1 - pot.value_gradient(&um, &heights).1)
                / (2.0 * h);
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
        let elements = [Element::cm_bottom(&Default::default()); 4];
        let body = ContactBody {
            mass: 2.0,
            points: &pts,
            elements: &elements,
        };
        let s = stand(&t, &body, (0.0, 0.0, 0.3), None).unwrap();
        let sum: f64 = s.normals.iter().sum();
        assert!((sum - 2.0 * 9.81).abs() < 1e-8);
        assert!(s.roll.abs() < 1e-12 && s.pitch.abs() < 1e-12);
        // Sinkage: 19.62 N over 4 points at 2e4 N/m: 0.245 mm.
        assert!((s.max_depth - 19.62 / 4.0 / 2e4).abs() < 1e-9);
    }
}
