//! The sweep's progress bar on stderr: `[ 3/41] 00:42 table1/… run 2/3`.
//!
//! indicatif draws it, redrawn four times a second, and only when stderr is a
//! terminal, so piped or redirected output stays clean.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// A progress bar over `total` rows, hidden when stderr is not a terminal.
pub fn progress(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total);
    // The template is a constant known to parse; fall back to the default style if not.
    if let Ok(style) = ProgressStyle::with_template("[{pos:>2}/{len}] {elapsed_precise} {msg}") {
        bar.set_style(style);
    }
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}
