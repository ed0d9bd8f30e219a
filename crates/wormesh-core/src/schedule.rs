//! Gait schedules: the joint targets over a whole run. A fixed [`Gait`] is one schedule;
//! a [`GaitSequence`] changes gaits during the run, phase-continuously.
//!
//! Every schedule is written in a master phase theta (rad), the `w t` of Eq. 1: a gait's
//! JM k follows phi_v = A_v sin(theta + beta (k-1)), phi_h = A_h sin(theta + sigma +
//! beta (k-1)). A change blends the old gait's targets into the new one's over a window
//! (a smoothstep weight, so targets and their rates stay continuous) while theta runs on
//! at the blended rate: no joint target jumps. Changing the active chains (X to Y or
//! back) fades the old gait out to zero amplitude in the first half of the window and
//! the new one in during the second half, so the mesh passes through the flat pose.

use crate::formation::Direction;
use crate::gait::{Gait, JointTargets};
use std::fmt::Debug;

/// What a schedule commands at one instant.
#[derive(Debug, Clone, Copy)]
pub enum Segment<'a> {
    /// One gait at master phase `phase` (rad).
    Steady {
        /// The gait in effect.
        gait: &'a Gait,
        /// Master phase theta, rad (`w t` for a fixed gait).
        phase: f64,
    },
    /// A change from one gait to the next within its window.
    Blend {
        /// The gait before the change.
        from: &'a Gait,
        /// The gait after it.
        to: &'a Gait,
        /// Master phase theta, rad.
        phase: f64,
        /// Weights of the two gaits' targets, each in [0, 1].
        weights: (f64, f64),
        /// The change (its index in the schedule, its window).
        change: &'a Change,
    },
}

impl<'a> Segment<'a> {
    /// The master phase theta at this instant, rad.
    pub fn phase(&self) -> f64 {
        match self {
            Self::Steady { phase, .. } | Self::Blend { phase, .. } => *phase,
        }
    }

    /// The chains active at this instant (during a change of the active chains: the old
    /// gait's while it fades out, the new one's once it fades in).
    pub fn direction(&self) -> Direction {
        match self {
            Self::Steady { gait, .. } => gait.active,
            Self::Blend {
                from, to, weights, ..
            } => {
                if weights.0 > 0.0 {
                    from.active
                } else {
                    to.active
                }
            }
        }
    }

    /// The gait whose wave leads at this instant (the target of a change once it is half
    /// done).
    pub fn gait(&self) -> &'a Gait {
        match self {
            Self::Steady { gait, .. } => gait,
            Self::Blend {
                from, to, weights, ..
            } => {
                if weights.0 >= weights.1 {
                    from
                } else {
                    to
                }
            }
        }
    }

    /// The commanded angles of JM `jm` (index into the formation's JMs), rad.
    pub fn targets(&self, jm: usize) -> JointTargets {
        match *self {
            Self::Steady { gait, phase } => gait.targets_at_phase(jm, phase),
            Self::Blend {
                from,
                to,
                phase,
                weights,
                ..
            } => {
                let d = self.direction();
                let part = |g: &Gait, w: f64| match g.targets_at_phase(jm, phase) {
                    JointTargets::Active { pitch, yaw } if g.active == d => (w * pitch, w * yaw),
                    _ => (0.0, 0.0),
                };
                let on = from.wave(jm).is_some() && from.active == d
                    || to.wave(jm).is_some() && to.active == d;
                if !on {
                    return JointTargets::Inactive;
                }
                let (a, b) = (part(from, weights.0), part(to, weights.1));
                JointTargets::Active {
                    pitch: a.0 + b.0,
                    yaw: a.1 + b.1,
                }
            }
        }
    }
}

/// The joint targets of a run over time.
pub trait GaitSchedule: Send + Sync + Debug {
    /// What is commanded at time `t` s.
    fn segment(&self, t: f64) -> Segment<'_>;

    /// The gait the run starts with (its period sets the time step).
    fn first(&self) -> &Gait;

    /// Whether the schedule ever leaves its first gait (engines that follow one gait
    /// only refuse a schedule that does).
    fn changes(&self) -> bool {
        false
    }

    /// The commanded angles of JM `jm` at time `t` s, rad.
    fn targets(&self, jm: usize, t: f64) -> JointTargets {
        self.segment(t).targets(jm)
    }

    /// The schedule as a sequence that gaits can be appended to during a run (a
    /// controller's seam); None for a fixed gait.
    fn as_sequence_mut(&mut self) -> Option<&mut GaitSequence> {
        None
    }

    /// The instant from which the schedule holds its targets (the safe state: waves
    /// stopped, joints braked where they are), s; None while the waves run.
    fn halt(&self) -> Option<f64> {
        None
    }

    /// Whether the schedule holds its targets at time `t` s.
    fn halted(&self, t: f64) -> bool {
        self.halt().is_some_and(|h| t >= h)
    }
}

/// A fixed gait: Eq. 1 with theta = w t for the whole run.
impl GaitSchedule for Gait {
    fn segment(&self, t: f64) -> Segment<'_> {
        Segment::Steady {
            gait: self,
            phase: self.w * t,
        }
    }

    fn first(&self) -> &Gait {
        self
    }
}

/// One change of a [`GaitSequence`].
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// Index of the change in its sequence (the gait before it has this index).
    pub index: usize,
    /// Start of the blend window, s.
    pub start: f64,
    /// Length of the blend window, s (0: an instant switch, allowed only where the two
    /// gaits' targets agree at that instant).
    pub duration: f64,
    /// Master phase at the start of the window, rad.
    pub phase: f64,
}

impl Change {
    /// End of the blend window, s.
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }
}

/// Why a gait cannot be appended to a sequence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// A halted sequence takes no more gaits.
    #[error("the run was halted at t = {0} s (the safe state): it takes no more gait changes")]
    Halted(f64),
    /// A change must start after the previous one has finished.
    #[error(
        "a gait change at t = {at} s starts before the previous change ends (t = {previous_end} s)"
    )]
    Overlap {
        /// The requested start, s.
        at: f64,
        /// The end of the last change, s.
        previous_end: f64,
    },
    /// Start time or window that is not a finite non-negative number.
    #[error("`{field}` = {value} is out of range: allowed a finite number >= 0 s")]
    Invalid {
        /// `at` or `duration`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Gaits one after the other, each change blended over its window ([`Change`]).
#[derive(Debug, Clone)]
pub struct GaitSequence {
    gaits: Vec<Gait>,
    changes: Vec<Change>,
    halt: Option<f64>,
}

/// Smoothstep 3u^2 - 2u^3 on [0, 1] (C1: target rates stay continuous).
fn smooth(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// Integral of [`smooth`] from 0 to u.
fn smooth_integral(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (1.0 - 0.5 * u)
}

impl GaitSequence {
    /// A sequence starting with `gait`.
    pub fn new(gait: Gait) -> Self {
        Self {
            gaits: vec![gait],
            changes: Vec::new(),
            halt: None,
        }
    }

    /// The gaits in order.
    pub fn gaits(&self) -> &[Gait] {
        &self.gaits
    }

    /// The changes in order.
    pub fn change_list(&self) -> &[Change] {
        &self.changes
    }

    /// Changes to `gait` from time `at` s, blended over `duration` s.
    pub fn change_to(&mut self, gait: Gait, at: f64, duration: f64) -> Result<(), ScheduleError> {
        if let Some(h) = self.halt {
            return Err(ScheduleError::Halted(h));
        }
        for (field, value) in [("at", at), ("duration", duration)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ScheduleError::Invalid { field, value });
            }
        }
        let previous_end = self.changes.last().map(Change::end).unwrap_or(0.0);
        if at < previous_end {
            return Err(ScheduleError::Overlap { at, previous_end });
        }
        let phase = self.phase(at);
        self.changes.push(Change {
            index: self.changes.len(),
            start: at,
            duration,
            phase,
        });
        self.gaits.push(gait);
        Ok(())
    }

    /// Holds every target from time `at` s on (the safe state: the waves stop and the
    /// joints stay where they are, at rest). A second halt keeps the first.
    pub fn halt_at(&mut self, at: f64) -> Result<(), ScheduleError> {
        if !(at.is_finite() && at >= 0.0) {
            return Err(ScheduleError::Invalid {
                field: "at",
                value: at,
            });
        }
        self.halt.get_or_insert(at);
        Ok(())
    }

    /// The last change that has started by time `t` s, if any: a binary search, since
    /// changes start in time order ([`Self::change_to`] refuses overlaps).
    fn started(&self, t: f64) -> Option<&Change> {
        let n = self.changes.partition_point(|c| c.start <= t);
        n.checked_sub(1).map(|i| &self.changes[i])
    }

    /// The master phase at time `t` s, rad: the integral of the blended rate (held from
    /// the halt on).
    pub fn phase(&self, t: f64) -> f64 {
        let t = self.halt.map_or(t, |h| t.min(h));
        let Some(c) = self.started(t) else {
            return self.gaits[0].w * t;
        };
        let (w0, w1) = (self.gaits[c.index].w, self.gaits[c.index + 1].w);
        if t < c.end() {
            let u = (t - c.start) / c.duration;
            return c.phase + w0 * (t - c.start) + (w1 - w0) * c.duration * smooth_integral(u);
        }
        c.phase + 0.5 * (w0 + w1) * c.duration + w1 * (t - c.end())
    }
}

impl GaitSchedule for GaitSequence {
    fn segment(&self, t: f64) -> Segment<'_> {
        let t = self.halt.map_or(t, |h| t.min(h));
        let phase = self.phase(t);
        match self.started(t) {
            Some(c) if t < c.end() => {
                let (from, to) = (&self.gaits[c.index], &self.gaits[c.index + 1]);
                let u = (t - c.start) / c.duration;
                let weights = if from.active == to.active {
                    let s = smooth(u);
                    (1.0 - s, s)
                } else {
                    // Through zero amplitude: out in the first half, in during the second.
                    (1.0 - smooth(2.0 * u), smooth(2.0 * u - 1.0))
                };
                Segment::Blend {
                    from,
                    to,
                    phase,
                    weights,
                    change: c,
                }
            }
            // After a change's window: the gait it changed to.
            Some(c) => Segment::Steady {
                gait: &self.gaits[c.index + 1],
                phase,
            },
            None => Segment::Steady {
                gait: &self.gaits[0],
                phase,
            },
        }
    }

    fn first(&self) -> &Gait {
        &self.gaits[0]
    }

    fn changes(&self) -> bool {
        !self.changes.is_empty()
    }

    fn as_sequence_mut(&mut self) -> Option<&mut GaitSequence> {
        Some(self)
    }

    fn halt(&self) -> Option<f64> {
        self.halt
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::Formation;
    use crate::gait::presets;

    fn gait(f: &Formation, preset: &str, sets: &[&str]) -> Gait {
        let mut s = presets::spec("gait", preset).unwrap();
        for a in sets {
            s.set(a).unwrap();
        }
        Gait::resolve(&s, f).unwrap()
    }

    /// The largest change of any joint target between consecutive samples `h` s apart
    /// over [t0, t1], rad.
    fn largest_step(f: &Formation, s: &dyn GaitSchedule, t0: f64, t1: f64, h: f64) -> f64 {
        let angles = |t: f64| -> Vec<(f64, f64)> {
            (0..f.jms().len())
                .map(|k| match s.targets(k, t) {
                    JointTargets::Active { pitch, yaw } => (pitch, yaw),
                    JointTargets::Inactive => (0.0, 0.0),
                })
                .collect()
        };
        let mut worst: f64 = 0.0;
        let mut last = angles(t0);
        let mut t = t0;
        while t < t1 {
            t += h;
            let now = angles(t);
            for (a, b) in last.iter().zip(&now) {
                worst = worst.max((a.0 - b.0).abs()).max((a.1 - b.1).abs());
            }
            last = now;
        }
        worst
    }

    #[test]
    fn a_fixed_gait_is_eq1_with_theta_w_t() {
        let f = Formation::imc();
        let g = gait(&f, "table4", &[]);
        for k in 0..f.jms().len() {
            for t in [0.0, 0.37, 11.2] {
                assert_eq!(GaitSchedule::targets(&g, k, t), g.targets(k, t));
            }
        }
    }

    #[test]
    fn switches_of_amplitude_beta_and_active_chains_never_jump() {
        // The fastest target rate of these gaits is A w < 0.3 rad/s: over 1 ms a target
        // moves by under 3e-4 rad; a jump would be the gaits' amplitude (0.08-0.4 rad).
        let f = Formation::imc();
        let h = 1e-3;
        for (to, bound) in [
            (gait(&f, "fig9a", &["A_v=pi/20"]), 1e-3),
            (gait(&f, "fig9a", &["beta=0.5pi"]), 1e-3),
            (gait(&f, "fig9a", &["active=x"]), 1e-3),
            (gait(&f, "fig9a", &["w=0.25pi", "beta=pi"]), 1e-3),
        ] {
            let from = gait(&f, "fig9a", &[]);
            let mut s = GaitSequence::new(from.clone());
            // Mid-cycle, where the targets are far from zero.
            s.change_to(to.clone(), 4.3, 4.0).unwrap();
            let worst = largest_step(&f, &s, 3.0, 10.0, h);
            assert!(worst < bound, "{}: {worst} rad in {h} s", to.name);
            // Before the window the old gait, after it the new one at the running phase.
            for k in 0..f.jms().len() {
                assert_eq!(s.targets(k, 4.2), from.targets_at_phase(k, s.phase(4.2)));
                assert_eq!(s.targets(k, 9.0), to.targets_at_phase(k, s.phase(9.0)));
            }
        }
    }

    #[test]
    fn a_change_of_active_chains_passes_through_the_flat_pose() {
        let f = Formation::imc();
        let mut s = GaitSequence::new(gait(&f, "fig9a", &[]));
        s.change_to(gait(&f, "fig9a", &["active=x"]), 2.0, 4.0)
            .unwrap();
        // Half way: every target zero; before it the Y-chains move, after it the X-chains.
        for k in 0..f.jms().len() {
            match s.targets(k, 4.0) {
                JointTargets::Active { pitch, yaw } => {
                    assert!(pitch.abs() < 1e-15 && yaw.abs() < 1e-15)
                }
                JointTargets::Inactive => {}
            }
            let jm = &f.jms()[k];
            let active = |t: f64| matches!(s.targets(k, t), JointTargets::Active { .. });
            assert_eq!(active(3.0), jm.direction == Direction::Y, "{}", jm.name);
            assert_eq!(active(5.0), jm.direction == Direction::X, "{}", jm.name);
        }
        assert_eq!(s.segment(3.0).direction(), Direction::Y);
        assert_eq!(s.segment(5.0).direction(), Direction::X);
    }

    #[test]
    fn the_phase_runs_on_at_the_blended_rate() {
        let f = Formation::imc();
        let a = gait(&f, "fig9a", &[]);
        let b = gait(&f, "fig9a", &["w=pi"]);
        let mut s = GaitSequence::new(a.clone());
        s.change_to(b.clone(), 3.0, 2.0).unwrap();
        // Before: w_a t; after: the window's mean rate, then w_b.
        assert!((s.phase(2.0) - a.w * 2.0).abs() < 1e-12);
        let end = a.w * 3.0 + 0.5 * (a.w + b.w) * 2.0;
        assert!((s.phase(5.0) - end).abs() < 1e-12);
        assert!((s.phase(7.0) - (end + b.w * 2.0)).abs() < 1e-12);
        // Continuous through the window's ends.
        for t in [3.0, 5.0] {
            assert!((s.phase(t + 1e-9) - s.phase(t - 1e-9)).abs() < 1e-8);
        }
        assert!(matches!(
            s.change_to(a, 4.0, 1.0),
            Err(ScheduleError::Overlap { .. })
        ));
    }

    #[test]
    fn the_segment_of_a_long_sequence_is_the_one_a_scan_of_its_changes_finds() {
        // Guards the binary search in `started` against the plain reading of the
        // changes: before a change's start its gait, within its window the blend, after
        // the last the last gait. Instant and touching changes included.
        let f = Formation::imc();
        let gaits = [gait(&f, "fig9a", &[]), gait(&f, "fig9a", &["w=pi"])];
        let mut s = GaitSequence::new(gaits[0].clone());
        let mut at = 0.5;
        for i in 0..200 {
            let duration = [0.0, 0.5, 1.3][i % 3];
            s.change_to(gaits[(i + 1) % 2].clone(), at, duration)
                .unwrap();
            at += duration + [0.0, 0.25, 2.0][i % 3];
        }
        // Which gait (index into the sequence) or change a scan finds at `t`.
        let scan = |t: f64| -> (&str, usize) {
            for c in s.change_list() {
                if t < c.start {
                    return ("steady", c.index);
                }
                if t < c.end() {
                    return ("blend", c.index);
                }
            }
            ("steady", s.gaits().len() - 1)
        };
        let mut times: Vec<f64> = (0..4000).map(|k| k as f64 * 0.1).collect();
        for c in s.change_list() {
            for t in [c.start, c.end()] {
                times.extend([t - 1e-9, t, t + 1e-9]);
            }
        }
        for t in times {
            let found = match s.segment(t) {
                Segment::Steady { gait, .. } => {
                    let i = s.gaits().iter().position(|g| std::ptr::eq(g, gait));
                    ("steady", i.expect("a gait of the sequence"))
                }
                Segment::Blend { change, .. } => ("blend", change.index),
            };
            assert_eq!(found, scan(t), "at t = {t} s");
        }
    }

    #[test]
    fn a_halt_holds_every_target_even_within_a_change_and_refuses_later_changes() {
        let f = Formation::imc();
        let a = gait(&f, "fig9a", &[]);
        let b = gait(&f, "table3", &[]);
        let mut s = GaitSequence::new(a.clone());
        s.change_to(b.clone(), 3.0, 2.0).unwrap();
        s.halt_at(4.0).unwrap();
        assert!(s.halted(4.0) && !s.halted(3.999));
        for k in 0..f.jms().len() {
            let held = s.targets(k, 4.0);
            for t in [4.5, 10.0, 100.0] {
                assert_eq!(s.targets(k, t), held, "{} at {t} s", f.jms()[k].name);
            }
        }
        assert_eq!(s.phase(50.0), s.phase(4.0));
        assert_ne!(s.targets(0, 3.5), s.targets(0, 4.0));
        assert!(matches!(
            s.change_to(a, 6.0, 1.0),
            Err(ScheduleError::Halted(h)) if h == 4.0
        ));
        // A second halt keeps the first.
        s.halt_at(9.0).unwrap();
        assert_eq!(s.halt(), Some(4.0));
    }
}
