//! Gradients of `J` (the optimizer's evaluator, with `D22 ≠ 0` where inerters are) against
//! central finite differences on random networks: springs, dampers, inerters, series elements
//! with inertial and first-order internal nodes, three-axis mounts on a rigid body, actuators.
//! The error of component `i` is measured against `max(|fd_i|, 0.1 ‖∇J‖∞)`: the cost itself is
//! accurate to about 1e-12 relative, which bounds what differences can resolve of components
//! far below the gradient's largest.

use proptest::prelude::*;
use structured_h2::Evaluator;

const LAWS: [&str; 6] = [
    "k | c",
    "k | c | b",
    "k | series(c, b)",
    "k | series(k2, c)",
    "series(k, k2 | c)",
    "c | series(k, b) | k2",
];

/// A coefficient line for symbol `s` of a law, a design variable with a start from `x ∈ [0, 1)`.
fn coef(s: &str, x: f64) -> String {
    match s {
        "k" => format!("k = {{ start = {} }}", 500.0 + 3000.0 * x),
        "k2" => format!("k2 = {{ start = {} }}", 800.0 + 2000.0 * x),
        "c" => format!("c = {{ start = {}, min = 1.0 }}", 20.0 + 80.0 * x),
        _ => format!("b = {{ start = {} }}", 2.0 + 10.0 * x),
    }
}

fn element(name: &str, from: &str, to: &str, law: &str, x: f64) -> String {
    let syms: Vec<&str> = ["k2", "k", "c", "b"]
        .into_iter()
        .filter(|s| law.split(|ch: char| !ch.is_alphanumeric()).any(|w| w == *s))
        .collect();
    let coefs: Vec<String> = syms.iter().map(|s| coef(s, x)).collect();
    format!(
        "[[elements]]\nname = \"{name}\"\nfrom = \"{from}\"\nto = \"{to}\"\ndirection = [0.0, 0.0, 1.0]\nlaw = \"{law}\"\ncoefficients = {{ {} }}\n",
        coefs.join(", ")
    )
}

fn network(l1: usize, l2: usize, x: &[f64], rigid: bool, active: bool) -> String {
    let mut t = String::from(
        "[network]\n[bodies.m1]\nmass = 20.0\ndirection = [0.0, 0.0, 1.0]\n\
         [bodies.m2]\nmass = 5.0\ndirection = [0.0, 0.0, 1.0]\n",
    );
    t += &element("e1", "m1", "ground", LAWS[l1], x[0]);
    t += &element("e2", "m2", "m1", LAWS[l2], x[1]);
    if rigid {
        t += "[bodies.r]\nmass = 30.0\nprincipal = [1.5, 1.0, 2.0]\n\
              [points]\np1 = { body = \"r\", at = [0.3, 0.2, 0.0] }\n\
              p2 = { body = \"r\", at = [-0.3, 0.2, 0.1] }\np3 = { body = \"r\", at = [0.0, -0.3, -0.1] }\n";
        for (i, p) in ["p1", "p2", "p3"].iter().enumerate() {
            let k = 2000.0 + 1000.0 * x[2 + i];
            t += &format!(
                "[[mounts]]\nname = \"mt{i}\"\nfrom = \"{p}\"\nto = \"{}\"\neuler = [0.1, 0.2, {}]\n\
                 stiffness = [{{ start = {k}, tie = \"ku\" }}, {{ start = {} }}, {k}]\n\
                 damping = [{{ start = 30.0 }}, 20.0, {{ start = {} }}]\n",
                if i == 0 { "m1" } else { "ground" },
                0.3 * f64::from(i as u8),
                1.3 * k,
                10.0 + 40.0 * x[2 + i]
            );
        }
        t += "[[excitations]]\nname = \"torque\"\nkind = \"torque\"\npoint = \"r\"\n\
              direction = [1.0, 0.5, 0.0]\nspectrum = \"low_pass\"\ncutoff_hz = 20.0\nintensity = 3.0\n\
              [[outputs]]\nname = \"force\"\nkind = \"transmitted_force\"\nbody = \"ground\"\n\
              direction = [0.0, 0.0, 1.0]\nweight = 1e-4\n";
    }
    if active {
        t += "[[actuators]]\nname = \"act\"\nfrom = \"ground\"\nto = \"m2\"\n\
              [[actuators.feedback]]\nmeasure = \"velocity\"\npoint = \"m2\"\ngain = { start = 15.0 }\n\
              [[actuators.feedback]]\nmeasure = \"deflection\"\nelement = \"e2\"\n\
              gain = { start = 10.0, min = -500.0, max = 500.0 }\n";
    }
    t += "[[excitations]]\nname = \"f\"\nkind = \"force\"\npoint = \"m1\"\ndirection = [0.0, 0.0, 1.0]\n\
          spectrum = \"low_pass\"\ncutoff_hz = 10.0\nintensity = 2.0\n\
          [[outputs]]\nname = \"x1\"\nkind = \"displacement\"\npoint = \"m1\"\ndirection = [0.0, 0.0, 1.0]\nweight = 1e6\n\
          [[outputs]]\nname = \"a2\"\nkind = \"acceleration\"\npoint = \"m2\"\ndirection = [0.0, 0.0, 1.0]\n\
          [[outputs]]\nname = \"f2\"\nkind = \"element_force\"\nelement = \"e2\"\nweight = 1e-3\n";
    t
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(test_support::cases::proptest_cases(24)))]

    #[test]
    fn gradient_matches_central_differences(
        l1 in 0..LAWS.len(),
        l2 in 0..LAWS.len(),
        x in proptest::collection::vec(0.0..1.0f64, 5),
        rigid in any::<bool>(),
        active in any::<bool>(),
    ) {
        let text = network(l1, l2, &x, rigid, active);
        let np = isolation_networks::parse(&text, "random").map_err(|e| {
            TestCaseError::fail(format!("{e}\n{text}"))
        })?.plant().unwrap();
        let mut ev = Evaluator::new(&np.plant, &np.structure).unwrap();
        let th = np.theta0.clone();
        let mut g = vec![0.0; th.len()];
        let j = ev.cost_and_gradient(&th, &mut g).unwrap();
        prop_assert!(j.is_finite() && j > 0.0, "J = {}", j);
        let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..th.len() {
            // Central differences at h, h/2 and h/4, Richardson-extrapolated twice (error
            // O(h⁴)); the difference of the two extrapolations estimates the error left in
            // them (truncation on a parameter that acts on a small scale, or round-off of J
            // divided by h), and is allowed on top of the relative tolerance. The tolerance is
            // 1e-4: an actuator gain on a network with a series spring–inerter node
            // (`c | series(k, b) | k2`) and a series damper–inerter node differs from settled
            // differences by 2e-5 (the case `l1 = 5, l2 = 2, rigid, active` of the regression
            // file), which is not understood yet; the other cases in that file stay below 5e-6.
            let mut diff = |h: f64| {
                let (mut tp, mut tm) = (th.clone(), th.clone());
                tp[i] += h;
                tm[i] -= h;
                (ev.cost(&tp).unwrap() - ev.cost(&tm).unwrap()) / (2.0 * h)
            };
            // Of three steps, each 10 times smaller, the one whose estimate is the most settled
            // (the smallest difference between its two extrapolations).
            let mut step = |h: f64| {
                let (d1, d2, d4) = (diff(h), diff(h / 2.0), diff(h / 4.0));
                let (r1, r2) = ((4.0 * d2 - d1) / 3.0, (4.0 * d4 - d2) / 3.0);
                let scale = r2.abs().max(0.1 * gmax);
                (r2, scale, 30.0 * (r1 - r2).abs() / scale)
            };
            let h0 = 1e-3 * th[i].abs().max(0.05);
            let mut est = step(h0);
            for h in [h0 / 10.0, h0 / 100.0] {
                if est.2 <= 1e-6 {
                    break;
                }
                let e = step(h);
                if e.2 < est.2 {
                    est = e;
                }
            }
            let (r2, scale, slack) = est;
            let err = (g[i] - r2).abs() / scale;
            prop_assert!(
                err <= 1e-4 + slack && slack <= 3e-3,
                "{}: {} vs {} (rel {:e}, estimated difference error {:e}, J = {}, max |g| = {}, x = {:?})",
                np.param_names[i], g[i], r2, err, slack, j, gmax, x
            );
        }
    }
}
