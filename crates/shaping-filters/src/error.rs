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
    /// An axle placed on a track at or ahead of the track's lead axle (wheelbase delays need
    /// every further axle behind the lead one).
    #[error(
        "axle {axle} on the {track} track (x = {x}) is not behind axle {lead_axle} (x = {lead_x})"
    )]
    AxleNotBehind {
        /// The track's name.
        track: String,
        /// The offending axle.
        axle: usize,
        /// Its longitudinal position, m.
        x: f64,
        /// The track's lead axle.
        lead_axle: usize,
        /// The lead axle's longitudinal position, m.
        lead_x: f64,
    },
    /// A road class name that is not one of Table 1's (`A`..`H`, any case).
    #[error("unknown road class `{name}` (use A, B, C, D, E, F, G or H)")]
    UnknownRoadClass {
        /// The name given.
        name: String,
    },
    /// A field of a [`crate::RoadSpec`] is invalid. `field` is the field's name inside the
    /// road table (`"speed"`, `"gr"`, …); the message shows it as `road.<field>`.
    #[error("invalid `road.{field}`: {reason}")]
    InvalidRoad {
        /// The field's name (`"gr"`, `"cutoff"`, `"speed"`, `"pade_order"`, `"class"`,
        /// `"model"`).
        field: &'static str,
        /// Why it was rejected (includes the value).
        reason: String,
    },
    /// A road spectrum or its fit options are invalid (the reason names the field).
    #[error("invalid road spectrum: {reason}")]
    InvalidSpectrum {
        /// Why it was rejected (names the field and value).
        reason: String,
    },
    /// A bad row of a road profile file.
    #[error("{file}:{line}: column {column}: {reason}")]
    ProfileRow {
        /// The file (as given).
        file: String,
        /// Line number, 1-based.
        line: usize,
        /// Column number, 1-based.
        column: usize,
        /// What is wrong.
        reason: String,
    },
    /// A road profile that cannot be read or analysed as a whole (unreadable file, too short,
    /// no data).
    #[error("{file}: {reason}")]
    Profile {
        /// The file (as given), or `"profile"` for data not from a file.
        file: String,
        /// What is wrong.
        reason: String,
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
