//! Errors of `structured-h2`: one enum, [`H2Error`], naming what was wrong and where.

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum H2Error {
    /// A gain-structure definition or argument is inconsistent.
    #[error("invalid structure: {0}")]
    InvalidStructure(String),
    /// A parameter vector has the wrong length or non-finite entries.
    #[error("invalid parameter vector: {0}")]
    InvalidParameters(String),
    /// A parameter vector (or gradient buffer) has the wrong length.
    #[error("expected {expected} parameters, got {got}")]
    ParameterCount {
        /// Number of parameters of the structure.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A parameter is NaN or infinite.
    #[error("parameter {index} (`{name}`) is {value}")]
    NonFiniteParameter {
        /// Index of the parameter.
        index: usize,
        /// Its name.
        name: String,
        /// The offending value.
        value: f64,
    },
    /// The gain structure has no free parameters: nothing to evaluate or optimize.
    #[error("the gain structure has no free parameters")]
    EmptyStructure,
    /// Dimensions of a structure, plant or matrix argument do not fit together.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which object or relation.
        what: &'static str,
        /// Expected shape, as text.
        expected: String,
        /// Shape found.
        got: String,
    },
    /// The plant has a feature this crate does not handle (e.g. `D22 ≠ 0`).
    #[error("unsupported plant: {0}")]
    UnsupportedPlant(String),
    /// The starting point does not stabilize the closed loop (`Ac` not Hurwitz).
    #[error("the starting parameters do not stabilize the closed loop: spectral abscissa {abscissa:e} is not safely below 0 (unstable or marginal; set `Settings::find_stabilizing_start` or call `find_stabilizing_start`)")]
    NotStabilizing {
        /// Largest real part of the closed-loop eigenvalues at the start.
        abscissa: f64,
    },
    /// The cost is `+∞` at the start of the bare BFGS loop ([`crate::optimizer::bfgs`]).
    #[error("the cost is infinite at the start point: the closed loop is not stable by the numerical margin, or it has a white-noise feedthrough D11 + D12 F D21 ≠ 0 (the driver `structured_h2::optimize` checks stability first and can search a stabilizing start)")]
    InfiniteStartCost,
    /// The start search ([`crate::find_stabilizing_start`]) found no stabilizing parameters.
    #[error("no stabilizing parameters found in {evaluations} evaluations: best spectral abscissa {best_abscissa:e}")]
    NoStabilizingStart {
        /// Smallest spectral abscissa found.
        best_abscissa: f64,
        /// Evaluations spent.
        evaluations: usize,
    },
    /// A settings field is out of range.
    #[error("invalid setting `{field}`: {reason}")]
    InvalidSettings {
        /// The field.
        field: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// Models of a multi-model objective do not fit together, or a weight is invalid.
    #[error("multi-model objective, model {index}: {reason}")]
    InvalidModel {
        /// Index of the offending model.
        index: usize,
        /// Why it was rejected.
        reason: String,
    },
    /// An error from `lti-core`.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
}

/// `Result` with [`H2Error`].
pub type Result<T, E = H2Error> = std::result::Result<T, E>;
