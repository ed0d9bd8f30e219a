//! Long work reports its progress to an observer ([`Progress`]: the command line draws a
//! bar, a library user may ignore it) and stops early when asked ([`Cancel`], set by
//! Ctrl-C), keeping what it finished.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// An observer of long work.
pub trait Progress: Sync {
    /// The work `what` begins, `total` units long (0: a stage that cannot be counted).
    fn start(&self, _what: &str, _total: u64) {}
    /// `n` more units are done.
    fn advance(&self, _n: u64) {}
    /// A short note on the work so far (the best value of a search).
    fn note(&self, _text: &str) {}
    /// The work ended (finished, failed or stopped).
    fn finish(&self) {}
}

/// Progress nobody watches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

/// A request to stop, shared between the one who asks and the work.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A request not made yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the work to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether stopping was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
