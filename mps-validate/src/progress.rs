//! Progress on stderr, for `run` and `report`.
//!
//! On a terminal (stderr is a TTY) progress is drawn as indicatif bars: for `run` one bar,
//! for `report` one overall bar whose ETA weighs every run by its estimated cost (particles
//! x steps, so the longest-first schedule does not skew it) and below it one bar per job
//! slot, reused by the slot's successive runs. The set of bars never changes while they are
//! drawn (adding and removing bars of a `MultiProgress` leaves stale lines behind), so the
//! screen holds the overall bar and the running runs only.
//!
//! Without a terminal (CI, `nohup`, a pipe) nothing is drawn; instead `report` prints one
//! plain line per finished run (`[12/104] still-water none higher-order paper 14.3 s`, or
//! `cached` for a reused run) and `run` prints a plain line at most every
//! [`plain_interval`] seconds of wall time, and one when it ends.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// Environment variable overriding the wall time in seconds between the plain progress
/// lines of `run` (default [`PLAIN_EVERY_S`]; `0` prints one after every step).
pub const PLAIN_EVERY_ENV: &str = "MPS_PROGRESS_EVERY";

/// Default wall time between the plain progress lines of `run`, s.
pub const PLAIN_EVERY_S: f64 = 10.0;

/// True when stderr is a terminal (bars are drawn); false for a pipe, a file or CI.
pub fn interactive() -> bool {
    std::io::stderr().is_terminal()
}

/// Wall time between the plain progress lines of `run` ([`PLAIN_EVERY_ENV`]).
pub fn plain_interval() -> f64 {
    std::env::var(PLAIN_EVERY_ENV)
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(PLAIN_EVERY_S)
}

/// A wall-time duration for people: `42.0 s`, `3m 05s`, `2h 14m`.
pub fn duration(s: f64) -> String {
    if !s.is_finite() {
        return "?".into();
    }
    let s = s.max(0.0);
    if s < 60.0 {
        format!("{s:.1} s")
    } else if s < 3600.0 {
        let m = (s / 60.0).floor();
        format!("{m:.0}m {:02.0}s", (s - 60.0 * m).floor())
    } else {
        let h = (s / 3600.0).floor();
        format!("{h:.0}h {:02.0}m", ((s - 3600.0 * h) / 60.0).floor())
    }
}

/// A progress bar for one run (time in s of simulated time, with ETA), not drawn until it
/// is given a draw target (or added to a `MultiProgress`): a bar drawn on its own before
/// it joins a `MultiProgress` stays on the screen as a stale line.
pub fn run_bar(name: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
    // `{prefix:40!}` truncates: a line wider than the terminal wraps, and a wrapped line is
    // left behind when the bar is redrawn.
    b.set_style(
        ProgressStyle::with_template("{prefix:40!} [{bar:20}] {msg} ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_prefix(name.to_string());
    b
}

/// Updates a run bar from simulated time `t` of `end`.
pub fn tick(bar: &ProgressBar, t: f64, end: f64) {
    bar.set_position(((t / end) * 1000.0).round() as u64);
    bar.set_message(format!("t = {t:.3}/{end:.3} s"));
}

/// The progress of `run`: a bar on a terminal, plain lines otherwise.
pub struct RunProgress {
    bar: ProgressBar,
    label: String,
    plain: bool,
    every: f64,
    started: Instant,
    last: Instant,
    steps: u64,
    t: f64,
    end: f64,
    pending: Option<String>,
}

impl RunProgress {
    /// Progress of the run `label` (e.g. `still-water none higher-order`).
    pub fn new(label: &str) -> Self {
        let now = Instant::now();
        let bar = run_bar(label);
        if interactive() {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        Self {
            bar,
            label: label.to_string(),
            plain: !interactive(),
            every: plain_interval(),
            started: now,
            last: now,
            steps: 0,
            t: 0.0,
            end: 0.0,
            pending: None,
        }
    }

    /// Prints `line` on stderr after the first step (instead of at once).
    pub fn announce_at_first_step(&mut self, line: String) {
        self.pending = Some(line);
    }

    /// After every step: simulated time `t` of `end` (a sweep's cumulative time).
    pub fn tick(&mut self, t: f64, end: f64) {
        if let Some(line) = self.pending.take() {
            self.bar.suspend(|| eprintln!("{line}"));
        }
        self.steps += 1;
        self.t = t;
        self.end = end;
        tick(&self.bar, t, end);
        if self.plain && self.last.elapsed().as_secs_f64() >= self.every {
            self.last = Instant::now();
            let wall = self.started.elapsed().as_secs_f64();
            let eta = if t > 0.0 {
                duration(wall * (end - t).max(0.0) / t)
            } else {
                "?".into()
            };
            eprintln!(
                "{}: t = {t:.3}/{end:.3} s ({:.0}%), {} steps, {} elapsed, ETA {eta}",
                self.label,
                100.0 * t / end,
                self.steps,
                duration(wall)
            );
        }
    }

    /// The run ended (finished or stopped early).
    pub fn finish(self) {
        self.bar.finish_and_clear();
        if self.plain {
            eprintln!(
                "{}: ended at t = {:.3}/{:.3} s, {} steps in {}",
                self.label,
                self.t,
                self.end,
                self.steps,
                duration(self.started.elapsed().as_secs_f64())
            );
        }
    }
}

/// Units of the overall bar's length (its position is the finished share of the cost).
const COST_UNITS: f64 = 1e6;

/// The progress of `report`: one overall bar plus a bar per running run on a terminal, a
/// plain line per finished run otherwise.
pub struct ReportProgress {
    mp: MultiProgress,
    total: ProgressBar,
    slots: Vec<ProgressBar>,
    next_slot: std::sync::atomic::AtomicUsize,
    plain: bool,
    n: usize,
    /// Runs finished, cost of the computed runs finished, cost of the runs still to compute
    /// or computed (cached runs leave it).
    state: Mutex<(usize, f64, f64)>,
}

impl ReportProgress {
    /// Progress over `n` runs of summed estimated cost `cost`, `jobs` at once.
    pub fn new(n: usize, cost: f64, jobs: usize) -> Self {
        let plain = !interactive();
        // Every bar is added before anything is drawn (drawing starts once the set is
        // complete), so the screen never holds a partial set.
        let mp = MultiProgress::with_draw_target(ProgressDrawTarget::hidden());
        let total = mp.add(ProgressBar::with_draw_target(
            Some(COST_UNITS as u64),
            ProgressDrawTarget::hidden(),
        ));
        total.set_style(
            ProgressStyle::with_template(
                "overall {msg} [{bar:20}] elapsed {elapsed} ETA {eta} (by cost)",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        total.set_message(format!("0/{n} runs"));
        let slots: Vec<ProgressBar> = (0..jobs.max(1))
            .map(|_| mp.add(run_bar("waiting")))
            .collect();
        if !plain {
            mp.set_move_cursor(true);
            mp.set_draw_target(ProgressDrawTarget::stderr());
            // The first frame holds every bar, top to bottom.
            total.tick();
            for b in &slots {
                b.tick();
            }
        }
        Self {
            mp,
            total,
            slots,
            next_slot: std::sync::atomic::AtomicUsize::new(0),
            plain,
            n,
            state: Mutex::new((0, 0.0, cost.max(f64::MIN_POSITIVE))),
        }
    }

    /// The bar of a job slot (call once per worker thread; slots are handed out in turn).
    pub fn slot(&self) -> ProgressBar {
        let i = self
            .next_slot
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.slots[i % self.slots.len()].clone()
    }

    /// A run starts on the slot `bar`.
    pub fn start(&self, bar: &ProgressBar, name: &str) {
        bar.reset();
        bar.set_prefix(name.to_string());
        bar.set_message("");
    }

    /// A run ended: `label` names it, `cost` is its estimated cost, `secs` its wall time
    /// (`None` when it was reused from the cache).
    pub fn finished(&self, label: &str, cost: f64, secs: Option<f64>) {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        st.0 += 1;
        match secs {
            Some(_) => st.1 += cost,
            None => st.2 -= cost,
        }
        let share = if st.2 > 0.0 {
            (st.1 / st.2).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let k = st.0;
        drop(st);
        self.total.set_position((share * COST_UNITS).round() as u64);
        self.total.set_message(format!("{k}/{} runs", self.n));
        if self.plain {
            match secs {
                Some(s) => eprintln!("[{k}/{}] {label} {s:.1} s", self.n),
                None => eprintln!("[{k}/{}] {label} cached", self.n),
            }
        }
    }

    /// Every run ended (or the report stops on an error): the bars go.
    pub fn finish(&self) {
        for b in &self.slots {
            b.finish_and_clear();
        }
        self.total.finish_and_clear();
        let _ = self.mp.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::duration;

    #[test]
    fn durations() {
        assert_eq!(duration(14.34), "14.3 s");
        assert_eq!(duration(185.0), "3m 05s");
        assert_eq!(duration(2.0 * 3600.0 + 14.0 * 60.0 + 5.0), "2h 14m");
        assert_eq!(duration(f64::NAN), "?");
    }
}
