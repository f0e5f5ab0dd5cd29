//! Continuous Lyapunov equations `A X + X Aᵀ + Q = 0` and `Aᵀ X + X A + Q = 0` on one real
//! Schur factorization of `A` (Bartels–Stewart).
//!
//! # Algorithm
//!
//! Bartels & Stewart (1972), Golub & Van Loan, *Matrix Computations*, 4th ed., §7.6.3; the
//! block recursion is that of LAPACK `dtrsyl` / SLICOT `SB03MY`. With `A = U T Uᵀ`
//! ([`RealSchur`]):
//!
//! 1. `Q̃ = Uᵀ Q U` (`W = Q U` in full, then only the upper triangle of `Uᵀ W`: `Q̃` is
//!    symmetric and step 2 reads nothing else);
//! 2. solve `T Y + Y Tᵀ + Q̃ = 0` by block back-substitution over the 1x1 and 2x2 diagonal
//!    blocks of `T`, column block by column block from the right (right-looking: each solved
//!    block column updates the leading block by a symmetric rank-2 term). `Y` is symmetric,
//!    so only the blocks on and above the diagonal are solved; the rest are mirrored. Each
//!    block equation `T_ii Y_ij + Y_ij T_jjᵀ = −W_ij` is a 1x1, 2x2 or 4x4 linear system solved
//!    by Gaussian elimination with partial pivoting;
//! 3. `X = U Y Uᵀ` (`W = Y Uᵀ` in full, the upper triangle of `U W`, mirrored: exactly
//!    symmetric).
//!
//! Singularity is tested pair by pair only when some pair sum can be within `tol` of zero
//! (below): when every eigenvalue has real part `< −tol/2` (or every one `> tol/2`), no pair
//! can, and the test is skipped.
//!
//! The adjoint equation `Aᵀ X + X A + Q = 0` becomes `Tᵀ Y + Y T + Q̃ = 0` with the same `Q̃`.
//! With the index reversal `P` (`P_ij = δ_{i, n−1−j}`), `T' = P Tᵀ P` is again upper
//! quasi-triangular and `T' (PYP) + (PYP) T'ᵀ + P Q̃ P = 0`, so the same kernel solves it; in
//! column-major storage `P M P` is just the reversed buffer.
//!
//! With balancing (`A = D U T Uᵀ D⁻¹`), `X = D Y D` with `B Y + Y Bᵀ + D⁻¹ Q D⁻¹ = 0`
//! (adjoint: `X = D⁻¹ Y D⁻¹` with `Bᵀ Y + Y B + D Q D = 0`), `B = U T Uᵀ`.
//!
//! The equation is singular when two eigenvalues of `A` sum to zero. Every block equation is
//! checked: `max(|Re(λ_i + λ_j)|, |Im(λ_i + λ_j)|) ≤ tol` with `tol = n · ε · ‖T‖_F` gives
//! [`LtiError::SingularLyapunov`] naming both eigenvalues.
//!
//! `Q` is assumed symmetric; a nonsymmetric `Q` is replaced by its symmetric part `(Q + Qᵀ)/2`
//! (exactly `Q` when `Q` is symmetric), so `X` is always exactly symmetric.

mod solve;
mod sylvester;
mod workspace;

pub use workspace::LyapunovWorkspace;

use crate::check;
#[cfg(doc)]
use crate::error::LtiError;
use crate::error::Result;
use crate::schur::{Equation, RealSchur};
use nalgebra::DMatrix;

/// Solves `A X + X Aᵀ + Q = 0` (one factorization, one solve). See [`RealSchur`] to reuse the
/// factorization for several right-hand sides or for the adjoint equation.
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve_once(a, q, Equation::Direct)
}

/// Solves `Aᵀ X + X A + Q = 0` (one factorization, one solve).
pub fn solve_lyapunov_adjoint(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve_once(a, q, Equation::Adjoint)
}

/// One factorization and one solve; the factorization's scratch (free once it is done)
/// becomes the solver's, one allocation fewer.
fn solve_once(a: &DMatrix<f64>, q: &DMatrix<f64>, kind: Equation) -> Result<DMatrix<f64>> {
    let mut s = RealSchur::new(a)?;
    let n = s.n();
    let mut ws = LyapunovWorkspace::with_scratch(n, s.take_scratch());
    let mut x = DMatrix::zeros(n, n);
    s.solve_impl(q, &mut x, &mut ws, kind)?;
    Ok(x)
}

/// Fast finiteness test (the detailed error comes from [`check::finite`]).
fn all_finite(m: &DMatrix<f64>) -> bool {
    check::all_finite(m.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schur::SchurOptions;

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// A stable `n x n` matrix; `reducible` hides a block upper triangular structure behind a
    /// permutation (so the factorization splits), `scaled` makes it badly scaled (so balancing
    /// has work to do).
    fn test_matrix(n: usize, seed: u64, reducible: bool, scaled: bool) -> DMatrix<f64> {
        let mut r = lcg(seed);
        let mut a = DMatrix::from_fn(n, n, |_, _| r());
        if reducible {
            let h = n / 2;
            for j in 0..h {
                for i in h..n {
                    a[(i, j)] = 0.0;
                }
            }
            // Permute: reverse the order of the states.
            let p = DMatrix::from_fn(n, n, |i, j| if i + j == n - 1 { 1.0 } else { 0.0 });
            a = &p * a * &p;
        }
        let shift = a.norm() + 1.0;
        a -= DMatrix::identity(n, n) * shift;
        if scaled {
            let d = DMatrix::from_fn(
                n,
                n,
                |i, j| if i == j { 4f64.powi(i as i32 % 5) } else { 0.0 },
            );
            let di = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    4f64.powi(-(i as i32 % 5))
                } else {
                    0.0
                }
            });
            a = &d * a * &di;
        }
        a
    }

    fn rel(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
        (x - y).norm() / (1.0 + y.norm())
    }

    #[test]
    fn schur_coordinate_solves_match_the_full_solvers() {
        for (reducible, balance) in [(false, false), (true, false), (false, true), (true, true)] {
            for n in [1usize, 2, 5, 12] {
                let a = test_matrix(n, 3 + n as u64, reducible, balance);
                let opts = SchurOptions::balanced(balance);
                let s = RealSchur::with_options(&a, opts).unwrap();
                if reducible && n > 2 {
                    assert!(
                        s.block_starts().len() > 2,
                        "n = {n}: the reducible matrix must split"
                    );
                }
                let mut r = lcg(99 + n as u64);
                let b = DMatrix::from_fn(n, 3, |_, _| r());
                let c = DMatrix::from_fn(4, n, |_, _| r());
                let mut ws = LyapunovWorkspace::new(n);

                let x_ref = s.solve_lyapunov(&(&b * b.transpose())).unwrap();
                let mut g = DMatrix::zeros(n, 3);
                s.schur_basis_left(&b, &mut g, &mut ws).unwrap();
                let mut y = DMatrix::from_element(n, n, f64::NAN);
                s.solve_lyapunov_schur(&g, &mut y, &mut ws).unwrap();
                assert_eq!(y, y.transpose());
                let mut x = DMatrix::zeros(n, n);
                s.gramian_from_schur(&y, &mut x, &mut ws).unwrap();
                assert!(
                    rel(&x, &x_ref) < 1e-12,
                    "direct n={n} {reducible} {balance}"
                );
                // The residual of the original equation, independently of the reference.
                let res = &a * &x + &x * a.transpose() + &b * b.transpose();
                assert!(
                    res.norm() <= 1e-10 * (1.0 + a.norm() * x.norm()),
                    "residual"
                );
                // C X Cᵀ = (C V) Y (C V)ᵀ without forming X.
                let mut h = DMatrix::zeros(4, n);
                s.schur_basis_right(&c, &mut h, &mut ws).unwrap();
                let cxc = &c * &x_ref * c.transpose();
                assert!(rel(&(&h * &y * h.transpose()), &cxc) < 1e-12, "C X Cᵀ");

                let k_ref = s.solve_lyapunov_adjoint(&(c.transpose() * &c)).unwrap();
                let mut yk = DMatrix::from_element(n, n, f64::NAN);
                s.solve_lyapunov_adjoint_schur(&h, &mut yk, &mut ws)
                    .unwrap();
                let mut k = DMatrix::zeros(n, n);
                s.adjoint_gramian_from_schur(&yk, &mut k, &mut ws).unwrap();
                assert!(
                    rel(&k, &k_ref) < 1e-12,
                    "adjoint n={n} {reducible} {balance}"
                );
                // Bᵀ K B = Gᵀ Yk G.
                let bkb = b.transpose() * &k_ref * &b;
                assert!(rel(&(g.transpose() * &yk * &g), &bkb) < 1e-12, "Bᵀ K B");
                // V⁻¹ (V M) = M: the two basis changes are inverse to each other.
                let mut vb = DMatrix::zeros(3, n);
                s.schur_basis_right(&b.transpose(), &mut vb, &mut ws)
                    .unwrap();
                let back = &vb * &g; // Bᵀ V V⁻¹ B = Bᵀ B
                assert!(rel(&back, &(b.transpose() * &b)) < 1e-12, "V V⁻¹");
            }
        }
    }

    #[test]
    fn schur_coordinate_shape_errors() {
        let a = test_matrix(4, 1, false, false);
        let s = RealSchur::new(&a).unwrap();
        let mut ws = LyapunovWorkspace::new(4);
        let mut out = DMatrix::zeros(4, 2);
        assert!(s
            .schur_basis_left(&DMatrix::zeros(3, 2), &mut out, &mut ws)
            .is_err());
        assert!(s
            .schur_basis_right(&DMatrix::zeros(2, 3), &mut out, &mut ws)
            .is_err());
        let mut y = DMatrix::zeros(3, 3);
        assert!(s
            .solve_lyapunov_schur(&DMatrix::zeros(4, 1), &mut y, &mut ws)
            .is_err());
        let mut y = DMatrix::zeros(4, 4);
        let g = DMatrix::from_element(4, 1, f64::NAN);
        let e = s.solve_lyapunov_schur(&g, &mut y, &mut ws).unwrap_err();
        assert!(e.to_string().contains("`G`"), "{e}");
    }
}
