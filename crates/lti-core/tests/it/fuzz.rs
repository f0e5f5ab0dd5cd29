//! Fuzzing the public entry points of `lti-core` with proptest: arbitrary small
//! matrices (n ≤ 7) with NaN, ±∞, huge (1e300, f64::MAX), tiny and zero entries, empty and
//! mismatched shapes. Every call must return — no panic, no hang — and an `Ok` must hold no NaN
//! (and a nonnegative H2 norm); everything else is an `Err` value.
//!
//! Cases per target: `FUZZ_CASES` (default 256). The long run recorded in docs/reliability.md:
//! `FUZZ_CASES=10000 cargo test -p lti-core --test it fuzz::`.

use lti_core::nalgebra::DMatrix;
use lti_core::{
    care, controllability_gramian, freqresp, h2_norm, h2_norm_squared, lqr, output_covariance,
    solve_lyapunov, solve_lyapunov_adjoint, GeneralizedPlant, LtiError, RealSchur, SchurOptions,
    StateSpace,
};
use proptest::prelude::*;

fn cases() -> u32 {
    test_support::cases::fuzz_cases(256)
}

/// Whether `h2_norm_squared(sys)` must be `+∞` by its documentation: `D ≠ 0` or `A` not
/// stable (the same balanced Schur test it uses). Errors only where `h2_norm_squared` itself
/// would fail.
fn h2_must_be_infinite(sys: &StateSpace) -> Result<bool, LtiError> {
    if sys.d().iter().any(|&v| v != 0.0) {
        return Ok(true);
    }
    if sys.n_states() == 0 {
        return Ok(false);
    }
    Ok(!RealSchur::new_balanced(sys.a())?.is_stable())
}

/// Mostly ordinary numbers (so deep code paths are reached), sometimes pathological ones.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        12 => -3.0f64..3.0,
        2 => Just(0.0),
        1 => -1e8f64..1e8,
        1 => prop_oneof![Just(1e-300), Just(-1e-300), Just(5e-324)],
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(f64::MAX), Just(f64::MIN)],
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ]
}

/// A `rows x cols` matrix of wild entries.
fn mat(rows: usize, cols: usize) -> impl Strategy<Value = DMatrix<f64>> {
    proptest::collection::vec(wild(), rows * cols)
        .prop_map(move |v| DMatrix::from_column_slice(rows, cols, &v))
}

/// Dimension that is usually `n` but sometimes off by one (or zero) to exercise shape checks.
fn dim_near(n: usize) -> impl Strategy<Value = usize> {
    prop_oneof![8 => Just(n), 1 => Just(n + 1), 1 => Just(n.saturating_sub(1)), 1 => Just(0)]
}

fn no_nan(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| !v.is_nan())
}

/// `(A, Q)` with `A` `n x m` and `Q` `k x k`, shapes usually consistent.
fn lyap_input() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>)> {
    (0usize..=7)
        .prop_flat_map(|n| (Just(n), dim_near(n), dim_near(n)))
        .prop_flat_map(|(n, m, k)| (mat(n, m), mat(k, k)))
}

/// `(A, B, C, D)` with shapes usually consistent.
fn ss_input() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    (0usize..=6, 0usize..=3, 0usize..=3)
        .prop_flat_map(|(n, m, p)| (Just((n, m, p)), dim_near(n), dim_near(m), any::<bool>()))
        .prop_flat_map(|((n, m, p), nb, mc, zero_d)| {
            let d = if zero_d {
                Just(DMatrix::zeros(p, m)).boxed()
            } else {
                mat(p, m).boxed()
            };
            (mat(n, n), mat(nb, m), mat(p, mc), d)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// RealSchur (plain and balanced) and both Lyapunov solvers.
    #[test]
    fn schur_and_lyapunov_never_panic((a, q) in lyap_input(), balance in any::<bool>()) {
        match RealSchur::with_options(&a, SchurOptions::balanced(balance)) {
            Ok(s) => {
                prop_assert!(a.is_square() && a.iter().all(|v| v.is_finite()));
                prop_assert!(s.eigenvalues().iter().all(|z| z.re.is_finite() && z.im.is_finite()));
                prop_assert!(s.t().iter().all(|v| v.is_finite()));
                for x in [s.solve_lyapunov(&q), s.solve_lyapunov_adjoint(&q)].into_iter().flatten() {
                    prop_assert!(x.iter().all(|v| v.is_finite()), "non-finite X");
                    prop_assert_eq!(&x, &x.transpose());
                }
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        for x in [solve_lyapunov(&a, &q), solve_lyapunov_adjoint(&a, &q)].into_iter().flatten() {
            prop_assert!(x.iter().all(|v| v.is_finite()));
        }
    }

    /// StateSpace construction, H2 norm, Gramian, covariance and frequency response.
    #[test]
    fn state_space_h2_and_freqresp_never_panic((a, b, c, d) in ss_input(),
                                               omegas in proptest::collection::vec(wild(), 0..4)) {
        let Ok(sys) = StateSpace::new(a, b, c, d) else { return Ok(()); };
        match h2_norm_squared(&sys) {
            Ok(j) => {
                prop_assert!(j >= 0.0 && !j.is_nan(), "J = {}", j);
                // +∞ exactly for an unstable A or D ≠ 0 (documented), finite otherwise.
                let infinite = h2_must_be_infinite(&sys);
                prop_assert_eq!(Ok(j.is_infinite()), infinite, "J = {}", j);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        if let Ok(h) = h2_norm(&sys) {
            prop_assert!(h >= 0.0 && !h.is_nan());
        }
        if let Ok(p) = controllability_gramian(&sys) {
            prop_assert!(p.iter().all(|v| v.is_finite()));
        }
        if let Ok(y) = output_covariance(&sys) {
            prop_assert!(y.iter().all(|v| v.is_finite()));
        }
        let _ = sys.eigenvalues();
        let _ = sys.dc_gain();
        // Every Ok result is finite (overflow in C x is an error, see
        // `freqresp_with_huge_c_is_an_error_not_nan` below).
        if let Ok(hs) = freqresp(&sys, &omegas) {
            prop_assert!(omegas.iter().all(|w| w.is_finite()));
            for h in hs {
                prop_assert!(h.iter().all(|z| z.re.is_finite() && z.im.is_finite()), "non-finite H(jω)");
            }
        }
    }

    /// The CARE / LQR solver: a solution is finite, symmetric and stabilizing.
    #[test]
    fn care_never_panics(n in 0usize..=5, m in 0usize..=3, mb in 0usize..=3,
                         seed_sym in any::<bool>(),
                         a in mat(5, 5), b in mat(5, 3), q in mat(5, 5), r in mat(3, 3)) {
        let a = a.view((0, 0), (n, n)).into_owned();
        let b = b.view((0, 0), (n, mb)).into_owned();
        let mut q = q.view((0, 0), (n, n)).into_owned();
        let mut r = r.view((0, 0), (m, m)).into_owned();
        if seed_sym {
            // Make Q, R symmetric (PSD/PD when finite) to get past the input checks.
            q = &q * q.transpose();
            r = &r * r.transpose() + DMatrix::identity(m, m);
        }
        match care(&a, &b, &q, &r) {
            Ok(sol) => {
                prop_assert!(sol.p.iter().all(|v| v.is_finite()));
                prop_assert!(sol.k.iter().all(|v| v.is_finite()));
                prop_assert!(sol.closed_loop_abscissa < 0.0);
                prop_assert!(sol.residual <= 1e-8);
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        let _ = lqr(&a, &b, &q, &r);
    }

    /// Generalized plant construction and the static loop closure (eq. 16).
    #[test]
    fn close_static_never_panics(n in 0usize..=5, nw in 0usize..=2, nu in 0usize..=2,
                                 nz in 0usize..=2, ny in 0usize..=2, fr in 0usize..=3,
                                 fc in 0usize..=3, d22 in any::<bool>(),
                                 blocks in proptest::collection::vec(mat(5, 5), 10)) {
        let cut = |k: usize, r: usize, c: usize| blocks[k].view((0, 0), (r, c)).into_owned();
        let plant = GeneralizedPlant::new(
            cut(0, n, n), cut(1, n, nw), cut(2, n, nu), cut(3, nz, n), cut(4, nz, nw),
            cut(5, nz, nu), cut(6, ny, n), cut(7, ny, nw),
            if d22 { cut(8, ny, nu) } else { DMatrix::zeros(ny, nu) },
        );
        let Ok(plant) = plant else { return Ok(()); };
        let f = cut(9, fr.min(5), fc.min(5));
        match plant.close_static(&f) {
            Ok(cl) => {
                prop_assert!(no_nan(cl.a()) && no_nan(cl.b()) && no_nan(cl.c()) && no_nan(cl.d()));
                if let Ok(j) = h2_norm_squared(&cl) {
                    prop_assert!(j >= 0.0 && !j.is_nan());
                    // +∞ exactly for an unstable loop or a feedthrough D11 + D12 F D21 ≠ 0.
                    let infinite = h2_must_be_infinite(&cl);
                    prop_assert_eq!(Ok(j.is_infinite()), infinite, "J = {}", j);
                }
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
        let _ = plant.to_state_space();
    }
}

/// `C` with an entry f64::MAX makes `C (jωI − A)⁻¹ B` overflow inside the complex product
/// (∞ − ∞ = NaN, or ±∞): `freqresp` must return [`LtiError::NonFinite`] (as documented on
/// `FrequencyResponse::eval`), never `Ok` with a non-finite entry. The input was found by the
/// fuzzer.
#[test]
fn freqresp_with_huge_c_is_an_error_not_nan() {
    use lti_core::nalgebra::dmatrix;
    let a = dmatrix![0.0, 0.0, 0.0; -0.6150042995742983, 0.0, 0.0; 0.0, 0.0, 0.0];
    let b = dmatrix![0.0, 0.0; 0.0, 2.7468957743475113; 0.0, 0.0];
    let c = dmatrix![0.0, f64::MAX, 0.0];
    let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, 2)).unwrap();
    match freqresp(&sys, &[-1.269005278159]) {
        Err(LtiError::NonFinite { .. }) => {}
        other => panic!("expected a NonFinite error, got {other:?}"),
    }
}
