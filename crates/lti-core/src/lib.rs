//! # lti-core
//!
//! Continuous-time linear time-invariant systems with no vehicle in them: state space, a real
//! Schur factorization you can reuse, Lyapunov equations on it, Gramians and H2 norms, the
//! partitioned generalized plant and its static-feedback closed loop.
//!
//! Matrices are [`nalgebra::DMatrix<f64>`] throughout the public API.
//!
//! ```
//! use lti_core::{h2_norm, StateSpace};
//! use nalgebra::dmatrix;
//! // G(s) = 1/(s + 2): ‖G‖₂ = 1/√(2·2) = 0.5
//! let g = StateSpace::strictly_proper(dmatrix![-2.0], dmatrix![1.0], dmatrix![1.0])?;
//! assert!((h2_norm(&g)? - 0.5).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod check;
pub mod error;
pub mod h2;
pub mod lyapunov;
pub mod plant;
pub mod schur;
pub mod statespace;

pub use error::{LtiError, Result};
pub use h2::{controllability_gramian, h2_norm, observability_gramian};
pub use lyapunov::{solve_lyapunov, solve_lyapunov_adjoint, LyapunovWorkspace};
pub use plant::GeneralizedPlant;
pub use schur::{RealSchur, SchurOptions};
pub use statespace::StateSpace;

pub use nalgebra;
pub use num_complex::Complex64;
