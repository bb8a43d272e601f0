//! Progress of long steps on stderr: a bar with the time left (indicatif) on a terminal, shown
//! once a stage has taken two seconds; plain lines every ten seconds and at the end of a long
//! stage where stderr is a log file, so logs show where the time went without a bar's redraws.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A stage is shown only once it has lasted this long.
const SHOW_AFTER: Duration = Duration::from_secs(2);
/// Where stderr is not a terminal, a line at most this often.
const LOG_EVERY: Duration = Duration::from_secs(10);

/// The progress of one command; stages follow each other, each with its own bar (a stage is
/// its name and its length).
pub struct Progress {
    terminal: bool,
    stage: Mutex<Option<Stage>>,
}

/// The stage being shown.
struct Stage {
    name: String,
    bar: ProgressBar,
    started: Instant,
    logged: Instant,
}

impl Progress {
    /// Progress on this process's stderr.
    pub fn on_stderr() -> Self {
        Self {
            terminal: std::io::stderr().is_terminal(),
            stage: Mutex::new(None),
        }
    }

    /// `done` of `total` units of `stage` are done (`total` 0: a stage of unknown length);
    /// `detail` says what is being done now.
    pub fn update(&self, done: usize, total: usize, stage: &str, detail: &str) {
        let mut guard = self
            .stage
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let length = (total > 0).then_some(total as u64);
        if guard
            .as_ref()
            .is_none_or(|s| s.name != stage || s.bar.length().filter(|l| *l > 0) != length)
        {
            if let Some(old) = guard.take() {
                self.end(&old);
            }
            *guard = Some(Stage::new(stage, total));
        }
        let Some(current) = guard.as_mut() else {
            return;
        };
        current.bar.set_position(done as u64);
        current.bar.set_message(message(stage, detail));
        let elapsed = current.started.elapsed();
        if self.terminal {
            if current.bar.is_hidden() && elapsed >= SHOW_AFTER {
                current.bar.set_draw_target(ProgressDrawTarget::stderr());
            }
        } else if elapsed >= SHOW_AFTER && current.logged.elapsed() >= LOG_EVERY {
            current.logged = Instant::now();
            eprintln!("{}", current.line());
        }
    }

    /// A stage's end: its bar cleared, or its last line logged if it was long.
    fn end(&self, stage: &Stage) {
        if self.terminal {
            stage.bar.finish_and_clear();
        } else if stage.started.elapsed() >= SHOW_AFTER {
            eprintln!("{}", stage.line());
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        let stage = self
            .stage
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .take();
        if let Some(stage) = stage {
            self.end(&stage);
        }
    }
}

impl Stage {
    fn new(name: &str, total: usize) -> Self {
        let bar = if total == 0 {
            ProgressBar::new_spinner()
        } else {
            ProgressBar::new(total as u64)
        };
        bar.set_draw_target(ProgressDrawTarget::hidden());
        bar.set_style(style(total));
        bar.enable_steady_tick(Duration::from_millis(200));
        let now = Instant::now();
        Self {
            name: name.to_string(),
            bar,
            started: now,
            logged: now,
        }
    }

    /// The stage as a log line: how far, how long, and the time left where it is known.
    fn line(&self) -> String {
        let elapsed = self.started.elapsed().as_secs_f64();
        let message = self.bar.message();
        match self.bar.length() {
            Some(total) if total > 0 => {
                let done = self.bar.position();
                let left = if done > 0 && done < total {
                    format!(
                        ", about {:.0} s left",
                        elapsed / done as f64 * (total - done) as f64
                    )
                } else {
                    String::new()
                };
                format!("[{done}/{total}] {message}: {elapsed:.0} s{left}")
            }
            _ if self.bar.position() > 0 => {
                format!("{message}: {} runs, {elapsed:.0} s", self.bar.position())
            }
            _ => format!("{message}: {elapsed:.0} s"),
        }
    }
}

fn message(stage: &str, detail: &str) -> String {
    if detail.is_empty() {
        stage.to_string()
    } else {
        format!("{stage} {detail}")
    }
}

fn style(total: usize) -> ProgressStyle {
    let template = if total == 0 {
        "{spinner} {msg}: {pos} runs, {elapsed}"
    } else {
        "{msg} [{bar:30}] {pos}/{len}, {elapsed} elapsed, {eta} left"
    };
    ProgressStyle::with_template(template)
        .expect("a valid progress template")
        .progress_chars("=> ")
}
