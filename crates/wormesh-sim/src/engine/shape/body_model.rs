//! The mesh as the shape engine sees it: contact points, CM centres, inertia and internal
//! angular momentum in the body frame, as smooth functions of time.
//!
//! The mesh shape does not depend on the body pose. For a steady gait it repeats every
//! cycle, so it is solved once per gait (at `samples` instants of one cycle, loops
//! closed, least energy) and represented by a truncated Fourier series in the gait's
//! phase, whose derivative gives exact shape velocities ([`BodyModel`]). A gait change
//! is not periodic: its window is sampled the same way and interpolated by cubic
//! Hermite splines ([`WindowModel`]). The body frame has its origin at the centre of
//! mass at every instant.

use crate::contact::Element;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Vector3};
use std::f64::consts::TAU;
use wormesh_core::formation::Direction;
use wormesh_core::schedule::{Change, GaitSchedule, Segment};
use wormesh_core::shape::{JmAngles, MeshShape, ShapeSolver};
use wormesh_core::{Formation, Gait};

/// What a contact point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// A CM (index into the formation's cells): a bottom corner.
    Cm(usize),
    /// A JM (index into the formation's JMs): a bottom end of its box.
    Jm(usize),
}

impl Owner {
    /// The surface element the point stands for on morphology `m` (its area from `m`).
    pub fn element(self, m: &wormesh_core::formation::Morphology) -> Element {
        match self {
            Self::Cm(_) => Element::cm_bottom(m),
            Self::Jm(_) => Element::jm_box(m),
        }
    }
}

/// The body at one instant (body frame, SI).
#[derive(Debug, Clone, Default)]
pub struct BodySample {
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
    /// Every CM's pose ([`Part::Modules`], [`Part::All`]).
    pub cm_poses: Vec<Isometry3<f64>>,
    /// Every JM link's pose (its midpoint).
    pub jm_poses: Vec<Isometry3<f64>>,
    /// Every JM's hinge angles, rad.
    pub jm_angles: Vec<JmAngles>,
}

/// The contact points of a formation and their owners (CM bottom corners, JM box ends).
#[derive(Debug, Clone)]
pub struct Layout {
    /// Owners of the contact points.
    pub owners: Vec<Owner>,
    /// The element of each point.
    pub elements: Vec<Element>,
    /// Number of CMs.
    pub n_cms: usize,
    /// Number of JMs.
    pub n_jms: usize,
    /// Hinge angles sampled per JM: 6, or 8 with the passive yaws Y_Pi.
    pub angles_per_jm: usize,
}

impl Layout {
    /// The layout of `formation`: four bottom corners per CM, two box ends per JM.
    pub fn of(formation: &Formation) -> Self {
        let mut owners = Vec::new();
        for c in 0..formation.cells().len() {
            owners.extend([Owner::Cm(c); 4]);
        }
        for k in 0..formation.jms().len() {
            owners.extend([Owner::Jm(k); 2]);
        }
        Self {
            elements: owners
                .iter()
                .map(|o| o.element(&formation.morphology))
                .collect(),
            owners,
            n_cms: formation.cells().len(),
            n_jms: formation.jms().len(),
            angles_per_jm: if formation.morphology.passive_yaw.is_some() {
                8
            } else {
                6
            },
        }
    }

    /// Number of contact points.
    pub fn points(&self) -> usize {
        self.owners.len()
    }

    /// Each CM's sinkage from the contact points' penetrations `depths` m (in the
    /// layout's order): the deepest of its bottom corners, 0 when none touches.
    pub fn cm_depths(&self, depths: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0_f64; self.n_cms];
        for (owner, &d) in self.owners.iter().zip(depths) {
            if let Owner::Cm(c) = *owner {
                out[c] = out[c].max(d);
            }
        }
        out
    }

    /// Scalar rows of a sample: points (3 each), CMs (3 each), inertia (6), momentum (3),
    /// then the modules' poses (12 each: position, rotation matrix by columns) and the
    /// JMs' hinge angles ([`Layout::angles_per_jm`] each).
    fn rows(&self) -> usize {
        self.module_rows() + 12 * (self.n_cms + self.n_jms) + self.angles_per_jm * self.n_jms
    }

    /// The first row of the modules' poses.
    fn module_rows(&self) -> usize {
        3 * self.points() + 3 * self.n_cms + 9
    }

    /// Reads the modules' poses and hinge angles out of rows starting at row `o`; a
    /// rotation is the nearest one to its interpolated matrix.
    fn unpack_modules(&self, value: &DVector<f64>, o: usize, out: &mut BodySample) {
        let pose = |i: usize| {
            let r = o + 12 * i;
            let m = Matrix3::from_iterator((3..12).map(|k| value[r + k]));
            let rot = nalgebra::Rotation3::from_matrix_eps(&m, 1e-12, 20, Default::default());
            Isometry3::from_parts(
                nalgebra::Translation3::new(value[r], value[r + 1], value[r + 2]),
                nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
            )
        };
        out.cm_poses.clear();
        out.cm_poses.extend((0..self.n_cms).map(pose));
        out.jm_poses.clear();
        out.jm_poses
            .extend((self.n_cms..self.n_cms + self.n_jms).map(pose));
        let a = o + 12 * (self.n_cms + self.n_jms);
        out.jm_angles.clear();
        out.jm_angles.extend((0..self.n_jms).map(|k| {
            let n = self.angles_per_jm;
            let v = |i: usize| if i < n { value[a + n * k + i] } else { 0.0 };
            JmAngles {
                roll_1: v(0),
                yaw_1: v(1),
                pitch_1: v(2),
                pitch_2: v(3),
                yaw_2: v(4),
                roll_2: v(5),
                passive_yaw_1: v(6),
                passive_yaw_2: v(7),
            }
        }));
    }

    /// Reads the contact points and their rates out of sampled rows (from row 0).
    fn unpack_points(&self, value: &DVector<f64>, rate: &DVector<f64>, out: &mut BodySample) {
        out.points.clear();
        out.point_rates.clear();
        for i in 0..self.points() {
            out.points.push(Vector3::new(
                value[3 * i],
                value[3 * i + 1],
                value[3 * i + 2],
            ));
            out.point_rates
                .push(Vector3::new(rate[3 * i], rate[3 * i + 1], rate[3 * i + 2]));
        }
    }

    /// Reads the CM centres out of rows starting at row `o`.
    fn unpack_cms(&self, value: &DVector<f64>, o: usize, out: &mut BodySample) {
        out.cms.clear();
        for c in 0..self.n_cms {
            out.cms.push(Vector3::new(
                value[o + 3 * c],
                value[o + 3 * c + 1],
                value[o + 3 * c + 2],
            ));
        }
    }

    /// Reads inertia and internal momentum (and rates) out of rows starting at row `o`.
    fn unpack_inertia(
        &self,
        value: &DVector<f64>,
        rate: &DVector<f64>,
        o: usize,
        out: &mut BodySample,
    ) {
        let sym = |v: &DVector<f64>| {
            Matrix3::new(
                v[o],
                v[o + 3],
                v[o + 4],
                v[o + 3],
                v[o + 1],
                v[o + 5],
                v[o + 4],
                v[o + 5],
                v[o + 2],
            )
        };
        out.inertia = sym(value);
        out.inertia_rate = sym(rate);
        out.internal_momentum = Vector3::new(value[o + 6], value[o + 7], value[o + 8]);
        out.internal_momentum_rate = Vector3::new(rate[o + 6], rate[o + 7], rate[o + 8]);
    }

    /// Reads every row of a sample into `out`.
    fn unpack(&self, value: &DVector<f64>, rate: &DVector<f64>, out: &mut BodySample) {
        let o = 3 * self.points();
        self.unpack_points(value, rate, out);
        self.unpack_cms(value, o, out);
        self.unpack_inertia(value, rate, o + 3 * self.n_cms, out);
        self.unpack_modules(value, self.module_rows(), out);
    }
}

/// The data columns of sampled shapes: contact points, CM centres, composite inertia and
/// internal angular momentum. `dt` is the sampling interval, s; `periodic` when the
/// samples cover one cycle (the momentum's differences then wrap around).
fn columns(
    formation: &Formation,
    layout: &Layout,
    shapes: &[MeshShape],
    dt: f64,
    periodic: bool,
) -> DMatrix<f64> {
    let m = &formation.morphology;
    let samples = shapes.len();
    let h = 0.5 * m.cm_size;
    let corners = [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| Vector3::new(x, y, -h));
    let mut data = DMatrix::zeros(layout.rows(), samples);
    let cm_inertia = Matrix3::identity() * (m.cm_mass * m.cm_size * m.cm_size / 6.0);
    let (jl, jh) = (m.jm_length, m.jm_height);
    let jm_box = |l: f64, a: f64, b: f64| {
        Matrix3::from_diagonal(&Vector3::new(a * a + b * b, l * l + b * b, l * l + a * a))
            * (m.jm_mass / 12.0)
    };
    for (k, s) in shapes.iter().enumerate() {
        let mut col = Vec::with_capacity(data.nrows());
        for pose in &s.cms {
            for p in &corners {
                col.push(pose * Point3::from(*p));
            }
        }
        for (j, pose) in s.jms.iter().enumerate() {
            let along = match formation.jms()[j].direction {
                Direction::X => Vector3::x(),
                Direction::Y => Vector3::y(),
            };
            for sign in [-1.0, 1.0] {
                let p = along * (0.5 * jl * sign) - Vector3::z() * (0.5 * jh);
                col.push(pose * Point3::from(p));
            }
        }
        let mut column: Vec<f64> = col.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        for pose in &s.cms {
            let v = pose.translation.vector;
            column.extend([v.x, v.y, v.z]);
        }
        // Composite inertia about the centre of mass (the origin).
        let mut inertia = Matrix3::zeros();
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
        // samples (one-sided at the ends of a window), rotation of each module by the
        // relative rotation rate.
        let (a, c, span) = if periodic {
            ((k + samples - 1) % samples, (k + 1) % samples, 2.0 * dt)
        } else {
            let (a, c) = (k.saturating_sub(1), (k + 1).min(samples - 1));
            (a, c, (c - a) as f64 * dt)
        };
        let (prev, next) = (&shapes[a], &shapes[c]);
        let mut hint = Vector3::zeros();
        let mut add = |mass: f64,
                       local: Matrix3<f64>,
                       a: &Isometry3<f64>,
                       b: &Isometry3<f64>,
                       c: &Isometry3<f64>| {
            let r = b.translation.vector;
            let v = (c.translation.vector - a.translation.vector) / span;
            let omega = (c.rotation * a.rotation.inverse()).scaled_axis() / span;
            let rot = b.rotation.to_rotation_matrix();
            hint += r.cross(&v) * mass + rot * local * rot.transpose() * omega;
        };
        for c in 0..layout.n_cms {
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
        for pose in s.cms.iter().chain(&s.jms) {
            column.extend(pose.translation.vector.iter());
            column.extend(pose.rotation.to_rotation_matrix().matrix().iter());
        }
        for a in &s.angles {
            column.extend([a.roll_1, a.yaw_1, a.pitch_1, a.pitch_2, a.yaw_2, a.roll_2]);
            if layout.angles_per_jm == 8 {
                column.extend([a.passive_yaw_1, a.passive_yaw_2]);
            }
        }
        data.set_column(k, &DVector::from_vec(column));
    }
    data
}

/// The body model of a steady gait on a formation: a Fourier series in the gait's phase.
#[derive(Debug, Clone)]
pub struct BodyModel {
    /// Total mass, kg.
    pub mass: f64,
    /// Wave period, s.
    pub period: f64,
    /// The contact points.
    pub layout: Layout,
    /// CM edge length, m.
    pub cm_size: f64,
    /// Largest closure residual of the sampled shapes, m.
    pub closure_residual: f64,
    /// Largest passive hinge angle of the sampled shapes, rad.
    pub max_passive_angle: f64,
    /// Largest deviation of the Fourier series from the samples, m.
    pub fit_error: f64,
    w: f64,
    harmonics: usize,
    /// Coefficients: one row per scalar, columns [a0, a1, b1, a2, b2, ...].
    coefficients: DMatrix<f64>,
    /// The hinge angles of each sampled shape (warm starts of the shapes near them).
    sample_angles: Vec<Vec<JmAngles>>,
}

impl BodyModel {
    /// Solves the shape of `gait` at `samples` instants of one cycle and fits `harmonics`
    /// harmonics (at most samples / 2 - 1).
    pub fn build(formation: &Formation, gait: &Gait, samples: usize, harmonics: usize) -> Self {
        let samples = samples.max(8);
        let harmonics = harmonics.clamp(1, samples / 2 - 1);
        let m = &formation.morphology;
        let period = gait.period();
        let layout = Layout::of(formation);
        let mut solver = ShapeSolver::new(formation, gait);
        let mut shapes = Vec::with_capacity(samples);
        // Warm up on the last instants so the first sample starts from a converged shape.
        for k in (samples - 4)..samples {
            solver.solve(period * k as f64 / samples as f64);
        }
        let (mut residual, mut passive): (f64, f64) = (0.0, 0.0);
        for k in 0..samples {
            let s = solver.solve(period * k as f64 / samples as f64);
            residual = residual.max(s.residual_m);
            passive = passive.max(s.max_passive_angle(formation));
            shapes.push(s);
        }
        let data = columns(formation, &layout, &shapes, period / samples as f64, true);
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
            layout,
            cm_size: m.cm_size,
            closure_residual: residual,
            max_passive_angle: passive,
            fit_error: 0.0,
            w: gait.w,
            harmonics,
            coefficients,
            sample_angles: shapes.iter().map(|s| s.angles.clone()).collect(),
        };
        // Fit error on the contact points at the samples.
        let mut sample = BodySample::default();
        let mut err: f64 = 0.0;
        for k in 0..samples {
            model.eval_points(period * k as f64 / n, &mut sample);
            for (i, p) in sample.points.iter().enumerate() {
                let d = data.column(k);
                err = err.max((p - Vector3::new(d[3 * i], d[3 * i + 1], d[3 * i + 2])).norm());
            }
        }
        model.fit_error = err;
        model
    }

    /// Number of contact points.
    pub fn points(&self) -> usize {
        self.layout.points()
    }

    /// The hinge angles of the sampled shape nearest to phase `theta` rad.
    pub fn angles_near_phase(&self, theta: f64) -> &[JmAngles] {
        let n = self.sample_angles.len();
        let k = ((theta.rem_euclid(TAU) / TAU * n as f64).round() as usize) % n.max(1);
        self.sample_angles.get(k).map(Vec::as_slice).unwrap_or(&[])
    }

    /// The Fourier basis and its time derivative at phase `theta` rad.
    fn basis(&self, theta: f64) -> (DVector<f64>, DVector<f64>) {
        let cols = 2 * self.harmonics + 1;
        let mut basis = DVector::zeros(cols);
        let mut dbasis = DVector::zeros(cols);
        basis[0] = 1.0;
        let (s1, c1) = theta.sin_cos();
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
    pub fn eval_points(&self, t: f64, out: &mut BodySample) {
        self.eval_points_at_phase(self.w * t, out)
    }

    /// Evaluates the contact points and their rates at phase `theta` rad (Eq. 1's w t).
    pub fn eval_points_at_phase(&self, theta: f64, out: &mut BodySample) {
        let (basis, dbasis) = self.basis(theta);
        let block = self.coefficients.rows(0, 3 * self.points());
        self.layout
            .unpack_points(&(block * &basis), &(block * &dbasis), out);
    }

    /// Evaluates the CM centres at phase `theta` rad into `out.cms`.
    pub fn eval_cms_at_phase(&self, theta: f64, out: &mut BodySample) {
        let (basis, _) = self.basis(theta);
        let o = 3 * self.points();
        let value = self.coefficients.rows(o, 3 * self.layout.n_cms) * &basis;
        self.layout.unpack_cms(&value, 0, out);
    }

    /// Evaluates the composite inertia and internal momentum (and their rates) at phase
    /// `theta` rad.
    pub fn eval_inertia_at_phase(&self, theta: f64, out: &mut BodySample) {
        let (basis, dbasis) = self.basis(theta);
        let o = 3 * self.points() + 3 * self.layout.n_cms;
        let block = self.coefficients.rows(o, 9);
        self.layout
            .unpack_inertia(&(block * &basis), &(block * &dbasis), 0, out);
    }

    /// Evaluates the modules' poses and hinge angles at phase `theta` rad into `out`.
    pub fn eval_modules_at_phase(&self, theta: f64, out: &mut BodySample) {
        let (basis, _) = self.basis(theta);
        let o = self.layout.module_rows();
        let value = self.coefficients.rows(o, self.layout.rows() - o) * &basis;
        self.layout.unpack_modules(&value, 0, out);
    }

    /// Evaluates everything (points, CMs, inertia, momentum, rates) at phase `theta`.
    pub fn eval_at_phase(&self, theta: f64, out: &mut BodySample) {
        let (basis, dbasis) = self.basis(theta);
        self.layout.unpack(
            &(&self.coefficients * &basis),
            &(&self.coefficients * &dbasis),
            out,
        );
    }

    /// Evaluates everything at time `t` s into `out`.
    pub fn eval(&self, t: f64, out: &mut BodySample) {
        self.eval_at_phase(self.w * t, out)
    }
}

/// The body over the blend window of a gait change: sampled shapes joined by cubic
/// Hermite splines (rates from central differences of the samples).
#[derive(Debug, Clone)]
pub struct WindowModel {
    /// The change it covers.
    pub change: Change,
    /// Largest closure residual of the sampled shapes, m.
    pub closure_residual: f64,
    layout: Layout,
    step: f64,
    values: DMatrix<f64>,
    rates: DMatrix<f64>,
}

impl WindowModel {
    /// Samples the window of `change` in `schedule` at least `per_second` times a second
    /// (and at least 8 times), the first shape solved from `start` (the hinge angles of
    /// the gait before the change at the window's start) when given, else from flat.
    pub fn build(
        formation: &Formation,
        schedule: &dyn GaitSchedule,
        change: &Change,
        per_second: f64,
        start: Option<&[JmAngles]>,
    ) -> Self {
        let layout = Layout::of(formation);
        let n = ((change.duration * per_second).ceil() as usize).max(8);
        let step = change.duration / n as f64;
        let instants: Vec<f64> = (0..=n).map(|k| change.start + step * k as f64).collect();
        // One solver per active direction: a change of the active chains passes through
        // the flat pose, where the two meet.
        let mut solvers: Vec<(Direction, ShapeSolver)> = Vec::new();
        let mut shapes = Vec::with_capacity(n + 1);
        let mut residual: f64 = 0.0;
        for &t in &instants {
            let d = schedule.segment(t).direction();
            let at = match solvers.iter().position(|s| s.0 == d) {
                Some(i) => i,
                None => {
                    let mut solver = ShapeSolver::for_schedule(formation, schedule, d);
                    if let (true, Some(angles)) = (solvers.is_empty(), start) {
                        solver.warm_start(angles);
                    }
                    solvers.push((d, solver));
                    solvers.len() - 1
                }
            };
            let s = solvers[at].1.solve(t);
            residual = residual.max(s.residual_m);
            shapes.push(s);
        }
        let values = columns(formation, &layout, &shapes, step, false);
        let mut rates = DMatrix::zeros(values.nrows(), values.ncols());
        for k in 0..=n {
            let (a, c) = (k.saturating_sub(1), (k + 1).min(n));
            let d = (values.column(c) - values.column(a)) / ((c - a) as f64 * step);
            rates.set_column(k, &d);
        }
        Self {
            change: change.clone(),
            closure_residual: residual,
            layout,
            step,
            values,
            rates,
        }
    }

    fn eval_rows(&self, t: f64) -> (DVector<f64>, DVector<f64>) {
        let n = self.values.ncols() - 1;
        let x = ((t - self.change.start) / self.step).clamp(0.0, n as f64);
        let k = (x.floor() as usize).min(n - 1);
        let s = x - k as f64;
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        let (d00, d10, d01, d11) = (
            (6.0 * s * s - 6.0 * s) / self.step,
            3.0 * s * s - 4.0 * s + 1.0,
            (-6.0 * s * s + 6.0 * s) / self.step,
            3.0 * s * s - 2.0 * s,
        );
        let (p0, p1) = (self.values.column(k), self.values.column(k + 1));
        let (m0, m1) = (self.rates.column(k), self.rates.column(k + 1));
        let h = self.step;
        let value = p0 * h00 + m0 * (h10 * h) + p1 * h01 + m1 * (h11 * h);
        let rate = p0 * d00 + m0 * d10 + p1 * d01 + m1 * d11;
        (value, rate)
    }

    /// Evaluates everything at time `t` s.
    pub fn eval(&self, t: f64, out: &mut BodySample) {
        let (v, r) = self.eval_rows(t);
        self.layout.unpack(&v, &r, out);
    }
}

/// Which parts of the body an evaluation fills (a window model always fills all).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// Contact points and their rates.
    Points,
    /// CM centres.
    Cms,
    /// Contact points, inertia and internal momentum, with rates.
    Dynamics,
    /// The modules' poses and hinge angles (what a viewer draws).
    Modules,
    /// Everything.
    All,
}

/// Models of gaits, and of windows, kept at once: the least recently used goes first.
/// A model dropped and needed again is built again, bit-identical (building is a pure
/// function of the formation, the schedule and the sampling). Bounds the memory and the
/// lookups of long runs whose gait changes every cycle, as a controller's do.
const KEPT: usize = 8;

/// The body models of a run, built as the schedule needs them: one per gait (keyed by
/// the gait's motion, [`Gait::same_motion`]) and one per gait change's window, the
/// [`KEPT`] most recently used of each.
#[derive(Debug)]
pub struct BodyModels<'a> {
    formation: &'a Formation,
    samples: usize,
    harmonics: usize,
    /// Most recently used first.
    gaits: Vec<(Gait, BodyModel)>,
    /// Most recently used first.
    windows: Vec<WindowModel>,
    /// Largest closure residual of every model built, kept or not, m.
    closure_residual: f64,
    /// The contact points (the same for every gait).
    pub layout: Layout,
}

impl<'a> BodyModels<'a> {
    /// An empty cache for `formation`: `samples` shape instants per cycle and `harmonics`
    /// Fourier harmonics per gait.
    pub fn new(formation: &'a Formation, samples: usize, harmonics: usize) -> Self {
        Self {
            formation,
            samples,
            harmonics,
            gaits: Vec::new(),
            windows: Vec::new(),
            closure_residual: 0.0,
            layout: Layout::of(formation),
        }
    }

    /// Total mass, kg.
    pub fn mass(&self) -> f64 {
        self.formation.mass()
    }

    /// The formation modelled.
    pub fn formation(&self) -> &'a Formation {
        self.formation
    }

    /// CM edge length, m.
    pub fn cm_size(&self) -> f64 {
        self.formation.morphology.cm_size
    }

    /// The model of a steady `gait`, built on first use.
    pub fn gait(&mut self, gait: &Gait) -> &BodyModel {
        match self.gaits.iter().position(|(g, _)| g.same_motion(gait)) {
            Some(i) => self.gaits[..=i].rotate_right(1),
            None => {
                let model = BodyModel::build(self.formation, gait, self.samples, self.harmonics);
                self.closure_residual = self.closure_residual.max(model.closure_residual);
                self.gaits.truncate(KEPT - 1);
                self.gaits.insert(0, (gait.clone(), model));
            }
        }
        &self.gaits[0].1
    }

    fn window(&mut self, schedule: &dyn GaitSchedule, change: &Change) -> &WindowModel {
        match self.windows.iter().position(|w| w.change == *change) {
            Some(i) => self.windows[..=i].rotate_right(1),
            None => {
                // As densely as the faster of the two gaits' cycles is sampled.
                let w = [change.start, change.end()]
                    .iter()
                    .map(|&t| schedule.segment(t).gait().w)
                    .fold(0.0, f64::max);
                let per_second = self.samples as f64 * w / TAU;
                // The gait before the change has run: its shape at the window's start.
                let from = match schedule.segment(change.start) {
                    Segment::Blend { from, .. } => from,
                    Segment::Steady { gait, .. } => gait,
                };
                let start = self.gait(from).angles_near_phase(change.phase).to_vec();
                let model =
                    WindowModel::build(self.formation, schedule, change, per_second, Some(&start));
                self.closure_residual = self.closure_residual.max(model.closure_residual);
                self.windows.truncate(KEPT - 1);
                self.windows.insert(0, model);
            }
        }
        &self.windows[0]
    }

    /// Evaluates `what` of the body at time `t` s of `schedule` into `out` (from a halt
    /// on, the shape at the halt, at rest).
    pub fn eval(&mut self, schedule: &dyn GaitSchedule, t: f64, what: Part, out: &mut BodySample) {
        if let Some(h) = schedule.halt().filter(|&h| t >= h) {
            self.eval_moving(schedule, h, what, out);
            out.point_rates
                .iter_mut()
                .for_each(|r| *r = Vector3::zeros());
            out.internal_momentum = Vector3::zeros();
            out.inertia_rate = Matrix3::zeros();
            out.internal_momentum_rate = Vector3::zeros();
            return;
        }
        self.eval_moving(schedule, t, what, out);
    }

    fn eval_moving(
        &mut self,
        schedule: &dyn GaitSchedule,
        t: f64,
        what: Part,
        out: &mut BodySample,
    ) {
        match schedule.segment(t) {
            Segment::Steady { gait, phase } => {
                let model = self.gait(gait);
                match what {
                    Part::Points => model.eval_points_at_phase(phase, out),
                    Part::Cms => model.eval_cms_at_phase(phase, out),
                    Part::Dynamics => {
                        model.eval_points_at_phase(phase, out);
                        model.eval_inertia_at_phase(phase, out);
                    }
                    Part::Modules => model.eval_modules_at_phase(phase, out),
                    Part::All => model.eval_at_phase(phase, out),
                }
            }
            Segment::Blend { change, .. } => self.window(schedule, change).eval(t, out),
        }
    }

    /// Largest closure residual of every shape solved so far, m.
    pub fn closure_residual(&self) -> f64 {
        self.closure_residual
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wormesh_core::GaitSequence;

    #[test]
    fn fourier_model_reproduces_the_sampled_shape() {
        let f = Formation::imc();
        let g = Gait::preset("fig9a", &f).unwrap();
        let model = BodyModel::build(&f, &g, 64, 20);
        assert_eq!(model.points(), 9 * 4 + 12 * 2);
        assert!(model.closure_residual < 1e-9);
        assert!(model.fit_error < 1e-6, "{}", model.fit_error);
        // The velocity is the derivative of the position.
        let (mut a, mut b, mut c) = (
            BodySample::default(),
            BodySample::default(),
            BodySample::default(),
        );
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

    #[test]
    fn the_modules_poses_and_hinge_angles_are_the_solved_shapes() {
        // At a sampled instant the series gives back the solver's shape (the rotations
        // re-orthonormalised), so a viewer draws what the engine moved.
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let model = BodyModel::build(&f, &g, 64, 20);
        let t = 5.0 * g.period() / 64.0;
        let shape = ShapeSolver::new(&f, &g).solve(t);
        let mut out = BodySample::default();
        model.eval_modules_at_phase(g.w * t, &mut out);
        assert_eq!((out.cm_poses.len(), out.jm_poses.len()), (9, 12));
        for (a, b) in out
            .cm_poses
            .iter()
            .chain(&out.jm_poses)
            .zip(shape.cms.iter().chain(&shape.jms))
        {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-6);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-5);
        }
        for (a, b) in out.jm_angles.iter().zip(&shape.angles) {
            assert!((a.pitch_1 - b.pitch_1).abs() < 1e-6 && (a.roll_2 - b.roll_2).abs() < 1e-6);
        }
    }

    #[test]
    fn a_gait_change_is_continuous_with_the_gaits_on_either_side() {
        // fig9a to its X-chain twin through the flat pose: the window's model meets the
        // periodic models at both ends, and its rates are its derivative.
        let f = Formation::imc();
        let a = Gait::preset("fig9a", &f).unwrap();
        let mut spec = wormesh_core::gait::presets::spec("gait", "fig9a").unwrap();
        spec.set("active=x").unwrap();
        let b = Gait::resolve(&spec, &f).unwrap();
        let mut s = GaitSequence::new(a);
        s.change_to(b, 2.5, 4.0).unwrap();
        let mut models = BodyModels::new(&f, 64, 20);
        let (mut x, mut y) = (BodySample::default(), BodySample::default());
        for t in [2.5, 6.5] {
            models.eval(&s, t - 1e-9, Part::All, &mut x);
            models.eval(&s, t + 1e-9, Part::All, &mut y);
            for (p, q) in x.points.iter().zip(&y.points) {
                assert!((p - q).norm() < 1e-6, "t = {t}: {p} vs {q}");
            }
        }
        let h = 1e-5;
        models.eval(&s, 4.5 - h, Part::All, &mut x);
        models.eval(&s, 4.5 + h, Part::All, &mut y);
        let mut mid = BodySample::default();
        models.eval(&s, 4.5, Part::All, &mut mid);
        for i in 0..mid.points.len() {
            let fd = (y.points[i] - x.points[i]) / (2.0 * h);
            assert!((fd - mid.point_rates[i]).norm() < 1e-6);
        }
        // Half way the mesh is flat: the CMs' bottom corners in one plane, the JMs' box
        // ends in another.
        for owner in [Owner::Cm(0), Owner::Jm(0)] {
            let z: Vec<f64> = (0..mid.points.len())
                .filter(|&i| {
                    models.layout.owners[i].element(&f.morphology) == owner.element(&f.morphology)
                })
                .map(|i| mid.points[i].z)
                .collect();
            assert!(z.iter().all(|v| (v - z[0]).abs() < 1e-9), "{z:?}");
        }
        assert!(models.closure_residual() < 1e-9);
    }

    #[test]
    fn a_run_of_many_gaits_keeps_few_models_and_rebuilds_a_dropped_one_bit_identical() {
        // A controller's run: a new beta every change (2.5 s windows, 0.5 s between).
        let f = Formation::imc();
        let with_beta = |k: usize| {
            let mut spec = wormesh_core::gait::presets::spec("gait", "fig9a").unwrap();
            spec.set(&format!("beta={}", 0.05 * k as f64)).unwrap();
            Gait::resolve(&spec, &f).unwrap()
        };
        let mut s = GaitSequence::new(with_beta(0));
        for k in 1..=3 * KEPT {
            s.change_to(with_beta(k), 3.0 * k as f64 - 2.5, 2.5)
                .unwrap();
        }
        let mut models = BodyModels::new(&f, 16, 6);
        let (mut first, mut again) = (BodySample::default(), BodySample::default());
        // Steady gait 0, then a blend window.
        let early = [0.3, 1.7];
        models.eval(&s, early[0], Part::All, &mut first);
        let mut blend = BodySample::default();
        models.eval(&s, early[1], Part::All, &mut blend);
        let mut t = 0.0;
        while t < 3.0 * (3 * KEPT) as f64 + 1.0 {
            models.eval(&s, t, Part::Points, &mut again);
            t += 0.25;
        }
        assert_eq!(models.gaits.len(), KEPT);
        assert_eq!(models.windows.len(), KEPT);
        // Both early models were dropped; built again, they give the same bits.
        for (t, kept) in early.into_iter().zip([&first, &blend]) {
            models.eval(&s, t, Part::All, &mut again);
            assert_eq!(again.points, kept.points, "t = {t} s");
            assert_eq!(again.point_rates, kept.point_rates, "t = {t} s");
            assert_eq!(again.cm_poses, kept.cm_poses, "t = {t} s");
        }
        assert!(models.closure_residual() < 1e-9);
    }
}
