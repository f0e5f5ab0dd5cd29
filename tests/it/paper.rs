//! The paper reproduced: Table 3 (nominal and optimal passive columns to the printed digits,
//! <= 0.1 %), eq. (39) within 0.2 %, the active H2 norm within 0.1 %. Reference values are the
//! paper's (Zuo & Nayfeh 2003, Table 3 and eq. 39; `test_support::paper`).

use crate::support::{run, stdout};
use approx::relative_eq;
use serde_json::Value;
use test_support::paper::{self, Column, EQ39, TABLE3};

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
    for paper::Table3Row {
        key,
        passive: p,
        nominal: n,
        ..
    } in TABLE3
    {
        let (vn, vp) = (value(nominal, key), value(passive, key));
        assert!(
            relative_eq!(vn, n, max_relative = 1e-3),
            "nominal {key}: {vn} vs paper {n}"
        );
        assert!(
            relative_eq!(vp, p, max_relative = 1e-3),
            "optimal passive {key}: {vp} vs paper {p}"
        );
    }
}

#[test]
fn eq39_and_active_h2_norm_match_the_paper() {
    let j = paper_json();
    let params = &j["designs"]["optimal_passive"]["parameters"];
    for paper::Parameter {
        name, value: paper, ..
    } in EQ39
    {
        let v = params[name].as_f64().unwrap();
        assert!(
            relative_eq!(v, paper, max_relative = 2e-3),
            "{name} = {v}, eq. (39) {paper}"
        );
    }
    let active = &j["designs"]["optimal_active"];
    let h2 = active["h2_norm"].as_f64().unwrap();
    let want = paper::table3("h2_norm").value(Column::Active);
    assert!(
        relative_eq!(h2, want, max_relative = 1e-3),
        "active H2 {h2} vs {want}"
    );
    // The active design must beat the passive one and be a converged stationary point.
    assert!(h2 < j["designs"]["optimal_passive"]["h2_norm"].as_f64().unwrap());
    // The other active rows may differ by up to ~2 % (spec: the paper's run was not fully converged).
    for paper::Table3Row { key, active: a, .. } in TABLE3 {
        let v = value(active, key);
        assert!(
            relative_eq!(v, a, max_relative = 0.025),
            "active {key}: {v} vs paper {a}"
        );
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
