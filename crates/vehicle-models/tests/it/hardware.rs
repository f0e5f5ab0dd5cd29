//! Structures for real hardware: anti-roll bars, seat co-design and linear
//! ties, each against an independent check (the bar's stiffness added to `K` explicitly, the
//! passive-seat model, the untied structure and the chain rule), its gradient against central
//! finite differences, and the optimum against the plain one.

use structured_h2::{optimize, Evaluator, GainStructure, LinearStructure, Settings, Transform};
use vehicle_models::{
    add_anti_roll_bar, axle_pair, build_plant, passive_structure, passive_structure_default,
    preset, roll_stiffness, tie_linear, LinearTie, LinearVehicle, PassiveStructure, PlantSpec,
    Symmetry, VehiclePlant,
};

fn full_car() -> LinearVehicle {
    preset("full-car-8dof").unwrap().build().unwrap()
}

fn plant_of(v: &LinearVehicle) -> VehiclePlant {
    build_plant(v, &PlantSpec::default()).unwrap()
}

/// The passive structure of `v` with bars on the front and rear axle (nominal `kb`).
fn with_bars(v: &LinearVehicle, t: Transform, kb: [f64; 2]) -> PassiveStructure {
    let mut ps = passive_structure(v, Symmetry::LeftRight, t).unwrap();
    for (a, k) in kb.into_iter().enumerate() {
        add_anti_roll_bar(&mut ps, v, a, k, t, "test").unwrap();
    }
    ps
}

/// Central differences of `J(θ)`, step `1e-4 · max(|θ_i|, 1)`; the worst error of the analytic
/// gradient relative to `‖FD‖∞`.
fn gradient_error(ev: &mut Evaluator<'_>, theta: &[f64]) -> f64 {
    let n = theta.len();
    let mut g = vec![0.0; n];
    let j = ev.cost_and_gradient(theta, &mut g).unwrap();
    assert!(j.is_finite() && j > 0.0);
    let mut fd = vec![0.0; n];
    for i in 0..n {
        let h = 1e-4 * theta[i].abs().max(1.0);
        let mut t = theta.to_vec();
        t[i] += h;
        let jp = ev.cost(&t).unwrap();
        t[i] -= 2.0 * h;
        let jm = ev.cost(&t).unwrap();
        fd[i] = (jp - jm) / (2.0 * h);
    }
    let m = fd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(m > 0.0);
    g.iter()
        .zip(&fd)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
        / m
}

/// `J` of `s` at the physical values `values` on `plant`.
fn cost_at(plant: &VehiclePlant, s: &LinearStructure, values: &[f64]) -> f64 {
    let mut ev = Evaluator::new(&plant.plant, s).unwrap();
    ev.cost(&s.theta_from_values(values).unwrap()).unwrap()
}

#[test]
fn bar_equals_its_stiffness_added_to_k() {
    let v = full_car();
    let kb = [21000.0, 9000.0];
    let ps = with_bars(&v, Transform::Square, kb);
    assert_eq!(
        ps.names(),
        ["kf", "cf", "kr", "cr", "karb_f", "karb_r"].map(String::from)
    );
    let j_bar = cost_at(&plant_of(&v), &ps.structure, &ps.nominal_values);
    // The same bars as passive elements: K += k_arb w wᵀ, w = Cd_l − Cd_r.
    let mut v2 = v.clone();
    let desc = preset("full-car-8dof").unwrap();
    let roll = v.roll_dof.unwrap();
    for (a, k) in kb.into_iter().enumerate() {
        let (l, r) = axle_pair(&v, a, "test").unwrap();
        let w = v.deflection.row(l) - v.deflection.row(r);
        let dk = k * w.transpose() * &w;
        // Pure heave and pitch do not twist the bar; roll does, with K_φ = k_arb t² exactly,
        // t = y_l − y_r from the description.
        assert_eq!(dk.column(0).amax(), 0.0);
        assert_eq!(dk.column(v.pitch_dof.unwrap()).amax(), 0.0);
        let t = desc.corners[l].y - desc.corners[r].y;
        let expected = k * t * t;
        assert!((dk[(roll, roll)] - expected).abs() <= 1e-12 * expected);
        let via_lib = roll_stiffness(&v, l, r, k).unwrap();
        assert!((via_lib - expected).abs() <= 1e-12 * expected);
        v2.k += dk;
    }
    let plain = passive_structure_default(&v2, Symmetry::LeftRight).unwrap();
    let j_k = cost_at(&plant_of(&v2), &plain.structure, &plain.nominal_values);
    assert!(
        (j_bar - j_k).abs() <= 1e-10 * j_k,
        "bar in F: {j_bar:e}, bar in K: {j_k:e}"
    );
    // And the bar does change the response.
    let j0 = cost_at(&plant_of(&v), &plain.structure, &plain.nominal_values);
    assert!((j0 - j_k).abs() > 1e-6 * j0);
}

/// A bar on an axle without one left and one right corner is an error naming the field.
#[test]
fn bar_needs_a_left_and_a_right_corner() {
    let v = preset("half-car-pitch").unwrap().build().unwrap();
    let mut ps = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let e = add_anti_roll_bar(&mut ps, &v, 0, 1e4, Transform::Square, "structure.x")
        .unwrap_err()
        .to_string();
    assert!(e.contains("structure.x") && e.contains("0 right"), "{e}");
    let v = full_car();
    let mut ps = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let e = add_anti_roll_bar(&mut ps, &v, 0, -1.0, Transform::Square, "structure.y")
        .unwrap_err()
        .to_string();
    assert!(e.contains("structure.y") && e.contains(">= 0"), "{e}");
}

#[test]
fn bar_gradient_matches_finite_differences() {
    let v = full_car();
    let p = plant_of(&v);
    let ps = with_bars(&v, Transform::Square, [15000.0, 7000.0]);
    let mut ev = Evaluator::new(&p.plant, &ps.structure).unwrap();
    let theta = ps.nominal_theta().unwrap();
    let e = gradient_error(&mut ev, &theta);
    assert!(e < 1e-5, "relative gradient error {e:e}");
}

fn settings() -> Settings {
    Settings::default()
}

/// Free bars lower the optimum; bars fixed at 0 give the plain optimum.
#[test]
fn optimized_bars_lower_the_cost_and_zero_bars_give_the_plain_optimum() {
    let v = full_car();
    let p = plant_of(&v);
    let plain = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let mut ev = Evaluator::new(&p.plant, &plain.structure).unwrap();
    let o_plain = optimize(&mut ev, &plain.nominal_theta().unwrap(), &settings()).unwrap();
    assert!(
        o_plain.termination.is_converged(),
        "{:?}",
        o_plain.termination
    );

    // Bars held at 0: the same optimum.
    let mut fixed = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    for a in 0..2 {
        add_anti_roll_bar(&mut fixed, &v, a, 0.0, Transform::Fixed, "test").unwrap();
    }
    let mut ev = Evaluator::new(&p.plant, &fixed.structure).unwrap();
    let o_fixed = optimize(&mut ev, &fixed.nominal_theta().unwrap(), &settings()).unwrap();
    assert!(
        (o_fixed.cost - o_plain.cost).abs() <= 1e-8 * o_plain.cost,
        "fixed-0 bars {:e} vs plain {:e}",
        o_fixed.cost,
        o_plain.cost
    );
    let vf = fixed.structure.values(&o_fixed.theta);
    let vp = plain.structure.values(&o_plain.theta);
    for i in 0..4 {
        assert!((vf[i] - vp[i]).abs() <= 1e-3 * vp[i], "{vf:?} vs {vp:?}");
    }

    // Bars free (from a nonzero start): a lower optimum.
    let bars = with_bars(&v, Transform::Square, [5000.0, 5000.0]);
    let mut ev = Evaluator::new(&p.plant, &bars.structure).unwrap();
    let o_bars = optimize(&mut ev, &bars.nominal_theta().unwrap(), &settings()).unwrap();
    let vb = bars.structure.values(&o_bars.theta);
    eprintln!(
        "plain J = {:e} {vp:?}; with bars J = {:e} {vb:?}",
        o_plain.cost, o_bars.cost
    );
    assert!(
        o_bars.termination.is_converged(),
        "{:?}",
        o_bars.termination
    );
    assert!(o_bars.cost < o_plain.cost * (1.0 - 1e-4));
}

fn seat_car(designed: bool) -> LinearVehicle {
    let mut d = preset("full-car-8dof").unwrap();
    d.seats[0].designed = designed;
    d.build().unwrap()
}

#[test]
fn designed_seat_at_its_nominal_values_is_the_passive_seat_model() {
    let passive = seat_car(false);
    let designed = seat_car(true);
    assert_eq!(designed.n_channels(), passive.n_channels() + 1);
    let ch = designed.channels.last().unwrap();
    assert_eq!((ch.name.as_str(), ch.contact), ("driver", None));
    // The seat's spring and damper left K and C; with the nominal gain they are back.
    let (k1, c1) = passive.with_nominal_suspension();
    let (k2, c2) = designed.with_nominal_suspension();
    assert!((&k1 - &k2).amax() <= 1e-9 * k1.amax());
    assert!((&c1 - &c2).amax() <= 1e-9 * c1.amax());
    let ps = passive_structure_default(&designed, Symmetry::LeftRight).unwrap();
    assert_eq!(
        ps.names(),
        ["kf", "cf", "kr", "cr", "kp_driver", "cp_driver"].map(String::from)
    );
    let pp = plant_of(&designed);
    assert!(pp
        .physical
        .iter()
        .any(|o| o.name == "seat_deflection[driver]" && o.weight == 0.0));
    assert_eq!(pp.cost_names, plant_of(&passive).cost_names);
    let j_designed = cost_at(&pp, &ps.structure, &ps.nominal_values);
    let plain = passive_structure_default(&passive, Symmetry::LeftRight).unwrap();
    let j_passive = cost_at(&plant_of(&passive), &plain.structure, &plain.nominal_values);
    assert!(
        (j_designed - j_passive).abs() <= 1e-10 * j_passive,
        "designed seat {j_designed:e} vs passive seat {j_passive:e}"
    );
    // The seat's spring carries the seat's weight; no sag bound applies to it.
    let loads = vehicle_models::spring_loads(&designed);
    let seat = preset("full-car-8dof").unwrap().seats[0].clone();
    assert!((loads[4] - seat.mass * vehicle_models::GRAVITY).abs() < 1e-9);
    let sag = vehicle_models::sag_bounds(&designed, &ps.structure, &[0.1, 0.1], "s").unwrap();
    assert!(sag[0].is_some() && sag[2].is_some() && sag[4].is_none() && sag[5].is_none());
    // The per-wheel structure keeps the seat as one channel too.
    let pw = passive_structure_default(&designed, Symmetry::PerWheel).unwrap();
    assert_eq!(pw.names().len(), 10);
}

#[test]
fn seat_gradient_matches_finite_differences() {
    let v = seat_car(true);
    let p = plant_of(&v);
    let ps = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let mut ev = Evaluator::new(&p.plant, &ps.structure).unwrap();
    let mut theta = ps.nominal_theta().unwrap();
    theta[4] *= 1.2;
    theta[5] *= 0.8;
    let e = gradient_error(&mut ev, &theta);
    assert!(e < 1e-5, "relative gradient error {e:e}");
}

#[test]
fn seat_co_design_lowers_the_cost() {
    let passive = seat_car(false);
    let plain = passive_structure_default(&passive, Symmetry::LeftRight).unwrap();
    let pp = plant_of(&passive);
    let mut ev = Evaluator::new(&pp.plant, &plain.structure).unwrap();
    let o_plain = optimize(&mut ev, &plain.nominal_theta().unwrap(), &settings()).unwrap();
    let v = seat_car(true);
    let ps = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let p = plant_of(&v);
    let mut ev = Evaluator::new(&p.plant, &ps.structure).unwrap();
    let o = optimize(&mut ev, &ps.nominal_theta().unwrap(), &settings()).unwrap();
    eprintln!(
        "plain J = {:e}; co-designed J = {:e} at {:?}",
        o_plain.cost,
        o.cost,
        ps.structure.values(&o.theta)
    );
    assert!(o.termination.is_converged(), "{:?}", o.termination);
    assert!(o.cost < o_plain.cost * (1.0 - 1e-3));
}

/// `cr = 0.8 cf`: the tied structure is the untied one at `cr = 0.8 cf`, its gradient is the
/// chain rule `∂J/∂cf + 0.8 ∂J/∂cr` of the untied one and matches finite differences, and at
/// its optimum the untied gradient restricted to the tie vanishes (KKT on the tie).
#[test]
fn linear_tie_is_the_untied_structure_on_the_tie() {
    let v = full_car();
    let p = plant_of(&v);
    let ps = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let tie = [LinearTie {
        name: "cr".into(),
        to: "cf".into(),
        ratio: 0.8,
    }];
    let (tied, kept) = tie_linear(&ps.structure, &tie, "structure.ties").unwrap();
    assert_eq!(kept, [0, 1, 2]);
    let vals = [17000.0, 2300.0, 19000.0];
    let th = tied.theta_from_values(&vals).unwrap();
    let untied_vals = [17000.0, 2300.0, 19000.0, 0.8 * 2300.0];
    let thu = ps.structure.theta_from_values(&untied_vals).unwrap();
    let f_t = tied.gain(&th).unwrap();
    let f_u = ps.structure.gain(&thu).unwrap();
    assert!((&f_t - &f_u).amax() <= 1e-12 * f_u.amax());
    // Chain rule in physical units.
    let mut ev_t = Evaluator::new(&p.plant, &tied).unwrap();
    let mut ev_u = Evaluator::new(&p.plant, &ps.structure).unwrap();
    let dt = ev_t.gain_gradient(&th).unwrap().unwrap();
    let du = ev_u.gain_gradient(&thu).unwrap().unwrap();
    let mut gt = vec![0.0; 3];
    let mut gu = vec![0.0; 4];
    tied.physical_gradient(&th, &dt, &mut gt);
    ps.structure.physical_gradient(&thu, &du, &mut gu);
    let chain = gu[1] + 0.8 * gu[3];
    assert!(
        (gt[1] - chain).abs() <= 1e-8 * chain.abs(),
        "{gt:?} vs {gu:?}"
    );
    assert!(gradient_error(&mut ev_t, &th) < 1e-5);
    // The tied optimum: stationary along the tie.
    let o = optimize(&mut ev_t, &th, &settings()).unwrap();
    assert!(o.termination.is_converged(), "{:?}", o.termination);
    let x = tied.values(&o.theta);
    let thu = ps
        .structure
        .theta_from_values(&[x[0], x[1], x[2], 0.8 * x[1]])
        .unwrap();
    let du = ev_u.gain_gradient(&thu).unwrap().unwrap();
    ps.structure.physical_gradient(&thu, &du, &mut gu);
    let along = gu[1] + 0.8 * gu[3];
    // Relative to the size of the untied gradient's components (the tie is active: the
    // untied components themselves need not vanish).
    let scale = gu[1].abs().max(gu[3].abs());
    assert!(
        along.abs() <= 1e-3 * scale,
        "along the tie {along:e}, components {gu:?}"
    );
    assert!(gu[0].abs() * x[0] <= 1e-4 * o.cost, "{gu:?}");
    // Errors name the field.
    let bad = [LinearTie {
        name: "cx".into(),
        to: "cf".into(),
        ratio: 1.0,
    }];
    let e = tie_linear(&ps.structure, &bad, "structure.ties")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("structure.ties[0].parameter") && e.contains("`cx`"),
        "{e}"
    );
}

/// `c_a = 2 ζ √(k_a m_a)`: the gain is the untied passive gain at those dampers (with `m_a`
/// from the description's static loads), the gradient matches central differences, and with
/// the springs held the optimal `ζ` is the minimizer found by a golden-section search of the
/// untied cost along the tie.
#[test]
fn shared_damping_ratio_matches_the_untied_structure_and_a_1d_search() {
    use vehicle_models::SharedDampingRatio;
    let v = full_car();
    let p = plant_of(&v);
    let desc = preset("full-car-8dof").unwrap();
    let loads = desc.static_loads().unwrap();
    let m_of = |i: usize| {
        (loads[i] - desc.corners[i].unsprung_mass * vehicle_models::GRAVITY)
            / vehicle_models::GRAVITY
    };
    let (mf, mr) = (m_of(0), m_of(2));
    let untied = passive_structure_default(&v, Symmetry::LeftRight).unwrap();
    let ps = passive_structure(&v, Symmetry::LeftRight, Transform::Square).unwrap();
    let (tied, theta0) = SharedDampingRatio::new(&v, &ps, Transform::Square).unwrap();
    assert_eq!(tied.n_params(), 3);
    assert_eq!(tied.param_name(2), "zeta");
    let vals = tied.physical_values(&theta0);
    let expect = [
        vals[0],
        2.0 * vals[2] * (vals[0] * mf).sqrt(),
        vals[1],
        2.0 * vals[2] * (vals[1] * mr).sqrt(),
    ];
    let f_t = tied.gain(&theta0).unwrap();
    let f_u = untied
        .structure
        .gain(&untied.structure.theta_from_values(&expect).unwrap())
        .unwrap();
    assert!((&f_t - &f_u).amax() <= 1e-10 * f_u.amax());
    let mut ev = Evaluator::new(&p.plant, &tied).unwrap();
    let mut th = theta0.clone();
    th[2] *= 1.3;
    let e = gradient_error(&mut ev, &th);
    assert!(e < 1e-5, "relative gradient error {e:e}");

    // Springs held at the nominal values: only ζ moves.
    let held = passive_structure(&v, Symmetry::LeftRight, Transform::Fixed).unwrap();
    let (tz, t0) = SharedDampingRatio::new(&v, &held, Transform::Square).unwrap();
    let mut ev = Evaluator::new(&p.plant, &tz).unwrap();
    let o = optimize(&mut ev, &t0, &settings()).unwrap();
    assert!(o.termination.is_converged(), "{:?}", o.termination);
    let z_opt = tz.physical_values(&o.theta)[2];
    let (kf, kr) = (held.nominal_values[0], held.nominal_values[2]);
    let mut evu = Evaluator::new(&p.plant, &untied.structure).unwrap();
    let mut j = |z: f64| {
        let vals = [
            kf,
            2.0 * z * (kf * mf).sqrt(),
            kr,
            2.0 * z * (kr * mr).sqrt(),
        ];
        evu.cost(&untied.structure.theta_from_values(&vals).unwrap())
            .unwrap()
    };
    let (mut a, mut b) = (0.05, 1.5);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..80 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if j(x1) < j(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let z_gs = 0.5 * (a + b);
    assert!(
        (z_opt / z_gs - 1.0).abs() < 1e-4,
        "BFGS ζ = {z_opt}, golden section {z_gs}"
    );
    assert!((o.cost / j(z_gs) - 1.0).abs() < 1e-9);
}

/// `SharedDampingRatio::theta_from_values` inverts `physical_values`, refuses a wrong count and
/// a negative `ζ` under the square map; `untied_part` has the springs (with their transforms
/// and entries) and gives their values at `θ[..n − 1]`.
#[test]
fn shared_damping_ratio_values_round_trip() {
    use structured_h2::GainStructure;
    use vehicle_models::SharedDampingRatio;
    let v = full_car();
    let ps = passive_structure(&v, Symmetry::LeftRight, Transform::AtLeast { lo: 1000.0 }).unwrap();
    let (tied, theta0) = SharedDampingRatio::new(&v, &ps, Transform::Square).unwrap();
    let theta: Vec<f64> = theta0.iter().map(|t| t * 1.17 + 0.01).collect();
    let vals = tied.physical_values(&theta);
    let back = tied.theta_from_values(&vals).unwrap();
    assert_eq!(tied.physical_values(&back), vals);
    assert!(tied.theta_from_values(&vals[..2]).is_err());
    let mut neg = vals.clone();
    neg[2] = -0.1;
    assert!(tied.theta_from_values(&neg).is_err());
    let u = tied.untied_part().unwrap();
    let names: Vec<&str> = u.parameters().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["kf", "kr"]);
    assert!(u
        .parameters()
        .iter()
        .all(|p| p.transform == Transform::AtLeast { lo: 1000.0 }));
    assert_eq!(u.values(&theta[..2]), vals[..2].to_vec());
}

/// `GainStructure::theta_from_values` of the tie (what generic callers holding a
/// `&dyn GainStructure` use): `θ` → `physical_values` → `θ` to 1e-12 with a square-root spring
/// map and an interval `ζ`, [`H2Error::ParameterCount`] for a wrong count, and an
/// out-of-range value named by its parameter.
#[test]
fn shared_damping_ratio_inverts_through_the_trait() {
    use structured_h2::H2Error;
    use vehicle_models::SharedDampingRatio;
    let v = full_car();
    let ps = passive_structure(&v, Symmetry::LeftRight, Transform::Square).unwrap();
    let zeta = Transform::Interval {
        lo: 0.05,
        hi: 1.5,
        alpha: 1e-2,
    };
    let (tied, theta0) = SharedDampingRatio::new(&v, &ps, zeta).unwrap();
    let s: &dyn GainStructure = &tied;
    for scale in [1.0, 0.6, 1.4] {
        let theta: Vec<f64> = theta0.iter().map(|t| t * scale).collect();
        let back = s.theta_from_values(&s.physical_values(&theta)).unwrap();
        for (i, (b, t)) in back.iter().zip(&theta).enumerate() {
            assert!(
                (b - t).abs() <= 1e-12 * t.abs(),
                "scale {scale}, parameter {i}: θ = {t}, back {b}"
            );
        }
    }
    let vals = s.physical_values(&theta0);
    assert_eq!(
        s.theta_from_values(&vals[..2]).unwrap_err(),
        H2Error::ParameterCount {
            expected: 3,
            got: 2
        }
    );
    let mut out = vals.clone();
    out[2] = 2.0;
    match s.theta_from_values(&out) {
        Err(H2Error::InvalidParameters(m)) => assert!(m.contains("`zeta`"), "{m}"),
        other => panic!("unexpected {other:?}"),
    }
    let mut neg = vals;
    neg[1] = -1.0;
    match s.theta_from_values(&neg) {
        Err(H2Error::InvalidParameters(m)) => assert!(m.contains("`kr`"), "{m}"),
        other => panic!("unexpected {other:?}"),
    }
}
