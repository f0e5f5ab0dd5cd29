//! Numerics of `suspension plant` end to end: a badly scaled plant
//! gives the unscaled plant's optimum (the evaluator balances it, the JSON says so in
//! `conditioning`); `--structure full` with `D12 ≠ 0` and `D21 ≠ 0` searches the subspace where
//! `D12 F D21` stays zero, and says so, or refuses with the reason; a start whose `D12 F D21`
//! is round-off is not refused as a feedthrough.

use crate::support::{run, stderr, stdout, tempdir, write};
use serde_json::{json, Value};

fn rows(m: &[Vec<f64>]) -> Value {
    json!(m)
}

/// `examples/plant.json` (a quarter car, 5 states) with its states rescaled by
/// `T = diag(logspace(−s, s, 5))`: `A → T A T⁻¹`, `B → T B`, `C → C T⁻¹`.
fn scaled_example(s: f64) -> String {
    let text = std::fs::read_to_string(crate::support::root().join("examples/plant.json")).unwrap();
    let mut p: Value = serde_json::from_str(&text).unwrap();
    let get =
        |p: &Value, k: &str| -> Vec<Vec<f64>> { serde_json::from_value(p[k].clone()).unwrap() };
    let n = 5;
    let t: Vec<f64> = (0..n)
        .map(|k| 10f64.powf(-s + 2.0 * s * k as f64 / (n - 1) as f64))
        .collect();
    let a = get(&p, "A");
    let a: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| t[i] * a[i][j] / t[j]).collect())
        .collect();
    p["A"] = rows(&a);
    for k in ["B1", "B2"] {
        let b = get(&p, k);
        let b: Vec<Vec<f64>> = b
            .iter()
            .enumerate()
            .map(|(i, r)| r.iter().map(|v| t[i] * v).collect())
            .collect();
        p[k] = rows(&b);
    }
    for k in ["C1", "C2"] {
        let c = get(&p, k);
        let c: Vec<Vec<f64>> = c
            .iter()
            .map(|r| r.iter().enumerate().map(|(j, v)| v / t[j]).collect())
            .collect();
        p[k] = rows(&c);
    }
    p.to_string()
}

fn plant_json(args: &[&str]) -> Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

/// The quarter car rescaled by 1e±4 and 1e±6 reaches the unscaled optimum to 1e-9 and
/// its report says it was balanced; unscaled, it is not. (Before: wrong in the 4th digit, and
/// at 1e±6 "the start does not stabilize".)
#[test]
fn badly_scaled_plant_gives_the_unscaled_optimum() {
    let dir = tempdir("scaled-plant");
    let base = plant_json(&[
        "plant",
        "examples/plant.json",
        "--structure",
        "examples/structure.json",
        "--json",
        "-",
    ]);
    assert_eq!(base["conditioning"]["balanced"], json!(false));
    assert_eq!(base["conditioning"]["reliable"], json!(true));
    let h_ref = base["h2_norm"].as_f64().unwrap();
    for s in [4.0, 6.0] {
        let path = write(&dir, &format!("scaled{s}.json"), &scaled_example(s));
        let r = plant_json(&[
            "plant",
            &path,
            "--structure",
            "examples/structure.json",
            "--json",
            "-",
        ]);
        let h = r["h2_norm"].as_f64().unwrap();
        assert!(((h - h_ref) / h_ref).abs() < 1e-9, "1e±{s}: {h} vs {h_ref}");
        for k in ["k", "c"] {
            let (a, b) = (
                r["parameters"][k].as_f64().unwrap(),
                base["parameters"][k].as_f64().unwrap(),
            );
            assert!(((a - b) / b).abs() < 1e-6, "1e±{s}: {k} {a} vs {b}");
        }
        let c = &r["conditioning"];
        assert_eq!(c["balanced"], json!(true), "{c}");
        assert!(c["balancing_span"].as_f64().unwrap() > 1e4, "{c}");
        assert_eq!(c["reliable"], json!(true), "{c}");
        assert_eq!(r["converged"], json!(true));
    }
}

/// A 2-state plant with two controls, two noisy measurements (`D21 = 0.1 I`) and `D12` whose
/// only nonzero column is control 0's: `D12 F D21 = 0` iff row 0 of `F` is zero.
fn noisy_plant(d12: Value, c1: Value) -> String {
    json!({
        "A": [[-1.0, 0.5], [-0.3, -2.0]],
        "B1": [[1.0, 0.0], [0.0, 1.0]],
        "B2": [[1.0, 0.0], [0.0, 1.0]],
        "C1": c1,
        "D12": d12,
        "C2": [[1.0, 0.0], [0.0, 1.0]],
        "D21": [[0.1, 0.0], [0.0, 0.1]],
        "start_gain": [[0.0, 0.0], [0.1, 0.0]]
    })
    .to_string()
}

/// `--structure full` with `D21 ≠ 0` ended `LineSearchFailed after 0 iterations` with
/// exit 0; now it searches the feedthrough-free subspace (row 1 of `F` here), says so on
/// standard error and in the table, converges, keeps row 0 at zero, and reports the gain.
#[test]
fn full_structure_with_d21_searches_the_feedthrough_free_subspace() {
    let dir = tempdir("d21-full");
    let p = write(
        &dir,
        "p.json",
        &noisy_plant(
            json!([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]),
            json!([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]),
        ),
    );
    let o = run(&["plant", &p, "--structure", "full", "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2-dimensional subspace"),
        "{}",
        stderr(&o)
    );
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["converged"], json!(true), "{j}");
    assert!(j["iterations"].as_u64().unwrap() > 0, "{j}");
    assert_eq!(j["feedthrough_free_subspace"], json!(2));
    let gain: Vec<Vec<f64>> = serde_json::from_value(j["gain"].clone()).unwrap();
    assert!(gain[0].iter().all(|v| v.abs() < 1e-14), "{gain:?}");
    assert!(gain[1].iter().any(|v| v.abs() > 1e-3), "{gain:?}");
    let table = run(&["plant", &p, "--structure", "full"]);
    assert!(stdout(&table).contains("subspace"), "{}", stdout(&table));
}

/// When both controls feed through (`D12` of full column rank) no direction keeps
/// `D12 F D21 = 0`: exit 2 with the reason.
#[test]
fn full_structure_with_no_feedthrough_free_direction_is_refused() {
    let dir = tempdir("d21-refused");
    let p = write(
        &dir,
        "p.json",
        &noisy_plant(
            json!([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            json!([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]]),
        ),
    );
    let o = run(&["plant", &p, "--structure", "full"]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(e.contains("D12 F D21") && e.contains("p.json"), "{e}");
}

/// A start whose `D12 F D21` is `0.1·3 − 0.3·1 = 5.6e-17` in floating point (zero in
/// exact arithmetic) was refused as a direct feedthrough; it is evaluated. A start with a real
/// feedthrough (1e-9 of the terms) is still refused.
#[test]
fn round_off_feedthrough_at_the_start_is_accepted() {
    let dir = tempdir("roundoff-dc");
    assert_ne!(0.1f64 * 3.0 - 0.3, 0.0);
    let plant = json!({
        "A": [[-1.0, 0.5], [-0.3, -2.0]],
        "B1": [[1.0], [0.5]],
        "B2": [[0.2], [0.1]],
        "C1": [[1.0, 0.0], [0.0, 0.0]],
        "D12": [[0.0], [1.0]],
        "C2": [[1.0, 0.0], [0.0, 1.0]],
        "D21": [[0.1], [0.3]],
    });
    let p = write(&dir, "p.json", &plant.to_string());
    let structure = |start: f64| {
        json!({ "parameters": [
            { "name": "s", "entries": [[0, 0, 3.0], [0, 1, -1.0]], "start": start, "transform": "fixed" },
            { "name": "t", "entries": [[0, 0, 1.0]], "start": 0.0, "transform": "fixed" }
        ]})
        .to_string()
    };
    let s = write(&dir, "s.json", &structure(1.0));
    let o = run(&["plant", &p, "--structure", &s, "--evaluate", "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let h = j["h2_norm"].as_f64().expect("a finite H2 norm");
    assert!(h > 0.0 && h.is_finite());
    // F = [3 + 3e-9, -1]: D12 F D21 = 3e-10, a genuine feedthrough.
    let bad = json!({ "parameters": [
        { "name": "s", "entries": [[0, 0, 3.0], [0, 1, -1.0]], "start": 1.0, "transform": "fixed" },
        { "name": "t", "entries": [[0, 0, 1.0]], "start": 3e-9, "transform": "fixed" }
    ]});
    let s = write(&dir, "bad.json", &bad.to_string());
    let o = run(&["plant", &p, "--structure", &s, "--evaluate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("feedthrough"), "{}", stderr(&o));
}

/// All `termination` strings anywhere in a JSON document.
fn terminations(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if k == "termination" {
                    if let Some(s) = x.as_str() {
                        out.push(s.to_string());
                    }
                }
                terminations(x, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| terminations(x, out)),
        _ => {}
    }
}

/// `examples/half_car_pitch.toml` at low speeds, where the optimum drives the rear spring (at
/// 5 m/s both springs) to zero and the body mode becomes marginal, ends `StabilityBoundary`
/// (not `LineSearchFailed`), through `optimize` (the example's
/// `[[road.points]]` replaced by one speed) and through `sweep` at two speeds.
#[test]
fn half_car_pitch_at_low_speed_ends_on_the_stability_boundary() {
    let dir = tempdir("half-car-boundary");
    let text = std::fs::read_to_string(crate::support::root().join("examples/half_car_pitch.toml"))
        .unwrap();
    let head = &text[..text.find("[[road.points]]").unwrap()];
    let cfg = format!("{head}speed = 10.0\n\n[structure]\nkind = \"passive\"\n");
    let cfg = write(&dir, "half10.toml", &cfg);
    let o = run(&["optimize", &cfg, "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let mut t = Vec::new();
    terminations(&j, &mut t);
    assert_eq!(t, ["StabilityBoundary"], "{j}");

    let out = dir.join("sweep");
    let o = run(&[
        "sweep",
        "examples/half_car_pitch.toml",
        "--speeds",
        "5,10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let mut t = Vec::new();
    terminations(&j, &mut t);
    assert!(
        !t.is_empty() && t.iter().all(|s| s == "StabilityBoundary"),
        "{t:?}"
    );
}

/// With a structure file: a parameter that can only change `D12 F D21` cannot move
/// (every step is a feedthrough); the run says why on standard error instead of a bare
/// `LineSearchFailed after 0 iterations`.
#[test]
fn structure_file_stuck_on_the_feedthrough_says_why() {
    let dir = tempdir("d21-linear");
    let p = write(
        &dir,
        "p.json",
        &noisy_plant(
            json!([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]),
            json!([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]),
        ),
    );
    let s = write(
        &dir,
        "s.json",
        &json!({ "parameters": [{ "name": "a", "entries": [[0, 0, 1.0]], "start": 0.0 }] })
            .to_string(),
    );
    let o = run(&["plant", &p, "--structure", &s]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no step was possible") && stderr(&o).contains("--structure full"),
        "{}",
        stderr(&o)
    );
}
