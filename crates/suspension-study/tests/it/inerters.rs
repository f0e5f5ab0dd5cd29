//! Inerters at the corners (`examples/full_car_inerter.toml`: the paper's full car with an
//! inerter at each wheel), against the optimal passive spring–damper design on the same
//! weights (`examples/paper_full_car.toml`):
//!
//! - on the paper's problem the optimal inertances are zero: the tyre-force terms, which an
//!   inerter (more effective wheel mass) raises, dominate the cost, and the optimum is the
//!   spring–damper optimum of eq. (39);
//! - with stiff springs (a 3 cm static-deflection limit on both cars) the inerters lower the
//!   optimal H2 norm strictly;
//! - the gradient with respect to the inertances `bf`, `br` matches central differences.

use std::collections::BTreeMap;
use suspension_study::config::parse_in;
use suspension_study::{Design, Silent, Study};

/// The study of an example, with `extra` lines added to its `[structure]` section (and then
/// without its `[[designs]]`, which may lie outside the bounds `extra` sets).
fn study(example: &str, extra: &str) -> Study {
    let dir = crate::root().join("examples");
    let mut text = std::fs::read_to_string(dir.join(example)).unwrap();
    if let (false, Some(i)) = (extra.is_empty(), text.find("[[designs]]")) {
        text.truncate(i);
    }
    let text = text.replacen(
        "[structure]\nkind = \"passive\"\n",
        &format!("[structure]\nkind = \"passive\"\n{extra}"),
        1,
    );
    Study::from_config(&parse_in(&text, example, Some(&dir)).unwrap()).unwrap()
}

fn optimum(s: &Study) -> Design {
    let d = s.optimize("optimum", &s.theta0, &mut Silent).unwrap();
    assert!(d.converged(), "{}", d.termination());
    d
}

fn named(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
    pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect()
}

#[test]
fn on_the_papers_problem_the_optimal_inertances_are_zero() {
    let inerter = study("full_car_inerter.toml", "");
    assert_eq!(inerter.names, ["kf", "cf", "bf", "kr", "cr", "br"]);
    assert_eq!(inerter.units[2], "kg");
    let passive = study("paper_full_car.toml", "");
    let (b, p) = (optimum(&inerter), optimum(&passive));
    assert!(b.values[2] < 1e-6 && b.values[5] < 1e-6, "{:?}", b.values);
    let (h_b, h_p) = (b.cost.sqrt(), p.cost.sqrt());
    assert!((h_b - h_p).abs() <= 1e-8 * h_p, "{h_b} vs {h_p}");
    // With zero inertances the inerter car is the spring–damper car; a small inerter at
    // eq. (39) lowers the seat acceleration and raises every tyre force, and the cost.
    let eq39 = [
        ("kf", 17358.0),
        ("cf", 2380.0),
        ("kr", 19181.0),
        ("cr", 2429.0),
    ];
    let at = |b: f64| {
        let mut v = named(&eq39);
        v.extend(named(&[("bf", b), ("br", b)]));
        let theta = inerter.theta_from_named(&inerter.theta0, &v).unwrap();
        inerter.evaluate("eq. (39)", &theta).unwrap()
    };
    let theta39 = passive
        .theta_from_named(&passive.theta0, &named(&eq39))
        .unwrap();
    let reference = passive.evaluate("eq. (39)", &theta39).unwrap();
    let (zero, small) = (at(0.0), at(10.0));
    assert!((zero.cost - reference.cost).abs() <= 1e-10 * reference.cost);
    let (r0, r1) = (&zero.reports[0], &small.reports[0]);
    let seat = "seat_acceleration[driver]";
    assert!(r1.rms(seat).unwrap() < r0.rms(seat).unwrap());
    for w in ["fl", "fr", "rl", "rr"] {
        let t = format!("tyre_force[{w}]");
        assert!(r1.rms(&t).unwrap() > r0.rms(&t).unwrap(), "{t}");
    }
    assert!(small.cost > zero.cost);
}

#[test]
fn with_stiff_springs_inerters_lower_the_optimal_h2_norm() {
    let sag = "max_sag = 0.03\n";
    let b = optimum(&study("full_car_inerter.toml", sag));
    let p = optimum(&study("paper_full_car.toml", sag));
    let (h_b, h_p) = (b.cost.sqrt(), p.cost.sqrt());
    let lower = 100.0 * (1.0 - h_b / h_p);
    eprintln!(
        "max_sag 3 cm: H2 passive {h_p:.6}, with inerters {h_b:.6} ({lower:.3} % lower); {:?}",
        b.names.iter().zip(&b.values).collect::<Vec<_>>()
    );
    assert!(h_b < h_p * (1.0 - 5e-3), "{h_b} is not below {h_p}");
    // The front inertance is designed (away from zero), within the hardware range.
    assert!(b.values[2] > 10.0 && b.values[2] < 2000.0, "{:?}", b.values);
}

#[test]
fn the_gradient_in_the_inertances_matches_central_differences() {
    let s = study("full_car_inerter.toml", "");
    let start = named(&[("bf", 180.0), ("br", 70.0)]);
    let theta = s.theta_from_named(&s.theta0, &start).unwrap();
    let grad = s.evaluate("at", &theta).unwrap().gradient.unwrap();
    let cost_at = |name: &str, v: f64| {
        let mut m = start.clone();
        m.insert(name.to_string(), v);
        let theta = s.theta_from_named(&s.theta0, &m).unwrap();
        s.evaluate("fd", &theta).unwrap().cost
    };
    for (i, name) in [(2, "bf"), (5, "br")] {
        let p = start[name];
        let central = |h: f64| (cost_at(name, p + h) - cost_at(name, p - h)) / (2.0 * h);
        // Richardson: the h² term of the central difference cancels.
        let h = 1e-2 * p;
        let fd = (4.0 * central(h / 2.0) - central(h)) / 3.0;
        let rel = (grad[i] - fd).abs() / fd.abs();
        eprintln!(
            "dJ/d{name}: analytic {:e}, differences {fd:e}, relative error {rel:e}",
            grad[i]
        );
        assert!(
            rel <= 1e-6,
            "{name}: {} vs {fd} (relative error {rel:e})",
            grad[i]
        );
    }
}
