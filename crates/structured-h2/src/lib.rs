//! # structured-h2
//!
//! Structured static-output-feedback H2 optimization (section 3 of Zuo & Nayfeh 2003): minimize
//! `J(θ) = trace(B1ᵀ K B1)` over gains `u = F(θ) y` of a prescribed structure.
//!
//! SKELETON: the gain-structure seam only; the issue "structured-h2" adds the cost, gradient
//! and optimizer.
#![deny(missing_docs)]

pub mod structure;

pub use structure::{GainStructure, LinearStructure, Parameter, Transform};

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
    /// An error from `lti-core`.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
}

/// `Result` with [`H2Error`].
pub type Result<T, E = H2Error> = std::result::Result<T, E>;
