//! Continuous algebraic Riccati equation (CARE) and the LQR gain.
//!
//! Solves
//!
//! ```text
//! Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q = 0        (N = 0 in `care`)
//! ```
//!
//! for the stabilizing solution `P = Pᵀ` (all eigenvalues of `A − B K` in the open left half
//! plane, `K = R⁻¹ (Bᵀ P + Nᵀ)`).
//!
//! # Method
//! 1. The cross term is removed: `Ã = A − B R⁻¹ Nᵀ`, `Q̃ = Q − N R⁻¹ Nᵀ`, `G = B R⁻¹ Bᵀ`
//!    (through a Cholesky factor of `R`, so `G` is symmetric positive semidefinite exactly).
//! 2. The matrix sign function of the Hamiltonian `H = [Ã, −G; −Q̃, −Ãᵀ]` is computed by the
//!    Newton iteration `Z ← (Z/c + c Z⁻¹)/2` with determinant scaling `c = |det Z|^{1/2n}`
//!    (Roberts 1971/1980; Byers 1987). Pure dense LU, no eigenvalue reordering needed.
//! 3. The stable invariant subspace `[I; P]` of `H` is the null space of `sign(H) + I`:
//!    `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` is solved in the least-squares sense (SVD).
//! 4. A few Newton–Kleinman steps (Kleinman 1968) refine `P` to working accuracy:
//!    `(Ã − G Pₖ)ᵀ Pₖ₊₁ + Pₖ₊₁ (Ã − G Pₖ) + Q̃ + Pₖ G Pₖ = 0`, solved with the crate's
//!    Lyapunov solver; a step is kept only when it lowers the residual.
//!
//! When the Hamiltonian has eigenvalues on (or numerically on) the imaginary axis, the sign
//! iteration meets a singular matrix or fails to converge; when `(A, B)` is not stabilizable,
//! the stable subspace is not a graph `[I; P]` or the closed loop is not stable. All of these
//! give [`LtiError::NoStabilizingSolution`] with the reason.

use crate::check;
use crate::error::{LtiError, Result};
use crate::schur::RealSchur;
use nalgebra::DMatrix;

/// Cap on Newton iterations of the matrix sign function (it converges quadratically, typically
/// in 10–20 iterations with determinant scaling).
const SIGN_MAX_ITERATIONS: usize = 100;
/// Relative tolerance of the symmetry checks of `Q` and `R`.
const SYMMETRY_TOL: f64 = 1e-10;

/// Acceptance and refinement settings of [`care_with_options`] (the defaults are what [`care`],
/// [`care_with_cross`] and [`lqr`] use).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CareOptions {
    /// Largest relative residual ([`CareSolution::residual`]) accepted after refinement; above
    /// it the solve ends in [`LtiError::NoConvergence`]. Default `1e-8`. `0.0` accepts only an
    /// exact solution; `f64::INFINITY` accepts any stabilizing one.
    pub max_residual: f64,
    /// Cap on Newton–Kleinman refinement steps after the sign-function solution (each step is
    /// one Schur factorization and one Lyapunov solve; a step is kept only when it lowers the
    /// residual). Default 6; `0` returns the sign-function solution as it is.
    pub max_newton_steps: usize,
}

impl Default for CareOptions {
    fn default() -> Self {
        Self {
            max_residual: 1e-8,
            max_newton_steps: 6,
        }
    }
}

impl CareOptions {
    /// Sets [`CareOptions::max_residual`].
    pub fn max_residual(mut self, tol: f64) -> Self {
        self.max_residual = tol;
        self
    }

    /// Sets [`CareOptions::max_newton_steps`].
    pub fn max_newton_steps(mut self, steps: usize) -> Self {
        self.max_newton_steps = steps;
        self
    }
}

/// The stabilizing solution of a CARE with diagnostics.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct CareSolution {
    /// The stabilizing solution `P = Pᵀ` (`n x n`).
    pub p: DMatrix<f64>,
    /// The optimal state-feedback gain `K = R⁻¹ (Bᵀ P + Nᵀ)` (`m x n`); the control is
    /// `u = −K x`.
    pub k: DMatrix<f64>,
    /// Spectral abscissa of the closed loop `A − B K` (negative).
    pub closed_loop_abscissa: f64,
    /// Relative residual of the returned `P` in the reduced form of the module doc,
    /// `‖Ãᵀ P + P Ã − P G P + Q̃‖_F / (2 ‖P Ã‖_F + ‖P G P‖_F + ‖Q̃‖_F)`.
    pub residual: f64,
    /// Newton iterations spent on the sign function.
    pub sign_iterations: usize,
    /// Newton–Kleinman refinement steps that were accepted.
    pub newton_steps: usize,
}

/// Solves `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0` for the stabilizing `P` (see the module doc for
/// the method).
///
/// `A` is `n x n` (`n ≥ 1`), `B` is `n x m` (`m ≥ 1`), `Q` is `n x n` symmetric, `R` is
/// `m x m` symmetric positive definite. "Symmetric" means within `1e-10 · max(1, max|entry|)`;
/// the symmetric parts `(Q + Qᵀ)/2`, `(R + Rᵀ)/2` are used. `R` is also rejected when its
/// Cholesky factor has a diagonal ratio below `1e-8` (condition number above about `1e16`).
///
/// Errors: shapes ([`LtiError::NotSquare`], [`LtiError::DimensionMismatch`],
/// [`LtiError::Empty`]), non-finite entries, `Q` or `R` not symmetric
/// ([`LtiError::NotSymmetric`]), `R` not positive definite
/// ([`LtiError::NotPositiveDefinite`] with `what = "R"`), no stabilizing solution
/// ([`LtiError::NoStabilizingSolution`]), and [`LtiError::NoConvergence`] when the refined
/// residual stays above `1e-8` ([`care_with_options`] sets that bound and the refinement).
///
/// ```
/// use lti_core::riccati::care;
/// use nalgebra::dmatrix;
/// // Double integrator, Q = I, R = 1: P = [[√3, 1], [1, √3]].
/// let sol = care(
///     &dmatrix![0.0, 1.0; 0.0, 0.0],
///     &dmatrix![0.0; 1.0],
///     &dmatrix![1.0, 0.0; 0.0, 1.0],
///     &dmatrix![1.0],
/// )?;
/// assert!((sol.p[(0, 0)] - 3f64.sqrt()).abs() < 1e-10);
/// assert!((sol.p[(0, 1)] - 1.0).abs() < 1e-10);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution> {
    care_with_options(a, b, q, r, None, &CareOptions::default())
}

/// Solves the CARE with a cross term,
/// `Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q = 0` (cost `∫ xᵀQx + 2xᵀNu + uᵀRu dt`).
///
/// `N` is `n x m`. Same errors as [`care`].
pub fn care_with_cross(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
) -> Result<CareSolution> {
    care_with_options(a, b, q, r, Some(n), &CareOptions::default())
}

/// The LQR state-feedback gain: returns `(K, P)` with `K = R⁻¹ Bᵀ P` and `P` the stabilizing
/// CARE solution, so that `u = −K x` minimizes `∫ xᵀQx + uᵀRu dt` and `A − B K` is stable.
/// The optimal cost from `x₀` is `x₀ᵀ P x₀`. Same errors as [`care`].
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let sol = care(a, b, q, r)?;
    Ok((sol.k, sol.p))
}

/// [`care`] (`cross = None`) or [`care_with_cross`] (`cross = Some(N)`) with explicit
/// [`CareOptions`]: the residual accepted and the Newton–Kleinman refinement.
///
/// Same errors as [`care`], with [`LtiError::NoConvergence`] (carrying the residual reached)
/// when the refined residual is above `opts.max_residual`, and [`LtiError::InvalidArgument`]
/// when `opts.max_residual` is negative or NaN.
///
/// ```
/// use lti_core::riccati::{care_with_options, CareOptions};
/// use lti_core::LtiError;
/// use nalgebra::dmatrix;
/// let (a, b) = (dmatrix![0.0, 1.0; -2.0, -0.3], dmatrix![0.0; 1.0]);
/// let (q, r) = (dmatrix![1.0, 0.0; 0.0, 0.5], dmatrix![0.1]);
/// let strict = CareOptions::default().max_residual(1e-14);
/// match care_with_options(&a, &b, &q, &r, None, &strict) {
///     Ok(sol) => assert!(sol.residual <= 1e-14),
///     Err(LtiError::NoConvergence { residual, .. }) => assert!(residual > 1e-14),
///     Err(e) => return Err(e.into()),
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn care_with_options(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    cross: Option<&DMatrix<f64>>,
    opts: &CareOptions,
) -> Result<CareSolution> {
    // ---- validation ----
    if opts.max_residual.is_nan() || opts.max_residual < 0.0 {
        return Err(LtiError::InvalidArgument {
            what: "CareOptions::max_residual",
            reason: format!(
                "must be a non-negative bound on the relative residual, got {}",
                opts.max_residual
            ),
        });
    }
    let n = check::square("A", a)?;
    check::nonempty("A", a)?;
    let m = b.ncols();
    check::shape("B", b, n, m)?;
    check::nonempty("B", b)?;
    check::shape("Q", q, n, n)?;
    check::shape("R", r, m, m)?;
    check::finite("A", a)?;
    check::finite("B", b)?;
    check::finite("Q", q)?;
    check::finite("R", r)?;
    if let Some(nn) = cross {
        check::shape("N", nn, n, m)?;
        check::finite("N", nn)?;
    }
    check::symmetric("Q", q, SYMMETRY_TOL)?;
    check::symmetric("R", r, SYMMETRY_TOL)?;
    let r_sym = sym(r);
    let chol = r_sym
        .clone()
        .cholesky()
        .ok_or(LtiError::NotPositiveDefinite { what: "R" })?;
    // Reject numerically singular R, which Cholesky may still accept.
    let l = chol.l();
    let (dmin, dmax) = (0..m).fold((f64::INFINITY, 0.0_f64), |(lo, hi), i| {
        (lo.min(l[(i, i)].abs()), hi.max(l[(i, i)].abs()))
    });
    if dmin <= 1e-8 * dmax {
        return Err(LtiError::NotPositiveDefinite { what: "R" });
    }

    // ---- reduction: Ã, Q̃, G ----
    let q_sym = sym(q);
    let (at, qt) = match cross {
        Some(nn) => {
            let rinv_nt = chol.solve(&nn.transpose()); // m x n
            let qt = sym(&(&q_sym - nn * &rinv_nt));
            (a - b * &rinv_nt, qt)
        }
        None => (a.clone(), q_sym),
    };
    // G = B R⁻¹ Bᵀ = Wᵀ W with W = L⁻¹ Bᵀ.
    let w = l
        .solve_lower_triangular(&b.transpose())
        .ok_or(LtiError::NotPositiveDefinite { what: "R" })?;
    let g = sym(&(w.transpose() * &w));

    // ---- sign function of the Hamiltonian ----
    let (p0, sign_iterations) = sign_function_solution(&at, &g, &qt)?;

    // ---- Newton–Kleinman refinement ----
    let rel_res = |p: &DMatrix<f64>| {
        let pa = p * &at;
        let pgp = p * &g * p;
        let scale = 2.0 * pa.norm() + pgp.norm() + qt.norm();
        let r = (&pa + pa.transpose() - &pgp + &qt).norm();
        if scale > 0.0 {
            r / scale
        } else {
            r
        }
    };
    let mut p = p0;
    let mut res = rel_res(&p);
    let mut newton_steps = 0;
    for step in 0..opts.max_newton_steps {
        if res <= 4.0 * f64::EPSILON {
            break;
        }
        let acl = &at - &g * &p;
        let schur = RealSchur::new(&acl)?;
        if !schur.is_stable() {
            if step == 0 {
                return Err(LtiError::NoStabilizingSolution {
                    reason: format!(
                        "the candidate solution from the stable subspace of the Hamiltonian does \
                         not stabilize A - B K (spectral abscissa {:e}); (A, B) may not be \
                         stabilizable",
                        schur.spectral_abscissa()
                    ),
                });
            }
            break;
        }
        let rhs = &qt + &p * &g * &p;
        let p_new = match schur.solve_lyapunov_adjoint(&rhs) {
            Ok(x) => sym(&x),
            Err(_) => break,
        };
        let res_new = rel_res(&p_new);
        if res_new.is_finite() && res_new < res {
            p = p_new;
            res = res_new;
            newton_steps += 1;
        } else {
            break;
        }
    }
    if res.is_nan() || res > opts.max_residual {
        return Err(LtiError::NoConvergence {
            what: "CARE (sign function + Newton-Kleinman)",
            iterations: sign_iterations + newton_steps,
            residual: res,
        });
    }

    // ---- gain and closed loop on the original data ----
    let mut bt_p = b.transpose() * &p; // m x n
    if let Some(nn) = cross {
        bt_p += nn.transpose();
    }
    let k = chol.solve(&bt_p);
    let acl = a - b * &k;
    let abscissa = RealSchur::new(&acl)?.spectral_abscissa();
    if abscissa.is_nan() || abscissa >= 0.0 {
        return Err(LtiError::NoStabilizingSolution {
            reason: format!(
                "closed loop A - B K has spectral abscissa {abscissa:e} >= 0; (A, B) may not be \
                 stabilizable or the Hamiltonian has eigenvalues on the imaginary axis"
            ),
        });
    }
    Ok(CareSolution {
        p,
        k,
        closed_loop_abscissa: abscissa,
        residual: res,
        sign_iterations,
        newton_steps,
    })
}

/// `(M + Mᵀ)/2`.
fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Stable-subspace solution of the reduced CARE via the matrix sign function of the
/// Hamiltonian. Returns the symmetrized `P` and the number of sign iterations.
fn sign_function_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize)> {
    let n = a.nrows();
    let nn = 2 * n;
    let mut z = DMatrix::<f64>::zeros(nn, nn);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let axis_reason = |detail: String| LtiError::NoStabilizingSolution {
        reason: format!(
            "the Hamiltonian matrix has eigenvalues on or near the imaginary axis ({detail})"
        ),
    };
    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    let mut extra = 0; // unscaled iterations after the convergence test first passes
    while iterations < SIGN_MAX_ITERATIONS {
        iterations += 1;
        let lu = z.clone().lu();
        // log|det Z| from the LU diagonal (no overflow).
        let u = lu.u();
        let mut log_det = 0.0;
        let mut umin = f64::INFINITY;
        let mut umax = 0.0_f64;
        for i in 0..nn {
            let d = u[(i, i)].abs();
            umin = umin.min(d);
            umax = umax.max(d);
            log_det += d.ln();
        }
        if umin <= f64::EPSILON * umax || !umin.is_finite() || umin == 0.0 {
            return Err(axis_reason(format!(
                "sign-function iterate {iterations} is singular to working precision"
            )));
        }
        let zinv = lu.try_inverse().ok_or_else(|| {
            axis_reason(format!("sign-function iterate {iterations} is singular"))
        })?;
        let c = if scaling {
            (log_det / nn as f64).exp()
        } else {
            1.0
        };
        let z_new = (&z / c + &zinv * c) * 0.5;
        if !z_new.iter().all(|v| v.is_finite()) {
            return Err(axis_reason(format!(
                "sign-function iterate {iterations} overflowed"
            )));
        }
        let change = (&z_new - &z).norm();
        let size = z_new.norm();
        z = z_new;
        if converged {
            extra += 1;
            if extra >= 2 || change <= 1e2 * nn as f64 * f64::EPSILON * size {
                break;
            }
        } else if change <= 1e-8 * size {
            // Quadratic convergence: one or two more unscaled steps reach working accuracy.
            converged = true;
            scaling = false;
        }
    }
    if !converged {
        return Err(axis_reason(format!(
            "the sign-function iteration did not converge in {SIGN_MAX_ITERATIONS} iterations"
        )));
    }

    // (S + I) [I; P] = 0  =>  [W12; W22 + I] P = -[W11 + I; W21].
    let mut lhs = DMatrix::<f64>::zeros(nn, n);
    let mut rhs = DMatrix::<f64>::zeros(nn, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&z.view((n, n), (n, n)));
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-z.view((0, 0), (n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] -= 1.0;
    }
    let svd = lhs.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin.is_nan() || smin <= 1e-12 * smax {
        return Err(LtiError::NoStabilizingSolution {
            reason: format!(
                "the stable invariant subspace of the Hamiltonian is not of the form [I; P] \
                 (singular-value ratio {:e}); (A, B) is not stabilizable",
                if smax > 0.0 { smin / smax } else { 0.0 }
            ),
        });
    }
    let p = svd
        .solve(&rhs, 0.0)
        .map_err(|e| LtiError::NoStabilizingSolution {
            reason: format!("least-squares solve for P failed: {e}"),
        })?;
    if !p.iter().all(|v| v.is_finite()) {
        return Err(LtiError::NoStabilizingSolution {
            reason: "least-squares solve for P produced non-finite entries".into(),
        });
    }
    Ok((sym(&p), iterations))
}
