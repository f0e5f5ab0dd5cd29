//! Allocations in the optimizer's hot path, counted with a counting global allocator
//! (`allocation-counter`, linked into this test binary only).
//!
//! Measured: about 5 allocations per evaluation (~30 kB), all from nalgebra's `gemm`, whose
//! matrixmultiply backend allocates a packing buffer per call; the evaluator's and the Lyapunov
//! solver's own buffers are reused. The test pins that ceiling (so a regression that allocates
//! per entry or per iteration fails) until the remaining products are written into the
//! workspaces (issue 3).

use structured_h2::Evaluator;
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};

#[test]
fn evaluations_on_the_full_car_allocate_only_gemm_packing_buffers() {
    let car = preset("full-car-8dof").unwrap();
    let plant = build_plant(&car, &PlantSpec::default()).unwrap();
    let ps = passive_structure_default(&plant.vehicle, Symmetry::LeftRight).unwrap();
    let mut ev = Evaluator::new(&plant.plant, &ps.structure).unwrap();
    let mut theta = ps.nominal_theta().unwrap();
    let mut g = vec![0.0; theta.len()];
    // Warm up: the workspaces take their sizes on the first evaluation.
    ev.cost_and_gradient(&theta, &mut g).unwrap();
    let info = allocation_counter::measure(|| {
        for k in 0..10 {
            theta[0] *= 1.0 + 1e-3 * k as f64;
            ev.cost(&theta).unwrap();
            ev.cost_and_gradient(&theta, &mut g).unwrap();
        }
    });
    println!(
        "allocations in 10 cost + 10 cost-and-gradient evaluations: {} ({} bytes)",
        info.count_total, info.bytes_total
    );
    // 20 evaluations (10 cost-only + 10 with gradient at the same θ, which reuse the cost's
    // factorization): at most 6 allocations each, nothing kept.
    assert!(
        info.count_total <= 6 * 20,
        "{} allocations ({} bytes)",
        info.count_total,
        info.bytes_total
    );
    assert_eq!(info.count_current, 0, "memory kept after the evaluations");
}
