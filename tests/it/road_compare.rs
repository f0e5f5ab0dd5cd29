//! `suspension road compare` end to end: optimal designs with correlated and
//! with independent tracks side by side.

use crate::support::{root, run, stderr, stdout, tempdir, write};

fn json_of(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

#[test]
fn compare_optimizes_both_models_and_reports_their_road_inputs() {
    let v = json_of(&[
        "road",
        "compare",
        "examples/paper_full_car.toml",
        "--coherence-cutoff",
        "0.15",
        "--json",
        "-",
    ]);
    assert_eq!(v["coherence_cutoff_from"], "--coherence-cutoff");
    let (corr, indep) = (&v["models"][0], &v["models"][1]);
    assert_eq!(indep["model"], "independent");
    // The independent side is `suspension optimize` of the same configuration.
    let opt = json_of(&["optimize", "examples/paper_full_car.toml", "--json", "-"]);
    for (name, x) in indep["values"].as_object().unwrap() {
        let y = opt["parameters"][name].as_f64().unwrap();
        assert!(
            (x.as_f64().unwrap() / y - 1.0).abs() < 1e-12,
            "{name}: {x} vs {y}"
        );
    }
    // Road inputs, closed forms (Gr = 16e-7, Ω0 = 0.005, Ωc = 0.15 cycle/m): independent
    // tracks of variance Gr/(2Ω0) give Gr/(4Ω0) for both (q0_L ± q0_R)/2; the coherence
    // 1/(1 + (n/Ωc)²) leaves the roll input ∫ Gd (1 − γ)/2 dn = Gr/(4(Ω0 + Ωc)) and the rest
    // to heave.
    let (gr, o0, oc) = (16e-7, 0.005, 0.15);
    let close = |a: &serde_json::Value, b: f64| {
        let a = a.as_f64().unwrap();
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    };
    close(&indep["heave_input_variance"], gr / (4.0 * o0));
    close(&indep["roll_input_variance"], gr / (4.0 * o0));
    close(&corr["roll_input_variance"], gr / (4.0 * (o0 + oc)));
    close(
        &corr["heave_input_variance"],
        gr / (2.0 * o0) - gr / (4.0 * (o0 + oc)),
    );
    // The optimum moves as expected: less roll, more heave, softer, rear/front balance reversed.
    let rms = |m: &serde_json::Value, k: &str| m["rms"][k].as_f64().unwrap();
    assert!(rms(corr, "roll_rate") < 0.5 * rms(indep, "roll_rate"));
    assert!(rms(corr, "heave_velocity") > rms(indep, "heave_velocity"));
    let val = |m: &serde_json::Value, k: &str| m["values"][k].as_f64().unwrap();
    assert!(val(indep, "kr") > val(indep, "kf") && val(corr, "kr") < val(corr, "kf"));
    assert_eq!(corr["converged"], true);
    assert_eq!(indep["converged"], true);
}

#[test]
fn compare_takes_the_cutoff_from_the_model_or_the_profile_and_says_which() {
    // The example config's own correlated model; the table names it.
    let o = run(&["road", "compare", "examples/measured_road.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("Ωc from road.model"), "{text}");
    assert!(text.contains("roll input variance"), "{text}");
    // A two-track profile without a model: the fitted cutoff (`road analyze` gives 0.152).
    let d = tempdir("road-compare");
    std::fs::copy(root().join("examples/measured_road.csv"), d.join("m.csv")).unwrap();
    let cfg = write(&d, "p.toml", "[road]\nprofile = \"m.csv\"\n");
    let v = json_of(&["road", "compare", &cfg, "--json", "-"]);
    assert!(
        v["coherence_cutoff_from"]
            .as_str()
            .unwrap()
            .starts_with("fitted to"),
        "{v}"
    );
    let oc = v["coherence_cutoff"].as_f64().unwrap();
    assert!((oc / 0.152 - 1.0).abs() < 0.01, "{oc}");
    // Nothing to correlate with: an error saying what to give.
    let plain = write(&d, "b.toml", "[road]\nclass = \"B\"\n");
    let o = run(&["road", "compare", &plain]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--coherence-cutoff"), "{}", stderr(&o));
}

/// `road compare` on a one-track vehicle is an error (nothing to compare), not two identical
/// columns.
#[test]
fn compare_on_a_one_track_vehicle_is_an_error() {
    let d = tempdir("road-compare-one");
    let cfg = write(
        &d,
        "q.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\n",
    );
    let o = run(&["road", "compare", &cfg, "--coherence-cutoff", "0.15"]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(
        e.contains("nothing to compare") && e.contains("left track"),
        "{e}"
    );
}
