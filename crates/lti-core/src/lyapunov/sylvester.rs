//! The Bartels–Stewart back-substitution in Schur coordinates: `T Y + Y Tᵀ + W = 0` (and the
//! adjoint through the index reversal) over the 1x1 and 2x2 diagonal blocks of `T`.

use crate::error::{LtiError, Result};
use crate::kernels::mirror_upper;
use crate::schur::{Equation, RealSchur};
use crate::simd::{dispatch, madd, Kernel};

impl RealSchur {
    /// Solves `T Y + Y Tᵀ + W = 0` (direct) or `Tᵀ Y + Y T + W = 0` (adjoint) in place: `y`
    /// holds the symmetric `W` (only its upper triangle is read, in both cases) and receives
    /// `Y`. `tf` is `n²` scratch (`T'` for the adjoint).
    pub(super) fn solve_schur_in_place(
        &self,
        y: &mut [f64],
        tf: &mut [f64],
        kind: Equation,
    ) -> Result<()> {
        let n = self.n();
        let tol = n as f64 * f64::EPSILON * self.t_norm();
        let (wr, wi) = (self.eigenvalues_re(), self.eigenvalues_im());
        // Every pair sum λ_i + λ_j has |Re| > tol when all real parts lie on one side of
        // ±tol/2 (the usual stable case): then the per-block test cannot fire and is skipped.
        let (lo, hi) = wr
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let check = !(hi < -0.5 * tol || lo > 0.5 * tol);
        match kind {
            Equation::Direct => {
                let eig = |k: usize| (wr[k], wi[k]);
                sylv_sym_upper(self.t().as_slice(), n, y, &eig, tol, check)
            }
            Equation::Adjoint => {
                // T' = P Tᵀ P: T'[p, q] = T[n-1-q, n-1-p]
                let t = self.t().as_slice();
                for qc in 0..n {
                    for p in 0..n {
                        tf[qc * n + p] = t[(n - 1 - p) * n + (n - 1 - qc)];
                    }
                }
                // The kernel reads the upper triangle of P W P, i.e. the lower one of W, which
                // the basis change leaves unset: mirror the upper triangle first.
                mirror_upper(y, n);
                y.reverse();
                let eig = |k: usize| (wr[n - 1 - k], wi[n - 1 - k]);
                let r = sylv_sym_upper(tf, n, y, &eig, tol, check);
                y.reverse();
                r
            }
        }
    }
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
        fn run<S: pulp::Simd>(self, _simd: S) -> Result<()> {
            sylv_sym_upper_body::<S>(self.t, self.n, self.y, self.eig, self.tol, self.check)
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
fn sylv_sym_upper_body<S: pulp::Simd>(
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
                            *wa = madd::<S>(b, ya1, madd::<S>(a, ya0, *wa));
                            *wb = madd::<S>(b, yb1, madd::<S>(a, yb0, *wb));
                        }
                    }
                    (1, 2) => {
                        let (ca, cb) = right[..2 * n].split_at_mut(n);
                        let (ya0, yb0) = (ca[r0], cb[r0]);
                        for ((wa, wb), &a) in ca[..r0].iter_mut().zip(cb[..r0].iter_mut()).zip(t0) {
                            *wa = madd::<S>(a, ya0, *wa);
                            *wb = madd::<S>(a, yb0, *wb);
                        }
                    }
                    (2, _) => {
                        let (above, rest) = right[..n].split_at_mut(r0);
                        let (y0, y1) = (rest[0], rest[1]);
                        for ((w, &a), &b) in above.iter_mut().zip(t0).zip(t1) {
                            *w = madd::<S>(b, y1, madd::<S>(a, y0, *w));
                        }
                    }
                    _ => {
                        let (above, rest) = right[..n].split_at_mut(r0);
                        let y0 = rest[0];
                        for (w, &a) in above.iter_mut().zip(t0) {
                            *w = madd::<S>(a, y0, *w);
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
                        let v = madd::<S>(y1, sta, madd::<S>(t1, sya, *w));
                        *w = madd::<S>(y2, stb, madd::<S>(t2, syb, v));
                    }
                }
            } else {
                for (l, col) in left.chunks_exact_mut(n).enumerate() {
                    let rows = (l + 1).next_multiple_of(4).min(c0);
                    let (sya, sta) = (ya[l], ta[l]);
                    for ((w, &y1), &t1) in col[..rows].iter_mut().zip(&ya[..rows]).zip(&ta[..rows])
                    {
                        *w = madd::<S>(y1, sta, madd::<S>(t1, sya, *w));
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
