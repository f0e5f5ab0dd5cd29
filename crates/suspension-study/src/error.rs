//! Errors of a design study: one enum that keeps the library errors it wraps as sources, and
//! a context layer that says where (config source, field path, operating point, design).

use std::fmt::Display;

/// The result of a study call.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;

/// What went wrong in a design study.
///
/// `Display` is the outermost message; walk [`std::error::Error::source`] for the chain (the
/// CLI prints it joined by `: `). [`StudyError::kind`] classifies it for front ends that map
/// kinds to their own error types (Python: `ValueError`, `H2Error`, `OSError`,
/// `KeyboardInterrupt`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The study's input is wrong or inconsistent; the message says what and where.
    #[error("{0}")]
    Invalid(String),
    /// Where an error happened, around its cause.
    #[error("{context}")]
    Context {
        /// Where (config source, field path, point, design).
        context: String,
        /// The cause.
        #[source]
        source: Box<StudyError>,
    },
    /// A numerical failure of the optimizer explained in the study's terms (a start that
    /// does not stabilize the loop, and what to change); `cause` is the optimizer's error.
    #[error("{message}")]
    Explained {
        /// What happened and what to change.
        message: String,
        /// The optimizer's error.
        cause: Box<structured_h2::H2Error>,
    },
    /// From the optimizer or the cost evaluation.
    #[error(transparent)]
    Optimizer(#[from] structured_h2::H2Error),
    /// From the vehicle model or its plant.
    #[error(transparent)]
    Vehicle(#[from] vehicle_models::VehicleError),
    /// From the road and comfort filters or a road profile.
    #[error(transparent)]
    Filter(#[from] shaping_filters::FilterError),
    /// From the linear-systems core.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
    /// Reading an input file.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A TOML document that does not parse.
    #[error(transparent)]
    Toml(#[from] toml::de::Error),
    /// A value that cannot be written as TOML.
    #[error(transparent)]
    TomlWrite(#[from] toml::ser::Error),
    /// A JSON document that does not parse, or a value that cannot be written as JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// The caller's cancellation ([`structured_h2::Interrupt`]) stopped a study before it
    /// had a result.
    #[error("interrupted")]
    Cancelled,
}

/// The class of a [`StudyError`], for front ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad input: a config, a value, a file's content.
    Input,
    /// A numerical failure: no stabilizing start, a singular equation, an unstable loop where
    /// a stable one is needed.
    Numerical,
    /// An input file could not be read.
    Io,
    /// Cancelled by the caller.
    Cancelled,
}

impl StudyError {
    /// This error with `context` (where it happened) around it.
    pub fn within(self, context: impl Display) -> StudyError {
        StudyError::Context {
            context: context.to_string(),
            source: Box::new(self),
        }
    }

    /// The innermost error under the context layers.
    pub fn root(&self) -> &StudyError {
        match self {
            StudyError::Context { source, .. } => source.root(),
            e => e,
        }
    }

    /// The message with its whole chain of causes, joined by `: ` (what the CLI prints).
    pub fn chain_message(&self) -> String {
        let mut s = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            s.push_str(": ");
            s.push_str(&c.to_string());
            cause = c.source();
        }
        s
    }

    /// The class of the error (of its root cause).
    pub fn kind(&self) -> ErrorKind {
        match self.root() {
            StudyError::Explained { cause, .. } => {
                if h2_is_numerical(cause) {
                    ErrorKind::Numerical
                } else {
                    ErrorKind::Input
                }
            }
            StudyError::Optimizer(e) => {
                if h2_is_numerical(e) {
                    ErrorKind::Numerical
                } else {
                    ErrorKind::Input
                }
            }
            StudyError::Lti(e) => {
                if lti_is_numerical(e) {
                    ErrorKind::Numerical
                } else {
                    ErrorKind::Input
                }
            }
            StudyError::Vehicle(e) => {
                use vehicle_models::VehicleError as E;
                let numerical = match e {
                    E::Unstable { .. } => true,
                    E::Lti(l) => lti_is_numerical(l),
                    E::Structure(h) => h2_is_numerical(h),
                    _ => false,
                };
                if numerical {
                    ErrorKind::Numerical
                } else {
                    ErrorKind::Input
                }
            }
            StudyError::Io(_) => ErrorKind::Io,
            StudyError::Cancelled => ErrorKind::Cancelled,
            _ => ErrorKind::Input,
        }
    }
}

/// Whether an `lti-core` error is a numerical failure (not bad input).
pub fn lti_is_numerical(e: &lti_core::LtiError) -> bool {
    use lti_core::LtiError as E;
    !matches!(
        e,
        E::NotSquare { .. }
            | E::DimensionMismatch { .. }
            | E::NonFinite { .. }
            | E::Empty { .. }
            | E::NotPositiveDefinite { .. }
            | E::NotSymmetric { .. }
            | E::InvalidArgument { .. }
    )
}

/// Whether a `structured-h2` error is a numerical failure (not bad input).
pub fn h2_is_numerical(e: &structured_h2::H2Error) -> bool {
    use structured_h2::H2Error as E;
    match e {
        E::Lti(inner) => lti_is_numerical(inner),
        E::NotStabilizing { .. } | E::InfiniteStartCost | E::NoStabilizingStart { .. } => true,
        _ => false,
    }
}

/// Adds where an error happened (`context`) to a result or an option.
pub trait Context<T> {
    /// On error, `context` around it; `None` becomes [`StudyError::Invalid`] with `context`.
    fn context<C: Display>(self, context: C) -> Result<T>;
    /// [`Context::context`] with the message built only on error.
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T>;
}

impl<T, E: Into<StudyError>> Context<T> for std::result::Result<T, E> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.map_err(|e| e.into().within(context))
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.map_err(|e| e.into().within(f()))
    }
}

impl<T> Context<T> for Option<T> {
    fn context<C: Display>(self, context: C) -> Result<T> {
        self.ok_or_else(|| StudyError::Invalid(context.to_string()))
    }
    fn with_context<C: Display, F: FnOnce() -> C>(self, f: F) -> Result<T> {
        self.ok_or_else(|| StudyError::Invalid(f().to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_and_kind_follow_the_root_cause() {
        let e: Result<()> = Err(structured_h2::H2Error::InfiniteStartCost.into());
        let e = e.context("inner").context("outer").unwrap_err();
        assert_eq!(e.to_string(), "outer");
        assert!(e.chain_message().starts_with("outer: inner: "));
        assert_eq!(e.kind(), ErrorKind::Numerical);
        let bad = StudyError::Invalid("bad `kf`".into()).within("cfg.toml");
        assert_eq!(bad.chain_message(), "cfg.toml: bad `kf`");
        assert_eq!(bad.kind(), ErrorKind::Input);
        assert_eq!(
            None::<u8>.context("missing").unwrap_err().kind(),
            ErrorKind::Input
        );
        assert_eq!(StudyError::Cancelled.kind(), ErrorKind::Cancelled);
    }
}
