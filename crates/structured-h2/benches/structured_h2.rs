//! Criterion benches of `structured-h2` on a seeded random stable 28-state plant with 4 controls
//! and 8 measurements (the full car's sizes): one cost+gradient evaluation with a passive-like
//! tied structure (4 parameters) and a full 4 x 8 gain (32 parameters), a cost-only evaluation,
//! the factor-once Lyapunov pair it is measured against, and a full BFGS run.
//!
//! Run: `cargo bench -p structured-h2 --bench structured_h2`.

use criterion::{criterion_group, criterion_main, Criterion};
use lti_core::nalgebra::DMatrix;
use lti_core::{GeneralizedPlant, LyapunovWorkspace, RealSchur};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use structured_h2::{
    optimize, Evaluator, FullStaticOutputFeedback, GainStructure, LinearStructure, Settings,
    Transform,
};

fn randn(r: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| r.random_range(-1.0..1.0))
}

/// 28 states, 2 disturbances, 4 controls, 12 cost outputs, 8 measurements. `A` has logarithmic
/// norm ≤ −1 and `B2` is scaled so that the starting gains keep the loop stable.
fn plant() -> GeneralizedPlant {
    let mut r = ChaCha8Rng::seed_from_u64(28);
    let n = 28;
    let m = randn(&mut r, n, n);
    let a = &m - DMatrix::identity(n, n) * (m.norm() + 1.0);
    GeneralizedPlant::from_eq14(
        a,
        randn(&mut r, n, 2),
        randn(&mut r, n, 4) * 0.2,
        randn(&mut r, 12, n),
        randn(&mut r, 12, 4) * 0.3,
        randn(&mut r, 8, n) * 0.2,
    )
    .unwrap()
}

/// Passive-like structure of eqs. (7)-(8): `y = [d_fl, ḋ_fl, d_fr, ḋ_fr, d_rl, ḋ_rl, d_rr, ḋ_rr]`,
/// `u_i = k d_i + c ḋ_i`, left = right.
fn passive() -> LinearStructure {
    let mut s = LinearStructure::new(4, 8);
    s.add("kf", Transform::Free, vec![(0, 0, 1.0), (1, 2, 1.0)])
        .unwrap();
    s.add("cf", Transform::Free, vec![(0, 1, 1.0), (1, 3, 1.0)])
        .unwrap();
    s.add("kr", Transform::Free, vec![(2, 4, 1.0), (3, 6, 1.0)])
        .unwrap();
    s.add("cr", Transform::Free, vec![(2, 5, 1.0), (3, 7, 1.0)])
        .unwrap();
    s
}

fn benches(c: &mut Criterion) {
    let plant = plant();
    let sp = passive();
    let theta_p = vec![0.5, 0.3, 0.4, 0.2];
    let sf = FullStaticOutputFeedback::new(4, 8);
    let theta_f = sf.theta_from_gain(&sp.gain(&theta_p).unwrap()).unwrap();

    // Baseline: the factor-once Lyapunov pair on the same closed loop.
    {
        let f = sp.gain(&theta_p).unwrap();
        let ac = &plant.a + &plant.b2 * &f * &plant.c2;
        let cc = &plant.c1 + &plant.d12 * &f * &plant.c2;
        let ql = &plant.b1 * plant.b1.transpose();
        let qk = cc.transpose() * &cc;
        let mut schur = RealSchur::new(&ac).unwrap();
        let mut ws = LyapunovWorkspace::new(28);
        let (mut l, mut k) = (DMatrix::zeros(28, 28), DMatrix::zeros(28, 28));
        c.bench_function("baseline/schur+lyapunov pair n=28", |b| {
            b.iter(|| {
                schur.refactor(black_box(&ac)).unwrap();
                schur.solve_lyapunov_into(&ql, &mut l, &mut ws).unwrap();
                schur
                    .solve_lyapunov_adjoint_into(&qk, &mut k, &mut ws)
                    .unwrap();
                black_box(l[(0, 0)] + k[(0, 0)])
            })
        });
        c.bench_function("baseline/schur+lyapunov single n=28", |b| {
            b.iter(|| {
                schur.refactor(black_box(&ac)).unwrap();
                schur.solve_lyapunov_into(&ql, &mut l, &mut ws).unwrap();
                black_box(l[(0, 0)])
            })
        });
    }

    let mut ev = Evaluator::new(&plant, &sp).unwrap();
    let mut g = vec![0.0; 4];
    assert!(ev.cost(&theta_p).unwrap().is_finite());
    // Alternate two points so that the evaluator's same-θ cache never short-cuts the work.
    let mut t2 = theta_p.clone();
    t2[0] *= 1.0 + 1e-9;
    let pts = [theta_p.clone(), t2];
    let mut i = 0usize;
    c.bench_function("evaluate/cost+gradient n=28, 4 params", |b| {
        b.iter(|| {
            i += 1;
            black_box(ev.cost_and_gradient(&pts[i % 2], &mut g).unwrap())
        })
    });
    c.bench_function("evaluate/cost only n=28, 4 params", |b| {
        b.iter(|| {
            i += 1;
            black_box(ev.cost(&pts[i % 2]).unwrap())
        })
    });

    let mut evf = Evaluator::new(&plant, &sf).unwrap();
    let mut gf = vec![0.0; 32];
    let mut tf2 = theta_f.clone();
    tf2[0] *= 1.0 + 1e-9;
    let ptsf = [theta_f.clone(), tf2];
    c.bench_function("evaluate/cost+gradient n=28, 32 params", |b| {
        b.iter(|| {
            i += 1;
            black_box(evf.cost_and_gradient(&ptsf[i % 2], &mut gf).unwrap())
        })
    });

    let settings = Settings::default();
    let out = optimize(&mut ev, &theta_p, &settings).unwrap();
    eprintln!(
        "BFGS 4 params: {:?} after {} iterations, {} evaluations, {} gradients, J {} -> {}",
        out.termination,
        out.iterations,
        out.evaluations,
        out.gradient_evaluations,
        out.history[0].cost,
        out.cost
    );
    let mut group = c.benchmark_group("optimize");
    group.sample_size(20);
    group.bench_function("bfgs n=28, 4 params", |b| {
        b.iter(|| black_box(optimize(&mut ev, &theta_p, &settings).unwrap().cost))
    });
    let out = optimize(&mut evf, &theta_f, &settings).unwrap();
    eprintln!(
        "BFGS 32 params: {:?} after {} iterations, {} evaluations, {} gradients, J {} -> {}",
        out.termination,
        out.iterations,
        out.evaluations,
        out.gradient_evaluations,
        out.history[0].cost,
        out.cost
    );
    group.bench_function("bfgs n=28, 32 params", |b| {
        b.iter(|| black_box(optimize(&mut evf, &theta_f, &settings).unwrap().cost))
    });
    group.finish();
}

criterion_group!(structured_h2, benches);
criterion_main!(structured_h2);
