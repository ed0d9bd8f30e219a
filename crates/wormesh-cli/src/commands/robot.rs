//! `wormesh robot`: drive the real robot over CAN (docs/can-protocol.md): send a gait,
//! start, stop, monitor. The bus is a [`Transport`]: Linux SocketCAN behind the cargo
//! feature `socketcan`, or `--dry-run`, which prints the frames (candump style).

use crate::args::GaitArgs;
use crate::say::say;
use anyhow::{ensure, Result};
use std::time::Duration;
use wormesh_firmware::can::{CanFrame, Message};
use wormesh_robot::{candump, encode, gait_frames, Loopback, Transport};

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
    /// Print the heartbeats, telemetry and faults on the bus.
    Monitor {
        /// How long to listen, s.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        #[command(flatten)]
        bus: BusArgs,
    },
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
