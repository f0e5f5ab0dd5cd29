//! Criterion benches of the active-limits bounds on the paper's 28-state full car at 30 m/s
//! with the control-effort weight `ρ = 1e-3` 1/N: the full-state H2 gain (one Riccati
//! equation), the full-order H2 controller (two, on the plant with the default measurement and
//! actuator noise of `suspension bounds`), and the controller's evaluation through the plant
//! augmented with its states (the ordinary static-gain path, 56 states).
//!
//! Run: `cargo bench -p vehicle-models --bench synthesis -- --warm-up-time 1 --measurement-time 3`.

use criterion::{criterion_group, criterion_main, Criterion};
use lti_core::synthesis::{h2_output_feedback, h2_state_feedback};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use std::hint::black_box;
use structured_h2::{Evaluator, FullStaticOutputFeedback};
use vehicle_models::{build_plant, preset, PlantSpec, VehiclePlant};

fn plant() -> VehiclePlant {
    let car = preset("full-car-8dof").unwrap();
    let mut spec = PlantSpec::default();
    spec.road.speed = 30.0;
    spec.weights.actuator_force = 1e-3;
    build_plant(&car, &spec).unwrap()
}

/// The plant of the full-order design: deflection noise 1e-5 m·√s, rate noise 1e-4 m/s·√s,
/// actuator force noise 1 N·√s through `B2` (the defaults of `suspension bounds`).
fn noisy(vp: &VehiclePlant) -> GeneralizedPlant {
    let theta: Vec<f64> = vp
        .measurement_names
        .iter()
        .map(|n| if n.starts_with("d ") { 1e-5 } else { 1e-4 })
        .collect();
    vp.plant
        .with_measurement_noise(&theta)
        .and_then(|m| m.with_actuator_noise(1.0))
        .unwrap()
}

fn benches(c: &mut Criterion) {
    let vp = plant();
    let np = noisy(&vp);
    let of = h2_output_feedback(&np).unwrap();
    let sf = h2_state_feedback(&vp.plant).unwrap();
    eprintln!(
        "full state: J = {:.6}, residual {:.1e}; full order: J* = {:.6}, residuals {:.1e} {:.1e}",
        sf.cost, sf.residual, of.cost, of.residuals.0, of.residuals.1
    );
    let aug = vp.plant.with_controller_states(of.controller.n_states());
    let gain: DMatrix<f64> = GeneralizedPlant::dynamic_as_static_gain(&of.controller);
    let s = FullStaticOutputFeedback::new(aug.n_controls(), aug.n_measurements());
    let theta = s.theta_from_gain(&gain).unwrap();

    let mut g = c.benchmark_group("synthesis");
    g.bench_function("full-state H2 (28 states)", |b| {
        b.iter(|| black_box(h2_state_feedback(black_box(&vp.plant)).unwrap().cost))
    });
    g.bench_function("full-order H2 controller (28 states)", |b| {
        b.iter(|| black_box(h2_output_feedback(black_box(&np)).unwrap().cost))
    });
    g.bench_function("full-order controller evaluated (56 states)", |b| {
        b.iter(|| {
            let mut ev = Evaluator::new(&aug, &s).unwrap();
            black_box(ev.cost(black_box(&theta)).unwrap())
        })
    });
    g.finish();
}

criterion_group! {
    name = synthesis;
    config = Criterion::default().sample_size(20);
    targets = benches
}
criterion_main!(synthesis);
