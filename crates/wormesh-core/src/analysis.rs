//! Analysis of trajectories, shared by every source of motion: mean body velocity in the
//! gait frame, heading rate, turning radius, per-cycle displacement of each CM.

use crate::formation::{ChainEnd, Direction, Formation};
use crate::trajectory::Trajectory;

/// The motion of a trajectory over whole wave cycles, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSummary {
    /// Mean v_x in the gait (local) frame, m/s.
    pub v_x: f64,
    /// Mean v_y in the gait (local) frame, m/s.
    pub v_y: f64,
    /// Mean heading rate, rad/s.
    pub omega: f64,
    /// Heading change per cycle, rad.
    pub heading_per_cycle: f64,
    /// Turning radius |v| / |omega|, m; None when the heading changes by less than 1e-6
    /// rad a cycle.
    pub turning_radius: Option<f64>,
    /// Mean distance each body travels per cycle, m, in the trajectory's body order.
    pub per_cycle_displacement: Vec<(String, f64)>,
    /// First and last time of the analysed window, s.
    pub window: (f64, f64),
    /// Mean heading over the first analysed cycle, rad: the frame the velocity of a
    /// straight motion is reported in (and plots are drawn in).
    pub frame_heading: f64,
    /// Whole cycles analysed.
    pub cycles: usize,
}

impl MotionSummary {
    /// The mean per-cycle travel of one body, m (None for a body not in the trajectory).
    pub fn travel(&self, body: &str) -> Option<f64> {
        self.per_cycle_displacement
            .iter()
            .find(|(n, _)| n == body)
            .map(|p| p.1)
    }

    /// Mean per-cycle travel of the first and of the last chain ends (Fig. 7: P1, P3, P5
    /// and P2, P4, P6) of the chains along `active`, m.
    pub fn chain_end_travel(&self, formation: &Formation, active: Direction) -> [f64; 2] {
        let grounding = formation.grounding(active);
        let mean = |end: ChainEnd| {
            let v: Vec<f64> = grounding
                .points
                .iter()
                .filter(|p| p.end == end)
                .filter_map(|p| self.travel(&formation.cells()[p.cell].name()))
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        [mean(ChainEnd::First), mean(ChainEnd::Last)]
    }
}

/// The samples k - 1 and k around time `t` and the fraction of the way from one to the
/// other (clamped to the samples).
fn bracket(tr: &Trajectory, t: f64) -> (usize, f64) {
    let k =
        tr.t.partition_point(|&s| s <= t)
            .clamp(1, tr.len().max(2) - 1);
    let (t0, t1) = (tr.t[k - 1], tr.t[k]);
    let a = if t1 > t0 {
        ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (k, a)
}

/// Linear interpolation of body `b`'s position at time `t` (clamped to the samples).
pub fn position_at(tr: &Trajectory, b: usize, t: f64) -> [f64; 2] {
    let (k, a) = bracket(tr, t);
    let (p, q) = (tr.row(k - 1)[b], tr.row(k)[b]);
    [p[0] + a * (q[0] - p[0]), p[1] + a * (q[1] - p[1])]
}

/// The heading at time `t`, linearly interpolated (clamped to the samples), rad.
pub fn heading_at(tr: &Trajectory, t: f64) -> f64 {
    let (k, a) = bracket(tr, t);
    tr.heading[k - 1] + a * (tr.heading[k] - tr.heading[k - 1])
}

/// The mean heading over [a, b] (the time average of the piecewise linear heading), rad.
pub fn mean_heading(tr: &Trajectory, a: f64, b: f64) -> f64 {
    if b <= a {
        return heading_at(tr, a);
    }
    let mut knots = vec![a];
    knots.extend(tr.t.iter().copied().filter(|&t| t > a && t < b));
    knots.push(b);
    let area: f64 = knots
        .windows(2)
        .map(|w| 0.5 * (heading_at(tr, w[0]) + heading_at(tr, w[1])) * (w[1] - w[0]))
        .sum();
    area / (b - a)
}

/// Summarises a trajectory whose first body is the centre of mass and whose headings are
/// those of the gait frame, over the whole cycles after `skip_cycles` cycles.
///
/// The velocity is the net displacement of the centre of mass over each whole cycle (the
/// same phase at both ends, so the wiggle within a cycle cancels) in that cycle's mean
/// frame (the gait frame at the mean heading over the cycle), scaled from the chord to the
/// arc of a turning path, averaged over the cycles: for a body moving at a constant twist
/// it is that twist's velocity exactly, however the heading swings within a cycle.
///
/// Returns None when fewer than one whole cycle remains.
pub fn summarize(tr: &Trajectory, period: f64, skip_cycles: usize) -> Option<MotionSummary> {
    if tr.len() < 2 || period <= 0.0 {
        return None;
    }
    let t_first = tr.t[0] + skip_cycles as f64 * period;
    let t_last = *tr.t.last()?;
    let cycles = ((t_last - t_first) / period + 1e-9).floor();
    if cycles < 1.0 {
        return None;
    }
    let cycles = cycles as usize;
    let t_end = t_first + cycles as f64 * period;
    let (mut dx, mut dy) = (0.0, 0.0);
    for k in 0..cycles {
        let (a, b) = (
            t_first + k as f64 * period,
            t_first + (k + 1) as f64 * period,
        );
        let (p, q) = (position_at(tr, 0, a), position_at(tr, 0, b));
        let (s, c) = mean_heading(tr, a, b).sin_cos();
        let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
        // Chord to arc: a turn of d over the cycle shortens the chord by sinc(d/2).
        let half = 0.5 * (heading_at(tr, b) - heading_at(tr, a));
        let arc = if half.abs() > 1e-9 {
            half / half.sin()
        } else {
            1.0
        };
        dx += arc * (c * ex + s * ey);
        dy += arc * (-s * ex + c * ey);
    }
    let duration = t_end - t_first;
    let turn = heading_at(tr, t_end) - heading_at(tr, t_first);
    let omega = turn / duration;
    let (v_x, v_y) = (dx / duration, dy / duration);
    let heading_per_cycle = omega * period;
    let turning_radius = (heading_per_cycle.abs() >= 1e-6).then(|| v_x.hypot(v_y) / omega.abs());
    let per_cycle_displacement = tr
        .bodies
        .iter()
        .enumerate()
        .map(|(b, name)| {
            let mut sum = 0.0;
            for k in 0..cycles {
                let p = position_at(tr, b, t_first + k as f64 * period);
                let q = position_at(tr, b, t_first + (k + 1) as f64 * period);
                sum += (q[0] - p[0]).hypot(q[1] - p[1]);
            }
            (name.clone(), sum / cycles as f64)
        })
        .collect();
    Some(MotionSummary {
        v_x,
        v_y,
        omega,
        heading_per_cycle,
        turning_radius,
        per_cycle_displacement,
        window: (t_first, t_end),
        frame_heading: mean_heading(tr, t_first, t_first + period),
        cycles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Pose2, Twist};

    #[test]
    fn summary_recovers_a_constant_twist() {
        let twist = Twist {
            v_x: -0.003,
            v_y: 0.001,
            omega: 0.02,
        };
        let start = Pose2 {
            x: 0.1,
            y: 0.2,
            theta: -0.5,
        };
        let mut tr = Trajectory::new(vec!["COM".into(), "P".into()]);
        for k in 0..=400 {
            let t = k as f64 * 0.05;
            let p = start.advanced(&twist, t);
            tr.push(
                t,
                p.theta,
                &[p.transform([0.0, 0.0]), p.transform([0.15, 0.0])],
            );
        }
        let s = summarize(&tr, 4.0, 1).unwrap();
        assert_eq!(s.cycles, 4);
        assert!((s.omega - 0.02).abs() < 1e-12);
        // The chord of each cycle's arc, scaled to the arc: the twist's velocity exactly.
        assert!(
            (s.v_x - twist.v_x).abs() < 1e-12 && (s.v_y - twist.v_y).abs() < 1e-12,
            "{s:?}"
        );
        let r = s.turning_radius.unwrap();
        assert!((r - twist.v_x.hypot(twist.v_y) / 0.02).abs() / r < 1e-3);
        assert!(summarize(&tr, 40.0, 0).is_none());
    }

    #[test]
    fn summary_velocity_does_not_depend_on_the_heading_swing_within_a_cycle() {
        // Regression: the velocity was the sum of each step's displacement rotated into
        // that step's heading, so a heading that swings +-13 deg within a cycle (table2's
        // centre CM) shortened a straight 1 mm/s motion along x to cos-weighted 0.99
        // and bent it. Here the COM moves straight along X_g at 1 mm/s while the heading
        // swings as sin(w t): the gait frame's mean heading is 0, the velocity (1, 0).
        let (period, swing) = (4.0, 13f64.to_radians());
        let mut tr = Trajectory::new(vec!["COM".into()]);
        for k in 0..=800 {
            let t = k as f64 * 0.02;
            let h = swing * (std::f64::consts::TAU * t / period).sin();
            tr.push(t, h, &[[1e-3 * t, 0.0]]);
        }
        let s = summarize(&tr, period, 1).unwrap();
        assert!((s.v_x - 1e-3).abs() < 1e-12 && s.v_y.abs() < 1e-12, "{s:?}");
        assert!(s.omega.abs() < 1e-12 && s.frame_heading.abs() < 1e-12);
    }
}
