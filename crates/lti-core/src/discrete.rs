//! The matrix exponential and the exact discretization of a linear system driven by white
//! noise (for time-domain simulation).
//!
//! # Matrix exponential
//! [`expm`] is the scaling-and-squaring algorithm of Higham (2005), "The scaling and squaring
//! method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26(4):
//! with `‖A‖₁ ≤ θ_m` for `m ∈ {3, 5, 7, 9}` the `[m/m]` Padé approximant is used directly;
//! otherwise `A` is scaled by `2⁻ˢ` with `s = ⌈log₂(‖A‖₁/θ₁₃)⌉` so that `‖2⁻ˢA‖₁ ≤ θ₁₃ = 5.37`,
//! the `[13/13]` approximant `r₁₃(2⁻ˢA)` is formed, and squared `s` times. The thresholds
//! `θ_m` are Higham's (Table 2.3): they bound the backward error of the approximant by the unit
//! roundoff `2⁻⁵³` in exact arithmetic.
//!
//! # Exact discretization under white noise
//! For `ẋ = A x + B w` with unit-intensity white noise `w` (`E[w(t) w(τ)ᵀ] = I δ(t − τ)`),
//! the samples `x_k = x(k Δt)` satisfy exactly
//!
//! ```text
//! x_{k+1} = A_d x_k + v_k,   A_d = e^{A Δt},   v_k ~ N(0, Q_d),
//! Q_d = ∫₀^Δt e^{A τ} B Bᵀ e^{Aᵀ τ} dτ,
//! ```
//!
//! with independent `v_k`. [`discretize`] computes both by Van Loan's method (1978): with
//! `M = [[−A, B Bᵀ], [0, Aᵀ]] Δt`, `e^M = [[·, F₁₂], [0, F₂₂]]`, `A_d = F₂₂ᵀ` and
//! `Q_d = A_d F₁₂`. It also returns a factor `L_q` with `L_q L_qᵀ = Q_d` (from the symmetric
//! eigendecomposition, negative rounding-level eigenvalues clipped to zero, so a semidefinite
//! `Q_d` — e.g. noise entering only some states — is handled), so that
//! `x_{k+1} = A_d x_k + L_q ξ_k` with `ξ_k ~ N(0, I)` reproduces the continuous process at
//! the samples, for any `Δt`. For stable `A` the stationary covariance of this recursion is
//! the continuous controllability Gramian `P` (`A P + P Aᵀ + B Bᵀ = 0`), because
//! `P − A_d P A_dᵀ = Q_d` exactly.
//!
//! ```
//! use lti_core::discrete::{discretize, expm};
//! use nalgebra::dmatrix;
//! // Scalar a = -2, b = 1: A_d = e^{-2 Δt}, Q_d = (1 - e^{-4 Δt}) / 4.
//! let d = discretize(&dmatrix![-2.0], &dmatrix![1.0], 0.1)?;
//! assert!((d.ad[(0, 0)] - (-0.2f64).exp()).abs() < 1e-15);
//! assert!((d.qd[(0, 0)] - (1.0 - (-0.4f64).exp()) / 4.0).abs() < 1e-15);
//! // The exponential of a rotation generator is a rotation.
//! let r = expm(&dmatrix![0.0, -1.0; 1.0, 0.0])?;
//! assert!((r[(0, 0)] - 1f64.cos()).abs() < 1e-15 && (r[(1, 0)] - 1f64.sin()).abs() < 1e-15);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::check;
use crate::error::{LtiError, Result};
use crate::statespace::StateSpace;
use nalgebra::DMatrix;

/// Padé coefficients `b_0..b_m` of the `[m/m]` approximant (Higham 2005, eq. 2.5 scaled).
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
/// `θ_m` for `m = 3, 5, 7, 9, 13` (Higham 2005, Table 2.3).
const THETA: [(usize, f64); 5] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
    (13, 5.371920351148152e0),
];

/// Largest number of squarings accepted (`‖A‖₁` up to about `θ₁₃ · 2¹⁰⁰⁰`); beyond it the
/// exponential overflows anyway.
const MAX_SQUARINGS: i32 = 1000;

fn norm1(a: &DMatrix<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| a.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The matrix exponential `e^A` (scaling and squaring with Padé approximants, Higham 2005;
/// see the [module docs](self)).
///
/// Errors: `A` not square ([`LtiError::NotSquare`]), a non-finite entry
/// ([`LtiError::NonFinite`]), or a result that overflows ([`LtiError::InvalidArgument`]:
/// `‖A‖₁` too large for `e^A` to be representable). The empty matrix gives the empty matrix.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("A", a)?;
    check::finite("A", a)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let nrm = norm1(a);
    let eye = DMatrix::<f64>::identity(n, n);
    let a2 = a * a;
    for &(m, theta) in &THETA[..4] {
        if nrm <= theta {
            let b: &[f64] = match m {
                3 => &B3,
                5 => &B5,
                7 => &B7,
                _ => &B9,
            };
            // U = A Σ b_{2k+1} A^{2k},  V = Σ b_{2k} A^{2k}.
            let mut pow = eye.clone();
            let mut u = &eye * b[1];
            let mut v = &eye * b[0];
            for k in 1..=m / 2 {
                pow = &pow * &a2;
                u += &pow * b[2 * k + 1];
                v += &pow * b[2 * k];
            }
            let u = a * u;
            return pade_solve(&u, &v, nrm);
        }
    }
    let theta13 = THETA[4].1;
    let s = if nrm > theta13 {
        (nrm / theta13).log2().ceil() as i32
    } else {
        0
    };
    if s > MAX_SQUARINGS {
        return Err(overflow(nrm));
    }
    let scale = 2f64.powi(-s);
    let a1 = a * scale;
    let a2 = &a2 * (scale * scale);
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let b = &B13;
    let u_inner = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9]);
    let u = &a1 * (u_inner + &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + &eye * b[1]);
    let v_inner = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8]);
    let v = v_inner + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + &eye * b[0];
    let mut r = pade_solve(&u, &v, nrm)?;
    for _ in 0..s {
        r = &r * &r;
    }
    if r.iter().any(|x| !x.is_finite()) {
        return Err(overflow(nrm));
    }
    Ok(r)
}

fn overflow(nrm: f64) -> LtiError {
    LtiError::InvalidArgument {
        what: "A",
        reason: format!("e^A overflows (‖A‖₁ = {nrm:e})"),
    }
}

/// `r = (V − U)⁻¹ (V + U)`.
fn pade_solve(u: &DMatrix<f64>, v: &DMatrix<f64>, nrm: f64) -> Result<DMatrix<f64>> {
    let p = v + u;
    let q = v - u;
    let r = q.lu().solve(&p).ok_or_else(|| LtiError::InvalidArgument {
        what: "A",
        reason: format!("the Padé denominator of e^A is singular (‖A‖₁ = {nrm:e})"),
    })?;
    if r.iter().any(|x| !x.is_finite()) {
        return Err(overflow(nrm));
    }
    Ok(r)
}

/// The exact discretization of `ẋ = A x + B w` under unit-intensity white noise `w` over a
/// step `dt` (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Discretized {
    /// Step `Δt`, s.
    pub dt: f64,
    /// `A_d = e^{A Δt}` (`n x n`).
    pub ad: DMatrix<f64>,
    /// `Q_d = ∫₀^Δt e^{Aτ} B Bᵀ e^{Aᵀτ} dτ` (`n x n`, symmetric positive semidefinite).
    pub qd: DMatrix<f64>,
    /// `L_q` (`n x n`) with `L_q L_qᵀ = Q_d` up to rounding.
    pub lq: DMatrix<f64>,
}

impl Discretized {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.ad.nrows()
    }

    /// One step `x_next = A_d x + L_q ξ` (`ξ` a vector of independent standard normal
    /// samples, length `n`). Slices of length `n`; panics only on a length mismatch, which is
    /// a programming error, not user input.
    pub fn step(&self, x: &[f64], xi: &[f64], x_next: &mut [f64]) {
        let n = self.n();
        assert!(
            x.len() == n && xi.len() == n && x_next.len() == n,
            "step: slice lengths must equal n = {n}"
        );
        x_next.iter_mut().for_each(|v| *v = 0.0);
        // Column-major: accumulate column by column (contiguous access).
        for j in 0..n {
            let (xj, ej) = (x[j], xi[j]);
            let ca = self.ad.column(j);
            let cl = self.lq.column(j);
            for i in 0..n {
                x_next[i] += ca[i] * xj + cl[i] * ej;
            }
        }
    }
}

/// A factor `L` with `L Lᵀ = Q` for a symmetric positive semidefinite `Q`, robust to
/// semidefinite and rounding-level indefinite input: `L = V √max(Λ, 0)` from the symmetric
/// eigendecomposition `Q = V Λ Vᵀ`.
///
/// Errors: not square, non-finite, not symmetric (relative tolerance 1e-8), or an eigenvalue
/// below `−1e-8 · max|λ|` ([`LtiError::NotPositiveDefinite`]: clearly indefinite).
pub fn psd_factor(q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = check::square("Q", q)?;
    check::finite("Q", q)?;
    check::symmetric("Q", q, 1e-8)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let sym = (q + q.transpose()) * 0.5;
    let eig = sym.symmetric_eigen();
    let lmax = eig.eigenvalues.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if eig.eigenvalues.iter().any(|&l| l < -1e-8 * lmax) {
        return Err(LtiError::NotPositiveDefinite { what: "Q" });
    }
    let mut l = eig.eigenvectors;
    for j in 0..n {
        let s = eig.eigenvalues[j].max(0.0).sqrt();
        l.column_mut(j).scale_mut(s);
    }
    Ok(l)
}

/// Exact discretization of `ẋ = A x + B w` (unit-intensity white noise `w`) with step `dt`
/// by Van Loan's method; see the [module docs](self).
///
/// Errors: `A` not square, `B` with a row count other than `n`, a non-finite entry, `dt` not
/// finite and `> 0` ([`LtiError::InvalidArgument`]), or an overflowing exponential
/// (`‖A‖ dt` far too large).
pub fn discretize(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<Discretized> {
    let n = check::square("A", a)?;
    check::shape("B", b, n, b.ncols())?;
    check::finite("A", a)?;
    check::finite("B", b)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(LtiError::InvalidArgument {
            what: "dt",
            reason: format!("the step must be finite and > 0, got {dt}"),
        });
    }
    let mut m = DMatrix::<f64>::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-a * dt));
    m.view_mut((0, n), (n, n))
        .copy_from(&(b * b.transpose() * dt));
    m.view_mut((n, n), (n, n)).copy_from(&(a.transpose() * dt));
    let e = expm(&m)?;
    let ad = e.view((n, n), (n, n)).transpose();
    let f12 = e.view((0, n), (n, n)).into_owned();
    let qd = &ad * f12;
    let qd = (&qd + qd.transpose()) * 0.5;
    let lq = psd_factor(&qd)?;
    Ok(Discretized { dt, ad, qd, lq })
}

/// [`discretize`] of a [`StateSpace`]'s `(A, B)` (its `C`, `D` are not used).
pub fn discretize_system(sys: &StateSpace, dt: f64) -> Result<Discretized> {
    discretize(sys.a(), sys.b(), dt)
}
