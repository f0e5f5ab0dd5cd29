//! Where faer 0.24's blocked kernels would overtake the hand-written ones: at
//! n = 28, 64, 100, 200, 300, 500 (the paper's full car has 28 states; a bus with many seats,
//! high Padé orders and per-seat comfort filters reaches a few hundred).
//!
//! - `gemm/{ours,faer}`: `C = A B` for `n x n` matrices, [`kernels::gemm_into`] against
//!   `faer::linalg::matmul::matmul` (sequential, as our kernels are).
//! - `hessenberg_q/faer`: faer's public Hessenberg reduction (`hessenberg_in_place`) plus the
//!   accumulation of `Q` (`apply_block_householder_sequence_on_the_right_in_place_with_conj`),
//!   i.e. the first step of a faer-based Schur factorization alone, against `schur/ours`, our
//!   whole factorization ([`RealSchur::refactor`]: Hessenberg + `Q` + Francis QR). Our
//!   Hessenberg step is private; where faer's step alone costs about as much as our whole
//!   factorization it cannot pay.
//! - `lyapunov_solve_only/ours`: one Bartels–Stewart solve on a stored factorization (four
//!   `n³` basis-change products and the `n³` back-substitution), to set the products in
//!   proportion.
//!
//! Short runs (10 samples, 2 s): CI does not run benches.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::hessenberg;
use faer::linalg::householder;
use faer::{Accum, Conj, MatMut, MatRef, Par};
use lti_core::kernels;
use lti_core::nalgebra::DMatrix;
use lti_core::{LyapunovWorkspace, RealSchur};
use std::hint::black_box;

#[path = "support/inputs.rs"]
mod inputs;
use inputs::inputs;
use std::time::Duration;

const SIZES: [usize; 6] = [28, 64, 100, 200, 300, 500];

fn mat_ref(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

fn mat_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = m.shape();
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

fn bench_gemm(c: &mut Criterion) {
    let mut g = c.benchmark_group("gemm");
    for n in SIZES {
        let (a, b) = inputs(n, 1 + n as u64);
        let mut out = DMatrix::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("ours", n), &n, |bch, _| {
            bch.iter(|| kernels::gemm_into(&mut out, 1.0, black_box(&a), black_box(&b), 0.0))
        });
        g.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
            bch.iter(|| {
                faer::linalg::matmul::matmul(
                    mat_mut(&mut out),
                    Accum::Replace,
                    mat_ref(black_box(&a)),
                    mat_ref(black_box(&b)),
                    1.0,
                    Par::Seq,
                )
            })
        });
    }
    g.finish();
}

fn bench_schur(c: &mut Criterion) {
    let mut g = c.benchmark_group("schur");
    for n in SIZES {
        let (a, _) = inputs(n, 42 + n as u64);
        let mut s = RealSchur::new(&a).unwrap();
        g.bench_with_input(BenchmarkId::new("ours", n), &a, |bch, a| {
            bch.iter(|| s.refactor(black_box(a)).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("hessenberg_q");
    for n in SIZES {
        let (a, _) = inputs(n, 42 + n as u64);
        let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n, n);
        let mut h = a.clone();
        let mut z = DMatrix::<f64>::zeros(n, n);
        let mut hh = DMatrix::<f64>::zeros(bs, n - 1);
        let mut buf = MemBuffer::new(
            hessenberg::hessenberg_in_place_scratch::<f64>(n, bs, Par::Seq, Default::default()).or(
                householder::apply_block_householder_sequence_on_the_right_in_place_scratch::<f64>(
                    n - 1,
                    bs,
                    n - 1,
                ),
            ),
        );
        g.bench_with_input(BenchmarkId::new("faer", n), &a, |bch, a| {
            bch.iter(|| {
                h.copy_from(black_box(a));
                let stack = MemStack::new(&mut buf);
                hessenberg::hessenberg_in_place(
                    mat_mut(&mut h),
                    mat_mut(&mut hh),
                    Par::Seq,
                    stack,
                    Default::default(),
                );
                z.fill(0.0);
                z.fill_diagonal(1.0);
                let hr = mat_ref(&h);
                householder::apply_block_householder_sequence_on_the_right_in_place_with_conj(
                    hr.submatrix(1, 0, n - 1, n - 1),
                    mat_ref(&hh),
                    Conj::No,
                    mat_mut(&mut z).submatrix_mut(1, 1, n - 1, n - 1),
                    Par::Seq,
                    MemStack::new(&mut buf),
                );
                black_box(&z);
            })
        });
    }
    g.finish();
}

fn bench_lyapunov(c: &mut Criterion) {
    let mut g = c.benchmark_group("lyapunov_solve_only");
    for n in SIZES {
        let (a, q) = inputs(n, 42 + n as u64);
        let s = RealSchur::new(&a).unwrap();
        let mut ws = LyapunovWorkspace::new(n);
        let mut x = DMatrix::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("ours", n), &q, |bch, q| {
            bch.iter(|| {
                s.solve_lyapunov_into(black_box(q), &mut x, &mut ws)
                    .unwrap()
            })
        });
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_gemm, bench_schur, bench_lyapunov
}
criterion_main!(benches);
