//! The benches' shared input recipe (the same as `benches/scipy_lyapunov.py` at the
//! workspace root), included by `lti_core.rs` and `faer_crossover.rs` so that both measure the
//! same matrices.
use lti_core::nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A stable matrix with complex pairs: random `M` (entries in [-1, 1]) shifted so its
/// eigenvalues have real part ≤ −0.1 (`M − (ρ_G + 0.1) I` with ρ_G the Gershgorin radius of the
/// symmetric part, keeping the skew part), and `Q = B Bᵀ` with `B` n x 3.
pub fn inputs(n: usize, seed: u64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let m = DMatrix::<f64>::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    let sym = (&m + m.transpose()) * 0.5;
    let g = (0..n)
        .map(|i| sym.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let a = m - DMatrix::identity(n, n) * (g + 0.1);
    let b = DMatrix::<f64>::from_fn(n, 3, |_, _| r.random_range(-1.0..1.0));
    let q = &b * b.transpose();
    (a, q)
}
