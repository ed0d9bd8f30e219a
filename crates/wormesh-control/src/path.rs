//! Paths to follow: polylines in the ground frame (origin at the start COM, axes as the
//! body frame at the start), m, with optional headings at the waypoints. Presets, a goal
//! (a straight line from the start), or a TOML file of waypoints in millimetres.

use crate::error::ControlError;
use serde::Deserialize;
use std::f64::consts::TAU;
use wormesh_core::angle::wrap_pi;

/// The names of the preset paths.
pub const PRESETS: &[&str] = &["square", "circle", "figure8", "slalom"];

/// Most waypoints of a path.
pub const MAX_WAYPOINTS: usize = 100_000;

/// Farthest waypoint from the start, m.
pub const MAX_EXTENT: f64 = 1000.0;

/// A polyline path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Name for reports.
    pub name: String,
    /// Waypoints, m (at least two, consecutive ones apart).
    pub points: Vec<[f64; 2]>,
    /// Headings at the waypoints, rad (ground frame, body X_b from X_g), if given.
    pub headings: Option<Vec<f64>>,
    /// Arc length at each waypoint, m.
    cumulative: Vec<f64>,
    /// Direction of each segment, unwrapped along the path, rad.
    tangents: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    name: Option<String>,
    waypoint: Vec<WaypointSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointSpec {
    x_mm: f64,
    y_mm: f64,
    heading_deg: Option<f64>,
}

impl Path {
    /// A path through `points` (m); `headings` (rad) one per point if given. Duplicate
    /// consecutive points are an error, as are non-finite or far-away ones.
    pub fn new(
        name: &str,
        points: Vec<[f64; 2]>,
        headings: Option<Vec<f64>>,
    ) -> Result<Self, ControlError> {
        if points.len() < 2 || points.len() > MAX_WAYPOINTS {
            return Err(ControlError::invalid(
                "waypoints",
                format!("{} points", points.len()),
                &format!("2 to {MAX_WAYPOINTS} waypoints"),
            ));
        }
        for (k, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0].hypot(p[1]) <= MAX_EXTENT) {
                return Err(ControlError::invalid(
                    &format!("waypoint {}", k + 1),
                    format!("({} mm, {} mm)", p[0] * 1e3, p[1] * 1e3),
                    &format!("finite coordinates within {} m of the start", MAX_EXTENT),
                ));
            }
        }
        if let Some(h) = &headings {
            if h.len() != points.len() {
                return Err(ControlError::invalid(
                    "heading_deg",
                    format!("{} of {} waypoints", h.len(), points.len()),
                    "a heading on every waypoint, or on none",
                ));
            }
            if let Some(k) = h.iter().position(|a| !(a.is_finite() && a.abs() <= TAU)) {
                return Err(ControlError::invalid(
                    &format!("heading_deg of waypoint {}", k + 1),
                    format!("{} deg", h[k].to_degrees()),
                    "an angle in [-360, 360] deg",
                ));
            }
        }
        let mut cumulative = vec![0.0];
        let mut tangents = Vec::with_capacity(points.len() - 1);
        for (k, w) in points.windows(2).enumerate() {
            let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
            let len = dx.hypot(dy);
            if len < 1e-4 {
                return Err(ControlError::invalid(
                    &format!("waypoint {}", k + 2),
                    format!("({} mm, {} mm)", w[1][0] * 1e3, w[1][1] * 1e3),
                    "a point at least 0.1 mm from the one before",
                ));
            }
            cumulative.push(cumulative[k] + len);
            let a = dy.atan2(dx);
            let t = match tangents.last() {
                Some(&prev) => prev + wrap_pi(a - prev),
                None => a,
            };
            tangents.push(t);
        }
        Ok(Self {
            name: name.to_string(),
            points,
            headings,
            cumulative,
            tangents,
        })
    }

    /// A straight line from the start to `goal` (m), with `heading` (rad) at the goal.
    pub fn to_goal(goal: [f64; 2], heading: Option<f64>) -> Result<Self, ControlError> {
        let headings = heading.map(|h| vec![h, h]);
        Self::new(
            &format!("goal ({:.0} mm, {:.0} mm)", goal[0] * 1e3, goal[1] * 1e3),
            vec![[0.0, 0.0], goal],
            headings,
        )
    }

    /// A preset: `square` (1 m sides, counter-clockwise), `circle` (radius 500 mm, centre
    /// 500 mm to the left of the start), `figure8` (two 300 mm loops through the start),
    /// `slalom` (1.5 m with three 150 mm swings).
    pub fn preset(name: &str) -> Result<Self, ControlError> {
        let arc = |n: usize, f: &dyn Fn(f64) -> [f64; 2]| -> Vec<[f64; 2]> {
            (0..=n).map(|k| f(k as f64 / n as f64)).collect()
        };
        let points = match name {
            "square" => vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]],
            "circle" => arc(128, &|u| {
                let a = TAU * u;
                [0.5 * a.sin(), 0.5 - 0.5 * a.cos()]
            }),
            "figure8" => arc(192, &|u| {
                // Two circles of radius 0.3 m touching at the start: left loop first.
                let a = 2.0 * TAU * u;
                if u < 0.5 {
                    [0.3 * a.sin(), 0.3 - 0.3 * a.cos()]
                } else {
                    [0.3 * a.sin(), -0.3 + 0.3 * a.cos()]
                }
            }),
            "slalom" => arc(150, &|u| [1.5 * u, 0.15 * (3.0 * TAU * u).sin()]),
            other => {
                return Err(ControlError::invalid(
                    "--path",
                    other,
                    &format!(
                        "a preset ({}) or a TOML file of waypoints",
                        PRESETS.join(", ")
                    ),
                ))
            }
        };
        let mut points = points;
        points.dedup();
        Self::new(name, points, None)
    }

    /// A path from the text of a TOML file (`file` names it in errors): `[[waypoint]]`
    /// tables with `x_mm`, `y_mm` and optionally `heading_deg`; `name` optional. The
    /// start (0, 0) is put first unless the first waypoint is it.
    pub fn from_toml(file: &str, text: &str) -> Result<Self, ControlError> {
        let spec: PathFile = toml::from_str(text)
            .map_err(|e| ControlError::file(file, format!("not a path file: {e}")))?;
        let named = |e: ControlError| ControlError::file(file, e.to_string());
        let mut points: Vec<[f64; 2]> = spec
            .waypoint
            .iter()
            .map(|w| [w.x_mm * 1e-3, w.y_mm * 1e-3])
            .collect();
        let given: Vec<Option<f64>> = spec
            .waypoint
            .iter()
            .map(|w| w.heading_deg.map(f64::to_radians))
            .collect();
        let mut headings = match (
            given.iter().all(Option::is_some),
            given.iter().any(Option::is_some),
        ) {
            (true, _) => Some(given.iter().map(|h| h.unwrap_or(0.0)).collect::<Vec<_>>()),
            (false, false) => None,
            (false, true) => {
                return Err(named(ControlError::invalid(
                    "heading_deg",
                    "on some waypoints",
                    "a heading on every waypoint, or on none",
                )))
            }
        };
        if points.first() != Some(&[0.0, 0.0]) {
            points.insert(0, [0.0, 0.0]);
            if let Some(h) = &mut headings {
                h.insert(0, 0.0);
            }
        }
        let name = spec.name.unwrap_or_else(|| file.to_string());
        Self::new(&name, points, headings).map_err(named)
    }

    /// A digest of the waypoints and headings (bit for bit).
    pub fn digest(&self) -> String {
        let mut text = String::new();
        for (k, p) in self.points.iter().enumerate() {
            let h = self.headings.as_ref().map(|h| h[k].to_bits()).unwrap_or(0);
            text.push_str(&format!("{:x},{:x},{h:x};", p[0].to_bits(), p[1].to_bits()));
        }
        crate::table::digest(&text)
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        *self.cumulative.last().unwrap_or(&0.0)
    }

    /// The last waypoint, m.
    pub fn end(&self) -> [f64; 2] {
        self.points[self.points.len() - 1]
    }

    fn segment_at(&self, s: f64) -> usize {
        let k = self.cumulative.partition_point(|&c| c <= s);
        k.saturating_sub(1).min(self.points.len() - 2)
    }

    /// The point at arc length `s` (clamped to the path), m.
    pub fn point_at(&self, s: f64) -> [f64; 2] {
        let s = s.clamp(0.0, self.length());
        let k = self.segment_at(s);
        let (a, b) = (self.points[k], self.points[k + 1]);
        let u = (s - self.cumulative[k]) / (self.cumulative[k + 1] - self.cumulative[k]);
        [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
    }

    /// The direction of travel at arc length `s`, unwrapped along the path, rad.
    pub fn tangent_at(&self, s: f64) -> f64 {
        self.tangents[self.segment_at(s.clamp(0.0, self.length()))]
    }

    /// The heading the waypoints give at arc length `s` (linear between them), rad.
    pub fn heading_at(&self, s: f64) -> Option<f64> {
        let h = self.headings.as_ref()?;
        let s = s.clamp(0.0, self.length());
        let k = self.segment_at(s);
        let u = (s - self.cumulative[k]) / (self.cumulative[k + 1] - self.cumulative[k]);
        Some(h[k] + u * wrap_pi(h[k + 1] - h[k]))
    }

    /// The arc lengths of the waypoints where the path turns by more than `angle` rad.
    pub fn corners(&self, angle: f64) -> Vec<f64> {
        self.tangents
            .windows(2)
            .enumerate()
            .filter(|(_, t)| (t[1] - t[0]).abs() > angle)
            .map(|(k, _)| self.cumulative[k + 1])
            .collect()
    }

    /// The point of the path nearest to `p` with arc length in [from, from + window]:
    /// its arc length and distance, m.
    pub fn project(&self, p: [f64; 2], from: f64, window: f64) -> (f64, f64) {
        let (lo, hi) = (from.max(0.0), (from + window).min(self.length()));
        let mut best = (lo, f64::INFINITY);
        for k in self.segment_at(lo)..=self.segment_at(hi) {
            let (a, b) = (self.points[k], self.points[k + 1]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len2 = ex * ex + ey * ey;
            let u = (((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2).clamp(0.0, 1.0);
            let s = (self.cumulative[k] + u * len2.sqrt()).clamp(lo, hi);
            let q = self.point_at(s);
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            if d < best.1 {
                best = (s, d);
            }
        }
        best
    }

    /// The distance from `p` to the nearest point of the whole path, m.
    pub fn distance(&self, p: [f64; 2]) -> f64 {
        self.project(p, 0.0, self.length()).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn presets_start_at_the_origin_and_have_their_stated_size() {
        let sq = Path::preset("square").unwrap();
        assert!((sq.length() - 4.0).abs() < 1e-12);
        assert_eq!(sq.corners(0.3).len(), 3);
        let c = Path::preset("circle").unwrap();
        // A 128-gon inscribed in the 500 mm circle.
        let chord = 2.0 * 0.5 * (PI / 128.0).sin();
        assert!((c.length() - 128.0 * chord).abs() < 1e-9);
        assert!((c.tangent_at(c.length()) - c.tangent_at(0.0) - TAU).abs() < 0.1);
        for name in PRESETS {
            let p = Path::preset(name).unwrap();
            assert_eq!(p.points[0], [0.0, 0.0], "{name}");
        }
        assert!(Path::preset("spiral")
            .unwrap_err()
            .to_string()
            .contains("square"));
    }

    #[test]
    fn projection_finds_the_nearest_point_within_its_window() {
        let sq = Path::preset("square").unwrap();
        let (s, d) = sq.project([0.5, 0.02], 0.0, 1.0);
        assert!((s - 0.5).abs() < 1e-12 && (d - 0.02).abs() < 1e-12);
        // The start and the end are the same point: the window decides.
        let (s, _) = sq.project([0.0, 0.0], 0.0, 0.5);
        assert!(s.abs() < 1e-12);
        let (s, _) = sq.project([0.0, 0.0], 3.6, 1.0);
        assert!((s - 4.0).abs() < 1e-12);
        assert!((sq.distance([1.1, 0.5]) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_waypoint_file_is_read_in_millimetres_and_bad_ones_name_the_field() {
        let p = Path::from_toml(
            "p.toml",
            "name = \"L\"\n[[waypoint]]\nx_mm = 300\ny_mm = 0\n[[waypoint]]\nx_mm = 300\ny_mm = -200\n",
        )
        .unwrap();
        assert_eq!(p.points, vec![[0.0, 0.0], [0.3, 0.0], [0.3, -0.2]]);
        assert!((p.length() - 0.5).abs() < 1e-12);
        for (text, needle) in [
            ("[[waypoint]]\nx_mm = 1\n", "y_mm"),
            ("[[waypoint]]\nx_mm = 1\ny_mm = 2\nz_mm = 3\n", "z_mm"),
            ("[[waypoint]]\nx_mm = 0\ny_mm = 0\n", "waypoints"),
            ("[[waypoint]]\nx_mm = 1e9\ny_mm = 0\n", "waypoint 2"),
            (
                "[[waypoint]]\nx_mm = 1\ny_mm = 0\nheading_deg = 3\n[[waypoint]]\nx_mm = 2\ny_mm = 0\n",
                "heading_deg",
            ),
        ] {
            let e = Path::from_toml("p.toml", text).unwrap_err().to_string();
            assert!(e.starts_with("p.toml") && e.contains(needle), "{text}: {e}");
        }
    }
}
