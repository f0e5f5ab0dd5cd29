//! A well-conditioned realization of the `[N/N]` Padé approximant of `e^{-sT}`.
//!
//! The `[N/N]` Padé approximant is all-pass: `H(s) = den(−s)/den(s)` with
//! `den(s) = Σ c_k (sT)^k`, `c_k = (2N−k)! N! / ((2N)! k! (N−k)!)`. A companion-form
//! realization has coefficients up to `T^{-N}` (≈ 1e17 for `N = 8`, `T = 0.088 s`), and the
//! eigenvalues of a plant containing it lose accuracy (the H2 norm of the paper's plant moves
//! in the 4th digit at `N = 4` and the loop looks unstable at `N = 8`). This module realizes
//! the same transfer function as a cascade of first-order (`(−s − p)/(s − p)`) and
//! second-order all-pass sections in scaled modal form, whose entries are of the order of the
//! pole magnitudes.

use crate::error::{invalid, Result};
use lti_core::StateSpace;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// Coefficients `c_0..c_N` of the Padé denominator in `x = sT`.
fn pade_coefficients(n: usize) -> Vec<f64> {
    let mut c = vec![1.0f64; n + 1];
    for k in 1..=n {
        c[k] = c[k - 1] * ((n - k + 1) as f64) / (((2 * n - k + 1) * k) as f64);
    }
    c
}

/// Roots (in `x = sT`) of `Σ c_k x^k`, polished by Newton's method.
fn pade_roots(n: usize) -> Vec<Complex64> {
    let c = pade_coefficients(n);
    let mut comp = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        comp[(i + 1, i)] = 1.0;
    }
    for k in 0..n {
        comp[(k, n - 1)] = -c[k] / c[n];
    }
    let eval = |x: Complex64| {
        let mut p = Complex64::new(0.0, 0.0);
        let mut dp = Complex64::new(0.0, 0.0);
        for k in (0..=n).rev() {
            dp = dp * x + p;
            p = p * x + c[k];
        }
        (p, dp)
    };
    comp.complex_eigenvalues()
        .iter()
        .map(|&r0| {
            let mut r = r0;
            for _ in 0..20 {
                let (p, dp) = eval(r);
                if dp.norm() == 0.0 {
                    break;
                }
                let step = p / dp;
                r -= step;
                if step.norm() <= 1e-15 * r.norm() {
                    break;
                }
            }
            r
        })
        .collect()
}

/// One all-pass section `(A, B, C, D)`.
type Section = (DMatrix<f64>, DVector<f64>, DVector<f64>, f64);

/// `[N/N]` Padé approximant of the delay `e^{-s T}` as a cascade of all-pass sections
/// (1 input, 1 output, `N` states, `D = (−1)^N`).
pub fn pade_delay_cascade(order: usize, delay: f64) -> Result<StateSpace> {
    if order == 0 {
        return Err(invalid("road.pade_order", "must be >= 1"));
    }
    if !(delay.is_finite() && delay > 0.0) {
        return Err(invalid(
            "delay",
            format!("must be finite and > 0, got {delay}"),
        ));
    }
    let roots: Vec<Complex64> = pade_roots(order).into_iter().map(|r| r / delay).collect();
    let scale = roots.iter().map(|r| r.norm()).fold(0.0, f64::max);
    // Sections: (A, B, C, D).
    let mut sections: Vec<Section> = Vec::new();
    for r in &roots {
        if r.im.abs() <= 1e-9 * scale {
            // (−s − p)/(s − p) = −1 + (−2p)/(s − p), p < 0.
            let p = r.re;
            let g = (-2.0 * p).sqrt();
            sections.push((
                DMatrix::from_element(1, 1, p),
                DVector::from_element(1, g),
                DVector::from_element(1, g),
                -1.0,
            ));
        } else if r.im > 0.0 {
            // (s² + 2σ s + |p|²)/(s² − 2σ s + |p|²) = 1 + 4σ s/((s − σ)² + ω²).
            let (s, w) = (r.re, r.im);
            let beta = (4.0 * s.abs()).sqrt();
            sections.push((
                DMatrix::from_row_slice(2, 2, &[s, w, -w, s]),
                DVector::from_vec(vec![beta, 0.0]),
                DVector::from_vec(vec![4.0 * s / beta, -4.0 * s * s / (w * beta)]),
                1.0,
            ));
        }
    }
    // Series connection: u → section 1 → section 2 → …
    let n: usize = sections.iter().map(|s| s.0.nrows()).sum();
    if n != order {
        return Err(invalid(
            "road.pade_order",
            format!("Padé order {order}: root pairing failed ({n} states)"),
        ));
    }
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 1);
    let mut c = DMatrix::zeros(1, n);
    let mut d = 1.0;
    let mut off = 0;
    for (sa, sb, sc, sd) in &sections {
        let m = sa.nrows();
        // New section's input = current output y = c x + d u.
        a.view_mut((off, off), (m, m)).copy_from(sa);
        for i in 0..m {
            for j in 0..off {
                a[(off + i, j)] = sb[i] * c[(0, j)];
            }
            b[(off + i, 0)] = sb[i] * d;
        }
        // Output: sc xs + sd (c x + d u).
        for j in 0..off {
            c[(0, j)] *= sd;
        }
        for i in 0..m {
            c[(0, off + i)] = sc[i];
        }
        d *= sd;
        off += m;
    }
    Ok(StateSpace::new(a, b, c, DMatrix::from_element(1, 1, d))?)
}
