//! `GainStructure::theta_from_values`, the inverse of `physical_values`: round trips through
//! the forward map of each structure, and the errors of a wrong count, an out-of-range value
//! and a structure without an inverse.

use lti_core::nalgebra::DMatrix;
use structured_h2::{FullStaticOutputFeedback, GainStructure, H2Error, LinearStructure, Transform};

/// `θ` → physical values (forward map) → `theta_from_values` gives `θ` back to 1e-12.
fn assert_round_trip(s: &dyn GainStructure, theta: &[f64]) {
    let values = s.physical_values(theta);
    let back = s.theta_from_values(&values).unwrap();
    assert_eq!(back.len(), theta.len());
    for (i, (b, t)) in back.iter().zip(theta).enumerate() {
        assert!(
            (b - t).abs() <= 1e-12 * t.abs().max(1.0),
            "parameter {i}: θ = {t}, back {b}"
        );
    }
}

/// One parameter of each transform.
fn mixed() -> LinearStructure {
    let mut s = LinearStructure::new(2, 4);
    s.add("free", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    s.add("square", Transform::Square, vec![(0, 1, 1.0), (1, 3, -1.0)])
        .unwrap();
    s.add(
        "interval",
        Transform::Interval {
            lo: 500.0,
            hi: 3000.0,
            alpha: 0.5,
        },
        vec![(1, 0, 1.0)],
    )
    .unwrap();
    s.add(
        "at_least",
        Transform::AtLeast { lo: 1.2e4 },
        vec![(1, 2, 1.0)],
    )
    .unwrap();
    s
}

#[test]
fn linear_structure_round_trips_through_the_trait() {
    let s = mixed();
    // Principal branches: θ ≥ 0 for the squares, |α θ| ≤ π/2 for the interval.
    assert_round_trip(&s, &[-3.5, 120.0, -2.9, 37.0]);
    assert_round_trip(&s, &[0.0, 0.0, 0.0, 0.0]);
    // The trait method is the inherent one.
    let v = [1.0, 4.0, 2000.0, 1.3e4];
    assert_eq!(
        GainStructure::theta_from_values(&s, &v).unwrap(),
        s.theta_from_values(&v).unwrap()
    );
}

#[test]
fn linear_structure_rejects_a_wrong_count_and_out_of_range_values() {
    let s = mixed();
    let dyn_s: &dyn GainStructure = &s;
    assert!(matches!(
        dyn_s.theta_from_values(&[1.0, 2.0, 600.0]),
        Err(H2Error::InvalidParameters(m)) if m.contains("expected 4 values, got 3")
    ));
    // A negative square, a value outside the interval, a value below the lower bound.
    for v in [
        [1.0, -1.0, 600.0, 1.3e4],
        [1.0, 1.0, 3000.5, 1.3e4],
        [1.0, 1.0, 600.0, 1.1e4],
    ] {
        assert!(
            matches!(
                dyn_s.theta_from_values(&v),
                Err(H2Error::InvalidParameters(_))
            ),
            "{v:?}"
        );
    }
}

#[test]
fn full_gain_values_are_the_row_major_entries() {
    let s = FullStaticOutputFeedback::new(2, 3);
    let theta = [1.5e4, -2.0e3, 0.25, -7.0, 3.0e-3, 9.9e5];
    assert_round_trip(&s, &theta);
    // The values are F row-major: the gain of θ = values is the matrix they list.
    let t = s.theta_from_values(&theta).unwrap();
    let f = s.gain(&t).unwrap();
    assert_eq!(f, DMatrix::from_row_slice(2, 3, &theta));
    assert_eq!(s.theta_from_gain(&f).unwrap(), t);
}

#[test]
fn full_gain_rejects_a_wrong_count_and_non_finite_entries() {
    let s = FullStaticOutputFeedback::new(2, 3);
    assert_eq!(
        s.theta_from_values(&[1.0; 5]).unwrap_err(),
        H2Error::ParameterCount {
            expected: 6,
            got: 5
        }
    );
    match s.theta_from_values(&[0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0]) {
        Err(H2Error::NonFiniteParameter { index, name, .. }) => {
            assert_eq!(index, 4);
            assert_eq!(name, "F[1,1]");
        }
        other => panic!("unexpected {other:?}"),
    }
}

/// A structure that implements only the required methods.
struct NoInverse;

impl GainStructure for NoInverse {
    fn n_params(&self) -> usize {
        1
    }
    fn shape(&self) -> (usize, usize) {
        (1, 1)
    }
    fn param_name(&self, _i: usize) -> String {
        "t".into()
    }
    fn gain_into(&self, theta: &[f64], f: &mut DMatrix<f64>) {
        f[(0, 0)] = theta[0].exp();
    }
    fn pullback(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        grad[0] = dj_df[(0, 0)] * theta[0].exp();
    }
}

#[test]
fn a_structure_without_an_inverse_says_so() {
    match NoInverse.theta_from_values(&[1.0]) {
        Err(H2Error::InvalidStructure(m)) => assert!(m.contains("does not map"), "{m}"),
        other => panic!("unexpected {other:?}"),
    }
}
