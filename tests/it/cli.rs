//! Every subcommand on the shipped example configs, JSON parsed and checked, and a snapshot of
//! the main table's layout (numbers masked, so it checks the layout, not the digits).

use crate::support::{run, stderr, stdout, tempdir, write};
use approx::relative_eq;
use serde_json::Value;
use test_support::paper::{self, Column, EQ39};

fn json_of(args: &[&str]) -> Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&o)))
}

fn check_design_json(j: &Value) {
    for key in ["objective", "parameters", "iterations", "termination"] {
        assert!(j.get(key).is_some(), "missing key {key} in {j}");
    }
    assert!(j["objective"]["cost"].as_f64().unwrap() > 0.0);
    // One operating point (or a plant): its block is also at the top level.
    if j.get("points")
        .is_none_or(|p| p.as_array().unwrap().len() == 1)
    {
        assert!(j["h2_norm"].as_f64().unwrap() > 0.0);
        if let Some(p) = j.get("points") {
            assert_eq!(j["rms"], p[0]["rms"]);
        }
    }
}

#[test]
fn optimize_every_example_config() {
    for cfg in [
        "examples/paper_full_car.toml",
        "examples/quarter_car.toml",
        "examples/half_car_pitch.toml",
        "examples/three_axle_truck.toml",
    ] {
        let j = json_of(&["optimize", cfg, "--json", "-"]);
        check_design_json(&j);
        // The optimum is no worse than the start (evaluated separately).
        let e = json_of(&["evaluate", cfg, "--json", "-"]);
        let start_cost = match &e {
            Value::Array(v) => v[0]["objective"]["cost"].as_f64().unwrap(),
            v => v["objective"]["cost"].as_f64().unwrap(),
        };
        assert!(
            j["objective"]["cost"].as_f64().unwrap() <= start_cost * (1.0 + 1e-12),
            "{cfg}"
        );
    }
}

#[test]
fn optimize_paper_config_reaches_eq39() {
    let j = json_of(&["optimize", "examples/paper_full_car.toml", "--json", "-"]);
    assert_eq!(j["termination"], "GradientTolerance");
    for paper::Parameter {
        name, value: paper, ..
    } in EQ39
    {
        let v = j["parameters"][name].as_f64().unwrap();
        assert!(relative_eq!(v, paper, max_relative = 2e-3), "{name} = {v}");
    }
}

#[test]
fn evaluate_designs_of_the_paper_config() {
    let j = json_of(&["evaluate", "examples/paper_full_car.toml", "--json", "-"]);
    let arr = j.as_array().expect("two designs -> array");
    assert_eq!(arr.len(), 2);
    let h2 = paper::table3("h2_norm");
    assert!(relative_eq!(
        arr[0]["h2_norm"].as_f64().unwrap(),
        h2.value(Column::Nominal),
        max_relative = 1e-3
    ));
    assert!(relative_eq!(
        arr[1]["h2_norm"].as_f64().unwrap(),
        h2.value(Column::Passive),
        max_relative = 1e-3
    ));
}

#[test]
fn active_config_beats_passive() {
    let a = json_of(&[
        "optimize",
        "examples/paper_full_car_active.toml",
        "--json",
        "-",
    ]);
    assert_eq!(a["parameters"].as_object().unwrap().len(), 32);
    assert!(
        relative_eq!(
            a["h2_norm"].as_f64().unwrap(),
            paper::table3("h2_norm").value(Column::Active),
            max_relative = 1e-3
        ),
        "{}",
        a["h2_norm"]
    );
}

#[test]
fn json_file_output_is_written() {
    let dir = tempdir("jsonfile");
    let out = dir.join("r.json");
    let o = run(&[
        "optimize",
        "examples/quarter_car.toml",
        "--json",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("Design: optimized"),
        "the table is still printed"
    );
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    check_design_json(&j);
}

#[test]
fn plant_subcommand_with_structure_file_and_full() {
    let s = json_of(&[
        "plant",
        "examples/plant.json",
        "--structure",
        "examples/structure.json",
        "--json",
        "-",
    ]);
    check_design_json(&s);
    let f = json_of(&[
        "plant",
        "examples/plant.json",
        "--structure",
        "full",
        "--json",
        "-",
    ]);
    check_design_json(&f);
    // Both structures here are the same single [k c] gain: same optimum.
    assert!(relative_eq!(
        s["h2_norm"].as_f64().unwrap(),
        f["h2_norm"].as_f64().unwrap(),
        max_relative = 1e-6
    ));
    let e = json_of(&[
        "plant",
        "examples/plant.json",
        "--structure",
        "examples/structure.json",
        "--evaluate",
        "--json",
        "-",
    ]);
    assert!(e.get("iterations").is_none());
    assert!(e["h2_norm"].as_f64().unwrap() >= s["h2_norm"].as_f64().unwrap());
}

#[test]
fn presets_and_example_configs_round_trip() {
    let o = run(&["presets"]);
    assert!(o.status.success());
    let names: Vec<String> = stdout(&o)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    assert!(names.contains(&"full-car-8dof".to_string()));
    let dir = tempdir("example-config");
    for name in &names {
        let o = run(&["example-config", name]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let path = write(&dir, &format!("{name}.toml"), &stdout(&o));
        // The generated config evaluates to the same H2 norm as the preset itself.
        let by_cfg = json_of(&["evaluate", &path, "--json", "-"]);
        let preset = write(
            &dir,
            &format!("{name}-preset.toml"),
            &format!("[vehicle]\npreset = \"{name}\"\n"),
        );
        let by_preset = json_of(&["evaluate", &preset, "--json", "-"]);
        assert!(
            relative_eq!(
                by_cfg["h2_norm"].as_f64().unwrap(),
                by_preset["h2_norm"].as_f64().unwrap(),
                max_relative = 1e-12
            ),
            "{name}"
        );
    }
}

/// Replaces every number by `#` so that the snapshot checks the layout only.
fn mask(s: &str) -> String {
    let mut out = String::new();
    let mut in_num = false;
    for c in s.chars() {
        let numeric = c.is_ascii_digit() || (in_num && (c == '.' || c == 'e'));
        if numeric {
            if !in_num {
                out.push('#');
            }
            in_num = true;
        } else {
            in_num = false;
            out.push(c);
        }
    }
    out
}

#[test]
fn paper_table_layout_snapshot() {
    let text = stdout(&run(&["paper"]));
    let table: String = text
        .lines()
        .skip_while(|l| !l.starts_with("Table 3"))
        .take(13)
        .map(|l| format!("{}\n", mask(l).trim_end()))
        .collect();
    let snap_path = crate::support::root().join("tests/it/snapshots/paper_table.txt");
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&snap_path, &table).unwrap();
    }
    let expected = std::fs::read_to_string(&snap_path)
        .expect("snapshot exists (UPDATE_SNAPSHOTS=1 writes it)");
    assert_eq!(
        table, expected,
        "table layout changed; rerun with UPDATE_SNAPSHOTS=1 if intended"
    );
}

/// Each example's weights suit its vehicle; no cost term takes more than
/// 95 % of the optimum's cost (the truck with the car's weights: tyre force 99.96 %). The share
/// of a term is `Σ (w · RMS)²` over its outputs, from the JSON's physical RMS values; the shares
/// add up to the reported objective. The paper's configs keep the paper's weights and are not
/// checked (the active design's tyre share is 95.8 %).
#[test]
fn example_cost_terms_are_balanced() {
    for cfg in [
        "examples/quarter_car.toml",
        "examples/half_car_pitch.toml",
        "examples/three_axle_truck.toml",
    ] {
        let text = std::fs::read_to_string(crate::support::root().join(cfg)).unwrap();
        let w = suspension_study::config::parse(&text, cfg)
            .unwrap()
            .config
            .cost
            .weights;
        let weight = |group: &str| match group {
            "seat_acceleration" => w.seat_acceleration,
            "heave_velocity" => w.heave_velocity,
            "roll_rate" => w.roll_rate,
            "pitch_rate" => w.pitch_rate,
            "deflection" => w.deflection,
            "tyre_force" => w.tyre_force,
            _ => 0.0,
        };
        let j = json_of(&["optimize", cfg, "--json", "-"]);
        let points: Vec<&Value> = match j["points"].as_array() {
            Some(p) if !p.is_empty() => p.iter().collect(),
            _ => vec![&j],
        };
        for p in points {
            let mut terms: std::collections::BTreeMap<&str, f64> = Default::default();
            for (name, rms) in p["outputs"].as_object().unwrap() {
                let group = name.split('[').next().unwrap();
                *terms.entry(group).or_default() += (weight(group) * rms.as_f64().unwrap()).powi(2);
            }
            let total: f64 = terms.values().sum();
            let h2 = p["h2_norm"].as_f64().unwrap();
            assert!(
                (total - h2 * h2).abs() <= 1e-6 * total,
                "{cfg}: {total} vs J = {}",
                h2 * h2
            );
            let (worst, share) = terms
                .iter()
                .map(|(k, v)| (*k, v / total))
                .fold(("", 0.0), |a, b| if b.1 > a.1 { b } else { a });
            println!("{cfg}: {terms:?}, largest {worst} {:.1} %", 100.0 * share);
            assert!(
                share <= 0.95,
                "{cfg}: {worst} is {:.1} % of J",
                100.0 * share
            );
        }
    }
}
