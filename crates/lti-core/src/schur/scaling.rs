//! Range scaling (a power of two bringing the largest entry into range, LAPACK `dgees`) and
//! diagonal balancing by powers of two (EISPACK `balanc`).

/// The largest entry of the matrix the iteration sees is kept in `[2^-BIGNUM_EXP, 2^BIGNUM_EXP]`
/// = `[2^-459, 2^459]` (≈ 6.7e-139 to 1.5e138), LAPACK `dgees`'s range (`SMLNUM = √safmin / ε
/// = 2^-511 / 2^-52`, `BIGNUM = 1 / SMLNUM`), so that the shifts, the 2x2 standardizations and
/// the deflation tests neither overflow nor lose everything to underflow.
const BIGNUM_EXP: i32 = 459;

/// The power of two `e` that brings `amax = max |a_ij|` into `[2^-BIGNUM_EXP, 2^BIGNUM_EXP]`
/// (`0` when it is already there, or zero); `A` is factored as `2^e A` and `T` and the
/// eigenvalues are scaled back by `2^-e` (LAPACK `dgees` does the same with `dlascl`).
pub(super) fn range_exponent(amax: f64) -> i32 {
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

/// Diagonal balancing by powers of two (EISPACK `balanc`, scaling only). On return
/// `h ← D⁻¹ h D` and `d` holds the diagonal of `D`.
pub(super) fn balance(h: &mut [f64], n: usize, d: &mut [f64]) {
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
