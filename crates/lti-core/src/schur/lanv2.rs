//! Standardized Schur form of a real 2x2 block (LAPACK `dlanv2`).

/// Result of [`lanv2`].
pub(super) struct Lanv2 {
    pub(super) a: f64,
    pub(super) b: f64,
    pub(super) c: f64,
    pub(super) d: f64,
    pub(super) rt1r: f64,
    pub(super) rt1i: f64,
    pub(super) rt2r: f64,
    pub(super) rt2i: f64,
    pub(super) cs: f64,
    pub(super) sn: f64,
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
pub(super) fn lanv2(mut a: f64, mut b: f64, mut c: f64, mut d: f64) -> Lanv2 {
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
