//! Unstructured H2 synthesis on a [`GeneralizedPlant`]: the optimal full-state feedback (LQR)
//! and the optimal full-order output feedback (the observer-based controller of `h2syn`).
//!
//! Both are the lower bounds a structured design (a static output feedback `u = F y` with a
//! prescribed sparsity, eq. 16) cannot beat: every structured gain is a (poor) dynamic
//! controller, and the full-order optimum is the best of them all; with the whole state
//! measured the full-state gain is the best.
//!
//! # Formulas
//! Zhou, Doyle & Glover, "Robust and Optimal Control" (Prentice Hall 1996), ch. 14 ("H2
//! optimal control"), in the general form with cross terms (no normalization `D12ᵀ D12 = I`,
//! `D12ᵀ C1 = 0`); Doyle, Glover, Khargonekar & Francis, IEEE TAC 34 (1989) for the
//! separation structure. The sign convention of this crate is positive feedback, `u = F y`
//! and `u = K(s) y`; the cost is `J = ‖T_zw‖₂²`.
//!
//! ```text
//! R  = D12ᵀ D12                   (control weight, must be > 0)
//! X  : Aᵀ X + X A − (X B2 + C1ᵀ D12) R⁻¹ (B2ᵀ X + D12ᵀ C1) + C1ᵀ C1 = 0   (stabilizing)
//! F  = −R⁻¹ (B2ᵀ X + D12ᵀ C1)     (u = F x; A + B2 F Hurwitz)
//!
//! V  = D21 D21ᵀ                   (measurement-noise intensity, must be > 0)
//! Y  : A Y + Y Aᵀ − (Y C2ᵀ + B1 D21ᵀ) V⁻¹ (C2 Y + D21 B1ᵀ) + B1 B1ᵀ = 0   (stabilizing)
//! L  = (Y C2ᵀ + B1 D21ᵀ) V⁻¹      (A − L C2 Hurwitz)
//!
//! state feedback:  J_sf = trace(B1ᵀ X B1)
//! output feedback: ẋk = (A + B2 F − L C2 − L D22 F) xk + L y,   u = F xk
//!                  J_of = trace(B1ᵀ X B1) + trace(R F Y Fᵀ)
//!                       = trace(C1 Y C1ᵀ) + trace(V Lᵀ X L)
//! ```
//!
//! The controller is the Kalman filter `ẋk = A xk + B2 u + L (y − C2 xk − D22 u)` with the
//! state-feedback gain on its estimate. `D22` enters only through the filter's prediction of
//! `y`: the loop shift `ỹ = y − D22 u` turns the plant into one with `D22 = 0`, whose
//! controller `(A + B2 F − L C2, L, F, 0)` is closed around `ỹ`; in terms of `y` this gives
//! `A_k − B_k D22 C_k` as the controller state matrix (Safonov, Limebeer & Chiang,
//! Int. J. Control 50 (1989)). `F`, `L`, `X`, `Y` and the cost do not depend on `D22`.
//!
//! The CAREs are solved by [`care_with_cross`] (matrix sign
//! function and Newton–Kleinman); the filter CARE as the control CARE of the dual data
//! `(Aᵀ, C2ᵀ, B1ᵀ, D21ᵀ)`.
//!
//! # Conditions
//! A solution exists and is unique when (Zhou, Doyle & Glover 1996, ch. 14):
//! - `D11 = 0` (otherwise every strictly proper loop has `‖T_zw‖₂ = ∞`);
//! - `D12` has full column rank (every control is weighted in `z`) and, for output feedback,
//!   `D21` full row rank (every measurement is noisy);
//! - `(A, B2)` stabilizable and, for output feedback, `(C2, A)` detectable;
//! - `[A − jωI, B2; C1, D12]` has full column rank for every real `ω`, i.e. the pair
//!   `(A − B2 R⁻¹D12ᵀC1, (I − D12 R⁻¹D12ᵀ) C1)` has no unobservable mode on the imaginary
//!   axis; and dually `(A − B1 D21ᵀV⁻¹C2, B1 (I − D21ᵀV⁻¹D21))` no uncontrollable mode there.
//!
//! A violation is reported as [`LtiError::SynthesisCondition`] with one of the strings of
//! [`condition`]. The rank conditions are checked first; a failed CARE is then diagnosed by
//! a PBH rank test (the smallest singular value of `[A − λI, B2]` at the eigenvalues `λ`
//! with `Re λ ≥ 0`, and of `[Ã − λI; C̃]` at those near the axis) so the error names the
//! condition that failed with its eigenvalue.

use crate::check;
use crate::error::{LtiError, Result};
use crate::plant::GeneralizedPlant;
use crate::riccati::care_with_cross;
use crate::schur::RealSchur;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// The `condition` strings of [`LtiError::SynthesisCondition`], one per existence condition
/// of the H2 synthesis (see the [module documentation](self)).
pub mod condition {
    /// A nonzero `D11` makes the H2 norm of every strictly proper (or state-feedback) loop
    /// infinite.
    pub const D11_ZERO: &str = "D11 = 0";
    /// `D12` must have full column rank: every control needs a control-effort weight in `z`.
    pub const D12_FULL_COLUMN_RANK: &str = "D12 full column rank";
    /// `D21` must have full row rank: every measurement needs measurement noise.
    pub const D21_FULL_ROW_RANK: &str = "D21 full row rank";
    /// Every mode with `Re λ ≥ 0` must be controllable from `u`.
    pub const STABILIZABLE: &str = "(A, B2) stabilizable";
    /// Every mode with `Re λ ≥ 0` must be observable from `y`.
    pub const DETECTABLE: &str = "(C2, A) detectable";
    /// The control Hamiltonian must have no eigenvalue on the imaginary axis.
    pub const CONTROL_AXIS: &str =
        "no unobservable modes of (A − B2 R⁻¹D12ᵀC1, (I − D12 R⁻¹D12ᵀ) C1) on the imaginary axis";
    /// The filter Hamiltonian must have no eigenvalue on the imaginary axis.
    pub const FILTER_AXIS: &str = "no uncontrollable modes of the filter pair \
         (A − B1 D21ᵀV⁻¹C2, B1 (I − D21ᵀV⁻¹D21)) on the imaginary axis";
    /// The computed controller must give a stable closed loop with a finite cost (a numerical
    /// breakdown, not a property of the plant, when the conditions above hold).
    pub const CLOSED_LOOP: &str = "a stable closed loop with finite cost";
}

/// Relative tolerance of the rank tests: a singular value below `RANK_TOL · σ_max` counts as
/// zero (the CARE solver rejects `R` at about the same ratio).
const RANK_TOL: f64 = 1e-8;
/// Relative tolerance of the PBH tests: `σ_min([A − λI, B]) ≤ PBH_TOL · (‖A‖_F + ‖B‖_F)`
/// marks `λ` as an uncontrollable mode.
const PBH_TOL: f64 = 1e-9;
/// A mode with `|Re λ| ≤ AXIS_TOL · max(1, ‖A‖_F)` is on the imaginary axis.
const AXIS_TOL: f64 = 1e-9;

/// The optimal full-state H2 (LQR) design of [`h2_state_feedback`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct StateFeedbackH2 {
    /// `F = −R⁻¹ (B2ᵀ X + D12ᵀ C1)` (`nu x n`); the control is `u = F x`.
    pub gain: DMatrix<f64>,
    /// The stabilizing solution `X = Xᵀ ≥ 0` of the control CARE (`n x n`).
    pub x: DMatrix<f64>,
    /// The optimal `J = ‖T_zw‖₂² = trace(B1ᵀ X B1)`.
    pub cost: f64,
    /// `√cost`.
    pub h2_norm: f64,
    /// Spectral abscissa of `A + B2 F` (negative).
    pub closed_loop_abscissa: f64,
    /// Relative residual of the control CARE ([`crate::CareSolution::residual`]).
    pub residual: f64,
}

/// The optimal full-order H2 design of [`h2_output_feedback`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct OutputFeedbackH2 {
    /// The controller `K(s)` from `y` to `u` (`n` states, strictly proper):
    /// `(A + B2 F − L C2 − L D22 F, L, F, 0)`; the loop is `u = K(s) y`
    /// ([`GeneralizedPlant::close_dynamic`]).
    pub controller: StateSpace,
    /// The state-feedback gain `F = −R⁻¹ (B2ᵀ X + D12ᵀ C1)` (`nu x n`).
    pub state_gain: DMatrix<f64>,
    /// The filter gain `L = (Y C2ᵀ + B1 D21ᵀ) V⁻¹` (`n x ny`).
    pub filter_gain: DMatrix<f64>,
    /// The stabilizing solution of the control CARE (`n x n`).
    pub x: DMatrix<f64>,
    /// The stabilizing solution of the filter CARE (`n x n`; the steady-state covariance of
    /// the estimation error).
    pub y: DMatrix<f64>,
    /// The optimal `J = ‖T_zw‖₂² = trace(B1ᵀ X B1) + trace(R F Y Fᵀ)`.
    pub cost: f64,
    /// `√cost`.
    pub h2_norm: f64,
    /// Spectral abscissa of the closed loop (`2n` states: those of `A + B2 F` and `A − L C2`).
    pub closed_loop_abscissa: f64,
    /// Relative residuals of the (control, filter) CAREs.
    pub residuals: (f64, f64),
}

/// The optimal full-state H2 controller, `u = F x` (the LQR gain for the weights
/// `Q = C1ᵀC1`, `R = D12ᵀD12`, `N = C1ᵀD12`): minimizes `‖T_zw‖₂²` over all stabilizing
/// state feedbacks (Zhou, Doyle & Glover 1996, ch. 14, state-feedback H2 problem).
///
/// ```text
/// Aᵀ X + X A − (X B2 + N) R⁻¹ (B2ᵀ X + Nᵀ) + Q = 0,   F = −R⁻¹ (B2ᵀ X + D12ᵀ C1),
/// J = trace(B1ᵀ X B1)
/// ```
///
/// The measurement blocks `C2`, `D21`, `D22` are not used; the gain is evaluated as a static
/// output feedback on [`GeneralizedPlant::with_full_state_measurement`].
///
/// Errors: the plant's own checks ([`GeneralizedPlant::validate`]); [`LtiError::Empty`]
/// when there is no state or no control; [`LtiError::SynthesisCondition`] with
/// [`condition::D11_ZERO`], [`condition::D12_FULL_COLUMN_RANK`],
/// [`condition::STABILIZABLE`], [`condition::CONTROL_AXIS`] or [`condition::CLOSED_LOOP`];
/// [`LtiError::NoConvergence`] when the CARE residual stays above `1e-8`.
///
/// ```
/// use lti_core::{synthesis::h2_state_feedback, GeneralizedPlant};
/// use nalgebra::dmatrix;
/// // ẋ = x + w + u, z = [x; u]: X = 1 + √2, F = −(1 + √2), J = 1 + √2.
/// let p = GeneralizedPlant::from_eq14(
///     dmatrix![1.0], dmatrix![1.0], dmatrix![1.0],
///     dmatrix![1.0; 0.0], dmatrix![0.0; 1.0], dmatrix![1.0],
/// )?;
/// let sf = h2_state_feedback(&p)?;
/// assert!((sf.gain[(0, 0)] + 1.0 + 2f64.sqrt()).abs() < 1e-12);
/// assert!((sf.cost - (1.0 + 2f64.sqrt())).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn h2_state_feedback(p: &GeneralizedPlant) -> Result<StateFeedbackH2> {
    p.validate()?;
    check::nonempty("A", &p.a)?;
    check::nonempty("B2", &p.b2)?;
    check_d11(p)?;
    let ctrl = riccati(&Side::control(p))?;
    let cost = trace_bt_x_b(&p.b1, &ctrl.x);
    if !cost.is_finite() {
        return Err(closed_loop_error(format!("trace(B1ᵀ X B1) = {cost}")));
    }
    Ok(StateFeedbackH2 {
        gain: ctrl.gain,
        x: ctrl.x,
        cost,
        h2_norm: cost.sqrt(),
        closed_loop_abscissa: ctrl.abscissa,
        residual: ctrl.residual,
    })
}

/// The optimal full-order H2 output-feedback controller `u = K(s) y` (the equivalent of
/// MATLAB's and python-control's `h2syn`): the observer-based controller of the module
/// documentation, which minimizes `‖T_zw‖₂²` over all stabilizing proper controllers of any
/// order (Zhou, Doyle & Glover 1996, ch. 14, output-feedback H2 problem; the separation
/// principle of Doyle, Glover, Khargonekar & Francis 1989).
///
/// ```text
/// K = (A + B2 F − L C2 − L D22 F,  L,  F,  0),
/// J = trace(B1ᵀ X B1) + trace(R F Y Fᵀ)
/// ```
///
/// A plant without measurement noise (`D21` not of full row rank, e.g. eq. 14) can be made
/// regular with [`GeneralizedPlant::with_measurement_noise`].
///
/// Errors: as [`h2_state_feedback`], plus [`LtiError::Empty`] when there is no measurement,
/// and [`LtiError::SynthesisCondition`] with [`condition::D21_FULL_ROW_RANK`],
/// [`condition::DETECTABLE`] or [`condition::FILTER_AXIS`].
///
/// ```
/// use lti_core::{synthesis::h2_output_feedback, GeneralizedPlant};
/// use nalgebra::dmatrix;
/// // ẋ = x + w1 + u, z = [x; u], y = x + w2: X = Y = s = 1 + √2, J = X + R F Y F = s + s³.
/// let p = GeneralizedPlant::new(
///     dmatrix![1.0], dmatrix![1.0, 0.0], dmatrix![1.0],
///     dmatrix![1.0; 0.0], dmatrix![0.0, 0.0; 0.0, 0.0], dmatrix![0.0; 1.0],
///     dmatrix![1.0], dmatrix![0.0, 1.0], dmatrix![0.0],
/// )?;
/// let of = h2_output_feedback(&p)?;
/// let s = 1.0 + 2f64.sqrt();
/// assert!((of.cost - (s + s * s * s)).abs() < 1e-10);
/// let cl = p.close_dynamic(&of.controller)?;
/// assert!((lti_core::h2_norm_squared(&cl)? - of.cost).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn h2_output_feedback(p: &GeneralizedPlant) -> Result<OutputFeedbackH2> {
    p.validate()?;
    check::nonempty("A", &p.a)?;
    check::nonempty("B2", &p.b2)?;
    check::nonempty("C2", &p.c2)?;
    check_d11(p)?;
    let ctrl = riccati(&Side::control(p))?;
    let filt = riccati(&Side::filter(p))?;
    let f = ctrl.gain;
    let l = -filt.gain.transpose();
    let lc2 = &l * &p.c2;
    let mut ak = &p.a + &p.b2 * &f - lc2;
    if !p.d22_is_zero() {
        ak -= &l * (&p.d22 * &f);
    }
    let controller = StateSpace::new(
        ak,
        l.clone(),
        f.clone(),
        DMatrix::zeros(p.n_controls(), p.n_measurements()),
    )
    .map_err(|e| closed_loop_error(format!("the controller is not finite ({e})")))?;
    let r = p.d12.transpose() * &p.d12;
    let cost = trace_bt_x_b(&p.b1, &ctrl.x) + (&r * &f * &filt.x * f.transpose()).trace();
    if !cost.is_finite() {
        return Err(closed_loop_error(format!(
            "trace(B1ᵀ X B1) + trace(R F Y Fᵀ) = {cost}"
        )));
    }
    let cl = p.close_dynamic(&controller)?;
    let abscissa = cl.spectral_abscissa()?;
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(closed_loop_error(format!(
            "the closed loop with the observer-based controller has spectral abscissa \
             {abscissa:e} (A + B2 F: {:e}, A − L C2: {:e})",
            ctrl.abscissa, filt.abscissa
        )));
    }
    Ok(OutputFeedbackH2 {
        controller,
        state_gain: f,
        filter_gain: l,
        x: ctrl.x,
        y: filt.x,
        cost: cost.max(0.0),
        h2_norm: cost.max(0.0).sqrt(),
        closed_loop_abscissa: abscissa,
        residuals: (ctrl.residual, filt.residual),
    })
}

fn closed_loop_error(reason: String) -> LtiError {
    LtiError::SynthesisCondition {
        condition: condition::CLOSED_LOOP,
        reason,
    }
}

fn check_d11(p: &GeneralizedPlant) -> Result<()> {
    if let Some((idx, &v)) = p.d11.iter().enumerate().find(|(_, &v)| v != 0.0) {
        let (i, j) = (idx % p.d11.nrows(), idx / p.d11.nrows());
        return Err(LtiError::SynthesisCondition {
            condition: condition::D11_ZERO,
            reason: format!(
                "D11[({i}, {j})] = {v}: the disturbance reaches z directly, so every strictly \
                 proper or state-feedback loop has an infinite H2 norm; move the direct term \
                 into a state (e.g. a fast first-order filter) or drop it from z"
            ),
        });
    }
    Ok(())
}

/// `trace(Bᵀ X B)`.
fn trace_bt_x_b(b: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    (b.transpose() * x * b).trace()
}

/// One of the two Riccati problems in control form: the control CARE of `(A, B2, C1, D12)`
/// or the filter CARE as the control CARE of the dual `(Aᵀ, C2ᵀ, B1ᵀ, D21ᵀ)`.
struct Side {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    filter: bool,
}

impl Side {
    fn control(p: &GeneralizedPlant) -> Self {
        Self {
            a: p.a.clone(),
            b: p.b2.clone(),
            c: p.c1.clone(),
            d: p.d12.clone(),
            filter: false,
        }
    }

    fn filter(p: &GeneralizedPlant) -> Self {
        Self {
            a: p.a.transpose(),
            b: p.c2.transpose(),
            c: p.b1.transpose(),
            d: p.d21.transpose(),
            filter: true,
        }
    }
}

/// The stabilizing CARE solution of one side, its gain `−R⁻¹ (Bᵀ X + Dᵀ C)` and diagnostics.
struct SideSolution {
    x: DMatrix<f64>,
    gain: DMatrix<f64>,
    abscissa: f64,
    residual: f64,
}

fn riccati(s: &Side) -> Result<SideSolution> {
    check_rank(s)?;
    let q = s.c.transpose() * &s.c;
    let r = s.d.transpose() * &s.d;
    let n = s.c.transpose() * &s.d;
    let r = (&r + r.transpose()) * 0.5;
    let q = (&q + q.transpose()) * 0.5;
    match care_with_cross(&s.a, &s.b, &q, &r, &n) {
        Ok(sol) => Ok(SideSolution {
            gain: -sol.k,
            x: sol.p,
            abscissa: sol.closed_loop_abscissa,
            residual: sol.residual,
        }),
        Err(LtiError::NoStabilizingSolution { reason }) => Err(diagnose(s, &r, &reason)?),
        Err(LtiError::NotPositiveDefinite { what: "R" }) => {
            let (cond, _) = rank_names(s);
            Err(LtiError::SynthesisCondition {
                condition: cond,
                reason: format!(
                    "{} is too close to rank deficient for the Riccati solver (the Cholesky \
                     factor of its Gram matrix has a diagonal ratio below 1e-8); {}",
                    if s.filter { "D21" } else { "D12" },
                    rank_remedy(s.filter)
                ),
            })
        }
        Err(e) => Err(e),
    }
}

fn rank_names(s: &Side) -> (&'static str, &'static str) {
    if s.filter {
        (condition::D21_FULL_ROW_RANK, "row")
    } else {
        (condition::D12_FULL_COLUMN_RANK, "column")
    }
}

fn rank_remedy(filter: bool) -> &'static str {
    if filter {
        "every measurement needs measurement noise (a nonzero row of D21 independent of the \
         others; GeneralizedPlant::with_measurement_noise adds it)"
    } else {
        "every control needs a control-effort weight (a row of z = C1 x + D12 u that weights \
         it, so that D12ᵀ D12 > 0)"
    }
}

/// `D` (the dual's, `D12` or `D21ᵀ`) must have full column rank.
fn check_rank(s: &Side) -> Result<()> {
    let (rows, cols) = s.d.shape();
    let sv = if rows == 0 || cols == 0 {
        Vec::new()
    } else {
        let mut v: Vec<f64> =
            s.d.clone()
                .svd(false, false)
                .singular_values
                .iter()
                .copied()
                .collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    };
    let smax = sv.first().copied().unwrap_or(0.0);
    let rank = sv
        .iter()
        .filter(|&&v| smax > 0.0 && v > RANK_TOL * smax)
        .count();
    if rank == cols {
        return Ok(());
    }
    let (cond, kind) = rank_names(s);
    let (name, shape) = if s.filter {
        ("D21", format!("{cols}x{rows}"))
    } else {
        ("D12", format!("{rows}x{cols}"))
    };
    let smin = if sv.len() < cols {
        0.0
    } else {
        sv.last().copied().unwrap_or(0.0)
    };
    Err(LtiError::SynthesisCondition {
        condition: cond,
        reason: format!(
            "{name} ({shape}) has {kind} rank {rank} < {cols} (smallest singular value {smin:e}, \
             largest {smax:e}, relative tolerance {RANK_TOL:e}); {}",
            rank_remedy(s.filter)
        ),
    })
}

/// The worst mode of a PBH test: the eigenvalue and `σ_min` relative to the data's size.
struct Mode {
    lambda: Complex64,
    rel_sigma: f64,
}

/// The mode among the eigenvalues of `a` selected by `select` at which `[a − λI, b]` is
/// closest to rank deficient (PBH test), or `None` when no eigenvalue is selected.
fn worst_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    select: impl Fn(Complex64) -> bool,
) -> Result<Option<Mode>> {
    let n = a.nrows();
    let scale = (a.norm() + b.norm()).max(f64::MIN_POSITIVE);
    let mut worst: Option<Mode> = None;
    for lambda in RealSchur::new(a)?.eigenvalues() {
        if lambda.im < 0.0 || !select(lambda) {
            continue;
        }
        let mut m = DMatrix::<Complex64>::zeros(n, n + b.ncols());
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] = Complex64::new(a[(i, j)], 0.0);
            }
            m[(j, j)] -= lambda;
        }
        for j in 0..b.ncols() {
            for i in 0..n {
                m[(i, n + j)] = Complex64::new(b[(i, j)], 0.0);
            }
        }
        let smin = m.singular_values().min();
        let rel_sigma = smin / scale;
        if worst.as_ref().is_none_or(|w| rel_sigma < w.rel_sigma) {
            worst = Some(Mode { lambda, rel_sigma });
        }
    }
    Ok(worst)
}

/// Turns a failed CARE of side `s` into the condition that failed: stabilizability
/// (detectability for the filter) by a PBH test on the eigenvalues with `Re λ ≥ 0`, else the
/// imaginary-axis condition on the reduced pair; when neither fails exactly, the nearer one.
fn diagnose(s: &Side, r: &DMatrix<f64>, care_reason: &str) -> Result<LtiError> {
    let axis = AXIS_TOL * s.a.norm().max(1.0);
    let stab = worst_mode(&s.a, &s.b, |l| l.re >= -axis)?;
    // Reduced pair: Ã = A − B R⁻¹ Dᵀ C, C̃ = (I − D R⁻¹ Dᵀ) C; unobservable modes of (Ã, C̃)
    // are uncontrollable modes of (Ãᵀ, C̃ᵀ).
    let rinv = r
        .clone()
        .cholesky()
        .ok_or(LtiError::NotPositiveDefinite { what: "R" })?;
    let rinv_dt_c = rinv.solve(&(s.d.transpose() * &s.c));
    let at = &s.a - &s.b * &rinv_dt_c;
    let ct = &s.c - &s.d * &rinv_dt_c;
    let imag = worst_mode(&at.transpose(), &ct.transpose(), |l| l.re.abs() <= axis)?;
    let (stab_cond, axis_cond, axis_pair) = if s.filter {
        (
            condition::DETECTABLE,
            condition::FILTER_AXIS,
            "uncontrollable from the disturbance (after removing the part measured through D21)",
        )
    } else {
        (
            condition::STABILIZABLE,
            condition::CONTROL_AXIS,
            "unobservable in z (after removing the part weighted through D12)",
        )
    };
    let stab_text = |m: &Mode| {
        if s.filter {
            format!(
                "the mode λ = {} of A (Re λ >= 0) is unobservable from y: \
                 σ_min([A − λI; C2]) = {:e} relative to ‖A‖ + ‖C2‖",
                fmt_c(m.lambda),
                m.rel_sigma
            )
        } else {
            format!(
                "the mode λ = {} of A (Re λ >= 0) is uncontrollable from u: \
                 σ_min([A − λI, B2]) = {:e} relative to ‖A‖ + ‖B2‖",
                fmt_c(m.lambda),
                m.rel_sigma
            )
        }
    };
    let axis_text = |m: &Mode| {
        format!(
            "the mode λ = {} on the imaginary axis is {axis_pair}: PBH singular value {:e} \
             relative to the data; the Hamiltonian has eigenvalues on the axis",
            fmt_c(m.lambda),
            m.rel_sigma
        )
    };
    let out = |condition: &'static str, reason: String| LtiError::SynthesisCondition {
        condition,
        reason: format!("{reason} (CARE: {care_reason})"),
    };
    if let Some(m) = stab.as_ref().filter(|m| m.rel_sigma <= PBH_TOL) {
        return Ok(out(stab_cond, stab_text(m)));
    }
    if let Some(m) = imag.as_ref().filter(|m| m.rel_sigma <= PBH_TOL) {
        return Ok(out(axis_cond, axis_text(m)));
    }
    // No exact violation: report the nearer one.
    Ok(match (stab, imag) {
        (Some(a), Some(b)) if a.rel_sigma <= b.rel_sigma => {
            out(stab_cond, format!("nearly violated: {}", stab_text(&a)))
        }
        (_, Some(b)) => out(axis_cond, format!("nearly violated: {}", axis_text(&b))),
        (Some(a), None) => out(stab_cond, format!("nearly violated: {}", stab_text(&a))),
        (None, None) => out(
            axis_cond,
            "no mode fails a PBH test, but the Riccati solver found the Hamiltonian's \
             eigenvalues on or near the imaginary axis"
                .into(),
        ),
    })
}

fn fmt_c(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{:e}", z.re)
    } else {
        format!("{:e} ± {:e}i", z.re, z.im.abs())
    }
}
