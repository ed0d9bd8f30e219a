//! Where the robot's poses come from: lines on standard input, or datagrams on a UDP port
//! (a motion-capture bridge), each message at most [`MAX_MESSAGE`] bytes
//! (docs/control.md, "On the robot"). What a message says is checked by
//! [`wormesh_control::PoseFeed`].

use crate::RobotError;
use std::io::BufRead;
use std::net::{SocketAddr, UdpSocket};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::Duration;
use wormesh_control::pose_feed::MAX_MESSAGE;

/// What a source gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Incoming {
    /// One message (a line without its end, or a datagram).
    Message(Vec<u8>),
    /// A message longer than [`MAX_MESSAGE`], cut off: at least this many bytes.
    TooLong(usize),
    /// Nothing within the wait.
    Nothing,
    /// The source has ended (end of input).
    Closed,
}

/// A source of pose messages.
pub trait PoseSource {
    /// The next message, waiting at most `wait`.
    fn next(&mut self, wait: Duration) -> Result<Incoming, RobotError>;
    /// What it is (`standard input`, `UDP 127.0.0.1:9870`).
    fn name(&self) -> String;
}

/// Lines from a reader (standard input), read on a thread of their own; a line longer
/// than [`MAX_MESSAGE`] is skipped to its end and reported, never held in memory.
pub struct LineSource {
    name: String,
    lines: Receiver<Incoming>,
}

impl LineSource {
    /// Lines of `reader`, called `name` in messages.
    pub fn new(name: &str, mut reader: impl BufRead + Send + 'static) -> Self {
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || loop {
            let item = read_line(&mut reader);
            let closed = item == Incoming::Closed;
            if tx.send(item).is_err() || closed {
                return;
            }
        });
        Self {
            name: name.to_string(),
            lines,
        }
    }

    /// Lines of standard input.
    pub fn stdin() -> Self {
        Self::new("standard input", std::io::BufReader::new(std::io::stdin()))
    }
}

/// One line of at most [`MAX_MESSAGE`] bytes, [`Incoming::TooLong`] for a longer one, or
/// [`Incoming::Closed`] at the end (or on a read error).
fn read_line(reader: &mut impl BufRead) -> Incoming {
    let mut line = Vec::new();
    let mut length = 0usize;
    loop {
        let chunk = match reader.fill_buf() {
            Ok(c) => c,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => return Incoming::Closed,
        };
        if chunk.is_empty() {
            // The end: a last line without its newline still counts.
            return match length {
                0 => Incoming::Closed,
                n if n > MAX_MESSAGE => Incoming::TooLong(n),
                _ => Incoming::Message(line),
            };
        }
        let (part, end) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (&chunk[..i], Some(i + 1)),
            None => (chunk, None),
        };
        length += part.len();
        if length <= MAX_MESSAGE {
            line.extend_from_slice(part);
        }
        let used = end.unwrap_or(chunk.len());
        reader.consume(used);
        if end.is_some() {
            return if length > MAX_MESSAGE {
                Incoming::TooLong(length)
            } else {
                Incoming::Message(line)
            };
        }
    }
}

impl PoseSource for LineSource {
    fn next(&mut self, wait: Duration) -> Result<Incoming, RobotError> {
        match self.lines.recv_timeout(wait) {
            Ok(item) => Ok(item),
            Err(RecvTimeoutError::Timeout) => Ok(Incoming::Nothing),
            Err(RecvTimeoutError::Disconnected) => Ok(Incoming::Closed),
        }
    }

    fn name(&self) -> String {
        self.name.clone()
    }
}

/// Datagrams on a UDP port, one message each.
pub struct UdpSource {
    socket: UdpSocket,
    address: SocketAddr,
}

impl UdpSource {
    /// Binds `address` (127.0.0.1 unless told otherwise: the CLI's `udp:PORT`).
    pub fn bind(address: SocketAddr) -> Result<Self, RobotError> {
        let socket = UdpSocket::bind(address)
            .map_err(|e| RobotError::Pose(format!("cannot listen on UDP {address}: {e}")))?;
        let address = socket.local_addr().unwrap_or(address);
        Ok(Self { socket, address })
    }

    /// The address it listens on (the port the system chose for port 0).
    pub fn address(&self) -> SocketAddr {
        self.address
    }
}

impl PoseSource for UdpSource {
    fn next(&mut self, wait: Duration) -> Result<Incoming, RobotError> {
        let wait = wait.max(Duration::from_millis(1));
        self.socket
            .set_read_timeout(Some(wait))
            .map_err(|e| RobotError::Pose(format!("UDP {}: {e}", self.address)))?;
        let mut buf = [0u8; MAX_MESSAGE + 1];
        match self.socket.recv_from(&mut buf) {
            Ok((n, _)) if n > MAX_MESSAGE => Ok(Incoming::TooLong(n)),
            Ok((n, _)) => Ok(Incoming::Message(buf[..n].to_vec())),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                Ok(Incoming::Nothing)
            }
            Err(e) => Err(RobotError::Pose(format!("UDP {}: {e}", self.address))),
        }
    }

    fn name(&self) -> String {
        format!("UDP {}", self.address)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_longer_than_the_limit_are_skipped_to_their_end() {
        let long = "9".repeat(MAX_MESSAGE + 50);
        let text = format!("1 2 3 4\n{long}\n5 6 7 8");
        let mut r = std::io::BufReader::with_capacity(16, text.as_bytes());
        assert_eq!(read_line(&mut r), Incoming::Message(b"1 2 3 4".to_vec()));
        assert_eq!(read_line(&mut r), Incoming::TooLong(MAX_MESSAGE + 50));
        assert_eq!(read_line(&mut r), Incoming::Message(b"5 6 7 8".to_vec()));
        assert_eq!(read_line(&mut r), Incoming::Closed);
    }

    #[test]
    fn udp_datagrams_are_messages_and_oversized_ones_are_cut() {
        let mut source = UdpSource::bind("127.0.0.1:0".parse().unwrap()).unwrap();
        assert!(source.address().ip().is_loopback());
        let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
        sender.send_to(b"0.1 1 2 3", source.address()).unwrap();
        sender
            .send_to(&[b'7'; MAX_MESSAGE + 10], source.address())
            .unwrap();
        let wait = Duration::from_millis(500);
        assert_eq!(
            source.next(wait).unwrap(),
            Incoming::Message(b"0.1 1 2 3".to_vec())
        );
        assert_eq!(
            source.next(wait).unwrap(),
            Incoming::TooLong(MAX_MESSAGE + 1)
        );
        assert_eq!(
            source.next(Duration::from_millis(20)).unwrap(),
            Incoming::Nothing
        );
    }
}
