//! Standard output that can be closed: a reader that stops early (`wormesh gait show |
//! head -1`) ends the program quietly, a full disk is an error naming standard output;
//! never a panic.

use std::fmt;
use std::io::Write;

/// Standard output was closed by its reader (a broken pipe): stop quietly.
#[derive(Debug)]
pub struct Closed;

impl fmt::Display for Closed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("standard output closed")
    }
}

impl std::error::Error for Closed {}

/// Writes `args` and a newline to standard output.
pub fn line(args: fmt::Arguments) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|_| out.write_all(b"\n"))
        .and_then(|_| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                anyhow::Error::new(Closed)
            } else {
                anyhow::Error::new(e).context("writing to standard output")
            }
        })
}

/// `println!` that returns the write's error (see [`line`]).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::say::line(format_args!($($arg)*))?
    };
}
pub(crate) use say;
