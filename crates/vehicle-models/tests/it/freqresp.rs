//! The frequency response of vehicle closed loops: `lti_core::freqresp`
//! (one Hessenberg reduction, one Hessenberg solve per frequency) against a dense complex LU
//! of `jωI − A` per frequency (nalgebra, no balancing, no Hessenberg form), to 1e-10
//! relative, from the quarter car to the 40-corner bus of `examples/bus_40_corners.toml`
//! (244 states), with the nominal passive gain and the physical output rows of the reports.

use lti_core::nalgebra::DMatrix;
use lti_core::{freqresp, logspace, Complex64, StateSpace};
use vehicle_models::{build_plant, preset, PlantSpec, VehicleDescription, VehiclePlant};

fn dense(sys: &StateSpace, w: f64) -> DMatrix<Complex64> {
    let n = sys.n_states();
    let c = |v: f64| Complex64::new(v, 0.0);
    let mut m = sys.a().map(|v| c(-v));
    for i in 0..n {
        m[(i, i)] += Complex64::new(0.0, w);
    }
    let x = m.lu().solve(&sys.b().map(c)).unwrap();
    sys.c().map(c) * x + sys.d().map(c)
}

/// The nominal closed loop from the road noise to every physical output.
fn closed_loop(plant: &VehiclePlant) -> StateSpace {
    let all: Vec<usize> = (0..plant.physical.len()).collect();
    plant
        .physical_closed_loop(&plant.vehicle.nominal_gain(), &all)
        .unwrap()
}

fn check(name: &str, plant: &VehiclePlant) -> usize {
    let sys = closed_loop(plant);
    // 0.01-1000 Hz, through the wheel-hop and delay resonances.
    let omegas: Vec<f64> = logspace(-2.0, 3.0, 60)
        .iter()
        .map(|f| 2.0 * std::f64::consts::PI * f)
        .collect();
    let h = freqresp(&sys, &omegas).unwrap();
    for (hw, &w) in h.iter().zip(&omegas) {
        let r = dense(&sys, w);
        let e = (hw - &r).norm() / r.norm();
        assert!(e < 1e-10, "{name} at ω = {w}: relative difference {e:e}");
    }
    sys.n_states()
}

#[test]
fn hessenberg_freqresp_matches_dense_lu_on_vehicles() {
    for p in [
        "quarter-car",
        "half-car-pitch",
        "full-car-8dof",
        "three-axle-full",
    ] {
        let plant = build_plant(&preset(p).unwrap(), &PlantSpec::default()).unwrap();
        check(p, &plant);
    }
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/bus_40_corners_vehicle.toml"),
    )
    .unwrap();
    let bus = VehicleDescription::from_toml_str(&text).unwrap();
    let plant = build_plant(&bus, &PlantSpec::default()).unwrap();
    let n = check("bus", &plant);
    assert_eq!(n, 244, "the bus's closed loop");
}
