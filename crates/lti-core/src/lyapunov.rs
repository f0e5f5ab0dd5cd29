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

use crate::check;
use crate::error::{LtiError, Result};
use crate::kernels::{
    dispatch, madd, mirror_upper, strided, symmetric_part, Dims, Kernel, Nn, NnUpper, Strided,
};
use crate::schur::RealSchur;
use nalgebra::DMatrix;

/// Scratch memory for the allocation-free `*_into` solvers. Create once per size and reuse;
/// a workspace of the wrong size is resized (allocating) on first use.
#[derive(Debug, Clone, Default)]
pub struct LyapunovWorkspace {
    n: usize,
    w: DMatrix<f64>,
    y: DMatrix<f64>,
    tf: Vec<f64>,
    /// Scratch for the basis changes of rectangular matrices (grows on first use only).
    scratch: Vec<f64>,
}

impl LyapunovWorkspace {
    /// A workspace for equations of order `n`.
    pub fn new(n: usize) -> Self {
        Self::with_scratch(n, Vec::new())
    }

    /// The order this workspace is sized for.
    pub fn n(&self) -> usize {
        self.n
    }

    /// A workspace of order `n` whose `tf` reuses the allocation `tf` (any length; resized,
    /// which only allocates when it is shorter than needed).
    fn with_scratch(n: usize, mut tf: Vec<f64>) -> Self {
        tf.resize(n * n, 0.0);
        Self {
            n,
            w: DMatrix::zeros(n, n),
            y: DMatrix::zeros(n, n),
            tf,
            scratch: Vec::new(),
        }
    }

    fn ensure(&mut self, n: usize) {
        if self.n != n || self.tf.len() != n * n {
            *self = Self::new(n);
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// `A X + X Aᵀ + Q = 0`
    Direct,
    /// `Aᵀ X + X A + Q = 0`
    Adjoint,
}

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
        self.solve_impl(q, x, ws, Kind::Direct)
    }

    /// Allocation-free form of [`RealSchur::solve_lyapunov_adjoint`].
    pub fn solve_lyapunov_adjoint_into(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        self.solve_impl(q, x, ws, Kind::Adjoint)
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
        let sc = &mut ws.scratch[..n * k];
        let mv = m.as_slice();
        let inv_d = |i: usize| if self.balanced { 1.0 / self.d[i] } else { 1.0 };
        if self.split {
            let perm = self.perm();
            for j in 0..k {
                for r in 0..n {
                    let i = perm[r];
                    sc[j * n + r] = mv[j * n + i] * inv_d(i);
                }
            }
            mul_left_blocks(&self.block_starts, &self.ubt, sc, k, out.as_mut_slice());
        } else {
            for j in 0..k {
                for i in 0..n {
                    sc[j * n + i] = mv[j * n + i] * inv_d(i);
                }
            }
            dispatch(Nn {
                d: Dims { m: n, n: k, k: n },
                alpha: 1.0,
                a: Strided {
                    data: self.ut.as_slice(),
                    ld: n,
                },
                b: Strided { data: sc, ld: n },
                bt: false,
                beta: 0.0,
                c: out.as_mut_slice(),
                ldc: n,
            });
        }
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
        let sc = &mut ws.scratch[..n * r];
        let mv = m.as_slice();
        let dd = |i: usize| if self.balanced { self.d[i] } else { 1.0 };
        if self.split {
            let perm = self.perm();
            for c in 0..n {
                let j = perm[c];
                let s = dd(j);
                for (o, &v) in sc[c * r..(c + 1) * r]
                    .iter_mut()
                    .zip(&mv[j * r..(j + 1) * r])
                {
                    *o = v * s;
                }
            }
            mul_right_blocks(&self.block_starts, sc, r, &self.ub, out.as_mut_slice());
        } else {
            for c in 0..n {
                let s = dd(c);
                for (o, &v) in sc[c * r..(c + 1) * r]
                    .iter_mut()
                    .zip(&mv[c * r..(c + 1) * r])
                {
                    *o = v * s;
                }
            }
            dispatch(Nn {
                d: Dims { m: r, n, k: n },
                alpha: 1.0,
                a: Strided { data: sc, ld: r },
                b: Strided {
                    data: self.u.as_slice(),
                    ld: n,
                },
                bt: false,
                beta: 0.0,
                c: out.as_mut_slice(),
                ldc: r,
            });
        }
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
        dispatch(Nn {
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
        self.finish_schur_solve(y, ws, Kind::Direct)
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
        self.finish_schur_solve(y, ws, Kind::Adjoint)
    }

    /// Back-substitution on `y` (holding `W`), symmetrization and the overflow check.
    fn finish_schur_solve(
        &self,
        y: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Kind,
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
        self.back_from_schur(y, x, ws, Kind::Direct)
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
        self.back_from_schur(y, x, ws, Kind::Adjoint)
    }

    fn back_from_schur(
        &self,
        y: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Kind,
    ) -> Result<()> {
        let n = self.n();
        check::shape("Y", y, n, n)?;
        check::shape("X", x, n, n)?;
        if n == 0 {
            return Ok(());
        }
        ws.ensure(n);
        ws.y.copy_from(y);
        if self.split {
            self.transform_out_split(x, ws, kind);
        } else {
            self.transform_out(x, ws, kind);
        }
        Ok(())
    }

    fn solve_impl(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Kind,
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
        if self.split {
            self.transform_in_split(q, x, ws, kind);
        } else {
            self.transform_in(q, x, ws, kind);
        }
        self.solve_schur_in_place(ws.y.as_mut_slice(), &mut ws.tf, kind)?;
        if self.split {
            self.transform_out_split(x, ws, kind);
        } else {
            self.transform_out(x, ws, kind);
        }
        // A nearly singular equation (above the tolerance) can still overflow: never return
        // a non-finite X as a success.
        if !all_finite(x) {
            check::finite("X (Lyapunov solution overflowed)", x)?;
        }
        Ok(())
    }
}

impl RealSchur {
    /// Solves `T Y + Y Tᵀ + W = 0` (direct) or `Tᵀ Y + Y T + W = 0` (adjoint) in place: `y`
    /// holds the symmetric `W` (only its upper triangle is read, in both cases) and receives
    /// `Y`. `tf` is `n²` scratch (`T'` for the adjoint).
    fn solve_schur_in_place(&self, y: &mut [f64], tf: &mut [f64], kind: Kind) -> Result<()> {
        let n = self.n();
        let tol = n as f64 * f64::EPSILON * self.t_norm;
        // Every pair sum λ_i + λ_j has |Re| > tol when all real parts lie on one side of
        // ±tol/2 (the usual stable case): then the per-block test cannot fire and is skipped.
        let (lo, hi) = self
            .wr
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let check = !(hi < -0.5 * tol || lo > 0.5 * tol);
        match kind {
            Kind::Direct => {
                let eig = |k: usize| (self.wr[k], self.wi[k]);
                sylv_sym_upper(self.t.as_slice(), n, y, &eig, tol, check)
            }
            Kind::Adjoint => {
                // T' = P Tᵀ P: T'[p, q] = T[n-1-q, n-1-p]
                let t = self.t.as_slice();
                for qc in 0..n {
                    for p in 0..n {
                        tf[qc * n + p] = t[(n - 1 - p) * n + (n - 1 - qc)];
                    }
                }
                // The kernel reads the upper triangle of P W P, i.e. the lower one of W, which
                // the basis change leaves unset: mirror the upper triangle first.
                mirror_upper(y, n);
                y.reverse();
                let eig = |k: usize| (self.wr[n - 1 - k], self.wi[n - 1 - k]);
                let r = sylv_sym_upper(tf, n, y, &eig, tol, check);
                y.reverse();
                r
            }
        }
    }

    /// Entry `(i, j)` of `Q` moved into balanced coordinates (`A = D Ab D⁻¹`): the direct
    /// equation needs `D⁻¹ Q D⁻¹`, the adjoint `D Q D`. Identity when not balanced.
    #[inline]
    fn balance_in(&self, v: f64, i: usize, j: usize, kind: Kind) -> f64 {
        if !self.balanced {
            v
        } else if kind == Kind::Direct {
            v / (self.d[i] * self.d[j])
        } else {
            v * (self.d[i] * self.d[j])
        }
    }

    /// Entry `(i, j)` of the solution moved back out of balanced coordinates (the inverse of
    /// [`Self::balance_in`]).
    #[inline]
    fn balance_out(&self, v: f64, i: usize, j: usize, kind: Kind) -> f64 {
        if !self.balanced {
            v
        } else if kind == Kind::Direct {
            v * (self.d[i] * self.d[j])
        } else {
            v / (self.d[i] * self.d[j])
        }
    }

    /// `ws.y ← Q̃ = Uᵀ sym(Q) U` (balancing scale applied), dense `U`. `qs` (the caller's
    /// output matrix, not yet written) holds `sym(Q)` meanwhile.
    fn transform_in(
        &self,
        q: &DMatrix<f64>,
        qs: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Kind,
    ) {
        let n = self.n();
        symmetric_part(q.as_slice(), qs.as_mut_slice(), n);
        if self.balanced {
            let qs = qs.as_mut_slice();
            for j in 0..n {
                for i in 0..n {
                    qs[j * n + i] = self.balance_in(qs[j * n + i], i, j, kind);
                }
            }
        }
        square_product(qs, &self.u, &mut ws.w);
        // Q̃ is symmetric and the back-substitution reads its upper triangle only.
        square_product_upper(&self.ut, &ws.w, &mut ws.y);
    }

    /// `x ← U Y Uᵀ`, its upper triangle computed and mirrored (exactly symmetric; balancing
    /// scale applied), dense `U`.
    fn transform_out(&self, x: &mut DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        square_product(&ws.y, &self.ut, &mut ws.w);
        square_product_upper(&self.u, &ws.w, x);
        let xs = x.as_mut_slice();
        if self.balanced {
            for j in 0..n {
                for i in 0..=j {
                    xs[j * n + i] = self.balance_out(xs[j * n + i], i, j, kind);
                }
            }
        }
        mirror_upper(xs, n);
    }

    /// [`Self::transform_in`] for `U = P Ub` (block-diagonal `Ub`): gathers `Pᵀ sym(Q) P`, then
    /// multiplies by the diagonal blocks only (`Σ_i s_i² n` instead of `n³` per product).
    fn transform_in_split(
        &self,
        q: &DMatrix<f64>,
        qs: &mut DMatrix<f64>,
        ws: &mut LyapunovWorkspace,
        kind: Kind,
    ) {
        let n = self.n();
        let perm = self.perm();
        {
            let qs = qs.as_mut_slice();
            let qv = q.as_slice();
            for c in 0..n {
                let j = perm[c];
                for r in 0..n {
                    let i = perm[r];
                    let v = 0.5 * (qv[j * n + i] + qv[i * n + j]);
                    qs[c * n + r] = self.balance_in(v, i, j, kind);
                }
            }
        }
        // W = Qp Ub (column blocks), Y = Ubᵀ W (row blocks).
        mul_right_blocks(
            &self.block_starts,
            qs.as_slice(),
            n,
            &self.ub,
            ws.w.as_mut_slice(),
        );
        mul_left_blocks(
            &self.block_starts,
            &self.ubt,
            ws.w.as_slice(),
            n,
            ws.y.as_mut_slice(),
        );
    }

    /// [`Self::transform_out`] for `U = P Ub`: `Xp = Ub Y Ubᵀ` blockwise (in `ws.y`, free
    /// once `Y Ubᵀ` is formed), then scattered to `x[perm r, perm c]`.
    fn transform_out_split(&self, x: &mut DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        mul_right_blocks(
            &self.block_starts,
            ws.y.as_slice(),
            n,
            &self.ubt,
            ws.w.as_mut_slice(),
        );
        mul_left_blocks(
            &self.block_starts,
            &self.ub,
            ws.w.as_slice(),
            n,
            ws.y.as_mut_slice(),
        );
        let perm = self.perm();
        let xp = ws.y.as_slice();
        let xs = x.as_mut_slice();
        for c in 0..n {
            for r in 0..=c {
                let (i, j) = (perm[r], perm[c]);
                let v = self.balance_out(0.5 * (xp[c * n + r] + xp[r * n + c]), i, j, kind);
                xs[j * n + i] = v;
                xs[i * n + j] = v;
            }
        }
    }
}

/// Fast finiteness test (the detailed error comes from [`check::finite`]).
fn all_finite(m: &DMatrix<f64>) -> bool {
    check::all_finite(m.as_slice())
}

/// `out = a b` for square `n x n` matrices (allocation-free kernel).
fn square_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    dispatch(Nn {
        d: Dims { m: n, n, k: n },
        alpha: 1.0,
        a: strided(a),
        b: strided(b),
        bt: false,
        beta: 0.0,
        c: out.as_mut_slice(),
        ldc: n,
    });
}

/// `out = a b` on and above the diagonal only (square `n x n`; the rest of `out` holds
/// garbage), for products known to be symmetric: 4/7 of the flops of [`square_product`] at
/// n = 28.
fn square_product_upper(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    dispatch(NnUpper {
        n,
        k: n,
        a: strided(a),
        b: strided(b),
        c: out.as_mut_slice(),
        ldc: n,
    });
}

/// Blocks up to this order are multiplied by hand-written loops; larger ones by the
/// register-blocked kernel of [`crate::kernels`].
const SMALL_BLOCK: usize = 4;

/// `out = m · blockdiag(B_k)` where `m` is `rows x n` (column-major slice) and the diagonal
/// blocks of `b` (an `n x n` block-diagonal matrix, blocks at `starts`) are its only nonzeros:
/// column block `k` of `out` is `m[:, k] · B_k`.
fn mul_right_blocks(starts: &[usize], m: &[f64], rows: usize, b: &DMatrix<f64>, out: &mut [f64]) {
    let nb = b.nrows();
    let bv = b.as_slice();
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        if s > SMALL_BLOCK {
            // out[:, o..o+s] = m[:, o..o+s] · B_k
            dispatch(Nn {
                d: Dims {
                    m: rows,
                    n: s,
                    k: s,
                },
                alpha: 1.0,
                a: Strided {
                    data: &m[o * rows..],
                    ld: rows,
                },
                b: Strided {
                    data: &bv[o * nb + o..],
                    ld: nb,
                },
                bt: false,
                beta: 0.0,
                c: &mut out[o * rows..],
                ldc: rows,
            });
            continue;
        }
        for c in 0..s {
            let oc = &mut out[(o + c) * rows..(o + c + 1) * rows];
            let b0 = bv[(o + c) * nb + o];
            for (y, &x) in oc.iter_mut().zip(&m[o * rows..(o + 1) * rows]) {
                *y = b0 * x;
            }
            for k in 1..s {
                let bk = bv[(o + c) * nb + o + k];
                for (y, &x) in oc.iter_mut().zip(&m[(o + k) * rows..(o + k + 1) * rows]) {
                    *y += bk * x;
                }
            }
        }
    }
}

/// `out = blockdiag(B_k) · m` with `m` `n x cols`: row block `k` of `out` is `B_k · m[k, :]`.
fn mul_left_blocks(starts: &[usize], b: &DMatrix<f64>, m: &[f64], cols: usize, out: &mut [f64]) {
    let n = b.nrows();
    let bv = b.as_slice();
    let (mv, ov) = (&m[..n * cols], &mut out[..n * cols]);
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        if s > SMALL_BLOCK {
            // out[o..o+s, :] = B_k · m[o..o+s, :]
            dispatch(Nn {
                d: Dims {
                    m: s,
                    n: cols,
                    k: s,
                },
                alpha: 1.0,
                a: Strided {
                    data: &bv[o * n + o..],
                    ld: n,
                },
                b: Strided {
                    data: &mv[o..],
                    ld: n,
                },
                bt: false,
                beta: 0.0,
                c: &mut ov[o..],
                ldc: n,
            });
            continue;
        }
        match s {
            // A 1x1 block of `Ub` is exactly 1 (see `RealSchur::factor_blocks`).
            1 => {
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    oc[o] = bv[o * n + o] * mc[o];
                }
            }
            2 => {
                let (b00, b10) = (bv[o * n + o], bv[o * n + o + 1]);
                let (b01, b11) = (bv[(o + 1) * n + o], bv[(o + 1) * n + o + 1]);
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    let (x0, x1) = (mc[o], mc[o + 1]);
                    oc[o] = b00 * x0 + b01 * x1;
                    oc[o + 1] = b10 * x0 + b11 * x1;
                }
            }
            _ => {
                for (oc, mc) in ov.chunks_exact_mut(n).zip(mv.chunks_exact(n)) {
                    let mut acc = [0.0f64; SMALL_BLOCK];
                    for (k, &x) in mc[o..o + s].iter().enumerate() {
                        let bcol = &bv[(o + k) * n + o..(o + k) * n + o + s];
                        for (a, &bb) in acc[..s].iter_mut().zip(bcol) {
                            *a += bb * x;
                        }
                    }
                    oc[o..o + s].copy_from_slice(&acc[..s]);
                }
            }
        }
    }
}

/// Solves `A X + X Aᵀ + Q = 0` (one factorization, one solve). See [`RealSchur`] to reuse the
/// factorization for several right-hand sides or for the adjoint equation.
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve_once(a, q, Kind::Direct)
}

/// Solves `Aᵀ X + X A + Q = 0` (one factorization, one solve).
pub fn solve_lyapunov_adjoint(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    solve_once(a, q, Kind::Adjoint)
}

/// One factorization and one solve; the factorization's scratch (free once it is done)
/// becomes the solver's, one allocation fewer.
fn solve_once(a: &DMatrix<f64>, q: &DMatrix<f64>, kind: Kind) -> Result<DMatrix<f64>> {
    let mut s = RealSchur::new(a)?;
    let n = s.n();
    let mut ws = LyapunovWorkspace::with_scratch(n, std::mem::take(&mut s.work));
    let mut x = DMatrix::zeros(n, n);
    s.solve_impl(q, &mut x, &mut ws, kind)?;
    Ok(x)
}

fn fmt_eig((re, im): (f64, f64)) -> String {
    if im == 0.0 {
        format!("{re:e}")
    } else {
        format!("{re:e}{im:+e}i")
    }
}

/// Size (1 or 2) of the diagonal block of the quasi-triangular `t` ending at index `end - 1`.
#[inline(always)]
fn block_ending_at(t: &[f64], n: usize, end: usize) -> usize {
    if end >= 2 && t[(end - 2) * n + end - 1] != 0.0 {
        2
    } else {
        1
    }
}

/// Solves `T Y + Y Tᵀ + W = 0` in place (`y` holds symmetric `W` on entry, only its upper
/// triangle is read; symmetric `Y` on return) for upper quasi-triangular `T` whose 2x2 blocks
/// are marked by nonzero subdiagonal entries. `eig(k)` gives the eigenvalue at diagonal
/// position `k` for the singularity check, which runs per block pair only when `check` (the
/// caller clears it when no pair sum can be within `tol` of zero).
fn sylv_sym_upper(
    t: &[f64],
    n: usize,
    y: &mut [f64],
    eig: &impl Fn(usize) -> (f64, f64),
    tol: f64,
    check: bool,
) -> Result<()> {
    struct Sylv<'a, E> {
        t: &'a [f64],
        n: usize,
        y: &'a mut [f64],
        eig: &'a E,
        tol: f64,
        check: bool,
    }
    impl<E: Fn(usize) -> (f64, f64)> Kernel for Sylv<'_, E> {
        type Output = Result<()>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Result<()> {
            sylv_sym_upper_body::<FMA>(self.t, self.n, self.y, self.eig, self.tol, self.check)
        }
    }
    dispatch(Sylv {
        t,
        n,
        y,
        eig,
        tol,
        check,
    })
}

/// Body of [`sylv_sym_upper`], compiled with and without fused multiply-adds.
///
/// Right-looking block recursion over the column blocks `c0..c1` of `W` (in `y`, in place),
/// from the right. When block column `c0..c1` is reached, every contribution of the solved
/// columns to its right has already been added, so it is solved at once by block
/// back-substitution from the bottom, each solved block `Y[r0..r1, c0..c1]` updating the
/// rows above it in the same columns (`W[0..r0] += T[0..r0, r0..r1] Y[r0..r1]`). Then the
/// solved block column updates the leading `c0 x c0` block by the symmetric rank-2 term
/// `W[0..c0, 0..c0] += Y[0..c0, c0..c1] T[0..c0, c0..c1]ᵀ + T[0..c0, c0..c1] Y[0..c0, c0..c1]ᵀ`
/// (upper triangle only, both products summed term by term per entry: for non-normal `T`
/// they nearly cancel). The update walks whole columns of length up to `c0`, which vectorize,
/// instead of one thin product per block column. Only entries on and above the diagonal are
/// read (the lower entry of a 2x2 diagonal block is taken from its mirror); the lower
/// triangle, partly overwritten by whole-vector updates, is mirrored once at the end.
#[inline(always)]
fn sylv_sym_upper_body<const FMA: bool>(
    t: &[f64],
    n: usize,
    y: &mut [f64],
    eig: &impl Fn(usize) -> (f64, f64),
    tol: f64,
    check: bool,
) -> Result<()> {
    let mut jend = n;
    while jend > 0 {
        let bj = block_ending_at(t, n, jend);
        let c0 = jend - bj;
        let c1 = jend;
        if bj == 2 {
            // W[c0+1, c0] lies below the diagonal: take its upper mirror W[c0, c0+1].
            y[c0 * n + c0 + 1] = y[(c0 + 1) * n + c0];
        }
        let (left, right) = y.split_at_mut(c0 * n);
        // Back-substitution over the row blocks 0..c1 of columns c0..c1, bottom to top.
        let mut iend = c1;
        while iend > 0 {
            let bi = block_ending_at(t, n, iend);
            let r0 = iend - bi;
            if check {
                // Singularity: λ_i + λ_j for the eigenvalues of both blocks.
                for a in r0..iend {
                    let (ar, ai) = eig(a);
                    for b in c0..c1 {
                        let (br, bim) = eig(b);
                        // max(|Re|, |Im|) of the sum: no squares, so no underflow for tiny A.
                        let (sr, si) = (ar + br, ai + bim);
                        if sr.abs().max(si.abs()) <= tol {
                            return Err(singular(eig(a), eig(b), tol));
                        }
                    }
                }
            }
            if !solve_block(t, n, right, n, r0, bi, c0, bj) {
                return Err(singular(eig(r0), eig(c0), tol));
            }
            if r0 == c0 && bj == 2 {
                let v = 0.5 * (right[c0 + 1] + right[n + c0]);
                right[c0 + 1] = v;
                right[n + c0] = v;
            }
            // W[0..r0, :] += T[0..r0, r0..iend] · Y[r0..iend, :]
            // (One pass over both rows of a 2-row block and both columns of a 2-column block:
            // the same operations per entry as separate passes, `w ← t₁ y₁ + (t₀ y₀ + w)`.)
            if r0 > 0 {
                let t0 = &t[r0 * n..r0 * n + r0];
                let t1 = &t[(r0 + 1) * n..(r0 + 1) * n + if bi == 2 { r0 } else { 0 }];
                match (bi, bj) {
                    (2, 2) => {
                        // Both columns in one pass over both rows of T.
                        let (ca, cb) = right[..2 * n].split_at_mut(n);
                        let (ya0, ya1, yb0, yb1) = (ca[r0], ca[r0 + 1], cb[r0], cb[r0 + 1]);
                        for (((wa, wb), &a), &b) in
                            ca[..r0].iter_mut().zip(cb[..r0].iter_mut()).zip(t0).zip(t1)
                        {
                            *wa = madd::<FMA>(b, ya1, madd::<FMA>(a, ya0, *wa));
                            *wb = madd::<FMA>(b, yb1, madd::<FMA>(a, yb0, *wb));
                        }
                    }
                    (1, 2) => {
                        let (ca, cb) = right[..2 * n].split_at_mut(n);
                        let (ya0, yb0) = (ca[r0], cb[r0]);
                        for ((wa, wb), &a) in ca[..r0].iter_mut().zip(cb[..r0].iter_mut()).zip(t0) {
                            *wa = madd::<FMA>(a, ya0, *wa);
                            *wb = madd::<FMA>(a, yb0, *wb);
                        }
                    }
                    (2, _) => {
                        let (above, rest) = right[..n].split_at_mut(r0);
                        let (y0, y1) = (rest[0], rest[1]);
                        for ((w, &a), &b) in above.iter_mut().zip(t0).zip(t1) {
                            *w = madd::<FMA>(b, y1, madd::<FMA>(a, y0, *w));
                        }
                    }
                    _ => {
                        let (above, rest) = right[..n].split_at_mut(r0);
                        let y0 = rest[0];
                        for (w, &a) in above.iter_mut().zip(t0) {
                            *w = madd::<FMA>(a, y0, *w);
                        }
                    }
                }
            }
            iend = r0;
        }
        // Rank-2 update of the leading block by the solved block column (upper part; rows
        // rounded up to whole 4-vectors where that stays inside the leading block).
        if c0 > 0 {
            let ya = &right[..c0];
            let ta = &t[c0 * n..c0 * n + c0];
            if bj == 2 {
                let yb = &right[n..n + c0];
                let tb = &t[(c0 + 1) * n..(c0 + 1) * n + c0];
                for (l, col) in left.chunks_exact_mut(n).enumerate() {
                    let rows = (l + 1).next_multiple_of(4).min(c0);
                    let (sya, sta, syb, stb) = (ya[l], ta[l], yb[l], tb[l]);
                    for ((((w, &y1), &t1), &y2), &t2) in col[..rows]
                        .iter_mut()
                        .zip(&ya[..rows])
                        .zip(&ta[..rows])
                        .zip(&yb[..rows])
                        .zip(&tb[..rows])
                    {
                        let v = madd::<FMA>(y1, sta, madd::<FMA>(t1, sya, *w));
                        *w = madd::<FMA>(y2, stb, madd::<FMA>(t2, syb, v));
                    }
                }
            } else {
                for (l, col) in left.chunks_exact_mut(n).enumerate() {
                    let rows = (l + 1).next_multiple_of(4).min(c0);
                    let (sya, sta) = (ya[l], ta[l]);
                    for ((w, &y1), &t1) in col[..rows].iter_mut().zip(&ya[..rows]).zip(&ta[..rows])
                    {
                        *w = madd::<FMA>(y1, sta, madd::<FMA>(t1, sya, *w));
                    }
                }
            }
        }
        jend = c0;
    }
    // Mirror the upper triangle into the lower one.
    mirror_upper(y, n);
    Ok(())
}

fn singular(li: (f64, f64), lj: (f64, f64), tol: f64) -> LtiError {
    let (sr, si) = (li.0 + lj.0, li.1 + lj.1);
    LtiError::SingularLyapunov {
        lambda_i: fmt_eig(li),
        lambda_j: fmt_eig(lj),
        sum: sr.hypot(si),
        tol,
    }
}

/// Solves the block equation `T_ii Y_ij + Y_ij T_jjᵀ = −W_ij` in place (`W_ij` = the block of
/// the column buffer `y` (leading dimension `ld`, its column 0 is column `c0` of `Y`) at rows
/// `r0..r0+bi`, columns `0..bj`). Returns `false` on a zero pivot.
#[inline(always)]
fn solve_block(
    t: &[f64],
    n: usize,
    y: &mut [f64],
    ld: usize,
    r0: usize,
    bi: usize,
    c0: usize,
    bj: usize,
) -> bool {
    let tt = |r: usize, c: usize| t[c * n + r];
    match (bi, bj) {
        (1, 1) => {
            let s = tt(r0, r0) + tt(c0, c0);
            if s == 0.0 {
                return false;
            }
            let p = r0;
            y[p] = -y[p] / s;
            true
        }
        (2, 1) => {
            // (A + b I) y = −w
            let b = tt(c0, c0);
            let mut m = [
                [tt(r0, r0) + b, tt(r0, r0 + 1)],
                [tt(r0 + 1, r0), tt(r0 + 1, r0 + 1) + b],
            ];
            let p = r0;
            let mut rhs = [-y[p], -y[p + 1]];
            if !gauss(&mut m, &mut rhs) {
                return false;
            }
            y[p] = rhs[0];
            y[p + 1] = rhs[1];
            true
        }
        (1, 2) => {
            // (a I + B) yᵀ = −wᵀ
            let a = tt(r0, r0);
            let mut m = [
                [tt(c0, c0) + a, tt(c0, c0 + 1)],
                [tt(c0 + 1, c0), tt(c0 + 1, c0 + 1) + a],
            ];
            let (p0, p1) = (r0, ld + r0);
            let mut rhs = [-y[p0], -y[p1]];
            if !gauss(&mut m, &mut rhs) {
                return false;
            }
            y[p0] = rhs[0];
            y[p1] = rhs[1];
            true
        }
        _ => {
            // [A + b00 I, b01 I; b10 I, A + b11 I] vec(Y) = −vec(W)
            // (Each block column is two contiguous entries: one bounds check per pair.)
            let blk = |o: usize| {
                let c0: &[f64; 2] = t[o * n + o..o * n + o + 2].try_into().unwrap();
                let c1: &[f64; 2] = t[(o + 1) * n + o..(o + 1) * n + o + 2].try_into().unwrap();
                (c0[0], c1[0], c0[1], c1[1])
            };
            let (a00, a01, a10, a11) = blk(r0);
            let (b00, b01, b10, b11) = blk(c0);
            let mut m = [
                [a00 + b00, a01, b01, 0.0],
                [a10, a11 + b00, 0.0, b01],
                [b10, 0.0, a00 + b11, a01],
                [0.0, b10, a10, a11 + b11],
            ];
            let (p0, p1) = (r0, ld + r0);
            let mut rhs = [-y[p0], -y[p0 + 1], -y[p1], -y[p1 + 1]];
            if !gauss(&mut m, &mut rhs) {
                return false;
            }
            y[p0] = rhs[0];
            y[p0 + 1] = rhs[1];
            y[p1] = rhs[2];
            y[p1 + 1] = rhs[3];
            true
        }
    }
}

/// Gaussian elimination with partial pivoting on a small dense system; `false` on a zero
/// pivot or a non-finite solution. `b` is overwritten with the solution. One division per
/// pivot: the multipliers and the back-substitution use its reciprocal.
#[inline(always)]
fn gauss<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) -> bool {
    let mut inv = [0.0; N];
    for k in 0..N {
        let mut p = k;
        let mut best = m[k][k].abs();
        for r in k + 1..N {
            let v = m[r][k].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if best == 0.0 {
            return false;
        }
        if p != k {
            m.swap(p, k);
            b.swap(p, k);
        }
        let ip = 1.0 / m[k][k];
        inv[k] = ip;
        for r in k + 1..N {
            let f = m[r][k] * ip;
            if f != 0.0 {
                for c in k + 1..N {
                    m[r][c] -= f * m[k][c];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..N).rev() {
        let mut s = b[k];
        for c in k + 1..N {
            s -= m[k][c] * b[c];
        }
        b[k] = s * inv[k];
    }
    b.iter().all(|v| v.is_finite())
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
                    assert!(s.split, "n = {n}: the reducible matrix must split");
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
