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
//! `benches/faer_crossover.rs` measures it against the whole factorization here up to
//! n = 500 (figures in ARCHITECTURE.md).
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

mod basis;
mod francis;
mod hessenberg;
mod lanv2;
mod scaling;
mod scc;

use crate::check;
use crate::error::{LtiError, Result};
use crate::kernels::{frobenius_norm, transpose_square};
use crate::simd::{dispatch, Kernel};
pub(crate) use basis::{Equation, SchurBasis};
use francis::francis;
use hessenberg::hessenberg;
use nalgebra::DMatrix;
use num_complex::Complex64;
use scaling::{balance, range_exponent};
use scc::Scc;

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
    t: DMatrix<f64>,
    /// The basis change `V = D U` (and the split's `P`, `Ub`).
    basis: SchurBasis,
    /// Real and imaginary parts of the eigenvalues, in the order of the diagonal of `T`.
    wr: Vec<f64>,
    wi: Vec<f64>,
    /// Frobenius norm of `T` (used for the singularity tolerance of the Lyapunov solvers).
    t_norm: f64,
    opts: SchurOptions,
    iterations: usize,
    work: Vec<f64>,
    scc: Scc,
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
            basis: SchurBasis::default(),
            wr: Vec::new(),
            wi: Vec::new(),
            t_norm: 0.0,
            opts,
            iterations: 0,
            work: Vec::new(),
            scc: Scc::default(),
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
            self.basis.u = DMatrix::zeros(n, n);
            self.basis.ut = DMatrix::zeros(n, n);
        }
        self.wr.resize(n, 0.0);
        self.wi.resize(n, 0.0);
        self.basis.d.resize(n, 1.0);
        self.work.resize(dense_scratch_len(n), 0.0);
        self.t.as_mut_slice().copy_from_slice(a.as_slice());
        self.basis.d.iter_mut().for_each(|v| *v = 1.0);
        // Entries far from 1 in magnitude are brought into range first (see `range_exponent`);
        // T and the eigenvalues are scaled back at the end.
        let range_exp = range_exponent(a.amax());
        if range_exp != 0 {
            let s = 2f64.powi(range_exp);
            self.t.as_mut_slice().iter_mut().for_each(|v| *v *= s);
        }
        self.basis.balanced = self.opts.balance;
        if self.basis.balanced {
            balance(self.t.as_mut_slice(), n, &mut self.basis.d);
        }
        let cap = self.opts.max_iterations_per_eigenvalue.saturating_mul(n);
        self.basis.block_starts.clear();
        // A matrix without a single zero entry is irreducible: skip the (branchy) SCC search
        // after one vectorized pass.
        let has_zero = self
            .t
            .as_slice()
            .iter()
            .fold(false, |acc, &x| acc | (x == 0.0));
        let nblocks = if self.opts.block_triangular && n > 2 && has_zero {
            self.scc.run(
                self.t.as_slice(),
                n,
                &mut self.basis.block_starts,
                &mut self.basis.perm,
            )
        } else {
            1
        };
        self.basis.split = nblocks > 1;
        let res = if self.basis.split {
            if self.basis.ub.nrows() != n {
                self.basis.ub = DMatrix::zeros(n, n);
                self.basis.ubt = DMatrix::zeros(n, n);
            }
            self.factor_blocks(n, cap)
        } else {
            self.basis.block_starts.clear();
            self.basis.block_starts.extend_from_slice(&[0, n]);
            let h = self.t.as_mut_slice();
            factor_dense(
                h,
                self.basis.u.as_mut_slice(),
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
        transpose_square(self.basis.u.as_slice(), self.basis.ut.as_mut_slice(), n);
        if self.basis.split {
            transpose_square(self.basis.ub.as_slice(), self.basis.ubt.as_mut_slice(), n);
        }
        Ok(())
    }

    /// Start offsets of the diagonal blocks the last factorization split `A` into, followed by
    /// `n` (`[0, n]` when it factored `A` as a whole; see [`SchurOptions::block_triangular`]).
    /// Block `k` covers the diagonal positions `starts[k]..starts[k + 1]` of `T`.
    pub fn block_starts(&self) -> &[usize] {
        &self.basis.block_starts
    }

    /// The basis change `V` of this factorization (`A = V T V⁻¹`).
    pub(crate) fn basis(&self) -> &SchurBasis {
        &self.basis
    }

    /// Frobenius norm of `T`.
    pub(crate) fn t_norm(&self) -> f64 {
        self.t_norm
    }

    /// Takes the factorization's scratch buffer (free once it is done; the next
    /// [`refactor`](Self::refactor) reallocates it).
    pub(crate) fn take_scratch(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.work)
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
        &self.basis.u
    }

    /// Number of Francis double-shift QR sweeps the last factorization took (a diagnostic).
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// `true` when this factorization was computed with balancing.
    pub fn is_balanced(&self) -> bool {
        self.basis.balanced
    }

    /// The diagonal of the balancing scaling `D` (`A = D U T Uᵀ D⁻¹`); all ones when not
    /// balanced. Entries are powers of two.
    pub fn scaling(&self) -> &[f64] {
        &self.basis.d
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

/// The diagonal of a balancing similarity of `m` (square): powers of two `d` such that
/// `D⁻¹ m D` (`D = diag(d)`) has comparable off-diagonal row and column norms at every index
/// (EISPACK `balanc` / LAPACK `dgebal` with `JOB = 'S'`, the same routine as
/// [`SchurOptions::balance`]; at most 200 sweeps). Powers of two make the similarity exact in
/// floating point. All ones for a matrix that is already balanced (or has no off-diagonal
/// coupling); entries stay within `[1e-250, 1e250]`.
///
/// Callers that factor many matrices sharing one pattern (an optimizer's closed loops
/// `A + B2 F C2`) balance once with this and transform their data, instead of balancing each
/// factorization.
///
/// Errors: [`LtiError::NotSquare`], [`LtiError::NonFinite`] naming `what`.
///
/// ```
/// use lti_core::schur::balancing_diagonal;
/// use nalgebra::dmatrix;
/// let a = dmatrix![-1.0, 1e6; 1e-6, -2.0];
/// let d = balancing_diagonal("A", &a)?;
/// let b = dmatrix![-1.0, 1e6 * d[1] / d[0]; 1e-6 * d[0] / d[1], -2.0];
/// assert!(b[(0, 1)] < 2.0 && b[(1, 0)] > 0.5);
/// # Ok::<(), lti_core::LtiError>(())
/// ```
pub fn balancing_diagonal(what: &'static str, m: &DMatrix<f64>) -> Result<Vec<f64>> {
    let n = check::square(what, m)?;
    check::finite(what, m)?;
    let mut h = m.as_slice().to_vec();
    let mut d = vec![1.0; n];
    balance(&mut h, n, &mut d);
    Ok(d)
}

/// Householder reduction of a square `a` to upper Hessenberg form: `(H, Q)` with
/// `A = Q H Qᵀ`, `Q` orthogonal and `H[(i, j)] = 0` for `i > j + 1` (exact zeros). The
/// caller checks that `a` is square and finite. Used by the frequency response
/// ([`crate::freq`]): one reduction, then one `O(n²)` Hessenberg solve per frequency.
pub(crate) fn hessenberg_form(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut h = a.clone();
    let mut q = DMatrix::zeros(n, n);
    let mut ws = vec![0.0; 3 * n];
    dispatch(HessenbergKernel {
        h: h.as_mut_slice(),
        q: q.as_mut_slice(),
        n,
        ws: &mut ws,
    });
    (h, q)
}

/// The Householder Hessenberg reduction alone, as a [`Kernel`] for the dispatch.
struct HessenbergKernel<'a> {
    h: &'a mut [f64],
    q: &'a mut [f64],
    n: usize,
    ws: &'a mut [f64],
}

impl Kernel for HessenbergKernel<'_> {
    type Output = ();

    #[inline(always)]
    fn run<S: pulp::Simd>(self, simd: S) {
        let (w1, rest) = self.ws.split_at_mut(self.n);
        let (w2, w3) = rest.split_at_mut(self.n);
        hessenberg(simd, self.h, self.q, self.n, w1, w2, w3);
    }
}

/// Hessenberg reduction + Francis QR of one dense block, as a [`Kernel`] for the dispatch.
struct DenseKernel<'a> {
    h: &'a mut [f64],
    z: &'a mut [f64],
    n: usize,
    ws: &'a mut [f64],
    wr: &'a mut [f64],
    wi: &'a mut [f64],
    cap: usize,
}

impl Kernel for DenseKernel<'_> {
    type Output = std::result::Result<usize, (usize, usize)>;

    #[inline(always)]
    fn run<S: pulp::Simd>(self, simd: S) -> Self::Output {
        let (w1, rest) = self.ws.split_at_mut(self.n);
        let (w2, rest) = rest.split_at_mut(self.n);
        let (w3, rest) = rest.split_at_mut(self.n);
        hessenberg(simd, self.h, self.z, self.n, w1, w2, w3);
        francis(
            simd, self.h, self.z, self.n, self.wr, self.wi, self.cap, rest,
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
/// Runs on AVX2 + FMA where the CPU has them ([`crate::simd`]); every callee is
/// `#[inline(always)]`, so the whole kernel is compiled inside that context.
fn factor_dense(
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    ws: &mut [f64],
    wr: &mut [f64],
    wi: &mut [f64],
    cap: usize,
) -> std::result::Result<usize, (usize, usize)> {
    dispatch(DenseKernel {
        h,
        z,
        n,
        ws,
        wr,
        wi,
        cap,
    })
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
        Kernel::run(
            DenseKernel {
                h: h.as_mut_slice(),
                z: z.as_mut_slice(),
                n,
                ws: &mut ws,
                wr: &mut wr,
                wi: &mut wi,
                cap: 30 * n,
            },
            simd,
        )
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
}
