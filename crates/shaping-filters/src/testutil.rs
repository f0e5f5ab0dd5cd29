//! Test helper: direct complex evaluation of `C (sI − A)⁻¹ B + D` (independent of the
//! realizations under test; used until `lti_core::freq` is available).

use lti_core::{Complex64, StateSpace};
use nalgebra::DMatrix;

/// `H(s) = C (sI − A)⁻¹ B + D` by a dense complex LU solve.
pub(crate) fn eval(sys: &StateSpace, s: Complex64) -> DMatrix<Complex64> {
    let n = sys.n_states();
    let to_c = |m: &DMatrix<f64>| m.map(|v| Complex64::new(v, 0.0));
    let a = to_c(sys.a());
    let b = to_c(sys.b());
    let c = to_c(sys.c());
    let d = to_c(sys.d());
    if n == 0 {
        return d;
    }
    let m = DMatrix::<Complex64>::identity(n, n) * s - a;
    let x = m.lu().solve(&b).expect("sI - A singular at test frequency");
    c * x + d
}

/// Property-test case count (`PROPTEST_CASES`), shared with the workspace's other tests.
pub(crate) use test_support::cases::proptest_cases;
