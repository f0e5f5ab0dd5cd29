//! Allocation-free dense matrix products for small matrices, written into caller-owned output.
//!
//! nalgebra's `gemm` on dynamic matrices calls `matrixmultiply`, which allocates packing buffers
//! on every call above 5x5; the evaluation loops of this workspace (28-state plants) call such
//! products thousands of times. These kernels allocate nothing and are tuned for the sizes at
//! hand (a few to a few dozen rows and columns):
//!
//! - [`gemm_into`]: `C ← α A B + β C`;
//! - [`gemm_tn_into`]: `C ← α Aᵀ B + β C`;
//! - [`gemm_nt_into`]: `C ← α A Bᵀ + β C`;
//! - [`syrk_tn_into`]: `C ← Aᵀ A` (symmetric, computed once per pair and mirrored).
//!
//! With `β = 0` the output is overwritten, never read (a NaN already in `C` does not
//! propagate), as in BLAS.
//!
//! # Speed
//! Column-major register-blocked micro-kernels (8 rows x 4 columns of `C` in registers, `A`
//! streamed by columns). They are compiled twice: once for the baseline target and once with
//! AVX2 and FMA enabled, chosen at run time (the crate's one SIMD dispatch, safe, through
//! `pulp`'s `V3` token, shared with the Schur and Lyapunov kernels), so a binary built for
//! plain x86-64 still uses fused multiply-adds where the CPU has them.
//!
//! ```
//! use lti_core::kernels::gemm_into;
//! use lti_core::nalgebra::dmatrix;
//! let a = dmatrix![1.0, 2.0; 3.0, 4.0];
//! let b = dmatrix![1.0; 1.0];
//! let mut c = dmatrix![f64::NAN; f64::NAN];
//! gemm_into(&mut c, 1.0, &a, &b, 0.0)?; // β = 0 overwrites the NaNs
//! assert_eq!(c, dmatrix![3.0; 7.0]);
//! # Ok::<(), lti_core::LtiError>(())
//! ```

use crate::error::{LtiError, Result};
use crate::simd::{dispatch, madd, Kernel};
use nalgebra::DMatrix;

/// Products `C ← α A op(B) + β C` with at least this many multiply-adds (`m·n·k`) go to faer's
/// blocked, cache-tiled `matmul` (sequential); below it the register-blocked kernels here win.
/// Measured (`benches/faer_crossover.rs`, square `n x n` products, medians on a loaded 2-core
/// machine): ours 1.96 µs vs faer 2.24 µs at n = 28, 18.7 vs 20.9 µs at 64, 129 vs 51 µs at
/// 100, 541 vs 418 µs at 200, 18.7 vs 10.9 ms at 500; the crossover lies between 64 and 100,
/// so `96³`. Every product of the 28-state paper problem stays on the hand-written path (its
/// numbers are unchanged); large models (a bus with many seats, Padé order 20) get faer's
/// products in their basis changes.
pub const FAER_MIN_MULS: usize = 96 * 96 * 96;

/// Runs the `C ← α A op(B) + β C` product on the path its size calls for ([`FAER_MIN_MULS`]).
pub(crate) fn nn(p: Nn<'_, '_>) {
    let Dims { m, n, k } = p.d;
    if m.saturating_mul(n).saturating_mul(k) < FAER_MIN_MULS {
        dispatch(p);
        return;
    }
    use faer::{Accum, MatMut, MatRef, Par};
    let a = MatRef::from_column_major_slice_with_stride(p.a.data, m, k, p.a.ld);
    let b = if p.bt {
        MatRef::from_column_major_slice_with_stride(p.b.data, n, k, p.b.ld).transpose()
    } else {
        MatRef::from_column_major_slice_with_stride(p.b.data, k, n, p.b.ld)
    };
    let accum = if p.beta == 0.0 {
        // β = 0 overwrites: the old entries (even NaN) are not read.
        Accum::Replace
    } else {
        scale_c(m, n, p.beta, p.c, p.ldc);
        Accum::Add
    };
    let c = MatMut::from_column_major_slice_with_stride_mut(p.c, m, n, p.ldc);
    faer::linalg::matmul::matmul(c, accum, a, b, p.alpha, Par::Seq);
}

/// A column-major matrix in a slice: entry `(i, j)` at `data[i + j * ld]`.
#[derive(Clone, Copy)]
pub(crate) struct Strided<'a> {
    pub data: &'a [f64],
    pub ld: usize,
}

/// Shapes of one product `C (m x n) ← α op(A) op(B) + β C` with inner dimension `k`.
#[derive(Clone, Copy)]
pub(crate) struct Dims {
    pub m: usize,
    pub n: usize,
    pub k: usize,
}

/// `C ← β C` (`β = 0` overwrites).
#[inline(always)]
fn scale_c(m: usize, n: usize, beta: f64, c: &mut [f64], ldc: usize) {
    if beta == 1.0 {
        return;
    }
    for j in 0..n {
        let col = &mut c[j * ldc..j * ldc + m];
        if beta == 0.0 {
            col.fill(0.0);
        } else {
            col.iter_mut().for_each(|x| *x *= beta);
        }
    }
}

/// Micro-kernel: `C[i..i+MR, j..j+NR] += α Σ_p A[i.., p] B[p, j..]`. With `BT`, `B` is stored
/// transposed (`B[p, j]` at `b.data[j + p * ld]`).
#[inline(always)]
fn micro<S: pulp::Simd, const MR: usize, const NR: usize, const BT: bool>(
    i: usize,
    j: usize,
    k: usize,
    alpha: f64,
    a: Strided<'_>,
    b: Strided<'_>,
    c: &mut [f64],
    ldc: usize,
) {
    let mut acc = [[0.0f64; MR]; NR];
    // Columns of B (when not transposed), sliced once so that `bcols[jj][p]` needs no check.
    let bcols: [&[f64]; NR] = std::array::from_fn(|jj| {
        if BT {
            &b.data[..0]
        } else {
            &b.data[(j + jj) * b.ld..(j + jj) * b.ld + k]
        }
    });
    for p in 0..k {
        let ap: &[f64; MR] = a.data[p * a.ld + i..p * a.ld + i + MR]
            .try_into()
            .expect("MR rows");
        let bp: [f64; NR] = if BT {
            *<&[f64; NR]>::try_from(&b.data[p * b.ld + j..p * b.ld + j + NR]).expect("NR cols")
        } else {
            std::array::from_fn(|jj| bcols[jj][p])
        };
        for jj in 0..NR {
            for r in 0..MR {
                acc[jj][r] = madd::<S>(ap[r], bp[jj], acc[jj][r]);
            }
        }
    }
    for jj in 0..NR {
        let cc = &mut c[(j + jj) * ldc + i..(j + jj) * ldc + i + MR];
        for r in 0..MR {
            cc[r] = madd::<S>(alpha, acc[jj][r], cc[r]);
        }
    }
}

#[inline(always)]
fn column_block<S: pulp::Simd, const NR: usize, const BT: bool>(
    j: usize,
    d: Dims,
    alpha: f64,
    a: Strided<'_>,
    b: Strided<'_>,
    c: &mut [f64],
    ldc: usize,
) {
    let mut i = 0;
    while i + 8 <= d.m {
        micro::<S, 8, NR, BT>(i, j, d.k, alpha, a, b, c, ldc);
        i += 8;
    }
    if i + 4 <= d.m {
        micro::<S, 4, NR, BT>(i, j, d.k, alpha, a, b, c, ldc);
        i += 4;
    }
    if i + 2 <= d.m {
        micro::<S, 2, NR, BT>(i, j, d.k, alpha, a, b, c, ldc);
        i += 2;
    }
    if i < d.m {
        micro::<S, 1, NR, BT>(i, j, d.k, alpha, a, b, c, ldc);
    }
}

/// `C ← α A op(B) + β C` (`op(B) = Bᵀ` when `bt`), `C` at `c` with leading dimension `ldc`.
pub(crate) struct Nn<'a, 'c> {
    pub d: Dims,
    pub alpha: f64,
    pub a: Strided<'a>,
    pub b: Strided<'a>,
    pub bt: bool,
    pub beta: f64,
    pub c: &'c mut [f64],
    pub ldc: usize,
}

impl Kernel for Nn<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<S: pulp::Simd>(self, _simd: S) {
        if self.bt {
            nn_body::<S, true>(self)
        } else {
            nn_body::<S, false>(self)
        }
    }
}

/// Body of [`Nn`] (for callers already inside a dispatched context).
#[inline(always)]
pub(crate) fn nn_body<S: pulp::Simd, const BT: bool>(k: Nn<'_, '_>) {
    let Nn {
        d,
        alpha,
        a,
        b,
        beta,
        c,
        ldc,
        ..
    } = k;
    if d.m == 0 || d.n == 0 {
        return;
    }
    scale_c(d.m, d.n, beta, c, ldc);
    if d.k == 0 || alpha == 0.0 {
        return;
    }
    let mut j = 0;
    while j + 4 <= d.n {
        column_block::<S, 4, BT>(j, d, alpha, a, b, c, ldc);
        j += 4;
    }
    if j + 2 <= d.n {
        column_block::<S, 2, BT>(j, d, alpha, a, b, c, ldc);
        j += 2;
    }
    while j < d.n {
        column_block::<S, 1, BT>(j, d, alpha, a, b, c, ldc);
        j += 1;
    }
}

/// `C ← A B` on and above the diagonal only, for a square `n x n` result `C` (`A` is
/// `n x k`, `B` is `k x n`): column block `j..j+4` gets rows `0..j+4`, so about 4/7 of the
/// full product's flops at n = 28. The strictly lower part of `C` below the diagonal blocks is
/// left untouched. Used where the product is known to be symmetric (`Uᵀ (Q U)`,
/// `U (Y Uᵀ)`) and only one triangle is read.
pub(crate) struct NnUpper<'a, 'c> {
    pub n: usize,
    pub k: usize,
    pub a: Strided<'a>,
    pub b: Strided<'a>,
    pub c: &'c mut [f64],
    pub ldc: usize,
}

impl Kernel for NnUpper<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<S: pulp::Simd>(self, _simd: S) {
        let NnUpper { n, k, a, b, c, ldc } = self;
        if n == 0 {
            return;
        }
        let mut j = 0;
        while j < n {
            let w = (n - j).min(4);
            // Rows 0..j+w: the part of the column block on and above the diagonal.
            let d = Dims { m: j + w, n: w, k };
            // Overwrite (β = 0) the rows this block computes, then accumulate.
            for jj in j..j + w {
                c[jj * ldc..jj * ldc + d.m].fill(0.0);
            }
            if k > 0 {
                match w {
                    4 => column_block::<S, 4, false>(j, d, 1.0, a, b, c, ldc),
                    _ => {
                        for jj in j..j + w {
                            column_block::<S, 1, false>(jj, d, 1.0, a, b, c, ldc);
                        }
                    }
                }
            }
            j += w;
        }
    }
}

/// `C ← α Aᵀ B + β C` by dot products of contiguous columns (`A` is `k x m`, `B` is `k x n`).
/// With `sym` (then `A = B`), only `i ≤ j` is computed and mirrored, and `β` must be 0.
pub(crate) struct Tn<'a, 'c> {
    pub d: Dims,
    pub alpha: f64,
    pub a: Strided<'a>,
    pub b: Strided<'a>,
    pub beta: f64,
    pub c: &'c mut [f64],
    pub ldc: usize,
    pub sym: bool,
}

impl Kernel for Tn<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn run<S: pulp::Simd>(self, _simd: S) {
        tn_body::<S>(self)
    }
}

/// `Σ_p A[p, i+r] B[p, j]` for `r < MR`, four lanes per row.
#[inline(always)]
fn dots<S: pulp::Simd, const MR: usize>(
    i: usize,
    j: usize,
    k: usize,
    a: Strided<'_>,
    b: Strided<'_>,
) -> [f64; MR] {
    let bc = &b.data[j * b.ld..j * b.ld + k];
    let ac: [&[f64]; MR] = std::array::from_fn(|r| &a.data[(i + r) * a.ld..(i + r) * a.ld + k]);
    let mut acc = [[0.0f64; 4]; MR];
    let chunks = k / 4;
    for q in 0..chunks {
        let bq: &[f64; 4] = bc[4 * q..4 * q + 4].try_into().expect("4 lanes");
        for r in 0..MR {
            let aq: &[f64; 4] = ac[r][4 * q..4 * q + 4].try_into().expect("4 lanes");
            for l in 0..4 {
                acc[r][l] = madd::<S>(aq[l], bq[l], acc[r][l]);
            }
        }
    }
    let mut s: [f64; MR] =
        std::array::from_fn(|r| (acc[r][0] + acc[r][2]) + (acc[r][1] + acc[r][3]));
    for p in 4 * chunks..k {
        for r in 0..MR {
            s[r] = madd::<S>(ac[r][p], bc[p], s[r]);
        }
    }
    s
}

#[inline(always)]
fn tn_body<S: pulp::Simd>(t: Tn<'_, '_>) {
    let Tn {
        d,
        alpha,
        a,
        b,
        beta,
        c,
        ldc,
        sym,
    } = t;
    if d.m == 0 || d.n == 0 {
        return;
    }
    scale_c(d.m, d.n, beta, c, ldc);
    if d.k == 0 || alpha == 0.0 {
        return;
    }
    for j in 0..d.n {
        let iend = if sym { j + 1 } else { d.m };
        let mut i = 0;
        while i + 4 <= iend {
            let s = dots::<S, 4>(i, j, d.k, a, b);
            for r in 0..4 {
                let o = &mut c[j * ldc + i + r];
                *o = madd::<S>(alpha, s[r], *o);
            }
            i += 4;
        }
        while i < iend {
            let s = dots::<S, 1>(i, j, d.k, a, b);
            let o = &mut c[j * ldc + i];
            *o = madd::<S>(alpha, s[0], *o);
            i += 1;
        }
    }
    if sym {
        for j in 0..d.n {
            for i in 0..j {
                c[i * ldc + j] = c[j * ldc + i];
            }
        }
    }
}

/// The 4x4 tile of `src` at rows `r..r+4` of the four columns in `cols` (`4n` entries,
/// columns of length `n`), transposed: `out[c][k] = cols[k][r + c]`.
#[inline(always)]
fn tile_t(cols: &[f64], n: usize, r: usize) -> [[f64; 4]; 4] {
    let col = |k: usize| -> [f64; 4] { cols[k * n + r..k * n + r + 4].try_into().expect("tile") };
    let (a, b, c, d) = (col(0), col(1), col(2), col(3));
    [
        [a[0], b[0], c[0], d[0]],
        [a[1], b[1], c[1], d[1]],
        [a[2], b[2], c[2], d[2]],
        [a[3], b[3], c[3], d[3]],
    ]
}

/// Splits four consecutive columns (`4n` entries) into the four column slices.
#[inline(always)]
fn four_cols(block: &mut [f64], n: usize) -> [&mut [f64]; 4] {
    let (c0, rest) = block.split_at_mut(n);
    let (c1, rest) = rest.split_at_mut(n);
    let (c2, c3) = rest.split_at_mut(n);
    [c0, c1, c2, c3]
}

/// Data movement in 4x4 tiles: column `ib + c` of `dst`, rows `jb..jb+4`, comes from row
/// `ib + c` of the tile of `src` at rows `ib..`, columns `jb..` (`f` combines it with the
/// entries of `dst`'s own tile position in `src`, for the symmetric part). Only the part of
/// the matrix covered by whole tiles (`n / 4 * 4`) is handled; the caller does the edges.
#[inline(always)]
fn tiles_t(src: &[f64], dst: &mut [f64], n: usize, f: impl Fn(f64, f64) -> f64, with_self: bool) {
    let nb = n / 4 * 4;
    if nb == 0 {
        return;
    }
    for (ibq, dcols) in dst[..nb * n].chunks_exact_mut(4 * n).enumerate() {
        let ib = 4 * ibq;
        let mut d = four_cols(dcols, n);
        let own = &src[ib * n..(ib + 4) * n];
        for (jbq, scols) in src[..nb * n].chunks_exact(4 * n).enumerate() {
            let jb = 4 * jbq;
            // Row ib + c of src's tile (rows ib.., cols jb..) is t[c].
            let t = tile_t(scols, n, ib);
            for (c, dc) in d.iter_mut().enumerate() {
                let out: &mut [f64; 4] = (&mut dc[jb..jb + 4]).try_into().expect("tile");
                if with_self {
                    let s: &[f64; 4] = own[c * n + jb..c * n + jb + 4].try_into().expect("tile");
                    for e in 0..4 {
                        out[e] = f(s[e], t[c][e]);
                    }
                } else {
                    *out = t[c];
                }
            }
        }
    }
}

/// `dst ← srcᵀ` for column-major `n x n` matrices (`dst` and `src` distinct).
pub(crate) fn transpose_square(src: &[f64], dst: &mut [f64], n: usize) {
    tiles_t(src, dst, n, |_, t| t, false);
    let nb = n / 4 * 4;
    for j in 0..n {
        let i0 = if j < nb { nb } else { 0 };
        for i in i0..n {
            dst[i * n + j] = src[j * n + i];
        }
    }
}

/// Copies the strictly upper triangle of the column-major `n x n` matrix `m` into the lower
/// one (`m[i, j] ← m[j, i]` for `i > j`), so `m` becomes exactly symmetric.
pub(crate) fn mirror_upper(m: &mut [f64], n: usize) {
    let nb = n / 4 * 4;
    for jb in (0..nb).step_by(4) {
        // Diagonal tile.
        for j in jb..jb + 4 {
            for i in j + 1..jb + 4 {
                m[j * n + i] = m[i * n + j];
            }
        }
        // Tiles below it (rows ib.., columns jb..) from the tiles right of it (rows jb..,
        // columns ib..), which lie in the columns past jb + 4.
        let (left, right) = m.split_at_mut((jb + 4) * n);
        let mut d = four_cols(&mut left[jb * n..], n);
        for (ibq, scols) in right[..(nb - jb - 4) * n].chunks_exact(4 * n).enumerate() {
            let ib = jb + 4 + 4 * ibq;
            let t = tile_t(scols, n, jb);
            for (c, dc) in d.iter_mut().enumerate() {
                // Column jb + c, rows ib..ib+4 = row jb + c of the source tile.
                dc[ib..ib + 4].copy_from_slice(&t[c]);
            }
        }
    }
    for j in 0..n {
        for i in (j + 1).max(nb)..n {
            m[j * n + i] = m[i * n + j];
        }
    }
}

/// `dst ← (src + srcᵀ) / 2` for column-major `n x n` matrices: exactly symmetric, and exactly
/// `src` when `src` is symmetric.
pub(crate) fn symmetric_part(src: &[f64], dst: &mut [f64], n: usize) {
    tiles_t(src, dst, n, |s, t| 0.5 * (s + t), true);
    let nb = n / 4 * 4;
    for j in 0..n {
        let i0 = if j < nb { nb } else { 0 };
        for i in i0..n {
            let v = 0.5 * (src[j * n + i] + src[i * n + j]);
            dst[j * n + i] = v;
            dst[i * n + j] = v;
        }
    }
}

/// Frobenius norm of the entries of `s` (eight independent partial sums, so it vectorizes;
/// rescaled when the plain sum of squares over- or underflows).
pub(crate) fn frobenius_norm(s: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let mut chunks = s.chunks_exact(8);
    for c in &mut chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x * x;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| x * x).sum();
    let ss = acc.iter().sum::<f64>() + tail;
    if ss.is_finite() && ss > 1e-280 {
        return ss.sqrt();
    }
    let m = s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m == 0.0 || !m.is_finite() {
        return if m.is_nan() { f64::NAN } else { m };
    }
    m * s.iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt()
}

fn mismatch(what: &'static str, expected: (usize, usize), got: (usize, usize)) -> LtiError {
    LtiError::DimensionMismatch {
        what,
        expected: format!("{}x{}", expected.0, expected.1),
        got: format!("{}x{}", got.0, got.1),
    }
}

pub(crate) fn strided(m: &DMatrix<f64>) -> Strided<'_> {
    Strided {
        data: m.as_slice(),
        ld: m.nrows(),
    }
}

/// `C ← α A B + β C` without allocating. `A` is `m x k`, `B` is `k x n`, `C` is `m x n`; any
/// of them may be empty. `β = 0` overwrites `C` (its old entries, even NaN, are not read).
///
/// Errors: [`LtiError::DimensionMismatch`] naming `B` (inner dimensions differ) or `C`
/// (wrong output shape).
pub fn gemm_into(
    c: &mut DMatrix<f64>,
    alpha: f64,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    beta: f64,
) -> Result<()> {
    let (m, k) = a.shape();
    if b.nrows() != k {
        return Err(mismatch("B in C ← αAB + βC", (k, b.ncols()), b.shape()));
    }
    let n = b.ncols();
    if c.shape() != (m, n) {
        return Err(mismatch("C in C ← αAB + βC", (m, n), c.shape()));
    }
    let ldc = m;
    nn(Nn {
        d: Dims { m, n, k },
        alpha,
        a: strided(a),
        b: strided(b),
        bt: false,
        beta,
        c: c.as_mut_slice(),
        ldc,
    });
    Ok(())
}

/// `C ← α A Bᵀ + β C` without allocating. `A` is `m x k`, `B` is `n x k`, `C` is `m x n`.
/// Errors as [`gemm_into`].
pub fn gemm_nt_into(
    c: &mut DMatrix<f64>,
    alpha: f64,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    beta: f64,
) -> Result<()> {
    let (m, k) = a.shape();
    if b.ncols() != k {
        return Err(mismatch("B in C ← αABᵀ + βC", (b.nrows(), k), b.shape()));
    }
    let n = b.nrows();
    if c.shape() != (m, n) {
        return Err(mismatch("C in C ← αABᵀ + βC", (m, n), c.shape()));
    }
    nn(Nn {
        d: Dims { m, n, k },
        alpha,
        a: strided(a),
        b: strided(b),
        bt: true,
        beta,
        c: c.as_mut_slice(),
        ldc: m,
    });
    Ok(())
}

/// `C ← α Aᵀ B + β C` without allocating. `A` is `k x m`, `B` is `k x n`, `C` is `m x n`.
/// Errors as [`gemm_into`].
pub fn gemm_tn_into(
    c: &mut DMatrix<f64>,
    alpha: f64,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    beta: f64,
) -> Result<()> {
    let (k, m) = a.shape();
    if b.nrows() != k {
        return Err(mismatch("B in C ← αAᵀB + βC", (k, b.ncols()), b.shape()));
    }
    let n = b.ncols();
    if c.shape() != (m, n) {
        return Err(mismatch("C in C ← αAᵀB + βC", (m, n), c.shape()));
    }
    dispatch(Tn {
        d: Dims { m, n, k },
        alpha,
        a: strided(a),
        b: strided(b),
        beta,
        c: c.as_mut_slice(),
        ldc: m,
        sym: false,
    });
    Ok(())
}

/// `C ← Aᵀ A` without allocating (`A` is `k x m`, `C` is `m x m`); each entry pair `(i, j)`,
/// `(j, i)` is computed once, so `C` is exactly symmetric. Errors:
/// [`LtiError::DimensionMismatch`] naming `C`.
pub fn syrk_tn_into(c: &mut DMatrix<f64>, a: &DMatrix<f64>) -> Result<()> {
    let (k, m) = a.shape();
    if c.shape() != (m, m) {
        return Err(mismatch("C in C ← AᵀA", (m, m), c.shape()));
    }
    dispatch(Tn {
        d: Dims { m, n: m, k },
        alpha: 1.0,
        a: strided(a),
        b: strided(a),
        beta: 0.0,
        c: c.as_mut_slice(),
        ldc: m,
        sym: true,
    });
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::abs_diff_eq;
    use proptest::prelude::*;
    use test_support::cases::proptest_cases;

    /// A `rows x cols` matrix with entries in [-1, 1) from a small LCG: deterministic, no
    /// extra dependency (shared with the Schur kernel's unit tests).
    pub(crate) fn mat(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        DMatrix::from_fn(rows, cols, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    fn close(x: &DMatrix<f64>, y: &DMatrix<f64>, k: usize) -> bool {
        let scale = 1.0 + y.amax();
        x.shape() == y.shape() && abs_diff_eq!(x, y, epsilon = 1e-14 * (k as f64 + 1.0) * scale)
    }

    fn check_all(m: usize, n: usize, k: usize, alpha: f64, beta: f64, seed: u64) {
        let a = mat(m, k, seed);
        let b = mat(k, n, seed + 1);
        let c0 = mat(m, n, seed + 2);
        let mut expect = c0.clone() * beta;
        expect += &a * &b * alpha;
        // A fresh output: NaN-filled for beta = 0 (must be overwritten, not propagated).
        let fresh = || {
            if beta == 0.0 {
                DMatrix::from_element(m, n, f64::NAN)
            } else {
                c0.clone()
            }
        };
        let mut c = fresh();
        gemm_into(&mut c, alpha, &a, &b, beta).unwrap();
        assert!(close(&c, &expect, k), "nn {m}x{n}x{k}");

        let bt = b.transpose();
        let mut c = fresh();
        gemm_nt_into(&mut c, alpha, &a, &bt, beta).unwrap();
        assert!(close(&c, &expect, k), "nt {m}x{n}x{k}");

        let at = a.transpose();
        let mut c = fresh();
        gemm_tn_into(&mut c, alpha, &at, &b, beta).unwrap();
        assert!(close(&c, &expect, k), "tn {m}x{n}x{k}");

        let mut s = DMatrix::from_element(k, k, f64::NAN);
        syrk_tn_into(&mut s, &a).unwrap();
        let es = a.transpose() * &a;
        assert!(close(&s, &es, m), "syrk {m}x{k}");
        assert_eq!(s, s.transpose(), "syrk symmetric");
    }

    /// Products on both sides of the faer crossover ([`FAER_MIN_MULS`]) agree with nalgebra's,
    /// for every β (β = 0 overwrites a NaN-filled output) and for `B` given transposed.
    #[test]
    fn products_across_the_faer_crossover() {
        let edge = 96;
        assert!(edge * edge * edge >= FAER_MIN_MULS && 95 * 95 * 95 < FAER_MIN_MULS);
        for (m, n, k) in [(95, 95, 95), (96, 96, 96), (130, 7, 1200), (150, 140, 60)] {
            for beta in [0.0, 1.0, -0.5] {
                check_all(m, n, k, 0.75, beta, (m * n + k) as u64);
            }
        }
    }

    #[test]
    fn matches_nalgebra_on_edge_shapes() {
        let dims = [0usize, 1, 2, 3, 4, 5, 7, 8, 9, 12, 16, 17, 28, 33];
        let mut seed = 1;
        for &m in &dims {
            for &n in &[0usize, 1, 3, 4, 5, 8, 28] {
                for &k in &[0usize, 1, 3, 4, 6, 28] {
                    check_all(m, n, k, 1.0, 0.0, seed);
                    check_all(m, n, k, -0.7, 1.0, seed + 7);
                    check_all(m, n, k, 2.0, 0.5, seed + 13);
                    seed += 17;
                }
            }
        }
    }

    #[test]
    fn beta_zero_overwrites_nan_and_alpha_zero_keeps_beta_c() {
        let a = DMatrix::from_element(3, 2, f64::NAN);
        let b = mat(2, 4, 3);
        let mut c = DMatrix::from_element(3, 4, f64::NAN);
        // α = 0: A and B are not read (BLAS semantics), β = 0 zeroes C.
        gemm_into(&mut c, 0.0, &a, &b, 0.0).unwrap();
        assert!(c.iter().all(|&v| v == 0.0));
        let mut c = mat(3, 4, 5);
        let c0 = c.clone();
        gemm_into(&mut c, 0.0, &a, &b, 2.0).unwrap();
        assert_eq!(c, c0 * 2.0);
    }

    #[test]
    fn shape_errors_name_the_matrix() {
        let a = mat(3, 2, 1);
        let b = mat(3, 4, 2);
        let mut c = DMatrix::zeros(3, 4);
        let e = gemm_into(&mut c, 1.0, &a, &b, 0.0).unwrap_err();
        assert!(e.to_string().contains("B in"), "{e}");
        let b = mat(2, 4, 2);
        let mut c = DMatrix::zeros(4, 4);
        let e = gemm_into(&mut c, 1.0, &a, &b, 0.0).unwrap_err();
        assert!(e.to_string().contains("C in"), "{e}");
        assert!(gemm_tn_into(&mut c, 1.0, &a, &b, 0.0).is_err());
        assert!(gemm_nt_into(&mut c, 1.0, &a, &b, 0.0).is_err());
        assert!(syrk_tn_into(&mut c, &a).is_err());
    }

    #[test]
    fn tiled_moves_match_the_definitions() {
        for n in 0usize..=13 {
            let a = mat(n, n, 40 + n as u64);
            let mut t = DMatrix::from_element(n, n, f64::NAN);
            transpose_square(a.as_slice(), t.as_mut_slice(), n);
            assert_eq!(t, a.transpose(), "transpose {n}");
            let mut s = DMatrix::from_element(n, n, f64::NAN);
            symmetric_part(a.as_slice(), s.as_mut_slice(), n);
            assert_eq!(s, s.transpose(), "symmetric part {n} not exactly symmetric");
            let expect = (&a + a.transpose()) * 0.5;
            assert!((&s - &expect).amax() <= 1e-16, "symmetric part {n}");
            let mut m = a.clone();
            mirror_upper(m.as_mut_slice(), n);
            for j in 0..n {
                for i in 0..n {
                    let e = if i <= j { a[(i, j)] } else { a[(j, i)] };
                    assert_eq!(m[(i, j)], e, "mirror {n} ({i}, {j})");
                }
            }
            let nrm = frobenius_norm(a.as_slice());
            assert!(
                (nrm - a.norm()).abs() <= 1e-15 * (1.0 + a.norm()),
                "norm {n}"
            );
        }
        // Norm without overflow or underflow of the squares.
        let big = DMatrix::from_element(3, 3, 1e200);
        assert!((frobenius_norm(big.as_slice()) / 3e200 - 1.0).abs() < 1e-15);
        let tiny = DMatrix::from_element(3, 3, 1e-200);
        assert!((frobenius_norm(tiny.as_slice()) / 3e-200 - 1.0).abs() < 1e-15);
        assert!(frobenius_norm(&[1.0, f64::NAN]).is_nan());
        assert_eq!(frobenius_norm(&[1.0, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn upper_product_matches_nalgebra_on_and_above_the_diagonal() {
        for &n in &[0usize, 1, 2, 3, 4, 5, 7, 8, 9, 13, 28, 33] {
            for &k in &[0usize, 1, 5, 28] {
                let a = mat(n, k, 3 * n as u64 + k as u64);
                let b = mat(k, n, 7 * n as u64 + k as u64);
                let expect = &a * &b;
                // NaN-filled output: every entry on and above the diagonal must be written.
                let mut c = DMatrix::from_element(n, n, f64::NAN);
                for fma in [false, true] {
                    let kern = NnUpper {
                        n,
                        k,
                        a: Strided {
                            data: a.as_slice(),
                            ld: n,
                        },
                        b: Strided {
                            data: b.as_slice(),
                            ld: k,
                        },
                        c: c.as_mut_slice(),
                        ldc: n,
                    };
                    if fma {
                        dispatch(kern);
                    } else {
                        kern.run(pulp::Scalar);
                    }
                    for j in 0..n {
                        for i in 0..=j {
                            let (x, e) = (c[(i, j)], expect[(i, j)]);
                            assert!(
                                (x - e).abs() <= 1e-14 * (k as f64 + 1.0),
                                "upper {n}x{k} ({i}, {j}): {x} vs {e}"
                            );
                        }
                    }
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(proptest_cases(48)))]
        #[test]
        fn random_shapes_match_nalgebra(
            m in 0usize..40, n in 0usize..40, k in 0usize..40,
            alpha in -2.0f64..2.0, beta_pick in 0usize..3, seed in 0u64..1000,
        ) {
            let beta = [0.0, 1.0, -0.3][beta_pick];
            check_all(m, n, k, alpha, beta, seed);
        }
    }
}
