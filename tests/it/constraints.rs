//! Designing to limits from the command line: `[[constraints]]` on named
//! outputs (values, limits, activity and multipliers in the table and the JSON), an infeasible
//! pair of limits, and the sag bound that turns the low-speed half car's stall into a converged
//! run on named bounds.

use crate::support::{eq39_design, run, stderr, stdout, tempdir, write};
use serde_json::Value;

fn json_ok(args: &[&str]) -> (Value, String) {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let v = serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&o)));
    (v, stderr(&o))
}

fn output_rms(j: &Value, name: &str) -> f64 {
    j["outputs"][name].as_f64().unwrap()
}

/// The shipped constraints example: without its `[[constraints]]` the optimum's front-left
/// travel exceeds 4.5 mm; with them it sits on the limit (active, positive multiplier), the
/// tyre-load constraint holds with multiplier 0, every JSON entry has `output`, `value`,
/// `limit`, `active`, `multiplier`, the values agree with the design's own RMS outputs, and the
/// table prints them.
#[test]
fn constraints_example_binds_the_travel_limit() {
    let cfg = "examples/full_car_constraints.toml";
    let text = std::fs::read_to_string(crate::support::root().join(cfg)).unwrap();
    let dir = tempdir("constraints-free");
    let free_text = text.split("[[constraints]]").next().unwrap().to_string();
    let free = write(&dir, "free.toml", &free_text);
    let (jf, _) = json_ok(&["optimize", &free, "--json", "-"]);
    assert!(jf.get("constraints").is_none());
    assert!(output_rms(&jf, "deflection[fl]") > 0.0045 * 1.05);

    let (j, _) = json_ok(&["optimize", cfg, "--json", "-"]);
    assert_eq!(j["termination"], "Converged");
    assert_eq!(j["converged"], true);
    let cons = j["constraints"].as_array().unwrap();
    assert_eq!(cons.len(), 2);
    for c in cons {
        for key in ["output", "value", "limit", "active", "multiplier"] {
            assert!(c.get(key).is_some(), "missing {key} in {c}");
        }
        let name = c["output"].as_str().unwrap();
        let v = c["value"].as_f64().unwrap();
        assert!((v / output_rms(&j, name) - 1.0).abs() < 1e-9, "{c}");
        assert!(v <= c["limit"].as_f64().unwrap() * (1.0 + 1e-6), "{c}");
    }
    let travel = &cons[0];
    assert_eq!(travel["output"], "deflection[fl]");
    assert_eq!(travel["active"], true);
    assert!((travel["value"].as_f64().unwrap() / 0.0045 - 1.0).abs() < 1e-6);
    assert!(travel["multiplier"].as_f64().unwrap() > 0.0);
    let tyre = &cons[1];
    assert_eq!(
        (tyre["active"].clone(), tyre["multiplier"].as_f64()),
        (Value::Bool(false), Some(0.0))
    );
    // The ratio limit is 12 % of the rear static wheel load (Table 2: 3368.0 N).
    assert!((tyre["limit"].as_f64().unwrap() / (0.12 * 3368.0) - 1.0).abs() < 1e-3);
    // A tighter design costs more than the free one.
    assert!(j["objective"]["cost"].as_f64().unwrap() > jf["objective"]["cost"].as_f64().unwrap());

    let o = run(&["optimize", cfg]);
    assert!(o.status.success());
    let t = stdout(&o);
    assert!(t.contains("Constraints: Converged"), "{t}");
    for word in [
        "constraint (RMS)",
        "limit",
        "active",
        "multiplier",
        "deflection[fl]",
        "tyre_force[rl]",
    ] {
        assert!(t.contains(word), "table lacks {word}: {t}");
    }
}

/// Limits that no design meets (1 mm of travel and 0.1 m/s² of weighted seat acceleration on
/// the full car): a successful run that says so, `Infeasible`, not converged, with the
/// least-violating design and a note on stderr.
#[test]
fn infeasible_constraints_are_reported() {
    let dir = tempdir("constraints-infeasible");
    let cfg = write(
        &dir,
        "c.toml",
        "[vehicle]\npreset = \"full-car-8dof\"\n\
         [[constraints]]\noutput = \"deflection[fl]\"\nmax = 0.001\n\
         [[constraints]]\noutput = \"seat_acceleration[driver]\"\nmax = 0.1\n",
    );
    let (j, err) = json_ok(&["optimize", &cfg, "--json", "-"]);
    assert_eq!(j["termination"], "Infeasible", "{j}");
    assert_eq!(j["converged"], false);
    assert!(j["constrained"]["max_violation"].as_f64().unwrap() > 0.0);
    assert!(
        err.contains("Infeasible") && err.contains("least-violating"),
        "{err}"
    );
}

/// The low-speed half car: without a sag limit the springs run to 0 and the run stalls
/// (LineSearchFailed); the shipped example with `max_sag` converges and
/// names the springs on their sag bounds and the front damper on its user bound.
#[test]
fn sag_limit_turns_the_half_car_stall_into_named_bounds() {
    let cfg = "examples/half_car_sag.toml";
    let text = std::fs::read_to_string(crate::support::root().join(cfg)).unwrap();
    let dir = tempdir("sag-free");
    let free_text: String = text
        .lines()
        .take_while(|l| !l.starts_with("max_sag") && !l.starts_with("[structure.bounds]"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(free_text.contains("[structure]") && !free_text.contains("max_sag"));
    let free = write(&dir, "free.toml", &free_text);
    let (jf, err) = json_ok(&["optimize", &free, "--json", "-"]);
    // Without the sag limit the optimum lies on the stability boundary.
    assert_eq!(jf["termination"], "StabilityBoundary", "{jf}");
    assert!(err.contains("StabilityBoundary"));
    assert!(jf["parameters"]["kf"].as_f64().unwrap() < 1.0);

    let (j, err) = json_ok(&["optimize", cfg, "--json", "-"]);
    assert_eq!(j["termination"], "GradientTolerance", "{j} {err}");
    assert!(err.is_empty(), "{err}");
    let bounds = j["active_bounds"].as_array().unwrap();
    let named: Vec<(&str, &str)> = bounds
        .iter()
        .map(|b| {
            (
                b["parameter"].as_str().unwrap(),
                b["side"].as_str().unwrap(),
            )
        })
        .collect();
    assert!(
        named.contains(&("kf", "lower")) && named.contains(&("kr", "lower")),
        "{named:?}"
    );
    for b in bounds {
        let p = b["parameter"].as_str().unwrap();
        let v = j["parameters"][p].as_f64().unwrap();
        assert!((v / b["bound"].as_f64().unwrap() - 1.0).abs() < 1e-6, "{b}");
        let src = b["source"].as_str().unwrap();
        match p {
            "kf" | "kr" => assert!(
                src.contains("structure.max_sag") && src.contains("0.15 m"),
                "{src}"
            ),
            "cf" => assert_eq!(
                (src, b["side"].as_str().unwrap()),
                ("structure.bounds.cf", "upper")
            ),
            _ => panic!("unexpected bound {b}"),
        }
    }
    // k ≥ W_s / s_max holds: the static deflection of each spring is at most 0.15 m.
    let loads = vehicle_models::spring_loads(
        &vehicle_models::build_plant(
            &vehicle_models::preset("half-car-pitch").unwrap(),
            &vehicle_models::PlantSpec::default(),
        )
        .unwrap()
        .vehicle,
    );
    for (k, w) in [("kf", loads[0]), ("kr", loads[1])] {
        let sag = w / j["parameters"][k].as_f64().unwrap();
        assert!(
            (0.15 * (1.0 - 1e-6)..=0.15 * (1.0 + 1e-9)).contains(&sag),
            "{k}: sag {sag}"
        );
    }
}

/// Bad limits exit 2 naming the field: an unknown output (listing the outputs), both or none
/// of `max` and `max_ratio`, a ratio on a travel, a non-positive limit, `max_sag` with the
/// wrong number of axles or on an active structure, an unknown key.
#[test]
fn bad_limits_name_the_field() {
    let dir = tempdir("constraints-bad");
    let car = "[vehicle]\npreset = \"full-car-8dof\"\n";
    for (body, expect) in [
        (
            "[[constraints]]\noutput = \"deflection[xx]\"\nmax = 0.01\n",
            "constraints[0]",
        ),
        (
            "[[constraints]]\noutput = \"deflection[xx]\"\nmax = 0.01\n",
            "deflection[fl]",
        ),
        (
            "[[constraints]]\noutput = \"deflection[fl]\"\nmax = 0.01\nmax_ratio = 0.1\n",
            "exactly one of",
        ),
        (
            "[[constraints]]\noutput = \"deflection[fl]\"\n",
            "exactly one of",
        ),
        (
            "[[constraints]]\noutput = \"deflection[fl]\"\nmax_ratio = 0.1\n",
            "tyre forces only",
        ),
        (
            "[[constraints]]\noutput = \"tyre_force[fl]\"\nmax = -1.0\n",
            "> 0",
        ),
        (
            "[[constraints]]\noutput = \"tyre_force[fl]\"\nmaximum = 1.0\n",
            "maximum",
        ),
        (
            "[structure]\nmax_sag = [0.1, 0.1, 0.1]\n",
            "structure.max_sag",
        ),
        ("[structure]\nmax_sag = -0.1\n", "structure.max_sag"),
        (
            "[structure]\nkind = \"active-sof\"\nmax_sag = 0.1\n",
            "max_sag",
        ),
        (
            "[structure]\nmax_sag = 0.1\n[start.values]\nkf = 100.0\n",
            "start.values.kf",
        ),
    ] {
        let cfg = write(&dir, "bad.toml", &format!("{car}{body}"));
        let o = run(&["optimize", &cfg]);
        assert_eq!(o.status.code(), Some(2), "{body}: {}", stdout(&o));
        let e = stderr(&o);
        assert!(e.contains(expect), "{body}: expected `{expect}` in: {e}");
    }
}

/// Load cases: the shipped example designs one suspension for curb and gross weight.
/// Each point's RMS outputs equal an independent report of the gross vehicle built by the
/// library (body mass, pitch inertia and seat mass overridden by hand) at the design's
/// parameters; the constraints are listed per point, hold at both, the travel limit binds at
/// the gross load, and the tyre-load ratio uses each point's own static load.
#[test]
fn load_cases_share_one_design_and_hold_the_constraints_at_every_point() {
    let cfg = "examples/load_cases.toml";
    let (j, err) = json_ok(&["optimize", cfg, "--json", "-"]);
    assert_eq!(j["termination"], "Converged", "{j} {err}");
    let pts = j["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    assert_eq!(
        (pts[0]["name"].as_str(), pts[1]["name"].as_str()),
        (Some("curb"), Some("gross"))
    );
    // The gross vehicle, independently.
    let mut gross = vehicle_models::preset("full-car-8dof").unwrap();
    gross.body.mass = 1675.9;
    gross.body.pitch_inertia = Some(2744.4);
    gross.seats[0].mass = 100.0;
    let mut spec = vehicle_models::PlantSpec::default();
    spec.road.speed = 30.0;
    let vp = vehicle_models::build_plant(&gross, &spec).unwrap();
    let ps =
        vehicle_models::passive_structure_default(&vp.vehicle, vehicle_models::Symmetry::LeftRight)
            .unwrap();
    let values: Vec<f64> = ps
        .names()
        .iter()
        .map(|n| j["parameters"][n.as_str()].as_f64().unwrap())
        .collect();
    use structured_h2::GainStructure as _;
    let f = ps
        .structure
        .gain(&ps.structure.theta_from_values(&values).unwrap())
        .unwrap();
    let r = vehicle_models::report(&vp, &f).unwrap();
    for o in &r.outputs {
        let cli = pts[1]["outputs"][o.name.as_str()].as_f64().unwrap();
        assert!(
            (cli / o.rms - 1.0).abs() < 1e-9,
            "{}: {cli} vs {}",
            o.name,
            o.rms
        );
    }
    // The curb point is the preset itself, whose outputs differ.
    let d_curb = pts[0]["outputs"]["deflection[fl]"].as_f64().unwrap();
    let d_gross = pts[1]["outputs"]["deflection[fl]"].as_f64().unwrap();
    assert!(d_gross > d_curb * 1.01, "{d_curb} vs {d_gross}");
    let cons = j["constraints"].as_array().unwrap();
    assert_eq!(cons.len(), 4);
    for c in cons {
        let k = c["point"].as_u64().unwrap() as usize;
        let name = c["output"].as_str().unwrap();
        let v = c["value"].as_f64().unwrap();
        assert!(v <= c["limit"].as_f64().unwrap() * (1.0 + 1e-6), "{c}");
        assert!(
            (v / pts[k]["outputs"][name].as_f64().unwrap() - 1.0).abs() < 1e-9,
            "{c}"
        );
    }
    let at = |k: u64, name: &str| {
        cons.iter()
            .find(|c| c["point"] == k && c["output"] == name)
            .unwrap()
            .clone()
    };
    assert_eq!(at(1, "deflection[fl]")["active"], true);
    assert!(at(1, "deflection[fl]")["multiplier"].as_f64().unwrap() > 0.0);
    let w_rr_gross = gross.static_loads().unwrap()[3];
    let w_rr_curb = vehicle_models::preset("full-car-8dof")
        .unwrap()
        .static_loads()
        .unwrap()[3];
    assert!(
        (at(1, "tyre_force[rr]")["limit"].as_f64().unwrap() / (0.15 * w_rr_gross) - 1.0).abs()
            < 1e-12
    );
    assert!(
        (at(0, "tyre_force[rr]")["limit"].as_f64().unwrap() / (0.15 * w_rr_curb) - 1.0).abs()
            < 1e-12
    );
    // The sag bound is the gross load's (the larger).
    let loads = vehicle_models::spring_loads(&vp.vehicle);
    let kf = j["parameters"]["kf"].as_f64().unwrap();
    assert!(
        kf >= loads[0].max(loads[1]) / 0.15 * (1.0 - 1e-9),
        "kf {kf}"
    );
}

/// A bad load-case override names its field.
#[test]
fn bad_load_case_names_the_field() {
    let dir = tempdir("load-case-bad");
    let cfg = write(
        &dir,
        "c.toml",
        "[[road.points]]\nspeed = 30.0\n[road.points.vehicle.body]\nmass = -1.0\n",
    );
    let o = run(&["optimize", &cfg]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("road.points[0].vehicle.body.mass"), "{e}");
}

/// `evaluate` shows each design's constraint values and limits (no multipliers: the designs
/// were not optimized with them); the values are the design's own RMS outputs.
#[test]
fn evaluate_reports_constraint_values() {
    let dir = tempdir("constraints-evaluate");
    let cfg = write(
        &dir,
        "c.toml",
        &format!(
            "[[constraints]]\noutput = \"deflection[fl]\"\nmax = 0.005\n{}",
            eq39_design()
        ),
    );
    let (j, _) = json_ok(&["evaluate", &cfg, "--json", "-"]);
    let c = &j["constraints"][0];
    assert_eq!(c["output"], "deflection[fl]");
    assert!(c["multiplier"].is_null(), "{c}");
    let v = c["value"].as_f64().unwrap();
    assert!((v / output_rms(&j, "deflection[fl]") - 1.0).abs() < 1e-9);
    // eq. (39) travels 5.08 mm at the front (Table 3): over the 5 mm limit.
    assert_eq!(c["active"], true);
    assert!(v > 0.005);
    let o = run(&["evaluate", &cfg]);
    assert!(stdout(&o).contains("constraint (RMS)"), "{}", stdout(&o));
}
