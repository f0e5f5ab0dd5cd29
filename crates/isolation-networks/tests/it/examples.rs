//! Every example parses and builds its plant; the optimized designs beat their starts.

use crate::common::example;

const EXAMPLES: [&str; 7] = [
    "tmd_warburton",
    "base_isolation",
    "quarter_car_inerter",
    "quarter_car_series_inerter",
    "powertrain_mounts",
    "powertrain_active_mount",
    "seat",
];

#[test]
fn every_example_builds_a_finite_stable_plant() {
    for name in EXAMPLES {
        let np = example(name).plant().unwrap();
        let j = crate::common::cost(&np, &np.theta0);
        assert!(j.is_finite() && j > 0.0, "{name}: J = {j}");
        assert_eq!(np.state_names.len(), np.plant.n_states(), "{name}");
        assert_eq!(np.param_names.len(), np.theta0.len(), "{name}");
    }
}

/// The optimum of a network from its start design.
fn optimum(np: &isolation_networks::NetworkPlant) -> (f64, Vec<f64>) {
    let mut ev = structured_h2::Evaluator::new(&np.plant, &np.structure).unwrap();
    let out =
        structured_h2::optimize(&mut ev, &np.theta0, &structured_h2::Settings::default()).unwrap();
    assert!(out.cost.is_finite(), "{:?}", out.termination);
    // An optimum that is an optimum: every shipped example converges.
    assert!(out.termination.is_converged(), "{:?}", out.termination);
    (out.cost, out.theta)
}

#[test]
fn inerters_beat_the_optimized_spring_damper() {
    for (name, law, b) in [
        ("quarter_car_inerter", "k | c | b", ", b = { start = 20.0 }"),
        (
            "quarter_car_series_inerter",
            "k | series(c, b)",
            ", b = { start = 100.0 }",
        ),
    ] {
        let text = crate::common::example_text(name);
        let np = example(name).plant().unwrap();
        let (j_b, theta) = optimum(&np);
        let spring_damper = text
            .replace(&format!("law = \"{law}\""), "law = \"k | c\"")
            .replace(b, "");
        let np0 = isolation_networks::parse(&spring_damper, "spring-damper")
            .unwrap()
            .plant()
            .unwrap();
        let (j_0, _) = optimum(&np0);
        let gain = 100.0 * (1.0 - j_b.sqrt() / j_0.sqrt());
        let v = structured_h2::GainStructure::physical_values(&np.structure, &theta);
        eprintln!(
            "{name}: ‖H‖₂ {:.6} vs spring-damper {:.6}: {gain:.3} % lower; {:?} = {v:?}",
            j_b.sqrt(),
            j_0.sqrt(),
            np.param_names
        );
        assert!(j_b < j_0 * (1.0 - 1e-6), "{name}: {j_b} vs {j_0}");
    }
}

#[test]
fn optimized_examples_improve_on_their_starts() {
    for name in [
        "powertrain_mounts",
        "powertrain_active_mount",
        "seat",
        "base_isolation",
    ] {
        let np = example(name).plant().unwrap();
        let j0 = crate::common::cost(&np, &np.theta0);
        let (j, theta) = optimum(&np);
        let v = structured_h2::GainStructure::physical_values(&np.structure, &theta);
        eprintln!(
            "{name}: J {j0:.6e} -> {j:.6e}; {:?} = {v:?}",
            np.param_names
        );
        assert!(j < j0, "{name}: {j} vs start {j0}");
        // The evaluator's cost agrees with lti-core's closed loop at the optimum.
        let jc = crate::common::cost(&np, &theta);
        assert!((jc - j).abs() < 1e-8 * j, "{name}: {jc} vs {j}");
    }
}

#[test]
fn the_active_mount_beats_the_passive_mounts() {
    let (jp, _) = optimum(&example("powertrain_mounts").plant().unwrap());
    let (ja, _) = optimum(&example("powertrain_active_mount").plant().unwrap());
    eprintln!("powertrain: passive {jp:.6e}, active {ja:.6e}");
    assert!(ja < jp, "{ja} vs {jp}");
}
