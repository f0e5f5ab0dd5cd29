//! Benchmarks of lti-core (placeholder; see issue "lti-core").
use criterion::{criterion_group, criterion_main, Criterion};

fn bench_placeholder(c: &mut Criterion) {
    let a =
        nalgebra::DMatrix::<f64>::from_fn(8, 8, |i, j| if i == j { -1.0 - i as f64 } else { 0.1 });
    let q = nalgebra::DMatrix::<f64>::identity(8, 8);
    c.bench_function("lyapunov_n8", |b| {
        b.iter(|| lti_core::solve_lyapunov(&a, &q).unwrap())
    });
}

criterion_group!(benches, bench_placeholder);
criterion_main!(benches);
