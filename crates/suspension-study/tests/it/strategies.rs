//! Random configurations, plants and structures for the fuzz tests (shared with the
//! `suspension` binary's fuzz suite, which includes this file).

use proptest::prelude::*;

/// Numbers as TOML literals, pathological ones included.
pub(crate) fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (-1e5f64..1e5).prop_map(|v| format!("{v:?}")),
        1 => (0u32..200).prop_map(|v| v.to_string()),
        1 => (-50i64..0).prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "nan", "+nan", "-nan", "inf", "-inf", "+inf", "0", "0.0", "-0.0", "-1", "1e-300",
            "-1e308", "1e308", "1.7976931348623157e308", "5e-324", "9223372036854775807",
            "18446744073709551615", "1e400",
        ])
        .prop_map(String::from),
    ]
}

/// A TOML value: usually a number, sometimes another type.
pub(crate) fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => number(),
        1 => prop::sample::select(vec![
            "\"B\"", "\"Z\"", "\"\"", "true", "[]", "[1.0, 2.0]", "[0.0, nan]", "{}",
            "\"paper\"", "\"tight\"", "\"passive\"", "\"active-sof\"", "\"linear\"",
            "\"square\"", "\"5:40:1\"", "[[0, 0, 1.0]]", "[[9, 9, 1.0]]",
        ])
        .prop_map(String::from),
    ]
}

/// `(section, field)` pairs of the configuration, plus misspellings.
pub(crate) fn field() -> impl Strategy<Value = (String, String)> {
    let known: Vec<(&str, &str)> = vec![
        ("road", "speed"),
        ("road", "pade_order"),
        ("road", "gr"),
        ("road", "class"),
        ("road", "cutoff"),
        ("cost", "comfort_filter"),
        ("cost.weights", "seat_acceleration"),
        ("cost.weights", "deflection"),
        ("cost.weights", "tyre_force"),
        ("cost.weights", "pitch_rate"),
        ("structure", "kind"),
        ("structure", "transform"),
        ("structure", "fixed"),
        ("structure.bounds", "kf"),
        ("structure.bounds", "cr"),
        ("start", "find_stabilizing"),
        ("start", "gain"),
        ("start.values", "kf"),
        ("start.values", "cr"),
        ("start.values", "kx"),
        ("optimizer", "stop"),
        ("optimizer", "gradient_tolerance"),
        ("optimizer", "paper_gradient_tolerance"),
        ("optimizer", "max_iterations"),
        ("optimizer", "max_evaluations"),
        ("optimizer", "time_limit"),
        ("sweep", "speeds"),
        ("sweep", "fixed_at"),
        ("simulate", "dt"),
        ("simulate", "duration"),
        ("simulate", "seed"),
        ("vehicle", "preset"),
        ("vehicle.body", "mass"),
        ("vehicle.body", "pitch_inertia"),
        ("vehicle.body", "roll_inertia"),
    ];
    prop_oneof![
        8 => prop::sample::select(known).prop_map(|(s, f)| (s.to_string(), f.to_string())),
        1 => ("[a-z]{1,8}", "[a-z_]{1,10}"),
    ]
}

/// A valid base configuration (`(section, field, value)` triples plus raw array tables) with
/// `(section, field = value)` mutations merged in (last wins), each table emitted once so the
/// document stays syntactically valid TOML most of the time.
pub(crate) fn mutated_config() -> impl Strategy<Value = String> {
    type Base = (
        Vec<(&'static str, &'static str, &'static str)>,
        &'static str,
    );
    let bases: Vec<Base> =
        vec![
        (vec![], ""),
        (vec![("road", "speed", "20.0")], ""),
        (vec![("vehicle", "preset", "\"quarter-car\"")], ""),
        (
            vec![("vehicle", "preset", "\"half-car-pitch\""), ("road", "pade_order", "2")],
            "",
        ),
        (vec![("structure", "kind", "\"passive-per-wheel\"")], ""),
        (
            vec![],
            "[[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = 30.0\nweight = 2.0\n",
        ),
        (
            vec![("vehicle", "preset", "\"quarter-car\""), ("structure", "kind", "\"linear\"")],
            "[[structure.parameters]]\nname = \"k\"\nentries = [[0, 0, 1.0]]\nstart = 20000.0\n",
        ),
        (
            vec![("structure", "kind", "\"active-sof\""), ("vehicle", "preset", "\"quarter-car\"")],
            "",
        ),
    ];
    (
        prop::sample::select(bases),
        proptest::collection::vec((field(), value()), 0..5),
        proptest::option::of((0usize..=100, -50.0f64..80.0)),
    )
        .prop_map(|((base, raw), muts, road)| {
            let mut tables: std::collections::BTreeMap<
                String,
                std::collections::BTreeMap<String, String>,
            > = Default::default();
            for (sec, f, v) in base {
                tables
                    .entry(sec.into())
                    .or_default()
                    .insert(f.into(), v.into());
            }
            for ((sec, f), v) in muts {
                tables.entry(sec).or_default().insert(f, v);
            }
            if let Some((pade, speed)) = road {
                let t = tables.entry("road".into()).or_default();
                t.insert("pade_order".into(), pade.to_string());
                t.insert("speed".into(), format!("{speed:?}"));
            }
            let mut text = String::new();
            for (sec, fields) in tables {
                text.push_str(&format!("[{sec}]\n"));
                for (f, v) in fields {
                    text.push_str(&format!("{f} = {v}\n"));
                }
            }
            text.push_str(raw);
            text
        })
}

/// An inline vehicle with random numbers (valid structure, arbitrary values).
pub(crate) fn random_vehicle() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(
            prop_oneof![12 => (1.0f64..1e6).prop_map(|v| format!("{v:?}")), 1 => number()],
            10,
        ),
        any::<bool>(),
        0usize..=8,
    )
        .prop_map(|(n, four, pade)| {
            let mut t = format!(
                "[road]\npade_order = {}\n[vehicle]\nname = \"fuzzed\"\n[vehicle.body]\nmass = {}\n",
                pade.max(1),
                n[0]
            );
            if four {
                t.push_str(&format!("pitch_inertia = {}\nroll_inertia = {}\n", n[1], n[2]));
            }
            let corners: &[(&str, &str, &str)] = if four {
                &[("fl", "1.2", "0.7"), ("fr", "1.2", "-0.7"), ("rl", "-1.4", "0.7"), ("rr", "-1.4", "-0.7")]
            } else {
                &[("w", "0.0", "0.0")]
            };
            for (k, (name, x, y)) in corners.iter().enumerate() {
                t.push_str(&format!(
                    "[[vehicle.corners]]\nname = \"{name}\"\nx = {x}\ny = {y}\nunsprung_mass = {}\n\
                     tyre_stiffness = {}\nspring = {}\ndamper = {}\n",
                    n[3 + (k % 2)],
                    n[5],
                    n[6 + (k % 2)],
                    n[8 + (k % 2)]
                ));
            }
            t
        })
}

/// JSON matrix text: random shape, ragged rows, and odd tokens.
pub(crate) fn json_matrix() -> impl Strategy<Value = String> {
    let entry = prop_oneof![
        6 => (-5.0f64..5.0).prop_map(|v| format!("{v:?}")),
        1 => prop::sample::select(vec!["0", "1e308", "-1e308", "1e400", "NaN", "\"NaN\"", "null", "1e-320"])
            .prop_map(String::from),
    ];
    proptest::collection::vec(proptest::collection::vec(entry, 0..4), 0..4).prop_map(|rows| {
        let rows: Vec<String> = rows.iter().map(|r| format!("[{}]", r.join(", "))).collect();
        format!("[{}]", rows.join(", "))
    })
}

/// A consistent small plant (n = 2, nw = 1, nu = 1, nz = 2, ny = 1) with some blocks replaced
/// by random matrices, optional blocks and stray keys.
pub(crate) fn plant_json() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(proptest::option::weighted(0.3, json_matrix()), 6),
        proptest::option::weighted(0.3, json_matrix()),
        prop::sample::select(vec![
            "",
            ", \"D21\": [[0]]",
            ", \"X\": 1",
            ", \"cost_names\": [\"a\", \"b\"]",
        ]),
    )
        .prop_map(|(repl, start, extra)| {
            let base = [
                ("A", "[[0, 1], [-4, -0.4]]"),
                ("B1", "[[0], [1]]"),
                ("B2", "[[0], [1]]"),
                ("C1", "[[1, 0], [0, 0]]"),
                ("D12", "[[0], [0.1]]"),
                ("C2", "[[1, 0]]"),
            ];
            let fields: Vec<String> = base
                .iter()
                .zip(&repl)
                .map(|((k, v), r)| format!("\"{k}\": {}", r.as_deref().unwrap_or(v)))
                .collect();
            let start = start
                .map(|s| format!(", \"start_gain\": {s}"))
                .unwrap_or_default();
            format!("{{{}{start}{extra}}}", fields.join(", "))
        })
}

pub(crate) fn structure_json() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(
            (
                0usize..3,
                0usize..3,
                prop_oneof![
                    Just("1.0".to_string()),
                    Just("1e400".to_string()),
                    (-3.0f64..3.0).prop_map(|v| format!("{v:?}"))
                ],
                prop_oneof![
                    Just("0.5".to_string()),
                    Just("-1".to_string()),
                    Just("1e308".to_string())
                ],
                prop::sample::select(vec![
                    "",
                    ", \"transform\": \"square\"",
                    ", \"transform\": \"bogus\"",
                    ", \"bounds\": [0, 1]",
                    ", \"bounds\": [1, 0]",
                    ", \"transform\": \"fixed\"",
                ]),
            ),
            0..3,
        ),
        any::<bool>(),
    )
        .prop_map(|(params, empty_entries)| {
            let ps: Vec<String> = params
                .iter()
                .enumerate()
                .map(|(i, (r, c, coef, start, extra))| {
                    let entries = if empty_entries && i == 0 {
                        "[]".to_string()
                    } else {
                        format!("[[{r}, {c}, {coef}]]")
                    };
                    format!(
                        "{{\"name\": \"p{i}\", \"entries\": {entries}, \"start\": {start}{extra}}}"
                    )
                })
                .collect();
            format!("{{\"parameters\": [{}]}}", ps.join(", "))
        })
}
