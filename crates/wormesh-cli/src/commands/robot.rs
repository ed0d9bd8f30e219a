//! `wormesh robot`: drive the real robot over CAN (docs/can-protocol.md): send a gait,
//! start, stop, monitor. The bus is a [`Transport`]: Linux SocketCAN behind the cargo
//! feature `socketcan`, or `--dry-run`, which prints the frames (candump style).

use crate::args::GaitArgs;
use crate::commands::steer::{controller_table, goal_path, heading_mode, load_path, HeadingArg};
use crate::progress::cancel;
use crate::say::say;
use anyhow::{bail, ensure, Result};
use std::time::Duration;
use wormesh_control::{HeadingMode, Pilot};
use wormesh_firmware::can::{CanFrame, Message};
use wormesh_robot::follow::{Ending, Event, RobotFollow};
use wormesh_robot::pose_source::{LineSource, PoseSource, UdpSource};
use wormesh_robot::{candump, encode, gait_frames, Loopback, Transport};
use wormesh_study::StudyError;

/// The `robot` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum RobotCommand {
    /// Broadcast a gait (global and per-JM motor waves, with a version).
    SendGait {
        #[command(flatten)]
        gait: GaitArgs,
        /// Gait version the nodes start with.
        #[arg(long = "gait-version", default_value_t = 1)]
        version: u8,
        #[command(flatten)]
        bus: BusArgs,
    },
    /// Start the gait of a version.
    Start {
        /// Gait version.
        #[arg(long = "gait-version", default_value_t = 1)]
        version: u8,
        #[command(flatten)]
        bus: BusArgs,
    },
    /// Stop (the motors coast, the gait is kept).
    Stop {
        #[command(flatten)]
        bus: BusArgs,
    },
    /// Follow a path (or reach a goal) on the robot: poses from a motion-capture bridge
    /// (lines on standard input or UDP datagrams: `T X_MM Y_MM HEADING_DEG`), the gait
    /// changes as CAN frames; a silent source, Ctrl-C and every other ending halt the
    /// mesh (waves stopped, motors braked).
    Follow(FollowArgs),
    /// Print the heartbeats, telemetry and faults on the bus.
    Monitor {
        /// How long to listen, s.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        #[command(flatten)]
        bus: BusArgs,
    },
}

/// Options of `wormesh robot follow`.
#[derive(Debug, clap::Args)]
pub struct FollowArgs {
    /// The path, as `wormesh follow --path`: `square`, `circle`, `figure8`, `slalom` or a
    /// waypoint TOML file (ground frame of the run: origin at the first pose's COM, axes
    /// as the body frame there).
    #[arg(long, required_unless_present = "goal", conflicts_with = "goal")]
    pub path: Option<String>,
    /// A goal instead of a path: X_MM,Y_MM in the run's ground frame (`-300,0` works).
    #[arg(long, value_name = "X_MM,Y_MM", allow_hyphen_values = true)]
    pub goal: Option<String>,
    /// What the heading does along the path [default: waypoints for a file with
    /// headings, else hold; free for a goal].
    #[arg(long, value_enum)]
    pub heading: Option<HeadingArg>,
    /// A formation: `imc` (default), `wormesh2-prototype` or a TOML file.
    #[arg(long, short = 'f')]
    pub formation: Option<String>,
    /// The velocity table the controller inverts (as `wormesh follow --controller`).
    #[arg(long, default_value = "builtin")]
    pub controller: String,
    /// Where the poses come from: `stdin`, or `udp:PORT` (bound to 127.0.0.1), or
    /// `udp:ADDRESS:PORT` to listen elsewhere.
    #[arg(long, default_value = "stdin")]
    pub pose: String,
    /// Longest silence of the pose source, s, before the safe state (0.05..=60).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub pose_timeout: f64,
    /// Most gait cycles (1..=100000).
    #[arg(long, default_value_t = 400)]
    pub max_cycles: usize,
    /// Window of a gait change, as a fraction of a cycle (0.05..=1).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub blend: f64,
    #[command(flatten)]
    pub bus: BusArgs,
}

/// Which bus.
#[derive(Debug, clap::Args)]
pub struct BusArgs {
    /// The SocketCAN interface (needs the `socketcan` feature).
    #[arg(long, default_value = "can0")]
    pub interface: String,
    /// Print the frames instead of sending them.
    #[arg(long)]
    pub dry_run: bool,
    /// Print each frame as a JSON line (`{"frame": "020#...", "message": "..."}`).
    #[arg(long)]
    pub json: bool,
}

/// One frame as text: candump notation and the decoded message, or a JSON line.
fn show(f: &CanFrame, json: bool) -> String {
    let decoded = Message::decode(f)
        .map(|m| format!("{m:?}"))
        .unwrap_or_else(|e| format!("undecodable: {e:?}"));
    if json {
        serde_json::json!({"frame": candump(f), "message": decoded}).to_string()
    } else {
        format!("{}  {decoded}", candump(f))
    }
}

fn open(bus: &BusArgs) -> Result<Box<dyn Transport>> {
    if bus.dry_run {
        return Ok(Box::new(Loopback::default()));
    }
    #[cfg(feature = "socketcan")]
    {
        Ok(Box::new(wormesh_robot::SocketCan::open(&bus.interface)?))
    }
    #[cfg(not(feature = "socketcan"))]
    {
        anyhow::bail!(
            "`--interface {}`: this wormesh was built without SocketCAN; rebuild with \
             `cargo build --release -p wormesh-cli --features socketcan`, or use --dry-run",
            bus.interface
        )
    }
}

fn send_all(bus: &BusArgs, frames: &[CanFrame]) -> Result<()> {
    let mut t = open(bus)?;
    for f in frames {
        t.send(f)?;
        if bus.dry_run {
            say!("{}", show(f, bus.json));
        }
    }
    if !bus.dry_run {
        if bus.json {
            say!(
                "{}",
                serde_json::json!({"sent": frames.len(), "interface": bus.interface})
            );
        } else {
            say!("sent {} frame(s) on {}", frames.len(), bus.interface);
        }
    }
    Ok(())
}

/// Runs a `robot` subcommand.
pub fn run(cmd: &RobotCommand) -> Result<()> {
    match cmd {
        RobotCommand::SendGait { gait, version, bus } => {
            let (formation, g) = gait.load()?;
            send_all(bus, &gait_frames(&formation, &g, *version)?)
        }
        RobotCommand::Start { version, bus } => {
            send_all(bus, &[encode(&Message::Start { version: *version })?])
        }
        RobotCommand::Stop { bus } => send_all(bus, &[encode(&Message::Stop)?]),
        RobotCommand::Follow(args) => follow(args),
        RobotCommand::Monitor { seconds, bus } => {
            ensure!(
                seconds.is_finite() && *seconds > 0.0 && *seconds <= 86_400.0,
                "`--seconds` = {seconds} is out of range: allowed (0, 86400]"
            );
            if bus.dry_run {
                say!(
                    "dry run: would listen on {} for {seconds} s and print every heartbeat, telemetry and fault frame (candump style, decoded)",
                    bus.interface
                );
                return Ok(());
            }
            let mut t = open(bus)?;
            let end = std::time::Instant::now() + Duration::from_secs_f64(*seconds);
            while std::time::Instant::now() < end {
                if let Some(f) = t.recv(Duration::from_millis(100))? {
                    say!("{}", show(&f, bus.json));
                }
            }
            Ok(())
        }
    }
}

/// The pose source of `--pose`.
fn pose_source(arg: &str) -> Result<Box<dyn PoseSource>> {
    if arg == "stdin" {
        return Ok(Box::new(LineSource::stdin()));
    }
    let bad = || {
        anyhow::anyhow!(
            "`--pose` = {arg} is not a pose source: allowed `stdin`, `udp:PORT` (on \
             127.0.0.1) or `udp:ADDRESS:PORT`"
        )
    };
    let rest = arg.strip_prefix("udp:").ok_or_else(bad)?;
    let address: std::net::SocketAddr = match rest.parse::<u16>() {
        Ok(port) => ([127, 0, 0, 1], port).into(),
        Err(_) => rest.parse().map_err(|_| bad())?,
    };
    let source = UdpSource::bind(address)?;
    eprintln!("robot follow: listening for poses on {}", source.name());
    Ok(Box::new(source))
}

/// Runs `wormesh robot follow`.
fn follow(args: &FollowArgs) -> Result<()> {
    let formation = wormesh_study::inputs::formation(args.formation.as_deref())?;
    let (path, heading, name) = match (&args.path, &args.goal) {
        (Some(p), _) => {
            let path = load_path(p)?;
            let heading = heading_mode(args.heading, &path, p)?;
            (path, heading, p.clone())
        }
        (None, Some(g)) => {
            let xy: Vec<f64> = g
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .ok()
                .filter(|v: &Vec<f64>| v.len() == 2)
                .ok_or_else(|| {
                    anyhow::anyhow!("`--goal` = {g} is not X_MM,Y_MM (two numbers, e.g. 300,-150)")
                })?;
            let (path, _) = goal_path(xy[0], xy[1], None)?;
            let heading = match args.heading {
                Some(h) => heading_mode(Some(h), &path, "the goal")?,
                None => HeadingMode::Free,
            };
            (path, heading, format!("goal ({}, {}) mm", xy[0], xy[1]))
        }
        (None, None) => bail!("give `--path` or `--goal`"),
    };
    let table = controller_table(&args.controller, &formation)?;
    let pilot = Pilot::new(&formation, table, path, heading, args.blend)?;
    let job = RobotFollow {
        formation: &formation,
        pilot,
        pose_timeout: args.pose_timeout,
        max_cycles: args.max_cycles,
    };
    let mut bus = open(&args.bus)?;
    let mut source = pose_source(&args.pose)?;
    let json = args.bus.json;
    if !json {
        eprintln!(
            "robot follow: {name} on {}, poses from {}, safe state after {} s of silence{}",
            formation.name,
            source.name(),
            args.pose_timeout,
            if args.bus.dry_run {
                " (dry run: frames printed, beacons not shown)"
            } else {
                ""
            }
        );
    }
    let cancelled = cancel();
    // A closed standard output must not stop the loop before the mesh is halted: the
    // first write error is kept and returned at the end.
    let mut unwritten: Option<anyhow::Error> = None;
    let mut on = |e: Event<'_>| {
        let line = match e {
            Event::Sent(f) if args.bus.dry_run => match Message::decode(f) {
                Ok(Message::Beacon { .. }) => None,
                _ => Some(show(f, json)),
            },
            Event::Sent(_) => None,
            Event::Rejected(why, count) => {
                eprintln!("warning: pose rejected ({count} so far): {why}");
                None
            }
            Event::Cycle(c) if json => Some(
                serde_json::json!({
                    "cycle": c.cycle, "t_s": c.t_s, "x_mm": c.estimate.x * 1e3,
                    "y_mm": c.estimate.y * 1e3, "heading_deg": c.estimate.theta.to_degrees(),
                    "gait": c.gait, "changed": c.changed, "saturated": c.saturated,
                    "done": c.done,
                })
                .to_string(),
            ),
            Event::Cycle(c) => {
                eprintln!(
                    "cycle {} at {:.1} s: at ({:.1}, {:.1}) mm, heading {:.1} deg; next {}{}",
                    c.cycle,
                    c.t_s,
                    c.estimate.x * 1e3,
                    c.estimate.y * 1e3,
                    c.estimate.theta.to_degrees(),
                    c.gait,
                    if c.changed { " (changed)" } else { "" }
                );
                None
            }
        };
        if let Some(Err(e)) = line.map(|l| crate::say::line(format_args!("{l}"))) {
            unwritten.get_or_insert(e);
        }
    };
    let report = job.run(
        bus.as_mut(),
        source.as_mut(),
        &|| cancelled.is_cancelled(),
        &mut on,
    );
    if let Some(e) = unwritten {
        return Err(e);
    }
    let report = report?;
    let (changes, switches, saturated) = report.counts;
    let summary = serde_json::json!({
        "ending": match &report.ending {
            Ending::Reached => "reached".to_string(),
            Ending::Halted(why) => format!("halted: {why}"),
            Ending::Interrupted => "interrupted".to_string(),
            Ending::OutOfCycles => "out of cycles".to_string(),
        },
        "reached": report.ending == Ending::Reached,
        "cycles": report.cycles,
        "time_s": report.time_s,
        "gait_changes": changes,
        "chain_switches": switches,
        "saturated_cycles": saturated,
        "poses_accepted": report.poses,
        "poses_rejected": report.rejected,
        "last_pose_mm_deg": report.last_pose.map(|p| [p.x * 1e3, p.y * 1e3, p.theta.to_degrees()]),
        "frames_sent": report.frames,
        "provenance": wormesh_export::summary::Provenance::of_this_process(),
    });
    if json {
        say!("{summary}");
    } else {
        eprintln!(
            "robot follow: {} after {} cycles ({:.1} s), {} gait changes, {} poses taken, {} rejected; the mesh was halted",
            summary["ending"].as_str().unwrap_or_default(),
            report.cycles,
            report.time_s,
            changes,
            report.poses,
            report.rejected.values().sum::<usize>()
        );
    }
    match report.ending {
        Ending::Reached => Ok(()),
        Ending::Halted(why) => bail!("{why}"),
        Ending::Interrupted => Err(StudyError::Interrupted(format!(
            "stopped after {} cycles; the mesh was halted",
            report.cycles
        ))
        .into()),
        Ending::OutOfCycles => bail!(
            "the path's end was not reached in --max-cycles {} cycles; the mesh was halted",
            args.max_cycles
        ),
    }
}
