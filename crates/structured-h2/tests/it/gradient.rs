//! Analytic gradient (eq. 25 + chain rule, eqs. 28-31, 36) vs central finite differences on
//! random stable plants and random structures.

use crate::common::*;
use proptest::prelude::*;
use structured_h2::{Evaluator, FullStaticOutputFeedback, GainStructure, Transform};

/// Maximum plant order in the property tests (12 while lti-core had its O(n⁶) placeholder
/// Lyapunov solver; 20 with the Bartels–Stewart kernel).
const NMAX: usize = 20;

fn check_structure_case(seed: u64, transforms: &[u8], d21: bool) {
    let mut r = rng(seed);
    let dims = random_dims(&mut r, NMAX);
    let mut plant = random_plant(&mut r, dims, d21);
    let (s, theta) = random_structure(&mut r, dims.nu, dims.ny, transforms);
    make_stabilizing(&mut plant, &gain(&s, &theta));
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let mut g = vec![0.0; theta.len()];
    let j = ev.cost_and_gradient(&theta, &mut g).unwrap();
    assert!(j.is_finite() && j > 0.0, "J = {j}");
    let (fd, hs) = fd_gradient(|t| ev.cost(t).unwrap(), &theta);
    assert_gradient_close(&g, &fd, &hs, j, &format!("seed {seed}, dims {dims:?}"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(32), ..ProptestConfig::default() })]

    /// Free parameters: eq. (25) with the factor 2 and the tied-entry chain rule (eqs. 28-31).
    #[test]
    fn gradient_matches_fd_free(seed in any::<u64>()) {
        check_structure_case(seed, &[0], false);
    }

    /// Square and interval (eq. 36) transforms, mixed with free ones.
    #[test]
    fn gradient_matches_fd_transforms(seed in any::<u64>()) {
        check_structure_case(seed, &[0, 1, 2], false);
    }

    /// One-sided bounds `g = lo + θ²` (static-deflection limits), mixed with free ones.
    #[test]
    fn gradient_matches_fd_lower_bounds(seed in any::<u64>()) {
        check_structure_case(seed, &[0, 4], false);
    }

    /// Plants with measurement noise `D21 ≠ 0` (extra term `2 B2ᵀ K Bc D21ᵀ`).
    #[test]
    fn gradient_matches_fd_with_d21(seed in any::<u64>()) {
        check_structure_case(seed, &[0, 1, 2], true);
    }

    /// Full static output feedback: ∂J/∂F entry by entry.
    #[test]
    fn gradient_matches_fd_full_sof(seed in any::<u64>()) {
        let mut r = rng(seed);
        let dims = random_dims(&mut r, NMAX);
        let mut plant = random_plant(&mut r, dims, false);
        let s = FullStaticOutputFeedback::new(dims.nu, dims.ny);
        let f = randn(&mut r, dims.nu, dims.ny);
        make_stabilizing(&mut plant, &f);
        let theta = s.theta_from_gain(&f).unwrap();
        prop_assert_eq!(s.gain(&theta).unwrap(), f);
        let mut ev = Evaluator::new(&plant, &s).unwrap();
        let mut g = vec![0.0; theta.len()];
        let j = ev.cost_and_gradient(&theta, &mut g).unwrap();
        let (fd, hs) = fd_gradient(|t| ev.cost(t).unwrap(), &theta);
        assert_gradient_close(&g, &fd, &hs, j, &format!("seed {seed}"));
        // gain_gradient gives the same numbers as a matrix.
        let gf = ev.gain_gradient(&theta).unwrap().unwrap();
        for i in 0..dims.nu {
            for k in 0..dims.ny {
                prop_assert_eq!(gf[(i, k)], g[i * dims.ny + k]);
            }
        }
    }

    /// Transform chain rule: g'(θ) against a central difference of g.
    #[test]
    fn transform_derivatives(seed in any::<u64>(), theta in -3.0f64..3.0) {
        let mut r = rng(seed);
        for t in [0u8, 1, 2, 3, 4] {
            let tr = random_transform(&mut r, &[t]);
            let h = 1e-6;
            let fd = (tr.apply(theta + h) - tr.apply(theta - h)) / (2.0 * h);
            let expect = if matches!(tr, Transform::Fixed) { 0.0 } else { fd };
            prop_assert!((tr.derivative(theta) - expect).abs() <= 1e-7 * (1.0 + expect.abs()),
                "{:?}: {} vs {}", tr, tr.derivative(theta), expect);
            // The inverse lands on the principal branch and reproduces the value.
            if !matches!(tr, Transform::Fixed) {
                let v = tr.apply(theta);
                let back = tr.inverse(v).unwrap();
                prop_assert!((tr.apply(back) - v).abs() <= 1e-12 * (1.0 + v.abs()));
            }
        }
    }
}

/// `LinearStructure::decentralized`: one free parameter per listed entry, named `F[r,c]`, and
/// `physical_values` applies the transforms.
#[test]
fn decentralized_constructor_and_values() {
    use structured_h2::LinearStructure;
    let s = LinearStructure::decentralized(2, 3, &[(0, 0), (1, 2)], Transform::Square).unwrap();
    assert_eq!(s.n_params(), 2);
    assert_eq!(s.param_name(1), "F[1,2]");
    let f = s.gain(&[2.0, -3.0]).unwrap();
    assert_eq!(f[(0, 0)], 4.0);
    assert_eq!(f[(1, 2)], 9.0);
    assert_eq!(f.iter().filter(|v| **v != 0.0).count(), 2);
    assert_eq!(s.physical_values(&[2.0, -3.0]), vec![4.0, 9.0]);
    assert!(LinearStructure::decentralized(2, 3, &[(2, 0)], Transform::Free).is_err());
    let full = FullStaticOutputFeedback::new(2, 3);
    assert_eq!(full.param_name(5), "F[1,2]");
}

/// The same pattern with every transform replaced by `Free`: its `θ` is the physical value, so
/// its cost is the cost as a function of the physical parameters `p`.
fn free_copy(s: &structured_h2::LinearStructure) -> structured_h2::LinearStructure {
    let mut c = structured_h2::LinearStructure::new(s.shape().0, s.shape().1)
        .with_offset(s.offset().clone())
        .unwrap();
    for p in s.parameters() {
        c.add(p.name.clone(), Transform::Free, p.entries.clone())
            .unwrap();
    }
    c
}

fn check_physical_gradient_case(seed: u64, transforms: &[u8], zero_first: bool) {
    let mut r = rng(seed);
    let dims = random_dims(&mut r, NMAX);
    let mut plant = random_plant(&mut r, dims, false);
    let (s, mut theta) = random_structure(&mut r, dims.nu, dims.ny, transforms);
    if zero_first {
        // θ = 0 of a θ² parameter (g'(0) = 0): ∂J/∂θ vanishes there, ∂J/∂p does not.
        theta[0] = 0.0;
    }
    make_stabilizing(&mut plant, &gain(&s, &theta));
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let djdf = ev.gain_gradient(&theta).unwrap().unwrap();
    let mut gp = vec![0.0; theta.len()];
    s.physical_gradient(&theta, &djdf, &mut gp);
    // Against central differences of J in the physical values (through the free copy).
    let free = free_copy(&s);
    let p = s.physical_values(&theta);
    let mut evf = Evaluator::new(&plant, &free).unwrap();
    let j = evf.cost(&p).unwrap();
    assert!(j.is_finite() && j > 0.0, "J = {j}");
    let (fd, hs) = fd_gradient(|t| evf.cost(t).unwrap(), &p);
    assert_gradient_close(&gp, &fd, &hs, j, &format!("seed {seed}, dims {dims:?}"));
    // The chain rule links it to the gradient in θ: ∂J/∂θ_i = g_i'(θ_i) ∂J/∂p_i.
    let mut gt = vec![0.0; theta.len()];
    ev.cost_and_gradient(&theta, &mut gt).unwrap();
    for (i, par) in s.parameters().iter().enumerate() {
        let d = par.transform.derivative(theta[i]);
        assert!(
            (gt[i] - d * gp[i]).abs() <= 1e-12 * (gt[i].abs() + (d * gp[i]).abs()) + 1e-300,
            "seed {seed}: component {i}: ∂J/∂θ {} vs g' ∂J/∂p {}",
            gt[i],
            d * gp[i]
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(32), ..ProptestConfig::default() })]

    /// `GainStructure::physical_gradient`: ∂J/∂p against central differences of J in the
    /// physical values, for free, square, interval and fixed transforms.
    #[test]
    fn physical_gradient_matches_fd_in_physical_values(seed in any::<u64>()) {
        check_physical_gradient_case(seed, &[0, 1, 2, 3], false);
    }
}

/// At `θ = 0` of a `θ²` parameter (where `∂J/∂θ = 0`) the physical gradient is still right.
#[test]
fn physical_gradient_is_defined_where_the_transform_is_flat() {
    for seed in 0..16u64 {
        check_physical_gradient_case(seed, &[1], true);
    }
}

/// For the full static output feedback `θ` is `F` itself: the physical gradient is `∂J/∂F`.
#[test]
fn physical_gradient_of_full_sof_is_the_gain_gradient() {
    let mut r = rng(7);
    let dims = random_dims(&mut r, NMAX);
    let mut plant = random_plant(&mut r, dims, false);
    let s = FullStaticOutputFeedback::new(dims.nu, dims.ny);
    let f = randn(&mut r, dims.nu, dims.ny);
    make_stabilizing(&mut plant, &f);
    let theta = s.theta_from_gain(&f).unwrap();
    let mut ev = Evaluator::new(&plant, &s).unwrap();
    let djdf = ev.gain_gradient(&theta).unwrap().unwrap();
    let mut gp = vec![0.0; theta.len()];
    s.physical_gradient(&theta, &djdf, &mut gp);
    let mut gt = vec![0.0; theta.len()];
    ev.cost_and_gradient(&theta, &mut gt).unwrap();
    assert_eq!(gp, gt);
}
