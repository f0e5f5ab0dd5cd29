//! Frequency response against closed forms and hand-evaluated transfer functions.

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{
    freqresp, logspace, magnitude, max_singular_value, sigma, singular_values, Complex64, LtiError,
    StateSpace,
};

const J: Complex64 = Complex64::new(0.0, 1.0);

fn c(re: f64) -> Complex64 {
    Complex64::new(re, 0.0)
}

#[test]
fn first_order_response_is_one_over_a_plus_j_omega() {
    for a in [0.1, 1.0, 25.0] {
        let g = StateSpace::strictly_proper(dmatrix![-a], dmatrix![1.0], dmatrix![1.0]).unwrap();
        let omegas = logspace(-2.0, 3.0, 11);
        let h = freqresp(&g, &omegas).unwrap();
        assert_eq!(h.len(), omegas.len());
        for (w, hw) in omegas.iter().zip(&h) {
            let exact = c(1.0) / (a + J * *w);
            assert!((hw[(0, 0)] - exact).norm() < 1e-14 * exact.norm().max(1.0) * 10.0);
            // |H| = 1/√(a² + ω²)
            let mag = magnitude(hw, 0, 0).unwrap();
            assert!((mag - 1.0 / (a * a + w * w).sqrt()).abs() < 1e-13 * mag.max(1.0));
        }
    }
}

#[test]
fn oscillator_response_matches_closed_form_including_resonance() {
    let (zeta, w0) = (0.02, 5.0);
    let g = StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -w0 * w0, -2.0 * zeta * w0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
    )
    .unwrap();
    let omegas = [0.0, 1.0, w0, 7.5, 100.0];
    let h = freqresp(&g, &omegas).unwrap();
    for (w, hw) in omegas.iter().zip(&h) {
        let exact = c(1.0) / (c(w0 * w0 - w * w) + J * (2.0 * zeta * w0 * w));
        assert!(
            (hw[(0, 0)] - exact).norm() < 1e-12 * exact.norm(),
            "omega {w}"
        );
    }
    // Peak at resonance: 1/(2 ζ ω0²).
    assert!((h[2][(0, 0)].norm() - 1.0 / (2.0 * zeta * w0 * w0)).abs() < 1e-10);
}

#[test]
fn two_state_mimo_matches_adjugate_formula() {
    // (sI − A)⁻¹ = adj(sI − A)/det(sI − A) for a 2x2 A, evaluated by hand.
    let a = dmatrix![-1.0, 2.0; -3.0, -0.5];
    let b = dmatrix![1.0, 0.0, 2.0; -1.0, 0.5, 0.0];
    let cm = dmatrix![0.3, 1.0; 2.0, -1.0];
    let d = dmatrix![0.0, 1.0, 0.0; -0.5, 0.0, 0.25];
    let g = StateSpace::new(a.clone(), b.clone(), cm.clone(), d.clone()).unwrap();
    let omegas = [0.0, 0.4, 2.0, 13.0];
    let h = freqresp(&g, &omegas).unwrap();
    for (w, hw) in omegas.iter().zip(&h) {
        let s = J * *w;
        let det = (s - a[(0, 0)]) * (s - a[(1, 1)]) - a[(0, 1)] * a[(1, 0)];
        let inv = [
            [(s - a[(1, 1)]) / det, c(a[(0, 1)]) / det],
            [c(a[(1, 0)]) / det, (s - a[(0, 0)]) / det],
        ];
        for i in 0..2 {
            for k in 0..3 {
                let mut e = c(d[(i, k)]);
                for p in 0..2 {
                    for q in 0..2 {
                        e += cm[(i, p)] * inv[p][q] * b[(q, k)];
                    }
                }
                assert!((hw[(i, k)] - e).norm() < 1e-13, "omega {w} ({i},{k})");
            }
        }
    }
}

#[test]
fn singular_values_of_known_matrices() {
    let h = DMatrix::from_row_slice(2, 2, &[c(3.0), c(0.0), c(0.0), J * 4.0]);
    let sv = singular_values(&h);
    assert!((sv[0] - 4.0).abs() < 1e-14 && (sv[1] - 3.0).abs() < 1e-14);
    // Rank one u vᴴ: σ = ‖u‖‖v‖, 0.
    let u = [c(1.0), J * 2.0, c(-2.0)];
    let v = [Complex64::new(1.0, 1.0), c(0.5)];
    let h = DMatrix::from_fn(3, 2, |i, k| u[i] * v[k].conj());
    let sv = singular_values(&h);
    let nu = (1.0f64 + 4.0 + 4.0).sqrt();
    let nv = (2.0f64 + 0.25).sqrt();
    assert!((sv[0] - nu * nv).abs() < 1e-13 && sv[1].abs() < 1e-13);
    assert!((max_singular_value(&h) - nu * nv).abs() < 1e-13);
    assert!(singular_values(&DMatrix::<Complex64>::zeros(0, 3)).is_empty());
    assert_eq!(max_singular_value(&DMatrix::<Complex64>::zeros(2, 0)), 0.0);
}

#[test]
fn sigma_of_diagonal_system_is_sorted_channel_magnitudes() {
    // diag(1/(s+1), 2/(s+3)).
    let g = StateSpace::strictly_proper(
        dmatrix![-1.0, 0.0; 0.0, -3.0],
        dmatrix![1.0, 0.0; 0.0, 2.0],
        DMatrix::identity(2, 2),
    )
    .unwrap();
    let omegas = [0.0, 1.0, 10.0];
    let s = sigma(&g, &omegas).unwrap();
    for (w, sv) in omegas.iter().zip(&s) {
        let mut m = [1.0 / (1.0 + w * w).sqrt(), 2.0 / (9.0 + w * w).sqrt()];
        m.sort_by(|a, b| b.total_cmp(a));
        assert!(
            (sv[0] - m[0]).abs() < 1e-14 && (sv[1] - m[1]).abs() < 1e-14,
            "omega {w}"
        );
    }
}

#[test]
fn static_gain_and_empty_frequency_list() {
    let g = StateSpace::gain(dmatrix![2.0, -1.0]).unwrap();
    let h = freqresp(&g, &[0.0, 1e6]).unwrap();
    assert_eq!(h[1][(0, 1)], c(-1.0));
    assert!(freqresp(&g, &[]).unwrap().is_empty());
}

#[test]
fn frequency_at_an_eigenvalue_is_named() {
    // Undamped oscillator with poles ±2j.
    let g = StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -4.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
    )
    .unwrap();
    match freqresp(&g, &[1.0, 2.0]).unwrap_err() {
        LtiError::SingularFrequency { s, eigenvalue, .. } => {
            assert_eq!(s, J * 2.0);
            assert!((eigenvalue - J * 2.0).norm() < 1e-12);
        }
        e => panic!("unexpected {e}"),
    }
    let msg = freqresp(&g, &[-2.0]).unwrap_err().to_string();
    assert!(msg.contains("omega = -2"), "{msg}");
    // Slightly off the pole is fine (large but finite).
    let h = freqresp(&g, &[2.0 + 1e-6]).unwrap();
    assert!(h[0][(0, 0)].norm() > 1e4 && h[0][(0, 0)].norm().is_finite());
}

#[test]
fn logspace_endpoints() {
    let w = logspace(-1.0, 2.0, 4);
    let e = [0.1, 1.0, 10.0, 100.0];
    for (a, b) in w.iter().zip(e) {
        assert!((a - b).abs() < 1e-12 * b);
    }
    assert_eq!(logspace(0.0, 1.0, 1), vec![1.0]);
    assert!(logspace(0.0, 1.0, 0).is_empty());
}

/// The dense reference: one complex LU of `jωI − A` per frequency (nalgebra), then `C X + D`.
/// It shares nothing with `FrequencyResponse` (no balancing, no Hessenberg form).
fn dense_reference(sys: &StateSpace, w: f64) -> DMatrix<Complex64> {
    let n = sys.n_states();
    let mut m = sys.a().map(|v| Complex64::new(-v, 0.0));
    for i in 0..n {
        m[(i, i)] += J * w;
    }
    let x = m
        .lu()
        .solve(&sys.b().map(c))
        .expect("jωI − A is nonsingular off the spectrum");
    sys.c().map(c) * x + sys.d().map(c)
}

/// `‖H − H_ref‖_F / ‖H_ref‖_F` (the absolute difference when `H_ref` is zero).
fn rel_diff(h: &DMatrix<Complex64>, r: &DMatrix<Complex64>) -> f64 {
    (h - r).norm() / r.norm().max(f64::MIN_POSITIVE)
}

mod hessenberg_vs_dense {
    use super::*;
    use crate::common;
    use lti_core::freq::FrequencyResponse;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(48)))]
        /// The Hessenberg path (one reduction, one Hessenberg solve per frequency) agrees with
        /// a dense complex LU per frequency to 1e-10 relative, on random stable systems of
        /// every kind of `test_support::random::stable`, with badly scaled states (a diagonal
        /// similarity over six decades) and feedthrough, from 1e-3 to 1e3 rad/s.
        #[test]
        fn hessenberg_solve_matches_dense_lu(
            seed in any::<u64>(),
            n in 1usize..40,
            m in 1usize..4,
            p in 1usize..4,
            kind in 0u32..4,
            scaled in any::<bool>(),
        ) {
            let mut r = common::rng(seed);
            let mut a = common::stable(&mut r, n, kind);
            let mut b = common::uniform(&mut r, n, m);
            let mut cm = common::uniform(&mut r, p, n);
            if scaled {
                // T⁻¹ A T with T = diag(10^k), k in [-3, 3]: same transfer function.
                let t: Vec<f64> = (0..n).map(|i| 10f64.powf(-3.0 + 6.0 * i as f64 / n.max(2) as f64)).collect();
                a = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
                b = DMatrix::from_fn(n, m, |i, j| b[(i, j)] / t[i]);
                cm = DMatrix::from_fn(p, n, |i, j| cm[(i, j)] * t[j]);
            }
            let d = common::uniform(&mut r, p, m);
            let sys = StateSpace::new(a, b, cm, d).unwrap();
            let fr = FrequencyResponse::new(&sys).unwrap();
            for w in logspace(-3.0, 3.0, 13) {
                let h = fr.at(w).unwrap();
                let reference = dense_reference(&sys, w);
                let e = rel_diff(&h, &reference);
                prop_assert!(e < 1e-10, "n = {n}, ω = {w}: relative difference {e:e}");
            }
        }
    }
}

#[test]
fn frequency_response_rejects_non_finite_points() {
    let g = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
    let fr = lti_core::FrequencyResponse::new(&g).unwrap();
    assert!(matches!(
        fr.at(f64::NAN),
        Err(LtiError::InvalidArgument { .. })
    ));
    assert!(matches!(
        fr.eval(Complex64::new(f64::INFINITY, 0.0)),
        Err(LtiError::InvalidArgument { .. })
    ));
    // Exactly on the pole s = -1 (a real eigenvalue): named, not Ok(inf).
    assert!(matches!(
        fr.eval(c(-1.0)),
        Err(LtiError::SingularFrequency { .. })
    ));
}
