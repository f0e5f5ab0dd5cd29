//! Gramians and the H2 norm of a [`StateSpace`] (Theorem 1 of Zuo & Nayfeh, eqs. 19-21).
//!
//! Every function here factors `A` with balancing ([`RealSchur::new_balanced`]): a state
//! scaling changes neither the norm nor (up to the scaling) the Gramians, but without balancing
//! a realization with entries spanning 1e-8..1e8 loses digits — measured in
//! `tests/robustness.rs`: `‖H‖₂²` relative error 7e-8 (n = 4) and 3e-4 (n = 12) unbalanced
//! against 5e-16 and 2e-15 balanced. Balancing is an exact power-of-two diagonal similarity
//! costing O(n²) per sweep.

use crate::check;
use crate::error::Result;
use crate::schur::RealSchur;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;

/// Controllability Gramian `P`: `A P + P Aᵀ + B Bᵀ = 0` (eq. 20). `A` must be stable.
pub fn controllability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    if sys.n_states() == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let schur = stable_schur(sys)?;
    schur.solve_lyapunov(&(sys.b() * sys.b().transpose()))
}

/// Observability Gramian `K`: `Aᵀ K + K A + Cᵀ C = 0` (eq. 21). `A` must be stable.
pub fn observability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    if sys.n_states() == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let schur = stable_schur(sys)?;
    schur.solve_lyapunov_adjoint(&(sys.c().transpose() * sys.c()))
}

/// The H2 norm `‖H‖₂ = √trace(C P Cᵀ)` (eq. 19, with `P` from eq. 20).
///
/// Returns `Ok(f64::INFINITY)` when `A` is not stable (spectral abscissa ≥ 0) or `D ≠ 0`
/// (Theorem 1: the norm is infinite); errors are reserved for numerical breakdown (Schur
/// iteration cap, singular Lyapunov equation, a Gramian or `C P Cᵀ` overflowing f64:
/// [`crate::LtiError::NonFinite`]). A static gain with `D = 0` has norm `0`.
///
/// ```
/// use lti_core::{h2_norm, StateSpace};
/// use nalgebra::dmatrix;
/// let unstable = StateSpace::strictly_proper(dmatrix![1.0], dmatrix![1.0], dmatrix![1.0])?;
/// assert_eq!(h2_norm(&unstable)?, f64::INFINITY);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn h2_norm(sys: &StateSpace) -> Result<f64> {
    Ok(h2_norm_squared(sys)?.sqrt())
}

/// The squared H2 norm `‖H‖₂² = trace(C P Cᵀ)` (eq. 19), the quantity the paper minimizes
/// (the sum of the output variances under unit-intensity white noise).
///
/// Same conventions as [`h2_norm`]: `Ok(f64::INFINITY)` when `A` is unstable or `D ≠ 0`.
/// Tiny negative values from rounding are clipped to `0`.
pub fn h2_norm_squared(sys: &StateSpace) -> Result<f64> {
    if sys.d().iter().any(|&v| v != 0.0) {
        return Ok(f64::INFINITY);
    }
    if sys.n_states() == 0 {
        return Ok(0.0);
    }
    let schur = RealSchur::new_balanced(sys.a())?;
    if !schur.is_stable() {
        return Ok(f64::INFINITY);
    }
    let p = schur.solve_lyapunov(&(sys.b() * sys.b().transpose()))?;
    let y = sys.c() * p * sys.c().transpose();
    // With entries near f64::MAX the product overflows (∞, or ∞ − ∞ = NaN, which `max(0.0)`
    // would silently turn into 0): an error, not a number.
    check::finite("C P Cᵀ (H2 norm overflows f64)", &y)?;
    let j = y.trace();
    if !j.is_finite() {
        return Err(crate::LtiError::NonFinite {
            what: "trace(C P Cᵀ) (H2 norm overflows f64)",
            row: 0,
            col: 0,
            value: j,
        });
    }
    Ok(j.max(0.0))
}

/// The steady-state output covariance `E[y yᵀ] = C P Cᵀ` under unit-intensity white noise at
/// the input (`P` the controllability Gramian, eq. 20). Its diagonal holds the per-output
/// variances (mean squares); its trace is [`h2_norm_squared`]. Symmetrized exactly.
///
/// Errors: [`crate::LtiError::NotStable`] when `A` is not stable; [`crate::LtiError::NonFinite`]
/// when `C P Cᵀ` overflows f64;
/// [`crate::LtiError::InvalidArgument`] when `D ≠ 0` (white noise through `D` has infinite
/// variance). A static gain with `D = 0` gives the zero matrix.
pub fn output_covariance(sys: &StateSpace) -> Result<DMatrix<f64>> {
    if let Some(v) = sys.d().iter().find(|&&v| v != 0.0) {
        return Err(crate::LtiError::InvalidArgument {
            what: "D",
            reason: format!(
                "output covariance is infinite with a nonzero feedthrough (found D entry {v})"
            ),
        });
    }
    let p_out = sys.n_outputs();
    if sys.n_states() == 0 {
        return Ok(DMatrix::zeros(p_out, p_out));
    }
    let p = controllability_gramian(sys)?;
    let y = sys.c() * p * sys.c().transpose();
    check::finite("C P Cᵀ (output covariance overflows f64)", &y)?;
    Ok((&y + y.transpose()) * 0.5)
}

fn stable_schur(sys: &StateSpace) -> Result<RealSchur> {
    let schur = RealSchur::new_balanced(sys.a())?;
    if !schur.is_stable() {
        return Err(crate::LtiError::NotStable {
            what: "A",
            abscissa: schur.spectral_abscissa(),
        });
    }
    Ok(schur)
}
