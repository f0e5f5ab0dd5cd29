//! Allocations in the optimizer's hot path, counted with a counting global allocator
//! (`allocation-counter`, linked into this test binary only; it counts per thread).
//!
//! After a warm-up evaluation (the Schur factorization object and the workspaces take their
//! sizes), every cost and cost+gradient evaluation allocates nothing: the products run through
//! `lti_core::kernels` into the evaluator's and the Lyapunov solver's preallocated buffers
//! (nalgebra's `gemm` would allocate matrixmultiply packing buffers, about 5 per evaluation).
//! Checked for the paper's full car with the 4-parameter passive structure and the 32-parameter
//! full static output feedback, evaluation by evaluation, and inside a whole BFGS run (through
//! an [`Objective`] wrapper, so that what is counted is exactly what the optimizer calls).

use allocation_counter::AllocationInfo;
use structured_h2::{bfgs, Evaluator, FullStaticOutputFeedback, Objective, Settings};
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};
use vehicle_models::{PassiveStructure, VehiclePlant};

fn full_car() -> (VehiclePlant, PassiveStructure) {
    let car = preset("full-car-8dof").unwrap();
    let plant = build_plant(&car, &PlantSpec::default()).unwrap();
    let ps = passive_structure_default(&plant.vehicle, Symmetry::LeftRight).unwrap();
    (plant, ps)
}

#[derive(Clone, Copy, Debug)]
enum Mode {
    /// Cost only at a new θ each time (line-search trial points).
    Cost,
    /// Cost and gradient at a new θ each time.
    CostAndGradient,
    /// Cost, then the gradient at the same θ (reuses the factorization and `L`).
    CostThenGradient,
}

/// Allocations of 10 evaluations in `mode` at distinct θ near `theta0`, after one warm-up.
fn steady_state(ev: &mut Evaluator<'_>, theta0: &[f64], mode: Mode) -> AllocationInfo {
    let mut theta = theta0.to_vec();
    let mut g = vec![0.0; theta.len()];
    assert!(ev.cost_and_gradient(&theta, &mut g).unwrap().is_finite());
    let before = ev.evaluations();
    let info = allocation_counter::measure(|| {
        for k in 1..=10 {
            theta[0] = theta0[0] * (1.0 + 1e-4 * k as f64);
            let j = match mode {
                Mode::Cost => ev.cost(&theta).unwrap(),
                Mode::CostAndGradient => ev.cost_and_gradient(&theta, &mut g).unwrap(),
                Mode::CostThenGradient => {
                    ev.cost(&theta).unwrap();
                    ev.cost_and_gradient(&theta, &mut g).unwrap()
                }
            };
            assert!(j.is_finite());
        }
    });
    // Every θ was new: ten factorizations really ran (the same-θ cache did not hide the work).
    assert_eq!(ev.evaluations() - before, 10, "{mode:?}");
    assert!(g.iter().any(|&v| v != 0.0), "gradient computed");
    info
}

fn assert_no_allocations(what: &str, ev: &mut Evaluator<'_>, theta0: &[f64]) {
    for mode in [Mode::Cost, Mode::CostAndGradient, Mode::CostThenGradient] {
        let info = steady_state(ev, theta0, mode);
        println!(
            "{what}, {mode:?}: {} allocations ({} bytes) in 10 evaluations",
            info.count_total, info.bytes_total
        );
        assert_eq!(
            info.count_total, 0,
            "{what}, {mode:?}: {} allocations ({} bytes) in 10 evaluations",
            info.count_total, info.bytes_total
        );
    }
}

#[test]
fn passive_full_car_evaluations_allocate_nothing() {
    let (plant, ps) = full_car();
    let mut ev = Evaluator::new(&plant.plant, &ps.structure).unwrap();
    let theta = ps.nominal_theta().unwrap();
    assert_eq!(theta.len(), 4);
    assert_no_allocations("passive (4 parameters)", &mut ev, &theta);
}

#[test]
fn active_full_sof_evaluations_allocate_nothing() {
    let (plant, _) = full_car();
    let f0 = plant.vehicle.nominal_gain();
    let (nu, ny) = f0.shape();
    let s = FullStaticOutputFeedback::new(nu, ny);
    let theta = s.theta_from_gain(&f0).unwrap();
    assert_eq!(theta.len(), 32);
    let mut ev = Evaluator::new(&plant.plant, &s).unwrap();
    assert_no_allocations("active full SOF (32 parameters)", &mut ev, &theta);
}

/// Passes every call to an [`Evaluator`] and counts the allocations made inside the calls.
struct Counting<'a> {
    inner: Evaluator<'a>,
    calls: usize,
    /// Allocations inside all calls but the first (the warm-up that sizes the workspaces).
    after_first: u64,
}

impl Counting<'_> {
    fn count<T>(&mut self, f: impl FnOnce(&mut Evaluator<'_>) -> T) -> T {
        let mut out = None;
        let info = allocation_counter::measure(|| out = Some(f(&mut self.inner)));
        if self.calls > 0 {
            self.after_first += info.count_total;
        }
        self.calls += 1;
        out.expect("called")
    }
}

impl Objective for Counting<'_> {
    fn n_params(&self) -> usize {
        self.inner.gain_structure().n_params()
    }
    fn cost(&mut self, theta: &[f64]) -> structured_h2::Result<f64> {
        self.count(|ev| ev.cost(theta))
    }
    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> structured_h2::Result<f64> {
        self.count(|ev| ev.cost_and_gradient(theta, grad))
    }
}

#[test]
fn the_optimizer_calls_the_allocation_free_path() {
    let (plant, ps) = full_car();
    let mut obj = Counting {
        inner: Evaluator::new(&plant.plant, &ps.structure).unwrap(),
        calls: 0,
        after_first: 0,
    };
    let theta = ps.nominal_theta().unwrap();
    let out = bfgs(&mut obj, &theta, &Settings::default(), &mut |_| {}).unwrap();
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    assert!(obj.calls > 10, "{} objective calls", obj.calls);
    assert_eq!(
        obj.after_first, 0,
        "{} allocations inside {} objective calls",
        obj.after_first, obj.calls
    );
}
