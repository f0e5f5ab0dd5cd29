//! Seeded test matrices and the property-test case count shared by the lti-core test binaries.
#![allow(dead_code)]

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Property-test case count: `default`, or `PROPTEST_CASES` when it is set, so that one
/// variable scales every property test for a soak run (`PROPTEST_CASES=2000 cargo test
/// --release`; proptest itself lets an explicit count win over the variable).
pub fn proptest_cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A seeded RNG.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `n x m` matrix with entries uniform in [-1, 1].
pub fn random(r: &mut ChaCha8Rng, n: usize, m: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, m, |_, _| r.random_range(-1.0..1.0))
}

/// Random stable matrix of one of several kinds (`kind % 4`):
/// 0: random matrix shifted by its Gershgorin bound (all eigenvalues in Re < -0.1);
/// 1: similarity `S Λ S⁻¹` of a real block-diagonal Λ with complex pairs (2x2 rotation blocks);
/// 2: like 1 but with repeated eigenvalues (a few distinct values, repeated, some in Jordan
///    chains);
/// 3: random matrix shifted so that its eigenvalues sit just left of the axis (the shift is the
///    Gershgorin bound of its skew part plus margin 0.05), with a wide spread of scales.
pub fn stable(r: &mut ChaCha8Rng, n: usize, kind: u32) -> DMatrix<f64> {
    match kind % 4 {
        0 => {
            let m = random(r, n, n);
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
            let s = DMatrix::identity(n, n) + random(r, n, n) * (0.3 / (n as f64).sqrt());
            let si = s.clone().try_inverse().expect("S is well conditioned");
            &s * l * si
        }
        _ => {
            let m = random(r, n, n) * 3.0;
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

/// Random symmetric positive semidefinite `Q = B Bᵀ`, `B` is `n x m`.
pub fn psd(r: &mut ChaCha8Rng, n: usize, m: usize) -> DMatrix<f64> {
    let b = random(r, n, m);
    &b * b.transpose()
}

/// Dense Kronecker-product reference: `(I ⊗ A + A ⊗ I) vec X = −vec Q` by LU.
pub fn kron_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let big = eye.kronecker(a) + a.kronecker(&eye);
    let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
    let sol = big.lu().solve(&rhs).expect("nonsingular Kronecker system");
    DMatrix::from_column_slice(n, n, sol.as_slice())
}

/// Relative residual ‖A X + X Aᵀ + Q‖ / (‖A‖‖X‖ + ‖Q‖) (Frobenius norms).
pub fn lyap_residual(a: &DMatrix<f64>, x: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    let r = a * x + x * a.transpose() + q;
    r.norm() / (a.norm() * x.norm() + q.norm())
}
