//! BFGS effort (iterations, cost evaluations, gradient evaluations) from the nominal designs of
//! the presets, the warm-started 36-speed full-car sweep and the 32-parameter active design,
//! for the optimizer settings given by the environment: `STEP` (`Settings::initial_step`,
//! default: the library default) and `C2` (`Settings::wolfe_c2`). Counts are deterministic,
//! so this compares settings without timing noise (docs/performance.md, "Design decisions").
//!
//! Run: `STEP=0.1 cargo run --release -p vehicle-models --example bfgs_counts`.
use structured_h2::{optimize, Evaluator, FullStaticOutputFeedback, Scaling, Settings};
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};

fn main() {
    let env = |k: &str| std::env::var(k).ok().and_then(|s| s.parse::<f64>().ok());
    let mk = |speed: f64, name: &str| {
        let car = preset(name).unwrap();
        let mut spec = PlantSpec::default();
        spec.road.speed = speed;
        build_plant(&car, &spec).unwrap()
    };
    let mut base = Settings::default();
    if let Some(v) = env("STEP") {
        base.initial_step = v;
    }
    if let Some(v) = env("C2") {
        base.wolfe_c2 = v;
    }
    let mut tot = (0, 0, 0);
    for name in [
        "full-car-8dof",
        "quarter-car",
        "half-car-pitch",
        "half-car-roll",
        "three-axle-full",
    ] {
        for speed in [10.0, 30.0] {
            let vp = mk(speed, name);
            let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
            let th = ps.nominal_theta().unwrap();
            let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
            let out = optimize(&mut ev, &th, &base).unwrap();
            println!(
                "{name:16} {speed:4} it {:3} ev {:3} gr {:3} J {:.10} {:?}",
                out.iterations,
                out.evaluations,
                out.gradient_evaluations,
                out.cost,
                out.termination
            );
            tot.0 += out.iterations;
            tot.1 += out.evaluations;
            tot.2 += out.gradient_evaluations;
        }
    }
    // sweep full car
    let ps0 = {
        let vp = mk(30.0, "full-car-8dof");
        passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap()
    };
    let mut theta = ps0.nominal_theta().unwrap();
    let mut s = base.clone();
    let (mut sev, mut sgr) = (0, 0);
    for v in 5..=40 {
        let vp = mk(v as f64, "full-car-8dof");
        let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
        let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
        let out = optimize(&mut ev, &theta, &s).unwrap();
        assert!(out.termination.is_converged(), "{v} {:?}", out.termination);
        sev += out.evaluations;
        sgr += out.gradient_evaluations;
        theta = out.theta;
        s.initial_inverse_hessian = Some(out.inverse_hessian);
    }
    println!("sweep ev {sev} gr {sgr}");
    // active
    let vp = mk(30.0, "full-car-8dof");
    let f0 = vp.vehicle.nominal_gain();
    let (nu, ny) = f0.shape();
    let st = FullStaticOutputFeedback::new(nu, ny);
    let th = st.theta_from_gain(&f0).unwrap();
    let mut sa = base.clone();
    sa.scaling = Scaling::Custom(st.column_scales(&f0).unwrap());
    let mut ev = Evaluator::new(&vp.plant, &st).unwrap();
    let out = optimize(&mut ev, &th, &sa).unwrap();
    println!(
        "active it {} ev {} gr {} J {:.10} {:?}",
        out.iterations, out.evaluations, out.gradient_evaluations, out.cost, out.termination
    );
    println!("passive totals it {} ev {} gr {}", tot.0, tot.1, tot.2);
}
