//! Bad input: every error variant reachable from the state-space, H2, Riccati, frequency and
//! interconnection entry points, and no panic on NaN, mismatched or empty matrices.
//! (Schur/Lyapunov kernel errors are tested with those kernels.)

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{
    care, care_with_cross, controllability_gramian, feedback, freqresp, h2_norm, lqr, magnitude,
    observability_gramian, output_covariance, parallel, series, Complex64, FeedbackSign,
    GeneralizedPlant, LtiError, StateSpace,
};

fn stable1() -> StateSpace {
    StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]).unwrap()
}

#[test]
fn state_space_constructor_names_the_matrix() {
    let e = StateSpace::new(
        DMatrix::zeros(2, 3),
        DMatrix::zeros(2, 1),
        DMatrix::zeros(1, 2),
        DMatrix::zeros(1, 1),
    )
    .unwrap_err();
    assert_eq!(
        e,
        LtiError::NotSquare {
            what: "A",
            rows: 2,
            cols: 3
        }
    );
    let e = StateSpace::new(
        DMatrix::zeros(2, 2),
        DMatrix::zeros(3, 1),
        DMatrix::zeros(1, 2),
        DMatrix::zeros(1, 1),
    )
    .unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "B", .. }),
        "{e}"
    );
    let e = StateSpace::new(
        DMatrix::zeros(2, 2),
        DMatrix::zeros(2, 1),
        DMatrix::zeros(1, 2),
        DMatrix::zeros(2, 1),
    )
    .unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "D", .. }),
        "{e}"
    );
    let e =
        StateSpace::strictly_proper(dmatrix![f64::NAN], dmatrix![1.0], dmatrix![1.0]).unwrap_err();
    assert!(
        matches!(
            e,
            LtiError::NonFinite {
                what: "A",
                row: 0,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let e = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![f64::INFINITY])
        .unwrap_err();
    assert!(matches!(e, LtiError::NonFinite { what: "C", .. }), "{e}");
    assert!(e.to_string().contains("`C`"));
}

#[test]
fn empty_systems_do_not_panic() {
    let g = StateSpace::gain(DMatrix::zeros(0, 0)).unwrap();
    assert_eq!(h2_norm(&g).unwrap(), 0.0);
    assert_eq!(freqresp(&g, &[1.0]).unwrap()[0].shape(), (0, 0));
    assert!(g.eigenvalues().unwrap().is_empty());
    assert_eq!(g.dc_gain().unwrap().shape(), (0, 0));
    assert_eq!(controllability_gramian(&g).unwrap().shape(), (0, 0));
    assert_eq!(observability_gramian(&g).unwrap().shape(), (0, 0));
    let s = series(&g, &g).unwrap();
    assert_eq!(s.n_states(), 0);
    // No inputs, one state: H2 norm 0 (no excitation).
    let noin =
        StateSpace::strictly_proper(dmatrix![-1.0], DMatrix::zeros(1, 0), dmatrix![1.0]).unwrap();
    assert_eq!(h2_norm(&noin).unwrap(), 0.0);
}

#[test]
fn gramian_and_covariance_errors() {
    let unstable =
        StateSpace::strictly_proper(dmatrix![0.5], dmatrix![1.0], dmatrix![1.0]).unwrap();
    for e in [
        controllability_gramian(&unstable).unwrap_err(),
        observability_gramian(&unstable).unwrap_err(),
        output_covariance(&unstable).unwrap_err(),
    ] {
        assert!(
            matches!(e, LtiError::NotStable { what: "A", abscissa } if abscissa == 0.5),
            "{e}"
        );
    }
    let ft = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![2.0]).unwrap();
    let e = output_covariance(&ft).unwrap_err();
    assert!(
        matches!(e, LtiError::InvalidArgument { what: "D", .. }),
        "{e}"
    );
}

#[test]
fn care_shape_and_finiteness_errors() {
    let (a, b, q, r) = (dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![1.0]);
    let e = care(&DMatrix::zeros(1, 2), &b, &q, &r).unwrap_err();
    assert!(matches!(e, LtiError::NotSquare { what: "A", .. }), "{e}");
    let e = care(&a, &DMatrix::zeros(2, 1), &q, &r).unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "B", .. }),
        "{e}"
    );
    let e = care(&a, &b, &DMatrix::zeros(2, 2), &r).unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "Q", .. }),
        "{e}"
    );
    let e = care(&a, &b, &q, &DMatrix::identity(2, 2)).unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "R", .. }),
        "{e}"
    );
    let e = care_with_cross(&a, &b, &q, &r, &DMatrix::zeros(1, 2)).unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "N", .. }),
        "{e}"
    );
    let e = care(
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(0, 1),
        &DMatrix::zeros(0, 0),
        &r,
    )
    .unwrap_err();
    assert_eq!(e, LtiError::Empty { what: "A" });
    let e = care(&a, &DMatrix::zeros(1, 0), &q, &DMatrix::zeros(0, 0)).unwrap_err();
    assert_eq!(e, LtiError::Empty { what: "B" });
    for (which, e) in [
        ("A", care(&dmatrix![f64::NAN], &b, &q, &r)),
        ("B", care(&a, &dmatrix![f64::INFINITY], &q, &r)),
        ("Q", care(&a, &b, &dmatrix![f64::NAN], &r)),
        ("R", care(&a, &b, &q, &dmatrix![f64::NAN])),
        ("N", care_with_cross(&a, &b, &q, &r, &dmatrix![f64::NAN])),
    ] {
        match e.unwrap_err() {
            LtiError::NonFinite { what, .. } => assert_eq!(what, which),
            other => panic!("{which}: unexpected {other}"),
        }
    }
}

#[test]
fn care_symmetry_and_definiteness_errors() {
    let a = dmatrix![-1.0, 0.0; 0.0, -2.0];
    let b = DMatrix::identity(2, 2);
    let q = DMatrix::identity(2, 2);
    let e = care(&a, &b, &dmatrix![1.0, 0.5; 0.0, 1.0], &q).unwrap_err();
    assert!(
        matches!(
            e,
            LtiError::NotSymmetric {
                what: "Q",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let e = care(&a, &b, &q, &dmatrix![1.0, 0.5; 0.0, 1.0]).unwrap_err();
    assert!(matches!(e, LtiError::NotSymmetric { what: "R", .. }), "{e}");
    for r in [
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dmatrix![1.0, 2.0; 2.0, 1.0],
        DMatrix::zeros(2, 2),
        dmatrix![1.0, 1.0; 1.0, 1.0],
    ] {
        let e = lqr(&a, &b, &q, &r).unwrap_err();
        assert_eq!(e, LtiError::NotPositiveDefinite { what: "R" }, "R = {r}");
    }
}

#[test]
fn care_without_stabilizing_solution() {
    let e = care(
        &dmatrix![2.0],
        &dmatrix![0.0],
        &dmatrix![1.0],
        &dmatrix![1.0],
    )
    .unwrap_err();
    assert!(matches!(e, LtiError::NoStabilizingSolution { .. }), "{e}");
    assert!(e.to_string().contains("stabiliz"));
}

#[test]
fn frequency_errors() {
    let g = stable1();
    let e = freqresp(&g, &[1.0, f64::NAN]).unwrap_err();
    assert!(
        matches!(e, LtiError::InvalidArgument { what: "omegas", ref reason } if reason.contains("omegas[1]")),
        "{e}"
    );
    let e = g
        .transfer_at(Complex64::new(f64::INFINITY, 0.0))
        .unwrap_err();
    assert!(
        matches!(e, LtiError::InvalidArgument { what: "s", .. }),
        "{e}"
    );
    let e = g.transfer_at(Complex64::new(-1.0, 0.0)).unwrap_err();
    assert!(matches!(e, LtiError::SingularFrequency { .. }), "{e}");
    let int = StateSpace::strictly_proper(dmatrix![0.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
    let e = int.dc_gain().unwrap_err();
    assert!(matches!(e, LtiError::SingularFrequency { .. }), "{e}");
    let h = freqresp(&g, &[1.0]).unwrap();
    assert!(matches!(
        magnitude(&h[0], 1, 0).unwrap_err(),
        LtiError::InvalidArgument { what: "out", .. }
    ));
    assert!(matches!(
        magnitude(&h[0], 0, 1).unwrap_err(),
        LtiError::InvalidArgument { what: "inp", .. }
    ));
}

#[test]
fn interconnection_dimension_errors_name_the_port() {
    let g12 =
        StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0, 1.0], dmatrix![1.0]).unwrap(); // 2 inputs, 1 output
    let g = stable1();
    let e = series(&g, &g12).unwrap_err();
    assert!(e.to_string().contains("series: inputs of g2"), "{e}");
    let e = parallel(&g, &g12).unwrap_err();
    assert!(e.to_string().contains("parallel: inputs of g2"), "{e}");
    let g21 =
        StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0; 1.0]).unwrap(); // 1 input, 2 outputs
    let e = parallel(&g, &g21).unwrap_err();
    assert!(e.to_string().contains("parallel: outputs of g2"), "{e}");
    let e = feedback(&g, &g12, FeedbackSign::Negative).unwrap_err();
    assert!(e.to_string().contains("feedback: inputs of g2"), "{e}");
    let e = feedback(&g, &g21, FeedbackSign::Negative).unwrap_err();
    assert!(e.to_string().contains("feedback: outputs of g2"), "{e}");
    // Ill-posed algebraic loop: D1 D2 = 1 with positive feedback.
    let one = StateSpace::gain(dmatrix![1.0]).unwrap();
    let e = feedback(&one, &one, FeedbackSign::Positive).unwrap_err();
    assert!(
        matches!(
            e,
            LtiError::InvalidArgument {
                what: "feedback",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn generalized_plant_errors() {
    let sys = stable1();
    let e = GeneralizedPlant::from_state_space_partition(&sys, 1, 1, 1, 0).unwrap_err();
    assert!(e.to_string().contains("inputs nw + nu"), "{e}");
    let e = GeneralizedPlant::from_state_space_partition(&sys, 1, 0, 1, 1).unwrap_err();
    assert!(e.to_string().contains("outputs nz + ny"), "{e}");
    let plant = GeneralizedPlant::new(
        dmatrix![-1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![0.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![0.5],
    )
    .unwrap();
    let e = plant.close_static(&DMatrix::zeros(2, 1)).unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "F", .. }),
        "{e}"
    );
    let e = plant.close_static(&dmatrix![f64::NAN]).unwrap_err();
    assert!(matches!(e, LtiError::NonFinite { what: "F", .. }), "{e}");
    // I − F D22 = 1 − 2·0.5 = 0: ill posed.
    let e = plant.close_static(&dmatrix![2.0]).unwrap_err();
    assert!(
        matches!(e, LtiError::InvalidArgument { what: "F", .. }),
        "{e}"
    );
    let e = GeneralizedPlant::new(
        dmatrix![-1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![0.0],
        dmatrix![1.0],
        dmatrix![0.0],
        DMatrix::zeros(1, 2),
    )
    .unwrap_err();
    assert!(
        matches!(e, LtiError::DimensionMismatch { what: "D22", .. }),
        "{e}"
    );
}
