//! Network studies ([`suspension_study::network`]) as a program would run them: the shipped
//! examples optimized against closed forms, `[[constraints]]` against the constrained closed
//! form of a base-isolated mass, `[[designs]]` and `[reference]`, and the fields the study
//! sections name checked.

use suspension_study::network::NetworkStudy;
use suspension_study::observer::Silent;

fn example(name: &str) -> String {
    std::fs::read_to_string(crate::root().join("examples").join(name)).unwrap()
}

#[test]
fn the_tmd_example_recovers_warburtons_optimum_and_prints_it_as_reference() {
    let s = NetworkStudy::load(&crate::root().join("examples/tmd_warburton.toml")).unwrap();
    let d = s.optimize("optimized", &mut Silent).unwrap();
    assert!(d.converged());
    // Warburton (1982), undamped primary under white force, primary displacement variance:
    // f = √(1 + μ/2)/(1 + μ), ζ = √(μ(1 + 3μ/4)/(4(1 + μ)(1 + μ/2))); m1 = 1 kg, k1 = 1 N/m.
    let (m2, mu) = (0.05f64, 0.05f64);
    let f = (1.0 + mu / 2.0).sqrt() / (1.0 + mu);
    let zeta = (mu * (1.0 + 0.75 * mu) / (4.0 * (1.0 + mu) * (1.0 + mu / 2.0))).sqrt();
    let (k2, c2) = (m2 * f * f, 2.0 * zeta * m2 * f);
    let k = d.value("tmd_mount.k").unwrap();
    let c = d.value("tmd_mount.c").unwrap();
    assert!((k - k2).abs() <= 1e-6 * k2, "k {k} vs {k2}");
    assert!((c - c2).abs() <= 1e-6 * c2, "c {c} vs {c2}");
    let (name, values) = s.reference.as_ref().unwrap();
    assert!(name.contains("Warburton"));
    assert!((values[0].unwrap() - k2).abs() <= 1e-12 * k2);
    let doc = s.document(&d);
    assert_eq!(
        doc["reference"]["values"]["tmd_mount.k"],
        values[0].unwrap()
    );
    assert_eq!(doc["optimizer"]["converged"], true);
}

/// The base-isolation example with the relative displacement only constrained (weight 0):
/// `σ_rel² = q m² / (2 c k)`, `σ_acc² = q (k/(2c) + c/(2m))`; the acceleration alone is least
/// at `c = √(k m)`, so a limit `b` below `σ_rel(√(km))` is active and the optimum is
/// `c = q m² / (2 k b²)`.
#[test]
fn a_constrained_base_isolator_meets_the_closed_form() {
    let text = example("base_isolation.toml").replace("weight = 1.0e4", "weight = 0.0")
        + "\n[[constraints]]\noutput = \"relative_displacement\"\nmax_rms = 0.01\n";
    let s = NetworkStudy::parse(&text, "<constrained>").unwrap();
    let d = s.optimize("constrained", &mut Silent).unwrap();
    assert!(d.converged(), "{:?}", d.constrained);
    let (q, m, k, b) = (0.5f64, 100.0f64, 1.0e4f64, 0.01f64);
    let c_exact = q * m * m / (2.0 * k * b * b);
    let c = d.value("isolator.c").unwrap();
    assert!((c - c_exact).abs() <= 1e-5 * c_exact, "c {c} vs {c_exact}");
    assert!(d.constraints[0].active && d.constraints[0].multiplier > 0.0);
    let acc = d.rms("absolute_acceleration").unwrap();
    let acc_exact = (q * (k / (2.0 * c) + c / (2.0 * m))).sqrt();
    assert!((acc - acc_exact).abs() <= 1e-9 * acc_exact);
}

#[test]
fn designs_are_evaluated_against_the_closed_forms() {
    let text = example("base_isolation.toml")
        + "\n[[designs]]\nname = \"critical\"\nvalues = { \"isolator.c\" = 1000.0 }\n";
    let s = NetworkStudy::parse(&text, "<designs>").unwrap();
    let ds = s.evaluate_designs().unwrap();
    assert_eq!(ds.len(), 1);
    let (q, m, k, c) = (0.5f64, 100.0f64, 1.0e4f64, 1000.0f64);
    let rel = (q * m * m / (2.0 * c * k)).sqrt();
    let acc = (q * (k / (2.0 * c) + c / (2.0 * m))).sqrt();
    let d = &ds[0];
    assert!((d.rms("relative_displacement").unwrap() - rel).abs() <= 1e-10 * rel);
    assert!((d.rms("absolute_acceleration").unwrap() - acc).abs() <= 1e-10 * acc);
    // J = Σ weight σ².
    let j = 1.0e4 * rel * rel + acc * acc;
    assert!((d.cost - j).abs() <= 1e-10 * j);
}

#[test]
fn study_sections_name_what_is_wrong() {
    let base = example("base_isolation.toml");
    for (extra, needle) in [
        (
            "[[constraints]]\noutput = \"nothing\"\nmax_rms = 1.0\n",
            "constraints[0].output = \"nothing\"` names no output",
        ),
        (
            "[[constraints]]\noutput = \"relative_displacement\"\nmax_rms = -1.0\n",
            "constraints[0].max_rms = -1",
        ),
        (
            "[[designs]]\nname = \"x\"\nvalues = { \"isolator.k\" = 1.0 }\n",
            "designs[0].values.isolator.k` names no parameter",
        ),
        (
            "[reference]\nname = \"x\"\nvalues = { \"zeta\" = 1.0 }\n",
            "reference.values.zeta` names no parameter",
        ),
    ] {
        let e = NetworkStudy::parse(&format!("{base}\n{extra}"), "<bad>").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(needle), "{msg}");
        assert!(msg.starts_with("<bad>"), "{msg}");
    }
    // The network's own errors keep their field and source.
    let e = NetworkStudy::parse(&base.replace("mass = 100.0", "mass = -1.0"), "<neg>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("<neg>") && e.contains("mass"), "{e}");
}
