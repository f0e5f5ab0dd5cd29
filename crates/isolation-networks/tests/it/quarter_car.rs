//! The network plant of a quarter car equals a hand-written quarter-car plant.

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::GeneralizedPlant;
use structured_h2::{Evaluator, GainStructure, LinearStructure, Transform};

/// States `[zs, zu, vs, vu, r]`, `ṙ = −a r + √q w`, suspension `f = k (zu − zs) + c (vu − vs)`
/// pulling body and wheel together (on the body `+f`, on the wheel `−f`).
fn hand_plant(k: f64, kt: f64, q: f64, a: f64) -> GeneralizedPlant {
    let (ms, mu) = (250.0, 40.0);
    let g = q.sqrt();
    let amat = dmatrix![
        0.0, 0.0, 1.0, 0.0, 0.0;
        0.0, 0.0, 0.0, 1.0, 0.0;
        -k / ms, k / ms, 0.0, 0.0, 0.0;
        k / mu, -(k + kt) / mu, 0.0, 0.0, kt / mu;
        0.0, 0.0, 0.0, 0.0, -a
    ];
    let b1 = dmatrix![0.0; 0.0; 0.0; 0.0; g];
    let b2 = dmatrix![0.0; 0.0; 1.0 / ms; -1.0 / mu; 0.0];
    let (w_def, w_tyre) = (1.0e3f64.sqrt(), 1.0e5f64.sqrt());
    let c1 = dmatrix![
        -k / ms, k / ms, 0.0, 0.0, 0.0;
        -w_def, w_def, 0.0, 0.0, 0.0;
        0.0, -w_tyre, 0.0, 0.0, w_tyre
    ];
    let d12 = dmatrix![1.0 / ms; 0.0; 0.0];
    let c2 = dmatrix![0.0, 0.0, -1.0, 1.0, 0.0];
    GeneralizedPlant::from_eq14(amat, b1, b2, c1, d12, c2).unwrap()
}

#[test]
fn network_quarter_car_equals_the_hand_written_plant() {
    // The parallel-inerter example with its inerter removed: k | c.
    let text = crate::common::example_text("quarter_car_inerter")
        .replace("law = \"k | c | b\"", "law = \"k | c\"")
        .replace(", b = { start = 20.0 }", "");
    let np = isolation_networks::parse(&text, "quarter car")
        .unwrap()
        .plant()
        .unwrap();
    let hand = hand_plant(6.0e4, 1.6e5, 2.53e-4, 2.0 * std::f64::consts::PI * 0.01);
    let mut s = LinearStructure::new(1, 1);
    s.add("c", Transform::Square, vec![(0, 0, 1.0)]).unwrap();
    for c in [500.0, 1500.0, 4000.0] {
        let v = vec![c];
        let th_net = np.structure.theta_from_values(&v).unwrap();
        let j_net = {
            let f = np.structure.gain(&th_net).unwrap();
            lti_core::h2::h2_norm(&np.plant.close_static(&f).unwrap()).unwrap()
        };
        let f: DMatrix<f64> = s.gain(&s.theta_from_values(&v).unwrap()).unwrap();
        let j_hand = lti_core::h2::h2_norm(&hand.close_static(&f).unwrap()).unwrap();
        assert!(
            (j_net - j_hand).abs() < 1e-12 * j_hand,
            "c = {c}: {j_net} vs {j_hand}"
        );
        let mut ev = Evaluator::new(&np.plant, &np.structure).unwrap();
        let j_ev = ev.cost(&th_net).unwrap().sqrt();
        assert!(
            (j_ev - j_hand).abs() < 1e-10 * j_hand,
            "evaluator {j_ev} vs {j_hand}"
        );
    }
}
