//! The locomotion kinematics of the paper: Eq. 2 (pose integration), Eqs. 3-4 (side
//! velocities from the wave, [`side_velocity`]), Eqs. 5-9 (body twist, ICR, turning
//! radius, [`body_velocity`]), and the prediction of a gait's motion built from them.

pub mod body_velocity;
pub mod calibrated;
pub mod pose;
pub mod side_velocity;

pub use body_velocity::{Geometry, SideVelocities};
pub use calibrated::{Calibrated, Observation};
pub use pose::{Pose2, Twist};
pub use side_velocity::{ChainWave, NoSlip, SideVelocityModel};

use crate::formation::Formation;
use crate::gait::Gait;
use crate::trajectory::Trajectory;

/// The kinematic prediction of a gait: a constant body twist (Eq. 9) integrated by Eq. 2.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The side-velocity model's name.
    pub model: String,
    /// Side velocities of Eqs. 6-7, m/s.
    pub sides: SideVelocities,
    /// a, b, c of Fig. 7, m.
    pub geometry: Geometry,
    /// Body twist in the local (gait) frame.
    pub twist: Twist,
    /// Wave period, s.
    pub period: f64,
    /// Cycles predicted.
    pub cycles: f64,
    /// Ground-frame paths of the centre of mass and every CM (flat mesh carried along).
    pub trajectory: Trajectory,
}

impl Prediction {
    /// Heading change per wave cycle, rad.
    pub fn heading_per_cycle(&self) -> f64 {
        self.twist.omega * self.period
    }

    /// Turning radius, m; None when the path is straight.
    pub fn turning_radius(&self) -> Option<f64> {
        body_velocity::turning_radius(&self.twist)
    }

    /// ICR in the local frame, m; None when straight.
    pub fn icr(&self) -> Option<[f64; 2]> {
        body_velocity::icr(&self.twist)
    }
}

/// Predicts `cycles` wave cycles of `gait` on `formation` with `model`, sampling the
/// trajectory `samples_per_cycle` times a cycle (and at the end).
///
/// The ground frame coincides with the body frame at t = 0; the local frame is the gait
/// frame (docs/model.md, "Names and frames"), so its heading starts at 0 for Y-chains and -pi/2 for
/// X-chains. Each sample is Eq. 2 integrated exactly from t = 0, so no error accumulates.
///
/// For a formation and a gait that [`Gait::resolve`] accepted and the [`NoSlip`] model
/// (or a [`Calibrated`] one that [`Calibrated::is_compatible`]), every number of the
/// prediction is finite (tests/fuzz_specs.rs). `cycles` must be finite and non-negative
/// and `cycles * samples_per_cycle` a sample count that fits in memory: the callers check
/// `--cycles` and `--samples`.
pub fn predict(
    formation: &Formation,
    gait: &Gait,
    model: &dyn SideVelocityModel,
    cycles: f64,
    samples_per_cycle: usize,
) -> Prediction {
    let g = formation.grounding(gait.active);
    let geometry = Geometry {
        a: g.a,
        b: g.b,
        c: g.c,
    };
    let sides = model.side_velocities(formation, gait);
    let twist = body_velocity::twist_from_sides(&sides, &geometry);
    let period = gait.period();
    let mut bodies = vec!["COM".to_string()];
    bodies.extend(formation.cells().iter().map(|c| c.name()));
    let local: Vec<[f64; 2]> = std::iter::once([0.0, 0.0])
        .chain(
            (0..formation.cells().len())
                .map(|k| gait.active.gait_from_body(formation.flat_position(k))),
        )
        .collect();
    let start = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: gait.active.gait_angle(),
    };
    let samples = (cycles * samples_per_cycle.max(1) as f64).ceil() as usize;
    let duration = cycles * period;
    let mut trajectory = Trajectory::new(bodies);
    let mut points = vec![[0.0; 2]; local.len()];
    trajectory.t.reserve(samples + 1);
    trajectory.xy.reserve((samples + 1) * local.len());
    for k in 0..=samples {
        let t = if samples == 0 {
            0.0
        } else {
            duration * k as f64 / samples as f64
        };
        let pose = start.advanced(&twist, t);
        for (p, l) in points.iter_mut().zip(&local) {
            *p = pose.transform(*l);
        }
        trajectory.push(t, pose.theta, &points);
    }
    Prediction {
        model: model.name(),
        sides,
        geometry,
        twist,
        period,
        cycles,
        trajectory,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::GaitSpec;

    // The paper's claims C1-C5 on the kinematic model: wormesh-study's tests (the same
    // claim code for every source of motion).
    fn run(spec: &GaitSpec) -> Prediction {
        let f = Formation::imc();
        let g = Gait::resolve(spec, &f).unwrap();
        predict(&f, &g, &NoSlip, 4.0, 8)
    }

    fn preset(name: &str) -> GaitSpec {
        crate::gait::presets::spec("gait", name).unwrap()
    }

    #[test]
    fn trajectory_starts_at_the_flat_mesh_and_follows_the_twist() {
        let p = run(&preset("table4"));
        let tr = &p.trajectory;
        assert_eq!(tr.len(), 33);
        let f = Formation::imc();
        let m22 = tr.path("M22").unwrap();
        let k = f.cell_index("M22").unwrap();
        let flat = f.flat_position(k);
        assert!((m22[0][0] - flat[0]).abs() < 1e-12 && (m22[0][1] - flat[1]).abs() < 1e-12);
        let end = tr.heading.last().unwrap() - tr.heading[0];
        assert!((end - p.heading_per_cycle() * 4.0).abs() < 1e-12);
    }
}
