//! End-to-end criterion benches of the paper's 28-state full car: one cost+gradient
//! evaluation, one passive optimization at 30 m/s, the warm-started 36-speed sweep (one thread
//! and two threads), and the active 4 x 8 design at 30 m/s. All optimizations run to the default
//! (tight) tolerance `max |∂J/∂ξ| ≤ 1e-8 max(1, J)`. Plants are built outside the timed loops
//! (`pipeline/build plants` times their assembly separately).
//!
//! Run: `cargo bench -p vehicle-models --bench pipeline -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use structured_h2::{
    optimize, Evaluator, FullStaticOutputFeedback, GainStructure, Scaling, Settings, Termination,
};
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};
use vehicle_models::{PassiveStructure, VehiclePlant};

fn plant_at(speed: f64) -> VehiclePlant {
    let car = preset("full-car-8dof").unwrap();
    let mut spec = PlantSpec::default();
    spec.road.speed = speed;
    build_plant(&car, &spec).unwrap()
}

fn speeds() -> Vec<f64> {
    (5..=40).map(f64::from).collect()
}

fn settings() -> Settings {
    let mut s = Settings::default();
    s.record_history = false;
    s
}

/// Warm-started sweep over `plants` (θ and inverse Hessian from the previous speed), starting
/// from `theta0`. Returns the number of evaluations (and checks convergence).
fn sweep(plants: &[VehiclePlant], ps: &PassiveStructure, theta0: &[f64]) -> usize {
    let mut theta = theta0.to_vec();
    let mut s = settings();
    let mut evals = 0;
    for vp in plants {
        let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
        let out = optimize(&mut ev, &theta, &s).unwrap();
        assert_eq!(out.termination, Termination::GradientTolerance);
        evals += out.evaluations;
        theta = out.theta;
        s.initial_inverse_hessian = Some(out.inverse_hessian);
    }
    evals
}

/// The sweep split into `threads` contiguous chunks, each warm-started within itself.
fn sweep_parallel(
    plants: &[VehiclePlant],
    ps: &PassiveStructure,
    theta0: &[f64],
    threads: usize,
) -> usize {
    let chunk = plants.len().div_ceil(threads);
    std::thread::scope(|sc| {
        let handles: Vec<_> = plants
            .chunks(chunk)
            .map(|c| sc.spawn(move || sweep(c, ps, theta0)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).sum()
    })
}

/// The CLI's active start: the nominal passive gain, each entry scaled by its column's max |F0|.
fn active_problem(vp: &VehiclePlant) -> (FullStaticOutputFeedback, Vec<f64>, Settings) {
    let f0 = vp.vehicle.nominal_gain();
    let (nu, ny) = f0.shape();
    let s = FullStaticOutputFeedback::new(nu, ny);
    let theta0 = s.theta_from_gain(&f0).unwrap();
    let scales = s.column_scales(&f0).unwrap();
    let mut settings = settings();
    settings.scaling = Scaling::Custom(scales);
    (s, theta0, settings)
}

fn benches(c: &mut Criterion) {
    let car = preset("full-car-8dof").unwrap();
    let vp = plant_at(30.0);
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let theta0 = ps.nominal_theta().unwrap();
    let plants: Vec<VehiclePlant> = speeds().into_iter().map(plant_at).collect();

    // Iteration counts and the closed loop's block structure (printed once; they do not
    // depend on timing).
    {
        let f = ps.structure.gain(&theta0).unwrap();
        let p = &vp.plant;
        let ac = &p.a + &p.b2 * &f * &p.c2;
        let s = lti_core::RealSchur::new(&ac).unwrap();
        eprintln!(
            "closed loop at the nominal design: diagonal blocks {:?}, {} QR sweeps",
            s.block_starts(),
            s.iterations()
        );
        let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
        let out = optimize(&mut ev, &theta0, &settings()).unwrap();
        eprintln!(
            "passive 30 m/s: {} iterations, {} evaluations, {} gradients, ‖H‖₂ = {:.6}, values {:?}",
            out.iterations, out.evaluations, out.gradient_evaluations, out.h2_norm, out.values(&ps.structure)
        );
        eprintln!(
            "sweep (1 chunk): {} evaluations",
            sweep(&plants, &ps, &theta0)
        );
        eprintln!(
            "sweep (2 chunks): {} evaluations",
            sweep_parallel(&plants, &ps, &theta0, 2)
        );
        let (s, th, st) = active_problem(&vp);
        let mut ev = Evaluator::new(&vp.plant, &s).unwrap();
        let out = optimize(&mut ev, &th, &st).unwrap();
        eprintln!(
            "active 30 m/s: {} iterations, {} evaluations, {} gradients, ‖H‖₂ = {:.6}, {:?}",
            out.iterations, out.evaluations, out.gradient_evaluations, out.h2_norm, out.termination
        );
    }

    let mut g = c.benchmark_group("pipeline");
    {
        let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
        let mut grad = vec![0.0; theta0.len()];
        let mut th = theta0.clone();
        let mut flip = 1.0;
        g.bench_function("evaluate cost+gradient", |b| {
            b.iter(|| {
                // Alternate between two points so the evaluator's cache never hits.
                flip = -flip;
                th[0] = theta0[0] * (1.0 + 1e-6 * flip);
                black_box(ev.cost_and_gradient(black_box(&th), &mut grad).unwrap())
            })
        });
        g.bench_function("evaluate cost only", |b| {
            b.iter(|| {
                flip = -flip;
                th[0] = theta0[0] * (1.0 + 1e-6 * flip);
                black_box(ev.cost(black_box(&th)).unwrap())
            })
        });
    }
    // The once-per-plant work of an evaluator (workspaces and the balancing decision).
    g.bench_function("evaluator construction", |b| {
        b.iter(|| black_box(Evaluator::new(black_box(&vp.plant), &ps.structure).unwrap()))
    });
    g.bench_function("passive optimization 30 m/s", |b| {
        b.iter(|| {
            let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
            black_box(
                optimize(&mut ev, black_box(&theta0), &settings())
                    .unwrap()
                    .cost,
            )
        })
    });
    g.bench_function("sweep 36 speeds, 1 thread", |b| {
        b.iter(|| black_box(sweep(&plants, &ps, &theta0)))
    });
    g.bench_function("sweep 36 speeds, 2 threads", |b| {
        b.iter(|| black_box(sweep_parallel(&plants, &ps, &theta0, 2)))
    });
    {
        let (s, th, st) = active_problem(&vp);
        g.bench_function("active design 30 m/s", |b| {
            b.iter(|| {
                let mut ev = Evaluator::new(&vp.plant, &s).unwrap();
                black_box(optimize(&mut ev, black_box(&th), &st).unwrap().cost)
            })
        });
    }
    g.bench_function("build plants 36 speeds", |b| {
        b.iter(|| {
            for v in speeds() {
                let mut spec = PlantSpec::default();
                spec.road.speed = v;
                black_box(build_plant(&car, &spec).unwrap());
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = pipeline;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(pipeline);
