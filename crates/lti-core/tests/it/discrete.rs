//! Matrix exponential and exact white-noise discretization against closed forms and
//! independent methods.

use crate::common;

use approx::abs_diff_eq;
use lti_core::discrete::{discretize, expm, psd_factor};
use lti_core::{controllability_gramian, LtiError, StateSpace};
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;

/// Taylor series with many terms (reference for small norms).
fn taylor(a: &DMatrix<f64>, terms: usize) -> DMatrix<f64> {
    let n = a.nrows();
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..terms {
        term = &term * a / k as f64;
        sum += &term;
    }
    sum
}

#[test]
fn expm_diagonal() {
    // Norms spanning every Padé degree and the squaring branch.
    for d in [1e-3, 0.2, 0.9, 2.0, 5.0, 30.0, -40.0] {
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![d, -d / 2.0, 0.0]));
        let e = expm(&a).unwrap();
        let want = [d.exp(), (-d / 2.0).exp(), 1.0];
        for i in 0..3 {
            let rel = (e[(i, i)] - want[i]).abs() / want[i];
            assert!(
                rel < 1e-13,
                "d = {d}, entry {i}: {} vs {}",
                e[(i, i)],
                want[i]
            );
        }
        assert!(e[(0, 1)].abs() < 1e-300 && e[(2, 0)].abs() < 1e-300);
    }
}

#[test]
fn expm_nilpotent() {
    // N strictly upper triangular (N^3 = 0): e^N = I + N + N²/2 exactly.
    for s in [0.01, 1.0, 10.0, 100.0] {
        let n = dmatrix![0.0, s, 2.0 * s; 0.0, 0.0, -s; 0.0, 0.0, 0.0];
        let want = DMatrix::identity(3, 3) + &n + &n * &n / 2.0;
        let e = expm(&n).unwrap();
        assert!(
            abs_diff_eq!(e, want, epsilon = 1e-13 * want.amax()),
            "s = {s}: e^N = {e} vs {want}"
        );
    }
}

#[test]
fn expm_rotation_generator() {
    for t in [0.001, 0.5, 1.0, 3.0, 10.0, 100.0] {
        let a = dmatrix![0.0, -t; t, 0.0];
        let e = expm(&a).unwrap();
        let want = dmatrix![t.cos(), -t.sin(); t.sin(), t.cos()];
        // Squaring amplifies rounding roughly by the number of squarings.
        assert!(
            abs_diff_eq!(e, want, epsilon = 1e-13 * t.max(1.0)),
            "t = {t}: e^A = {e} vs {want}"
        );
    }
}

#[test]
fn expm_inverse_and_taylor() {
    let a = dmatrix![-1.0, 2.0, 0.3; 0.5, -3.0, 1.0; 0.0, 0.7, -0.2];
    for s in [0.01, 0.1, 1.0, 4.0] {
        let m = &a * s;
        let (e, einv) = (expm(&m).unwrap(), expm(&(-&m)).unwrap());
        // Rounding in the product is relative to ‖e^A‖ ‖e^-A‖.
        let cond = e.amax() * einv.amax();
        let prod = &e * &einv;
        assert!(
            abs_diff_eq!(
                prod,
                DMatrix::identity(3, 3),
                epsilon = 1e-14 * cond.max(1.0)
            ),
            "scale {s}: e^A e^-A = {prod} (cond {cond:e})"
        );
    }
    // Small norm: against a 30-term Taylor series.
    let m = &a * 0.05;
    let (e, t) = (expm(&m).unwrap(), taylor(&m, 30));
    assert!(
        abs_diff_eq!(e, t, epsilon = 1e-15),
        "e^A = {e} vs Taylor {t}"
    );
}

#[test]
fn expm_empty_and_bad_input() {
    assert_eq!(expm(&DMatrix::zeros(0, 0)).unwrap().nrows(), 0);
    assert!(matches!(
        expm(&DMatrix::zeros(2, 3)),
        Err(LtiError::NotSquare { .. })
    ));
    assert!(matches!(
        expm(&dmatrix![1.0, f64::NAN; 0.0, 1.0]),
        Err(LtiError::NonFinite { row: 0, col: 1, .. })
    ));
    assert!(matches!(
        expm(&dmatrix![1e6]),
        Err(LtiError::InvalidArgument { what: "A", .. })
    ));
}

#[test]
fn qd_scalar_closed_form() {
    for (a, b, dt) in [
        (-2.0, 1.0, 0.1),
        (-0.01, 3.0, 1.0),
        (0.5, 2.0, 0.3),
        (-50.0, 0.7, 0.01),
    ] {
        let d = discretize(&dmatrix![a], &dmatrix![b], dt).unwrap();
        let want: f64 = b * b * ((2.0 * a * dt).exp() - 1.0) / (2.0 * a);
        assert!(
            (d.qd[(0, 0)] - want).abs() < 1e-13 * want,
            "a = {a}: {} vs {want}",
            d.qd[(0, 0)]
        );
        assert!((d.ad[(0, 0)] - (a * dt).exp()).abs() < 1e-14);
        assert!((d.lq[(0, 0)].abs() - want.sqrt()).abs() < 1e-13 * want.sqrt());
    }
}

#[test]
fn double_integrator_closed_form() {
    // ẋ1 = x2, ẋ2 = w: Qd = [[dt³/3, dt²/2], [dt²/2, dt]], rank 2 but badly conditioned.
    let dt = 0.01;
    let d = discretize(&dmatrix![0.0, 1.0; 0.0, 0.0], &dmatrix![0.0; 1.0], dt).unwrap();
    let want = dmatrix![dt.powi(3) / 3.0, dt * dt / 2.0; dt * dt / 2.0, dt];
    assert!(abs_diff_eq!(d.qd, want, epsilon = 1e-15));
    assert!(abs_diff_eq!(
        d.ad,
        dmatrix![1.0, dt; 0.0, 1.0],
        epsilon = 1e-15
    ));
    assert!(abs_diff_eq!(
        &d.lq * d.lq.transpose(),
        want,
        epsilon = 1e-15
    ));
}

#[test]
fn semidefinite_qd_is_factored() {
    // Noise into one decoupled state only: Qd has a zero row/column.
    let a = dmatrix![-1.0, 0.0; 0.0, -2.0];
    let d = discretize(&a, &dmatrix![1.0; 0.0], 0.1).unwrap();
    assert_eq!(d.qd[(1, 1)], 0.0);
    assert!(abs_diff_eq!(
        &d.lq * d.lq.transpose(),
        d.qd,
        epsilon = 1e-16
    ));
}

fn stable_matrix(n: usize, seed: &[f64]) -> DMatrix<f64> {
    let m = DMatrix::from_fn(n, n, |i, j| seed[(i * n + j) % seed.len()]);
    // Shift to be stable (Gershgorin): A = M - (‖M‖∞ + 0.1) I.
    let shift = (0..n)
        .map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
        + 0.1;
    m - DMatrix::identity(n, n) * shift
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(24)))]
    /// Stationarity: with the continuous Gramian P, A_d P A_dᵀ + Q_d − P = 0.
    #[test]
    fn stationary_covariance_is_continuous_gramian(
        n in 1usize..7,
        m in 1usize..3,
        seed in proptest::collection::vec(-3.0f64..3.0, 49),
        bs in proptest::collection::vec(-2.0f64..2.0, 14),
        dt in 1e-3f64..0.5,
    ) {
        let a = stable_matrix(n, &seed);
        let b = DMatrix::from_fn(n, m, |i, j| bs[(i * m + j) % bs.len()]);
        let sys = StateSpace::strictly_proper(a.clone(), b.clone(), DMatrix::identity(n, n)).unwrap();
        let p = controllability_gramian(&sys).unwrap();
        let d = discretize(&a, &b, dt).unwrap();
        let res = &d.ad * &p * d.ad.transpose() + &d.qd - &p;
        let scale = p.amax().max(1e-300);
        prop_assert!(res.amax() <= 1e-11 * scale, "residual {:e} (scale {:e})", res.amax(), scale);
        // The factor reproduces Qd.
        prop_assert!(abs_diff_eq!(&d.lq * d.lq.transpose(), d.qd, epsilon = 1e-12 * d.qd.amax().max(1e-300)));
    }

    /// e^{A} e^{-A} = I and e^{A/2}² = e^{A} for random matrices of moderate norm.
    #[test]
    fn expm_group_identities(
        n in 1usize..6,
        seed in proptest::collection::vec(-4.0f64..4.0, 36),
    ) {
        let a = DMatrix::from_fn(n, n, |i, j| seed[(i * n + j) % seed.len()]);
        let e = expm(&a).unwrap();
        let einv = expm(&(-&a)).unwrap();
        let cond = e.amax() * einv.amax();
        let prod = &e * &einv;
        prop_assert!(abs_diff_eq!(prod, DMatrix::identity(n, n), epsilon = 1e-13 * cond.max(1.0) * (n as f64)), "e^A e^-A = {} (cond {:e})", prod, cond);
        let h = expm(&(&a * 0.5)).unwrap();
        prop_assert!(abs_diff_eq!(&h * &h, e, epsilon = 1e-12 * e.amax().max(1.0)));
    }
}

#[test]
fn discretize_bad_input() {
    let a = dmatrix![-1.0];
    let b = dmatrix![1.0];
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            discretize(&a, &b, dt),
            Err(LtiError::InvalidArgument { what: "dt", .. })
        ));
    }
    assert!(matches!(
        discretize(&DMatrix::zeros(2, 1), &b, 0.1),
        Err(LtiError::NotSquare { .. })
    ));
    assert!(matches!(
        discretize(&a, &DMatrix::zeros(2, 1), 0.1),
        Err(LtiError::DimensionMismatch { what: "B", .. })
    ));
    assert!(matches!(
        discretize(&a, &dmatrix![f64::INFINITY], 0.1),
        Err(LtiError::NonFinite { what: "B", .. })
    ));
    assert!(matches!(
        psd_factor(&dmatrix![1.0, 0.0; 0.0, -1.0]),
        Err(LtiError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        psd_factor(&dmatrix![1.0, 0.5; 0.0, 1.0]),
        Err(LtiError::NotSymmetric { .. })
    ));
}
