//! Plants with `D12 ≠ 0` and `D21 ≠ 0`: the closed loop's
//! feedthrough `Dc = D11 + D12 F D21` must vanish for a finite H2 norm.
//!
//! - A gain with `D12 F D21 = 0` in exact arithmetic whose computed product is
//!   round-off (~1e-17) is not a feedthrough; a genuine one still is.
//! - A full gain cannot move off `D12 F D21 = 0` (every such step has `J = +∞`), so the
//!   full structure is restricted to the subspace `D12 N D21 = 0`
//!   (`FullStaticOutputFeedback::without_feedthrough`), where it reaches the optimum that a
//!   hand-written structure of that subspace reaches.

use crate::common::{randn, rng, stable_a};
use lti_core::nalgebra::DMatrix;
use lti_core::{h2_norm_squared, GeneralizedPlant, StateSpace};
use structured_h2::{
    optimize, Evaluator, FullStaticOutputFeedback, GainStructure, H2Error, LinearStructure,
    Settings, Termination, Transform,
};

/// `n = 5`, `nw = 2`, `nu = 2`, `nz = 3`, `ny = 2`, with `D12 ≠ 0` and a full-rank `D21`.
fn plant(seed: u64, d12: DMatrix<f64>) -> GeneralizedPlant {
    let mut r = rng(seed);
    let n = 5;
    let a = stable_a(&mut r, n);
    let b1 = randn(&mut r, n, 2);
    let b2 = randn(&mut r, n, 2) * 0.3;
    let c1 = randn(&mut r, 3, n);
    let c2 = randn(&mut r, 2, n);
    let d21 = randn(&mut r, 2, 2) + DMatrix::identity(2, 2);
    GeneralizedPlant::new(
        a,
        b1,
        b2,
        c1,
        DMatrix::zeros(3, 2),
        d12,
        c2,
        d21,
        DMatrix::zeros(2, 2),
    )
    .unwrap()
}

/// `J(F)` from the closed loop formed here, strictly proper by construction
/// (`lti_core::h2_norm_squared`, balanced): the reference for a gain whose `Dc` is round-off.
fn reference(p: &GeneralizedPlant, f: &DMatrix<f64>) -> f64 {
    let ac = &p.a + &p.b2 * f * &p.c2;
    let bc = &p.b1 + &p.b2 * f * &p.d21;
    let cc = &p.c1 + &p.d12 * f * &p.c2;
    h2_norm_squared(&StateSpace::strictly_proper(ac, bc, cc).unwrap()).unwrap()
}

/// With a dense `D12` the gains with `D12 F D21 = 0` are dense too; their computed
/// `D12 F D21` is round-off (checked nonzero here, else the test would prove nothing) and the
/// cost is finite and right. A feedthrough 1e-9 of its terms is still `+∞`.
#[test]
fn round_off_feedthrough_is_not_a_feedthrough() {
    let mut r = rng(5);
    // D12 of rank 1: the gains with D12 F D21 = 0 form a 2-dimensional subspace.
    let u = randn(&mut r, 3, 1);
    let v = randn(&mut r, 1, 2);
    let p = plant(17, &u * &v);
    let full = FullStaticOutputFeedback::new(2, 2);
    let sub = full
        .without_feedthrough(&p.d12, &p.d21, &DMatrix::zeros(2, 2))
        .unwrap();
    assert_eq!(sub.n_params(), 2);
    let mut found = 0;
    for k in 0..20 {
        let theta = [0.3 + 0.1 * k as f64, -0.2 + 0.07 * k as f64];
        let f = sub.gain(&theta).unwrap();
        let dc = &p.d12 * &f * &p.d21;
        let dmax = dc.amax();
        assert!(dmax < 1e-14, "not in the subspace: {dmax:e}");
        if dmax == 0.0 {
            continue;
        }
        found += 1;
        let mut ev = Evaluator::new(&p, &full).unwrap();
        let theta_f = full.theta_from_gain(&f).unwrap();
        assert!(!ev.has_feedthrough(&theta_f).unwrap(), "|Dc| = {dmax:e}");
        let j = ev.cost(&theta_f).unwrap();
        let j_ref = reference(&p, &f);
        assert!(
            ((j - j_ref) / j_ref).abs() < 1e-12,
            "|Dc| = {dmax:e}: J = {j} vs {j_ref}"
        );
        // A genuine feedthrough: F moved off the subspace by 1e-9 of its size.
        let mut g = f.clone();
        g[(0, 0)] += 1e-9 * f.amax();
        let theta_g = full.theta_from_gain(&g).unwrap();
        assert!(ev.has_feedthrough(&theta_g).unwrap());
        assert_eq!(ev.cost(&theta_g).unwrap(), f64::INFINITY);
    }
    assert!(found >= 5, "only {found} gains with a round-off Dc");
}

/// From a start with `D12 F0 D21 = 0`, the full structure cannot move (every trial
/// step has `J = +∞`); restricted to the subspace it converges, and to the optimum of the
/// hand-written structure of that subspace. Here `D12 = [d 0]` (only control 0 feeds through)
/// and `D21` is invertible, so `D12 F D21 = 0` iff row 0 of `F` is zero: the free entries are
/// `F[1,0]` and `F[1,1]`.
#[test]
fn full_gain_with_d21_is_restricted_to_the_feedthrough_free_subspace() {
    let mut d12 = DMatrix::zeros(3, 2);
    d12[(0, 0)] = 1.0;
    d12[(2, 0)] = 0.5;
    let p = plant(16, d12);
    let f0 = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.2, -0.1]);
    let settings = Settings::default();

    // The plain full structure: stuck at the start (what the CLI reported with exit 0).
    let full = FullStaticOutputFeedback::new(2, 2);
    let mut ev = Evaluator::new(&p, &full).unwrap();
    let stuck = optimize(&mut ev, &full.theta_from_gain(&f0).unwrap(), &settings).unwrap();
    assert_eq!(stuck.iterations, 0);
    assert_eq!(stuck.termination, Termination::LineSearchFailed);

    let sub = full.without_feedthrough(&p.d12, &p.d21, &f0).unwrap();
    assert_eq!(sub.n_params(), 2);
    let mut ev = Evaluator::new(&p, &sub).unwrap();
    let out = optimize(&mut ev, &[0.0, 0.0], &settings).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(out.iterations > 0);
    let f = sub.gain(&out.theta).unwrap();
    assert!((&p.d12 * &f * &p.d21).amax() < 1e-14);

    let mut hand = LinearStructure::new(2, 2);
    hand.add("F[1,0]", Transform::Free, vec![(1, 0, 1.0)])
        .unwrap();
    hand.add("F[1,1]", Transform::Free, vec![(1, 1, 1.0)])
        .unwrap();
    let mut ev_hand = Evaluator::new(&p, &hand).unwrap();
    let best = optimize(&mut ev_hand, &[0.2, -0.1], &settings).unwrap();
    assert!(best.termination.is_converged());
    assert!(
        ((out.cost - best.cost) / best.cost).abs() < 1e-9,
        "{} vs {}",
        out.cost,
        best.cost
    );
    let fh = hand.gain(&best.theta).unwrap();
    assert!((&f - &fh).amax() < 1e-4 * fh.amax(), "{f} vs {fh}");
    assert!((reference(&p, &f) - out.cost).abs() < 1e-12 * out.cost);
}

/// With `D12` and `D21` both of full rank the only gain direction keeping `D12 F D21 = 0` is
/// none: the restriction is refused with the reason.
#[test]
fn no_feedthrough_free_direction_is_refused_with_the_reason() {
    let d12 = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.3, 0.2]);
    let p = plant(18, d12);
    let full = FullStaticOutputFeedback::new(2, 2);
    match full.without_feedthrough(&p.d12, &p.d21, &DMatrix::zeros(2, 2)) {
        Err(H2Error::InvalidStructure(msg)) => {
            assert!(msg.contains("D12 F D21"), "{msg}");
        }
        other => panic!("{other:?}"),
    }
}
