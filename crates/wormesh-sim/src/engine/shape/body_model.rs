//! The mesh as the engines see it: contact points, CM centres, inertia and internal
//! angular momentum in the body frame as smooth periodic functions of time.
//!
//! The mesh shape does not depend on the body pose and repeats every cycle, so it is
//! solved once per gait (at `samples` instants of one cycle, loops closed, least energy)
//! and represented by a truncated Fourier series, whose derivative gives exact shape
//! velocities. The body frame has its origin at the centre of mass at every instant.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::f64::consts::TAU;
use wormesh_core::formation::Direction;
use wormesh_core::shape::ShapeSolver;
use wormesh_core::{Formation, Gait};

/// What a contact point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// A CM (index into the formation's cells): a bottom corner.
    Cm(usize),
    /// A JM (index into the formation's JMs): a bottom end of its box.
    Jm(usize),
}

/// The body at one instant (body frame, SI).
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Contact point positions, m.
    pub points: Vec<Vector3<f64>>,
    /// Contact point velocities relative to the body frame, m/s.
    pub point_rates: Vec<Vector3<f64>>,
    /// CM centres, m.
    pub cms: Vec<Vector3<f64>>,
    /// Composite inertia about the centre of mass, kg m^2.
    pub inertia: Matrix3<f64>,
    /// Angular momentum of the internal motion about the centre of mass, kg m^2/s.
    pub internal_momentum: Vector3<f64>,
    /// Time derivative of `inertia`, kg m^2/s.
    pub inertia_rate: Matrix3<f64>,
    /// Time derivative of `internal_momentum`, kg m^2/s^2.
    pub internal_momentum_rate: Vector3<f64>,
}

/// The body model of a gait on a formation.
#[derive(Debug, Clone)]
pub struct BodyModel {
    /// Total mass, kg.
    pub mass: f64,
    /// Wave period, s.
    pub period: f64,
    /// Owners of the contact points.
    pub owners: Vec<Owner>,
    /// CM edge length, m.
    pub cm_size: f64,
    /// Largest closure residual of the sampled shapes, m.
    pub closure_residual: f64,
    /// Largest passive hinge angle of the sampled shapes, rad.
    pub max_passive_angle: f64,
    /// Largest deviation of the Fourier series from the samples, m.
    pub fit_error: f64,
    n_cms: usize,
    w: f64,
    harmonics: usize,
    /// Coefficients: one row per scalar, columns [a0, a1, b1, a2, b2, ...].
    coefficients: DMatrix<f64>,
}

/// Layout of the scalar rows: points (3 each), CMs (3 each), inertia (6), momentum (3).
fn rows(n_points: usize, n_cms: usize) -> usize {
    3 * n_points + 3 * n_cms + 9
}

impl BodyModel {
    /// Solves the shape of `gait` at `samples` instants of one cycle and fits `harmonics`
    /// harmonics (at most samples / 2 - 1).
    pub fn build(formation: &Formation, gait: &Gait, samples: usize, harmonics: usize) -> Self {
        let samples = samples.max(8);
        let harmonics = harmonics.clamp(1, samples / 2 - 1);
        let m = &formation.morphology;
        let period = gait.period();
        let mut solver = ShapeSolver::new(formation, gait);
        // CM bottom corners, and JM box bottom ends, in their own frames.
        let h = 0.5 * m.cm_size;
        let corners = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| Vector3::new(x, y, -h));
        let mut owners = Vec::new();
        for c in 0..formation.cells().len() {
            owners.extend([Owner::Cm(c); 4]);
        }
        for k in 0..formation.jms().len() {
            owners.extend([Owner::Jm(k); 2]);
        }
        let n_points = owners.len();
        let n_cms = formation.cells().len();
        let mut data = DMatrix::zeros(rows(n_points, n_cms), samples);
        let mut shapes = Vec::with_capacity(samples);
        // Warm up on the last instants so the first sample starts from a converged shape.
        for k in (samples - 4)..samples {
            solver.solve(period * k as f64 / samples as f64);
        }
        let (mut residual, mut passive): (f64, f64) = (0.0, 0.0);
        for k in 0..samples {
            let s = solver.solve(period * k as f64 / samples as f64);
            residual = residual.max(s.residual_m);
            passive = passive.max(s.max_passive_angle(formation, gait));
            shapes.push(s);
        }
        let cm_inertia = Matrix3::identity() * (m.cm_mass * m.cm_size * m.cm_size / 6.0);
        let (jl, jh) = (m.jm_length, m.jm_height);
        for (k, s) in shapes.iter().enumerate() {
            let mut col = Vec::with_capacity(data.nrows());
            for (c, pose) in s.cms.iter().enumerate() {
                let _ = c;
                for p in &corners {
                    col.push(pose * nalgebra::Point3::from(*p));
                }
            }
            for (j, pose) in s.jms.iter().enumerate() {
                let along = match formation.jms()[j].direction {
                    Direction::X => Vector3::x(),
                    Direction::Y => Vector3::y(),
                };
                for sign in [-1.0, 1.0] {
                    let p = along * (0.5 * jl * sign) - Vector3::z() * (0.5 * jh);
                    col.push(pose * nalgebra::Point3::from(p));
                }
            }
            let mut column: Vec<f64> = col.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
            for pose in &s.cms {
                let v = pose.translation.vector;
                column.extend([v.x, v.y, v.z]);
            }
            // Composite inertia about the centre of mass (the origin).
            let mut inertia = Matrix3::zeros();
            let jm_box = |l: f64, a: f64, b: f64| {
                Matrix3::from_diagonal(&Vector3::new(a * a + b * b, l * l + b * b, l * l + a * a))
                    * (m.jm_mass / 12.0)
            };
            for pose in &s.cms {
                let r = pose.translation.vector;
                let rot = pose.rotation.to_rotation_matrix();
                inertia += rot * cm_inertia * rot.transpose()
                    + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m.cm_mass;
            }
            for (j, pose) in s.jms.iter().enumerate() {
                let r = pose.translation.vector;
                let local = match formation.jms()[j].direction {
                    Direction::X => jm_box(jl, jh, jh),
                    Direction::Y => {
                        let b = jm_box(jl, jh, jh);
                        Matrix3::from_diagonal(&Vector3::new(b[(1, 1)], b[(0, 0)], b[(2, 2)]))
                    }
                };
                let rot = pose.rotation.to_rotation_matrix();
                inertia += rot * local * rot.transpose()
                    + (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m.jm_mass;
            }
            column.extend([
                inertia[(0, 0)],
                inertia[(1, 1)],
                inertia[(2, 2)],
                inertia[(0, 1)],
                inertia[(0, 2)],
                inertia[(1, 2)],
            ]);
            // Internal angular momentum: point masses by central differences over the
            // periodic samples, rotation of each module by the relative rotation rate.
            let (prev, next) = (
                &shapes[(k + samples - 1) % samples],
                &shapes[(k + 1) % samples],
            );
            let dt2 = 2.0 * period / samples as f64;
            let mut hint = Vector3::zeros();
            let mut add = |mass: f64,
                           local: Matrix3<f64>,
                           a: &nalgebra::Isometry3<f64>,
                           b: &nalgebra::Isometry3<f64>,
                           c: &nalgebra::Isometry3<f64>| {
                let r = b.translation.vector;
                let v = (c.translation.vector - a.translation.vector) / dt2;
                let omega = (c.rotation * a.rotation.inverse()).scaled_axis() / dt2;
                let rot = b.rotation.to_rotation_matrix();
                hint += r.cross(&v) * mass + rot * local * rot.transpose() * omega;
            };
            for c in 0..n_cms {
                add(m.cm_mass, cm_inertia, &prev.cms[c], &s.cms[c], &next.cms[c]);
            }
            for j in 0..formation.jms().len() {
                add(
                    m.jm_mass,
                    jm_box(jl, jh, jh),
                    &prev.jms[j],
                    &s.jms[j],
                    &next.jms[j],
                );
            }
            column.extend([hint.x, hint.y, hint.z]);
            data.set_column(k, &DVector::from_vec(column));
        }
        // Discrete Fourier transform of each row.
        let cols = 2 * harmonics + 1;
        let mut coefficients = DMatrix::zeros(data.nrows(), cols);
        let n = samples as f64;
        for k in 0..samples {
            let phase = TAU * k as f64 / n;
            coefficients
                .column_mut(0)
                .axpy(1.0 / n, &data.column(k), 1.0);
            for hmc in 1..=harmonics {
                let (s, c) = (phase * hmc as f64).sin_cos();
                coefficients
                    .column_mut(2 * hmc - 1)
                    .axpy(2.0 * c / n, &data.column(k), 1.0);
                coefficients
                    .column_mut(2 * hmc)
                    .axpy(2.0 * s / n, &data.column(k), 1.0);
            }
        }
        let mut model = Self {
            mass: formation.mass(),
            period,
            owners,
            cm_size: m.cm_size,
            closure_residual: residual,
            max_passive_angle: passive,
            fit_error: 0.0,
            n_cms,
            w: gait.w,
            harmonics,
            coefficients,
        };
        // Fit error on the contact points at the samples.
        let mut frame = Frame::default();
        let mut err: f64 = 0.0;
        for k in 0..samples {
            model.eval(period * k as f64 / n, &mut frame);
            for (i, p) in frame.points.iter().enumerate() {
                let d = data.column(k);
                err = err.max((p - Vector3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2])).norm());
            }
        }
        model.fit_error = err;
        model
    }

    /// Number of contact points.
    pub fn points(&self) -> usize {
        self.owners.len()
    }

    /// The Fourier basis and its time derivative at `t`.
    fn basis(&self, t: f64) -> (DVector<f64>, DVector<f64>) {
        let cols = 2 * self.harmonics + 1;
        let mut basis = DVector::zeros(cols);
        let mut dbasis = DVector::zeros(cols);
        basis[0] = 1.0;
        let (s1, c1) = (self.w * t).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for h in 1..=self.harmonics {
            let hw = h as f64 * self.w;
            basis[2 * h - 1] = c;
            basis[2 * h] = s;
            dbasis[2 * h - 1] = -hw * s;
            dbasis[2 * h] = hw * c;
            // Angle addition for the next harmonic.
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
        (basis, dbasis)
    }

    /// Evaluates the contact points and their rates at time `t` s into `out`.
    pub fn eval_points(&self, t: f64, out: &mut Frame) {
        let (basis, dbasis) = self.basis(t);
        let n = self.points();
        let block = self.coefficients.rows(0, 3 * n);
        let value = block * &basis;
        let rate = block * &dbasis;
        out.points.clear();
        out.point_rates.clear();
        for i in 0..n {
            out.points.push(Vector3::new(
                value[3 * i],
                value[3 * i + 1],
                value[3 * i + 2],
            ));
            out.point_rates
                .push(Vector3::new(rate[3 * i], rate[3 * i + 1], rate[3 * i + 2]));
        }
    }

    /// Evaluates the CM centres at time `t` s into `out.cms`.
    pub fn eval_cms(&self, t: f64, out: &mut Frame) {
        let (basis, _) = self.basis(t);
        let value = self.coefficients.rows(3 * self.points(), 3 * self.n_cms) * &basis;
        out.cms.clear();
        for c in 0..self.n_cms {
            out.cms.push(Vector3::new(
                value[3 * c],
                value[3 * c + 1],
                value[3 * c + 2],
            ));
        }
    }

    /// Evaluates the composite inertia and internal momentum (and their rates) at `t`.
    pub fn eval_inertia(&self, t: f64, out: &mut Frame) {
        let (basis, dbasis) = self.basis(t);
        let o = 3 * self.points() + 3 * self.n_cms;
        let block = self.coefficients.rows(o, 9);
        let value = block * &basis;
        let rate = block * &dbasis;
        let sym =
            |v: &DVector<f64>| Matrix3::new(v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2]);
        out.inertia = sym(&value);
        out.inertia_rate = sym(&rate);
        out.internal_momentum = Vector3::new(value[6], value[7], value[8]);
        out.internal_momentum_rate = Vector3::new(rate[6], rate[7], rate[8]);
    }

    /// Evaluates everything at time `t` s into `out`.
    pub fn eval(&self, t: f64, out: &mut Frame) {
        self.eval_points(t, out);
        self.eval_cms(t, out);
        self.eval_inertia(t, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fourier_model_reproduces_the_sampled_shape() {
        let f = Formation::imc();
        let g = Gait::preset("fig9a", &f).unwrap();
        let model = BodyModel::build(&f, &g, 64, 20);
        assert_eq!(model.points(), 9 * 4 + 12 * 2);
        assert!(model.closure_residual < 1e-9);
        assert!(model.fit_error < 1e-6, "{}", model.fit_error);
        // The velocity is the derivative of the position.
        let (mut a, mut b, mut c) = (Frame::default(), Frame::default(), Frame::default());
        let (t, h) = (1.234, 1e-5);
        model.eval(t - h, &mut a);
        model.eval(t, &mut b);
        model.eval(t + h, &mut c);
        for i in 0..model.points() {
            let fd = (c.points[i] - a.points[i]) / (2.0 * h);
            assert!((fd - b.point_rates[i]).norm() < 1e-7);
        }
        // Mass distribution: the composite inertia is positive definite.
        assert!(b.inertia.symmetric_eigenvalues().min() > 0.0);
    }
}
