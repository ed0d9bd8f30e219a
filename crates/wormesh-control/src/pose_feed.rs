//! Poses from an external source (a motion-capture bridge), one per line or datagram:
//! `T X Y HEADING` with T the source's clock in s, X and Y in mm and the heading in
//! degrees, in the source's ground frame, separated by spaces, tabs or commas; blank
//! lines and lines starting with `#` are skipped (docs/control.md, "On the robot").
//!
//! The source is input from outside: a message longer than [`MAX_MESSAGE`] bytes, one
//! that does not parse, a non-finite or out-of-range value and a pose not newer than the
//! last one are rejected and counted; silence is the time since the last accepted pose.
//! Accepted poses are moved into the run's ground frame (origin at the first pose, axes
//! turned so that the first heading is the pilot's start heading), headings unwrapped.

use crate::mocap::Measurement;
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use wormesh_core::kinematics::Pose2;

/// Longest message taken, bytes.
pub const MAX_MESSAGE: usize = 256;
/// Largest |X| and |Y| taken, mm (1 km).
pub const MAX_POSITION_MM: f64 = 1e6;
/// Largest |heading| taken, deg.
pub const MAX_HEADING_DEG: f64 = 1e4;
/// Largest |T| taken, s.
pub const MAX_TIME_S: f64 = 1e9;

/// Why a message was not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    /// Longer than [`MAX_MESSAGE`].
    #[error("a message of {0} bytes or more (at most {MAX_MESSAGE})")]
    TooLong(usize),
    /// Not four numbers.
    #[error("`{0}` is not `T X_MM Y_MM HEADING_DEG` (four numbers)")]
    Malformed(String),
    /// A value not finite or out of its range.
    #[error("`{field}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// Its range.
        allowed: String,
    },
    /// Not newer than the last pose taken.
    #[error("a pose at T = {t} s is not newer than the last one taken (T = {last} s)")]
    OutOfOrder {
        /// Its time, s.
        t: f64,
        /// The last one's, s.
        last: f64,
    },
}

impl Rejection {
    /// A short name of the kind, for the counts.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::TooLong(_) => "too long",
            Self::Malformed(_) => "malformed",
            Self::OutOfRange { .. } => "out of range",
            Self::OutOfOrder { .. } => "out of order",
        }
    }
}

/// One parsed pose in the source's frame: T s, X and Y m, heading rad.
fn parse(text: &str) -> Result<Option<(f64, Pose2)>, Rejection> {
    let line = text.trim();
    if line.is_empty() || line.starts_with('#') {
        return Ok(None);
    }
    let shown = || line.chars().take(60).collect::<String>();
    let fields: Vec<&str> = line
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|f| !f.is_empty())
        .collect();
    let [t, x, y, h] = fields[..] else {
        return Err(Rejection::Malformed(shown()));
    };
    let number = |s: &str| s.parse::<f64>().map_err(|_| Rejection::Malformed(shown()));
    let (t, x, y, h) = (number(t)?, number(x)?, number(y)?, number(h)?);
    let bounded = |field: &'static str, v: f64, max: f64, unit: &str| {
        if v.is_finite() && v.abs() <= max {
            Ok(v)
        } else {
            Err(Rejection::OutOfRange {
                field,
                value: v,
                allowed: format!("a finite number within +-{max:e} {unit}"),
            })
        }
    };
    let t = bounded("T", t, MAX_TIME_S, "s")?;
    let x = bounded("X", x, MAX_POSITION_MM, "mm")?;
    let y = bounded("Y", y, MAX_POSITION_MM, "mm")?;
    let h = bounded("HEADING", h, MAX_HEADING_DEG, "deg")?;
    Ok(Some((
        t,
        Pose2 {
            x: x * 1e-3,
            y: y * 1e-3,
            theta: h.to_radians(),
        },
    )))
}

/// The poses of one run.
#[derive(Debug, Clone)]
pub struct PoseFeed {
    start_heading: f64,
    /// The first pose taken (source frame) and the rotation to the run's frame.
    origin: Option<(Pose2, f64)>,
    last: Option<(f64, f64)>,
    latest: Option<Measurement>,
    /// Least (arrival - T) seen: the source clock's offset from ours, s.
    offset: f64,
    last_arrival: Option<f64>,
    accepted: usize,
    rejected: BTreeMap<&'static str, usize>,
}

impl PoseFeed {
    /// A feed whose first pose becomes the run's start pose with heading `start_heading`
    /// rad.
    pub fn new(start_heading: f64) -> Self {
        Self {
            start_heading,
            origin: None,
            last: None,
            latest: None,
            offset: f64::INFINITY,
            last_arrival: None,
            accepted: 0,
            rejected: BTreeMap::new(),
        }
    }

    /// Takes one message that arrived at `arrival` s (our clock); the rejection is
    /// counted and returned.
    pub fn offer(&mut self, message: &[u8], arrival: f64) -> Result<(), Rejection> {
        let r = self.take(message, arrival);
        if let Err(e) = &r {
            *self.rejected.entry(e.kind()).or_default() += 1;
        }
        r
    }

    fn take(&mut self, message: &[u8], arrival: f64) -> Result<(), Rejection> {
        if message.len() > MAX_MESSAGE {
            return Err(Rejection::TooLong(message.len()));
        }
        let text = std::str::from_utf8(message)
            .map_err(|_| Rejection::Malformed(String::from_utf8_lossy(message).into()))?;
        let Some((t, pose)) = parse(text)? else {
            return Ok(());
        };
        if let Some((last, _)) = self.last {
            if t <= last {
                return Err(Rejection::OutOfOrder { t, last });
            }
        }
        // Unwrapped: the turn nearest the last heading.
        let theta = match self.last {
            Some((_, h)) => h + (pose.theta - h + 0.5 * TAU).rem_euclid(TAU) - 0.5 * TAU,
            None => pose.theta,
        };
        self.last = Some((t, theta));
        let (o, turn) = *self
            .origin
            .get_or_insert((Pose2 { theta, ..pose }, self.start_heading - theta));
        let (s, c) = turn.sin_cos();
        let (dx, dy) = (pose.x - o.x, pose.y - o.y);
        self.offset = self.offset.min(arrival - t);
        self.latest = Some(Measurement {
            t: t + self.offset,
            pose: Pose2 {
                x: c * dx - s * dy,
                y: s * dx + c * dy,
                theta: theta + turn,
            },
        });
        self.last_arrival = Some(arrival);
        self.accepted += 1;
        Ok(())
    }

    /// Counts a message the source cut because it was longer than [`MAX_MESSAGE`].
    pub fn reject_too_long(&mut self, bytes: usize) -> Rejection {
        let e = Rejection::TooLong(bytes);
        *self.rejected.entry(e.kind()).or_default() += 1;
        e
    }

    /// The newest pose taken, in the run's frame, its instant on our clock.
    pub fn latest(&self) -> Option<Measurement> {
        self.latest
    }

    /// Time since the last pose taken at `now` s (our clock); None before the first.
    pub fn silent_for(&self, now: f64) -> Option<f64> {
        self.last_arrival.map(|a| now - a)
    }

    /// Poses taken.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Messages rejected, by kind.
    pub fn rejected(&self) -> &BTreeMap<&'static str, usize> {
        &self.rejected
    }

    /// Messages rejected in all.
    pub fn rejected_total(&self) -> usize {
        self.rejected.values().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_pose_is_the_origin_with_the_start_heading_and_later_ones_follow_it() {
        let mut f = PoseFeed::new(0.0);
        // The source's frame: the robot starts at (1000, 500) mm facing +90 deg.
        f.offer(b"10.0 1000 500 90", 10.05).unwrap();
        let m = f.latest().unwrap();
        assert!(m.pose.x.abs() < 1e-12 && m.pose.y.abs() < 1e-12 && m.pose.theta.abs() < 1e-12);
        // 100 mm further along the source's +Y: +X of the run's frame.
        f.offer(b"10.1, 1000, 600, 80", 10.15).unwrap();
        let m = f.latest().unwrap();
        assert!(
            (m.pose.x - 0.1).abs() < 1e-12 && m.pose.y.abs() < 1e-12,
            "{m:?}"
        );
        assert!((m.pose.theta + 10f64.to_radians()).abs() < 1e-12);
        // The source clock mapped onto ours by the least delay seen (0.05 s).
        assert!((m.t - 10.15).abs() < 1e-9);
        assert_eq!(f.accepted(), 2);
        assert!((f.silent_for(10.65).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn headings_are_unwrapped_across_180_degrees() {
        let mut f = PoseFeed::new(0.0);
        f.offer(b"0 0 0 179", 0.0).unwrap();
        f.offer(b"0.1 0 0 -179", 0.1).unwrap();
        let theta = f.latest().unwrap().pose.theta.to_degrees();
        assert!((theta - 2.0).abs() < 1e-9, "{theta}");
    }

    #[test]
    fn bad_messages_are_rejected_counted_and_change_nothing() {
        let mut f = PoseFeed::new(0.3);
        f.offer(b"1 0 0 0", 1.0).unwrap();
        let good = f.latest();
        let long = vec![b'1'; MAX_MESSAGE + 1];
        let cases: [(&[u8], &str); 8] = [
            (b"1.5 0 0", "malformed"),
            (b"1.5 a 0 0", "malformed"),
            (b"1.5 NaN 0 0", "out of range"),
            (b"1.5 0 inf 0", "out of range"),
            (b"1.5 0 2e6 0", "out of range"),
            (b"1.0 5 5 0", "out of order"),
            (b"0.5 5 5 0", "out of order"),
            (&long, "too long"),
        ];
        for (message, kind) in cases {
            let e = f.offer(message, 2.0).unwrap_err();
            assert_eq!(e.kind(), kind, "{e}");
        }
        assert_eq!(f.latest(), good);
        assert_eq!(f.rejected_total(), 8);
        assert_eq!(f.rejected()["out of order"], 2);
        // Comments and blank lines are neither taken nor rejected; silence counts from
        // the last pose taken.
        f.offer(b"# a comment", 3.0).unwrap();
        f.offer(b"   ", 3.0).unwrap();
        assert_eq!((f.accepted(), f.rejected_total()), (1, 8));
        assert_eq!(f.silent_for(3.0), Some(2.0));
    }
}
