//! Comfort points on the body: a point at the centre of mass reproduces the
//! implicit `seat_acceleration[body]` exactly; a point's unfiltered acceleration variance
//! against `r Σ rᵀ` from the heave/roll/pitch acceleration covariance; Wk (vertical) and Wd
//! (lateral, roll-induced) points against a frequency-domain integral of `|W|² |H|²`; the weight
//! factor multiplies `e1`; bad points are errors naming the field.

use lti_core::{freqresp, logspace, StateSpace};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use std::f64::consts::PI;
use vehicle_models::{
    build_plant, closed_loop_gramian, preset, report, BodyComfortPoint, ComfortFilter, CostWeights,
    PlantSpec, VehicleDescription, VehicleError, VehiclePlant,
};

fn with_points(name: &str, points: Vec<BodyComfortPoint>) -> VehicleDescription {
    let mut d = preset(name).unwrap();
    d.comfort_points = points;
    d
}

fn rms(plant: &VehiclePlant, output: &str) -> f64 {
    let f = plant.vehicle.nominal_gain();
    report(plant, &f).unwrap().rms(output).unwrap()
}

fn field_of(e: VehicleError) -> String {
    match e {
        VehicleError::InvalidField { field, reason } => format!("{field}: {reason}"),
        e => panic!("expected an invalid field, got {e}"),
    }
}

/// A body point at the centre of mass with the paper filter is the implicit point of a
/// vehicle without seats: the same variance and the same cost, to the last bit.
#[test]
fn centre_of_mass_point_is_the_implicit_body_point() {
    let spec = PlantSpec::default();
    let implicit = build_plant(&preset("full-car-7dof").unwrap(), &spec).unwrap();
    let mut p = BodyComfortPoint::vertical("com", 0.0, 0.0);
    p.filter = Some(ComfortFilter::Paper);
    let explicit = build_plant(&with_points("full-car-7dof", vec![p]), &spec).unwrap();
    assert_eq!(implicit.plant.n_states(), explicit.plant.n_states());
    assert_eq!(explicit.physical_index("seat_acceleration[body]"), None);
    let f = implicit.vehicle.nominal_gain();
    let (ri, re) = (
        report(&implicit, &f).unwrap(),
        report(&explicit, &f).unwrap(),
    );
    let a = ri.rms("seat_acceleration[body]").unwrap();
    let b = re.rms("comfort[com]").unwrap();
    assert!(a > 0.0);
    assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
    assert_eq!(ri.cost.to_bits(), re.cost.to_bits());
    assert_eq!(re.row("comfort[com]"), Some(b));
}

/// Adding body points to a vehicle with a seat keeps the seat's output, row key and value
/// (the points' filter states feed nothing back).
#[test]
fn body_points_leave_the_seat_rows_unchanged() {
    let spec = PlantSpec::default();
    let seat_only = build_plant(&preset("full-car-8dof").unwrap(), &spec).unwrap();
    let both = build_plant(
        &with_points(
            "full-car-8dof",
            vec![
                BodyComfortPoint::vertical("floor", 1.0, 0.35),
                BodyComfortPoint::lateral("head", 0.7),
            ],
        ),
        &spec,
    )
    .unwrap();
    assert_eq!(both.plant.n_states(), seat_only.plant.n_states() + 2 + 6);
    let f = seat_only.vehicle.nominal_gain();
    let (r0, r1) = (report(&seat_only, &f).unwrap(), report(&both, &f).unwrap());
    let (a, b) = (
        r0.row("seat_acceleration").unwrap(),
        r1.row("seat_acceleration").unwrap(),
    );
    assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    assert!(r1.row("comfort[floor]").unwrap() > 0.0);
    assert!(r1.row("comfort[head]").unwrap() > 0.0);
    // Both points weigh e1 = 1: the cost grows by their variances.
    let extra =
        r1.rms("comfort[floor]").unwrap().powi(2) + r1.rms("comfort[head]").unwrap().powi(2);
    assert!(((r1.cost - r0.cost) / extra - 1.0).abs() < 1e-9);
}

/// The unfiltered acceleration of a body point at `(x, y)` of the full car (the input of its
/// comfort filter, read from the plant's filter rows) has the variance `r Σ rᵀ`, `r = [1, y,
/// −x]` and `Σ` the covariance of the heave, roll and pitch accelerations computed from the
/// closed-loop state covariance `L` and the mechanical rows of `A + B2 F C2`.
#[test]
fn point_acceleration_variance_is_r_sigma_rt() {
    let (x, y) = (1.1, -0.4);
    let mut pt = BodyComfortPoint::vertical("p", x, y);
    pt.filter = Some(ComfortFilter::Paper);
    let plant = build_plant(
        &with_points("full-car-8dof", vec![pt]),
        &PlantSpec::default(),
    )
    .unwrap();
    let g = &plant.plant;
    let n = g.n_states();
    let nq = plant.vehicle.n_dof();
    let o = plant
        .state_names
        .iter()
        .position(|s| s == "comfort p 0")
        .unwrap();
    // The paper filter's input enters its second state only (B = [0; 1], eq. 13).
    let input_state = o + 1;
    let base = plant
        .state_names
        .iter()
        .position(|s| s.starts_with("comfort "))
        .unwrap();
    assert!(
        g.b1.row(input_state).iter().all(|&v| v == 0.0),
        "no road feedthrough"
    );
    let f = plant.vehicle.nominal_gain();
    let fc2 = &f * &g.c2;
    let mut c = DVector::zeros(n);
    for j in 0..base {
        c[j] = g.a[(input_state, j)];
    }
    let c = c.transpose() + g.b2.row(input_state) * &fc2;
    let l = closed_loop_gramian(&plant, &f).unwrap();
    let var = (&c * &l * c.transpose())[(0, 0)];

    let acl = &g.a + &g.b2 * &fc2;
    let v = &plant.vehicle;
    let dofs = [
        v.heave_dof.unwrap(),
        v.roll_dof.unwrap(),
        v.pitch_dof.unwrap(),
    ];
    let rows = DMatrix::from_fn(3, n, |i, j| acl[(nq + dofs[i], j)]);
    let sigma = &rows * &l * rows.transpose();
    let r = DMatrix::from_row_slice(1, 3, &[1.0, y, -x]);
    let expect = (&r * &sigma * r.transpose())[(0, 0)];
    assert!((var / expect - 1.0).abs() < 1e-10, "{var} vs {expect}");
    // The position matters: the heave acceleration alone differs by far more than the tolerance.
    assert!((sigma[(0, 0)] / expect - 1.0).abs() > 0.05);
}

/// `σ² = (1/π) ∫₀^∞ |W(jω)|² Σ_k |r H_k(jω)|² dω` with `H_k` the closed-loop response from road
/// noise `k` to the body's heave/roll/pitch accelerations, `(jω)²` times the position response
/// (not the plant's acceleration rows), and `W` the filter's factored transfer function (not
/// its realization); trapezoidal rule in `ln ω`.
fn frequency_domain_variance(plant: &VehiclePlant, r: [f64; 3], w: ComfortFilter) -> f64 {
    let g = &plant.plant;
    let v = &plant.vehicle;
    let base = plant
        .state_names
        .iter()
        .position(|s| s.starts_with("comfort "))
        .unwrap();
    let f = v.nominal_gain();
    let acl = &g.a + &g.b2 * &f * &g.c2;
    let a = acl.view((0, 0), (base, base)).into_owned();
    let b = g.b1.rows(0, base).into_owned();
    let dofs = [
        v.heave_dof.unwrap(),
        v.roll_dof.unwrap(),
        v.pitch_dof.unwrap(),
    ];
    let c = DMatrix::from_fn(1, base, |_, j| {
        dofs.iter()
            .zip(r)
            .map(|(&d, ri)| if j == d { ri } else { 0.0 })
            .sum()
    });
    let sys = StateSpace::strictly_proper(a, b, c).unwrap();
    let omegas: Vec<f64> = logspace((2.0 * PI * 1e-3).log10(), (2.0 * PI * 2e3).log10(), 6001);
    let h = freqresp(&sys, &omegas).unwrap();
    let integrand: Vec<f64> = omegas
        .iter()
        .zip(&h)
        .map(|(&om, hk)| {
            let s = Complex64::new(0.0, om);
            let wk = w.transfer(s).norm_sqr();
            let acc: f64 = hk.iter().map(|z| (z * s * s).norm_sqr()).sum();
            wk * acc * om // dω = ω d(ln ω)
        })
        .collect();
    let dl = (omegas[1] / omegas[0]).ln();
    let sum: f64 =
        integrand.iter().sum::<f64>() - 0.5 * (integrand[0] + integrand[integrand.len() - 1]);
    sum * dl / PI
}

/// Two Wk points (the driver's floor, the rear bench) and a Wd lateral point at head height on
/// the full car: the Lyapunov RMS values of the report against the frequency-domain integral.
#[test]
fn wk_and_wd_points_match_the_frequency_domain_integral() {
    let (x, y, z) = (0.9, 0.35, 0.75);
    let mut floor = BodyComfortPoint::vertical("floor", x, y);
    floor.filter = Some(ComfortFilter::Wk);
    let head = BodyComfortPoint::lateral("head", z);
    let (xr, yr) = (-0.8, -0.3);
    let mut rear = BodyComfortPoint::vertical("rear", xr, yr);
    rear.filter = Some(ComfortFilter::Wk);
    let plant = build_plant(
        &with_points("full-car-8dof", vec![floor, head, rear]),
        &PlantSpec::default(),
    )
    .unwrap();
    let (wk, wd) = (rms(&plant, "comfort[floor]"), rms(&plant, "comfort[head]"));
    let wk_ref = frequency_domain_variance(&plant, [1.0, y, -x], ComfortFilter::Wk);
    let wd_ref = frequency_domain_variance(&plant, [0.0, -z, 0.0], ComfortFilter::Wd);
    assert!(
        (wk * wk / wk_ref - 1.0).abs() < 1e-4,
        "{} vs {wk_ref}",
        wk * wk
    );
    assert!(
        (wd * wd / wd_ref - 1.0).abs() < 1e-4,
        "{} vs {wd_ref}",
        wd * wd
    );
    let wr = rms(&plant, "comfort[rear]");
    let wr_ref = frequency_domain_variance(&plant, [1.0, yr, -xr], ComfortFilter::Wk);
    assert!(
        (wr * wr / wr_ref - 1.0).abs() < 1e-4,
        "{} vs {wr_ref}",
        wr * wr
    );
    // The Wd default of a lateral point: the same as naming it.
    let mut named = BodyComfortPoint::lateral("head", z);
    named.filter = Some(ComfortFilter::Wd);
    let p2 = build_plant(
        &with_points("full-car-8dof", vec![named]),
        &PlantSpec::default(),
    )
    .unwrap();
    assert!((rms(&p2, "comfort[head]") / wd - 1.0).abs() < 1e-12);
    // The report labels the filter and direction.
    let r = report(&plant, &plant.vehicle.nominal_gain()).unwrap();
    let label = |k: &str| r.rows.iter().find(|x| x.key == k).unwrap().label.clone();
    assert!(label("comfort[floor]").contains("vertical") && label("comfort[floor]").contains("Wk"));
    assert!(label("comfort[head]").contains("lateral") && label("comfort[head]").contains("Wd"));
}

/// The point's weight multiplies `e1`: its term in `J` is `(e1 · weight · σ)²`.
#[test]
fn weight_multiplies_e1() {
    let cost = |e1: f64, weight: f64| {
        let mut p = BodyComfortPoint::vertical("front_axle", 1.125, 0.0);
        p.weight = weight;
        let spec = PlantSpec {
            weights: CostWeights {
                seat_acceleration: e1,
                ..CostWeights::paper()
            },
            ..PlantSpec::default()
        };
        let plant = build_plant(&with_points("half-car-pitch", vec![p]), &spec).unwrap();
        let r = report(&plant, &plant.vehicle.nominal_gain()).unwrap();
        (r.cost, r.rms("comfort[front_axle]").unwrap())
    };
    let (j0, s) = cost(3.0, 0.0);
    let (j2, s2) = cost(3.0, 2.0);
    assert_eq!(s, s2, "the weight does not change the output");
    let term = (3.0 * 2.0 * s).powi(2);
    assert!(
        ((j2 - j0) / term - 1.0).abs() < 1e-9,
        "{j2} - {j0} vs {term}"
    );
    // Weight 0: the point is reported but not in z.
    let mut p = BodyComfortPoint::vertical("front_axle", 1.125, 0.0);
    p.weight = 0.0;
    let plant = build_plant(
        &with_points("half-car-pitch", vec![p]),
        &PlantSpec::default(),
    )
    .unwrap();
    assert!(!plant.cost_names.iter().any(|n| n == "comfort[front_axle]"));
    assert!(plant.physical_index("comfort[front_axle]").is_some());
}

/// A half car without seats measures over its front axle and at the driver's position; the
/// implicit centre-of-mass point is then gone.
#[test]
fn half_car_points_replace_the_centre_of_mass() {
    let d = with_points(
        "half-car-pitch",
        vec![
            BodyComfortPoint::vertical("front_axle", 1.125, 0.0),
            BodyComfortPoint::vertical("driver", 0.3, 0.0),
        ],
    );
    let plant = build_plant(&d, &PlantSpec::default()).unwrap();
    let names: Vec<&str> = plant.physical.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(&names[..2], ["comfort[front_axle]", "comfort[driver]"]);
    assert!(!names.contains(&"seat_acceleration[body]"));
    // Pitch makes the front axle shake more than the point near the centre of mass.
    assert!(rms(&plant, "comfort[front_axle]") > rms(&plant, "comfort[driver]"));
    // Round trip through TOML and JSON keeps the points.
    let back = VehicleDescription::from_toml_str(&d.to_toml_string().unwrap()).unwrap();
    assert_eq!(back, d);
    let back = VehicleDescription::from_json_str(&d.to_json_string().unwrap()).unwrap();
    assert_eq!(back, d);
}

#[test]
fn lateral_point_without_roll_is_an_error_naming_the_direction() {
    let d = with_points(
        "half-car-pitch",
        vec![BodyComfortPoint::lateral("head", 0.7)],
    );
    let m = field_of(d.build().unwrap_err());
    assert!(m.starts_with("comfort_points[0] (head).direction:"), "{m}");
    assert!(m.contains("roll"), "{m}");
    let m = field_of(build_plant(&d, &PlantSpec::default()).unwrap_err());
    assert!(m.starts_with("comfort_points[0] (head).direction:"), "{m}");
}

#[test]
fn bad_points_name_the_field() {
    let base = |p: BodyComfortPoint| with_points("full-car-8dof", vec![p]);
    let cases: Vec<(VehicleDescription, &str)> = vec![
        (
            base(BodyComfortPoint::vertical("driver", 0.0, 0.0)),
            "comfort_points[0].name: `driver` is also the name of seats[0]",
        ),
        (
            with_points(
                "full-car-8dof",
                vec![
                    BodyComfortPoint::vertical("a", 0.0, 0.0),
                    BodyComfortPoint::vertical("a", 1.0, 0.0),
                ],
            ),
            "comfort_points[1].name: duplicate",
        ),
        (
            base(BodyComfortPoint::vertical(" ", 0.0, 0.0)),
            "comfort_points[0].name",
        ),
        (
            base(BodyComfortPoint::vertical("p", 30.0, 0.0)),
            "comfort_points[0] (p).x: 30 m lies outside the vehicle",
        ),
        (
            base(BodyComfortPoint::vertical("p", 0.0, -4.0)),
            "comfort_points[0] (p).y: -4 m lies outside the vehicle",
        ),
        (
            base(BodyComfortPoint::vertical("p", 1e3, 0.0)),
            "comfort_points[0] (p).x: 1000 m is outside the plausible range",
        ),
        (
            base(BodyComfortPoint::vertical("p", f64::NAN, 0.0)),
            "comfort_points[0] (p).x: must be finite",
        ),
        (
            base(BodyComfortPoint {
                z: None,
                ..BodyComfortPoint::lateral("p", 0.0)
            }),
            "comfort_points[0] (p).z: missing",
        ),
        (
            base(BodyComfortPoint::lateral("p", 25.0)),
            "comfort_points[0] (p).z: 25 m is outside",
        ),
        (
            base(BodyComfortPoint {
                weight: -1.0,
                ..BodyComfortPoint::vertical("p", 0.0, 0.0)
            }),
            "comfort_points[0] (p).weight: must be finite and >= 0",
        ),
        (
            base(BodyComfortPoint {
                weight: 1e9,
                ..BodyComfortPoint::vertical("p", 0.0, 0.0)
            }),
            "comfort_points[0] (p).weight: 1e9 is above the plausible range",
        ),
    ];
    for (d, want) in cases {
        let m = field_of(d.validate().unwrap_err());
        assert!(m.starts_with(want), "{m}\n  wanted: {want}");
    }
    // Parse errors quote the line with the key, and the valid choices.
    for (text, want) in [
        ("filter = \"wx\"", "expected one of `paper`, `wk`, `wd`"),
        ("direction = \"up\"", "`vertical`"),
        ("height = 1.0", "unknown field `height`"),
    ] {
        let toml = format!(
            "{}\n[[comfort_points]]\nname = \"p\"\n{text}\n",
            preset("full-car-7dof").unwrap().to_toml_string().unwrap()
        );
        let e = VehicleDescription::from_toml_str(&toml)
            .unwrap_err()
            .to_string();
        assert!(e.contains(text) && e.contains(want), "{e}");
    }
}
