//! Progress: an indicatif bar with rate and ETA on a terminal; otherwise a
//! plain line on stderr at most every few seconds (indicatif hides its bar
//! when stderr is not a terminal).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A thread-safe progress reporter.
pub struct Progress {
    bar: Option<ProgressBar>,
    plain: Mutex<(Instant, u64)>,
    started: Instant,
    resumed: u64,
    total: u64,
    label: String,
    units: &'static str,
    every: Duration,
}

impl Progress {
    /// Progress over `total` units called `units` (`trials`; `done` already
    /// finished), labelled.
    pub fn new(label: &str, units: &'static str, total: u64, done: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(&format!(
                    "{{msg}} [{{bar:40.cyan/blue}}] {{pos}}/{{len}} {units}, {{per_sec}}, ETA {{eta}}"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_message(label.to_string());
            b.set_position(done);
            b.reset_eta();
            b
        });
        Progress {
            bar,
            plain: Mutex::new((Instant::now(), done)),
            started: Instant::now(),
            resumed: done,
            total,
            label: label.to_string(),
            units,
            every: Duration::from_secs(5),
        }
    }

    /// One more item done.
    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
            return;
        }
        let mut g = self.plain.lock().unwrap_or_else(|e| e.into_inner());
        g.1 += 1;
        if g.0.elapsed() >= self.every || g.1 == self.total {
            g.0 = Instant::now();
            // The rate counts only the trials run now, not those resumed.
            let secs = self.started.elapsed().as_secs_f64().max(1e-9);
            let rate = (g.1 - self.resumed) as f64 / secs;
            let eta =
                if rate > 0.0 { format!(", ETA {:.0} s", (self.total - g.1) as f64 / rate) } else { String::new() };
            eprintln!("{}: {}/{} {} ({rate:.1}/s{eta})", self.label, g.1, self.total, self.units);
        }
    }

    /// Ends the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A sign of life for one long step that has no count (`estimate`'s
/// search): a spinner with the elapsed time on a terminal; otherwise a
/// plain line on stderr every [`WORKING_EVERY`]. Stops when dropped.
pub struct Working {
    bar: Option<ProgressBar>,
    stop: Option<std::sync::mpsc::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// How often a [`Working`] off a terminal says it is still working.
pub const WORKING_EVERY: Duration = Duration::from_secs(10);

impl Working {
    /// Starts saying that `label` is in progress.
    pub fn start(label: &str) -> Working {
        if std::io::stderr().is_terminal() {
            let b = ProgressBar::new_spinner();
            b.set_style(
                ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            b.set_message(label.to_string());
            b.enable_steady_tick(Duration::from_millis(120));
            return Working { bar: Some(b), stop: None, thread: None };
        }
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let label = label.to_string();
        let thread = std::thread::spawn(move || {
            let started = Instant::now();
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(WORKING_EVERY) {
                eprintln!("driftlock: {label}: still working ({} s)", started.elapsed().as_secs());
            }
        });
        Working { bar: None, stop: Some(tx), thread: Some(thread) }
    }
}

impl Drop for Working {
    fn drop(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
