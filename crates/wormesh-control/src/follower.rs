//! The path follower: once a cycle, from the measured pose to the stride wanted over the
//! next cycle (the [`crate::GaitController`] turns it into a gait).
//!
//! The mesh is holonomic: it translates in any direction whatever its heading, so
//! position and heading are steered apart. Position: a carrot on the path at most one
//! longest stride ahead of the robot's projection (never past the next corner, so
//! corners are not cut), plus a pull back onto the path of `gain` times the cross-track
//! offset. Heading: held, kept tangent to the path, or given by the waypoints; a
//! proportional turn, at most what the gaits make in a cycle.

use crate::path::Path;
use wormesh_core::angle::wrap_pi;
use wormesh_core::kinematics::Pose2;

/// What the heading does along the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeadingMode {
    /// Not controlled (the turn wanted is zero).
    Free,
    /// Held at the start's heading.
    Hold,
    /// Kept tangent to the path (the start's heading relative to the first tangent).
    Tangent,
    /// As the waypoints give it.
    Waypoints,
}

/// Gains and tolerances of the follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerSettings {
    /// Fraction of the cross-track offset removed in one cycle.
    pub gain: f64,
    /// Fraction of the heading error removed in one cycle.
    pub heading_gain: f64,
    /// Distance from the path's end at which it is reached, m.
    pub tolerance: f64,
    /// Heading error at which the end is reached (when the heading is controlled), rad.
    pub heading_tolerance: f64,
    /// Turn at a waypoint above which it is a corner that the carrot stops at, rad.
    pub corner: f64,
    /// Distance at which a corner counts as passed, m.
    pub corner_radius: f64,
}

impl Default for FollowerSettings {
    fn default() -> Self {
        Self {
            gain: 0.8,
            heading_gain: 0.7,
            tolerance: 0.005,
            heading_tolerance: 3f64.to_radians(),
            corner: 20f64.to_radians(),
            corner_radius: 0.008,
        }
    }
}

/// What the follower wants for the next cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Order {
    /// Wanted displacement of the centre of mass, ground frame, m.
    pub displacement: [f64; 2],
    /// Wanted heading change, rad.
    pub turn: f64,
    /// The path is done: the end reached (and its heading, when controlled).
    pub done: bool,
    /// Arc length of the robot's projection on the path, m.
    pub progress: f64,
    /// Distance from the path, m.
    pub cross_track: f64,
}

/// Follows one path.
#[derive(Debug, Clone)]
pub struct Follower {
    path: Path,
    mode: HeadingMode,
    settings: FollowerSettings,
    corners: Vec<f64>,
    progress: f64,
    start_heading: f64,
}

impl Follower {
    /// A follower of `path` from a start heading `start_heading` rad.
    pub fn new(
        path: Path,
        mode: HeadingMode,
        settings: FollowerSettings,
        start_heading: f64,
    ) -> Self {
        let corners = path.corners(settings.corner);
        Self {
            path,
            mode,
            settings,
            corners,
            progress: 0.0,
            start_heading,
        }
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The heading wanted at arc length `s`, rad (None when free).
    pub fn heading_at(&self, s: f64) -> Option<f64> {
        match self.mode {
            HeadingMode::Free => None,
            HeadingMode::Hold => Some(self.start_heading),
            HeadingMode::Tangent => {
                Some(self.start_heading + self.path.tangent_at(s) - self.path.tangent_at(0.0))
            }
            HeadingMode::Waypoints => self.path.heading_at(s),
        }
    }

    /// The order for the next cycle from the pose `pose` (centre of mass and body
    /// heading, ground frame); `reach` is the longest stride of the gaits, m, and
    /// `max_turn` their largest turn per cycle, rad.
    pub fn order(&mut self, pose: &Pose2, reach: f64, max_turn: f64) -> Order {
        let s = &self.settings;
        let p = [pose.x, pose.y];
        let (at, offset) = self.path.project(p, self.progress, (4.0 * reach).max(0.2));
        self.progress = at;
        let end = self.path.end();
        let to_end = (end[0] - p[0]).hypot(end[1] - p[1]);
        let heading_error = self
            .heading_at(self.path.length())
            .map(|h| wrap_pi(h - pose.theta));
        let near_end = self.path.length() - at <= s.tolerance + 1e-9;
        if near_end
            && to_end <= s.tolerance
            && heading_error.is_none_or(|e| e.abs() <= s.heading_tolerance)
        {
            return Order {
                displacement: [0.0, 0.0],
                turn: 0.0,
                done: true,
                progress: at,
                cross_track: offset,
            };
        }
        // The carrot: a stride ahead, not past the next corner not yet passed.
        let mut ahead = reach;
        if let Some(c) = self.corners.iter().find(|&&c| c > at) {
            let corner = self.path.point_at(*c);
            if (corner[0] - p[0]).hypot(corner[1] - p[1]) > s.corner_radius {
                ahead = ahead.min(c - at);
            }
        }
        // Tangent headings: no further than the turn the gaits make.
        if self.mode == HeadingMode::Tangent && max_turn > 0.0 {
            let cap = 0.6 * max_turn;
            for _ in 0..30 {
                let need = (self.path.tangent_at(at + ahead) - self.path.tangent_at(at)).abs();
                if need <= cap || ahead < 1e-3 {
                    break;
                }
                ahead *= 0.8;
            }
        }
        let on = self.path.point_at(at);
        let carrot = self.path.point_at(at + ahead);
        let displacement = [
            carrot[0] - on[0] + s.gain * (on[0] - p[0]),
            carrot[1] - on[1] + s.gain * (on[1] - p[1]),
        ];
        let turn = self
            .heading_at(at + ahead)
            .map(|h| (s.heading_gain * wrap_pi(h - pose.theta)).clamp(-max_turn, max_turn))
            .unwrap_or(0.0);
        Order {
            displacement,
            turn,
            done: false,
            progress: at,
            cross_track: offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64, y: f64, theta: f64) -> Pose2 {
        Pose2 { x, y, theta }
    }

    #[test]
    fn the_order_heads_along_the_path_and_back_onto_it() {
        let fresh = || {
            Follower::new(
                Path::preset("square").unwrap(),
                HeadingMode::Hold,
                FollowerSettings::default(),
                0.0,
            )
        };
        let mut f = fresh();
        // 30 mm left of the first side, 0.2 m along: forward by a stride, 80 % back.
        let o = f.order(&pose(0.2, 0.03, 0.0), 0.05, 0.1);
        assert!((o.displacement[0] - 0.05).abs() < 1e-12);
        assert!((o.displacement[1] + 0.8 * 0.03).abs() < 1e-12);
        assert!((o.cross_track - 0.03).abs() < 1e-12 && !o.done);
        // Near the first corner the carrot stops at it.
        let mut f = fresh();
        let o = f.order(&pose(0.98, 0.0, 0.0), 0.3, 0.1);
        assert!((o.displacement[0] - 0.02).abs() < 1e-12, "{o:?}");
        // Heading held: a turn back, at most the gaits' largest.
        let o = f.order(&pose(0.99, 0.0, 0.5), 0.3, 0.1);
        assert!((o.turn + 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_end_is_reached_within_the_tolerance_only() {
        let goal = Path::to_goal([0.3, 0.0], None).unwrap();
        let mut f = Follower::new(goal, HeadingMode::Free, FollowerSettings::default(), 0.0);
        assert!(!f.order(&pose(0.29, 0.0, 0.0), 0.05, 0.1).done);
        assert!(f.order(&pose(0.297, 0.002, 1.0), 0.05, 0.1).done);
        let goal = Path::to_goal([0.3, 0.0], Some(0.5)).unwrap();
        let mut f = Follower::new(
            goal,
            HeadingMode::Waypoints,
            FollowerSettings::default(),
            0.0,
        );
        assert!(!f.order(&pose(0.3, 0.0, 0.0), 0.05, 0.1).done);
        assert!(f.order(&pose(0.3, 0.0, 0.49), 0.05, 0.1).done);
    }
}
