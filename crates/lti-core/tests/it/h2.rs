//! H2 norms, Gramians and output covariances against closed forms (eqs. 19-21).

use crate::common;

use approx::relative_eq;
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{
    controllability_gramian, h2_norm, h2_norm_squared, observability_gramian, output_covariance,
    Complex64, StateSpace,
};

fn first_order(a: f64) -> StateSpace {
    StateSpace::strictly_proper(dmatrix![-a], dmatrix![1.0], dmatrix![1.0]).unwrap()
}

fn oscillator(zeta: f64, omega: f64) -> StateSpace {
    StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -omega * omega, -2.0 * zeta * omega],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
    )
    .unwrap()
}

#[test]
fn first_order_h2_is_one_over_sqrt_2a() {
    for a in [1e-2, 0.1, 0.5, 1.0, 2.0, 10.0, 1e3] {
        let h2 = h2_norm(&first_order(a)).unwrap();
        let exact = 1.0 / (2.0 * a).sqrt();
        assert!(
            relative_eq!(h2, exact, max_relative = 1e-12),
            "a = {a}: {h2} vs {exact}"
        );
    }
}

#[test]
fn oscillator_h2_squared_is_one_over_4_zeta_omega_cubed() {
    for (zeta, omega) in [
        (0.05, 2.0 * std::f64::consts::PI),
        (0.3, 1.0),
        (0.7, 10.0),
        (2.0, 0.5),
    ] {
        let j = h2_norm_squared(&oscillator(zeta, omega)).unwrap();
        let exact = 1.0 / (4.0 * zeta * omega.powi(3));
        assert!(
            relative_eq!(j, exact, max_relative = 1e-10),
            "zeta {zeta} omega {omega}: {j} vs {exact}"
        );
        let h2 = h2_norm(&oscillator(zeta, omega)).unwrap();
        assert!(relative_eq!(h2, exact.sqrt(), max_relative = 1e-10));
    }
}

#[test]
fn gramians_of_a_diagonal_system_match_closed_form() {
    let lam = [-0.5, -1.0, -3.0, -7.5];
    let b = [1.0, -2.0, 0.5, 3.0];
    let c = [2.0, 1.0, -1.0, 0.25];
    let n = lam.len();
    let sys = StateSpace::strictly_proper(
        DMatrix::from_diagonal(&lti_core::nalgebra::DVector::from_column_slice(&lam)),
        DMatrix::from_column_slice(n, 1, &b),
        DMatrix::from_row_slice(1, n, &c),
    )
    .unwrap();
    let p = controllability_gramian(&sys).unwrap();
    let k = observability_gramian(&sys).unwrap();
    for i in 0..n {
        for j in 0..n {
            let pe = b[i] * b[j] / (-(lam[i] + lam[j]));
            let ke = c[i] * c[j] / (-(lam[i] + lam[j]));
            assert!(
                (p[(i, j)] - pe).abs() < 1e-12 * pe.abs().max(1.0),
                "P[{i},{j}]"
            );
            assert!(
                (k[(i, j)] - ke).abs() < 1e-12 * ke.abs().max(1.0),
                "K[{i},{j}]"
            );
        }
    }
    // Two routes to the same norm: trace(C P Cᵀ) and trace(Bᵀ K B).
    let j_obs = (sys.b().transpose() * &k * sys.b()).trace();
    assert!(relative_eq!(
        h2_norm_squared(&sys).unwrap(),
        j_obs,
        max_relative = 1e-12
    ));
}

#[test]
fn h2_is_infinite_for_unstable_marginal_or_feedthrough() {
    let unstable = StateSpace::strictly_proper(dmatrix![0.3], dmatrix![1.0], dmatrix![1.0]);
    assert_eq!(h2_norm(&unstable.unwrap()).unwrap(), f64::INFINITY);
    let integrator = StateSpace::strictly_proper(dmatrix![0.0], dmatrix![1.0], dmatrix![1.0]);
    assert_eq!(h2_norm(&integrator.unwrap()).unwrap(), f64::INFINITY);
    // Undamped oscillator: eigenvalues ±jω on the axis.
    assert_eq!(h2_norm(&oscillator(0.0, 3.0)).unwrap(), f64::INFINITY);
    let feedthrough =
        StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![1e-9]).unwrap();
    assert_eq!(h2_norm(&feedthrough).unwrap(), f64::INFINITY);
    assert_eq!(h2_norm_squared(&feedthrough).unwrap(), f64::INFINITY);
}

#[test]
fn static_gain_with_zero_d_has_zero_norm() {
    let g = StateSpace::gain(DMatrix::zeros(2, 3)).unwrap();
    assert_eq!(h2_norm(&g).unwrap(), 0.0);
    assert_eq!(output_covariance(&g).unwrap(), DMatrix::zeros(2, 2));
}

#[test]
fn output_covariance_diagonal_holds_per_output_h2_squared() {
    // Two outputs of the oscillator: position and velocity.
    let (zeta, omega) = (0.2, 3.0);
    let sys = StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -omega * omega, -2.0 * zeta * omega],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0; 0.0, 1.0],
    )
    .unwrap();
    let cov = output_covariance(&sys).unwrap();
    // Closed forms: E[x²] = 1/(4ζω³), E[v²] = 1/(4ζω), E[x v] = 0.
    assert!(relative_eq!(
        cov[(0, 0)],
        1.0 / (4.0 * zeta * omega.powi(3)),
        max_relative = 1e-10
    ));
    assert!(relative_eq!(
        cov[(1, 1)],
        1.0 / (4.0 * zeta * omega),
        max_relative = 1e-10
    ));
    assert!(cov[(0, 1)].abs() < 1e-12 && cov[(0, 1)] == cov[(1, 0)]);
    assert!(relative_eq!(
        cov.trace(),
        h2_norm_squared(&sys).unwrap(),
        max_relative = 1e-12
    ));
}

#[test]
fn state_space_helpers_poles_dc_gain_transfer() {
    let sys = oscillator(0.5, 2.0);
    assert!(sys.is_stable().unwrap());
    assert!((sys.spectral_abscissa().unwrap() + 1.0).abs() < 1e-12);
    let mut eigs = sys.eigenvalues().unwrap();
    eigs.sort_by(|a, b| a.im.total_cmp(&b.im));
    let wd = 3f64.sqrt();
    assert!((eigs[0] - Complex64::new(-1.0, -wd)).norm() < 1e-12);
    assert!((eigs[1] - Complex64::new(-1.0, wd)).norm() < 1e-12);
    // DC gain 1/ω² = 0.25.
    assert!((sys.dc_gain().unwrap()[(0, 0)] - 0.25).abs() < 1e-14);
    let s = Complex64::new(0.3, -1.7);
    let h = sys.transfer_at(s).unwrap()[(0, 0)];
    let exact = Complex64::new(1.0, 0.0) / (s * s + 2.0 * s + 4.0);
    assert!((h - exact).norm() < 1e-14);
    assert!(!first_order(-1.0).is_stable().unwrap());
    assert!(StateSpace::gain(dmatrix![2.0])
        .unwrap()
        .is_stable()
        .unwrap());
}

mod prop {
    use super::*;
    use lti_core::append;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_stable(seed: u64, n: usize, m: usize, p: usize) -> StateSpace {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        for i in 0..n {
            a[(i, i)] -= n as f64 + 0.2;
        }
        let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
        let c = DMatrix::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
        StateSpace::strictly_proper(a, b, c).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(24)))]
        /// trace(C P Cᵀ) = trace(Bᵀ K B) (the two forms of eq. 19), to 1e-13 of the terms'
        /// size (`‖C‖² ‖P‖ + ‖B‖² ‖K‖`; relative to J alone the gap reached 5e-12 in 20 000
        /// cases where J is small by cancellation), and ‖diag(G₁, G₂)‖₂² = ‖G₁‖₂² + ‖G₂‖₂².
        #[test]
        fn h2_two_gramians_agree_and_append_adds(
            seed in any::<u64>(), n1 in 1usize..=5, n2 in 1usize..=5,
            m in 1usize..=2, p in 1usize..=2,
        ) {
            let g1 = random_stable(seed, n1, m, p);
            let g2 = random_stable(seed.wrapping_add(1), n2, p, m);
            let j1 = h2_norm_squared(&g1).unwrap();
            let k = observability_gramian(&g1).unwrap();
            let j1_obs = (g1.b().transpose() * &k * g1.b()).trace();
            // Relative to the size of the terms, not to J (which can be small by cancellation).
            let pc = controllability_gramian(&g1).unwrap();
            let scale = g1.c().norm_squared() * pc.norm() + g1.b().norm_squared() * k.norm();
            prop_assert!((j1 - j1_obs).abs() < 1e-13 * scale, "obs {:e}", (j1 - j1_obs).abs() / scale);
            let j2 = h2_norm_squared(&g2).unwrap();
            let ja = h2_norm_squared(&append(&g1, &g2).unwrap()).unwrap();
            prop_assert!((ja - j1 - j2).abs() < 1e-12 * ja, "append {:e} j1 {j1} j2 {j2}", (ja - j1 - j2).abs() / ja);
        }
    }
}
