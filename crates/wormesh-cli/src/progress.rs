//! Progress bars and Ctrl-C, once for every command.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;
use wormesh_study::progress::{Cancel, Progress};

/// The process's stop request, set by Ctrl-C or SIGTERM (the handler is installed on
/// first use).
pub fn cancel() -> Cancel {
    static CANCEL: OnceLock<Cancel> = OnceLock::new();
    CANCEL
        .get_or_init(|| {
            let cancel = Cancel::new();
            let on_signal = cancel.clone();
            // Installing fails only if another handler exists; then Ctrl-C ends the
            // process as usual.
            let _ = ctrlc::set_handler(move || on_signal.cancel());
            cancel
        })
        .clone()
}

/// A progress bar on standard error, drawn once the work has taken a second; a stage of
/// no known length (`total` 0) gets a spinner with the time it has taken.
pub struct Bar {
    bar: Mutex<Option<(ProgressBar, Instant)>>,
    quiet: bool,
}

impl Bar {
    /// A bar; `quiet` never draws (for `--json`).
    pub fn new(quiet: bool) -> Self {
        Self {
            bar: Mutex::new(None),
            quiet,
        }
    }
}

impl Progress for Bar {
    fn start(&self, what: &str, total: u64) {
        if total == 0 {
            let target = if self.quiet {
                ProgressDrawTarget::hidden()
            } else {
                ProgressDrawTarget::stderr()
            };
            let spinner = ProgressBar::with_draw_target(None, target);
            spinner.set_style(
                ProgressStyle::with_template(&format!("{{spinner}} {what} ({{elapsed}})"))
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            spinner.enable_steady_tick(std::time::Duration::from_millis(250));
            if let Ok(mut slot) = self.bar.lock() {
                *slot = Some((spinner, Instant::now()));
            }
            return;
        }
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{what} {{bar:40}} {{pos}}/{{len}} ({{eta}} left) {{msg}}"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        if let Ok(mut slot) = self.bar.lock() {
            *slot = Some((bar, Instant::now()));
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(slot) = self.bar.lock() {
            if let Some((bar, started)) = slot.as_ref() {
                if bar.is_hidden() && !self.quiet && started.elapsed().as_secs_f64() > 1.0 {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                }
                bar.inc(n);
            }
        }
    }

    fn note(&self, text: &str) {
        if let Ok(slot) = self.bar.lock() {
            if let Some((bar, _)) = slot.as_ref() {
                bar.set_message(text.to_string());
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut slot) = self.bar.lock() {
            if let Some((bar, _)) = slot.take() {
                bar.finish_and_clear();
            }
        }
    }
}
