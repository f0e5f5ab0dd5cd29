//! The solvers on a factorization: `Q ↦ Q̃` into Schur coordinates, the back-substitution,
//! `Y ↦ X` back out, and the Schur-coordinate forms for factored right-hand sides.

use super::{all_finite, LyapunovWorkspace};
use crate::check;
#[cfg(doc)]
use crate::error::LtiError;
use crate::error::Result;
use crate::kernels::{Dims, Nn, Strided};
use crate::schur::{Equation, RealSchur};
use crate::simd::dispatch;
use nalgebra::DMatrix;

impl RealSchur {
    /// Solves `A X + X Aᵀ + Q = 0` for `X` (controllability-Gramian form). `Q` must be `n x n`
    /// and symmetric (see the module docs). Errors: [`LtiError::DimensionMismatch`] /
    /// [`LtiError::NonFinite`] naming `Q`, [`LtiError::SingularLyapunov`], and
    /// [`LtiError::NonFinite`] naming `X` if the solution overflows.
    pub fn solve_lyapunov(&self, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let n = self.n();
        let mut x = DMatrix::zeros(n, n);
        let mut ws = LyapunovWorkspace::new(n);
        self.solve_lyapunov_into(q, &mut x, &mut ws)?;
        Ok(x)
    }

    /// Solves `Aᵀ X + X A + Q = 0` for `X` (observability-Gramian form), on the same
    /// factorization. Same conditions and errors as [`RealSchur::solve_lyapunov`].
    pub fn solve_lyapunov_adjoint(&self, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let n = self.n();
        let mut x = DMatrix::zeros(n, n);
        let mut ws = LyapunovWorkspace::new(n);
        self.solve_lyapunov_adjoint_into(q, &mut x, &mut ws)?;
        Ok(x)
    }

    /// Allocation-free form of [`RealSchur::solve_lyapunov`]: writes `X` into `x` (`n x n`,
    /// else [`LtiError::DimensionMismatch`] naming `X`; on any other error the contents of `x`
    /// are unspecified). Allocates nothing when `ws` has order `n`.
    pub fn solve_lyapunov_into(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        self.solve_impl(q, x, ws, Equation::Direct)
    }

    /// Allocation-free form of [`RealSchur::solve_lyapunov_adjoint`].
    pub fn solve_lyapunov_adjoint_into(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        self.solve_impl(q, x, ws, Equation::Adjoint)
    }

    /// Schur-basis coordinates of the columns of `m` (`n x k`): `out = V⁻¹ m`, where
    /// `A = V T V⁻¹` and `V = D U` (`D` the balancing scale, the identity without balancing;
    /// with block-triangular splitting `U = P Ub`). For `G = V⁻¹ B` the solution of
    /// `A X + X Aᵀ + B Bᵀ = 0` is `X = V Y Vᵀ` with `T Y + Y Tᵀ + G Gᵀ = 0`
    /// ([`RealSchur::solve_lyapunov_schur`]): products with `X` can then be taken in Schur
    /// coordinates without forming `X` (`C X Cᵀ = (C V) Y (C V)ᵀ`). Allocation-free after
    /// the first call with a given `k`. Errors: [`LtiError::DimensionMismatch`] naming `M` or
    /// `out`.
    pub fn schur_basis_left(
        &self,
        m: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let n = self.n();
        let k = m.ncols();
        check::shape("M (rows in the state basis)", m, n, k)?;
        check::shape("out (V⁻¹ M)", out, n, k)?;
        if n == 0 || k == 0 {
            return Ok(());
        }
        ws.ensure(n);
        if ws.scratch.len() < n * k {
            ws.scratch.resize(n * k, 0.0);
        }
        self.basis().inv_v_times(
            m.as_slice(),
            k,
            &mut ws.scratch[..n * k],
            out.as_mut_slice(),
        );
        Ok(())
    }

    /// Schur-basis coordinates of the rows of `m` (`r x n`): `out = m V` (see
    /// [`RealSchur::schur_basis_left`]). For `H = C V` the solution of
    /// `Aᵀ X + X A + Cᵀ C = 0` is `X = V⁻ᵀ Y V⁻¹` with `Tᵀ Y + Y T + Hᵀ H = 0`
    /// ([`RealSchur::solve_lyapunov_adjoint_schur`]). Errors as
    /// [`RealSchur::schur_basis_left`].
    pub fn schur_basis_right(
        &self,
        m: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let n = self.n();
        let r = m.nrows();
        check::shape("M (columns in the state basis)", m, r, n)?;
        check::shape("out (M V)", out, r, n)?;
        if n == 0 || r == 0 {
            return Ok(());
        }
        ws.ensure(n);
        if ws.scratch.len() < n * r {
            ws.scratch.resize(n * r, 0.0);
        }
        self.basis().times_v(
            m.as_slice(),
            r,
            &mut ws.scratch[..n * r],
            out.as_mut_slice(),
        );
        Ok(())
    }

    /// Solves `T Y + Y Tᵀ + G Gᵀ = 0` in Schur coordinates (`g` is `n x k`, typically
    /// `V⁻¹ B` from [`RealSchur::schur_basis_left`]; `y` is `n x n`, exactly symmetric on
    /// return). `X = V Y Vᵀ` ([`RealSchur::gramian_from_schur`]) then solves
    /// `A X + X Aᵀ + B Bᵀ = 0`. Forming `G Gᵀ` costs `n² k`, against `4 n³` for the two basis
    /// changes of [`RealSchur::solve_lyapunov_into`]. Allocation-free when `ws` has order `n`.
    /// Errors: [`LtiError::DimensionMismatch`] / [`LtiError::NonFinite`] naming `G` or `Y`,
    /// [`LtiError::SingularLyapunov`].
    pub fn solve_lyapunov_schur(
        &self,
        g: &DMatrix<f64>,
        y: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let n = self.n();
        check::shape("G (n x k, Schur coordinates)", g, n, g.ncols())?;
        if !all_finite(g) {
            check::finite("G", g)?;
        }
        check::shape("Y", y, n, n)?;
        if n == 0 {
            return Ok(());
        }
        ws.ensure(n);
        // W = G Gᵀ (entries (i, j) and (j, i) are the same products: exactly symmetric).
        crate::kernels::nn(Nn {
            d: Dims {
                m: n,
                n,
                k: g.ncols(),
            },
            alpha: 1.0,
            a: Strided {
                data: g.as_slice(),
                ld: n,
            },
            b: Strided {
                data: g.as_slice(),
                ld: n,
            },
            bt: true,
            beta: 0.0,
            c: y.as_mut_slice(),
            ldc: n,
        });
        self.finish_schur_solve(y, ws, Equation::Direct)
    }

    /// Solves `Tᵀ Y + Y T + Hᵀ H = 0` in Schur coordinates (`h` is `r x n`, typically `C V`
    /// from [`RealSchur::schur_basis_right`]). `X = V⁻ᵀ Y V⁻¹`
    /// ([`RealSchur::adjoint_gramian_from_schur`]) then solves `Aᵀ X + X A + Cᵀ C = 0`.
    /// Errors as [`RealSchur::solve_lyapunov_schur`], naming `H`.
    pub fn solve_lyapunov_adjoint_schur(
        &self,
        h: &DMatrix<f64>,
        y: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let n = self.n();
        check::shape("H (r x n, Schur coordinates)", h, h.nrows(), n)?;
        if !all_finite(h) {
            check::finite("H", h)?;
        }
        check::shape("Y", y, n, n)?;
        if n == 0 {
            return Ok(());
        }
        ws.ensure(n);
        let r = h.nrows();
        // W = Hᵀ H, upper triangle computed and mirrored.
        dispatch(crate::kernels::Tn {
            d: Dims { m: n, n, k: r },
            alpha: 1.0,
            a: Strided {
                data: h.as_slice(),
                ld: r,
            },
            b: Strided {
                data: h.as_slice(),
                ld: r,
            },
            beta: 0.0,
            c: y.as_mut_slice(),
            ldc: n,
            sym: true,
        });
        self.finish_schur_solve(y, ws, Equation::Adjoint)
    }

    /// Back-substitution on `y` (holding `W`), symmetrization and the overflow check.
    fn finish_schur_solve(
        &self,
        y: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Equation,
    ) -> Result<()> {
        if !all_finite(y) {
            check::finite("W (G Gᵀ or Hᵀ H overflowed)", y)?;
        }
        // The back-substitution returns an exactly symmetric Y.
        self.solve_schur_in_place(y.as_mut_slice(), &mut ws.tf, kind)?;
        if !all_finite(y) {
            check::finite("Y (Lyapunov solution overflowed)", y)?;
        }
        Ok(())
    }

    /// `x = V Y Vᵀ`: the solution of the direct equation from its Schur-coordinate form
    /// ([`RealSchur::solve_lyapunov_schur`]). `y` and `x` are `n x n`; `x` is exactly
    /// symmetric. Errors: [`LtiError::DimensionMismatch`] naming `Y` or `X`.
    pub fn gramian_from_schur(
        &self,
        y: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        self.back_from_schur(y, x, ws, Equation::Direct)
    }

    /// `x = V⁻ᵀ Y V⁻¹`: the solution of the adjoint equation from its Schur-coordinate form
    /// ([`RealSchur::solve_lyapunov_adjoint_schur`]). Errors as
    /// [`RealSchur::gramian_from_schur`].
    pub fn adjoint_gramian_from_schur(
        &self,
        y: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        self.back_from_schur(y, x, ws, Equation::Adjoint)
    }

    fn back_from_schur(
        &self,
        y: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Equation,
    ) -> Result<()> {
        let n = self.n();
        check::shape("Y", y, n, n)?;
        check::shape("X", x, n, n)?;
        if n == 0 {
            return Ok(());
        }
        ws.ensure(n);
        ws.y.copy_from(y);
        self.basis().congruence_out(&mut ws.y, &mut ws.w, x, kind);
        Ok(())
    }

    pub(super) fn solve_impl(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Equation,
    ) -> Result<()> {
        let n = self.n();
        check::shape("Q", q, n, n)?;
        if !all_finite(q) {
            check::finite("Q", q)?;
        }
        check::shape("X", x, n, n)?;
        if n == 0 {
            return Ok(());
        }
        ws.ensure(n);
        // `x` holds sym(Q) meanwhile (it is not yet written).
        self.basis().congruence_in(q, x, &mut ws.w, &mut ws.y, kind);
        self.solve_schur_in_place(ws.y.as_mut_slice(), &mut ws.tf, kind)?;
        self.basis().congruence_out(&mut ws.y, &mut ws.w, x, kind);
        // A nearly singular equation (above the tolerance) can still overflow: never return
        // a non-finite X as a success.
        if !all_finite(x) {
            check::finite("X (Lyapunov solution overflowed)", x)?;
        }
        Ok(())
    }
}
