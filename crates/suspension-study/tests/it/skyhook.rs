//! The skyhook kinds (`skyhook`, `groundhook`, `hybrid`): the passive springs and dampers per
//! axle plus dampers on the absolute velocities of the body points (`csky<axle>`) and of the
//! wheels (`cgnd<axle>`):
//!
//! - with `csky = 0` a skyhook design is the passive design at the same `k, c` (same cost,
//!   same report);
//! - on the paper's full car (`examples/paper_full_car.toml`) the optimal skyhook cost is
//!   below the optimal passive cost;
//! - the gradients of the three kinds match central differences;
//! - on the quarter car the skyhook force is a damper on the body's absolute velocity
//!   (`∂u/∂ż_b = −csky`, closed-loop `∂z̈_b/∂ż_b` lowered by `csky/m_b`) and the groundhook
//!   one a damper from the wheel to the ground (`∂z̈_w/∂ż_w` lowered by `cgnd/m_w`);
//! - a designed seat keeps its passive parameters only; keys that do not apply are errors.

use std::collections::BTreeMap;
use suspension_study::config::parse_in;
use suspension_study::{Design, Silent, Study};

/// The study of `example` with `kind` as its structure kind (and `extra` lines after it),
/// without its `[[designs]]`.
fn study(example: &str, kind: &str, extra: &str) -> Study {
    let dir = crate::root().join("examples");
    let mut text = std::fs::read_to_string(dir.join(example)).unwrap();
    if let Some(i) = text.find("[[designs]]") {
        text.truncate(i);
    }
    let text = text.replacen(
        "[structure]\nkind = \"passive\"\n",
        &format!("[structure]\nkind = \"{kind}\"\n{extra}"),
        1,
    );
    assert!(text.contains(&format!("kind = \"{kind}\"")), "{example}");
    Study::from_config(&parse_in(&text, example, Some(&dir)).unwrap()).unwrap()
}

fn named(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
    pairs.iter().map(|&(k, v)| (k.to_string(), v)).collect()
}

fn at(s: &Study, values: &[(&str, f64)]) -> Design {
    let theta = s.theta_from_named(&s.theta0, &named(values)).unwrap();
    s.evaluate("at", &theta).unwrap()
}

const EQ39: [(&str, f64); 4] = [
    ("kf", 17358.0),
    ("cf", 2380.0),
    ("kr", 19181.0),
    ("cr", 2429.0),
];

#[test]
fn the_kinds_name_their_parameters_and_start_off_zero() {
    let sky = study("paper_full_car.toml", "skyhook", "");
    assert_eq!(sky.names, ["kf", "cf", "cskyf", "kr", "cr", "cskyr"]);
    assert_eq!(sky.units[2], "N s/m");
    let gnd = study("paper_full_car.toml", "groundhook", "");
    assert_eq!(gnd.names, ["kf", "cf", "cgndf", "kr", "cr", "cgndr"]);
    let hyb = study("paper_full_car.toml", "hybrid", "");
    assert_eq!(
        hyb.names,
        ["kf", "cf", "cskyf", "cgndf", "kr", "cr", "cskyr", "cgndr"]
    );
    // The start: the nominal passive design and 10 % of the nominal damping (θ = 0 would be
    // a stationary point of g = θ²).
    let d = sky.evaluate("start", &sky.theta0).unwrap();
    assert_eq!(d.values[1], 1306.0);
    assert!((d.values[2] - 130.6).abs() < 1e-9, "{:?}", d.values);
    assert!(d.gradient_theta.unwrap()[2] != 0.0);
    // Every point's plant measures the absolute velocities; the passive study's does not.
    let plant = &sky.points[0].plant;
    assert!(plant.spec.absolute_velocities);
    assert_eq!(plant.plant.n_measurements(), 16);
    let passive = study("paper_full_car.toml", "passive", "");
    assert_eq!(passive.points[0].plant.plant.n_measurements(), 8);
    assert!(!passive.spec.absolute_velocities);
}

#[test]
fn skyhook_with_zero_csky_is_the_passive_design() {
    let sky = study("paper_full_car.toml", "skyhook", "");
    let passive = study("paper_full_car.toml", "passive", "");
    let mut v = EQ39.to_vec();
    v.extend([("cskyf", 0.0), ("cskyr", 0.0)]);
    let (s, p) = (at(&sky, &v), at(&passive, &EQ39));
    let rel = (s.cost - p.cost).abs() / p.cost;
    assert!(rel <= 1e-12, "{} vs {} ({rel:e})", s.cost, p.cost);
    for (a, b) in s.reports[0].rows.iter().zip(&p.reports[0].rows) {
        assert_eq!(a.key, b.key);
        assert!(
            (a.value - b.value).abs() <= 1e-10 * b.value.abs(),
            "{}",
            a.key
        );
    }
    for (a, b) in s.reports[0].outputs.iter().zip(&p.reports[0].outputs) {
        assert_eq!(a.name, b.name);
        assert!((a.rms - b.rms).abs() <= 1e-10 * b.rms, "{}", a.name);
    }
    println!(
        "eq. (39) with csky = 0: J = {} (passive {}), {rel:.1e}",
        s.cost, p.cost
    );
}

#[test]
fn optimal_skyhook_is_below_optimal_passive_on_the_papers_car() {
    let optimum = |s: &Study| {
        let d = s.optimize("optimum", &s.theta0, &mut Silent).unwrap();
        assert!(d.converged(), "{}", d.termination());
        d
    };
    let p = optimum(&study("paper_full_car.toml", "passive", ""));
    let s = optimum(&study("paper_full_car.toml", "skyhook", ""));
    let (hp, hs) = (p.cost.sqrt(), s.cost.sqrt());
    println!(
        "paper car: optimal passive H2 {hp:.6} (J {:.6}), optimal skyhook H2 {hs:.6} (J {:.6}), \
         {:.2} % lower; skyhook {:?}",
        p.cost,
        s.cost,
        100.0 * (1.0 - hs / hp),
        s.names.iter().zip(&s.values).collect::<Vec<_>>()
    );
    assert!(s.cost <= p.cost * (1.0 + 1e-9), "{} > {}", s.cost, p.cost);
    // Passive dampers cannot reach the skyhook's force: it is strictly lower here.
    assert!(s.cost < p.cost * (1.0 - 1e-3));
    assert!(s.values.iter().all(|&v| v >= 0.0));
}

#[test]
fn the_gradients_of_the_three_kinds_match_central_differences() {
    for (kind, extra) in [
        ("skyhook", vec![("cskyf", 900.0), ("cskyr", 700.0)]),
        ("groundhook", vec![("cgndf", 400.0), ("cgndr", 300.0)]),
        (
            "hybrid",
            vec![
                ("cskyf", 900.0),
                ("cgndf", 400.0),
                ("cskyr", 700.0),
                ("cgndr", 300.0),
            ],
        ),
    ] {
        let s = study("paper_full_car.toml", kind, "");
        let mut start = named(&EQ39);
        start.extend(named(&extra));
        let theta = s.theta_from_named(&s.theta0, &start).unwrap();
        let grad = s.evaluate("at", &theta).unwrap().gradient.unwrap();
        let cost_at = |name: &str, v: f64| {
            let mut m = start.clone();
            m.insert(name.to_string(), v);
            let theta = s.theta_from_named(&s.theta0, &m).unwrap();
            s.evaluate("fd", &theta).unwrap().cost
        };
        let gmax = grad.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        for (i, name) in s.names.iter().enumerate() {
            let p = start[name];
            let central = |h: f64| (cost_at(name, p + h) - cost_at(name, p - h)) / (2.0 * h);
            // Richardson: the h² term of the central difference cancels.
            let h = 1e-2 * p;
            let fd = (4.0 * central(h / 2.0) - central(h)) / 3.0;
            let err = (grad[i] - fd).abs() / fd.abs().max(1e-3 * gmax);
            assert!(
                err <= 1e-6,
                "{kind}, {name}: {} vs {fd} (relative error {err:e})",
                grad[i]
            );
        }
        println!("{kind}: gradient {:?}", grad);
    }
}

/// On the quarter car: `u = k d + c ḋ − csky ż_b + cgnd ż_w`; the closed loop's body
/// acceleration row loses `csky/m_b` on the body velocity, the wheel's loses `cgnd/m_w` on the
/// wheel velocity (both dampers take energy out).
#[test]
fn on_the_quarter_car_the_hooks_are_dampers_to_the_inertial_frame() {
    let s = study("quarter_car.toml", "hybrid", "");
    assert_eq!(s.names, ["k", "c", "csky", "cgnd"]);
    let plant = &s.points[0].plant;
    let v = &plant.vehicle;
    let nq = v.n_dof();
    let hb = v.heave_dof.unwrap();
    let hw = v.contacts[0].wheel_dof;
    let (mb, mw) = (v.m[(hb, hb)], v.m[(hw, hw)]);
    let (csky, cgnd) = (2500.0, 800.0);
    let base = [("k", 20000.0), ("c", 1300.0)];
    let design = |sky: f64, gnd: f64| {
        let mut vals = base.to_vec();
        vals.extend([("csky", sky), ("cgnd", gnd)]);
        at(&s, &vals)
    };
    let (d0, ds, dg) = (design(0.0, 0.0), design(csky, 0.0), design(0.0, cgnd));
    let g = &plant.plant;
    // The force's gain on the states: (F − F0) C2 is −csky on the body velocity.
    let sky_u = (&ds.gain - &d0.gain) * &g.c2;
    let gnd_u = (&dg.gain - &d0.gain) * &g.c2;
    for j in 0..g.n_states() {
        let want_sky = if j == nq + hb { -csky } else { 0.0 };
        let want_gnd = if j == nq + hw { cgnd } else { 0.0 };
        assert!((sky_u[(0, j)] - want_sky).abs() <= 1e-9 * csky, "state {j}");
        assert!((gnd_u[(0, j)] - want_gnd).abs() <= 1e-9 * cgnd, "state {j}");
    }
    let a = |d: &Design| g.close_static(&d.gain).unwrap().a().clone();
    let (a0, a_s, a_g) = (a(&d0), a(&ds), a(&dg));
    let (rb, rw) = (nq + hb, nq + hw);
    assert!(((a_s[(rb, rb)] - a0[(rb, rb)]) + csky / mb).abs() <= 1e-9 * csky / mb);
    assert!(((a_s[(rw, rb)] - a0[(rw, rb)]) - csky / mw).abs() <= 1e-9 * csky / mw);
    assert!(((a_g[(rw, rw)] - a0[(rw, rw)]) + cgnd / mw).abs() <= 1e-9 * cgnd / mw);
    assert!(((a_g[(rb, rw)] - a0[(rb, rw)]) - cgnd / mb).abs() <= 1e-9 * cgnd / mb);
    // Stable for any nonnegative hook damping, and the hooks lower what they act on: the
    // skyhook the body's heave velocity, the groundhook the tyre force.
    for (sky, gnd) in [(1e4, 0.0), (0.0, 1e4), (3e4, 3e4)] {
        let d = design(sky, gnd);
        assert!(d.stability[0].is_stable(), "csky {sky}, cgnd {gnd}");
    }
    let rms = |d: &Design, n: &str| d.reports[0].rms(n).unwrap();
    assert!(rms(&ds, "heave_velocity") < rms(&d0, "heave_velocity"));
    let tyre = &v.contacts[0].name;
    let t = format!("tyre_force[{tyre}]");
    assert!(rms(&dg, &t) < rms(&d0, &t));
}

#[test]
fn designed_seats_keep_their_passive_parameters_and_other_keys_are_refused() {
    let s = study("paper_full_car.toml", "skyhook", "design_seats = true\n");
    assert_eq!(
        s.names,
        [
            "kf",
            "cf",
            "cskyf",
            "kr",
            "cr",
            "cskyr",
            "kp_driver",
            "cp_driver"
        ]
    );
    let plant = &s.points[0].plant;
    assert_eq!(plant.absolute_velocity_measurements(4), None);
    assert_eq!(plant.plant.n_measurements(), 2 * 5 + 2 * 4);
    let d = s.evaluate("start", &s.theta0).unwrap();
    assert!(d.cost.is_finite());
    let dir = crate::root().join("examples");
    let text = std::fs::read_to_string(dir.join("paper_full_car.toml")).unwrap();
    let text = &text[..text.find("[[designs]]").unwrap()];
    for (extra, says) in [
        ("tie_damping_ratio = true\n", "tie_damping_ratio"),
        ("[structure.bounds]\ncskyf = [-100.0, 1000.0]\n", "negative"),
    ] {
        let t = text.replacen(
            "[structure]\nkind = \"passive\"\n",
            &format!("[structure]\nkind = \"skyhook\"\n{extra}"),
            1,
        );
        let e = Study::from_config(&parse_in(&t, "f", Some(&dir)).unwrap()).unwrap_err();
        let m = e.chain_message();
        assert!(m.contains(says), "{extra}: {m}");
    }
    let t = format!("{text}\n[start]\ngain = [[1.0]]\n").replacen(
        "kind = \"passive\"",
        "kind = \"groundhook\"",
        1,
    );
    let e = Study::from_config(&parse_in(&t, "f", Some(&dir)).unwrap()).unwrap_err();
    assert!(
        e.chain_message().contains("start.gain"),
        "{}",
        e.chain_message()
    );
}

/// `examples/quarter_car_skyhook.toml`: its designs evaluate, the hybrid optimum beats both,
/// and the force weight puts `actuator_force[..]` in the cost.
#[test]
fn the_quarter_car_skyhook_example_runs() {
    let path = crate::root().join("examples/quarter_car_skyhook.toml");
    let loaded = suspension_study::config::load(&path).unwrap();
    let s = Study::from_config(&loaded).unwrap();
    assert_eq!(s.names, ["k", "c", "csky", "cgnd"]);
    let plant = &s.points[0].plant;
    assert!(plant
        .cost_names
        .iter()
        .any(|n| n.starts_with("actuator_force[")));
    let designs = s.evaluate_designs(&loaded).unwrap();
    assert_eq!(designs.len(), 2);
    let d = s.optimize("optimum", &s.theta0, &mut Silent).unwrap();
    assert!(d.converged(), "{}", d.termination());
    for other in &designs {
        assert!(d.cost <= other.cost, "{} vs {}", d.cost, other.name);
    }
    println!(
        "quarter-car hybrid: J passive nominal {:.4}, skyhook 3000 {:.4}, optimum {:.4} at {:?}",
        designs[0].cost,
        designs[1].cost,
        d.cost,
        d.names.iter().zip(&d.values).collect::<Vec<_>>()
    );
}

/// `freqresp`'s default designs for a skyhook kind: nominal, the skyhook optimum ("optimal")
/// and the active optimum (started from the skyhook optimum's passive part), each a gain on
/// the plant with the absolute velocities.
#[test]
fn freqresp_compares_the_skyhook_optimum_with_the_active_one() {
    use suspension_study::freqresp::{designs, response, Budget};
    let dir = crate::root().join("examples");
    let text = std::fs::read_to_string(dir.join("half_car_pitch.toml")).unwrap();
    let text = text.replacen("kind = \"passive\"", "kind = \"skyhook\"", 1);
    let loaded = parse_in(&text, "half car", Some(&dir)).unwrap();
    let s = Study::from_config(&loaded).unwrap();
    let budget = Budget::new(None).unwrap();
    let d = designs(&loaded, &s, true, &budget, &mut Silent).unwrap();
    let names: Vec<&str> = d.iter().map(|g| g.name.as_str()).collect();
    assert_eq!(names, ["nominal", "optimal", "optimal active"]);
    let ny = s.points[0].plant.plant.n_measurements();
    assert!(d.iter().all(|g| g.gain.ncols() == ny));
    let r = response(&s, &d, &[0], &[1.0, 10.0], &budget, &mut Silent).unwrap();
    assert!(r
        .magnitude
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .all(|m| m.is_finite()));
}
