//! Progress of long work (a run's steps, a sweep's runs, a suite's cases, a tuning's evaluations)
//! on stderr: a bar on a terminal, and where stderr is a file or a pipe (a CI log) a plain line
//! every [`ENV`] seconds (10 by default), so that a long job in a log says how far it is.
//! Nothing is shown for work that ends within [`DELAY_S`].

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

/// The environment variable that sets the seconds between two plain progress lines when
/// stderr is not a terminal; `0` turns them off.
pub const ENV: &str = "HONKER_PROGRESS_EVERY_S";

/// Plain lines by default every this many seconds, s.
const DEFAULT_EVERY_S: f64 = 10.0;

/// Work shorter than this shows no bar, s.
pub const DELAY_S: f64 = 2.0;

static EVERY_S: OnceLock<f64> = OnceLock::new();

/// Read [`ENV`] (once, before any work): the seconds between plain lines, or a one-line reason
/// it cannot be used. Unset or empty is the default.
pub fn interval_from_env() -> Result<f64, String> {
    let every = match std::env::var(ENV) {
        Err(std::env::VarError::NotPresent) => DEFAULT_EVERY_S,
        Err(std::env::VarError::NotUnicode(_)) => {
            return Err(format!("{ENV}: not valid UTF-8"));
        }
        Ok(v) if v.trim().is_empty() => DEFAULT_EVERY_S,
        Ok(v) => parse_interval(&v)?,
    };
    Ok(*EVERY_S.get_or_init(|| every))
}

/// Seconds between lines from the text of [`ENV`]: a number from 0 (off) to 86 400 (a day).
fn parse_interval(v: &str) -> Result<f64, String> {
    let x: f64 = v.trim().parse().map_err(|_| {
        format!("{ENV} = `{}`: not a number of seconds (0 turns the lines off)", shown(v.trim()))
    })?;
    if !(0.0..=86_400.0).contains(&x) {
        return Err(format!(
            "{ENV} = {}: seconds between progress lines must be from 0 (off) to 86400",
            fieldcheck::check::num(x)
        ));
    }
    Ok(x)
}

/// At most 40 characters of `v`, control characters (a newline) as `?`: the error stays one line.
fn shown(v: &str) -> String {
    let mut out: String =
        v.chars().take(40).map(|c| if c.is_control() { '?' } else { c }).collect();
    if v.chars().count() > 40 {
        out.push_str("...");
    }
    out
}

/// One piece of long work's progress, shared by the threads that do it.
pub struct Progress {
    /// The bar on a terminal, once shown.
    bar: OnceLock<indicatif::ProgressBar>,
    /// Whether stderr is a terminal (a bar) or not (plain lines).
    terminal: bool,
    /// Pieces of work in all (the work may learn it has less to do: [`Self::set_len`]).
    len: AtomicU64,
    pos: AtomicU64,
    unit: &'static str,
    label: String,
    start: Instant,
    /// Seconds between plain lines (0: none).
    every_s: f64,
    /// When the last plain line was written, s after `start`.
    last_line_s: Mutex<f64>,
    /// When the bar's time left was last set, ms after `start`.
    last_message_ms: AtomicU64,
    printed: AtomicBool,
}

impl Progress {
    /// Progress over `len` pieces of work called `unit` (`steps`, `runs`, ...), labelled `label`
    /// (what the work is: `sweep`, or a run's scenario, controller and model).
    pub fn new(len: u64, unit: &'static str, label: impl Into<String>) -> Self {
        Self {
            bar: OnceLock::new(),
            terminal: std::io::stderr().is_terminal(),
            len: AtomicU64::new(len),
            pos: AtomicU64::new(0),
            unit,
            label: label.into(),
            start: Instant::now(),
            every_s: EVERY_S.get().copied().unwrap_or(DEFAULT_EVERY_S),
            last_line_s: Mutex::new(0.0),
            last_message_ms: AtomicU64::new(0),
            printed: AtomicBool::new(false),
        }
    }

    /// Progress that is never shown (for work whose caller wants no output).
    pub fn quiet() -> Self {
        let mut p = Self::new(0, "steps", "");
        p.terminal = false;
        p.every_s = 0.0;
        p
    }

    /// The terminal's bar, made when it is first shown at `pos` (a run that ends sooner makes
    /// none).
    fn bar(&self, pos: u64) -> &indicatif::ProgressBar {
        self.bar.get_or_init(|| {
            // (its clock from the work's start, as the time left below)
            let bar = indicatif::ProgressBar::new(self.len())
                .with_elapsed(self.start.elapsed())
                .with_position(pos);
            let template = format!(
                "{} [{{bar:40}}] {{pos}}/{{len}} {}, {{elapsed}} elapsed{{msg}}",
                self.label, self.unit
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(&template)
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        })
    }

    fn len(&self) -> u64 {
        self.len.load(Ordering::Relaxed)
    }

    /// The work comes to `n` pieces fewer than it was set to (a search that ends before its last
    /// round).
    pub fn shorten(&self, n: u64) {
        let was = self
            .len
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |l| Some(l.saturating_sub(n)))
            .unwrap_or_default();
        let len = was.saturating_sub(n);
        if let Some(bar) = self.bar.get() {
            bar.set_length(len);
        }
    }

    /// A run's progress callback for this work: each call tells the run's own pieces done so far,
    /// and the difference since its last call is added to the work's. Runs side by side on
    /// several threads each take one; their pieces add up whatever their order.
    pub fn share(&self) -> impl FnMut(u64) + '_ {
        let mut told = 0;
        move |done| {
            if done > told {
                self.inc(done - told);
                told = done;
            }
        }
    }

    /// `n` more pieces done.
    pub fn inc(&self, n: u64) {
        let pos = self.pos.fetch_add(n, Ordering::Relaxed) + n;
        self.show(pos);
    }

    /// `pos` pieces done in all.
    pub fn set_position(&self, pos: u64) {
        self.pos.store(pos, Ordering::Relaxed);
        self.show(pos);
    }

    fn show(&self, pos: u64) {
        let elapsed = self.start.elapsed().as_secs_f64();
        if self.terminal {
            if elapsed > DELAY_S || self.bar.get().is_some() {
                let bar = self.bar(pos);
                // (the time left at most four times a second: a run reports every batch)
                let ms = (elapsed * 1000.0) as u64;
                if ms >= self.last_message_ms.load(Ordering::Relaxed) + 250 {
                    self.last_message_ms.store(ms, Ordering::Relaxed);
                    bar.set_message(self.left(pos, elapsed));
                }
                bar.set_position(pos);
            }
            return;
        }
        if self.every_s <= 0.0 || elapsed < self.every_s.max(DELAY_S) {
            return;
        }
        let Ok(mut last) = self.last_line_s.try_lock() else {
            // another thread is writing this moment's line
            return;
        };
        if elapsed - *last < self.every_s {
            return;
        }
        *last = elapsed;
        self.printed.store(true, Ordering::Relaxed);
        let _ = writeln!(std::io::stderr(), "{}", self.line(pos, elapsed));
    }

    /// `, about N s left` at the pace so far (empty before the first piece is done).
    fn left(&self, pos: u64, elapsed: f64) -> String {
        let len = self.len();
        if pos == 0 || len == 0 {
            return String::new();
        }
        let frac = pos as f64 / len as f64;
        format!(", about {:.0} s left", elapsed * (1.0 - frac).max(0.0) / frac)
    }

    /// The plain line for `pos` pieces done after `elapsed` seconds.
    fn line(&self, pos: u64, elapsed: f64) -> String {
        let len = self.len();
        let frac = if len == 0 { 1.0 } else { pos as f64 / len as f64 };
        let left = self.left(pos, elapsed);
        format!(
            "{}: {pos}/{len} {} ({:.0} %), {elapsed:.0} s elapsed{left}",
            self.label,
            self.unit,
            100.0 * frac,
        )
    }

    /// The work is over: the bar is cleared; after plain lines, one last line says it is done.
    pub fn finish(&self) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
        if self.printed.load(Ordering::Relaxed) {
            let _ = writeln!(
                std::io::stderr(),
                "{}: {}/{} {} done in {:.1} s",
                self.label,
                self.pos.load(Ordering::Relaxed),
                self.len(),
                self.unit,
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_is_a_number_of_seconds_in_range() {
        assert_eq!(parse_interval(" 2.5 "), Ok(2.5));
        assert_eq!(parse_interval("0"), Ok(0.0));
        let long = "9".repeat(5000) + "x\ny";
        for bad in ["ten", "nan", "inf", "-1", "1e9", "", "1\n2", long.as_str()] {
            let e = parse_interval(bad).expect_err(bad);
            assert!(e.starts_with(ENV) && !e.contains('\n') && e.len() < 200, "{bad}: {e}");
        }
    }

    /// A plain line: how far, the share, the time so far, and the time left at the pace so far.
    #[test]
    fn a_line_says_how_far_and_how_long_is_left() {
        let p = Progress::new(1000, "runs", "sweep");
        assert_eq!(p.line(250, 10.0), "sweep: 250/1000 runs (25 %), 10 s elapsed, about 30 s left");
        assert_eq!(p.line(0, 10.0), "sweep: 0/1000 runs (0 %), 10 s elapsed");
    }

    /// Work that learns it has less to do: the share and the time left from the new length; two
    /// runs' callbacks, called in turn as threads would, add their steps.
    #[test]
    fn a_shorter_total_and_runs_side_by_side_move_the_share() {
        let p = Progress::quiet();
        p.len.store(1000, Ordering::Relaxed);
        let (mut a, mut b) = (p.share(), p.share());
        a(100);
        b(300);
        a(450);
        b(300);
        drop((a, b));
        p.shorten(200);
        assert_eq!(p.pos.load(Ordering::Relaxed), 750);
        assert_eq!(p.line(750, 30.0), ": 750/800 steps (94 %), 30 s elapsed, about 2 s left");
    }
}
