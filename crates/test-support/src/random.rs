//! Seeded random matrices for the property tests. Every generator draws from a
//! [`ChaCha8Rng`] seeded by [`rng`], so a failing case is reproduced from its seed alone.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
pub use rand_chacha::ChaCha8Rng;

/// A seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `rows x cols` matrix with entries uniform in [-1, 1), drawn in column-major order.
pub fn uniform(r: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| r.random_range(-1.0..1.0))
}

/// Random stable matrix of one of several kinds (`kind % 4`):
/// 0: random matrix shifted by its Gershgorin bound (all eigenvalues in Re < -0.1);
/// 1: similarity `S Λ S⁻¹` of a real block-diagonal Λ with complex pairs (2x2 rotation blocks);
/// 2: like 1 but with repeated eigenvalues (a few distinct values, repeated, some in Jordan
///    chains);
/// 3: random matrix shifted so that its eigenvalues sit just left of the axis (the shift is the
///    Gershgorin bound of its symmetric part plus margin 0.05), with a wide spread of scales.
pub fn stable(r: &mut ChaCha8Rng, n: usize, kind: u32) -> DMatrix<f64> {
    match kind % 4 {
        0 => {
            let m = uniform(r, n, n);
            let g = (0..n)
                .map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            m - DMatrix::identity(n, n) * (g + 0.1)
        }
        1 | 2 => {
            let repeated = kind % 4 == 2;
            let mut l = DMatrix::zeros(n, n);
            let mut i = 0;
            let distinct: Vec<(f64, f64)> = (0..3)
                .map(|_| (-r.random_range(0.1..3.0), r.random_range(0.2..5.0)))
                .collect();
            while i < n {
                let pick = r.random_range(0..3usize);
                let (re, im) = if repeated {
                    distinct[pick]
                } else {
                    (-r.random_range(0.1..3.0), r.random_range(0.2..5.0))
                };
                if i + 1 < n && r.random_bool(0.6) {
                    l[(i, i)] = re;
                    l[(i + 1, i + 1)] = re;
                    l[(i, i + 1)] = im;
                    l[(i + 1, i)] = -im;
                    i += 2;
                } else {
                    l[(i, i)] = re;
                    if repeated && i > 0 && l[(i - 1, i - 1)] == re && l[(i, i - 1)] == 0.0 {
                        l[(i - 1, i)] = 1.0; // Jordan chain
                    }
                    i += 1;
                }
            }
            // Well-conditioned similarity S = I + 0.3 R / √n.
            let s = DMatrix::identity(n, n) + uniform(r, n, n) * (0.3 / (n as f64).sqrt());
            let si = s.clone().try_inverse().expect("S is well conditioned");
            &s * l * si
        }
        _ => {
            let m = uniform(r, n, n) * 3.0;
            let skew = (&m - m.transpose()) * 0.5;
            let sym = (&m + m.transpose()) * 0.5;
            // eigenvalues of sym(m) bounded by Gershgorin; shift sym part to be negative
            let g = (0..n)
                .map(|i| sym.row(i).iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            skew + sym - DMatrix::identity(n, n) * (g + 0.05)
        }
    }
}

/// `A = M − (‖M‖_F + 1) I` with `M` uniform: its logarithmic norm is ≤ −1, so `A + E` is
/// stable for `‖E‖₂ < 1`.
pub fn stable_lognorm(r: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let m = uniform(r, n, n);
    let c = m.norm() + 1.0;
    m - DMatrix::identity(n, n) * c
}

/// Random symmetric positive semidefinite `Q = B Bᵀ`, `B` is `n x m` uniform.
pub fn psd(r: &mut ChaCha8Rng, n: usize, m: usize) -> DMatrix<f64> {
    let b = uniform(r, n, m);
    &b * b.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generators_are_seeded_and_stable() {
        assert_eq!(uniform(&mut rng(7), 3, 2), uniform(&mut rng(7), 3, 2));
        let mut r = rng(1);
        for kind in 0..4 {
            for n in [1, 4, 9] {
                let a = stable(&mut r, n, kind);
                let alpha = a
                    .complex_eigenvalues()
                    .iter()
                    .map(|l| l.re)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(alpha < 0.0, "kind {kind}, n {n}: abscissa {alpha}");
            }
        }
        let a = stable_lognorm(&mut r, 6);
        let sym = (&a + a.transpose()) * 0.5;
        assert!(sym.symmetric_eigenvalues().max() <= -1.0 + 1e-12);
        let q = psd(&mut r, 5, 2);
        assert_eq!(q, q.transpose());
        assert!(q.symmetric_eigenvalues().min() >= -1e-12);
    }
}
