//! Multi-model objective `Σ_k w_k J_k(θ)`.

use crate::closed_forms::{scalar_cost, scalar_plant, scalar_structure};
use crate::common::*;
use proptest::prelude::*;
use rand::Rng;
use structured_h2::{optimize, Evaluator, MultiModel, Objective, Settings};

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::proptest_cases(24), ..ProptestConfig::default() })]

    /// Gradient of the weighted sum vs central differences, and the sum vs the single models.
    #[test]
    fn multimodel_gradient_matches_fd(seed in any::<u64>()) {
        let mut r = rng(seed);
        let (nu, ny) = (r.random_range(1..=3), r.random_range(1..=4));
        let (s, theta) = random_structure(&mut r, nu, ny, &[0, 1, 2]);
        let f = gain(&s, &theta);
        let k = r.random_range(2..=3);
        let plants: Vec<_> = (0..k)
            .map(|_| {
                let mut d = random_dims(&mut r, 8);
                d.nu = nu;
                d.ny = ny;
                let mut p = random_plant(&mut r, d, false);
                make_stabilizing(&mut p, &f);
                p
            })
            .collect();
        let weights: Vec<f64> = (0..k).map(|_| r.random_range(0.1..3.0)).collect();
        let models: Vec<_> = plants.iter().zip(&weights).map(|(p, &w)| (p, w)).collect();
        let mut mm = MultiModel::new(&models, &s).unwrap();
        let mut g = vec![0.0; theta.len()];
        let j = mm.cost_and_gradient(&theta, &mut g).unwrap();
        let mut jsum = 0.0;
        for (p, w) in plants.iter().zip(&weights) {
            jsum += w * Evaluator::new(p, &s).unwrap().cost(&theta).unwrap();
        }
        prop_assert!((j - jsum).abs() <= 1e-12 * jsum);
        let (fd, hs) = fd_gradient(|t| mm.cost(t).unwrap(), &theta);
        assert_gradient_close(&g, &fd, &hs, j, &format!("seed {seed}"));
    }
}

/// Two scalar plants `a = −1` and `a = −2`, weights 1 and 3: the optimizer lands where the
/// derivative of `J1 + 3 J2` (closed form) vanishes.
#[test]
fn multimodel_optimum_of_two_scalar_plants() {
    let (p1, p2) = (scalar_plant(-1.0, 1.0), scalar_plant(-2.0, 1.0));
    let s = scalar_structure();
    let mut mm = MultiModel::new(&[(&p1, 1.0), (&p2, 3.0)], &s).unwrap();
    let out = optimize(&mut mm, &[-0.5], &Settings::default()).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    let jt = |f: f64| scalar_cost(-1.0, 1.0, f) + 3.0 * scalar_cost(-2.0, 1.0, f);
    let f = out.theta[0];
    let h = 1e-5;
    let d = (jt(f + h) - jt(f - h)) / (2.0 * h);
    assert!(d.abs() < 1e-7, "dJ/df = {d} at f = {f}");
    assert!((out.cost - jt(f)).abs() < 1e-12 * jt(f));
    assert_eq!(mm.costs(&out.theta).unwrap().len(), 2);
}

/// Evaluators and multi-model objectives can move to worker threads (parallel sweeps).
#[test]
fn evaluators_are_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Evaluator<'static>>();
    assert_send::<MultiModel<'static>>();
    let (p1, p2) = (scalar_plant(-1.0, 1.0), scalar_plant(-2.0, 1.0));
    let s = scalar_structure();
    let costs: Vec<f64> = std::thread::scope(|sc| {
        let hs: Vec<_> = [&p1, &p2]
            .into_iter()
            .map(|p| {
                let s = &s;
                sc.spawn(move || Evaluator::new(p, s).unwrap().cost(&[-0.5]).unwrap())
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!((costs[0] - scalar_cost(-1.0, 1.0, -0.5)).abs() < 1e-12);
    assert!((costs[1] - scalar_cost(-2.0, 1.0, -0.5)).abs() < 1e-12);
}
