//! Plant assembly (eq. 14): dimensions, an independent hand-assembled quarter car (with and
//! without tyre damping, the latter through the paper's state shift of eqs. 2-3), the
//! roll-plane decoupling check, the Padé realization against its closed-form transfer function.

use approx::relative_eq;
use lti_core::{h2_norm, RealSchur, StateSpace};
use nalgebra::{dmatrix, DMatrix};
use num_complex::Complex64;
use proptest::prelude::*;
use std::f64::consts::PI;
use test_support::cases::proptest_cases;
use vehicle_models::{
    build_plant, closed_loop_h2, preset, presets, report, CostWeights, PlantSpec, RoadSpec,
    VehicleDescription,
};

#[test]
fn full_car_dimensions_28_states() {
    let p = build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap();
    assert_eq!(p.plant.n_states(), 28);
    assert_eq!(p.state_names.len(), 28);
    assert_eq!(p.plant.n_measurements(), 8);
    assert_eq!(p.plant.n_costs(), 12);
    assert_eq!(p.plant.n_controls(), 4);
    assert_eq!(p.plant.n_disturbances(), 2);
    assert_eq!(p.disturbance_names, ["road left", "road right"]);
    assert_eq!(p.control_names, ["fl", "fr", "rl", "rr"]);
    assert_eq!(p.measurement_names[..2], ["d fl", "ddot fl"]);
    assert_eq!(
        p.cost_names,
        [
            "seat_acceleration[driver]",
            "heave_velocity",
            "roll_rate",
            "pitch_rate",
            "deflection[fl]",
            "deflection[fr]",
            "deflection[rl]",
            "deflection[rr]",
            "tyre_force[fl]",
            "tyre_force[fr]",
            "tyre_force[rl]",
            "tyre_force[rr]"
        ]
    );
    for m in [&p.plant.d11, &p.plant.d12, &p.plant.d21, &p.plant.d22] {
        assert!(m.iter().all(|&v| v == 0.0));
    }
    // The 12 cost outputs and the 4 channel forces (`actuator_force[..]`, not in `z`).
    assert_eq!(p.cp.nrows(), 16);
}

#[test]
fn zero_weight_drops_cost_row_but_keeps_physical_output() {
    let spec = PlantSpec {
        weights: CostWeights {
            pitch_rate: 0.0,
            ..CostWeights::paper()
        },
        ..PlantSpec::default()
    };
    let p = build_plant(&preset("full-car-7dof").unwrap(), &spec).unwrap();
    assert_eq!(p.plant.n_costs(), 11);
    assert!(!p.cost_names.iter().any(|n| n == "pitch_rate"));
    assert!(p.physical_index("pitch_rate").is_some());
    // 7-DOF: no seat, the comfort point is the body centre of mass.
    assert_eq!(p.cost_names[0], "seat_acceleration[body]");
    assert_eq!(p.plant.n_states(), 14 + 2 + 8 + 2);
}

#[test]
fn three_axle_dimensions_and_nominal_stability() {
    for (name, n, ny) in [
        ("three-axle-half", 12 + 1 + 8 + 2, 6),
        ("three-axle-full", 20 + 2 + 16 + 2, 12),
    ] {
        let p = build_plant(&preset(name).unwrap(), &PlantSpec::default()).unwrap();
        assert_eq!(p.plant.n_states(), n, "{name}");
        assert_eq!(p.plant.n_measurements(), ny, "{name}");
        let cl = p.plant.close_static(&p.vehicle.nominal_gain()).unwrap();
        assert!(RealSchur::new(cl.a()).unwrap().is_stable(), "{name}");
    }
}

/// Quarter car assembled by hand: passive k, c present, states
/// `[zb, zw, vb, vw − (ct/mw) q0, q0, iso1, iso2]` (eqs. 2-3 with the road filter appended),
/// z = [e1 ISO(body accel), e2 vb, e5 d, e9 kt (q0 − zw)].
fn hand_quarter_car(
    mb: f64,
    mw: f64,
    k: f64,
    c: f64,
    kt: f64,
    ct: f64,
    road: &RoadSpec,
    e: &CostWeights,
) -> StateSpace {
    let w0 = 2.0 * PI * road.speed * road.cutoff;
    let g = (2.0 * PI * road.gr * road.speed).sqrt();
    let s = ct / mw; // żw = vw' + s q0
                     // Body acceleration row over the 5 mechanical+road states.
                     // mb z̈b = k (zw − zb) + c (żw − żb) = k(zw−zb) + c(vw' + s q0 − vb)
    let acc = [-k / mb, k / mb, -c / mb, c / mb, c * s / mb];
    // mw v̇w' = −k(zw − zb) − c(żw − żb) + kt(q0 − zw) − ct żw
    let cw = c + ct;
    let wrow = [
        k / mw,
        -(k + kt) / mw,
        c / mw,
        -cw / mw,
        (-cw * s + kt) / mw,
    ];
    let mut a = DMatrix::zeros(7, 7);
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    a[(1, 4)] = s;
    for j in 0..5 {
        a[(2, j)] = acc[j];
        a[(3, j)] = wrow[j];
        a[(6, j)] = acc[j]; // ISO filter input
    }
    a[(4, 4)] = -w0;
    a[(5, 6)] = 1.0;
    a[(6, 5)] = -1200.0;
    a[(6, 6)] = -50.0;
    let mut b = DMatrix::zeros(7, 1);
    b[(4, 0)] = g;
    let cm = DMatrix::from_row_slice(
        4,
        7,
        &[
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            500.0 * e.seat_acceleration,
            50.0 * e.seat_acceleration,
            0.0,
            0.0,
            e.heave_velocity,
            0.0,
            0.0,
            0.0,
            0.0,
            -e.deflection,
            e.deflection,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            -kt * e.tyre_force,
            0.0,
            0.0,
            kt * e.tyre_force,
            0.0,
            0.0,
        ],
    );
    StateSpace::strictly_proper(a, b, cm).unwrap()
}

fn quarter(mb: f64, mw: f64, k: f64, c: f64, kt: f64, ct: f64) -> VehicleDescription {
    let mut d = presets::quarter_car();
    d.body.mass = mb;
    let w = &mut d.corners[0];
    (
        w.unsprung_mass,
        w.spring,
        w.damper,
        w.tyre_stiffness,
        w.tyre_damping,
    ) = (mw, k, c, kt, ct);
    d
}

#[test]
fn quarter_car_h2_matches_hand_assembly() {
    let spec = PlantSpec::default();
    let d = presets::quarter_car();
    let w = &d.corners[0];
    let hand = hand_quarter_car(
        d.body.mass,
        w.unsprung_mass,
        w.spring,
        w.damper,
        w.tyre_stiffness,
        0.0,
        &spec.road,
        &spec.weights,
    );
    let p = build_plant(&d, &spec).unwrap();
    assert_eq!(p.plant.n_states(), 7);
    let got = closed_loop_h2(&p, &p.vehicle.nominal_gain()).unwrap();
    let want = h2_norm(&hand).unwrap();
    assert!(
        relative_eq!(got, want, max_relative = 1e-9),
        "{got} vs {want}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases(24)))]
    /// Random quarter cars with tyre damping: the augmented-road-state realization equals the
    /// paper's shifted-state realization (eqs. 2-3) in H2 norm.
    #[test]
    fn quarter_car_with_tyre_damping_matches_eq3(
        mb in 150.0..600.0f64, mw in 20.0..80.0f64, k in 8e3..4e4f64, c in 500.0..4000.0f64,
        kt in 1e5..3e5f64, ct in 0.0..800.0f64, v in 5.0..40.0f64,
    ) {
        let road = RoadSpec { speed: v, ..RoadSpec::paper() };
        let spec = PlantSpec { road: road.clone(), ..PlantSpec::default() };
        let hand = hand_quarter_car(mb, mw, k, c, kt, ct, &road, &spec.weights);
        let p = build_plant(&quarter(mb, mw, k, c, kt, ct), &spec).unwrap();
        let got = closed_loop_h2(&p, &p.vehicle.nominal_gain()).unwrap();
        let want = h2_norm(&hand).unwrap();
        prop_assert!(relative_eq!(got, want, max_relative = 1e-8), "{} vs {}", got, want);
    }
}

/// Decoupling: the roll-plane half car driven by the same noise on both tracks (B1 columns
/// summed) heaves exactly like the quarter car with half its body mass; driven antisymmetrically
/// it does not heave at all.
#[test]
fn roll_plane_symmetric_input_equals_quarter_car_heave() {
    let spec = PlantSpec::default();
    let half = build_plant(&preset("half-car-roll").unwrap(), &spec).unwrap();
    let mut qd = presets::quarter_car();
    qd.body.mass = half.vehicle.m[(0, 0)] / 2.0;
    let quarter = build_plant(&qd, &spec).unwrap();
    let cl = half
        .plant
        .close_static(&half.vehicle.nominal_gain())
        .unwrap();
    let row = |name: &str| {
        let i = half.physical_index(name).unwrap();
        half.cp.rows(i, 1).into_owned()
    };
    for (b, expect_zero) in [(dmatrix![1.0; 1.0], false), (dmatrix![1.0; -1.0], true)] {
        let sys = StateSpace::strictly_proper(cl.a().clone(), cl.b() * &b, row("heave_velocity"))
            .unwrap();
        let h = h2_norm(&sys).unwrap();
        let q = report(&quarter, &quarter.vehicle.nominal_gain())
            .unwrap()
            .rms("heave_velocity")
            .unwrap();
        if expect_zero {
            // √(rounding): the variance is ~1e-16 relative, its square root ~1e-8.
            assert!(h < 1e-6 * q, "antisymmetric heave {h}");
        } else {
            assert!(relative_eq!(h, q, max_relative = 1e-9), "{h} vs {q}");
        }
    }
}

fn pade_formula(n: usize, t: f64, w: f64) -> Complex64 {
    // den(x) = Σ c_k x^k, H = den(−x)/den(x), x = jωT.
    let mut c = vec![1.0f64; n + 1];
    for k in 1..=n {
        c[k] = c[k - 1] * ((n - k + 1) as f64) / (((2 * n - k + 1) * k) as f64);
    }
    let x = Complex64::new(0.0, w * t);
    let ev = |x: Complex64| {
        c.iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |p, &ck| p * x + ck)
    };
    ev(-x) / ev(x)
}

fn freq(sys: &StateSpace, w: f64) -> Complex64 {
    let n = sys.n_states();
    let m = DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j {
            Complex64::new(0.0, w)
        } else {
            Complex64::new(0.0, 0.0)
        };
        d - sys.a()[(i, j)]
    });
    let b = sys.b().map(|v| Complex64::new(v, 0.0));
    let x = m.lu().solve(&b).unwrap();
    let c = sys.c().map(|v| Complex64::new(v, 0.0));
    (c * x)[(0, 0)] + sys.d()[(0, 0)]
}

#[test]
fn pade_realization_used_by_the_plant_matches_closed_form() {
    let t = 2.636 / 30.0;
    for n in 1..=10 {
        let sys = shaping_filters::pade_delay(n, t).unwrap();
        assert_eq!(sys.n_states(), n);
        assert!(RealSchur::new(sys.a()).unwrap().is_stable());
        for w in [0.1, 3.0, 20.0, 80.0, 400.0] {
            let (g, h) = (freq(&sys, w), pade_formula(n, t, w));
            assert!((g - h).norm() < 1e-9, "N={n} w={w}: {g} vs {h}");
        }
    }
}

#[test]
fn unstable_loop_is_an_error_or_infinite_never_nan() {
    let p = build_plant(&presets::quarter_car(), &PlantSpec::default()).unwrap();
    let f = dmatrix![-30000.0, 1000.0];
    assert!(matches!(
        report(&p, &f),
        Err(vehicle_models::VehicleError::Unstable { .. })
    ));
    assert_eq!(closed_loop_h2(&p, &f).unwrap(), f64::INFINITY);
    // Wrong gain shape: a dimension error, not a panic.
    assert!(report(&p, &dmatrix![1.0, 2.0, 3.0]).is_err());
}

#[test]
fn wk_comfort_filter_plant() {
    let spec = PlantSpec {
        comfort_filter: vehicle_models::ComfortFilter::Wk,
        ..PlantSpec::default()
    };
    let p = build_plant(&preset("full-car-8dof").unwrap(), &spec).unwrap();
    let nwk = vehicle_models::ComfortFilter::Wk.n_states();
    assert_eq!(p.plant.n_states(), 26 + nwk);
    assert!(p.plant.d12.iter().all(|&v| v == 0.0));
    let cl = p.plant.close_static(&p.vehicle.nominal_gain()).unwrap();
    assert!(RealSchur::new(cl.a()).unwrap().is_stable());
    let spec: PlantSpec = toml::from_str("comfort_filter = \"wk\"").unwrap();
    assert_eq!(spec.comfort_filter, vehicle_models::ComfortFilter::Wk);
}

/// The evaluator balances a plant's states only when it needs it
/// (`structured_h2::Balancing::Auto`, `BALANCING_THRESHOLD`): every preset vehicle, at speeds
/// 5-40 m/s and Padé orders 1-8, stays in its own coordinates (so the paper's numbers are
/// unchanged bit for bit), with a wide margin below the threshold.
#[test]
fn vehicle_plants_are_not_rebalanced() {
    let mut worst = 0.0f64;
    for (name, _) in vehicle_models::preset_list() {
        for speed in [5.0, 30.0, 40.0] {
            for pade_order in [1, 4, 8] {
                let spec = PlantSpec {
                    road: RoadSpec {
                        speed,
                        pade_order,
                        ..RoadSpec::paper()
                    },
                    ..PlantSpec::default()
                };
                let p = build_plant(&preset(name).unwrap(), &spec).unwrap();
                let s = structured_h2::FullStaticOutputFeedback::new(
                    p.plant.n_controls(),
                    p.plant.n_measurements(),
                );
                let ev = structured_h2::Evaluator::new(&p.plant, &s).unwrap();
                let sc = ev.state_scaling();
                worst = worst.max(sc.imbalance);
                assert!(
                    !sc.applied,
                    "{name} at {speed} m/s, Padé {pade_order}: {sc:?}"
                );
            }
        }
    }
    println!("largest imbalance of a vehicle plant: {worst:.3}");
    assert!(worst < structured_h2::BALANCING_THRESHOLD / 1.5, "{worst}");
}

/// `VehiclePlant::physical_closed_loop`: the H2 norm of each physical output's closed loop is
/// the RMS the report gives for it (an independent path: the report's RMS comes from the
/// optimizer's evaluator, the norm here from `lti_core::h2_norm` of the formed system), for
/// the paper's full car at the Table 2 nominal design and at eq. (39), to 1e-10 relative; the
/// rows come in the order asked for.
#[test]
fn physical_closed_loop_norms_are_the_report_rms() {
    use structured_h2::GainStructure;
    use test_support::paper::{self, EQ39};
    let p = build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap();
    let ps =
        vehicle_models::passive_structure_default(&p.vehicle, vehicle_models::Symmetry::LeftRight)
            .unwrap();
    let f_opt = ps
        .structure
        .gain(
            &ps.structure
                .theta_from_values(&paper::values(&EQ39))
                .unwrap(),
        )
        .unwrap();
    let np = p.physical.len();
    assert_eq!(np, p.cp.nrows());
    for f in [p.vehicle.nominal_gain(), f_opt] {
        let r = report(&p, &f).unwrap();
        assert_eq!(r.outputs.len(), np);
        for (i, o) in r.outputs.iter().enumerate() {
            let sys = p.physical_closed_loop(&f, &[i]).unwrap();
            assert_eq!((sys.n_outputs(), sys.n_states()), (1, 28));
            let h2 = h2_norm(&sys).unwrap();
            assert!(
                (h2 / o.rms - 1.0).abs() < 1e-10,
                "{}: H2 norm {h2}, report RMS {}",
                o.name,
                o.rms
            );
        }
        // Several outputs, reordered and repeated: the rows of Cp + Dp F C2 asked for.
        let all = p
            .physical_closed_loop(&f, &(0..np).collect::<Vec<_>>())
            .unwrap();
        let some = p.physical_closed_loop(&f, &[3, 0, 3]).unwrap();
        assert_eq!(some.a(), all.a());
        assert_eq!(some.b(), all.b());
        for (k, i) in [3, 0, 3].into_iter().enumerate() {
            assert_eq!(some.c().row(k), all.c().row(i));
            assert_eq!(some.d().row(k), all.d().row(i));
        }
    }
}

/// A gain of the wrong shape, a non-finite gain and an output index out of range are errors
/// naming what is wrong, not panics.
#[test]
fn physical_closed_loop_rejects_bad_gains_and_indices() {
    use vehicle_models::VehicleError;
    let p = build_plant(&preset("quarter-car").unwrap(), &PlantSpec::default()).unwrap();
    let f = p.vehicle.nominal_gain();
    let np = p.physical.len();
    match p.physical_closed_loop(&DMatrix::zeros(2, 2), &[0]) {
        Err(VehicleError::InvalidField { field, reason }) => {
            assert_eq!(field, "gain");
            assert!(reason.contains("is 2x2, expected 1x2"), "{reason}");
        }
        other => panic!("unexpected {other:?}"),
    }
    match p.physical_closed_loop(&f, &[0, np]) {
        Err(VehicleError::InvalidField { field, reason }) => {
            assert_eq!(field, "outputs[1]");
            assert!(
                reason.contains(&format!("{np} physical outputs")),
                "{reason}"
            );
        }
        other => panic!("unexpected {other:?}"),
    }
    let mut nan = f.clone();
    nan[(0, 1)] = f64::NAN;
    assert!(matches!(
        p.physical_closed_loop(&nan, &[0]),
        Err(VehicleError::Lti(_))
    ));
    let mut bad = p.clone();
    bad.dp = DMatrix::zeros(np, 3);
    assert!(matches!(
        bad.physical_closed_loop(&f, &[0]),
        Err(VehicleError::InconsistentModel { .. })
    ));
}
