//! The paper's acceptance test: Table 3 (nominal and optimal passive columns) and the H2 norm
//! of the Table 2 car at 30 m/s on a class B road, against the values printed in Zuo & Nayfeh
//! (2003) (external reference, `test_support::paper`), with the conventions of
//! `docs/model.md`.

use approx::relative_eq;
use nalgebra::DMatrix;
use test_support::paper::{self, Column, EQ39, TABLE2_NOMINAL, TABLE3};
use vehicle_models::{
    build_plant, passive_structure_default, preset, report, PlantSpec, Report, RoadSpec, Symmetry,
    VehiclePlant,
};

fn plant(pade: usize) -> VehiclePlant {
    let car = preset("full-car-8dof").unwrap();
    let spec = PlantSpec {
        road: RoadSpec {
            pade_order: pade,
            ..RoadSpec::paper()
        },
        ..PlantSpec::default()
    };
    build_plant(&car, &spec).unwrap()
}

fn gain(p: &VehiclePlant, [kf, cf, kr, cr]: [f64; 4]) -> DMatrix<f64> {
    let s = passive_structure_default(&p.vehicle, Symmetry::LeftRight).unwrap();
    assert_eq!(s.names(), ["kf", "cf", "kr", "cr"]);
    let theta = s.structure.theta_from_values(&[kf, cf, kr, cr]).unwrap();
    use structured_h2::GainStructure;
    s.structure.gain(&theta).unwrap()
}

/// Every Table 3 row of `r` against the paper's `column`, to its printed digits (0.1 %).
fn check(r: &Report, column: Column) {
    for row in &TABLE3 {
        let (key, want) = (row.key, row.value(column));
        let got = r.row(key).unwrap_or_else(|| panic!("missing row {key}"));
        println!("{key:>22}: {got:.5} paper {want}");
        assert!(
            relative_eq!(got, want, max_relative = 1e-3),
            "{key}: got {got}, paper {want}"
        );
    }
}

#[test]
fn table3_nominal_and_eq39() {
    let p = plant(4);
    assert_eq!(p.plant.n_states(), 28);
    // (a) nominal design, Table 2.
    let f_nom = p.vehicle.nominal_gain();
    assert!((&f_nom - gain(&p, paper::values(&TABLE2_NOMINAL))).amax() < 1e-9);
    let r = report(&p, &f_nom).unwrap();
    check(&r, Column::Nominal);
    // (b) eq. (39).
    let r = report(&p, &gain(&p, paper::values(&EQ39))).unwrap();
    check(&r, Column::Passive);
}

#[test]
fn static_loads_table2() {
    let p = plant(4);
    let loads: Vec<f64> = p.vehicle.contacts.iter().map(|c| c.static_load).collect();
    for (l, want) in loads.iter().zip([4451.9, 4451.9, 3368.0, 3368.0]) {
        assert!((l - want).abs() < 0.05, "{l} vs {want}");
    }
}

/// The spec's sensitivity check: nominal H2 norm for Padé orders 2/4/6/8.
#[test]
fn pade_order_sensitivity() {
    // Padé 4 is the paper's plant: Table 3's nominal H2 norm; the others are the spec's values.
    let nominal = paper::table3("h2_norm").nominal;
    for (n, want) in [(2, 7.1237), (4, nominal), (6, 7.1451), (8, 7.1451)] {
        let p = plant(n);
        assert_eq!(p.plant.n_states(), 20 + 2 * n);
        let h2 = vehicle_models::closed_loop_h2(&p, &p.vehicle.nominal_gain()).unwrap();
        assert!((h2 - want).abs() < 1.5e-4, "Padé {n}: {h2} vs {want}");
    }
}

/// Eq. (39) is (to the paper's rounding) a stationary point of our J: the relative sensitivities
/// `x_i ∂J/∂x_i / J` (central differences) are below 1e-3, while at the nominal design they are
/// not. This checks the cost conventions (weights, units) against the paper's optimum.
#[test]
fn eq39_is_stationary() {
    let p = plant(4);
    let j = |x: &[f64; 4]| {
        let f = gain(&p, *x);
        vehicle_models::closed_loop_h2(&p, &f).unwrap().powi(2)
    };
    let rel_grad = |x: [f64; 4]| -> f64 {
        let j0 = j(&x);
        (0..4)
            .map(|i| {
                let h = 1e-3 * x[i];
                let (mut a, mut b) = (x, x);
                a[i] += h;
                b[i] -= h;
                ((j(&a) - j(&b)) / (2.0 * h) * x[i] / j0).abs()
            })
            .fold(0.0, f64::max)
    };
    let g39 = rel_grad(paper::values(&EQ39));
    let gnom = rel_grad(paper::values(&TABLE2_NOMINAL));
    assert!(g39 < 1e-3, "eq. 39 relative gradient {g39}");
    assert!(gnom > 1e-2, "nominal relative gradient {gnom}");
}

/// The seam with `structured-h2`: optimizing the passive structure of the Table 2 plant from
/// the nominal design reaches eq. (39) (within 0.2 %) and the optimal-passive H2 norm (6.652).
#[test]
fn optimizer_reaches_eq39() {
    let p = plant(4);
    let s = p.passive_structure(Symmetry::LeftRight).unwrap();
    let mut ev = structured_h2::Evaluator::new(&p.plant, &s.structure).unwrap();
    let out = structured_h2::optimize(
        &mut ev,
        &s.nominal_theta().unwrap(),
        &structured_h2::Settings::default(),
    )
    .unwrap();
    let values = s.structure.values(&out.theta);
    for (got, want) in values.iter().zip(paper::values(&EQ39)) {
        assert!(relative_eq!(*got, want, max_relative = 2e-3), "{values:?}");
    }
    let h2 = paper::table3("h2_norm").passive;
    assert!(relative_eq!(out.cost.sqrt(), h2, max_relative = 1e-3));
}
