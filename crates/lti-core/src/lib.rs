//! # lti-core
//!
//! Continuous-time linear time-invariant (LTI) systems with no vehicle in them: state space,
//! a real Schur factorization you can reuse, Lyapunov equations on it, Gramians and H2 norms,
//! the algebraic Riccati equation and the LQR gain, frequency responses, interconnections, and
//! the partitioned generalized plant with its static-feedback closed loop.
//!
//! ## Scope
//! - [`StateSpace`]: `ẋ = A x + B u`, `y = C x + D u`, validated on construction (shapes,
//!   finiteness), with poles, stability, `H(s)` and DC gain.
//! - [`RealSchur`] (`A = U T Uᵀ`) and the Lyapunov solvers on it ([`lyapunov`]): one
//!   factorization of `A` serves both `A P + P Aᵀ + Q = 0` and `Aᵀ K + K A + R = 0`.
//! - [`h2`]: Gramians, [`h2_norm`], [`h2_norm_squared`], [`output_covariance`].
//! - [`riccati`]: [`care`], [`care_with_cross`], [`care_with_options`], [`lqr`] (matrix sign
//!   function of the Hamiltonian, refined by Newton–Kleinman on the Lyapunov solver).
//! - [`freq`]: [`freqresp`], [`sigma`], [`singular_values`], [`magnitude`], [`logspace`].
//! - [`interconnect`]: [`series`], [`parallel`], [`append`], [`feedback`].
//! - [`discrete`]: [`expm`] (scaling and squaring, Higham 2005) and [`discretize`] (exact
//!   sampling of a white-noise-driven system by Van Loan's method) for time-domain simulation.
//! - [`kernels`]: allocation-free small dense products into caller-owned output
//!   ([`kernels::gemm_into`] and its transposed variants), runtime-dispatched to AVX2/FMA.
//! - [`plant`]: [`GeneralizedPlant`] (eq. 14),
//!   [`close_static`](GeneralizedPlant::close_static) (eq. 16),
//!   [`close_dynamic`](GeneralizedPlant::close_dynamic) (`u = K(s) y`), and the plant
//!   transformations [`with_measurement_noise`](GeneralizedPlant::with_measurement_noise),
//!   [`with_controller_states`](GeneralizedPlant::with_controller_states) (a dynamic
//!   controller as a static gain) and
//!   [`with_full_state_measurement`](GeneralizedPlant::with_full_state_measurement).
//! - [`synthesis`]: the unstructured H2 optima, [`h2_state_feedback`] (full-state LQR gain)
//!   and [`h2_output_feedback`] (the full-order observer-based controller, `h2syn`), with
//!   errors ([`LtiError::SynthesisCondition`]) that name the existence condition that failed.
//!
//! The crate does no I/O and knows nothing about vehicles or road models.
//!
//! ## The math
//! For a stable system `H(s) = C (sI − A)⁻¹ B` (`D = 0`) driven by unit-intensity white noise,
//! Theorem 1 of Zuo & Nayfeh (2003) gives the H2 norm from either Gramian:
//!
//! ```text
//! ‖H‖₂² = trace(C P Cᵀ) = trace(Bᵀ K B)                     (19)
//! A P + P Aᵀ + B Bᵀ = 0    (controllability Gramian P)      (20)
//! Aᵀ K + K A + Cᵀ C = 0    (observability Gramian K)        (21)
//! ```
//!
//! `‖H‖₂` is infinite when `A` is not Hurwitz or `D ≠ 0`; [`h2_norm`] then returns
//! `Ok(f64::INFINITY)` rather than an error, so an optimizer can treat an unstable closed loop
//! as infinite cost. Closing the loop `u = F y` on the generalized plant (eq. 16) gives the
//! system whose H2 norm the structured design minimizes; the LQR solution of [`lqr`] is the
//! unconstrained (full-state-feedback) bound no structured gain can beat.
//!
//! ## One public matrix type
//! Every public function takes and returns [`nalgebra::DMatrix<f64>`] (complex responses:
//! `DMatrix<Complex64>`), re-exported as [`lti_core::nalgebra`](nalgebra) so downstream crates
//! use the same version. Dynamic sizes fit systems assembled at run time (the paper's plants
//! have 4 to 28 states); kernels may use other layouts internally, but no second matrix type
//! leaks into the API.
//!
//! ## Example
//!
//! ```
//! use lti_core::{freqresp, h2_norm, lqr, series, StateSpace};
//! use nalgebra::{dmatrix, DMatrix};
//!
//! // G(s) = 1/(s + 2): ‖G‖₂ = 1/√(2·2) = 0.5
//! let g = StateSpace::strictly_proper(dmatrix![-2.0], dmatrix![1.0], dmatrix![1.0])?;
//! assert!((h2_norm(&g)? - 0.5).abs() < 1e-12);
//!
//! // Two such filters in series: 1/(s + 2)², whose squared H2 norm is 1/(4·2³).
//! let gg = series(&g, &g)?;
//! assert!((h2_norm(&gg)?.powi(2) - 1.0 / 32.0).abs() < 1e-12);
//!
//! // Its frequency response at ω = 2 rad/s: |H| = 1/(4 + 4) = 1/8.
//! let h = freqresp(&gg, &[2.0])?;
//! assert!((h[0][(0, 0)].norm() - 0.125).abs() < 1e-14);
//!
//! // LQR for the double integrator with Q = I, R = 1: K = [1, √3].
//! let (k, _p) = lqr(
//!     &dmatrix![0.0, 1.0; 0.0, 0.0],
//!     &dmatrix![0.0; 1.0],
//!     &DMatrix::identity(2, 2),
//!     &dmatrix![1.0],
//! )?;
//! assert!((k[(0, 1)] - 3f64.sqrt()).abs() < 1e-10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod check;
pub mod discrete;
pub mod error;
pub mod freq;
pub mod h2;
pub mod interconnect;
pub mod kernels;
pub mod lyapunov;
pub mod plant;
pub mod riccati;
pub mod schur;
mod simd;
pub mod statespace;
pub mod synthesis;

pub use discrete::{discretize, discretize_system, expm, psd_factor, Discretized};
pub use error::{LtiError, Result};
pub use freq::{
    freqresp, logspace, magnitude, max_singular_value, sigma, singular_values, FrequencyResponse,
};
pub use h2::{
    controllability_gramian, h2_norm, h2_norm_squared, observability_gramian, output_covariance,
};
pub use interconnect::{append, feedback, parallel, series, FeedbackSign};
pub use lyapunov::{solve_lyapunov, solve_lyapunov_adjoint, LyapunovWorkspace};
pub use plant::GeneralizedPlant;
pub use riccati::{care, care_with_cross, care_with_options, lqr, CareOptions, CareSolution};
pub use schur::{balancing_diagonal, RealSchur, SchurOptions};
pub use statespace::StateSpace;
pub use synthesis::{h2_output_feedback, h2_state_feedback, OutputFeedbackH2, StateFeedbackH2};

pub use nalgebra;
pub use num_complex::Complex64;

// The README example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
