//! The seam between a study and whoever runs it: progress, notices and cancellation.
//!
//! A study never prints. What a front end may want to show goes through [`Observer`], whose
//! methods all have empty defaults: a front end implements only what it shows (the CLI a
//! progress bar and `warning:`/`note:` lines on standard error, Python a callback and
//! `warnings.warn`, a web page server-sent events). Cancellation is a value the caller owns,
//! a [`structured_h2::Interrupt`] put in the study's settings ([`crate::Study::set_interrupt`]):
//! triggering it ends the running optimization at its best point and stops multi-point
//! studies between points, which return what they finished as data.

use std::fmt;
use structured_h2::IterationInfo;

/// How much a [`Notice`] matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Something in the input is suspicious or was adjusted: the result may not be what the
    /// user meant.
    Warning,
    /// Information about what the study did (a start searched, a model chosen).
    Note,
}

/// A message for the user from a study: a warning or a note.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Notice {
    /// How much it matters.
    pub level: Level,
    /// The message (with its source, e.g. the config's path, in front).
    pub message: String,
}

impl Notice {
    /// A warning.
    pub fn warning(message: impl Into<String>) -> Self {
        Notice {
            level: Level::Warning,
            message: message.into(),
        }
    }
    /// A note.
    pub fn note(message: impl Into<String>) -> Self {
        Notice {
            level: Level::Note,
            message: message.into(),
        }
    }
}

/// `warning: …` or `note: …`.
impl fmt::Display for Notice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tag = match self.level {
            Level::Warning => "warning",
            Level::Note => "note",
        };
        write!(f, "{tag}: {}", self.message)
    }
}

/// What a running study reports. Every method has an empty default.
pub trait Observer {
    /// The study started a stage (`what` describes it: "speed 12 m/s: optimizing").
    fn stage(&mut self, what: &str) {
        let _ = what;
    }
    /// An accepted optimizer iterate of the stage `what`.
    fn iteration(&mut self, what: &str, info: &IterationInfo) {
        let _ = (what, info);
    }
    /// One unit of a multi-point study finished (a speed, a front point, a frequency).
    fn step(&mut self) {}
    /// A warning or a note for the user.
    fn notice(&mut self, notice: &Notice) {
        let _ = notice;
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

/// Collects the notices (and ignores progress).
impl Observer for Vec<Notice> {
    fn notice(&mut self, notice: &Notice) {
        self.push(notice.clone());
    }
}

/// A closure on iterates as an observer (what the optimizer's own observer is).
pub struct OnIteration<F: FnMut(&IterationInfo)>(pub F);

impl<F: FnMut(&IterationInfo)> Observer for OnIteration<F> {
    fn iteration(&mut self, _what: &str, info: &IterationInfo) {
        (self.0)(info)
    }
}

/// The optimizer's observer for the stage `what`, forwarding to `observer`.
pub(crate) fn iterations<'a>(
    observer: &'a mut dyn Observer,
    what: &'a str,
) -> impl FnMut(&IterationInfo) + 'a {
    move |info| observer.iteration(what, info)
}

/// Forwards to `inner`, reporting every iterate under the label `what` (the stage a
/// multi-point study is in, e.g. `speed 12 m/s`).
pub struct Labelled<'a> {
    /// The observer reported to.
    pub inner: &'a mut dyn Observer,
    /// The label of the iterates.
    pub what: &'a str,
}

impl Observer for Labelled<'_> {
    fn stage(&mut self, what: &str) {
        self.inner.stage(what)
    }
    fn iteration(&mut self, _what: &str, info: &IterationInfo) {
        self.inner.iteration(self.what, info)
    }
    fn step(&mut self) {
        self.inner.step()
    }
    fn notice(&mut self, notice: &Notice) {
        self.inner.notice(notice)
    }
}
