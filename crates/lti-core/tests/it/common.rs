//! Reference solvers shared by the lti-core test modules, and the shared seeded generators and
//! case-count knob of `test-support` under the names these modules use.
#![allow(dead_code)]

use nalgebra::DMatrix;
pub use test_support::cases::proptest_cases;
pub use test_support::random::{psd, rng, stable, uniform};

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
