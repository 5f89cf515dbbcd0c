//! Progress bars on stderr for long work (`indicatif`), with the time left. Hidden when
//! stderr is not a terminal or with `--quiet`; the library only reports `(done, total)`
//! through its progress callbacks.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

static QUIET: AtomicBool = AtomicBool::new(false);

/// `--quiet`: no progress bars.
pub fn set_quiet(q: bool) {
    QUIET.store(q, Ordering::Relaxed);
}

/// Whether bars are drawn: stderr is a terminal and `--quiet` was not given.
pub fn enabled() -> bool {
    !QUIET.load(Ordering::Relaxed) && std::io::stderr().is_terminal()
}

/// A bar of `total` steps labelled `label` (hidden when [`enabled`] is false).
pub struct Bar {
    bar: Option<ProgressBar>,
}

impl Bar {
    /// A bar; nothing is drawn unless [`enabled`].
    pub fn new(label: &str, total: usize) -> Bar {
        if !enabled() {
            return Bar { bar: None };
        }
        let bar =
            ProgressBar::with_draw_target(Some(total.max(1) as u64), ProgressDrawTarget::stderr());
        let style = ProgressStyle::with_template(
            "{msg:<28} [{bar:30}] {pos:>4}/{len:<4} {elapsed_precise} elapsed, {eta} left",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(label.to_string());
        bar.enable_steady_tick(Duration::from_millis(250));
        Bar { bar: Some(bar) }
    }

    /// Set the position and the total.
    pub fn set(&self, done: usize, total: usize) {
        if let Some(b) = &self.bar {
            b.set_length(total.max(1) as u64);
            b.set_position(done.min(total) as u64);
        }
    }

    /// Change the label.
    pub fn label(&self, label: &str) {
        if let Some(b) = &self.bar {
            b.set_message(label.to_string());
        }
    }

    /// A callback for the library's `progress(done, total)`.
    pub fn callback(&self) -> impl FnMut(usize, usize) + '_ {
        move |done, total| self.set(done, total)
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
