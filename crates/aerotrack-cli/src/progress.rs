//! Progress of long work on stderr: a bar when stderr is a terminal, else a line every few
//! seconds (so a log file shows that training is alive and how far it is), and nothing on
//! stdout either way.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between two progress lines when stderr is not a terminal.
pub const LINE_EVERY: Duration = Duration::from_secs(5);

/// A progress report for `len` units of work. Shared across threads (`&self` everywhere).
#[derive(Debug)]
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    lines: Mutex<Lines>,
}

#[derive(Debug)]
struct Lines {
    label: String,
    unit: String,
    len: u64,
    pos: u64,
    message: String,
    start: Instant,
    last: Instant,
    every: Duration,
}

impl Lines {
    fn print(&mut self, now: Instant) {
        let t = now.duration_since(self.start).as_secs_f64();
        let eta = if self.pos > 0 && self.pos < self.len {
            format!(
                ", eta {:.0} s",
                t * (self.len - self.pos) as f64 / self.pos as f64
            )
        } else {
            String::new()
        };
        let message = if self.message.is_empty() {
            String::new()
        } else {
            format!(": {}", self.message)
        };
        // a closed or full stderr has nobody to tell: progress is never worth a panic
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr().lock(),
            "{} {}/{} {}, {t:.0} s{eta}{message}",
            self.label,
            self.pos,
            self.len,
            self.unit
        );
        self.last = now;
    }

    fn advance(&mut self, pos: u64) {
        self.pos = pos.min(self.len);
        let now = Instant::now();
        if now.duration_since(self.last) >= self.every {
            self.print(now);
        }
    }
}

impl Progress {
    /// A report of `len` units named `unit` (e.g. `episodes`) under `label`: a bar on a
    /// terminal, else a line every [`LINE_EVERY`].
    pub fn new(len: u64, label: &str, unit: &str) -> Self {
        use std::io::IsTerminal;
        Self::with_mode(
            len,
            label,
            unit,
            std::io::stderr().is_terminal(),
            LINE_EVERY,
        )
    }

    /// As [`Progress::new`] with the mode chosen: a bar, or lines at most every `every`.
    pub fn with_mode(len: u64, label: &str, unit: &str, bar: bool, every: Duration) -> Self {
        let bar = bar.then(|| {
            let b = indicatif::ProgressBar::new(len);
            let template =
                format!("{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})");
            if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
                b.set_style(style);
            }
            b.set_message(label.to_string());
            b
        });
        let now = Instant::now();
        Self {
            bar,
            lines: Mutex::new(Lines {
                label: label.to_string(),
                unit: unit.to_string(),
                len,
                pos: 0,
                message: String::new(),
                start: now,
                last: now,
                every,
            }),
        }
    }

    fn lines(&self) -> std::sync::MutexGuard<'_, Lines> {
        self.lines
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Sets the units done.
    pub fn set_position(&self, pos: u64) {
        match &self.bar {
            Some(b) => b.set_position(pos),
            None => self.lines().advance(pos),
        }
    }

    /// Adds `n` units done.
    pub fn inc(&self, n: u64) {
        match &self.bar {
            Some(b) => b.inc(n),
            None => {
                let mut l = self.lines();
                let pos = l.pos + n;
                l.advance(pos);
            }
        }
    }

    /// Sets the text shown beside the count (e.g. the recent mean return).
    pub fn set_message(&self, message: impl Into<String>) {
        let message = message.into();
        match &self.bar {
            Some(b) => b.set_message(format!("{} {message}", self.lines().label)),
            None => self.lines().message = message,
        }
    }

    /// Ends the report: clears the bar, or prints the last line.
    pub fn finish(&self) {
        match &self.bar {
            Some(b) => b.finish_and_clear(),
            None => {
                let mut l = self.lines();
                if l.pos > 0 {
                    l.print(Instant::now());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_terminal_it_counts_and_keeps_the_message() {
        let p = Progress::with_mode(10, "PPO", "episodes", false, Duration::ZERO);
        p.set_position(3);
        p.set_message("return 1.5");
        p.inc(2);
        let l = p.lines();
        assert_eq!((l.pos, l.len), (5, 10));
        assert_eq!(l.message, "return 1.5");
        drop(l);
        p.inc(100);
        assert_eq!(p.lines().pos, 10, "clamped to the length");
        p.finish();
    }
}
