//! # structured-h2
//!
//! Structured static-output-feedback H2 optimization (section 3 of Zuo & Nayfeh 2003), written
//! generically: any [`GainStructure`] can be plugged in and any
//! [`lti_core::GeneralizedPlant`] optimized. Depends on `lti-core` only; knows nothing of
//! vehicles.
//!
//! ## Scope
//! - [`Evaluator`]: `J(θ) = ‖H_zw‖₂²` and `∂J/∂θ` for one plant, with owned workspaces (no
//!   allocation per evaluation); [`Evaluator::report`] (J, ‖H‖₂, per-output RMS) and
//!   [`Evaluator::output_rms`] for extra physical outputs `z_p = Cp x + Dp u`; a badly scaled
//!   plant is balanced once per plant ([`Balancing`]) and every report says how far its cost
//!   can be trusted ([`Conditioning`]).
//! - Structures: [`LinearStructure`] (`F = F0 + Σ g_i(θ_i) E_i`: decentralized, tied, signed,
//!   with [`Transform`]s) and [`FullStaticOutputFeedback`] (state feedback when `C2 = I`).
//! - [`optimize`]: the driver every front end calls ([`driver`]: zero-start lift, start check
//!   and stabilizing-start search, stall restarts) around [`optimizer::bfgs`], a dense BFGS
//!   with a Wolfe line search that treats destabilizing steps as `J = +∞`; [`Settings`],
//!   [`Outcome`], [`Termination`], an observer per iteration.
//! - [`stability`]: the one stability rule ([`Stability`]) used by the cost, the start checks
//!   and every report.
//! - [`MultiModel`]: `Σ_k w_k J_k(θ)` over several plants sharing one structure.
//! - [`constrained`]: `minimize J s.t. σ_i ≤ b_i` on RMS values of extra outputs, by an
//!   augmented Lagrangian over the driver ([`optimize_constrained`]), with multipliers, the
//!   active set and a clear infeasible termination; variance gradients from one extra adjoint
//!   solve on the cost's Schur factorization ([`Evaluator::weighted_output_variance_gradient`]).
//!   [`active_bounds`] names the parameters sitting on a bound of their transform.
//! - [`find_stabilizing_start`]: a stabilizing `θ` by minimizing the spectral abscissa.
//! - Seams: [`Objective`] (cost, cost + gradient: what BFGS sees), [`ClosedLoopStability`]
//!   (what the start search sees), [`Problem`] (both and the structure: what the driver sees).
//!
//! ## The math (equation numbers of the paper)
//! Plant (eq. 14) `ẋ = A x + B1 w + B2 u, z = C1 x + D12 u, y = C2 x` (this crate also accepts
//! `D11`, `D21` and `D22`) and gain `u = F(θ) y`. With `D22 ≠ 0` (an inerter fed back on a
//! relative acceleration) the loop is algebraic: `u = Φ (C2 x + D21 w)` with
//! `Φ = (I − F D22)⁻¹ F`, well posed where `I − F D22` is invertible (`J = +∞` elsewhere); all
//! below holds with `Φ` for `F`, and `∂J/∂F = Pᵀ (∂J/∂Φ) Qᵀ` with `P = (I − F D22)⁻¹`,
//! `Q = (I − D22 F)⁻¹`. Closed loop (eq. 16):
//! `Ac = A + B2 F C2`, `Bc = B1 + B2 F D21`, `Cc = C1 + D12 F C2`, `Dc = D11 + D12 F D21`.
//!
//! - Cost (eqs. 19, 22-23): `J = trace(Bcᵀ K Bc) = trace(Cc L Ccᵀ)` with
//!   `Acᵀ K + K Ac + Ccᵀ Cc = 0` (eq. 22) and `Ac L + L Acᵀ + Bc Bcᵀ = 0` (eq. 27, `L` is the
//!   Lagrange multiplier of eq. 24 and the controllability Gramian). `J = +∞` when `Ac` is not
//!   Hurwitz or `Dc ≠ 0` (Theorem 1) — never NaN.
//! - Gradient (eq. 25): `∂J/∂F = 2 (D12ᵀ D12 F C2 + D12ᵀ C1 + B2ᵀ K) L C2ᵀ`, plus
//!   `2 B2ᵀ K Bc D21ᵀ` when `D21 ≠ 0`. The factor 2 is confirmed by finite differences (tests).
//! - Chain rule (eqs. 28-31): tied entries add up, `∂J/∂θ_i = g_i'(θ_i) Σ_(r,c,a)∈E_i a (∂J/∂F)_rc`;
//!   transforms `θ²` (nonnegative) and eq. (36) `½(r1+r2) + ½(r2−r1) sin(α θ)` (interval).
//! - One real Schur factorization of `Ac` per evaluation serves the stability test and both
//!   Lyapunov equations; a cost-only evaluation solves only the one for `L`.
//!
//! ## Scaling and stopping rules
//! BFGS runs in `ξ_i = θ_i / s_i` with `s_i = |θ0_i|` (zeros get the median of the nonzero
//! `|θ0_j|`), so parameters of 1e3-1e5 start at `|ξ| = 1`. Default stop: `max_i |∂J/∂ξ_i| ≤ 1e-8 · max(1, |J|)` (scale-aware; the
//! true stationary point). The paper's rule — every `|∂J/∂θ_i| < 1e-4` in physical units — is
//! available as [`Settings::paper`] ([`Termination::PaperGradientTolerance`]); it is loose for
//! stiffnesses in N/m. Relative-decrease, step, iteration, evaluation and time limits end the
//! run with their own [`Termination`]; see [`optimizer`] for the details.
//!
//! ## Example
//! A quarter car (states `[zs − zu, vs, zu − zr, vu]`, road velocity `w`) whose spring and
//! damper are the feedback `u = k d + c ḋ` on the deflection `d = zu − zs`:
//!
//! ```
//! use lti_core::{nalgebra::dmatrix, GeneralizedPlant};
//! use structured_h2::{optimize, Evaluator, LinearStructure, Settings, Termination, Transform};
//!
//! let (ms, mu, kt) = (250.0, 40.0, 1.6e5);
//! let plant = GeneralizedPlant::from_eq14(
//!     dmatrix![0.0, 1.0, 0.0, -1.0; 0.0, 0.0, 0.0, 0.0; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -kt / mu, 0.0],
//!     dmatrix![0.0; 0.0; -1.0; 0.0],                       // B1: road velocity
//!     dmatrix![0.0; 1.0 / ms; 0.0; -1.0 / mu],              // B2: suspension force
//!     dmatrix![0.0, 0.0, 0.0, 0.0; 30.0, 0.0, 0.0, 0.0; 0.0, 0.0, 1e-3 * kt, 0.0],
//!     dmatrix![1.0 / ms; 0.0; 0.0],                         // z1 = body acceleration
//!     dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, -1.0, 0.0, 1.0],   // y = [d; ḋ]
//! )?;
//! let mut structure = LinearStructure::new(1, 2);
//! structure.add("k", Transform::Square, vec![(0, 0, 1.0)])?; // k = θ0² ≥ 0
//! structure.add("c", Transform::Square, vec![(0, 1, 1.0)])?;
//! let theta0 = structure.theta_from_values(&[2.0e4, 1.5e3])?;
//!
//! let mut ev = Evaluator::new(&plant, &structure)?;
//! let out = optimize(&mut ev, &theta0, &Settings::default())?;
//! assert_eq!(out.termination, Termination::GradientTolerance);
//! assert!(out.cost < ev.cost(&theta0)?);
//! let report = ev.report(&out.theta)?;
//! assert!((report.h2_norm - out.cost.sqrt()).abs() < 1e-12 * report.h2_norm);
//! let values = structure.values(&out.theta); // θ mapped through the structure
//! println!("k = {:.1} N/m, c = {:.1} N s/m, ‖H‖₂ = {:.4}", values[0], values[1], report.h2_norm);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod constrained;
pub mod driver;
pub mod error;
pub mod evaluator;
pub mod kkt;
pub mod monomial;
pub mod multi;
pub mod optimizer;
#[cfg(feature = "serde")]
mod settings_serde;
pub mod stability;
pub mod start;
pub mod structure;

pub use constrained::{
    active_bounds, optimize_constrained, optimize_constrained_with_observer, output_cost_plant,
    ActiveBound, BoundSide, ConstrainedOutcome, ConstrainedProblem, ConstrainedSettings,
    ConstrainedTermination, ConstraintValue, RmsConstraint,
};
pub use driver::{optimize, optimize_with_observer, Problem};
pub use error::{H2Error, Result};
pub use evaluator::{
    Balancing, Conditioning, Evaluator, H2Report, Objective, StateScaling, BALANCING_THRESHOLD,
    FEEDTHROUGH_ROUNDOFF, ILL_POSED_MARGIN,
};
pub use kkt::Stationarity;
pub use monomial::{MonomialParameter, MonomialStructure, MonomialTerm};
pub use multi::MultiModel;
pub use optimizer::{bfgs, Interrupt, IterationInfo, Outcome, Scaling, Settings, Termination};
pub use stability::{ClosedLoopStability, Stability, NUMERICAL_MARGIN};
pub use start::{find_stabilizing_start, StabilizingStart, StartSearch};
pub use structure::{
    FullStaticOutputFeedback, GainStructure, LinearStructure, Parameter, Transform,
};

// The README example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
