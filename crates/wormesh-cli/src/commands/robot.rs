//! `wormesh robot`: drive the real robot over CAN (docs/can-protocol.md): send a gait,
//! start, stop, monitor. The bus is a [`Transport`]: Linux SocketCAN behind the cargo
//! feature `socketcan`, or `--dry-run`, which prints the frames (candump style).

use crate::input::GaitArgs;
use anyhow::{bail, Result};
use embedded_can::{Frame, Id};
use std::collections::VecDeque;
use std::time::Duration;
use wormesh_core::{Formation, Gait};
use wormesh_firmware::can::{CanFrame, Message};

/// A CAN bus the host can use.
pub trait Transport {
    /// Sends one frame.
    fn send(&mut self, frame: &CanFrame) -> Result<()>;
    /// Receives one frame, waiting at most `timeout`; None on timeout.
    fn recv(&mut self, timeout: Duration) -> Result<Option<CanFrame>>;
}

/// A loopback bus: what is sent is received (tests, dry runs).
#[derive(Debug, Default)]
pub struct Loopback {
    /// Frames in flight.
    pub frames: VecDeque<CanFrame>,
}

impl Transport for Loopback {
    fn send(&mut self, frame: &CanFrame) -> Result<()> {
        self.frames.push_back(*frame);
        Ok(())
    }
    fn recv(&mut self, _timeout: Duration) -> Result<Option<CanFrame>> {
        Ok(self.frames.pop_front())
    }
}

/// A frame in candump's notation, `020#0100A0...`.
pub fn candump(frame: &impl Frame) -> String {
    let id = match frame.id() {
        Id::Standard(s) => format!("{:03X}", s.as_raw()),
        Id::Extended(e) => format!("{:08X}", e.as_raw()),
    };
    let data: String = frame.data().iter().map(|b| format!("{b:02X}")).collect();
    format!("{id}#{data}")
}

/// The frames of a gait (version `version`): the global frame, then one per JM.
pub fn gait_frames(formation: &Formation, gait: &Gait, version: u8) -> Result<Vec<CanFrame>> {
    if formation.jms().len() > wormesh_firmware::can::id::MAX as usize {
        bail!(
            "the formation has {} JMs: the protocol addresses at most 64",
            formation.jms().len()
        );
    }
    let mut frames = vec![Message::GaitGlobal {
        version,
        w: gait.w as f32,
        beta: gait.beta as f32,
    }];
    for k in 0..formation.jms().len() {
        let m = gait.motor_wave(k);
        frames.push(Message::GaitJm {
            version,
            jm: k as u8,
            a_m: m.map(|m| m.a_m as f32).unwrap_or(0.0),
            delta: m.map(|m| m.delta as f32).unwrap_or(0.0),
            psi: m.map(|m| m.psi as f32).unwrap_or(0.0),
        });
    }
    frames
        .iter()
        .map(|m| {
            m.encode().map_err(|e| {
                anyhow::anyhow!("{m:?} cannot be sent ({e:?}): motor amplitudes must be within 0..65.535 rad, w within 0..65.535 rad/s")
            })
        })
        .collect()
}

/// The `robot` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum RobotCommand {
    /// Broadcast a gait (global and per-JM motor waves, with a version).
    SendGait {
        #[command(flatten)]
        gait: GaitArgs,
        /// Gait version the nodes start with.
        #[arg(long, default_value_t = 1)]
        version: u8,
        #[command(flatten)]
        bus: BusArgs,
    },
    /// Start the gait of a version.
    Start {
        /// Gait version.
        #[arg(long, default_value_t = 1)]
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
}

fn open(bus: &BusArgs) -> Result<Box<dyn Transport>> {
    if bus.dry_run {
        return Ok(Box::new(Loopback::default()));
    }
    #[cfg(feature = "socketcan")]
    {
        Ok(Box::new(socket::SocketCan::open(&bus.interface)?))
    }
    #[cfg(not(feature = "socketcan"))]
    {
        bail!(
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
            let decoded = Message::decode(f)
                .map(|m| format!("{m:?}"))
                .unwrap_or_else(|e| format!("{e:?}"));
            println!("{}  {}", candump(f), decoded);
        }
    }
    if !bus.dry_run {
        println!("sent {} frame(s) on {}", frames.len(), bus.interface);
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
        RobotCommand::Start { version, bus } => send_all(
            bus,
            &[Message::Start { version: *version }
                .encode()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?],
        ),
        RobotCommand::Stop { bus } => send_all(
            bus,
            &[Message::Stop
                .encode()
                .map_err(|e| anyhow::anyhow!("{e:?}"))?],
        ),
        RobotCommand::Monitor { seconds, bus } => {
            anyhow::ensure!(
                seconds.is_finite() && *seconds > 0.0 && *seconds <= 86_400.0,
                "`--seconds` = {seconds} is out of range: allowed (0, 86400]"
            );
            let mut t = open(bus)?;
            let end = std::time::Instant::now() + Duration::from_secs_f64(*seconds);
            while std::time::Instant::now() < end {
                match t.recv(Duration::from_millis(100))? {
                    Some(f) => match Message::decode(&f) {
                        Ok(m) => println!("{}  {m:?}", candump(&f)),
                        Err(e) => println!("{}  undecodable: {e:?}", candump(&f)),
                    },
                    None if bus.dry_run => break,
                    None => {}
                }
            }
            Ok(())
        }
    }
}

#[cfg(feature = "socketcan")]
mod socket {
    //! Linux SocketCAN.
    use super::Transport;
    use anyhow::{Context, Result};
    use socketcan::{CanSocket, EmbeddedFrame, Socket};
    use std::time::Duration;
    use wormesh_firmware::can::CanFrame;

    pub struct SocketCan(CanSocket);

    impl SocketCan {
        pub fn open(interface: &str) -> Result<Self> {
            Ok(Self(CanSocket::open(interface).with_context(|| {
                format!("opening SocketCAN interface {interface}")
            })?))
        }
    }

    impl Transport for SocketCan {
        fn send(&mut self, frame: &CanFrame) -> Result<()> {
            let f = socketcan::CanFrame::new(frame.id(), frame.data()).context("frame")?;
            self.0.write_frame(&f).context("writing a CAN frame")?;
            Ok(())
        }
        fn recv(&mut self, timeout: Duration) -> Result<Option<CanFrame>> {
            self.0.set_read_timeout(timeout)?;
            match self.0.read_frame() {
                Ok(f) => Ok(CanFrame::new(
                    EmbeddedFrame::id(&f),
                    EmbeddedFrame::data(&f),
                )),
                Err(e)
                    if e.kind() == std::io::ErrorKind::WouldBlock
                        || e.kind() == std::io::ErrorKind::TimedOut =>
                {
                    Ok(None)
                }
                Err(e) => Err(e).context("reading a CAN frame"),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gait_crosses_a_loopback_bus_and_drives_a_node() {
        let f = Formation::imc();
        let g = Gait::preset("table3", &f).unwrap();
        let mut bus = Loopback::default();
        for frame in gait_frames(&f, &g, 3).unwrap() {
            bus.send(&frame).unwrap();
        }
        bus.send(&Message::Start { version: 3 }.encode().unwrap())
            .unwrap();
        // The node of CM 0 drives the JMs that leave M11.
        let jms: Vec<u8> = f
            .jms()
            .iter()
            .enumerate()
            .filter(|(_, m)| m.from == 0)
            .map(|(k, _)| k as u8)
            .collect();
        let mut node = wormesh_firmware::Node::new(wormesh_firmware::NodeConfig {
            node: 0,
            jms: [jms.first().copied(), jms.get(1).copied()],
            ..Default::default()
        });
        while let Some(frame) = bus.recv(Duration::ZERO).unwrap() {
            node.on_message(&Message::decode(&frame).unwrap());
        }
        assert_eq!(node.state(), wormesh_firmware::NodeState::Synchronising);
        // Its targets are the gait's motor waves (to the protocol's resolution): the
        // active X JM that leaves M11 (Mjx1) at phase 0.
        let slot = jms
            .iter()
            .position(|&k| g.wave(k as usize).is_some())
            .unwrap();
        let m = g.motor_wave(jms[slot] as usize).unwrap();
        let t = node.targets();
        let want = m.a_m * m.psi.sin();
        assert!(
            (t[slot][0] as f64 - want).abs() < 2e-3,
            "{} vs {want}",
            t[slot][0]
        );
        assert_eq!(candump(&Message::Stop.encode().unwrap()), "010#00");
    }
}
