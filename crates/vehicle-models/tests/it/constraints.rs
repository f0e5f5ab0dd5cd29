//! Vehicle limits: hard RMS constraints on named outputs of the full car (KKT
//! conditions at the constrained optimum), tyre-load ratios, and the static-deflection (sag)
//! bound that keeps the low-speed half car off the stability boundary.

use structured_h2::{
    active_bounds, optimize, optimize_constrained, BoundSide, ConstrainedProblem,
    ConstrainedSettings, ConstrainedTermination, Evaluator, LinearStructure, MultiModel, Settings,
    Termination, Transform,
};
use vehicle_models::{
    build_plant, passive_structure_default, preset, rms_constraint, sag_bounds, spring_loads,
    OutputLimit, PlantSpec, Symmetry, VehiclePlant, GRAVITY,
};

fn full_car() -> VehiclePlant {
    build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap()
}

/// Full car (Table 2, 30 m/s, paper weights), passive left = right: the front travel limited to
/// 90 % of the unconstrained optimum's, the rear tyre load to a generous 50 % of its static
/// load. At the result: KKT stationarity `∇J + Σ μ_i ∇σ_i = 0` (relative to `∇J`, from the
/// gradients of each constraint recomputed here), `μ ≥ 0`, complementarity `μ_i (b_i − σ_i) = 0`,
/// feasibility, the front travel exactly on its limit and the tyre constraint inactive.
#[test]
fn full_car_kkt_at_constrained_optimum() {
    let vp = full_car();
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let s = &ps.structure;
    let theta0 = ps.nominal_theta().unwrap();
    let mut ev = Evaluator::new(&vp.plant, s).unwrap();
    let unc = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert!(unc.termination.is_converged());
    let i_fl = vp.physical_index("deflection[fl]").unwrap();
    let travel_unc = ev.output_rms(&unc.theta, &vp.cp, &vp.dp).unwrap()[i_fl];
    let limit = 0.9 * travel_unc;
    let cons = vec![
        rms_constraint(&vp, 0, "deflection[fl]", OutputLimit::Max(limit), "c0").unwrap(),
        rms_constraint(&vp, 0, "tyre_force[rr]", OutputLimit::MaxRatio(0.5), "c1").unwrap(),
    ];
    let static_rr = vp.vehicle.contacts[vp.vehicle.contacts.len() - 1].static_load;
    assert_eq!(cons[1].max_rms, 0.5 * static_rr);
    let mm = MultiModel::new(&[(&vp.plant, 1.0)], s).unwrap();
    let mut cp = ConstrainedProblem::new(mm, cons).unwrap();
    let out = optimize_constrained(&mut cp, &theta0, &ConstrainedSettings::default()).unwrap();
    assert_eq!(
        out.termination,
        ConstrainedTermination::Converged,
        "{out:?}"
    );
    let (c0, c1) = (&out.constraints[0], &out.constraints[1]);
    assert!(c0.active && c0.multiplier > 0.0, "{c0:?}");
    assert!((c0.value / limit - 1.0).abs() <= 1e-6, "{c0:?}");
    assert!(
        !c1.active && c1.multiplier == 0.0 && c1.value < c1.limit,
        "{c1:?}"
    );
    // Feasibility and complementarity.
    for c in &out.constraints {
        assert!(c.value <= c.limit * (1.0 + 1e-6), "{c:?}");
        assert!(c.multiplier >= 0.0);
        assert!(c.multiplier * (c.limit - c.value).abs() <= 1e-6 * c.multiplier * c.limit);
    }
    // Stationarity, recomputed from the evaluator's own gradients: ∇J + μ ∇σ (relative units).
    let mut gj = vec![0.0; 4];
    let j = ev.cost_and_gradient(&out.theta, &mut gj).unwrap();
    assert!((j / out.cost - 1.0).abs() < 1e-12);
    let (sig, dsig) = cp.rms_and_gradients(&out.theta).unwrap().unwrap();
    assert!((sig[0] / c0.value - 1.0).abs() < 1e-12);
    let scale = gj
        .iter()
        .zip(&out.theta)
        .fold(0.0f64, |m, (g, t)| m.max((g * t).abs()));
    assert!(scale > 1e-4 * j, "∇J is not small here: {scale:e}");
    for k in 0..4 {
        let r = gj[k] + c0.multiplier * dsig[(0, k)] + c1.multiplier * dsig[(1, k)];
        assert!(
            (r * out.theta[k]).abs() <= 1e-5 * scale,
            "stationarity residual {k}: {:e} vs |∇J| {scale:e}",
            r * out.theta[k]
        );
        assert!((r - out.lagrangian_gradient[k]).abs() <= 1e-6 * scale / out.theta[k].abs());
    }
    assert!(out.cost > unc.cost);
}

/// Unknown outputs list the plant's outputs; ratios only apply to tyre forces.
#[test]
fn constraint_errors_name_the_field() {
    let vp = full_car();
    let e = rms_constraint(
        &vp,
        0,
        "deflection[xx]",
        OutputLimit::Max(0.01),
        "constraints[0]",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("constraints[0]") && e.contains("deflection[fl]"),
        "{e}"
    );
    let e = rms_constraint(
        &vp,
        0,
        "deflection[fl]",
        OutputLimit::MaxRatio(0.3),
        "constraints[1]",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("constraints[1]") && e.contains("tyre forces only"),
        "{e}"
    );
    let e = rms_constraint(
        &vp,
        0,
        "deflection[fl]",
        OutputLimit::Max(-1.0),
        "constraints[2]",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("constraints[2]") && e.contains("> 0"), "{e}");
}

/// Spring loads: Table 2's static wheel loads (4451.9 N front, 3368.0 N rear) less the
/// unsprung weights (`m_u g`); the sag bound of each stiffness is load / sag (the larger of a
/// tied pair), none for dampers.
#[test]
fn sag_bounds_from_static_loads() {
    let car = preset("full-car-8dof").unwrap();
    let vp = build_plant(&car, &PlantSpec::default()).unwrap();
    let loads = spring_loads(&vp.vehicle);
    let wheel = car.static_loads().unwrap();
    for (i, l) in loads.iter().enumerate() {
        let expect = wheel[i] - car.corners[i].unsprung_mass * GRAVITY;
        assert!((l - expect).abs() <= 1e-9 * expect, "{l} vs {expect}");
    }
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let b = sag_bounds(&vp.vehicle, &ps.structure, &[0.1, 0.2], "max_sag").unwrap();
    let names = ps.names();
    assert_eq!(names, ["kf", "cf", "kr", "cr"]);
    assert!((b[0].unwrap() - loads[0].max(loads[1]) / 0.1).abs() < 1e-9);
    assert!((b[2].unwrap() - loads[2].max(loads[3]) / 0.2).abs() < 1e-9);
    assert_eq!((b[1], b[3]), (None, None));
    let e = sag_bounds(&vp.vehicle, &ps.structure, &[0.1], "structure.max_sag")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("structure.max_sag") && e.contains("2 axles"),
        "{e}"
    );
}

/// The pitch-plane half car at 5 m/s: unbounded, its springs go to 0 (the optimum lies on the
/// stability boundary, and the run ends there: `Termination::StabilityBoundary`); with a 0.15 m
/// sag limit (`k ≥ W_s / s`, `Transform::AtLeast`) the run converges to the gradient tolerance
/// with both springs on their named sag bounds.
#[test]
fn half_car_low_speed_ends_on_sag_bound() {
    let car = preset("half-car-pitch").unwrap();
    let mut spec = PlantSpec::default();
    spec.road.speed = 5.0;
    spec.road.pade_order = 4;
    let vp = build_plant(&car, &spec).unwrap();
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight).unwrap();
    let theta0 = ps.nominal_theta().unwrap();
    let mut ev = Evaluator::new(&vp.plant, &ps.structure).unwrap();
    let free = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    let fv = free.values(&ps.structure);
    // Both springs reach k → 0 (below 1 N/m, from ~2e4), where the loop loses stability: the
    // run stalls there and says so.
    assert_eq!(
        free.termination,
        Termination::StabilityBoundary,
        "the unbounded run no longer ends on the stability boundary: {fv:?}"
    );
    assert!(
        fv[0] < 1.0 && fv[2] < 1.0,
        "the unbounded run no longer reaches k → 0: {fv:?}"
    );
    let bounds = sag_bounds(&vp.vehicle, &ps.structure, &[0.15, 0.15], "sag").unwrap();
    let mut s = LinearStructure::new(ps.structure.shape().0, ps.structure.shape().1);
    let mut start = ps.nominal_values.clone();
    for (i, p) in ps.structure.parameters().iter().enumerate() {
        let t = match bounds[i] {
            Some(lo) => {
                start[i] = start[i].max(lo);
                Transform::AtLeast { lo }
            }
            None => p.transform,
        };
        s.add(p.name.clone(), t, p.entries.clone()).unwrap();
    }
    let theta0 = s.theta_from_values(&start).unwrap();
    let mut ev = Evaluator::new(&vp.plant, &s).unwrap();
    let out = optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    assert_eq!(out.termination, Termination::GradientTolerance);
    let act = active_bounds(&s, &out.theta, 1e-6);
    let names: Vec<(&str, BoundSide)> = act.iter().map(|a| (a.name.as_str(), a.side)).collect();
    assert_eq!(
        names,
        [("kf", BoundSide::Lower), ("kr", BoundSide::Lower)],
        "{act:?}"
    );
    assert!(out.cost > 0.0 && out.cost.is_finite());
    use structured_h2::GainStructure as _;
    let _ = s.n_params();
}
