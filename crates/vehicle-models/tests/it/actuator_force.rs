//! The channel forces `actuator_force[<channel>]` as physical outputs, the weight `ρ` on them
//! ([`CostWeights::actuator_force`]), and the absolute velocity measurements
//! ([`PlantSpec::absolute_velocities`]) with the skyhook/groundhook structures on them:
//!
//! - every channel's force is a physical output (`Cp` row 0, `Dp` row `e_i`), in `z` only
//!   with `ρ > 0`, and then `D12` has full column rank (`σ_min(D12) = ρ`);
//! - `J(ρ) = J(0) + ρ² Σ RMS(u_i)²` with the RMS values computed independently as the H2 norm
//!   of the closed loop from `w` to `u = Φ (C2 x + D21 w)`;
//! - on the quarter car the force is the body's inertia force `m_b z̈_b` (Newton), RMS from the
//!   closed-loop Gramian;
//! - the default plants keep their measurements; `vbody <c>` is the body point's absolute
//!   velocity `ż_b + y φ̇ − x θ̇`, `vwheel <c>` the wheel's.

use nalgebra::DMatrix;
use structured_h2::{GainStructure, Transform};
use vehicle_models::{
    build_plant, closed_loop_gramian, hook_structure, preset, report, CostWeights, HookDampers,
    PlantSpec, Symmetry, VehiclePlant,
};

fn plant_with(name: &str, rho: f64, absolute_velocities: bool) -> VehiclePlant {
    let spec = PlantSpec {
        weights: CostWeights {
            actuator_force: rho,
            ..CostWeights::paper()
        },
        absolute_velocities,
        ..PlantSpec::default()
    };
    build_plant(&preset(name).unwrap(), &spec).unwrap()
}

/// The closed loop from `w` to the forces `u = Φ (C2 x + D21 w)` (rows `rows` of `u`).
fn force_loop(p: &VehiclePlant, f: &DMatrix<f64>, rows: &[usize]) -> lti_core::StateSpace {
    let g = &p.plant;
    let phi = p.effective_gain(f).unwrap();
    let a = &g.a + &g.b2 * &phi * &g.c2;
    let b = &g.b1 + &g.b2 * &phi * &g.d21;
    let c_all = &phi * &g.c2;
    let d_all = &phi * &g.d21;
    let c = DMatrix::from_fn(rows.len(), c_all.ncols(), |i, j| c_all[(rows[i], j)]);
    let d = DMatrix::from_fn(rows.len(), d_all.ncols(), |i, j| d_all[(rows[i], j)]);
    lti_core::StateSpace::new(a, b, c, d).unwrap()
}

#[test]
fn every_channel_force_is_a_physical_output_and_in_z_only_with_a_weight() {
    let p0 = plant_with("full-car-8dof", 0.0, false);
    let names = ["fl", "fr", "rl", "rr"];
    for (i, c) in names.iter().enumerate() {
        let k = p0.physical_index(&format!("actuator_force[{c}]")).unwrap();
        let o = &p0.physical[k];
        assert_eq!(o.kind, vehicle_models::OutputKind::ActuatorForce(i));
        assert_eq!((o.unit, o.weight), ("N", 0.0));
        assert_eq!(p0.cp.row(k).amax(), 0.0);
        for j in 0..4 {
            assert_eq!(p0.dp[(k, j)], if i == j { 1.0 } else { 0.0 });
        }
    }
    // The paper's cost: 12 rows, D12 = 0, the forces not among them.
    assert_eq!(p0.plant.n_costs(), 12);
    assert!(p0.plant.d12.iter().all(|&v| v == 0.0));
    assert!(!p0
        .cost_names
        .iter()
        .any(|n| n.starts_with("actuator_force")));
    // The Table 3 rows do not list them.
    let r = report(&p0, &p0.vehicle.nominal_gain()).unwrap();
    assert!(r.rows.iter().all(|row| !row.key.contains("actuator")));
    assert_eq!(r.rows.len(), 9);
    assert!(r.rms("actuator_force[rr]").unwrap() > 0.0);

    let rho = 2.5e-3;
    let p = plant_with("full-car-8dof", rho, false);
    assert_eq!(p.plant.n_costs(), 16);
    assert_eq!(
        &p.cost_names[12..],
        names.map(|c| format!("actuator_force[{c}]"))
    );
    let sv = p.plant.d12.clone().singular_values();
    let smin = sv.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    assert!(
        (smin - rho).abs() <= 1e-12 * rho,
        "σ_min(D12) = {smin}, ρ = {rho}"
    );
    assert!(p.spec.weights.validate().is_ok());
    // Serde: the key `actuator_force`, absent (0) by default and not written when 0.
    let w: CostWeights = toml::from_str("actuator_force = 1e-4").unwrap();
    assert_eq!(w.actuator_force, 1e-4);
    assert_eq!(w.tyre_force, CostWeights::paper().tyre_force);
    let text = toml::to_string(&CostWeights::paper()).unwrap();
    assert!(!text.contains("actuator_force"), "{text}");
    let bad = CostWeights {
        actuator_force: -1.0,
        ..CostWeights::paper()
    };
    assert!(bad.validate().is_err());
}

#[test]
fn the_cost_adds_rho_squared_times_the_force_variances() {
    let rho = 1e-3;
    let p0 = plant_with("full-car-8dof", 0.0, false);
    let p = plant_with("full-car-8dof", rho, false);
    // The nominal passive design, and a perturbed one.
    let f0 = p0.vehicle.nominal_gain();
    let mut f1 = f0.clone();
    for i in 0..4 {
        f1[(i, 2 * i)] *= 0.7;
        f1[(i, 2 * i + 1)] *= 1.6;
    }
    for f in [&f0, &f1] {
        let (r0, r) = (report(&p0, f).unwrap(), report(&p, f).unwrap());
        let all = force_loop(&p0, f, &[0, 1, 2, 3]);
        let var = lti_core::h2_norm_squared(&all).unwrap();
        let want = r0.cost + rho * rho * var;
        assert!(
            (r.cost - want).abs() <= 1e-9 * want,
            "J(ρ) = {}, J(0) + ρ² Σ RMS² = {want}",
            r.cost
        );
        // Each force's RMS is the H2 norm of its own loop, the same with and without ρ.
        for (i, c) in ["fl", "fr", "rl", "rr"].iter().enumerate() {
            let name = format!("actuator_force[{c}]");
            let h = lti_core::h2_norm_squared(&force_loop(&p0, f, &[i]))
                .unwrap()
                .sqrt();
            let rms = r0.rms(&name).unwrap();
            assert!((rms - h).abs() <= 1e-9 * h, "{name}: {rms} vs {h}");
            let with_rho = r.rms(&name).unwrap();
            assert!(
                (rms - with_rho).abs() <= 1e-12 * rms,
                "{name}: {rms} vs {with_rho}"
            );
        }
        // The Table 3 rows other than the total do not move.
        assert_eq!(r0.rows.len(), r.rows.len());
        for (a, b) in r0.rows.iter().zip(&r.rows).skip(1) {
            assert_eq!(a.key, b.key);
            assert!(
                (a.value - b.value).abs() <= 1e-12 * a.value.abs(),
                "{}",
                a.key
            );
        }
        println!(
            "ρ = {rho:e}: J(0) = {:.6}, J(ρ) = {:.6}, Σ RMS(u)² = {var:.6e} N²",
            r0.cost, r.cost
        );
    }
}

/// On the quarter car the suspension force is the only force on the body: `u = m_b z̈_b`.
#[test]
fn on_the_quarter_car_the_force_is_the_body_inertia_force() {
    let p = plant_with("quarter-car", 0.0, false);
    let f = p.vehicle.nominal_gain();
    let r = report(&p, &f).unwrap();
    let rms = r.rms("actuator_force[w]").unwrap();
    let h = p.vehicle.heave_dof.unwrap();
    let nq = p.vehicle.n_dof();
    let mb = p.vehicle.m[(h, h)];
    let cl = p.plant.close_static(&f).unwrap();
    // z̈_b: the closed loop's row of the heave velocity state.
    let row = cl.a().row(nq + h).into_owned();
    let l = closed_loop_gramian(&p, &f).unwrap();
    let acc = (&row * &l * row.transpose())[(0, 0)].sqrt();
    assert!(
        (rms - mb * acc).abs() <= 1e-8 * rms,
        "RMS u = {rms} N, m_b RMS z̈_b = {} N",
        mb * acc
    );
    println!("quarter car, nominal: RMS suspension force {rms:.4} N = m_b RMS(z̈_b)");
}

#[test]
fn absolute_velocities_follow_the_default_measurements() {
    let p0 = plant_with("full-car-8dof", 0.0, false);
    assert_eq!(p0.plant.n_measurements(), 8);
    assert_eq!(p0.absolute_velocity_measurements(0), None);
    let p = plant_with("full-car-8dof", 0.0, true);
    assert_eq!(p.plant.n_measurements(), 16);
    assert_eq!(&p.measurement_names[..8], &p0.measurement_names[..]);
    assert_eq!(p.plant.c2.rows(0, 8), p0.plant.c2);
    assert_eq!(
        &p.measurement_names[8..10],
        ["vbody fl".to_string(), "vwheel fl".to_string()]
    );
    // Same dynamics and cost.
    assert_eq!((&p.plant.a, &p.plant.c1), (&p0.plant.a, &p0.plant.c1));
    let desc = preset("full-car-8dof").unwrap();
    let v = &p.vehicle;
    let nq = v.n_dof();
    let (h, r, q) = (
        v.heave_dof.unwrap(),
        v.roll_dof.unwrap(),
        v.pitch_dof.unwrap(),
    );
    for (i, corner) in desc.corners.iter().enumerate() {
        let (b, w) = p.absolute_velocity_measurements(i).unwrap();
        assert_eq!(p.measurement_names[b], format!("vbody {}", corner.name));
        // ż_b + y φ̇ − x θ̇ (docs/model.md).
        let mut want = DMatrix::zeros(1, p.plant.n_states());
        want[(0, nq + h)] = 1.0;
        want[(0, nq + r)] = corner.y;
        want[(0, nq + q)] = -corner.x;
        let got = p.plant.c2.rows(b, 1);
        assert!((got - &want).amax() <= 1e-12, "vbody {}", corner.name);
        let wheel = v.contacts[v.channels[i].contact.unwrap()].wheel_dof;
        assert_eq!(p.plant.c2[(w, nq + wheel)], 1.0);
        assert_eq!(p.plant.c2.row(w).iter().filter(|&&x| x != 0.0).count(), 1);
    }
    assert!(p.plant.d21.rows(8, 8).iter().all(|&x| x == 0.0));
    assert!(p.plant.d22.rows(8, 8).iter().all(|&x| x == 0.0));
    // Not written when false: a serialized default spec has no such key.
    let text = serde_json::to_string(&PlantSpec::default()).unwrap();
    assert!(!text.contains("absolute_velocities"));
}

#[test]
fn hook_structures_name_their_dampers_and_drive_the_velocity_columns() {
    let p = plant_with("full-car-8dof", 0.0, true);
    let sky = HookDampers {
        sky: true,
        ground: false,
    };
    let both = HookDampers {
        sky: true,
        ground: true,
    };
    let s = hook_structure(&p, Symmetry::LeftRight, sky, Transform::Square).unwrap();
    assert_eq!(s.names(), ["kf", "cf", "cskyf", "kr", "cr", "cskyr"]);
    let s2 = hook_structure(&p, Symmetry::LeftRight, both, Transform::Square).unwrap();
    assert_eq!(
        s2.names(),
        ["kf", "cf", "cskyf", "cgndf", "kr", "cr", "cskyr", "cgndr"]
    );
    let cf = p.vehicle.channels[0].nominal_damping;
    assert!((s.nominal_values[2] - 0.1 * cf).abs() <= 1e-12 * cf);
    let values = [20000.0, 1500.0, 700.0, 300.0, 19000.0, 1400.0, 600.0, 200.0];
    let f = s2
        .structure
        .gain(&s2.structure.theta_from_values(&values).unwrap())
        .unwrap();
    for i in 0..4 {
        let (b, w) = p.absolute_velocity_measurements(i).unwrap();
        let (sky, gnd) = if i < 2 {
            (700.0, 300.0)
        } else {
            (600.0, 200.0)
        };
        assert!((f[(i, b)] + sky).abs() <= 1e-12 * sky, "{}", f[(i, b)]);
        assert!((f[(i, w)] - gnd).abs() <= 1e-12 * gnd, "{}", f[(i, w)]);
    }
    // A plant without the measurements, or no damper asked for, is an error.
    let p0 = plant_with("full-car-8dof", 0.0, false);
    let e = hook_structure(&p0, Symmetry::LeftRight, sky, Transform::Square).unwrap_err();
    assert!(e.to_string().contains("absolute_velocities"), "{e}");
    let none = HookDampers::default();
    assert!(hook_structure(&p, Symmetry::LeftRight, none, Transform::Square).is_err());
}
