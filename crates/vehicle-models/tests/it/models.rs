//! Second-order models of the presets: matrix properties, natural frequencies against closed
//! forms and the paper's ranges, static loads, passive structures.

use approx::relative_eq;
use nalgebra::DMatrix;
use std::f64::consts::PI;
use structured_h2::GainStructure;
use vehicle_models::{
    passive_structure_default, preset, presets, Symmetry, VehicleDescription, GRAVITY, PRESET_NAMES,
};

fn spd(name: &str, m: &DMatrix<f64>) {
    let asym = (m - m.transpose()).amax();
    assert!(asym <= 1e-9 * m.amax(), "{name} not symmetric ({asym})");
    assert!(
        m.clone().cholesky().is_some(),
        "{name} not positive definite"
    );
}

#[test]
fn mass_and_nominal_stiffness_are_spd_for_every_preset() {
    for name in PRESET_NAMES {
        let v = preset(name).unwrap().build().unwrap();
        spd(&format!("{name} M"), &v.m);
        let (k, c) = v.with_nominal_suspension();
        spd(&format!("{name} K"), &k);
        // Damping with the nominal dampers: symmetric positive semidefinite at least.
        assert!((&c - c.transpose()).amax() <= 1e-9 * c.amax());
        assert!(
            c.symmetric_eigenvalues().min() > -1e-9 * c.amax(),
            "{name} C"
        );
        // Designed elements are absent from K: K alone is singular in the body DOFs.
        assert!(
            v.k.clone().cholesky().is_none(),
            "{name}: K without suspension restrains the body"
        );
    }
}

#[test]
fn static_loads_sum_to_total_weight() {
    for name in PRESET_NAMES {
        let d = preset(name).unwrap();
        let loads = d.static_loads().unwrap();
        let total = d.body.mass
            + d.seats.iter().map(|s| s.mass).sum::<f64>()
            + d.corners.iter().map(|c| c.unsprung_mass).sum::<f64>();
        let sum: f64 = loads.iter().sum();
        assert!(
            relative_eq!(sum, GRAVITY * total, max_relative = 1e-9),
            "{name}: {sum} vs {}",
            GRAVITY * total
        );
        assert!(loads.iter().all(|&l| l > 0.0));
    }
}

#[test]
fn static_loads_three_axle_balance_moments() {
    // Indeterminate case: the loads must still balance the pitching moment about the CG.
    let d = preset("three-axle-half").unwrap();
    let loads = d.static_loads().unwrap();
    let moment_loads: f64 = d
        .corners
        .iter()
        .zip(&loads)
        .map(|(c, l)| (l - c.unsprung_mass * GRAVITY) * c.x)
        .sum();
    let moment_weights: f64 = d.seats.iter().map(|s| s.mass * GRAVITY * s.x).sum();
    assert!((moment_loads - moment_weights).abs() < 1e-6 * loads[0]);
}

#[test]
fn quarter_car_natural_frequencies_closed_form() {
    let d = presets::quarter_car();
    let (mb, c) = (d.body.mass, &d.corners[0]);
    let (mw, k, kt) = (c.unsprung_mass, c.spring, c.tyre_stiffness);
    let s = k / mb + (k + kt) / mw;
    let disc = (s * s - 4.0 * k * kt / (mb * mw)).sqrt();
    let want = [
        (0.5 * (s - disc)).sqrt() / (2.0 * PI),
        (0.5 * (s + disc)).sqrt() / (2.0 * PI),
    ];
    let got = d.build().unwrap().natural_frequencies_hz().unwrap();
    assert_eq!(got.len(), 2);
    for (g, w) in got.iter().zip(want) {
        assert!(relative_eq!(*g, w, max_relative = 1e-10), "{g} vs {w}");
    }
}

#[test]
fn full_car_body_heave_and_wheel_hop_ranges() {
    let v = preset("full-car-8dof").unwrap().build().unwrap();
    let (k, _) = v.with_nominal_suspension();
    // Mass-normalized modes: S = L⁻¹ K L⁻ᵀ, M = L Lᵀ (M diagonal here).
    let l = v.m.clone().cholesky().unwrap().l();
    let li = l.try_inverse().unwrap();
    let s = &li * k * li.transpose();
    let eig = ((&s + s.transpose()) * 0.5).symmetric_eigen();
    let f: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|&x| x.sqrt() / (2.0 * PI))
        .collect();
    let heave_mode = (0..f.len())
        .max_by(|&a, &b| {
            eig.eigenvectors[(0, a)]
                .abs()
                .total_cmp(&eig.eigenvectors[(0, b)].abs())
        })
        .unwrap();
    assert!(
        (1.0..=1.5).contains(&f[heave_mode]),
        "body heave {} Hz",
        f[heave_mode]
    );
    let hop = f.iter().filter(|&&x| (10.0..=12.0).contains(&x)).count();
    assert_eq!(hop, 4, "wheel-hop modes in 10-12 Hz: {f:?}");
}

#[test]
fn passive_structure_names_and_nominal_gain() {
    let cases: [(&str, &[&str]); 5] = [
        ("quarter-car", &["k", "c"]),
        ("half-car-pitch", &["kf", "cf", "kr", "cr"]),
        ("half-car-roll", &["k", "c"]),
        ("full-car-8dof", &["kf", "cf", "kr", "cr"]),
        ("three-axle-full", &["kf", "cf", "km", "cm", "kr", "cr"]),
    ];
    for (name, names) in cases {
        let v = preset(name).unwrap().build().unwrap();
        let s = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
        assert_eq!(s.names(), names, "{name}");
        let f = s.structure.gain(&s.nominal_theta().unwrap()).unwrap();
        assert!((&f - v.nominal_gain()).amax() < 1e-9, "{name}");
        let pw = passive_structure_default(&v, Symmetry::PerWheel).unwrap();
        assert_eq!(pw.names().len(), 2 * v.n_channels());
        let f = pw.structure.gain(&pw.nominal_theta().unwrap()).unwrap();
        assert!((&f - v.nominal_gain()).amax() < 1e-9, "{name} per wheel");
    }
    let v = preset("full-car-8dof").unwrap().build().unwrap();
    let pw = passive_structure_default(&v, Symmetry::PerWheel).unwrap();
    assert_eq!(pw.names()[..4], ["kfl", "cfl", "kfr", "cfr"]);
}

#[test]
fn deflection_is_wheel_minus_body_point() {
    // Full car: d_fl = z_fl − (zb + y φ − x θ) with x = 1.125, y = 0.72.
    let v: VehicleDescription = preset("full-car-8dof").unwrap();
    let m = v.build().unwrap();
    let row = m.deflection.row(0);
    let expect = [-1.0, -0.72, 1.125, 1.0, 0.0, 0.0, 0.0, 0.0];
    for (g, w) in row.iter().zip(expect) {
        assert!((g - w).abs() < 1e-12);
    }
    assert_eq!(m.dof_names[..3], ["heave", "roll", "pitch"]);
    // Bu = −Cdᵀ (collocated: u pushes the body up and the wheel down).
    assert!((&m.bu + m.deflection.transpose()).amax() == 0.0);
}
