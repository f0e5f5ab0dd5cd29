//! The active-limits ladder: the orderings every ladder must satisfy, the synthesis rungs
//! against independent evaluations (the controller closed by `close_dynamic` and the
//! full-state gain against a BFGS minimization over every state-feedback gain), the effort
//! front's monotonicity, and the errors of bad `[bounds]` input.

use structured_h2::{Evaluator, FullStaticOutputFeedback, Settings};
use suspension_study::bounds::{self, BoundsOverrides, BoundsSpec, RungKind};
use suspension_study::config;
use suspension_study::Silent;

const QUARTER: &str = "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\nspeed = 20.0\n";

fn quarter_spec(loaded: &config::Loaded) -> BoundsSpec {
    BoundsSpec::from_config(
        loaded,
        &BoundsOverrides {
            front: Some(vec![1e-2, 1e-3, 1e-4]),
            ..Default::default()
        },
    )
    .expect("spec")
}

#[test]
fn quarter_car_ladder_holds_its_orderings() {
    let loaded = config::parse(QUARTER, "<quarter>").unwrap();
    let spec = quarter_spec(&loaded);
    let l = bounds::ladder(&loaded, &spec, None, &mut Silent).expect("ladder");
    let keys: Vec<_> = l.rungs.iter().map(|r| r.kind).collect();
    assert_eq!(
        keys,
        [
            RungKind::Passive,
            RungKind::Skyhook,
            RungKind::Structured,
            RungKind::FullOrder,
            RungKind::FullState
        ]
    );
    for o in &l.orderings {
        assert!(o.holds, "{} : {} > {}", o.statement, o.lhs, o.rhs);
    }
    let j = |k| l.rung(k).unwrap().report.cost;
    // Strict gaps where the physics says so: sky dampers and the road preview help.
    assert!(j(RungKind::FullState) < 0.99 * j(RungKind::Structured));
    assert!(j(RungKind::Skyhook) < j(RungKind::Passive));
    // On a quarter car a static feedback of d and ḋ is a spring and a damper: the structured
    // design is the passive optimum, and closes none of the gap.
    let (jp, js) = (j(RungKind::Passive), j(RungKind::Structured));
    assert!((jp - js).abs() <= 1e-6 * jp, "{jp} vs {js}");
    assert!(l.gap_closed.abs() < 1e-5, "{}", l.gap_closed);
    // The effort term is part of J and equals ρ² Σ σ_u².
    for r in &l.rungs {
        let rho = spec.effort_weight;
        let e: f64 = r.force_rms.iter().map(|f| rho * rho * f * f).sum();
        assert!((e - r.effort_cost).abs() <= 1e-12 * r.report.cost);
        assert!(r.performance_h2 < r.report.h2_norm);
        assert!(r.force_rms.iter().all(|f| f.is_finite() && *f > 0.0));
    }
}

/// The full-order rung's cost (the augmented plant's static-gain evaluation) equals the
/// closed loop of the controller formed directly by `close_dynamic`, and its synthesis cost
/// (with the measurement noise) is at least that.
#[test]
fn full_order_rung_matches_the_direct_closed_loop() {
    let loaded = config::parse(
        &format!("{QUARTER}[cost.weights]\nactuator_force = 1e-3\n"),
        "<quarter>",
    )
    .unwrap();
    let study = suspension_study::Study::from_config(&loaded).unwrap();
    let vp = &study.points[0].plant;
    let rung = bounds::full_order_rung(vp, &bounds::MeasurementNoise::default()).unwrap();
    let k = rung.controller.as_ref().unwrap();
    let cl = vp.plant.close_dynamic(k).unwrap();
    let j = lti_core::h2_norm(&cl).unwrap().powi(2);
    assert!(
        (j - rung.report.cost).abs() <= 1e-8 * j,
        "{j} vs {}",
        rung.report.cost
    );
    assert!(rung.synthesis_cost.unwrap() >= rung.report.cost * (1.0 - 1e-9));
    // More noise, higher synthesis cost (the noisy problem's optimum is monotone in θ), and
    // a worse controller on the noise-free plant is not guaranteed but the bound is.
    let d = bounds::MeasurementNoise::default();
    let loud = bounds::MeasurementNoise {
        deflection: 10.0 * d.deflection,
        rate: 10.0 * d.rate,
        acceleration: 10.0 * d.acceleration,
        velocity: 10.0 * d.velocity,
        actuator: 10.0 * d.actuator,
    };
    let r2 = bounds::full_order_rung(vp, &loud).unwrap();
    assert!(r2.synthesis_cost.unwrap() > rung.synthesis_cost.unwrap());
    assert!(r2.report.cost >= full_state_cost(vp));
}

fn full_state_cost(vp: &vehicle_models::VehiclePlant) -> f64 {
    bounds::full_state_rung(vp).unwrap().report.cost
}

/// The Riccati full-state bound equals the minimum found by BFGS over every state-feedback
/// gain on the plant that measures its state (an independent method: gradient descent on
/// eqs. 22-31 instead of the Riccati equation).
#[test]
fn full_state_bound_equals_the_bfgs_minimum_over_state_feedback() {
    let loaded = config::parse(
        &format!("{QUARTER}[cost.weights]\nactuator_force = 1e-3\n"),
        "<quarter>",
    )
    .unwrap();
    let study = suspension_study::Study::from_config(&loaded).unwrap();
    let vp = &study.points[0].plant;
    let rung = bounds::full_state_rung(vp).unwrap();
    let fs = bounds::full_state_plant(vp);
    let n = fs.plant.n_states();
    let s = FullStaticOutputFeedback::state_feedback(n, fs.plant.n_controls());
    // Start: the nominal passive gain as a state feedback, F C2.
    let f0 = &study.structure.as_dyn().gain(&study.theta0).unwrap() * &vp.plant.c2;
    let theta0 = s.theta_from_gain(&f0).unwrap();
    let mut ev = Evaluator::new(&fs.plant, &s).unwrap();
    let out = structured_h2::optimize(&mut ev, &theta0, &Settings::default()).unwrap();
    let rel = (out.cost - rung.report.cost) / rung.report.cost;
    assert!(
        rel.abs() < 1e-6,
        "BFGS {} vs Riccati {} ({rel:e})",
        out.cost,
        rung.report.cost
    );
    assert!(
        (rung.synthesis_cost.unwrap() - rung.report.cost).abs() < 1e-9 * rung.report.cost,
        "trace(B1' X B1) = {} vs evaluated {}",
        rung.synthesis_cost.unwrap(),
        rung.report.cost
    );
}

#[test]
fn effort_front_trades_performance_for_force() {
    let loaded = config::parse(QUARTER, "<quarter>").unwrap();
    let spec = quarter_spec(&loaded);
    let run = bounds::run(
        &loaded,
        &BoundsOverrides {
            front: Some(spec.front.clone()),
            skyhook: Some(false),
            ..Default::default()
        },
        None,
        &mut Silent,
    )
    .unwrap();
    let f = &run.front;
    assert_eq!(f.len(), 3);
    for w in f.windows(2) {
        // ρ decreases along the front: more force, better performance, for the bound and
        // for the structured design; the bound below the structured design at each ρ.
        assert!(w[1].effort_weight < w[0].effort_weight);
        assert!(w[1].full_state_force_rms > w[0].full_state_force_rms);
        assert!(w[1].full_state_h2 < w[0].full_state_h2);
        assert!(w[1].structured_h2 <= w[0].structured_h2 * (1.0 + 1e-9));
    }
    for p in f {
        assert!(p.full_state_cost <= p.structured_cost * (1.0 + 1e-9));
    }
    let (header, rows) = bounds::front_table(f);
    assert_eq!(rows.len(), 3);
    assert_eq!(header[0], "effort_weight");
    let doc = bounds::to_json(&run);
    assert_eq!(doc["rungs"].as_array().unwrap().len(), 4);
    assert!(doc["rungs"][2]["controller"]["order"].as_u64().unwrap() >= 4);
}

#[test]
fn bad_bounds_input_says_what_is_wrong() {
    let err = |text: &str, o: BoundsOverrides| {
        let loaded = config::parse(text, "<c>").unwrap();
        BoundsSpec::from_config(&loaded, &o)
            .unwrap_err()
            .to_string()
    };
    let e = err(
        &format!("{QUARTER}[bounds]\neffort_weight = 0.0\n"),
        Default::default(),
    );
    assert!(
        e.contains("bounds.effort_weight") && e.contains("positive control-effort weight"),
        "{e}"
    );
    let e = err(
        QUARTER,
        BoundsOverrides {
            effort_weight: Some(-1.0),
            ..Default::default()
        },
    );
    assert!(e.contains("--effort-weight"), "{e}");
    let e = err(
        &format!("{QUARTER}[bounds]\nfront = [1e-3, 0.0]\n"),
        Default::default(),
    );
    assert!(e.contains("bounds.front[1]"), "{e}");
    let e = err(
        &format!("{QUARTER}[bounds.noise]\nrate = 0.0\n"),
        Default::default(),
    );
    assert!(e.contains("bounds.noise.rate") && e.contains("D21"), "{e}");
    // An unknown key is the parser's error, with the key.
    let e = config::parse(&format!("{QUARTER}[bounds]\nrho = 1.0\n"), "<c>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("rho"), "{e}");
    // Several operating points: the bounds are for one.
    let text = "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\n\
                [[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = 20.0\n";
    let loaded = config::parse(text, "<two>").unwrap();
    let spec = BoundsSpec::from_config(&loaded, &Default::default()).unwrap();
    let e = bounds::ladder(&loaded, &spec, None, &mut Silent)
        .unwrap_err()
        .to_string();
    assert!(e.contains("one operating point"), "{e}");
}

/// A plant whose D12 is rank deficient (no effort weight, a channel whose force enters no
/// output directly) is refused by the synthesis with the condition named.
#[test]
fn full_state_bound_without_effort_weight_names_the_rank_condition() {
    let loaded = config::parse(QUARTER, "<quarter>").unwrap();
    let study = suspension_study::Study::from_config(&loaded).unwrap();
    let vp = &study.points[0].plant;
    let e = bounds::full_state_rung(vp).unwrap_err();
    let text = e.chain_message();
    assert!(
        text.contains("D12") && text.contains("full column rank"),
        "{text}"
    );
}
