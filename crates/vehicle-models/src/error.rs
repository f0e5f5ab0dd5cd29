//! The error type of `vehicle-models`.

/// Everything that can go wrong when describing a vehicle or assembling its plant. Each variant
/// names the field or quantity at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    /// A field of a description or of an option struct is invalid. `field` is a path such as
    /// `corners[2] (rl).tyre_stiffness` or `road.speed`.
    #[error("invalid `{field}`: {reason}")]
    InvalidField {
        /// Path of the offending field.
        field: String,
        /// Why it was rejected (includes the value).
        reason: String,
    },
    /// A preset name that does not exist.
    #[error("unknown vehicle preset `{name}`; valid presets: {valid}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// Comma-separated list of valid names.
        valid: String,
    },
    /// A TOML or JSON text could not be parsed into a description.
    #[error("cannot parse {format} vehicle description: {message}")]
    Parse {
        /// `"TOML"` or `"JSON"`.
        format: &'static str,
        /// The parser's message (with line/column and field where available).
        message: String,
    },
    /// A model implementation produced inconsistent matrices.
    #[error("inconsistent vehicle model `{model}`: {reason}")]
    InconsistentModel {
        /// Model name.
        model: String,
        /// What is inconsistent (which matrix, expected and actual dimension).
        reason: String,
    },
    /// The closed loop is not asymptotically stable; RMS values are infinite.
    #[error("closed loop is not stable (spectral abscissa {abscissa:e}): RMS values are infinite")]
    Unstable {
        /// Largest real part of the closed-loop eigenvalues.
        abscissa: f64,
    },
    /// An error from a shaping filter.
    #[error(transparent)]
    Filter(#[from] shaping_filters::FilterError),
    /// An error from `lti-core`.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
    /// An error from `structured-h2`.
    #[error(transparent)]
    Structure(#[from] structured_h2::H2Error),
}

/// `Result` with [`VehicleError`].
pub type Result<T, E = VehicleError> = std::result::Result<T, E>;

pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> VehicleError {
    VehicleError::InvalidField {
        field: field.into(),
        reason: reason.into(),
    }
}
