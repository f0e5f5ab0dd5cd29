//! The error type of `shaping-filters`.

/// Errors of this crate. Each variant says which parameter was wrong and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FilterError {
    /// A scalar argument is out of range or not finite.
    #[error("invalid `{what}` = {value}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// One entry of a list argument (e.g. an axle offset) is out of range or not finite.
    #[error("invalid `{what}[{index}]` = {value}: {reason}")]
    InvalidListEntry {
        /// Which list parameter.
        what: &'static str,
        /// Position of the offending entry.
        index: usize,
        /// The value given.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// Building the state space failed.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
}

/// `Result` with [`FilterError`].
pub type Result<T, E = FilterError> = std::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(what: &'static str, value: f64) -> Result<()> {
    if !(value.is_finite() && value > 0.0) {
        return Err(FilterError::InvalidParameter {
            what,
            value,
            reason: "must be finite and > 0",
        });
    }
    Ok(())
}
