//! Invariance under a state scaling: the realization
//! `(T A T⁻¹, T B1, T B2, C1 T⁻¹, C2 T⁻¹)` with `T = diag(logspace(-s, s, n))` has the same
//! transfer functions, so the same `J(F)`, `∂J/∂F`, spectrum and stability for every gain `F`
//! (`y` and `u` are not scaled). The reference is an independent computation on the unscaled
//! plant: `lti_core::h2_norm_squared` of the closed loop (it balances its own factorization)
//! and the evaluator on the unscaled plant.

use crate::common::{proptest_cases, randn, rng};
use lti_core::nalgebra::DMatrix;
use lti_core::{h2_norm_squared, GeneralizedPlant};
use proptest::prelude::*;
use structured_h2::{Balancing, Conditioning, Evaluator, FullStaticOutputFeedback, GainStructure};
use test_support::random::stable;

/// `T = diag(10^(-s + 2 s k / (n − 1)))`.
fn logspace(n: usize, s: f64) -> Vec<f64> {
    (0..n)
        .map(|k| 10f64.powf(-s + 2.0 * s * k as f64 / (n - 1).max(1) as f64))
        .collect()
}

/// The plant in the scaled coordinates `x̃ = T x`.
fn scaled(p: &GeneralizedPlant, t: &[f64]) -> GeneralizedPlant {
    let n = p.n_states();
    let rows = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| t[i] * m[(i, j)]);
    let cols = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / t[j]);
    let a = DMatrix::from_fn(n, n, |i, j| t[i] * p.a[(i, j)] / t[j]);
    GeneralizedPlant::new(
        a,
        rows(&p.b1),
        rows(&p.b2),
        cols(&p.c1),
        p.d11.clone(),
        p.d12.clone(),
        cols(&p.c2),
        p.d21.clone(),
        p.d22.clone(),
    )
    .unwrap()
}

/// A stable plant with eigenvalues of real part in `[−3, −0.1]` (a well-conditioned
/// similarity of a block-diagonal matrix), 2 disturbances, 2 controls, 3 costs, 3
/// measurements, and a small gain `F` that keeps the loop stable (checked).
fn plant_and_gain(seed: u64, n: usize) -> (GeneralizedPlant, DMatrix<f64>) {
    let mut r = rng(seed);
    let a = stable(&mut r, n, 1);
    let (nw, nu, nz, ny) = (2, 2, 3, 3);
    let b1 = randn(&mut r, n, nw);
    let b2 = randn(&mut r, n, nu);
    let c1 = randn(&mut r, nz, n);
    let d12 = randn(&mut r, nz, nu);
    let c2 = randn(&mut r, ny, n);
    let mut f = randn(&mut r, nu, ny);
    // ‖B2 F C2‖_F ≤ 0.05: a small perturbation of a matrix whose eigenvalues sit at Re ≤ −0.1.
    let e = (&b2 * &f * &c2).norm();
    f *= 0.05 / e;
    let plant = GeneralizedPlant::from_eq14(a, b1, b2, c1, d12, c2).unwrap();
    (plant, f)
}

/// `J(F)` of the unscaled plant from `lti_core::h2_norm_squared` (a balanced factorization).
fn reference_cost(p: &GeneralizedPlant, f: &DMatrix<f64>) -> f64 {
    h2_norm_squared(&p.close_static(f).unwrap()).unwrap()
}

struct Measured {
    cost_err: f64,
    grad_err: f64,
    abscissa_err: f64,
    stable: bool,
    conditioning: Conditioning,
}

fn measure(seed: u64, n: usize, span: f64) -> Measured {
    measure_with(seed, n, span, Balancing::Auto)
}

fn measure_with(seed: u64, n: usize, span: f64, balancing: Balancing) -> Measured {
    let (plant, f) = plant_and_gain(seed, n);
    let s = FullStaticOutputFeedback::new(plant.n_controls(), plant.n_measurements());
    let theta = s.theta_from_gain(&f).unwrap();
    let j_ref = reference_cost(&plant, &f);
    let mut ev0 = Evaluator::new(&plant, &s).unwrap();
    let mut g_ref = vec![0.0; s.n_params()];
    let j0 = ev0.cost_and_gradient(&theta, &mut g_ref).unwrap();
    let a_ref = ev0.spectral_abscissa(&theta).unwrap();
    assert!(
        ((j0 - j_ref) / j_ref).abs() < 1e-12,
        "unscaled evaluator vs h2_norm_squared: {j0} vs {j_ref}"
    );
    let sp = scaled(&plant, &logspace(n, span));
    let mut ev = Evaluator::with_balancing(&sp, &s, balancing).unwrap();
    let mut g = vec![0.0; s.n_params()];
    let j = ev.cost_and_gradient(&theta, &mut g).unwrap();
    let rep = ev.report(&theta).unwrap();
    let gmax = g_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let grad_err = g
        .iter()
        .zip(&g_ref)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / gmax;
    Measured {
        cost_err: ((j - j_ref) / j_ref).abs(),
        grad_err,
        abscissa_err: (rep.abscissa - a_ref).abs() / a_ref.abs(),
        stable: rep.stable,
        conditioning: rep.conditioning,
    }
}

/// The cases: spans 1e±4 and 1e±6 at n = 12 and 28. Before the evaluator balanced the
/// plant, 1e±4 came back wrong in the 4th digit and 1e±6 was declared unstable.
#[test]
fn cost_gradient_and_stability_are_invariant_under_state_scaling() {
    for n in [12usize, 28] {
        for span in [2.0, 4.0, 6.0] {
            for seed in 0..4u64 {
                let m = measure(1000 + seed, n, span);
                println!(
                    "n = {n}, span 1e±{span}, seed {seed}: J {:.1e}, ∂J/∂F {:.1e}, abscissa {:.1e}, stable {}",
                    m.cost_err, m.grad_err, m.abscissa_err, m.stable
                );
                assert!(
                    m.stable,
                    "n = {n}, span {span}, seed {seed}: declared unstable"
                );
                // Plants below the balancing threshold stay unbalanced (norm ratio ≤ 512: J
                // within ~3e-11 measured); balanced ones are within ~4e-14.
                let tol = if m.conditioning.scaling.applied {
                    1e-12
                } else {
                    1e-10
                };
                assert!(
                    m.cost_err < tol,
                    "n = {n}, span {span}, seed {seed}: J relative error {:e}",
                    m.cost_err
                );
                assert!(
                    m.grad_err < 10.0 * tol,
                    "n = {n}, span {span}, seed {seed}: ∂J/∂F relative error {:e}",
                    m.grad_err
                );
                assert!(m.abscissa_err < 1e-9, "abscissa error {:e}", m.abscissa_err);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases(24)))]
    /// The property over random plants, orders 12 and 28, and spans up to 1e±6.
    #[test]
    fn prop_h2_invariant_under_state_scaling(
        seed in 0u64..1_000_000,
        big in any::<bool>(),
        span in 0.0f64..6.0,
    ) {
        let n = if big { 28 } else { 12 };
        let m = measure(seed, n, span);
        prop_assert!(m.stable, "declared unstable");
        let tol = if m.conditioning.scaling.applied { 1e-12 } else { 1e-10 };
        prop_assert!(m.cost_err < tol, "J relative error {:e}", m.cost_err);
        prop_assert!(m.grad_err < 10.0 * tol, "∂J/∂F relative error {:e}", m.grad_err);
        prop_assert!(m.conditioning.is_reliable());
    }
}

/// Without balancing ([`Balancing::Never`]) the same plants lose digits and, at 1e±6, are
/// declared unstable; the conditioning estimate of the report says so (`is_reliable` false),
/// while it holds on the balanced evaluator. Measured (printed): see docs/reliability.md.
#[test]
fn unbalanced_evaluation_is_flagged_by_the_conditioning_estimate() {
    for n in [12usize, 28] {
        for span in [4.0, 6.0] {
            let plain = measure_with(1000, n, span, Balancing::Never);
            let auto = measure(1000, n, span);
            println!(
                "n = {n}, span 1e±{span}: unbalanced J error {:.1e} (stable {}), estimate {:.1e}; balanced J error {:.1e}, estimate {:.1e}",
                plain.cost_err,
                plain.stable,
                plain.conditioning.relative_error_estimate,
                auto.cost_err,
                auto.conditioning.relative_error_estimate
            );
            assert!(!plain.conditioning.scaling.applied);
            assert!(
                plain.cost_err > 1e-9 || !plain.stable,
                "the unbalanced path was accurate"
            );
            assert!(
                !plain.conditioning.is_reliable(),
                "n = {n}, span {span}: not flagged"
            );
            assert!(plain.conditioning.relative_error_estimate >= plain.cost_err || !plain.stable);
            assert!(auto.conditioning.scaling.applied);
            assert!(
                auto.conditioning.is_reliable(),
                "n = {n}, span {span}: {:?}",
                auto.conditioning
            );
            assert!(auto.conditioning.relative_error_estimate >= auto.cost_err);
        }
    }
}

/// The range over which invariance holds (printed; `--ignored` to run): spans 1e±0..1e±12.
#[test]
#[ignore]
fn scaling_range_report() {
    for n in [12usize, 28] {
        for span in [0.0, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 12.0] {
            let mut worst = (0.0f64, 0.0f64, 0.0f64, true);
            let mut imb = (f64::INFINITY, 0.0f64);
            for seed in 0..20 {
                let m = measure(seed, n, span);
                let p = measure_with(seed, n, span, Balancing::Never);
                worst.0 = worst.0.max(m.cost_err);
                worst.1 = worst.1.max(m.grad_err);
                worst.2 = worst
                    .2
                    .max(if p.stable { p.cost_err } else { f64::INFINITY });
                worst.3 &= m.stable;
                imb.0 = imb.0.min(m.conditioning.scaling.imbalance);
                imb.1 = imb.1.max(m.conditioning.scaling.imbalance);
            }
            println!(
                "n = {n:2}, span 1e±{span:4}: imbalance {:.1e}..{:.1e}; balanced J {:.1e} ∂J/∂F {:.1e} stable {}; unbalanced J {:.1e}",
                imb.0, imb.1, worst.0, worst.1, worst.3, worst.2
            );
        }
    }
}

/// The constrained-output variances and their gradients (`Evaluator::output_variances_and_gradients`)
/// work in the evaluator's balanced coordinates too: on a plant rescaled by `logspace(−6, 6)`
/// (balanced) with the outputs `Cp T⁻¹` (the same physical outputs), they equal those of the
/// unscaled plant.
#[test]
fn output_variances_and_gradients_are_invariant_under_state_scaling() {
    for n in [12usize, 28] {
        let (plant, f) = plant_and_gain(77 + n as u64, n);
        let s = FullStaticOutputFeedback::new(plant.n_controls(), plant.n_measurements());
        let theta = s.theta_from_gain(&f).unwrap();
        let mut r = rng(5);
        let cp = randn(&mut r, 2, n);
        let dp = randn(&mut r, 2, plant.n_controls());
        let mut ev0 = Evaluator::new(&plant, &s).unwrap();
        let (v0, g0) = ev0
            .output_variances_and_gradients(&theta, &cp, &dp)
            .unwrap()
            .unwrap();
        let t = logspace(n, 6.0);
        let sp = scaled(&plant, &t);
        let cps = DMatrix::from_fn(2, n, |i, j| cp[(i, j)] / t[j]);
        let mut ev = Evaluator::new(&sp, &s).unwrap();
        assert!(ev.state_scaling().applied, "n = {n}: expected balancing");
        let (v, g) = ev
            .output_variances_and_gradients(&theta, &cps, &dp)
            .unwrap()
            .unwrap();
        for i in 0..2 {
            assert!(
                ((v[i] - v0[i]) / v0[i]).abs() < 1e-10,
                "n = {n}, output {i}: variance {} vs {}",
                v[i],
                v0[i]
            );
            let gmax = g0.row(i).iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let err = (g.row(i) - g0.row(i)).amax() / gmax;
            assert!(err < 1e-9, "n = {n}, output {i}: gradient error {err:e}");
        }
    }
}
