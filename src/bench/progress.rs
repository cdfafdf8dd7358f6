//! The sweep's progress line on stderr: `[ 3/41] 0:42 table1/… run 2/3 (5 s)`,
//! redrawn in place with `\r` four times a second, and only when stderr is a
//! terminal (piped output stays clean).
//!
//! The interface is the part of `indicatif::ProgressBar` the bench uses
//! (`new`, `set_message`, `inc`, `suspend`, `finish_and_clear`, same
//! signatures), so that the type can be swapped for it without touching the
//! callers: `ProgressBar::new(n)` with a style of
//! `"[{pos}/{len}] {elapsed} {msg}"` and `enable_steady_tick`, which like this
//! one draws nothing when stderr is not a terminal.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the line shows.
struct State {
    total: u64,
    done: u64,
    message: String,
    /// When the sweep started.
    start: Instant,
    /// When the current message was set.
    since: Instant,
}

impl State {
    fn draw(&self) {
        if self.message.is_empty() {
            return;
        }
        let elapsed = self.start.elapsed().as_secs();
        let line = format!(
            "[{:>w$}/{}] {}:{:02} {} ({} s)",
            self.done,
            self.total,
            elapsed / 60,
            elapsed % 60,
            self.message,
            self.since.elapsed().as_secs(),
            w = self.total.to_string().len()
        );
        // `\x1b[2K` clears the old line; a failed write to stderr is not worth reporting.
        let _ = write!(std::io::stderr(), "\r\x1b[2K{line}");
    }

    fn clear(&self) {
        let _ = write!(std::io::stderr(), "\r\x1b[2K");
    }
}

/// A progress line over `total` steps, hidden when stderr is not a terminal.
pub struct Progress {
    /// `None` when hidden.
    state: Option<Arc<Mutex<State>>>,
    stop: Arc<AtomicBool>,
    ticker: Option<JoinHandle<()>>,
}

/// Locks the state; a panic elsewhere while drawing leaves it usable.
fn lock(state: &Mutex<State>) -> MutexGuard<'_, State> {
    state
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl Progress {
    /// A progress line over `total` steps, redrawn four times a second.
    pub fn new(total: u64) -> Progress {
        let stop = Arc::new(AtomicBool::new(false));
        if !std::io::stderr().is_terminal() {
            return Progress {
                state: None,
                stop,
                ticker: None,
            };
        }
        let state = Arc::new(Mutex::new(State {
            total,
            done: 0,
            message: String::new(),
            start: Instant::now(),
            since: Instant::now(),
        }));
        let ticker = {
            let (state, stop) = (state.clone(), stop.clone());
            std::thread::spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    std::thread::sleep(Duration::from_millis(250));
                    let s = lock(&state);
                    if !stop.load(Ordering::Relaxed) {
                        s.draw();
                    }
                }
            })
        };
        Progress {
            state: Some(state),
            stop,
            ticker: Some(ticker),
        }
    }

    /// Shows what is running now.
    pub fn set_message(&self, message: impl Into<String>) {
        if let Some(state) = &self.state {
            let mut s = lock(state);
            s.message = message.into();
            s.since = Instant::now();
            s.draw();
        }
    }

    /// Counts one step done.
    pub fn inc(&self, steps: u64) {
        if let Some(state) = &self.state {
            let mut s = lock(state);
            s.done += steps;
            s.draw();
        }
    }

    /// Runs `f` (which prints) with the line cleared, then redraws it.
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match &self.state {
            None => f(),
            Some(state) => {
                let s = lock(state);
                s.clear();
                let r = f();
                // Rows go to stdout: flush them before the line comes back on stderr.
                let _ = std::io::stdout().flush();
                s.draw();
                r
            }
        }
    }

    /// Removes the line and stops redrawing it.
    pub fn finish_and_clear(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.ticker.take() {
            // The ticker only sleeps and draws; it has nothing to report.
            let _ = t.join();
        }
        if let Some(state) = &self.state {
            lock(state).clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish_and_clear();
    }
}
