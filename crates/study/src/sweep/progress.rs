//! Progress on stderr: the front end's bar with rate and ETA on a terminal ([`crate::Front::bar`]),
//! a plain line every few seconds otherwise (logs, Slurm, or a front end without bars), nothing
//! with `--quiet`.

use crate::{Bar, Front};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Seconds between plain progress lines.
const LINE_EVERY: Duration = Duration::from_secs(5);

enum Mode {
    Quiet,
    Bar(Box<dyn Bar>),
    Lines(Mutex<Lines>),
}

struct Lines {
    done: u64,
    last: Instant,
}

/// Counts finished points.
pub struct Progress {
    total: u64,
    command: &'static str,
    unit: &'static str,
    start: Instant,
    mode: Mode,
}

impl Progress {
    /// Progress over `total` points.
    pub fn new(total: u64, quiet: bool, front: &dyn Front) -> Self {
        Self::labelled(total, quiet, "sweep", "points", front)
    }

    /// Progress over `total` items called `unit`, its lines starting with `command`.
    pub fn labelled(total: u64, quiet: bool, command: &'static str, unit: &'static str, front: &dyn Front) -> Self {
        let start = Instant::now();
        let mode = if quiet || total == 0 {
            Mode::Quiet
        } else if let Some(bar) = std::io::stderr()
            .is_terminal()
            .then(|| {
                front.bar(
                    total,
                    &format!(
                        "{{bar:40.cyan/blue}} {{pos}}/{{len}} {unit}  {{per_sec}}  elapsed {{elapsed}}  ETA {{eta}}"
                    ),
                )
            })
            .flatten()
        {
            Mode::Bar(bar)
        } else {
            Mode::Lines(Mutex::new(Lines { done: 0, last: start }))
        };
        Progress { total, command, unit, start, mode }
    }

    /// One more point finished.
    pub fn inc(&self) {
        match &self.mode {
            Mode::Quiet => {}
            Mode::Bar(b) => b.inc(),
            Mode::Lines(m) => {
                if let Ok(mut l) = m.lock() {
                    l.done += 1;
                    if l.last.elapsed() >= LINE_EVERY || l.done == self.total {
                        l.last = Instant::now();
                        eprintln!("{}", self.line(l.done));
                    }
                }
            }
        }
    }

    fn line(&self, done: u64) -> String {
        let el = self.start.elapsed().as_secs_f64();
        let rate = if el > 0.0 { done as f64 / el } else { 0.0 };
        let eta = if rate > 0.0 { (self.total - done) as f64 / rate } else { f64::INFINITY };
        format!(
            "{}: {done}/{} {} ({:.0} %), {rate:.2} {}/s, elapsed {el:.0} s, ETA {eta:.0} s",
            self.command,
            self.total,
            self.unit,
            100.0 * done as f64 / self.total.max(1) as f64,
            self.unit
        )
    }

    /// All points finished.
    pub fn finish(&self) {
        if let Mode::Bar(b) = &self.mode {
            b.finish();
        }
    }
}
