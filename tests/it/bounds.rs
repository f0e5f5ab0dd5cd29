//! `suspension bounds`: the ladder of the paper's car through the binary (table, JSON, the
//! files of `--out`), and bad options refused with status 2 and the reason.

use crate::support::{run, stderr, stdout, tempdir};

#[test]
fn bounds_of_the_paper_car_print_the_ladder_and_write_the_front() {
    let dir = tempdir("bounds-paper");
    let out = dir.join("b");
    let out_s = out.display().to_string();
    let o = run(&[
        "bounds",
        "examples/paper_full_car.toml",
        "--front",
        "1e-2,1e-3",
        "--out",
        &out_s,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for label in [
        "passive",
        "skyhook",
        "structured",
        "full_order",
        "full_state",
        "closes",
        "Control-effort front",
    ] {
        assert!(text.contains(label), "{label} missing:\n{text}");
    }
    assert!(!text.contains("FAIL"), "{text}");
    assert!(stderr(&o).contains("no control-effort weight in the config"));
    for f in [
        "ladder.csv",
        "front.csv",
        "front.svg",
        "front.png",
        "bounds.json",
    ] {
        assert!(out.join(f).is_file(), "{f} not written");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bounds.json")).unwrap()).unwrap();
    assert_eq!(doc["speed"].as_f64(), Some(30.0));
    let rungs = doc["rungs"].as_array().unwrap();
    assert_eq!(rungs.len(), 5);
    let cost = |i: usize| rungs[i]["cost"].as_f64().unwrap();
    // passive ≥ structured ≥ full-order ≥ full-state on the paper's car.
    assert!(cost(0) > cost(2) && cost(2) > cost(3) && cost(3) > cost(4));
    assert!(doc["orderings"]
        .as_array()
        .unwrap()
        .iter()
        .all(|o| o["holds"] == true));
    let gap = doc["gap_closed"].as_f64().unwrap();
    assert!(gap > 0.0 && gap < 1.0, "{gap}");
    assert_eq!(doc["front"].as_array().unwrap().len(), 2);
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    // The Table 3 rows of the passive rung are the paper's optimal passive ones, moved only by
    // the small effort weight (the default ρ = 1e-3 adds 0.6 % to J).
    let h2p = rungs[0]["rows"]["seat_acceleration"].as_f64().unwrap();
    assert!((h2p - 0.2275).abs() < 0.01, "{h2p}");
}

#[test]
fn bounds_refuse_a_zero_effort_weight_and_a_bad_front() {
    let o = run(&[
        "bounds",
        "examples/quarter_car.toml",
        "--effort-weight",
        "0",
        "--front",
        "none",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("positive control-effort weight"),
        "{}",
        stderr(&o)
    );
    let o = run(&["bounds", "examples/quarter_car.toml", "--front", "1e-3,x"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("entry 2 `x`"), "{}", stderr(&o));
}
