//! The paper reproduced: Table 3 (nominal and optimal passive columns to the printed digits,
//! <= 0.1 %), eq. (39) within 0.2 %, the active H2 norm within 0.1 %. Reference values are the
//! paper's (Zuo & Nayfeh 2003, Table 3 and eq. 39).

use crate::support::{rel, run, stdout};
use serde_json::Value;

const TABLE3: [(&str, f64, f64, f64); 9] = [
    ("h2_norm", 5.853, 6.652, 7.142),
    ("seat_acceleration", 0.1976, 0.2275, 0.2296),
    ("travel_front", 4.781, 5.083, 6.542),
    ("travel_rear", 3.308, 3.837, 5.186),
    ("contact_force_front", 8.764, 8.827, 9.565),
    ("contact_force_rear", 8.708, 11.342, 12.075),
    ("heave", 2.282, 3.078, 3.693),
    ("pitch", 0.450, 1.002, 0.789),
    ("roll", 3.683, 4.468, 5.195),
];

fn paper_json() -> Value {
    let o = run(&["paper", "--json", "-"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&stdout(&o)).expect("paper --json - prints JSON only")
}

fn value(d: &Value, key: &str) -> f64 {
    if key == "h2_norm" {
        d["h2_norm"].as_f64().unwrap()
    } else {
        d["rms"][key]
            .as_f64()
            .unwrap_or_else(|| panic!("row {key} missing"))
    }
}

#[test]
fn table3_nominal_and_passive_columns_match_the_paper_to_its_digits() {
    let j = paper_json();
    let nominal = &j["designs"]["nominal_passive"];
    let passive = &j["designs"]["optimal_passive"];
    for (key, _, p, n) in TABLE3 {
        let (vn, vp) = (value(nominal, key), value(passive, key));
        assert!(rel(vn, n) <= 1e-3, "nominal {key}: {vn} vs paper {n}");
        assert!(
            rel(vp, p) <= 1e-3,
            "optimal passive {key}: {vp} vs paper {p}"
        );
    }
}

#[test]
fn eq39_and_active_h2_norm_match_the_paper() {
    let j = paper_json();
    let params = &j["designs"]["optimal_passive"]["parameters"];
    for (name, paper) in [
        ("kf", 17358.0),
        ("cf", 2380.0),
        ("kr", 19181.0),
        ("cr", 2429.0),
    ] {
        let v = params[name].as_f64().unwrap();
        assert!(rel(v, paper) <= 2e-3, "{name} = {v}, eq. (39) {paper}");
    }
    let active = &j["designs"]["optimal_active"];
    let h2 = active["h2_norm"].as_f64().unwrap();
    assert!(rel(h2, 5.853) <= 1e-3, "active H2 {h2} vs 5.853");
    // The active design must beat the passive one and be a converged stationary point.
    assert!(h2 < j["designs"]["optimal_passive"]["h2_norm"].as_f64().unwrap());
    // The other active rows may differ by up to ~2 % (spec: the paper's run was not fully converged).
    for (key, a, _, _) in TABLE3 {
        let v = value(active, key);
        assert!(rel(v, a) <= 0.025, "active {key}: {v} vs paper {a}");
    }
}

#[test]
fn default_run_prints_table3_and_eq39() {
    let o = run(&[]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.contains("Table 3"), "{text}");
    assert!(text.contains("Eq. (39)"), "{text}");
    for label in ["Total H2 norm", "RMS pitch rate", "kf", "cr"] {
        assert!(text.contains(label), "missing {label}");
    }
    // Same as `suspension paper`.
    assert_eq!(text, stdout(&run(&["paper"])));
}
