//! Real Schur factorization `A = U T Uᵀ` (U orthogonal, T upper quasi-triangular with 1x1 and
//! 2x2 diagonal blocks), reusable across several Lyapunov solves.
//!
//! # Algorithm
//!
//! 0. Range scaling (always, when needed): a matrix whose largest entry is outside
//!    `[2^-459, 2^459]` is multiplied by the power of two that brings it inside, and `T` and
//!    the eigenvalues are multiplied back at the end (LAPACK `dgees`), so entries near
//!    `f64::MAX` or `1e-300` neither overflow the shifts nor underflow the deflation tests.
//! 1. Optional balancing (off by default, [`SchurOptions::balance`]): a diagonal similarity
//!    `B = D⁻¹ A D` with `D` a power-of-two scaling chosen so that the off-diagonal row and
//!    column norms of every index are comparable (EISPACK `balanc` / LAPACK `dgebal` with
//!    `JOB = 'S'`; no permutations). Powers of two make the scaling exact in floating point.
//! 2. Householder reduction to upper Hessenberg form `H = Q₀ᵀ B Q₀` (Golub & Van Loan, *Matrix
//!    Computations*, 4th ed., Alg. 7.4.2); `Q₀` is formed afterwards by backward accumulation
//!    of the reflectors (LAPACK `dorghr`).
//! 3. Francis implicit double-shift QR on `H` with deflation (Golub & Van Loan Alg. 7.5.1/7.5.2),
//!    written after LAPACK `dlahqr`: the "small subdiagonal" test compares `|h(k,k-1)|` with its
//!    neighbours (Ahues & Tisseur criterion), two consecutive small subdiagonals start the sweep
//!    early, exceptional shifts are used after 10 and 20 iterations without deflation, and a
//!    converged 2x2 block is standardized by `dlanv2`: a block with real eigenvalues is split
//!    into two 1x1 blocks, a block with complex eigenvalues `α ± iβ` gets equal diagonal entries
//!    and off-diagonal entries of opposite sign (`b·c < 0`). All orthogonal transformations are
//!    accumulated into `U`. The iteration count is capped
//!    ([`SchurOptions::max_iterations_per_eigenvalue`] × n in total, 30 × n by default, the
//!    EISPACK `hqr` budget); hitting the cap gives [`LtiError::SchurNoConvergence`] instead of a
//!    hang.
//!
//! Between steps 1 and 2, block triangular splitting (on by default,
//! [`SchurOptions::block_triangular`]): the strongly connected components of the nonzero pattern of `A` (edge `i → j` for
//! `a_ij ≠ 0`, Tarjan's algorithm, iterative, O(n²) on the dense pattern), taken in
//! topological order, give a symmetric permutation `P` with `Pᵀ A P` block upper triangular.
//! Each diagonal block is factored by steps 2-3, `A_ii = U_i T_i U_iᵀ`; with
//! `U = P blockdiag(U_i)`, `Uᵀ A U` is quasi-upper-triangular with diagonal blocks `T_i`
//! and off-diagonal blocks `U_iᵀ A_ij U_j`. Exact zeros are what makes a matrix reducible;
//! an irreducible matrix pays only the pattern scan. The Lyapunov solvers then apply `U`
//! block by block ([`RealSchur::block_starts`]). For the paper's closed-loop full car
//! (28 states) the blocks are the 16 mechanical states, the road filters, the Padé chains
//! and the ISO filter: a 16 x 16 Francis iteration instead of a 28 x 28 one.
//!
//! Every entry below the first subdiagonal of `T` is an exact zero, and a nonzero subdiagonal
//! entry `T[(i+1, i)]` marks exactly the 2x2 blocks (complex conjugate pairs).
//!
//! # Why hand-written
//!
//! faer (0.24) keeps its real Schur decomposition internal, and nalgebra's `Schur::new` is known
//! to loop forever on some inputs (nalgebra issues 611, 764, 1528). The kernel here works on the
//! contiguous column-major buffers of `DMatrix` with allocation-free inner loops; [`RealSchur::refactor`]
//! reuses all allocations when the order is unchanged, which is what an optimizer evaluating a
//! closed loop thousands of times needs. faer's public `hessenberg_in_place` was not used: the
//! Hessenberg step is about 1/6 of the flops of the factorization at n = 28 (the QR sweeps
//! dominate), so it cannot decide the benchmark, and it would pull faer and its build time into
//! the crate only for that step.
//!
//! # Speed
//!
//! The crate is compiled for baseline x86-64 (SSE2). The dense kernel (Hessenberg reduction +
//! Francis QR) is instantiated twice, generic over a `pulp::Simd` token: when the CPU has AVX2
//! and FMA, it runs inside `pulp`'s target-feature trampoline (safe code on our side) with
//! explicit 256-bit column updates and fused multiply-adds; otherwise the plain scalar
//! instantiation runs. Both are tested. At n = 28 (random dense matrices of the benches) this
//! and the loop restructuring (row updates of two consecutive reflectors fused, whole-vector
//! column updates, rolling loads in the deflation searches, `dorghr`-style `Q₀`) cut the
//! instruction count from 1.64 M to 0.71 M per factorization (valgrind); the number of QR
//! sweeps is unchanged (≈ 2 per eigenvalue). Aggressive early deflation (a `dlaqr3`-style
//! window without reordering) was tried and did not pay at these orders: it rarely deflates
//! and costs about one sweep per call.

use crate::check;
use crate::error::{LtiError, Result};
use crate::kernels::{frobenius_norm, transpose_square};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Default cap on QR iterations per eigenvalue (LAPACK uses 30 per eigenvalue as well).
pub const DEFAULT_ITERATIONS_PER_EIGENVALUE: usize = 30;

/// Options of the real Schur factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct SchurOptions {
    /// Balance `A` by an exact power-of-two diagonal scaling before the factorization
    /// (default `false`). Then `A = D U T Uᵀ D⁻¹` with `D` = [`RealSchur::scaling`]; the
    /// Lyapunov solvers account for `D`. Improves accuracy for badly scaled matrices.
    pub balance: bool,
    /// Cap on the total number of QR iterations, per eigenvalue (default
    /// [`DEFAULT_ITERATIONS_PER_EIGENVALUE`]); the total budget is this times `n`.
    pub max_iterations_per_eigenvalue: usize,
    /// Exploit a block upper triangular structure hidden by a symmetric permutation (default
    /// `true`): the strongly connected components of the nonzero pattern of `A` give a
    /// permutation `P` with `Pᵀ A P` block upper triangular, and only the diagonal blocks are
    /// factored (see the module docs). Costs an O(n²) pattern scan when `A` is irreducible.
    pub block_triangular: bool,
}

impl Default for SchurOptions {
    fn default() -> Self {
        Self {
            balance: false,
            max_iterations_per_eigenvalue: DEFAULT_ITERATIONS_PER_EIGENVALUE,
            block_triangular: true,
        }
    }
}

impl SchurOptions {
    /// The defaults with balancing switched on or off.
    pub fn balanced(balance: bool) -> Self {
        Self {
            balance,
            ..Self::default()
        }
    }

    /// The defaults with a different iteration cap per eigenvalue.
    pub fn with_max_iterations(max_iterations_per_eigenvalue: usize) -> Self {
        Self {
            max_iterations_per_eigenvalue,
            ..Self::default()
        }
    }

    /// These options with the block-triangular splitting ([`SchurOptions::block_triangular`])
    /// switched on or off.
    pub fn with_block_triangular(self, block_triangular: bool) -> Self {
        Self {
            block_triangular,
            ..self
        }
    }
}

/// A real Schur factorization `A = U T Uᵀ` (or `A = D U T Uᵀ D⁻¹` when balanced).
///
/// ```
/// use lti_core::RealSchur;
/// use nalgebra::dmatrix;
/// let a = dmatrix![0.0, 1.0; -2.0, -3.0]; // eigenvalues -1, -2
/// let s = RealSchur::new(&a)?;
/// assert!(s.is_stable());
/// assert!((s.spectral_abscissa() + 1.0).abs() < 1e-14);
/// let r = s.u() * s.t() * s.u().transpose() - &a;
/// assert!(r.norm() < 1e-14);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct RealSchur {
    pub(crate) t: DMatrix<f64>,
    pub(crate) u: DMatrix<f64>,
    /// `Uᵀ`, kept so that the Lyapunov transforms are plain products.
    pub(crate) ut: DMatrix<f64>,
    /// Real and imaginary parts of the eigenvalues, in the order of the diagonal of `T`.
    pub(crate) wr: Vec<f64>,
    pub(crate) wi: Vec<f64>,
    /// Balancing scaling `D` (all ones when not balanced).
    pub(crate) d: Vec<f64>,
    pub(crate) balanced: bool,
    /// Frobenius norm of `T` (used for the singularity tolerance of the Lyapunov solvers).
    pub(crate) t_norm: f64,
    opts: SchurOptions,
    iterations: usize,
    pub(crate) work: Vec<f64>,
    /// Start offsets of the diagonal blocks of `Pᵀ A P` (plus `n` at the end); `[0, n]` when
    /// `A` is irreducible or the splitting is off.
    pub(crate) block_starts: Vec<usize>,
    scc: Scc,
    /// `true` when the last factorization split `A` into several diagonal blocks; then
    /// `U = P Ub` with `Ub` = [`RealSchur::ub`] block diagonal and `P` from `perm`.
    pub(crate) split: bool,
    /// `Ub = blockdiag(U_i)` (valid when `split`).
    pub(crate) ub: DMatrix<f64>,
    /// `Ubᵀ` (valid when `split`).
    pub(crate) ubt: DMatrix<f64>,
}

impl Default for RealSchur {
    /// The (valid) factorization of the empty 0x0 matrix, to be [`refactor`](RealSchur::refactor)ed.
    fn default() -> Self {
        Self::empty(SchurOptions::default())
    }
}

impl RealSchur {
    fn empty(opts: SchurOptions) -> Self {
        Self {
            t: DMatrix::zeros(0, 0),
            u: DMatrix::zeros(0, 0),
            ut: DMatrix::zeros(0, 0),
            wr: Vec::new(),
            wi: Vec::new(),
            d: Vec::new(),
            balanced: false,
            t_norm: 0.0,
            opts,
            iterations: 0,
            work: Vec::new(),
            block_starts: Vec::new(),
            scc: Scc::default(),
            split: false,
            ub: DMatrix::zeros(0, 0),
            ubt: DMatrix::zeros(0, 0),
        }
    }

    /// Factors `a` with the default options (no balancing, 30 iterations per eigenvalue).
    ///
    /// Errors: [`LtiError::NotSquare`], [`LtiError::NonFinite`] (naming matrix `A`, or `T` when
    /// the iteration overflowed on entries near `f64::MAX`), [`LtiError::SchurNoConvergence`]
    /// when the iteration cap is hit.
    pub fn new(a: &DMatrix<f64>) -> Result<Self> {
        Self::with_options(a, SchurOptions::default())
    }

    /// Factors `a` after balancing it (see [`SchurOptions::balance`]).
    pub fn new_balanced(a: &DMatrix<f64>) -> Result<Self> {
        Self::with_options(a, SchurOptions::balanced(true))
    }

    /// Factors `a` with a different cap on QR iterations per eigenvalue (mainly for tests).
    pub fn with_max_iterations(a: &DMatrix<f64>, per_eigenvalue: usize) -> Result<Self> {
        Self::with_options(a, SchurOptions::with_max_iterations(per_eigenvalue))
    }

    /// Factors `a` with the given options. Later [`refactor`](Self::refactor) calls keep them.
    pub fn with_options(a: &DMatrix<f64>, opts: SchurOptions) -> Result<Self> {
        let mut s = Self::empty(opts);
        s.refactor(a)?;
        Ok(s)
    }

    /// The options this factorization uses.
    pub fn options(&self) -> SchurOptions {
        self.opts
    }

    /// Refactors a new matrix of any size with the stored options. Allocates nothing when the
    /// order is unchanged. On error the factorization is left in an unspecified but valid
    /// state (refactor again before solving).
    pub fn refactor(&mut self, a: &DMatrix<f64>) -> Result<()> {
        let n = check::square("A", a)?;
        check::finite("A", a)?;
        if self.t.nrows() != n {
            // (`t` is overwritten with A below; a clone avoids zero-filling it first.)
            self.t = a.clone();
            self.u = DMatrix::zeros(n, n);
            self.ut = DMatrix::zeros(n, n);
        }
        self.wr.resize(n, 0.0);
        self.wi.resize(n, 0.0);
        self.d.resize(n, 1.0);
        self.work.resize(dense_scratch_len(n), 0.0);
        self.t.as_mut_slice().copy_from_slice(a.as_slice());
        self.d.iter_mut().for_each(|v| *v = 1.0);
        // Entries far from 1 in magnitude are brought into range first (see `range_exponent`);
        // T and the eigenvalues are scaled back at the end.
        let range_exp = range_exponent(a.amax());
        if range_exp != 0 {
            let s = 2f64.powi(range_exp);
            self.t.as_mut_slice().iter_mut().for_each(|v| *v *= s);
        }
        self.balanced = self.opts.balance;
        if self.balanced {
            balance(self.t.as_mut_slice(), n, &mut self.d);
        }
        let cap = self.opts.max_iterations_per_eigenvalue.saturating_mul(n);
        self.block_starts.clear();
        // A matrix without a single zero entry is irreducible: skip the (branchy) SCC search
        // after one vectorized pass.
        let has_zero = self
            .t
            .as_slice()
            .iter()
            .fold(false, |acc, &x| acc | (x == 0.0));
        let nblocks = if self.opts.block_triangular && n > 2 && has_zero {
            self.scc.run(self.t.as_slice(), n, &mut self.block_starts)
        } else {
            1
        };
        self.split = nblocks > 1;
        let res = if self.split {
            if self.ub.nrows() != n {
                self.ub = DMatrix::zeros(n, n);
                self.ubt = DMatrix::zeros(n, n);
            }
            self.factor_blocks(n, cap)
        } else {
            self.block_starts.clear();
            self.block_starts.extend_from_slice(&[0, n]);
            let h = self.t.as_mut_slice();
            factor_dense(
                h,
                self.u.as_mut_slice(),
                n,
                &mut self.work,
                &mut self.wr,
                &mut self.wi,
                cap,
            )
        };
        if let Ok(its) = res {
            self.iterations = its;
        }
        if let Err((iterations, row)) = res {
            // Leave a consistent (if meaningless) state: no eigenvalues claim stability.
            self.wr.iter_mut().for_each(|v| *v = f64::NAN);
            return Err(LtiError::SchurNoConvergence { n, iterations, row });
        }
        if range_exp != 0 {
            // Exact (powers of two) unless an entry over- or underflows on the way back.
            let s = 2f64.powi(-range_exp);
            for v in self
                .t
                .as_mut_slice()
                .iter_mut()
                .chain(self.wr.iter_mut())
                .chain(self.wi.iter_mut())
            {
                *v *= s;
            }
        }
        // Overflow (entries near f64::MAX whose Schur form does not fit in f64) must not leak
        // out as ∞ or NaN. A finite Frobenius norm implies finite entries; the entrywise check
        // runs otherwise. (Finite T means finite eigenvalues: a real one is a diagonal entry,
        // a complex pair's `|β| = √|b c| ≤ max(|b|, |c|)` for its off-diagonal entries b, c.)
        self.t_norm = frobenius_norm(self.t.as_slice());
        if !self.t_norm.is_finite() {
            if let Err(e) = check::finite("T (Schur factor; input too large?)", &self.t) {
                self.wr.iter_mut().for_each(|v| *v = f64::NAN);
                return Err(e);
            }
        }
        transpose_square(self.u.as_slice(), self.ut.as_mut_slice(), n);
        if self.split {
            transpose_square(self.ub.as_slice(), self.ubt.as_mut_slice(), n);
        }
        Ok(())
    }

    /// Factors the block upper triangular `Pᵀ A P` block by block. On entry `t` holds `A`
    /// (balanced), `scc.perm` the permutation and `block_starts` the block offsets.
    fn factor_blocks(
        &mut self,
        n: usize,
        cap: usize,
    ) -> std::result::Result<usize, (usize, usize)> {
        let perm = &self.scc.perm;
        // B = Pᵀ A P: B[r, c] = A[perm[r], perm[c]], built in `scratch`, then copied to `t`.
        let scratch = &mut self.scc.fbuf;
        scratch.resize(3 * n * n + dense_scratch_len(n), 0.0);
        let (b, rest) = scratch.split_at_mut(n * n);
        let a = self.t.as_slice();
        for c in 0..n {
            let src = &a[perm[c] * n..(perm[c] + 1) * n];
            for (dst, &pr) in b[c * n..(c + 1) * n].iter_mut().zip(perm.iter()) {
                *dst = src[pr];
            }
        }
        let t = self.t.as_mut_slice();
        t.copy_from_slice(b);
        let u = self.u.as_mut_slice();
        u.iter_mut().for_each(|x| *x = 0.0);
        let ub = self.ub.as_mut_slice();
        ub.iter_mut().for_each(|x| *x = 0.0);
        let (hb, rest) = rest.split_at_mut(n * n);
        let (zb, rest) = rest.split_at_mut(n * n);
        let ws = rest;
        let mut total = 0usize;
        for blk in self.block_starts.windows(2) {
            let (o, e) = (blk[0], blk[1]);
            let s = e - o;
            if s == 1 {
                self.wr[o] = t[o * n + o];
                self.wi[o] = 0.0;
                u[o * n + perm[o]] = 1.0;
                ub[o * n + o] = 1.0;
                continue;
            }
            // Factor the diagonal block B_ii = U_i T_i U_iᵀ in a contiguous s x s buffer.
            let hb = &mut hb[..s * s];
            let zb = &mut zb[..s * s];
            for c in 0..s {
                hb[c * s..(c + 1) * s].copy_from_slice(&t[(o + c) * n + o..(o + c) * n + e]);
            }
            let its = factor_dense(
                hb,
                zb,
                s,
                &mut ws[..dense_scratch_len(s)],
                &mut self.wr[o..e],
                &mut self.wi[o..e],
                cap - total,
            )
            .map_err(|(its, row)| (total + its, o + row))?;
            total += its;
            for c in 0..s {
                t[(o + c) * n + o..(o + c) * n + e].copy_from_slice(&hb[c * s..(c + 1) * s]);
            }
            // Rows o..e of the columns right of the block: U_iᵀ B[i, j].
            for col in t[e * n..].chunks_exact_mut(n) {
                let x = &mut ws[..s];
                for (xk, zk) in x.iter_mut().zip(zb.chunks_exact(s)) {
                    *xk = zk.iter().zip(&col[o..e]).map(|(p, q)| p * q).sum();
                }
                col[o..e].copy_from_slice(x);
            }
            // Columns o..e of the rows above the block: B[k, i] U_i (into `b` as scratch).
            if o > 0 {
                let out = &mut b[..o * s];
                out.iter_mut().for_each(|x| *x = 0.0);
                for (oc, zc) in out.chunks_exact_mut(o).zip(zb.chunks_exact(s)) {
                    for (k, &zkc) in zc.iter().enumerate() {
                        let src = &t[(o + k) * n..(o + k) * n + o];
                        for (y, &v) in oc.iter_mut().zip(src) {
                            *y += zkc * v;
                        }
                    }
                }
                for (c, oc) in out.chunks_exact(o).enumerate() {
                    t[(o + c) * n..(o + c) * n + o].copy_from_slice(oc);
                }
            }
            // U = P blockdiag(U_i): U[perm[o + r], o + c] = U_i[r, c].
            for c in 0..s {
                let ucol = &mut u[(o + c) * n..(o + c + 1) * n];
                for r in 0..s {
                    ucol[perm[o + r]] = zb[c * s + r];
                }
                ub[(o + c) * n + o..(o + c) * n + e].copy_from_slice(&zb[c * s..(c + 1) * s]);
            }
        }
        Ok(total)
    }

    /// Start offsets of the diagonal blocks the last factorization split `A` into, followed by
    /// `n` (`[0, n]` when it factored `A` as a whole; see [`SchurOptions::block_triangular`]).
    /// Block `k` covers the diagonal positions `starts[k]..starts[k + 1]` of `T`.
    pub fn block_starts(&self) -> &[usize] {
        &self.block_starts
    }

    /// The permutation of the last split factorization: position `r` of `Pᵀ A P` is index
    /// `perm[r]` of `A` (meaningful only when `split`).
    pub(crate) fn perm(&self) -> &[usize] {
        &self.scc.perm
    }

    /// Order `n` of the factored matrix.
    pub fn n(&self) -> usize {
        self.t.nrows()
    }

    /// The quasi-triangular factor `T` (exact zeros below the subdiagonal; a nonzero
    /// `T[(i+1, i)]` marks a standardized 2x2 block of a complex conjugate pair).
    pub fn t(&self) -> &DMatrix<f64> {
        &self.t
    }

    /// The orthogonal factor `U` (of the balanced matrix `D⁻¹ A D` when balanced).
    pub fn u(&self) -> &DMatrix<f64> {
        &self.u
    }

    /// Number of Francis double-shift QR sweeps the last factorization took (a diagnostic).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// `true` when this factorization was computed with balancing.
    pub fn is_balanced(&self) -> bool {
        self.balanced
    }

    /// The diagonal of the balancing scaling `D` (`A = D U T Uᵀ D⁻¹`); all ones when not
    /// balanced. Entries are powers of two.
    pub fn scaling(&self) -> &[f64] {
        &self.d
    }

    /// Eigenvalues read off the diagonal blocks of `T`, in the order of the blocks; a complex
    /// pair appears as `α + iβ, α − iβ` with `β > 0`.
    pub fn eigenvalues(&self) -> Vec<Complex64> {
        self.wr
            .iter()
            .zip(&self.wi)
            .map(|(&re, &im)| Complex64::new(re, im))
            .collect()
    }

    /// Real parts of the eigenvalues, in the order of the diagonal of `T` (no allocation).
    pub fn eigenvalues_re(&self) -> &[f64] {
        &self.wr
    }

    /// Imaginary parts of the eigenvalues, in the order of the diagonal of `T` (no allocation).
    pub fn eigenvalues_im(&self) -> &[f64] {
        &self.wi
    }

    /// Largest real part of the eigenvalues (`-inf` for an empty matrix). O(n), no allocation.
    pub fn spectral_abscissa(&self) -> f64 {
        self.wr.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// `true` when every eigenvalue has a strictly negative real part. O(n), no allocation.
    pub fn is_stable(&self) -> bool {
        self.wr.iter().all(|&v| v < 0.0)
    }

    /// `true` when every eigenvalue has real part `< -margin` (e.g. a stability margin for
    /// an optimizer that treats nearly unstable loops as infeasible).
    pub fn is_stable_with_margin(&self, margin: f64) -> bool {
        self.wr.iter().all(|&v| v < -margin)
    }
}

/// Scratch of the strongly-connected-components search (Tarjan, iterative) and of the
/// block-wise factorization; kept across refactors so that nothing is allocated when the order
/// is unchanged.
#[derive(Debug, Clone, Default)]
struct Scc {
    index: Vec<usize>,
    low: Vec<usize>,
    next: Vec<usize>,
    stack: Vec<usize>,
    call: Vec<usize>,
    comp: Vec<usize>,
    on_stack: Vec<bool>,
    count: Vec<usize>,
    /// The permutation: position `r` of `Pᵀ A P` is row/column `perm[r]` of `A`.
    perm: Vec<usize>,
    fbuf: Vec<f64>,
}

impl Scc {
    /// Strongly connected components of the graph with an edge `i → j` for every off-diagonal
    /// `a[i, j] ≠ 0` (column-major `n x n`). Fills `perm` so that `Pᵀ A P` is block upper
    /// triangular with the components as diagonal blocks, in topological order (original order
    /// inside a block), and `starts` with the block offsets followed by `n`. Returns the number
    /// of blocks.
    fn run(&mut self, a: &[f64], n: usize, starts: &mut Vec<usize>) -> usize {
        const UNSEEN: usize = usize::MAX;
        self.index.clear();
        self.index.resize(n, UNSEEN);
        self.low.resize(n, 0);
        self.next.resize(n, 0);
        self.comp.resize(n, 0);
        self.on_stack.clear();
        self.on_stack.resize(n, false);
        self.stack.clear();
        self.call.clear();
        let mut counter = 0;
        let mut ncomp = 0;
        for root in 0..n {
            if self.index[root] != UNSEEN {
                continue;
            }
            self.index[root] = counter;
            self.low[root] = counter;
            counter += 1;
            self.next[root] = 0;
            self.stack.push(root);
            self.on_stack[root] = true;
            self.call.push(root);
            while let Some(&v) = self.call.last() {
                let mut child = None;
                while self.next[v] < n {
                    let w = self.next[v];
                    self.next[v] += 1;
                    if w == v || a[w * n + v] == 0.0 {
                        continue;
                    }
                    if self.index[w] == UNSEEN {
                        child = Some(w);
                        break;
                    }
                    if self.on_stack[w] {
                        self.low[v] = self.low[v].min(self.index[w]);
                    }
                }
                if let Some(w) = child {
                    self.index[w] = counter;
                    self.low[w] = counter;
                    counter += 1;
                    self.next[w] = 0;
                    self.stack.push(w);
                    self.on_stack[w] = true;
                    self.call.push(w);
                    continue;
                }
                self.call.pop();
                if let Some(&p) = self.call.last() {
                    self.low[p] = self.low[p].min(self.low[v]);
                }
                if self.low[v] == self.index[v] {
                    while let Some(x) = self.stack.pop() {
                        self.on_stack[x] = false;
                        self.comp[x] = ncomp;
                        if x == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
        // Tarjan emits a component after every component reachable from it: reverse the order
        // so that edges go from earlier to later blocks (block upper triangular).
        self.count.clear();
        self.count.resize(ncomp + 1, 0);
        for &c in &self.comp[..n] {
            self.count[ncomp - c] += 1;
        }
        starts.clear();
        let mut acc = 0;
        for k in 0..ncomp {
            starts.push(acc);
            let c = self.count[k + 1];
            self.count[k + 1] = acc;
            acc += c;
        }
        starts.push(n);
        self.perm.resize(n, 0);
        for v in 0..n {
            let b = ncomp - 1 - self.comp[v];
            self.perm[self.count[b + 1]] = v;
            self.count[b + 1] += 1;
        }
        ncomp
    }
}

/// Diagonal balancing by powers of two (EISPACK `balanc`, scaling only). On return
/// `h ← D⁻¹ h D` and `d` holds the diagonal of `D`.
fn balance(h: &mut [f64], n: usize, d: &mut [f64]) {
    const RADIX: f64 = 2.0;
    const RADIX2: f64 = RADIX * RADIX;
    // Keep the scaled entries far from overflow and underflow.
    const SFMIN: f64 = 1e-250;
    const SFMAX: f64 = 1e250;
    // Each sweep either improves the balance by 5 % or stops; the cap only guards termination.
    for _sweep in 0..200 {
        let mut noconv = false;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += h[i * n + j].abs();
                    r += h[j * n + i].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g && f < SFMAX && c * RADIX2 < SFMAX {
                f *= RADIX;
                c *= RADIX2;
            }
            g = r * RADIX;
            while c >= g && f > SFMIN {
                f /= RADIX;
                c /= RADIX2;
            }
            if (c + r) / f < 0.95 * s {
                let new_d = d[i] * f;
                if !(SFMIN..=SFMAX).contains(&new_d) {
                    continue;
                }
                noconv = true;
                d[i] = new_d;
                let g = 1.0 / f;
                // row i times 1/f, column i times f
                for j in 0..n {
                    h[j * n + i] *= g;
                }
                for v in &mut h[i * n..(i + 1) * n] {
                    *v *= f;
                }
            }
        }
        if !noconv {
            break;
        }
    }
}

/// `a·b + c` in the kernels: fused (one rounding, one instruction) in the AVX2+FMA
/// instantiation, a plain multiply and add in the scalar one (`f64::mul_add` without hardware
/// FMA is a slow libm call). Only `pulp::Scalar` and `pulp::x86::V3` (which has FMA) are used.
#[inline(always)]
fn madd<S: pulp::Simd>(a: f64, b: f64, c: f64) -> f64 {
    if S::IS_SCALAR {
        a * b + c
    } else {
        a.mul_add(b, c)
    }
}

/// The largest entry of the matrix the iteration sees is kept in `[2^-BIGNUM_EXP, 2^BIGNUM_EXP]`
/// = `[2^-459, 2^459]` (≈ 6.7e-139 to 1.5e138), LAPACK `dgees`'s range (`SMLNUM = √safmin / ε
/// = 2^-511 / 2^-52`, `BIGNUM = 1 / SMLNUM`), so that the shifts, the 2x2 standardizations and
/// the deflation tests neither overflow nor lose everything to underflow.
const BIGNUM_EXP: i32 = 459;

/// The power of two `e` that brings `amax = max |a_ij|` into `[2^-BIGNUM_EXP, 2^BIGNUM_EXP]`
/// (`0` when it is already there, or zero); `A` is factored as `2^e A` and `T` and the
/// eigenvalues are scaled back by `2^-e` (LAPACK `dgees` does the same with `dlascl`).
fn range_exponent(amax: f64) -> i32 {
    if amax == 0.0 || !amax.is_finite() {
        return 0;
    }
    let l = amax.log2();
    if l > BIGNUM_EXP as f64 {
        BIGNUM_EXP - l.ceil() as i32
    } else if l < -(BIGNUM_EXP as f64) {
        -BIGNUM_EXP - l.floor() as i32
    } else {
        0
    }
}

/// The arguments of [`hessenberg`] + [`francis`] on one dense block, as a callable for
/// `pulp`'s target-feature trampoline.
struct DenseKernel<'a, S> {
    simd: S,
    h: &'a mut [f64],
    z: &'a mut [f64],
    n: usize,
    ws: &'a mut [f64],
    wr: &'a mut [f64],
    wi: &'a mut [f64],
    cap: usize,
}

impl<S: pulp::Simd> pulp::NullaryFnOnce for DenseKernel<'_, S> {
    type Output = std::result::Result<usize, (usize, usize)>;

    #[inline(always)]
    fn call(self) -> Self::Output {
        let (w1, rest) = self.ws.split_at_mut(self.n);
        let (w2, rest) = rest.split_at_mut(self.n);
        let (w3, rest) = rest.split_at_mut(self.n);
        hessenberg(self.simd, self.h, self.z, self.n, w1, w2, w3);
        francis(
            self.simd, self.h, self.z, self.n, self.wr, self.wi, self.cap, rest,
        )
    }
}

/// Length of the scratch [`factor_dense`] needs for order `n`: two vectors for the Hessenberg
/// reduction, then the reflectors of one QR sweep (3n) and the transposed block of the rows of
/// the active window right of it (at most n²/4 entries; n² for simplicity).
fn dense_scratch_len(n: usize) -> usize {
    5 * n + n * n
}

/// Hessenberg reduction and Francis QR of the dense column-major `n x n` block `h`
/// (`z ← Q`, see [`hessenberg`] and [`francis`]).
///
/// Runtime dispatch: the crate is compiled for baseline x86-64 (SSE2), but the kernels are
/// 2-3x faster with 256-bit vectors and fused multiply-adds. When the CPU has AVX2 and FMA
/// (`pulp::x86::V3`), the whole kernel (every callee is `#[inline(always)]`) is instantiated
/// inside `pulp`'s `#[target_feature(enable = "avx2,fma,...")]` trampoline, which keeps this
/// crate free of `unsafe`; otherwise the plain instantiation runs.
fn factor_dense(
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    ws: &mut [f64],
    wr: &mut [f64],
    wi: &mut [f64],
    cap: usize,
) -> std::result::Result<usize, (usize, usize)> {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        return simd.vectorize(DenseKernel {
            simd,
            h,
            z,
            n,
            ws,
            wr,
            wi,
            cap,
        });
    }
    pulp::NullaryFnOnce::call(DenseKernel {
        simd: pulp::Scalar,
        h,
        z,
        n,
        ws,
        wr,
        wi,
        cap,
    })
}

/// Householder reduction of the column-major `n x n` matrix `h` to upper Hessenberg form,
/// `h ← Qᵀ h Q`, with `u ← Q`. `w`, `v` and `taus` are scratch vectors of length `n`.
///
/// `Q = H₀ H₁ ⋯ H_{n−3}` is formed after the reduction by backward accumulation (LAPACK
/// `dorghr`/`dorg2r`): `H_k` is applied from the left to the trailing block only, where the
/// partial product is not the identity, which takes 2/3 of the flops of accumulating `Q`
/// during the reduction. The reflector vectors are kept below the subdiagonal of `h` until
/// then.
#[inline(always)]
fn hessenberg<S: pulp::Simd>(
    simd: S,
    h: &mut [f64],
    u: &mut [f64],
    n: usize,
    w: &mut [f64],
    v: &mut [f64],
    taus: &mut [f64],
) {
    u.iter_mut().for_each(|x| *x = 0.0);
    for i in 0..n {
        u[i * n + i] = 1.0;
    }
    if n < 3 {
        return;
    }
    for k in 0..n - 2 {
        let m = n - k - 1; // length of the Householder vector (rows k+1..n)
        let colk = &mut h[k * n + k + 1..(k + 1) * n];
        let alpha = colk[0];
        let xnorm = frobenius_norm(&colk[1..]);
        taus[k] = 0.0;
        if xnorm == 0.0 {
            continue;
        }
        let beta = -alpha.hypot(xnorm).copysign(alpha);
        let tau = (beta - alpha) / beta;
        let scal = 1.0 / (alpha - beta);
        let v = &mut v[..m];
        v[0] = 1.0;
        for (vi, xi) in v[1..].iter_mut().zip(colk[1..].iter_mut()) {
            *vi = *xi * scal;
            *xi = *vi; // kept for the accumulation of Q
        }
        colk[0] = beta;
        taus[k] = tau;
        // Left: H[k+1.., j] -= tau v (vᵀ H[k+1.., j]) for j > k.
        reflect_left_cols(simd, &mut h[(k + 1) * n..], n, k + 1, v, tau);
        // Right: H[:, k+1..] -= tau (H[:, k+1..] v) vᵀ.
        apply_right(simd, h, n, k + 1, v, tau, w);
    }
    // Q = H₀ (H₁ (⋯ H_{n−3})): H_k touches rows and columns k+1..n only.
    for k in (0..n - 2).rev() {
        let tau = taus[k];
        if tau == 0.0 {
            continue;
        }
        let m = n - k - 1;
        let v = &mut v[..m];
        v[0] = 1.0;
        v[1..].copy_from_slice(&h[k * n + k + 2..(k + 1) * n]);
        reflect_left_cols(simd, &mut u[(k + 1) * n..], n, k + 1, v, tau);
    }
    for k in 0..n - 2 {
        h[k * n + k + 2..(k + 1) * n]
            .iter_mut()
            .for_each(|x| *x = 0.0);
    }
}

/// `(I − τ v vᵀ)` from the left on rows `r0..r0+len(v)` of every column of the column-major
/// block `cols` (columns of length `n`).
#[inline(always)]
fn reflect_left_cols<S: pulp::Simd>(
    simd: S,
    cols: &mut [f64],
    n: usize,
    r0: usize,
    v: &[f64],
    tau: f64,
) {
    let len = v.len();
    let (vh, vt) = S::as_simd_f64s(v);
    let (nh, nt) = (vh.len(), vt.len());
    let zero = simd.splat_f64s(0.0);
    // Two columns per pass (shares the loads of v, halves the loop overhead).
    let mut pairs = cols.chunks_exact_mut(2 * n);
    for pair in &mut pairs {
        let (ca, cb) = pair.split_at_mut(n);
        let (ah, at) = S::as_mut_simd_f64s(&mut ca[r0..r0 + len]);
        let (bh, bt) = S::as_mut_simd_f64s(&mut cb[r0..r0 + len]);
        let (ah, at, bh, bt) = (&mut ah[..nh], &mut at[..nt], &mut bh[..nh], &mut bt[..nt]);
        let (mut acc_a, mut acc_b) = (zero, zero);
        for j in 0..nh {
            acc_a = simd.mul_add_e_f64s(ah[j], vh[j], acc_a);
            acc_b = simd.mul_add_e_f64s(bh[j], vh[j], acc_b);
        }
        let (mut da, mut db) = (simd.reduce_sum_f64s(acc_a), simd.reduce_sum_f64s(acc_b));
        for j in 0..nt {
            da = madd::<S>(at[j], vt[j], da);
            db = madd::<S>(bt[j], vt[j], db);
        }
        let (da, db) = (-tau * da, -tau * db);
        let (sa, sb) = (simd.splat_f64s(da), simd.splat_f64s(db));
        for j in 0..nh {
            ah[j] = simd.mul_add_e_f64s(sa, vh[j], ah[j]);
            bh[j] = simd.mul_add_e_f64s(sb, vh[j], bh[j]);
        }
        for j in 0..nt {
            at[j] = madd::<S>(da, vt[j], at[j]);
            bt[j] = madd::<S>(db, vt[j], bt[j]);
        }
    }
    if let Some(col) = pairs.into_remainder().get_mut(..n) {
        let (ah, at) = S::as_mut_simd_f64s(&mut col[r0..r0 + len]);
        let (ah, at) = (&mut ah[..nh], &mut at[..nt]);
        let mut acc = zero;
        for j in 0..nh {
            acc = simd.mul_add_e_f64s(ah[j], vh[j], acc);
        }
        let mut d = simd.reduce_sum_f64s(acc);
        for j in 0..nt {
            d = madd::<S>(at[j], vt[j], d);
        }
        let d = -tau * d;
        let sd = simd.splat_f64s(d);
        for j in 0..nh {
            ah[j] = simd.mul_add_e_f64s(sd, vh[j], ah[j]);
        }
        for j in 0..nt {
            at[j] = madd::<S>(d, vt[j], at[j]);
        }
    }
}

/// `M[:, c0..c0+len(v)] -= tau (M[:, c0..] v) vᵀ` on a column-major `n x n` matrix.
#[inline(always)]
fn apply_right<S: pulp::Simd>(
    simd: S,
    m: &mut [f64],
    n: usize,
    c0: usize,
    v: &[f64],
    tau: f64,
    w: &mut [f64],
) {
    let w = &mut w[..n];
    w.iter_mut().for_each(|x| *x = 0.0);
    let cols = &mut m[c0 * n..(c0 + v.len()) * n];
    // w = M v, four columns per pass over w.
    let mut quads = cols.chunks_exact(4 * n);
    let mut vq = v.chunks_exact(4);
    for (q, vv) in (&mut quads).zip(&mut vq) {
        let (a, rest) = q.split_at(n);
        let (b, rest) = rest.split_at(n);
        let (c, d) = rest.split_at(n);
        let (wh, wt) = S::as_mut_simd_f64s(w);
        let (ah, at) = S::as_simd_f64s(a);
        let (bh, bt) = S::as_simd_f64s(b);
        let (ch, ct) = S::as_simd_f64s(c);
        let (dh, dt) = S::as_simd_f64s(d);
        let (s0, s1) = (simd.splat_f64s(vv[0]), simd.splat_f64s(vv[1]));
        let (s2, s3) = (simd.splat_f64s(vv[2]), simd.splat_f64s(vv[3]));
        for ((((y, xa), xb), xc), xd) in wh.iter_mut().zip(ah).zip(bh).zip(ch).zip(dh) {
            let acc = simd.mul_add_e_f64s(s0, *xa, *y);
            let acc = simd.mul_add_e_f64s(s1, *xb, acc);
            let acc = simd.mul_add_e_f64s(s2, *xc, acc);
            *y = simd.mul_add_e_f64s(s3, *xd, acc);
        }
        for ((((y, xa), xb), xc), xd) in wt.iter_mut().zip(at).zip(bt).zip(ct).zip(dt) {
            let acc = madd::<S>(vv[0], *xa, *y);
            let acc = madd::<S>(vv[1], *xb, acc);
            let acc = madd::<S>(vv[2], *xc, acc);
            *y = madd::<S>(vv[3], *xd, acc);
        }
    }
    for (col, &vl) in quads.remainder().chunks_exact(n).zip(vq.remainder()) {
        axpy(simd, vl, col, w);
    }
    // M[:, j] -= (tau v_j) w, two columns per pass over w.
    let (wh, wt) = S::as_simd_f64s(w);
    let mut pairs = cols.chunks_exact_mut(2 * n);
    let mut vp = v.chunks_exact(2);
    for (pair, vv) in (&mut pairs).zip(&mut vp) {
        let (ca, cb) = pair.split_at_mut(n);
        let (ah, at) = S::as_mut_simd_f64s(ca);
        let (bh, bt) = S::as_mut_simd_f64s(cb);
        let (ah, at) = (&mut ah[..wh.len()], &mut at[..wt.len()]);
        let (bh, bt) = (&mut bh[..wh.len()], &mut bt[..wt.len()]);
        let (da, db) = (-tau * vv[0], -tau * vv[1]);
        let (sa, sb) = (simd.splat_f64s(da), simd.splat_f64s(db));
        for j in 0..wh.len() {
            ah[j] = simd.mul_add_e_f64s(sa, wh[j], ah[j]);
            bh[j] = simd.mul_add_e_f64s(sb, wh[j], bh[j]);
        }
        for j in 0..wt.len() {
            at[j] = madd::<S>(da, wt[j], at[j]);
            bt[j] = madd::<S>(db, wt[j], bt[j]);
        }
    }
    for (col, &vl) in pairs
        .into_remainder()
        .chunks_exact_mut(n)
        .zip(vp.remainder())
    {
        axpy(simd, -tau * vl, w, col);
    }
}

/// `y ← a x + y` for slices of equal length (explicit SIMD head, scalar tail).
#[inline(always)]
fn axpy<S: pulp::Simd>(simd: S, a: f64, x: &[f64], y: &mut [f64]) {
    let (yh, yt) = S::as_mut_simd_f64s(y);
    let (xh, xt) = S::as_simd_f64s(x);
    let va = simd.splat_f64s(a);
    for (yv, xv) in yh.iter_mut().zip(xh) {
        *yv = simd.mul_add_e_f64s(va, *xv, *yv);
    }
    for (yv, xv) in yt.iter_mut().zip(xt) {
        *yv = madd::<S>(a, *xv, *yv);
    }
}

/// Householder reflector of order 2 or 3 (LAPACK `dlarfg`): returns `tau` and overwrites
/// `v = [α, x...]` with `[β, v₂, v₃]` such that `(I − τ [1 v₂ v₃]ᵀ[1 v₂ v₃]) [α x]ᵀ = [β 0 0]ᵀ`.
#[inline(always)]
fn larfg(v: &mut [f64; 3], nr: usize) -> f64 {
    let alpha = v[0];
    let x2 = if nr == 3 {
        v[1] * v[1] + v[2] * v[2]
    } else {
        v[1] * v[1]
    };
    if x2 == 0.0 && v[1] == 0.0 && (nr < 3 || v[2] == 0.0) {
        return 0.0;
    }
    // sqrt of the sum of squares is much cheaper than `hypot`; fall back to `hypot` only when
    // the squares over- or underflow.
    let mut r = (alpha * alpha + x2).sqrt();
    if !(r.is_finite() && r > 1e-150) {
        let xnorm = if nr == 3 {
            v[1].hypot(v[2])
        } else {
            v[1].abs()
        };
        r = alpha.hypot(xnorm);
    }
    let beta = -r.copysign(alpha);
    let tau = (beta - alpha) / beta;
    let scal = 1.0 / (alpha - beta);
    v[1] *= scal;
    if nr == 3 {
        v[2] *= scal;
    }
    v[0] = beta;
    tau
}

/// Francis double-shift QR (LAPACK `dlahqr` with `WANTT = WANTZ = true`) on the column-major
/// upper Hessenberg `h` (exact zeros below the subdiagonal, as [`hessenberg`] leaves them),
/// accumulating into `z`. Fills the eigenvalues `wr + i wi`.
/// Errors with `(iterations, active row)` when the total iteration budget `cap` is exhausted.
#[inline(always)]
fn francis<S: pulp::Simd>(
    simd: S,
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    wr: &mut [f64],
    wi: &mut [f64],
    cap: usize,
    scratch: &mut [f64],
) -> std::result::Result<usize, (usize, usize)> {
    if n == 0 {
        return Ok(0);
    }
    // (Entries below the subdiagonal are exact zeros: `hessenberg` leaves them so.)
    if n == 1 {
        wr[0] = h[0];
        wi[0] = 0.0;
        return Ok(0);
    }
    const DAT1: f64 = 0.75;
    const DAT2: f64 = -0.4375;
    const KEXSH: usize = 10;
    // Below this the unscaled screen of the two-small-subdiagonals test may have underflowed.
    const SCREEN_MIN: f64 = 1e-280;
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);
    let idx = |r: usize, c: usize| c * n + r;

    let mut total = 0usize;
    let mut kdefl = 0usize;
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        // Iterate until a 1x1 or 2x2 block splits off at the bottom of the active window.
        loop {
            // Look for a single small subdiagonal element.
            // (The diagonal entry h(k, k) is carried over from the previous k; h(k-1, k-1)
            // and h(k, k-1) are adjacent in memory.)
            // The entries read are also copied to the scratch `dg`, `sb` for the
            // bulge-start search below.
            let mut k = i;
            let mut dk = h[idx(i, i)];
            let (dg, rest) = scratch.split_at_mut(n);
            let sb = &mut rest[..n];
            dg[i] = dk;
            while k > l {
                let pair = &h[idx(k - 1, k - 1)..idx(k - 1, k - 1) + 2];
                let (dk1, hkk1) = (pair[0], pair[1].abs());
                dg[k - 1] = dk1;
                sb[k] = pair[1];
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = dk1.abs() + dk.abs();
                if tst == 0.0 {
                    if k >= 2 {
                        tst += h[idx(k - 1, k - 2)].abs();
                    }
                    if k + 1 < n {
                        tst += h[idx(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let hk1k = h[idx(k - 1, k)].abs();
                    let ab = hkk1.max(hk1k);
                    let ba = hkk1.min(hk1k);
                    let hkk = h[idx(k, k)].abs();
                    let dif = (h[idx(k - 1, k - 1)] - h[idx(k, k)]).abs();
                    let aa = hkk.max(dif);
                    let bb = hkk.min(dif);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                dk = dk1;
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[idx(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                break; // converged: 1x1 (l == i) or 2x2 (l == i - 1)
            }
            if total >= cap {
                return Err((total, i));
            }
            total += 1;
            kdefl += 1;

            // Shifts.
            let (mut h11, mut h12, mut h21, mut h22);
            if kdefl % (2 * KEXSH) == 0 {
                // Exceptional shift at the bottom.
                let s = h[idx(i, i - 1)].abs() + h[idx(i - 1, i - 2)].abs();
                h11 = DAT1 * s + h[idx(i, i)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else if kdefl % KEXSH == 0 {
                // Exceptional shift at the top.
                let s = h[idx(l + 1, l)].abs() + h[idx(l + 2, l + 1)].abs();
                h11 = DAT1 * s + h[idx(l, l)];
                h12 = DAT2 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[idx(i - 1, i - 1)];
                h21 = h[idx(i, i - 1)];
                h12 = h[idx(i - 1, i)];
                h22 = h[idx(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                h11 /= s;
                h21 /= s;
                h12 /= s;
                h22 /= s;
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    // Complex conjugate shifts.
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    // Real shifts: use the one closer to h22 twice.
                    let a = tr + rtdisc;
                    let b = tr - rtdisc;
                    let r = if (a - h22).abs() <= (b - h22).abs() {
                        a * s
                    } else {
                        b * s
                    };
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }

            // Look for two consecutive small subdiagonal elements.
            //
            // dlahqr computes the (scaled) first column `v` of the shift polynomial at every
            // candidate m and tests whether `h(m, m-1)·(|v₂| + |v₃|)` is negligible against
            // `|v₁|·(...)`. The test is homogeneous in `v`, so it is screened first without
            // the three divisions of the scaling; the scaled test decides whenever the
            // screen is not clearly negative or not safely finite (the screen would only
            // disagree with it within rounding of a heuristic threshold).
            let start_vector = |h: &[f64], m: usize| -> [f64; 3] {
                let h21s = h[idx(m + 1, m)];
                let hmm = h[idx(m, m)];
                let s = (hmm - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                let mut v = [
                    h21s * h[idx(m, m + 1)] + (hmm - rt1r) * ((hmm - rt2r) / s) - rt1i * (rt2i / s),
                    h21s * (hmm + h[idx(m + 1, m + 1)] - rt1r - rt2r),
                    h21s * h[idx(m + 2, m + 1)],
                ];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                v
            };
            let mut m = i - 2;
            if m > l {
                // The screen of every candidate m is computed first in one branch-free pass
                // over gathered copies of the diagonal (dg), subdiagonal (sb: sb[k] =
                // h(k, k-1)) and superdiagonal (sp: sp[k] = h(k, k+1)), which vectorizes;
                // then the candidates are visited from m = i-2 down as before, the scaled
                // test deciding. Same arithmetic as the scalar screen, entry by entry.
                // (dg and sb were filled by the deflation search, which covered l..=i.)
                let (dg, rest) = scratch.split_at_mut(n);
                let (sb, rest) = rest.split_at_mut(n);
                let (sp, rest) = rest.split_at_mut(n);
                let flags = &mut rest[..n];
                for k in l + 1..i - 1 {
                    sp[k] = h[idx(k, k + 1)];
                }
                let c = i - 2 - l; // candidates m = l+1 ..= i-2
                let d0 = &dg[l..l + c];
                let d1 = &dg[l + 1..l + 1 + c];
                let d2 = &dg[l + 2..l + 2 + c];
                let s0 = &sb[l + 1..l + 1 + c];
                let s1 = &sb[l + 2..l + 2 + c];
                let s2 = &sb[l + 3..l + 3 + c];
                let u = &sp[l + 1..l + 1 + c];
                let f = &mut flags[l + 1..l + 1 + c];
                for j in 0..c {
                    let (hm1m1, hmm, h22) = (d0[j], d1[j], d2[j]);
                    let (hmm1, h21, h32) = (s0[j], s1[j], s2[j]);
                    let hm1 = hm1m1.abs() + hmm.abs() + h22.abs();
                    let hsub = hmm1.abs();
                    let u0 = h21 * u[j] + (hmm - rt1r) * (hmm - rt2r) - rt1i * rt2i;
                    let u12 = (h21 * (hmm + h22 - rt1r - rt2r)).abs() + (h21 * h32).abs();
                    let (h00, h01) = (hsub * u12, u0.abs() * hm1);
                    let clear =
                        h00.is_finite() & h01.is_finite() & (h01 > SCREEN_MIN) & (h00 > ulp * h01);
                    f[j] = if clear { 0.0 } else { 1.0 };
                }
                while m > l {
                    // Next candidate at or below m.
                    match flags[l + 1..=m].iter().rposition(|&x| x != 0.0) {
                        Some(j) => m = l + 1 + j,
                        None => {
                            m = l;
                            break;
                        }
                    }
                    {
                        let hm1 = dg[m - 1].abs() + dg[m].abs() + dg[m + 1].abs();
                        let hsub = sb[m].abs();
                        let v = start_vector(h, m);
                        let h00 = hsub * (v[1].abs() + v[2].abs());
                        let h01 = v[0].abs() * hm1;
                        if h00 <= ulp * h01 {
                            break;
                        }
                    }
                    m -= 1;
                }
            }
            let mut v = start_vector(h, m);

            // Double-shift QR sweep: chase the bulge from m to i.
            //
            // Row updates are fused in pairs of consecutive 3-row reflectors: the first of a
            // pair is applied at once only to the three columns its column update needs; the
            // second then applies both, in order, to the columns right of them (rows
            // k-1..k+2, one load and store per entry for two reflectors). Every entry sees
            // the same operations in the same order as with immediate updates.
            let mut pend: Option<[f64; 5]> = None;
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    v[0] = h[idx(k, k - 1)];
                    v[1] = h[idx(k + 1, k - 1)];
                    if nr == 3 {
                        v[2] = h[idx(k + 2, k - 1)];
                    }
                }
                let t1 = larfg(&mut v, nr);
                if k > m {
                    h[idx(k, k - 1)] = v[0];
                    h[idx(k + 1, k - 1)] = 0.0;
                    if k + 1 < i {
                        h[idx(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    // dlahqr: avoids a bug when v(2) and v(3) underflow.
                    h[idx(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    // Rows k..k+2 of columns k.. (each column's 3 entries are contiguous).
                    let row3 = |seg: &mut [f64]| {
                        let sum = -madd::<S>(v3, seg[2], madd::<S>(v2, seg[1], seg[0]));
                        seg[0] = madd::<S>(sum, t1, seg[0]);
                        seg[1] = madd::<S>(sum, t2, seg[1]);
                        seg[2] = madd::<S>(sum, t3, seg[2]);
                    };
                    if let Some([p1, p2, p3, pv2, pv3]) = pend.take() {
                        // Second of a pair: alone on columns k, k+1; fused from k+2 on.
                        row3(&mut h[k * n + k..k * n + k + 3]);
                        row3(&mut h[(k + 1) * n + k..(k + 1) * n + k + 3]);
                        for col in h[(k + 2) * n..].chunks_exact_mut(n) {
                            let seg: &mut [f64; 4] = (&mut col[k - 1..k + 3]).try_into().unwrap();
                            let [mut a0, mut a1, mut a2, mut a3] = *seg;
                            let sum = -madd::<S>(pv3, a2, madd::<S>(pv2, a1, a0));
                            a0 = madd::<S>(sum, p1, a0);
                            a1 = madd::<S>(sum, p2, a1);
                            a2 = madd::<S>(sum, p3, a2);
                            let sum = -madd::<S>(v3, a3, madd::<S>(v2, a2, a1));
                            a1 = madd::<S>(sum, t1, a1);
                            a2 = madd::<S>(sum, t2, a2);
                            a3 = madd::<S>(sum, t3, a3);
                            *seg = [a0, a1, a2, a3];
                        }
                    } else if k + 3 <= i {
                        // First of a pair (the next step is a 3-row one too).
                        row3(&mut h[k * n + k..k * n + k + 3]);
                        row3(&mut h[(k + 1) * n + k..(k + 1) * n + k + 3]);
                        row3(&mut h[(k + 2) * n + k..(k + 2) * n + k + 3]);
                        pend = Some([t1, t2, t3, v2, v3]);
                    } else {
                        for col in h[k * n..].chunks_exact_mut(n) {
                            row3(&mut col[k..k + 3]);
                        }
                    }
                    // Columns k..k+2, rows 0..=min(k+3, i). The rows below are exact zeros
                    // (Hessenberg below the bulge, deflated below i) and stay so, so the row
                    // count is rounded up to whole SIMD vectors to skip the scalar tail.
                    let rmax = ((k + 3).min(i) + 1).next_multiple_of(4).min(n);
                    cols3(
                        simd,
                        &mut h[k * n..(k + 3) * n],
                        n,
                        rmax,
                        t1,
                        t2,
                        t3,
                        v2,
                        v3,
                    );
                    // Accumulate into Z: columns k..k+2, all rows.
                    cols3(simd, &mut z[k * n..(k + 3) * n], n, n, t1, t2, t3, v2, v3);
                } else if nr == 2 {
                    for col in h[k * n..].chunks_exact_mut(n) {
                        let seg: &mut [f64; 2] = (&mut col[k..k + 2]).try_into().unwrap();
                        let sum = -madd::<S>(v2, seg[1], seg[0]);
                        seg[0] = madd::<S>(sum, t1, seg[0]);
                        seg[1] = madd::<S>(sum, t2, seg[1]);
                    }
                    cols2(simd, &mut h[k * n..(k + 2) * n], n, i + 1, t1, t2, v2);
                    cols2(simd, &mut z[k * n..(k + 2) * n], n, n, t1, t2, v2);
                }
            }
        }

        if l == i {
            wr[i] = h[idx(i, i)];
            wi[i] = 0.0;
        } else {
            // 2x2 block at (i-1, i): standardize.
            let p = i - 1;
            let (a, b, c, d) = (h[idx(p, p)], h[idx(p, i)], h[idx(i, p)], h[idx(i, i)]);
            let r = lanv2(a, b, c, d);
            h[idx(p, p)] = r.a;
            h[idx(p, i)] = r.b;
            h[idx(i, p)] = r.c;
            h[idx(i, i)] = r.d;
            wr[p] = r.rt1r;
            wi[p] = r.rt1i;
            wr[i] = r.rt2r;
            wi[i] = r.rt2i;
            let (cs, sn) = (r.cs, r.sn);
            // Rows p, i of columns i+1..n.
            for col in h[(i + 1) * n..].chunks_exact_mut(n) {
                let x = col[p];
                let y = col[i];
                col[p] = cs * x + sn * y;
                col[i] = cs * y - sn * x;
            }
            // Columns p, i of rows 0..p, and of Z.
            rot_cols(&mut h[p * n..(i + 1) * n], n, p, cs, sn);
            rot_cols(&mut z[p * n..(i + 1) * n], n, n, cs, sn);
        }
        kdefl = 0;
        if l == 0 {
            break;
        }
        i = l - 1;
        if i == 0 {
            wr[0] = h[0];
            wi[0] = 0.0;
            break;
        }
    }
    Ok(total)
}

/// Applies `I − t1 [1 v2 v3]ᵀ[1 v2 v3]` from the right to three consecutive columns
/// (`block` = the three columns, `n` rows each), rows `0..rows`.
#[inline(always)]
fn cols3<S: pulp::Simd>(
    simd: S,
    block: &mut [f64],
    n: usize,
    rows: usize,
    t1: f64,
    t2: f64,
    t3: f64,
    v2: f64,
    v3: f64,
) {
    let (c0, rest) = block.split_at_mut(n);
    let (c1, c2) = rest.split_at_mut(n);
    let (x0, xt) = S::as_mut_simd_f64s(&mut c0[..rows]);
    let (y0, yt) = S::as_mut_simd_f64s(&mut c1[..rows]);
    let (w0, wt) = S::as_mut_simd_f64s(&mut c2[..rows]);
    let (st1, st2, st3) = (
        simd.splat_f64s(t1),
        simd.splat_f64s(t2),
        simd.splat_f64s(t3),
    );
    let (sv2, sv3) = (simd.splat_f64s(v2), simd.splat_f64s(v3));
    for ((x, y), w) in x0.iter_mut().zip(y0.iter_mut()).zip(w0.iter_mut()) {
        let sum = simd.mul_add_e_f64s(sv3, *w, simd.mul_add_e_f64s(sv2, *y, *x));
        *x = simd.negate_mul_add_e_f64s(sum, st1, *x);
        *y = simd.negate_mul_add_e_f64s(sum, st2, *y);
        *w = simd.negate_mul_add_e_f64s(sum, st3, *w);
    }
    for ((x, y), w) in xt.iter_mut().zip(yt.iter_mut()).zip(wt.iter_mut()) {
        let sum = -madd::<S>(v3, *w, madd::<S>(v2, *y, *x));
        *x = madd::<S>(sum, t1, *x);
        *y = madd::<S>(sum, t2, *y);
        *w = madd::<S>(sum, t3, *w);
    }
}

/// Two-column version of [`cols3`].
#[inline(always)]
fn cols2<S: pulp::Simd>(
    simd: S,
    block: &mut [f64],
    n: usize,
    rows: usize,
    t1: f64,
    t2: f64,
    v2: f64,
) {
    let (c0, c1) = block.split_at_mut(n);
    let (x0, xt) = S::as_mut_simd_f64s(&mut c0[..rows]);
    let (y0, yt) = S::as_mut_simd_f64s(&mut c1[..rows]);
    let (st1, st2, sv2) = (
        simd.splat_f64s(t1),
        simd.splat_f64s(t2),
        simd.splat_f64s(v2),
    );
    for (x, y) in x0.iter_mut().zip(y0.iter_mut()) {
        let sum = simd.mul_add_e_f64s(sv2, *y, *x);
        *x = simd.negate_mul_add_e_f64s(sum, st1, *x);
        *y = simd.negate_mul_add_e_f64s(sum, st2, *y);
    }
    for (x, y) in xt.iter_mut().zip(yt.iter_mut()) {
        let sum = -madd::<S>(v2, *y, *x);
        *x = madd::<S>(sum, t1, *x);
        *y = madd::<S>(sum, t2, *y);
    }
}

/// Plane rotation of two consecutive columns, rows `0..rows`: `[x y] ← [x y] [cs −sn; sn cs]`.
#[inline(always)]
fn rot_cols(block: &mut [f64], n: usize, rows: usize, cs: f64, sn: f64) {
    let (c0, c1) = block.split_at_mut(n);
    for (x, y) in c0[..rows].iter_mut().zip(c1[..rows].iter_mut()) {
        let (a, b) = (*x, *y);
        *x = cs * a + sn * b;
        *y = cs * b - sn * a;
    }
}

/// Result of [`lanv2`].
struct Lanv2 {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    rt1r: f64,
    rt1i: f64,
    rt2r: f64,
    rt2i: f64,
    cs: f64,
    sn: f64,
}

fn sign(a: f64, b: f64) -> f64 {
    // Fortran SIGN(a, b): |a| with the sign of b (b = +0 or -0 counts as positive).
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Schur factorization of a real 2x2 nonsymmetric matrix in standardized form (LAPACK
/// `dlanv2`): `[a b; c d] = [cs −sn; sn cs] [aa bb; cc dd] [cs sn; −sn cs]` where either
/// `cc = 0` (real eigenvalues) or `aa = dd` and `bb·cc < 0` (complex pair).
fn lanv2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> Lanv2 {
    const MULTPL: f64 = 4.0;
    let eps = f64::EPSILON;
    // SAFMN2 = 2^(int(log2(safmin/eps)/2))
    let safmn2 = 2f64.powi(-485);
    let safmx2 = 1.0 / safmn2;
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        // Swap rows and columns.
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if (a - d) == 0.0 && sign(1.0, b) != sign(1.0, c) {
        cs = 1.0;
        sn = 0.0;
    } else {
        let mut temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * sign(1.0, b) * sign(1.0, c);
        let mut scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * eps {
            // Real eigenvalues.
            z = p + sign(scale.sqrt() * z.sqrt(), p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = c.hypot(z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let mut count = 0;
            let mut sigma = b + c;
            loop {
                count += 1;
                scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 {
                    sigma *= safmn2;
                    temp *= safmn2;
                    if count <= 20 {
                        continue;
                    }
                }
                if scale <= safmn2 {
                    sigma *= safmx2;
                    temp *= safmx2;
                    if count <= 20 {
                        continue;
                    }
                }
                break;
            }
            p = 0.5 * temp;
            let mut tau = sigma.hypot(temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * sign(1.0, sigma);
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if sign(1.0, b) == sign(1.0, c) {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = sign(sab * sac, c);
                        tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    let (rt1i, rt2i) = if c == 0.0 {
        (0.0, 0.0)
    } else {
        let im = b.abs().sqrt() * c.abs().sqrt();
        (im, -im)
    };
    Lanv2 {
        a,
        b,
        c,
        d,
        rt1r: a,
        rt1i,
        rt2r: d,
        rt2i,
        cs,
        sn,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense Hessenberg + Francis through the given instantiation; returns (T, U, sorted
    /// real parts of the eigenvalues).
    fn dense_with<S: pulp::Simd>(
        simd: S,
        a: &DMatrix<f64>,
    ) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
        let n = a.nrows();
        let mut h = a.clone();
        let mut z = DMatrix::zeros(n, n);
        let mut ws = vec![0.0; dense_scratch_len(n)];
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        pulp::NullaryFnOnce::call(DenseKernel {
            simd,
            h: h.as_mut_slice(),
            z: z.as_mut_slice(),
            n,
            ws: &mut ws,
            wr: &mut wr,
            wi: &mut wi,
            cap: 30 * n,
        })
        .unwrap();
        wr.sort_by(f64::total_cmp);
        (h, z, wr)
    }

    fn lcg_matrix(n: usize, seed: u64) -> DMatrix<f64> {
        crate::kernels::tests::mat(n, n, seed)
    }

    /// Test matrices for both kernel instantiations: random (orders 1..64), zero, identity,
    /// a defective Jordan block, a triangular matrix, a graded matrix (entries scaled by
    /// 2^(i-j)), a Hessenberg matrix with two consecutive tiny subdiagonals (the sweep then
    /// starts below the top of the active block), a companion matrix of (s+1)...(s+8), and a
    /// tridiagonal Toeplitz matrix with the closed-form spectrum 2 + 2 cos(kπ/(n+1)); each
    /// with the expected sorted real parts of the eigenvalues when known.
    fn kernel_cases() -> Vec<(String, DMatrix<f64>, Option<Vec<f64>>)> {
        let mut cases = Vec::new();
        for (n, seed) in [
            (1, 1),
            (2, 2),
            (5, 3),
            (9, 4),
            (17, 5),
            (28, 6),
            (41, 7),
            (64, 8),
        ] {
            cases.push((format!("random {n}"), lcg_matrix(n, seed), None));
        }
        cases.push(("zero".into(), DMatrix::zeros(12, 12), Some(vec![0.0; 12])));
        cases.push((
            "identity".into(),
            DMatrix::identity(12, 12),
            Some(vec![1.0; 12]),
        ));
        let jordan = DMatrix::from_fn(12, 12, |i, j| {
            if i == j {
                -2.0
            } else if j == i + 1 {
                1.0
            } else {
                0.0
            }
        });
        cases.push(("jordan".into(), jordan, None));
        let tri = lcg_matrix(20, 11).upper_triangle();
        let mut d: Vec<f64> = (0..20).map(|k| tri[(k, k)]).collect();
        d.sort_by(f64::total_cmp);
        cases.push(("triangular".into(), tri, Some(d)));
        let r = lcg_matrix(24, 12);
        let graded = DMatrix::from_fn(24, 24, |i, j| r[(i, j)] * 2f64.powi(i as i32 - j as i32));
        cases.push(("graded".into(), graded, None));
        let mut small = lcg_matrix(30, 13).upper_triangle();
        for k in 1..30 {
            small[(k, k - 1)] = if k == 10 || k == 11 { 1e-9 } else { 0.5 };
        }
        cases.push(("two small subdiagonals".into(), small, None));
        // Companion matrix of (s+1)(s+2)...(s+8), coefficients in increasing powers.
        let mut poly = vec![1.0f64];
        for r in 1..=8 {
            let mut next = vec![0.0; poly.len() + 1];
            for (k, &p) in poly.iter().enumerate() {
                next[k] += p * r as f64;
                next[k + 1] += p;
            }
            poly = next;
        }
        let m = poly.len() - 1;
        let comp = DMatrix::from_fn(m, m, |i, j| {
            if i == 0 {
                -poly[m - 1 - j] / poly[m]
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        cases.push((
            "companion".into(),
            comp,
            Some((1..=8).rev().map(|r| -(r as f64)).collect()),
        ));
        let n = 40;
        let toep = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                2.0
            } else if i.abs_diff(j) == 1 {
                1.0
            } else {
                0.0
            }
        });
        let mut e: Vec<f64> = (1..=n)
            .map(|k| 2.0 + 2.0 * (k as f64 * std::f64::consts::PI / (n + 1) as f64).cos())
            .collect();
        e.sort_by(f64::total_cmp);
        cases.push(("toeplitz".into(), toep, Some(e)));
        cases
    }

    /// Both instantiations of the kernel (plain scalar and, where the CPU has it, AVX2+FMA)
    /// give a backward-stable Schur form with the right eigenvalues; the dispatcher picks one.
    #[test]
    fn scalar_and_simd_kernels_are_backward_stable() {
        for (name, a, want) in kernel_cases() {
            let n = a.nrows();
            let eye = DMatrix::<f64>::identity(n, n);
            let mut runs = vec![dense_with(pulp::Scalar, &a)];
            #[cfg(target_arch = "x86_64")]
            if let Some(v3) = pulp::x86::V3::try_new() {
                runs.push(v3.vectorize(|| dense_with(v3, &a)));
            }
            for (t, u, wr) in &runs {
                let scale = a.norm().max(f64::MIN_POSITIVE);
                let res = (u * t * u.transpose() - &a).norm() / scale;
                let orth = (u.transpose() * u - &eye).norm();
                assert!(
                    res < 20.0 * n as f64 * f64::EPSILON,
                    "{name}: residual {res:e}"
                );
                assert!(
                    orth < 20.0 * n as f64 * f64::EPSILON,
                    "{name}: ‖UᵀU − I‖ {orth:e}"
                );
                if let Some(want) = &want {
                    for (g, w) in wr.iter().zip(want) {
                        assert!((g - w).abs() < 1e-9 * (1.0 + w.abs()), "{name}: {g} vs {w}");
                    }
                }
                for j in 0..n {
                    for i in j + 2..n {
                        assert_eq!(t[(i, j)], 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn lanv2_standardizes_complex_and_splits_real() {
        // Complex pair: eigenvalues 1 ± 2i of [1 -4; 1 1].
        for &(a, b, c, d) in &[
            (1.0, -4.0, 1.0, 1.0),
            (3.0, -5.0, 2.0, -1.0),
            (0.0, 1.0, -1.0, 0.0),
        ] {
            let r = lanv2(a, b, c, d);
            let q = nalgebra::Matrix2::new(r.cs, -r.sn, r.sn, r.cs);
            let s = nalgebra::Matrix2::new(r.a, r.b, r.c, r.d);
            let back = q * s * q.transpose();
            let orig = nalgebra::Matrix2::new(a, b, c, d);
            assert!((back - orig).norm() < 1e-14 * orig.norm());
            assert_eq!(r.a, r.d);
            assert!(r.b * r.c < 0.0);
            // trace and determinant preserved
            assert!((2.0 * r.rt1r - (a + d)).abs() < 1e-14);
            let det = a * d - b * c;
            assert!((r.rt1r * r.rt1r + r.rt1i * r.rt1i - det).abs() < 1e-13 * det.abs());
        }
        // Real eigenvalues 2 and 3 of [2 1; 0 3] permuted: [3 0; 1 2].
        let r = lanv2(3.0, 0.0, 1.0, 2.0);
        assert_eq!(r.c, 0.0);
        let mut e = [r.rt1r, r.rt2r];
        e.sort_by(f64::total_cmp);
        assert!((e[0] - 2.0).abs() < 1e-15 && (e[1] - 3.0).abs() < 1e-15);
    }
}
