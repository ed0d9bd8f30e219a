//! The closed loop on the robot (`wormesh robot follow`): the same [`Pilot`] as the
//! simulated loop decides each cycle's gait from the poses of an external source, and
//! the bus [`Master`] sends the gait changes as CAN frames (docs/control.md, "On the
//! robot"). A source silent for longer than the timeout, the end of its input, Ctrl-C
//! and every other ending bring the mesh to its safe state: the halt (waves stopped,
//! motors braked).

use crate::pose_source::{Incoming, PoseSource};
use crate::{encode, Master, RobotError, Transport};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use wormesh_control::pose_feed::Rejection;
use wormesh_control::{Pilot, PoseFeed};
use wormesh_core::kinematics::Pose2;
use wormesh_core::Formation;
use wormesh_firmware::can::{CanFrame, Message};

/// The longest wait for a message between the loop's turns.
const TURN: Duration = Duration::from_millis(5);

/// Times the halt is sent at the end (the nodes' watchdog brakes them too if all are
/// lost).
const HALT_REPEATS: usize = 3;

/// A closed-loop run on the robot.
pub struct RobotFollow<'a> {
    /// The formation on the bus.
    pub formation: &'a Formation,
    /// The pilot (controller, follower, the first gait).
    pub pilot: Pilot,
    /// Longest silence of the pose source before the safe state, s.
    pub pose_timeout: f64,
    /// Most gait cycles.
    pub max_cycles: usize,
}

/// What happened, as the loop reports it.
#[derive(Debug)]
pub enum Event<'a> {
    /// A frame was sent.
    Sent(&'a CanFrame),
    /// A message of the pose source was rejected (with the count so far).
    Rejected(&'a Rejection, usize),
    /// A cycle boundary: the decision.
    Cycle(&'a CycleLog),
}

/// One cycle boundary on the robot.
#[derive(Debug, Clone)]
pub struct CycleLog {
    /// The cycle that ended.
    pub cycle: usize,
    /// Time since the start, s.
    pub t_s: f64,
    /// The measured pose carried to now, in the run's ground frame.
    pub estimate: Pose2,
    /// The next cycle's gait.
    pub gait: String,
    /// The gait changed.
    pub changed: bool,
    /// No gait made the wanted stride.
    pub saturated: bool,
    /// The path's end reached.
    pub done: bool,
}

/// How the run ended (each ending halts the mesh).
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// The path's end was reached.
    Reached,
    /// The pose source went silent or ended: why.
    Halted(String),
    /// Stopped on request.
    Interrupted,
    /// The most cycles ran.
    OutOfCycles,
}

/// What a run on the robot did.
#[derive(Debug, Clone)]
pub struct FollowReport {
    /// How it ended.
    pub ending: Ending,
    /// Gait cycles run.
    pub cycles: usize,
    /// Time from the start, s.
    pub time_s: f64,
    /// Gait changes, of them changes of the active chains, and saturated cycles.
    pub counts: (usize, usize, usize),
    /// Poses taken.
    pub poses: usize,
    /// Messages rejected, by kind.
    pub rejected: BTreeMap<String, usize>,
    /// The last measured pose, in the run's ground frame.
    pub last_pose: Option<Pose2>,
    /// Frames sent.
    pub frames: usize,
}

/// The bus side of a run: the master, the transport and the frame count.
struct Bus<'t> {
    master: Master,
    transport: &'t mut dyn Transport,
    frames: usize,
}

impl Bus<'_> {
    fn send_due(&mut self, on: &mut dyn FnMut(Event<'_>)) -> Result<(), RobotError> {
        let mut due = Vec::new();
        self.master.due(&mut due);
        for m in due {
            self.send(&m, on)?;
        }
        Ok(())
    }

    fn send(&mut self, m: &Message, on: &mut dyn FnMut(Event<'_>)) -> Result<(), RobotError> {
        let frame = encode(m)?;
        self.transport.send(&frame)?;
        self.frames += 1;
        on(Event::Sent(&frame));
        Ok(())
    }

    fn halt(&mut self, on: &mut dyn FnMut(Event<'_>)) -> Result<(), RobotError> {
        self.master.halt();
        for k in 0..HALT_REPEATS {
            if k > 0 {
                std::thread::sleep(Duration::from_millis(10));
            }
            self.send(&Message::Halt, on)?;
        }
        Ok(())
    }
}

/// Takes what `source` gave into `feed`; the end of the source is an error message.
fn take(
    feed: &mut PoseFeed,
    incoming: Incoming,
    now: f64,
    source: &str,
    on: &mut dyn FnMut(Event<'_>),
) -> Option<String> {
    let rejection = match incoming {
        Incoming::Message(m) => feed.offer(&m, now).err(),
        Incoming::TooLong(n) => Some(feed.reject_too_long(n)),
        Incoming::Nothing => None,
        Incoming::Closed => return Some(format!("the pose source ({source}) ended")),
    };
    if let Some(r) = rejection {
        on(Event::Rejected(&r, feed.rejected_total()));
    }
    None
}

impl RobotFollow<'_> {
    /// Runs the loop on `transport` with poses from `source` until the path's end, the
    /// safe state, `stop()` or the last cycle. No frame is sent before the first pose
    /// arrives: with none within the timeout it is an error and the robot is not
    /// started.
    pub fn run(
        mut self,
        transport: &mut dyn Transport,
        source: &mut dyn PoseSource,
        stop: &dyn Fn() -> bool,
        on: &mut dyn FnMut(Event<'_>),
    ) -> Result<FollowReport, RobotError> {
        if !(self.pose_timeout.is_finite() && (0.05..=60.0).contains(&self.pose_timeout)) {
            return Err(RobotError::OutOfRange {
                field: "--pose-timeout".into(),
                value: format!("{} s", self.pose_timeout),
                allowed: "a silence in [0.05, 60] s".into(),
            });
        }
        if !(1..=100_000).contains(&self.max_cycles) {
            return Err(RobotError::OutOfRange {
                field: "--max-cycles".into(),
                value: self.max_cycles.to_string(),
                allowed: "1..=100000".into(),
            });
        }
        let name = source.name();
        let clock = Instant::now();
        let now = || clock.elapsed().as_secs_f64();
        let mut feed = PoseFeed::new(self.pilot.start().theta);
        // The first pose sets the run's ground frame; the robot starts only then.
        while feed.accepted() == 0 {
            if now() > self.pose_timeout {
                return Err(RobotError::Pose(format!(
                    "no pose from {name} within --pose-timeout {} s: the robot was not started",
                    self.pose_timeout
                )));
            }
            if stop() {
                return Err(RobotError::Pose(
                    "stopped before the first pose: the robot was not started".into(),
                ));
            }
            let incoming = source.next(TURN)?;
            if let Some(why) = take(&mut feed, incoming, now(), &name, on) {
                return Err(RobotError::Pose(format!(
                    "{why} before its first pose: the robot was not started"
                )));
            }
        }
        let master = Master::new(self.formation, self.pilot.gait(), 0.1)?;
        let mut bus = Bus {
            master,
            transport,
            frames: 0,
        };
        let start = now();
        let period = self.pilot.period();
        let mut cycles = 0usize;
        let ending = loop {
            let t = now();
            let dt = (t - start) - bus.master.time();
            if dt > 0.0 {
                bus.master.advance(dt);
            }
            bus.send_due(on)?;
            if stop() {
                break Ending::Interrupted;
            }
            let incoming = source.next(TURN)?;
            if let Some(why) = take(&mut feed, incoming, now(), &name, on) {
                break Ending::Halted(format!("{why}: the mesh was brought to its safe state"));
            }
            let silent = feed.silent_for(now()).unwrap_or(0.0);
            if silent > self.pose_timeout {
                break Ending::Halted(format!(
                    "no pose from {name} for {silent:.2} s (more than --pose-timeout {} s): the \
                     mesh was brought to its safe state (waves stopped, motors braked)",
                    self.pose_timeout
                ));
            }
            if t - start < (cycles + 1) as f64 * period {
                continue;
            }
            // A cycle boundary.
            cycles += 1;
            let Some(m) = feed.latest() else { continue };
            let more = cycles < self.max_cycles;
            let d = self.pilot.cycle(t, &m, more);
            if let Some(c) = &d.change {
                bus.master
                    .change_to(self.formation, &c.gait, c.window, c.through_flat)?;
            }
            let log = CycleLog {
                cycle: cycles,
                t_s: t - start,
                estimate: d.estimate,
                gait: self.pilot.gait().name.clone(),
                changed: d.change.is_some(),
                saturated: d.plan.saturated && !d.order.done,
                done: d.order.done,
            };
            on(Event::Cycle(&log));
            if d.order.done {
                break Ending::Reached;
            }
            if !more {
                break Ending::OutOfCycles;
            }
        };
        bus.halt(on)?;
        Ok(FollowReport {
            ending,
            cycles,
            time_s: now() - start,
            counts: self.pilot.counts(),
            poses: feed.accepted(),
            rejected: feed
                .rejected()
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
            last_pose: feed.latest().map(|m| m.pose),
            frames: bus.frames,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose_source::LineSource;
    use crate::Loopback;
    use wormesh_control::{HeadingMode, Path, VelocityTable};

    /// A run to a goal 300 mm away with a pose timeout of `timeout` s.
    fn job(f: &Formation, timeout: f64) -> RobotFollow<'_> {
        let pilot = Pilot::new(
            f,
            VelocityTable::builtin().unwrap(),
            Path::to_goal([0.3, 0.0], None).unwrap(),
            HeadingMode::Free,
            0.1,
        )
        .unwrap();
        RobotFollow {
            formation: f,
            pilot,
            pose_timeout: timeout,
            max_cycles: 10,
        }
    }

    /// A reader that gives `lines`, then stays open without a word for `then`.
    struct Script {
        text: std::io::Cursor<Vec<u8>>,
        then: Duration,
    }

    impl std::io::Read for Script {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = self.text.read(buf)?;
            if n == 0 {
                std::thread::sleep(self.then);
            }
            Ok(n)
        }
    }

    fn source(lines: &str, then: Duration) -> LineSource {
        LineSource::new(
            "script",
            std::io::BufReader::new(Script {
                text: std::io::Cursor::new(lines.as_bytes().to_vec()),
                then,
            }),
        )
    }

    #[test]
    fn a_silent_source_halts_the_mesh_after_the_timeout() {
        let f = Formation::imc();
        let job = job(&f, 0.2);
        let mut bus = Loopback::default();
        let mut src = source("0 0 0 0\n0.05 0 0 0\n", Duration::from_secs(5));
        let mut sent = Vec::new();
        let report = job
            .run(&mut bus, &mut src, &|| false, &mut |e| {
                if let Event::Sent(f) = e {
                    sent.push(Message::decode(f).unwrap());
                }
            })
            .unwrap();
        assert!(
            matches!(&report.ending, Ending::Halted(why) if why.contains("--pose-timeout")),
            "{:?}",
            report.ending
        );
        assert!(report.time_s < 1.0, "{} s", report.time_s);
        // The gait and its start went out, then the halt, and nothing after it.
        assert!(sent.contains(&Message::Start { version: 1 }));
        let halt = sent.iter().position(|m| *m == Message::Halt).unwrap();
        assert!(sent[halt..].iter().all(|m| *m == Message::Halt), "{sent:?}");
        assert_eq!(report.poses, 2);
    }

    #[test]
    fn bad_poses_are_counted_and_do_not_feed_the_watchdog() {
        let f = Formation::imc();
        let job = job(&f, 0.2);
        let mut bus = Loopback::default();
        // One good pose, then garbage only: the silence still counts from the good one.
        let mut text = String::from("0 0 0 0\n");
        for _ in 0..50 {
            text.push_str("nan 0 0 0\n0 1 1 1\nhello\n");
        }
        let mut src = source(&text, Duration::from_secs(5));
        let mut warned = 0;
        let report = job
            .run(&mut bus, &mut src, &|| false, &mut |e| {
                if let Event::Rejected(..) = e {
                    warned += 1;
                }
            })
            .unwrap();
        assert!(matches!(report.ending, Ending::Halted(_)));
        assert_eq!(warned, 150);
        assert_eq!(report.rejected["out of range"], 50);
        assert_eq!(report.rejected["out of order"], 50);
        assert_eq!(report.rejected["malformed"], 50);
    }

    #[test]
    fn no_first_pose_means_the_robot_is_never_started() {
        let f = Formation::imc();
        let job = job(&f, 0.1);
        let mut bus = Loopback::default();
        let mut src = source("", Duration::from_secs(5));
        let e = job
            .run(&mut bus, &mut src, &|| false, &mut |_| {})
            .unwrap_err();
        assert!(e.to_string().contains("not started"), "{e}");
        assert!(bus.frames.is_empty());
    }
}
