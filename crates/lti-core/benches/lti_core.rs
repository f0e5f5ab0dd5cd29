//! Benchmarks of the lti-core kernels: real Schur alone, one Lyapunov solve (factor + solve),
//! the factor-once pair (refactor + direct + adjoint solve, allocation-free) used by the
//! optimizer, and the H2 norm of a system (`h2_norm`: balanced Schur, one Lyapunov solve,
//! `trace(C P Cᵀ)`), on seeded random stable matrices of orders 8, 16, 28, 64, and the
//! frequency response over 400 frequencies at n = 28 and 244 (Hessenberg path against the
//! former dense LU per frequency).
//!
//! The matrices are `M − (g + 0.1) I`-style shifted random matrices with a symmetric PSD `Q`,
//! generated from the same recipe as `benches/scipy_lyapunov.py` at the workspace root.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lti_core::nalgebra::DMatrix;
use lti_core::{Complex64, LyapunovWorkspace, RealSchur, StateSpace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

#[path = "support/inputs.rs"]
mod inputs;
use inputs::inputs;

const SIZES: [usize; 4] = [8, 16, 28, 64];

fn bench_schur(c: &mut Criterion) {
    let mut g = c.benchmark_group("schur");
    for n in SIZES {
        let (a, _) = inputs(n, 42 + n as u64);
        let mut s = RealSchur::new(&a).unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(n), &a, |bch, a| {
            bch.iter(|| s.refactor(black_box(a)).unwrap())
        });
    }
    g.finish();
}

fn bench_lyapunov(c: &mut Criterion) {
    let mut g = c.benchmark_group("lyapunov_solve");
    for n in SIZES {
        let (a, q) = inputs(n, 42 + n as u64);
        g.bench_with_input(BenchmarkId::from_parameter(n), &(a, q), |bch, (a, q)| {
            bch.iter(|| lti_core::solve_lyapunov(black_box(a), black_box(q)).unwrap())
        });
    }
    g.finish();
    // Solve only (factorization reused), allocation-free.
    let mut g = c.benchmark_group("lyapunov_solve_only");
    for n in SIZES {
        let (a, q) = inputs(n, 42 + n as u64);
        let s = RealSchur::new(&a).unwrap();
        let mut ws = LyapunovWorkspace::new(n);
        let mut x = DMatrix::zeros(n, n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &q, |bch, q| {
            bch.iter(|| {
                s.solve_lyapunov_into(black_box(q), &mut x, &mut ws)
                    .unwrap()
            })
        });
    }
    g.finish();
}

fn bench_pair(c: &mut Criterion) {
    let mut g = c.benchmark_group("factor_once_pair");
    {
        let n = 28usize;
        let (a, q) = inputs(n, 42 + n as u64);
        let (_, r) = inputs(n, 7 + n as u64);
        let mut s = RealSchur::new(&a).unwrap();
        let mut ws = LyapunovWorkspace::new(n);
        let mut p = DMatrix::zeros(n, n);
        let mut k = DMatrix::zeros(n, n);
        g.bench_function(BenchmarkId::from_parameter(n), |bch| {
            bch.iter(|| {
                s.refactor(black_box(&a)).unwrap();
                assert!(s.is_stable());
                s.solve_lyapunov_into(black_box(&q), &mut p, &mut ws)
                    .unwrap();
                s.solve_lyapunov_adjoint_into(black_box(&r), &mut k, &mut ws)
                    .unwrap();
            })
        });
    }
    g.finish();
}

/// `h2_norm` of `(A, B, C, 0)`: `A` from [`inputs`], seeded random `B` (n x 3, like the full
/// car's three road inputs) and `C` (12 x n, like its 12 cost outputs).
fn bench_h2(c: &mut Criterion) {
    let mut g = c.benchmark_group("h2_norm");
    for n in SIZES {
        let (a, _) = inputs(n, 42 + n as u64);
        let mut r = ChaCha8Rng::seed_from_u64(1000 + n as u64);
        let b = DMatrix::<f64>::from_fn(n, 3, |_, _| r.random_range(-1.0..1.0));
        let cm = DMatrix::<f64>::from_fn(12, n, |_, _| r.random_range(-1.0..1.0));
        let sys = StateSpace::strictly_proper(a, b, cm).unwrap();
        assert!(lti_core::h2_norm(&sys).unwrap().is_finite());
        g.bench_with_input(BenchmarkId::from_parameter(n), &sys, |bch, sys| {
            bch.iter(|| lti_core::h2_norm(black_box(sys)).unwrap())
        });
    }
    g.finish();
}

/// The former per-frequency path of `freqresp`: one dense complex LU of `jωI − A` (nalgebra)
/// and `C X + D`, kept here as the baseline of [`bench_freqresp`].
fn dense_freqresp(sys: &StateSpace, omegas: &[f64]) -> Vec<DMatrix<Complex64>> {
    let n = sys.n_states();
    let b = sys.b().map(|v| Complex64::new(v, 0.0));
    let c = sys.c().map(|v| Complex64::new(v, 0.0));
    omegas
        .iter()
        .map(|&w| {
            let mut m = sys.a().map(|v| Complex64::new(-v, 0.0));
            for i in 0..n {
                m[(i, i)] += Complex64::new(0.0, w);
            }
            &c * m.lu().solve(&b).unwrap()
        })
        .collect()
}

/// `freqresp` over 400 log-spaced frequencies (0.1-100 Hz, the CLI's default grid) of
/// `(A, B, C, 0)` with `A` from [`inputs`], `B` n x 2 (two road tracks) and `C` 4 x n (seat
/// acceleration and roll rate per track), at n = 28 (the paper's full car) and n = 244 (the
/// 40-corner bus of examples/bus_40_corners.toml has 244 states): the Hessenberg path
/// (`lti_core::freqresp`: one reduction + one Schur for the eigenvalue check, then
/// `O(n² m)` per frequency) against the former dense LU per frequency.
fn bench_freqresp(c: &mut Criterion) {
    let mut g = c.benchmark_group("freqresp_400");
    g.sample_size(10);
    let omegas: Vec<f64> = lti_core::logspace(-1.0, 2.0, 400)
        .iter()
        .map(|f| 2.0 * std::f64::consts::PI * f)
        .collect();
    for n in [28usize, 244] {
        let (a, _) = inputs(n, 42 + n as u64);
        let mut r = ChaCha8Rng::seed_from_u64(2000 + n as u64);
        let b = DMatrix::<f64>::from_fn(n, 2, |_, _| r.random_range(-1.0..1.0));
        let cm = DMatrix::<f64>::from_fn(4, n, |_, _| r.random_range(-1.0..1.0));
        let sys = StateSpace::strictly_proper(a, b, cm).unwrap();
        g.bench_with_input(BenchmarkId::new("hessenberg", n), &sys, |bch, sys| {
            bch.iter(|| lti_core::freqresp(black_box(sys), &omegas).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("dense_lu", n), &sys, |bch, sys| {
            bch.iter(|| dense_freqresp(black_box(sys), &omegas))
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    bench_schur,
    bench_lyapunov,
    bench_pair,
    bench_h2,
    bench_freqresp
);
criterion_main!(benches);
