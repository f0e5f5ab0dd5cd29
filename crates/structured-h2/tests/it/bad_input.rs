//! Bad input: each rejected input gives its own error naming what is wrong.

use crate::closed_forms::{scalar_plant, scalar_structure};
use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::GeneralizedPlant;
use structured_h2::{
    find_stabilizing_start, optimize, Evaluator, FullStaticOutputFeedback, H2Error,
    LinearStructure, MultiModel, Settings, StartSearch, Transform,
};

#[test]
fn non_stabilizing_start_is_a_clear_error() {
    // a = 1, f = −0.5: Ac = 0.5.
    let plant = scalar_plant(1.0, 1.0);
    let s = scalar_structure();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let e = optimize(&mut ev, &[-0.5], &Settings::default()).unwrap_err();
    match e {
        H2Error::NotStabilizing { abscissa } => assert!((abscissa - 0.5).abs() < 1e-14),
        other => panic!("unexpected {other:?}"),
    }
    assert!(e.to_string().contains("find_stabilizing_start"));
}

#[test]
fn structure_shape_mismatch_names_the_dimensions() {
    let plant = scalar_plant(-1.0, 1.0);
    let s = FullStaticOutputFeedback::new(2, 1);
    let e = Evaluator::new(&plant, &s).unwrap_err();
    match &e {
        H2Error::DimensionMismatch { expected, got, .. } => {
            assert_eq!(expected, "1x1");
            assert_eq!(got, "2x1");
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn nan_parameter_names_the_parameter() {
    let plant = scalar_plant(-1.0, 1.0);
    let mut s = LinearStructure::new(1, 1);
    s.add("k", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", Transform::Square, vec![(0, 0, 1.0)]).unwrap();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let e = ev.cost(&[0.1, f64::NAN]).unwrap_err();
    match &e {
        H2Error::NonFiniteParameter { index, name, value } => {
            assert_eq!(*index, 1);
            assert_eq!(name, "c");
            assert!(value.is_nan());
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(e.to_string().contains("`c`"));
    let e = optimize(&mut ev, &[f64::INFINITY, 0.0], &Settings::default()).unwrap_err();
    assert!(
        matches!(e, H2Error::NonFiniteParameter { index: 0, .. }),
        "{e:?}"
    );
    let e = ev.cost(&[0.1]).unwrap_err();
    assert_eq!(
        e,
        H2Error::ParameterCount {
            expected: 2,
            got: 1
        }
    );
    let mut g = [0.0; 3];
    let e = ev.cost_and_gradient(&[0.1, 0.1], &mut g).unwrap_err();
    assert_eq!(
        e,
        H2Error::ParameterCount {
            expected: 2,
            got: 3
        }
    );
}

#[test]
fn empty_structure_is_rejected() {
    let plant = scalar_plant(-1.0, 1.0);
    let s = LinearStructure::new(1, 1);
    assert_eq!(
        Evaluator::new(&plant, &s).unwrap_err(),
        H2Error::EmptyStructure
    );
}

#[test]
fn invalid_structure_entries_and_intervals() {
    let mut s = LinearStructure::new(2, 3);
    assert!(matches!(
        s.add("x", Transform::Free, vec![(2, 0, 1.0)]),
        Err(H2Error::InvalidStructure(m)) if m.contains("`x`")
    ));
    assert!(s
        .add(
            "x",
            Transform::Interval {
                lo: 1.0,
                hi: 0.0,
                alpha: 1.0
            },
            vec![(0, 0, 1.0)]
        )
        .is_err());
    assert!(s
        .add(
            "x",
            Transform::Interval {
                lo: 0.0,
                hi: 1.0,
                alpha: 0.0
            },
            vec![(0, 0, 1.0)]
        )
        .is_err());
    assert!(s.add("x", Transform::Free, vec![]).is_err());
    assert!(LinearStructure::new(2, 3)
        .with_offset(DMatrix::zeros(3, 2))
        .is_err());
    assert!(Transform::Square.inverse(-1.0).is_err());
}

/// A second parameter with a name already taken is rejected with both indices: reports, JSON
/// maps and start values are keyed by name, so it would silently hide the first.
#[test]
fn duplicate_parameter_names_are_rejected() {
    let mut s = LinearStructure::new(1, 2);
    s.add("k", Transform::Free, vec![(0, 0, 1.0)]).unwrap();
    s.add("c", Transform::Free, vec![(0, 1, 1.0)]).unwrap();
    let e = s
        .add("k", Transform::Square, vec![(0, 1, 1.0)])
        .unwrap_err();
    assert!(matches!(e, H2Error::InvalidStructure(_)), "{e:?}");
    let m = e.to_string();
    assert!(
        m.contains("parameter 2 `k`") && m.contains("parameter 0"),
        "{m}"
    );
    assert_eq!(s.parameters().len(), 2);
}

#[test]
fn d22_nonzero_is_an_algebraic_loop_and_dc_nonzero_is_infinite() {
    let mut plant = scalar_plant(-1.0, 1.0);
    plant.d22 = dmatrix![0.5];
    let s = scalar_structure();
    // D22 ≠ 0 is accepted (the loop is solved, module `algebraic_loop`); at f = 2 it is ill
    // posed (1 − f D22 = 0): an infinite cost.
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    assert_eq!(ev.cost(&[2.0]).unwrap(), f64::INFINITY);
    // D12 ≠ 0 and D21 ≠ 0: Dc = D12 F D21 ≠ 0 for f ≠ 0, so the H2 norm is infinite.
    let mut plant = scalar_plant(-1.0, 1.0);
    plant.d21 = dmatrix![1.0];
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    assert_eq!(ev.cost(&[-0.5]).unwrap(), f64::INFINITY);
    assert!(ev.cost(&[0.0]).unwrap().is_finite());
    let e = optimize(&mut ev, &[-0.5], &Settings::default()).unwrap_err();
    assert!(matches!(e, H2Error::InfiniteStartCost), "{e:?}");
    assert!(e.to_string().contains("D11 + D12 F D21"), "{e}");
}

#[test]
fn invalid_settings_name_the_field() {
    let plant = scalar_plant(-1.0, 1.0);
    let s = scalar_structure();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut st = Settings::default();
    st.gradient_tolerance = f64::NAN;
    let e = optimize(&mut ev, &[-0.5], &st).unwrap_err();
    assert!(matches!(
        e,
        H2Error::InvalidSettings {
            field: "gradient_tolerance",
            ..
        }
    ));
    let mut st = Settings::default();
    st.wolfe_c1 = 0.95;
    assert!(matches!(
        optimize(&mut ev, &[-0.5], &st),
        Err(H2Error::InvalidSettings {
            field: "wolfe_c1/wolfe_c2",
            ..
        })
    ));
    let mut st = Settings::default();
    st.scaling = structured_h2::optimizer::Scaling::Custom(vec![1.0, 2.0]);
    assert!(matches!(
        optimize(&mut ev, &[-0.5], &st),
        Err(H2Error::InvalidSettings {
            field: "scaling",
            ..
        })
    ));
    let mut opts = StartSearch::default();
    opts.target = 0.1;
    assert!(find_stabilizing_start(&mut ev, &[0.0], &opts).is_err());
}

#[test]
fn extra_output_shapes_are_checked() {
    let plant = scalar_plant(-1.0, 1.0);
    let s = scalar_structure();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let e = ev
        .output_rms(&[-0.5], &DMatrix::zeros(2, 3), &DMatrix::zeros(2, 1))
        .unwrap_err();
    assert!(matches!(e, H2Error::DimensionMismatch { .. }));
    let e = ev
        .output_rms(&[-0.5], &DMatrix::zeros(2, 1), &DMatrix::zeros(1, 1))
        .unwrap_err();
    assert!(matches!(e, H2Error::DimensionMismatch { .. }));
}

#[test]
fn multimodel_rejects_incompatible_models_and_weights() {
    let p1 = scalar_plant(-1.0, 1.0);
    let p2 = GeneralizedPlant::from_eq14(
        dmatrix![-1.0],
        dmatrix![1.0],
        dmatrix![1.0, 1.0],
        dmatrix![1.0],
        dmatrix![0.0, 0.0],
        dmatrix![1.0],
    )
    .unwrap();
    let s = scalar_structure();
    let e = MultiModel::new(&[(&p1, 1.0), (&p2, 1.0)], &s).unwrap_err();
    assert!(matches!(e, H2Error::InvalidModel { index: 1, .. }), "{e:?}");
    let e = MultiModel::new(&[(&p1, 1.0), (&p1, -1.0)], &s).unwrap_err();
    assert!(matches!(e, H2Error::InvalidModel { index: 1, .. }), "{e:?}");
    assert!(MultiModel::new(&[(&p1, 0.0)], &s).is_err());
    assert!(MultiModel::new(&[], &s).is_err());
}

mod fuzz {
    use crate::common::*;
    use proptest::prelude::*;
    use structured_h2::{Evaluator, H2Error};

    fn wild() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e3f64..1e3,
            -1e300f64..1e300,
            Just(0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::MAX),
            Just(-f64::MIN_POSITIVE),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(256), ..ProptestConfig::default() })]

        /// Arbitrary θ (huge, tiny, non-finite): never a panic, never NaN or a negative cost;
        /// every rejection an error value naming the parameter.
        #[test]
        fn evaluator_never_panics_or_returns_nan(seed in any::<u64>(),
                                                  theta in proptest::collection::vec(wild(), 1..6)) {
            let mut r = rng(seed);
            let dims = random_dims(&mut r, 6);
            let plant = random_plant(&mut r, dims, seed % 2 == 0);
            let (s, t0) = random_structure(&mut r, dims.nu, dims.ny, &[0, 1, 2]);
            let theta: Vec<f64> = (0..t0.len()).map(|i| theta[i % theta.len()]).collect();
            let mut ev = Evaluator::new(&plant, &s).unwrap();
            let mut g = vec![0.0; theta.len()];
            match ev.cost_and_gradient(&theta, &mut g) {
                Ok(j) => {
                    prop_assert!(j >= 0.0 && !j.is_nan(), "J = {}", j);
                    prop_assert!(theta.iter().all(|v| v.is_finite()));
                    prop_assert!(g.iter().all(|v| !v.is_nan()));
                }
                Err(H2Error::NonFiniteParameter { index, .. }) => {
                    prop_assert!(!theta[index].is_finite());
                }
                // Gains near f64::MAX can defeat the QR iteration or overflow inside it: a
                // clear error value from lti-core, not a panic.
                Err(H2Error::Lti(
                    lti_core::LtiError::SchurNoConvergence { .. }
                    | lti_core::LtiError::NonFinite { .. },
                )) if theta.iter().any(|v| v.abs() > 1e100) => return Ok(()),
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
            if theta.iter().all(|v| v.is_finite()) {
                let a = ev.spectral_abscissa(&theta).unwrap();
                prop_assert!(!a.is_nan());
                let rep = ev.report(&theta).unwrap();
                prop_assert!(rep.output_rms.iter().all(|v| *v >= 0.0));
                let c = rep.conditioning;
                for v in [c.closed_loop_imbalance, c.lyapunov_condition, c.relative_error_estimate] {
                    prop_assert!(v >= 0.0, "conditioning {c:?}");
                }
            }
        }
    }
}
