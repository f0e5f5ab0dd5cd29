//! Gramians and the H2 norm of a [`StateSpace`] (Theorem 1 of Zuo & Nayfeh, eqs. 19-21).
//!
//! Every function here factors `A` with balancing ([`RealSchur::new_balanced`]): a state
//! scaling changes neither the norm nor (up to the scaling) the Gramians, but without balancing
//! a realization with entries spanning 1e-8..1e8 loses digits — measured in
//! `tests/it/robustness.rs`: `‖H‖₂²` relative error 7e-8 (n = 4) and 3e-4 (n = 12) unbalanced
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
/// iteration cap, singular Lyapunov equation, a norm that does not fit in f64:
/// [`crate::LtiError::NonFinite`]). A static gain with `D = 0` has norm `0`.
///
/// `B` and `C` enter the computation scaled by powers of two to a largest entry near 1, and
/// the scale is applied to the result (the norm is linear in each), so `B Bᵀ` and `C P Cᵀ`
/// neither overflow nor underflow on the way: the norm of a system with `|B| ~ 1e-200` or
/// `|C| ~ 1e300` comes out right as long as the norm itself is a normal f64.
///
/// ```
/// use lti_core::{h2_norm, StateSpace};
/// use nalgebra::dmatrix;
/// let unstable = StateSpace::strictly_proper(dmatrix![1.0], dmatrix![1.0], dmatrix![1.0])?;
/// assert_eq!(h2_norm(&unstable)?, f64::INFINITY);
/// // 1e-200 / (s + 2): ‖H‖₂ = 1e-200 / √4 (B Bᵀ = 1e-400 would underflow to 0 unscaled).
/// let tiny = StateSpace::strictly_proper(dmatrix![-2.0], dmatrix![1e-200], dmatrix![1.0])?;
/// assert!((h2_norm(&tiny)? / 0.5e-200 - 1.0).abs() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn h2_norm(sys: &StateSpace) -> Result<f64> {
    match scaled_output_covariance(sys)? {
        Scaled::Feedthrough { .. } | Scaled::Unstable { .. } => Ok(f64::INFINITY),
        Scaled::Value { y, exp } => finite_or_err(
            ldexp(trace_nonneg(&y).sqrt(), exp),
            "‖H‖₂ (H2 norm overflows f64)",
        ),
    }
}

/// The squared H2 norm `‖H‖₂² = trace(C P Cᵀ)` (eq. 19), the quantity the paper minimizes
/// (the sum of the output variances under unit-intensity white noise).
///
/// Same conventions and scaling as [`h2_norm`]: `Ok(f64::INFINITY)` when `A` is unstable or
/// `D ≠ 0`; [`crate::LtiError::NonFinite`] when `‖H‖₂²` does not fit in f64 (a norm above
/// about 1.3e154, which [`h2_norm`] still returns). Tiny negative values from rounding are
/// clipped to `0`.
pub fn h2_norm_squared(sys: &StateSpace) -> Result<f64> {
    match scaled_output_covariance(sys)? {
        Scaled::Feedthrough { .. } | Scaled::Unstable { .. } => Ok(f64::INFINITY),
        Scaled::Value { y, exp } => finite_or_err(
            ldexp(trace_nonneg(&y), 2 * exp),
            "trace(C P Cᵀ) (H2 norm squared overflows f64)",
        ),
    }
}

/// The steady-state output covariance `E[y yᵀ] = C P Cᵀ` under unit-intensity white noise at
/// the input (`P` the controllability Gramian, eq. 20). Its diagonal holds the per-output
/// variances (mean squares); its trace is [`h2_norm_squared`]. Symmetrized exactly. Computed
/// with the scaling of [`h2_norm`].
///
/// Errors: [`crate::LtiError::NotStable`] when `A` is not stable; [`crate::LtiError::NonFinite`]
/// when `C P Cᵀ` overflows f64;
/// [`crate::LtiError::InvalidArgument`] when `D ≠ 0` (white noise through `D` has infinite
/// variance). A static gain with `D = 0` gives the zero matrix.
pub fn output_covariance(sys: &StateSpace) -> Result<DMatrix<f64>> {
    match scaled_output_covariance(sys)? {
        Scaled::Feedthrough { entry } => Err(crate::LtiError::InvalidArgument {
            what: "D",
            reason: format!(
                "output covariance is infinite with a nonzero feedthrough (found D entry {entry})"
            ),
        }),
        Scaled::Unstable { abscissa } => Err(crate::LtiError::NotStable {
            what: "A",
            abscissa,
        }),
        Scaled::Value { y, exp } => {
            let y = y.map(|v| ldexp(v, 2 * exp));
            check::finite("C P Cᵀ (output covariance overflows f64)", &y)?;
            Ok(y)
        }
    }
}

/// `C P Cᵀ` as `2^(2 exp) · y`, or why it is infinite.
enum Scaled {
    /// `D ≠ 0` (its first nonzero entry).
    Feedthrough { entry: f64 },
    /// `A` is not stable (its spectral abscissa).
    Unstable { abscissa: f64 },
    /// Finite: `C P Cᵀ = 2^(2 exp) · y`.
    Value { y: DMatrix<f64>, exp: i32 },
}

/// `C P Cᵀ = 2^(2 exp) · C' P' C'ᵀ` with `B' = 2^eb B`, `C' = 2^ec C` (largest entries in
/// `[0.5, 1)`), `A P' + P' Aᵀ + B' B'ᵀ = 0` and `exp = −(eb + ec)`; `y` symmetrized exactly.
fn scaled_output_covariance(sys: &StateSpace) -> Result<Scaled> {
    if let Some(&entry) = sys.d().iter().find(|&&v| v != 0.0) {
        return Ok(Scaled::Feedthrough { entry });
    }
    let p_out = sys.n_outputs();
    if sys.n_states() == 0 {
        return Ok(Scaled::Value {
            y: DMatrix::zeros(p_out, p_out),
            exp: 0,
        });
    }
    let schur = RealSchur::new_balanced(sys.a())?;
    if !schur.is_stable() {
        return Ok(Scaled::Unstable {
            abscissa: schur.spectral_abscissa(),
        });
    }
    let (eb, ec) = (unit_exponent(sys.b()), unit_exponent(sys.c()));
    let b = sys.b().map(|v| ldexp(v, eb));
    let c = sys.c().map(|v| ldexp(v, ec));
    let p = schur.solve_lyapunov(&(&b * b.transpose()))?;
    let y = &c * p * c.transpose();
    check::finite("C P Cᵀ (H2 norm overflows f64)", &y)?;
    Ok(Scaled::Value {
        y: (&y + y.transpose()) * 0.5,
        exp: -(eb + ec),
    })
}

/// The power of two `e` with `2^e · max|m_ij|` in `[0.5, 1)` (`0` for a zero matrix).
fn unit_exponent(m: &DMatrix<f64>) -> i32 {
    let amax = m.amax();
    if amax == 0.0 || !amax.is_finite() {
        0
    } else {
        -(amax.log2().floor() as i32) - 1
    }
}

/// `x · 2^e`, exact unless the result over- or underflows (in steps that stay representable,
/// since `2^e` alone may not be).
fn ldexp(mut x: f64, mut e: i32) -> f64 {
    const STEP: i32 = 1000;
    while e > STEP {
        x *= 2f64.powi(STEP);
        e -= STEP;
    }
    while e < -STEP {
        x *= 2f64.powi(-STEP);
        e += STEP;
    }
    x * 2f64.powi(e)
}

/// `max(0, trace(y))`: tiny negative values from rounding clipped.
fn trace_nonneg(y: &DMatrix<f64>) -> f64 {
    y.trace().max(0.0)
}

fn finite_or_err(v: f64, what: &'static str) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(crate::LtiError::NonFinite {
            what,
            row: 0,
            col: 0,
            value: v,
        })
    }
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
