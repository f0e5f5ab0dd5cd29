//! Francis implicit double-shift QR on a Hessenberg matrix (LAPACK `dlahqr`).

use super::lanv2::lanv2;
use crate::simd::madd;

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
pub(super) fn francis<S: pulp::Simd>(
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
    let ulp = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    let smlnum = safmin * (n as f64 / ulp);

    let mut total = 0usize;
    let mut kdefl = 0usize;
    let mut i = n - 1;
    loop {
        let mut l = 0usize;
        // Iterate until a 1x1 or 2x2 block splits off at the bottom of the active window.
        loop {
            l = deflation_row(h, scratch, n, l, i, smlnum);
            if l > 0 {
                h[(l - 1) * n + l] = 0.0; // h(l, l-1)
            }
            if l + 1 >= i {
                break; // converged: 1x1 (l == i) or 2x2 (l == i - 1)
            }
            if total >= cap {
                return Err((total, i));
            }
            total += 1;
            kdefl += 1;
            let sh = shifts(h, n, l, i, kdefl);
            let m = bulge_start(h, scratch, n, l, i, &sh);
            let v = start_vector(h, n, m, &sh);
            qr_sweep(simd, h, z, n, l, m, i, v);
        }
        if l == i {
            wr[i] = h[i * n + i];
            wi[i] = 0.0;
        } else {
            standardize_block(h, z, n, i, wr, wi);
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

/// The shifts `rt1r + i rt1i`, `rt2r + i rt2i` of a double-shift step.
#[derive(Clone, Copy)]
struct Shifts {
    rt1r: f64,
    rt1i: f64,
    rt2r: f64,
    rt2i: f64,
}

/// The top row `l` of the active window `l..=i` after deflation: the first row `k ≤ i`, searching
/// up from `i` and not above `l`, whose subdiagonal `h(k, k-1)` is negligible (a single small
/// subdiagonal element, dlahqr's test). The entries read are also copied to the scratch `dg`
/// (diagonal) and `sb` (subdiagonal) for [`bulge_start`].
#[inline(always)]
fn deflation_row(
    h: &[f64],
    scratch: &mut [f64],
    n: usize,
    l: usize,
    i: usize,
    smlnum: f64,
) -> usize {
    let ulp = f64::EPSILON;
    let idx = |r: usize, c: usize| c * n + r;
    // (The diagonal entry h(k, k) is carried over from the previous k; h(k-1, k-1)
    // and h(k, k-1) are adjacent in memory.)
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
    k
}

/// The shifts of the step (dlahqr): the eigenvalues of the trailing 2x2 block of the window
/// `l..=i` (a real pair replaced by the one closer to `h(i, i)`, twice), or an exceptional
/// shift every `KEXSH` steps without deflation (`kdefl`).
#[inline(always)]
fn shifts(h: &[f64], n: usize, l: usize, i: usize, kdefl: usize) -> Shifts {
    const DAT1: f64 = 0.75;
    const DAT2: f64 = -0.4375;
    const KEXSH: usize = 10;
    let idx = |r: usize, c: usize| c * n + r;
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

    Shifts {
        rt1r,
        rt1i,
        rt2r,
        rt2i,
    }
}

/// The (scaled) first column of the shift polynomial `(H − rt1)(H − rt2) e_m` restricted to rows
/// `m..m+3` (dlahqr's `v`), normalized by the sum of its magnitudes.
#[inline(always)]
fn start_vector(h: &[f64], n: usize, m: usize, sh: &Shifts) -> [f64; 3] {
    let Shifts {
        rt1r,
        rt1i,
        rt2r,
        rt2i,
    } = *sh;
    let idx = |r: usize, c: usize| c * n + r;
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
}

/// The row `m` (`l ≤ m ≤ i − 2`) where the bulge of the step starts: the lowest with two
/// consecutive small subdiagonal elements (dlahqr), `l` if there is none.
///
/// dlahqr computes the (scaled) first column `v` of the shift polynomial at every
/// candidate m and tests whether `h(m, m-1)·(|v₂| + |v₃|)` is negligible against
/// `|v₁|·(...)`. The test is homogeneous in `v`, so it is screened first without
/// the three divisions of the scaling; the scaled test decides whenever the
/// screen is not clearly negative or not safely finite (the screen would only
/// disagree with it within rounding of a heuristic threshold).
#[inline(always)]
fn bulge_start(h: &[f64], scratch: &mut [f64], n: usize, l: usize, i: usize, sh: &Shifts) -> usize {
    // Below this the unscaled screen of the two-small-subdiagonals test may have underflowed.
    const SCREEN_MIN: f64 = 1e-280;
    let ulp = f64::EPSILON;
    let idx = |r: usize, c: usize| c * n + r;
    let Shifts {
        rt1r,
        rt1i,
        rt2r,
        rt2i,
    } = *sh;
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
            let clear = h00.is_finite() & h01.is_finite() & (h01 > SCREEN_MIN) & (h00 > ulp * h01);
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
                let v = start_vector(h, n, m, sh);
                let h00 = hsub * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs() * hm1;
                if h00 <= ulp * h01 {
                    break;
                }
            }
            m -= 1;
        }
    }
    m
}

/// Double-shift QR sweep of the window `l..=i`: chases the bulge that starts at row `m` (first
/// reflector from `v`) down to `i`, updating `h` and accumulating into `z`.
///
/// Row updates are fused in pairs of consecutive 3-row reflectors: the first of a
/// pair is applied at once only to the three columns its column update needs; the
/// second then applies both, in order, to the columns right of them (rows
/// k-1..k+2, one load and store per entry for two reflectors). Every entry sees
/// the same operations in the same order as with immediate updates.
#[inline(always)]
fn qr_sweep<S: pulp::Simd>(
    simd: S,
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    l: usize,
    m: usize,
    i: usize,
    mut v: [f64; 3],
) {
    let idx = |r: usize, c: usize| c * n + r;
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

/// Standardizes the converged 2x2 block at rows/columns `i-1, i` (LAPACK `dlanv2`), applies its
/// rotation to the rest of `h` and to `z`, and stores its eigenvalues in `wr + i wi`.
#[inline(always)]
fn standardize_block(
    h: &mut [f64],
    z: &mut [f64],
    n: usize,
    i: usize,
    wr: &mut [f64],
    wi: &mut [f64],
) {
    let idx = |r: usize, c: usize| c * n + r;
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
