//! Householder reduction to upper Hessenberg form with backward accumulation of `Q`
//! (Golub & Van Loan Alg. 7.4.2, LAPACK `dgehrd`/`dorghr`).

use crate::kernels::frobenius_norm;
use crate::simd::madd;

/// Householder reduction of the column-major `n x n` matrix `h` to upper Hessenberg form,
/// `h ← Qᵀ h Q`, with `u ← Q`. `w`, `v` and `taus` are scratch vectors of length `n`.
///
/// `Q = H₀ H₁ ⋯ H_{n−3}` is formed after the reduction by backward accumulation (LAPACK
/// `dorghr`/`dorg2r`): `H_k` is applied from the left to the trailing block only, where the
/// partial product is not the identity, which takes 2/3 of the flops of accumulating `Q`
/// during the reduction. The reflector vectors are kept below the subdiagonal of `h` until
/// then.
#[inline(always)]
pub(super) fn hessenberg<S: pulp::Simd>(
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
