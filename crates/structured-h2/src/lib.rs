//! # structured-h2
//!
//! Structured static-output-feedback H2 optimization (section 3 of Zuo & Nayfeh 2003): minimize
//! `J(θ) = trace(B1ᵀ K B1)` over gains `u = F(θ) y` of a prescribed structure.
//!
//! SKELETON: the gain-structure seam only; the issue "structured-h2" adds the cost, gradient
//! and optimizer.
#![deny(missing_docs)]

pub mod evaluator;
pub mod multi;
pub mod optimizer;
pub mod start;
pub mod structure;

pub use evaluator::{Evaluator, H2Report, Objective};
pub use multi::MultiModel;
pub use optimizer::{
    optimize, optimize_with_observer, IterationInfo, Outcome, Settings, Termination,
};
pub use start::{find_stabilizing_start, StabilizingStart, StartSearch};
pub use structure::{
    FullStaticOutputFeedback, GainStructure, LinearStructure, Parameter, Transform,
};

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
    #[error("the starting parameters do not stabilize the closed loop: spectral abscissa {abscissa:e} >= 0 (try `find_stabilizing_start`)")]
    NotStabilizing {
        /// Largest real part of the closed-loop eigenvalues at the start.
        abscissa: f64,
    },
    /// The start search ([`find_stabilizing_start`]) found no stabilizing parameters.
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
