//! Signs of life on standard error for runs longer than about a second.
//!
//! A [`Progress`] shows nothing during its first second ([`FIRST`]). After that, when standard
//! error is a terminal, a live line (an `indicatif` spinner, or a bar for a known number of
//! steps) with the latest message, redrawn in place and cleared at the end; when it is not a
//! terminal (a log file, a pipe, a test), one plain line right after the first second and then
//! one every [`EVERY`], e.g. `optimize: iteration 42, J = 4.424e1, 97 evaluations (6 s)`.
//! Standard output (the tables) is never touched.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use structured_h2::IterationInfo;

/// Nothing is shown before a run has lasted this long.
pub const FIRST: Duration = Duration::from_secs(1);

/// Interval of the plain lines when standard error is not a terminal.
pub const EVERY: Duration = Duration::from_secs(5);

#[derive(Default)]
struct State {
    message: String,
    position: u64,
    done: bool,
}

struct Shared {
    label: String,
    total: Option<u64>,
    start: Instant,
    state: Mutex<State>,
    wake: Condvar,
}

/// A progress reporter on standard error (module docs); stops when dropped.
pub struct Progress {
    shared: Arc<Shared>,
    ticker: Option<JoinHandle<()>>,
}

impl Progress {
    /// Starts a reporter labelled `label` (the command), over `total` steps if known.
    /// `enabled = false` gives one that shows nothing.
    pub fn new(label: &str, total: Option<u64>, enabled: bool) -> Self {
        let shared = Arc::new(Shared {
            label: label.to_string(),
            total,
            start: Instant::now(),
            state: Mutex::new(State::default()),
            wake: Condvar::new(),
        });
        let ticker = if enabled {
            let s = shared.clone();
            let tty = std::io::stderr().is_terminal();
            std::thread::Builder::new()
                .name("progress".into())
                .spawn(move || tick(&s, tty))
                .ok()
        } else {
            None
        };
        Progress { shared, ticker }
    }

    /// Sets the message shown with the next update.
    pub fn message(&self, message: String) {
        if let Ok(mut st) = self.shared.state.lock() {
            st.message = message;
        }
    }

    /// One more step done (of `total`).
    pub fn inc(&self) {
        if let Ok(mut st) = self.shared.state.lock() {
            st.position += 1;
        }
    }

    /// An optimizer observer that reports each accepted iterate, prefixed by `what` (e.g.
    /// `fixed design at 30 m/s`; empty for none).
    pub fn observer<'a>(&'a self, what: &'a str) -> impl FnMut(&IterationInfo) + 'a {
        move |i: &IterationInfo| {
            let sep = if what.is_empty() { "" } else { ": " };
            self.message(format!(
                "{what}{sep}iteration {}, J = {:.4e}, {} evaluations",
                i.iteration, i.cost, i.evaluations
            ));
        }
    }

    /// Stops the reporter (clears a live line).
    pub fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        if let Ok(mut st) = self.shared.state.lock() {
            st.done = true;
        }
        self.shared.wake.notify_all();
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop();
    }
}

fn line(s: &Shared, st: &State) -> String {
    match s.total {
        Some(n) if st.message.is_empty() => format!("{}/{n}", st.position),
        Some(n) => format!("{}/{n} {}", st.position, st.message),
        None => st.message.clone(),
    }
}

/// The ticker thread: waits for [`FIRST`], then draws (terminal) or prints plain lines.
fn tick(s: &Shared, tty: bool) {
    let mut bar: Option<ProgressBar> = None;
    let mut next = s.start + FIRST;
    let Ok(mut st) = s.state.lock() else { return };
    loop {
        let now = Instant::now();
        if st.done {
            break;
        }
        if now < next {
            match s.wake.wait_timeout(st, next - now) {
                Ok((g, _)) => st = g,
                Err(_) => return,
            }
            continue;
        }
        let text = line(s, &st);
        if tty {
            let b = bar.get_or_insert_with(|| {
                let b = match s.total {
                    Some(n) => ProgressBar::new(n).with_style(
                        ProgressStyle::with_template(
                            "{elapsed_precise} [{bar:30}] {pos}/{len} {prefix} {msg}",
                        )
                        .unwrap_or_else(|_| ProgressStyle::default_bar())
                        .progress_chars("=> "),
                    ),
                    None => ProgressBar::new_spinner().with_style(
                        ProgressStyle::with_template("{spinner} {elapsed_precise} {prefix} {msg}")
                            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                    ),
                };
                b.set_prefix(s.label.clone());
                b.enable_steady_tick(Duration::from_millis(120));
                b
            });
            b.set_position(st.position);
            b.set_message(st.message.clone());
            next = Instant::now() + Duration::from_millis(200);
        } else {
            eprintln!(
                "{}: {} ({:.0} s)",
                s.label,
                if text.is_empty() { "running" } else { &text },
                s.start.elapsed().as_secs_f64()
            );
            next = Instant::now() + EVERY;
        }
    }
    drop(st);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// The study's progress on this reporter: stages and iterates as its message, finished
/// points as its position, notices on standard error.
impl suspension_study::Observer for Progress {
    fn stage(&mut self, what: &str) {
        self.message(what.to_string());
    }
    fn iteration(&mut self, what: &str, i: &IterationInfo) {
        let sep = if what.is_empty() { "" } else { ": " };
        self.message(format!(
            "{what}{sep}iteration {}, J = {:.4e}, {} evaluations",
            i.iteration, i.cost, i.evaluations
        ));
    }
    fn step(&mut self) {
        self.inc();
    }
    fn notice(&mut self, notice: &suspension_study::Notice) {
        eprintln!("{notice}");
    }
}
