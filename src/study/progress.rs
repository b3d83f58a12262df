//! Progress of a study: indicatif bars on a terminal (runs done of total with ETA, one line per
//! run in flight with its simulated time), plain lines at a modest rate otherwise (CI, logs),
//! nothing with `--quiet`.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Seconds between plain status lines of the runs in flight.
const PLAIN_INTERVAL: Duration = Duration::from_secs(10);

enum Mode {
    Bars {
        multi: MultiProgress,
        main: ProgressBar,
    },
    Plain {
        last: Mutex<Instant>,
    },
    Quiet,
}

/// The study's progress display.
pub struct Reporter {
    mode: Mode,
    total: usize,
    started: Instant,
    done: Mutex<(usize, usize)>,
    in_flight: Mutex<BTreeMap<String, (f64, f64)>>,
}

/// One run's line.
pub struct RunLine<'a> {
    reporter: &'a Reporter,
    id: String,
    end_time: f64,
    bar: Option<ProgressBar>,
}

impl Reporter {
    /// `resumed` of the `total` units (`unit`: "runs", "evaluations") are already done.
    pub fn new(total: usize, resumed: usize, unit: &str, quiet: bool) -> Self {
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let main = multi.add(ProgressBar::new(total as u64));
            main.set_style(
                ProgressStyle::with_template(&format!(
                    "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit}, eta {{eta}} {{msg}}"
                ))
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            main.set_position(resumed as u64);
            Mode::Bars { multi, main }
        } else {
            Mode::Plain {
                last: Mutex::new(Instant::now()),
            }
        };
        Self {
            mode,
            total,
            started: Instant::now(),
            done: Mutex::new((resumed, 0)),
            in_flight: Mutex::new(BTreeMap::new()),
        }
    }

    /// A line for a run that starts now.
    pub fn start(&self, id: &str, end_time: f64) -> RunLine<'_> {
        let bar = match &self.mode {
            Mode::Bars { multi, .. } => {
                let bar = multi.add(ProgressBar::new_spinner());
                bar.set_style(
                    ProgressStyle::with_template("  {spinner} {msg}")
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                );
                bar.set_message(format!("{id}: starting"));
                bar.enable_steady_tick(Duration::from_millis(200));
                Some(bar)
            }
            _ => None,
        };
        lock(&self.in_flight).insert(id.to_string(), (0.0, end_time));
        RunLine {
            reporter: self,
            id: id.to_string(),
            end_time,
            bar,
        }
    }

    /// One more unit of work done that is not a run (an optimiser's evaluation): the main bar
    /// advances, shows `status`, and `line` is printed after the count, the time elapsed and
    /// the estimated time left.
    pub fn advance(&self, line: &str, status: &str) {
        let done = {
            let mut d = lock(&self.done);
            d.0 += 1;
            d.1 += 1;
            d.0
        };
        if let Mode::Bars { main, .. } = &self.mode {
            main.inc(1);
            main.set_message(status.to_string());
        }
        self.say(&format!(
            "[{done}/{}] {:.0} s elapsed, eta {}: {line}",
            self.total,
            self.started.elapsed().as_secs_f64(),
            self.eta()
        ));
    }

    /// Prints a warning above the bars (or plainly), quiet or not.
    pub fn warn(&self, line: &str) {
        match &self.mode {
            Mode::Bars { multi, .. } => {
                let _ = multi.println(line);
            }
            Mode::Plain { .. } | Mode::Quiet => eprintln!("{line}"),
        }
    }

    /// Prints a line above the bars (or plainly).
    fn say(&self, line: &str) {
        match &self.mode {
            Mode::Bars { multi, .. } => {
                let _ = multi.println(line);
            }
            Mode::Plain { .. } => eprintln!("{line}"),
            Mode::Quiet => {}
        }
    }

    fn eta(&self) -> String {
        let (done, ran) = *lock(&self.done);
        if ran == 0 {
            return "-".into();
        }
        let per_run = self.started.elapsed().as_secs_f64() / ran as f64;
        format!("{:.0} s", per_run * (self.total - done) as f64)
    }
}

impl RunLine<'_> {
    /// The run has reached simulated time `t` (s).
    pub fn update(&self, t: f64) {
        let r = self.reporter;
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{}: t = {t:.3} / {} s", self.id, self.end_time));
            return;
        }
        if let Some(entry) = lock(&r.in_flight).get_mut(&self.id) {
            entry.0 = t;
        }
        if let Mode::Plain { last } = &r.mode {
            let mut last = lock(last);
            if last.elapsed() >= PLAIN_INTERVAL {
                *last = Instant::now();
                let flight: Vec<String> = lock(&r.in_flight)
                    .iter()
                    .map(|(id, (t, end))| format!("{id} t={t:.2}/{end}"))
                    .collect();
                let (done, _) = *lock(&r.done);
                eprintln!(
                    "[{done}/{}] eta {}; running: {}",
                    r.total,
                    r.eta(),
                    flight.join(", ")
                );
            }
        }
    }

    /// The run has finished; its line goes without counting as a unit of the main bar.
    pub fn close(self) {
        lock(&self.reporter.in_flight).remove(&self.id);
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    /// The run has finished; `summary` describes it.
    pub fn finish(self, summary: &str) {
        let r = self.reporter;
        lock(&r.in_flight).remove(&self.id);
        let (done, ran) = {
            let mut d = lock(&r.done);
            d.0 += 1;
            d.1 += 1;
            *d
        };
        let _ = ran;
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        if let Mode::Bars { main, .. } = &r.mode {
            main.inc(1);
        }
        r.say(&format!("[{done}/{}] {summary}", r.total));
    }
}

impl Drop for Reporter {
    fn drop(&mut self) {
        if let Mode::Bars { main, .. } = &self.mode {
            main.finish_and_clear();
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}
