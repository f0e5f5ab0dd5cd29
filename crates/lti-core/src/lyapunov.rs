//! Continuous Lyapunov equations `A X + X Aᵀ + Q = 0` and `Aᵀ X + X A + Q = 0` on one real
//! Schur factorization of `A` (Bartels–Stewart).
//!
//! # Algorithm
//!
//! Bartels & Stewart (1972), Golub & Van Loan, *Matrix Computations*, 4th ed., §7.6.3; the
//! block recursion is that of LAPACK `dtrsyl` / SLICOT `SB03MY`. With `A = U T Uᵀ`
//! ([`RealSchur`]):
//!
//! 1. `Q̃ = Uᵀ Q U`;
//! 2. solve `T Y + Y Tᵀ + Q̃ = 0` by block back-substitution over the 1x1 and 2x2 diagonal
//!    blocks of `T`, column block by column block from the right. `Y` is symmetric, so only the
//!    blocks on and above the diagonal are solved; the rest are mirrored. Each block equation
//!    `T_ii Y_ij + Y_ij T_jjᵀ = −W_ij` is a 1x1, 2x2 or 4x4 linear system solved by Gaussian
//!    elimination with partial pivoting;
//! 3. `X = U Y Uᵀ`, symmetrized exactly.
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
use crate::kernels::{dispatch, madd, Dims, Kernel, Nn, Strided};
use crate::schur::RealSchur;
use nalgebra::DMatrix;

/// Scratch memory for the allocation-free `*_into` solvers. Create once per size and reuse;
/// a workspace of the wrong size is resized (allocating) on first use.
#[derive(Debug, Clone, Default)]
pub struct LyapunovWorkspace {
    n: usize,
    qs: DMatrix<f64>,
    w: DMatrix<f64>,
    y: DMatrix<f64>,
    tf: Vec<f64>,
}

impl LyapunovWorkspace {
    /// A workspace for equations of order `n`.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            qs: DMatrix::zeros(n, n),
            w: DMatrix::zeros(n, n),
            y: DMatrix::zeros(n, n),
            tf: vec![0.0; n * n],
        }
    }

    /// The order this workspace is sized for.
    pub fn n(&self) -> usize {
        self.n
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
    /// else [`LtiError::DimensionMismatch`] naming `X`). Allocates nothing when `ws` has order
    /// `n`.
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
            self.transform_in_split(q, ws, kind);
        } else {
            self.transform_in(q, ws, kind);
        }
        let tol = n as f64 * f64::EPSILON * self.t_norm;
        match kind {
            Kind::Direct => {
                let eig = |k: usize| (self.wr[k], self.wi[k]);
                sylv_sym_upper(self.t.as_slice(), n, ws.y.as_mut_slice(), &eig, tol)?;
            }
            Kind::Adjoint => {
                // T' = P Tᵀ P: T'[p, q] = T[n-1-q, n-1-p]
                let t = self.t.as_slice();
                for qc in 0..n {
                    for p in 0..n {
                        ws.tf[qc * n + p] = t[(n - 1 - p) * n + (n - 1 - qc)];
                    }
                }
                let y = ws.y.as_mut_slice();
                y.reverse();
                let eig = |k: usize| (self.wr[n - 1 - k], self.wi[n - 1 - k]);
                sylv_sym_upper(&ws.tf, n, y, &eig, tol)?;
                y.reverse();
            }
        }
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

    /// `ws.y ← Q̃ = Uᵀ sym(Q) U` (balancing scale applied), dense `U`.
    fn transform_in(&self, q: &DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        {
            let qs = ws.qs.as_mut_slice();
            let qv = q.as_slice();
            for j in 0..n {
                for i in 0..n {
                    let v = 0.5 * (qv[j * n + i] + qv[i * n + j]);
                    qs[j * n + i] = self.balance_in(v, i, j, kind);
                }
            }
        }
        square_product(&ws.qs, &self.u, &mut ws.w);
        square_product(&self.ut, &ws.w, &mut ws.y);
    }

    /// `x ← U Y Uᵀ` symmetrized (balancing scale applied), dense `U`.
    fn transform_out(&self, x: &mut DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        square_product(&ws.y, &self.ut, &mut ws.w);
        square_product(&self.u, &ws.w, x);
        let xs = x.as_mut_slice();
        for j in 0..n {
            for i in 0..=j {
                let v = self.balance_out(0.5 * (xs[j * n + i] + xs[i * n + j]), i, j, kind);
                xs[j * n + i] = v;
                xs[i * n + j] = v;
            }
        }
    }

    /// [`Self::transform_in`] for `U = P Ub` (block-diagonal `Ub`): gathers `Pᵀ sym(Q) P`, then
    /// multiplies by the diagonal blocks only (`Σ_i s_i² n` instead of `n³` per product).
    fn transform_in_split(&self, q: &DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        let perm = self.perm();
        {
            let qs = ws.qs.as_mut_slice();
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
        mul_right_blocks(&self.block_starts, &ws.qs, &self.ub, &mut ws.w);
        mul_left_blocks(&self.block_starts, &self.ubt, &ws.w, &mut ws.y);
    }

    /// [`Self::transform_out`] for `U = P Ub`: `Xp = Ub Y Ubᵀ` blockwise, then scattered to
    /// `x[perm r, perm c]`.
    fn transform_out_split(&self, x: &mut DMatrix<f64>, ws: &mut LyapunovWorkspace, kind: Kind) {
        let n = self.n();
        mul_right_blocks(&self.block_starts, &ws.y, &self.ubt, &mut ws.w);
        mul_left_blocks(&self.block_starts, &self.ub, &ws.w, &mut ws.qs);
        let perm = self.perm();
        let xp = ws.qs.as_slice();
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
    m.as_slice().iter().all(|v| v.is_finite())
}

/// `out = a b` for square `n x n` matrices (allocation-free kernel).
fn square_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    dispatch(Nn {
        d: Dims { m: n, n, k: n },
        alpha: 1.0,
        a: Strided {
            data: a.as_slice(),
            ld: n,
        },
        b: Strided {
            data: b.as_slice(),
            ld: n,
        },
        bt: false,
        beta: 0.0,
        c: out.as_mut_slice(),
        ldc: n,
    });
}

/// Blocks up to this order are multiplied by hand-written loops; larger ones by the
/// register-blocked kernel of [`crate::kernels`].
const SMALL_BLOCK: usize = 4;

/// `out = m · blockdiag(B_k)` where the diagonal blocks of `b` (an `n x n` block-diagonal
/// matrix, blocks at `starts`) are the only nonzeros: column block `k` of `out` is
/// `m[:, k] · B_k`.
fn mul_right_blocks(starts: &[usize], m: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = m.nrows();
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        let (mv, bv) = (m.as_slice(), b.as_slice());
        let ov = out.as_mut_slice();
        if s > SMALL_BLOCK {
            // out[:, o..o+s] = m[:, o..o+s] · B_k
            dispatch(Nn {
                d: Dims { m: n, n: s, k: s },
                alpha: 1.0,
                a: Strided {
                    data: &mv[o * n..],
                    ld: n,
                },
                b: Strided {
                    data: &bv[o * n + o..],
                    ld: n,
                },
                bt: false,
                beta: 0.0,
                c: &mut ov[o * n..],
                ldc: n,
            });
            continue;
        }
        for c in 0..s {
            let oc = &mut ov[(o + c) * n..(o + c + 1) * n];
            let b0 = bv[(o + c) * n + o];
            for (y, &x) in oc.iter_mut().zip(&mv[o * n..(o + 1) * n]) {
                *y = b0 * x;
            }
            for k in 1..s {
                let bk = bv[(o + c) * n + o + k];
                for (y, &x) in oc.iter_mut().zip(&mv[(o + k) * n..(o + k + 1) * n]) {
                    *y += bk * x;
                }
            }
        }
    }
}

/// `out = blockdiag(B_k) · m`: row block `k` of `out` is `B_k · m[k, :]`.
fn mul_left_blocks(starts: &[usize], b: &DMatrix<f64>, m: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = m.nrows();
    for w in starts.windows(2) {
        let (o, s) = (w[0], w[1] - w[0]);
        let (mv, bv) = (m.as_slice(), b.as_slice());
        let ov = out.as_mut_slice();
        if s > SMALL_BLOCK {
            // out[o..o+s, :] = B_k · m[o..o+s, :]
            dispatch(Nn {
                d: Dims { m: s, n, k: s },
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
    RealSchur::new(a)?.solve_lyapunov(q)
}

/// Solves `Aᵀ X + X A + Q = 0` (one factorization, one solve).
pub fn solve_lyapunov_adjoint(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    RealSchur::new(a)?.solve_lyapunov_adjoint(q)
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

/// Solves `T Y + Y Tᵀ + W = 0` in place (`y` holds symmetric `W` on entry, symmetric `Y` on
/// return) for upper quasi-triangular `T` whose 2x2 blocks are marked by nonzero subdiagonal
/// entries. `eig(k)` gives the eigenvalue at diagonal position `k` for the singularity check.
fn sylv_sym_upper(
    t: &[f64],
    n: usize,
    y: &mut [f64],
    eig: &impl Fn(usize) -> (f64, f64),
    tol: f64,
) -> Result<()> {
    struct Sylv<'a, E> {
        t: &'a [f64],
        n: usize,
        y: &'a mut [f64],
        eig: &'a E,
        tol: f64,
    }
    impl<E: Fn(usize) -> (f64, f64)> Kernel for Sylv<'_, E> {
        type Output = Result<()>;
        #[inline(always)]
        fn run<const FMA: bool>(self) -> Result<()> {
            sylv_sym_upper_body::<FMA>(self.t, self.n, self.y, self.eig, self.tol)
        }
    }
    dispatch(Sylv { t, n, y, eig, tol })
}

/// Body of [`sylv_sym_upper`], compiled with and without fused multiply-adds.
#[inline(always)]
fn sylv_sym_upper_body<const FMA: bool>(
    t: &[f64],
    n: usize,
    y: &mut [f64],
    eig: &impl Fn(usize) -> (f64, f64),
    tol: f64,
) -> Result<()> {
    let mut jend = n;
    while jend > 0 {
        let bj = block_ending_at(t, n, jend);
        let c0 = jend - bj;
        let c1 = jend;
        // W[0..c1, c] += Σ_{l ≥ c1} (T[c,l] Y[0..c1,l] + Y[c,l] T[0..c1,l])
        {
            let (left, right) = y.split_at_mut(c1 * n);
            for c in c0..c1 {
                let wc = &mut left[c * n..c * n + c1];
                for (yl, tl) in right.chunks_exact(n).zip(t[c1 * n..].chunks_exact(n)) {
                    let tcl = tl[c];
                    let ycl = yl[c];
                    for ((w, &yv), &tv) in wc.iter_mut().zip(&yl[..c1]).zip(&tl[..c1]) {
                        *w = madd::<FMA>(ycl, tv, madd::<FMA>(tcl, yv, *w));
                    }
                }
            }
        }
        // Back-substitution over the row blocks 0..c1, bottom to top.
        let mut iend = c1;
        while iend > 0 {
            let bi = block_ending_at(t, n, iend);
            let r0 = iend - bi;
            // Singularity: λ_i + λ_j for the eigenvalues of both blocks.
            for a in r0..iend {
                for b in c0..c1 {
                    let (ar, ai) = eig(a);
                    let (br, bim) = eig(b);
                    // max(|Re|, |Im|) of the sum: no squares, so no underflow for tiny A.
                    let (sr, si) = (ar + br, ai + bim);
                    if sr.abs().max(si.abs()) <= tol {
                        return Err(singular(eig(a), eig(b), tol));
                    }
                }
            }
            let ok = solve_block(t, n, y, r0, bi, c0, bj);
            if !ok {
                return Err(singular(eig(r0), eig(c0), tol));
            }
            if r0 == c0 && bj == 2 {
                let v = 0.5 * (y[c0 * n + c0 + 1] + y[(c0 + 1) * n + c0]);
                y[c0 * n + c0 + 1] = v;
                y[(c0 + 1) * n + c0] = v;
            }
            // W[0..r0, c] += Σ_{k in r0..iend} T[0..r0, k] Y[k, c]
            if r0 > 0 {
                for c in c0..c1 {
                    let (above, rest) = y[c * n..(c + 1) * n].split_at_mut(r0);
                    for (k, tk) in (r0..iend).zip(t[r0 * n..iend * n].chunks_exact(n)) {
                        let ykc = rest[k - r0];
                        for (w, &tv) in above.iter_mut().zip(&tk[..r0]) {
                            *w = madd::<FMA>(tv, ykc, *w);
                        }
                    }
                }
            }
            iend = r0;
        }
        // Mirror the new columns into the rows of the columns still to come.
        for c in c0..c1 {
            for r in 0..c0 {
                y[r * n + c] = y[c * n + r];
            }
        }
        jend = c0;
    }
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
/// `y` at rows `r0..r0+bi`, columns `c0..c0+bj`). Returns `false` on a zero pivot.
#[inline(always)]
fn solve_block(
    t: &[f64],
    n: usize,
    y: &mut [f64],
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
            let p = c0 * n + r0;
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
            let p = c0 * n + r0;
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
            let (p0, p1) = (c0 * n + r0, (c0 + 1) * n + r0);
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
            let (a00, a01, a10, a11) = (
                tt(r0, r0),
                tt(r0, r0 + 1),
                tt(r0 + 1, r0),
                tt(r0 + 1, r0 + 1),
            );
            let (b00, b01, b10, b11) = (
                tt(c0, c0),
                tt(c0, c0 + 1),
                tt(c0 + 1, c0),
                tt(c0 + 1, c0 + 1),
            );
            let mut m = [
                [a00 + b00, a01, b01, 0.0],
                [a10, a11 + b00, 0.0, b01],
                [b10, 0.0, a00 + b11, a01],
                [0.0, b10, a10, a11 + b11],
            ];
            let (p0, p1) = (c0 * n + r0, (c0 + 1) * n + r0);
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
/// pivot. `b` is overwritten with the solution.
#[inline(always)]
fn gauss<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) -> bool {
    for k in 0..N {
        let mut p = k;
        let mut best = m[k][k].abs();
        for r in k + 1..N {
            if m[r][k].abs() > best {
                best = m[r][k].abs();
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
        let piv = m[k][k];
        for r in k + 1..N {
            let f = m[r][k] / piv;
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
        b[k] = s / m[k][k];
    }
    b.iter().all(|v| v.is_finite())
}
