//! Validation messages: every rejected configuration or plant field gives an error
//! naming the file, the field and the reason; where the TOML parser knows the line, the message
//! keeps it. Complements the CLI suite's `bad_input` (`tests/it/bad_input.rs`, which runs the binary on
//! a few cases).

use suspension_study::config::{load, parse, parse_speeds};
use suspension_study::user_plant::{parse_plant, parse_structure};
use suspension_study::Study as Problem;

/// The error of parsing + assembling `text` (panics if it is accepted).
fn error_of(text: &str) -> String {
    let r = parse(text, "cfg.toml").and_then(|l| Problem::from_config(&l));
    match r {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.chain_message(),
    }
}

/// Asserts the message names the file and contains every needle.
fn rejects(text: &str, needles: &[&str]) {
    let m = error_of(text);
    assert!(
        m.contains("cfg.toml"),
        "no file name in: {m}\n--- for:\n{text}"
    );
    for n in needles {
        assert!(m.contains(n), "`{n}` missing in: {m}\n--- for:\n{text}");
    }
}

const QUARTER: &str = "[vehicle]\npreset = \"quarter-car\"\n";
const FULL: &str = "[vehicle]\npreset = \"full-car-8dof\"\n";

#[test]
fn nonpositive_masses_inertias_and_stiffnesses() {
    for (over, field) in [
        ("[vehicle.body]\nmass = -300.0\n", "vehicle.body.mass"),
        ("[vehicle.body]\nmass = 0.0\n", "vehicle.body.mass"),
        (
            "[vehicle.body]\npitch_inertia = 0.0\n",
            "vehicle.body.pitch_inertia",
        ),
        (
            "[vehicle.body]\nroll_inertia = -1.0\n",
            "vehicle.body.roll_inertia",
        ),
    ] {
        rejects(&format!("{FULL}{over}"), &[field, "must be finite and > 0"]);
    }
    // Corner and seat fields of an inline description.
    let corner = |f: &str, v: &str| {
        let mut vals = vec![
            ("unsprung_mass", "40.0"),
            ("tyre_stiffness", "160000.0"),
            ("spring", "20000.0"),
            ("damper", "1500.0"),
        ];
        for e in vals.iter_mut() {
            if e.0 == f {
                e.1 = v;
            }
        }
        let mut t = "[vehicle]\nname = \"q\"\n[vehicle.body]\nmass = 300.0\n[[vehicle.corners]]\nname = \"w\"\nx = 0.0\ny = 0.0\n".to_string();
        for (k, v) in vals {
            t.push_str(&format!("{k} = {v}\n"));
        }
        t
    };
    rejects(&corner("unsprung_mass", "0.0"), &["unsprung_mass", "> 0"]);
    rejects(&corner("unsprung_mass", "-40.0"), &["unsprung_mass", "> 0"]);
    rejects(
        &corner("tyre_stiffness", "-1.0"),
        &["tyre_stiffness", "> 0"],
    );
    rejects(&corner("spring", "-1.0"), &["spring", ">= 0"]);
    rejects(&corner("damper", "-1.0"), &["damper", ">= 0"]);
    let seat = format!(
        "{}[[vehicle.seats]]\nname = \"driver\"\nx = 0.0\ny = 0.0\nmass = 80.0\nstiffness = 0.0\ndamping = 300.0\n",
        corner("spring", "20000.0")
    );
    rejects(&seat, &["seats[0]", "stiffness", "> 0"]);
    let seat = seat
        .replace("stiffness = 0.0", "stiffness = 1e4")
        .replace("mass = 80.0", "mass = -80.0");
    rejects(&seat, &["seats[0]", "mass", "> 0"]);
}

#[test]
fn non_finite_numbers_name_the_field() {
    for (text, field) in [
        (
            format!("{QUARTER}[vehicle.body]\nmass = nan\n"),
            "vehicle.body.mass",
        ),
        (
            format!("{FULL}[vehicle.body]\nroll_inertia = inf\n"),
            "vehicle.body.roll_inertia",
        ),
        ("[road]\nspeed = nan\n".to_string(), "road.speed"),
        ("[road]\nspeed = inf\n".to_string(), "road.speed"),
        ("[road]\ngr = inf\n".to_string(), "road.gr"),
        ("[road]\ncutoff = -inf\n".to_string(), "road.cutoff"),
        (
            "[cost.weights]\ndeflection = nan\n".to_string(),
            "deflection",
        ),
        ("[start.values]\nkf = nan\n".to_string(), "start.values.kf"),
        (
            "[structure.bounds]\nkf = [nan, 3e4]\n".to_string(),
            "structure.bounds.kf",
        ),
        (
            "[optimizer]\ntime_limit = inf\n".to_string(),
            "invalid setting `time_limit`",
        ),
        (
            "[optimizer]\ntime_limit = 1e300\n".to_string(),
            "invalid setting `time_limit`",
        ),
        (
            "[optimizer]\ntime_limit = -1.0\n".to_string(),
            "invalid setting `time_limit`",
        ),
        (
            "[optimizer]\ngradient_tolerance = nan\n".to_string(),
            "gradient_tolerance",
        ),
        (
            "[optimizer]\ngradient_tolerance = -1.0\n".to_string(),
            "gradient_tolerance",
        ),
        (
            "[[road.points]]\nspeed = 20.0\nweight = nan\n".to_string(),
            "road.points[0].weight",
        ),
        (
            "[[road.points]]\nspeed = 20.0\ngr = -1.0\n".to_string(),
            "road.points[0].gr",
        ),
    ] {
        rejects(&text, &[field]);
    }
}

#[test]
fn unknown_fields_are_rejected_with_the_line() {
    for (text, name, line) in [
        ("[road]\nspeeed = 30.0\n", "speeed", 2),
        ("\n\n[cost]\nfilter = \"paper\"\n", "filter", 4),
        (
            "[structure]\nkind = \"passive\"\ntransfrom = \"free\"\n",
            "transfrom",
            3,
        ),
        ("[start]\nvalue = 1.0\n", "value", 2),
        ("[optimizer]\nmax_iter = 3\n", "max_iter", 2),
        ("[sweep]\nspeed = \"5:40:1\"\n", "speed", 2),
        ("[simulate]\nsteps = 10\n", "steps", 2),
        ("[[designs]]\nname = \"a\"\nvalue = 1.0\n", "value", 3),
        ("[cost.weights]\nheave = 1.0\n", "heave", 2),
        ("[bogus]\nx = 1\n", "bogus", 1),
        ("[[road.points]]\nspeed = 10.0\nwieght = 1.0\n", "wieght", 3),
    ] {
        let m = error_of(text);
        assert!(m.contains("cfg.toml") && m.contains(name), "{m}");
        assert!(
            m.contains(&format!("line {line}")),
            "no `line {line}` in: {m}"
        );
        assert!(m.contains("unknown field"), "{m}");
    }
    // Vehicle fields are checked after the preset is merged: the path, not a line.
    let m = error_of(&format!("{QUARTER}[vehicle.body]\nmas = 3.0\n"));
    assert!(
        m.contains("cfg.toml") && m.contains("mas") && m.contains("vehicle"),
        "{m}"
    );
    // Wrong types keep the line too.
    let m = error_of("[road]\n\nspeed = \"fast\"\n");
    assert!(
        m.contains("cfg.toml") && m.contains("line 3") && m.contains("speed"),
        "{m}"
    );
    let m = error_of("[road]\npade_order = -1\n");
    assert!(m.contains("line 2") && m.contains("pade_order"), "{m}");
}

#[test]
fn load_names_the_path_and_line() {
    let dir = std::env::temp_dir().join(format!("suspension-validation-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("my-car.toml");
    std::fs::write(
        &path,
        "[road]\nspeed = 30.0\n\n[optimizer]\nstopp = \"paper\"\n",
    )
    .unwrap();
    let m = load(&path).unwrap_err().chain_message();
    assert!(
        m.contains("my-car.toml") && m.contains("line 5") && m.contains("stopp"),
        "{m}"
    );
    let m = load(&dir.join("missing.toml")).unwrap_err().chain_message();
    assert!(m.contains("missing.toml"), "{m}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn speeds_must_be_positive() {
    rejects("[road]\nspeed = 0.0\n", &["road.speed", "> 0"]);
    rejects("[road]\nspeed = -30.0\n", &["road.speed", "> 0"]);
    rejects(
        "[[road.points]]\nspeed = 0.0\n",
        &["road.points[0]", "speed", "> 0"],
    );
    rejects(
        "[[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = -1.0\n",
        &["road.points[1]", "speed"],
    );
}

#[test]
fn sweeps_empty_nonpositive_or_huge_are_rejected() {
    for (s, why) in [
        ("", "empty sweep"),
        ("   ", "empty sweep"),
        ("0:10:1", "must be > 0"),
        ("-5,10", "must be > 0"),
        ("10,0", "must be > 0"),
        ("10:5:1", "start <= stop"),
        ("5:40:0", "step must be > 0"),
        ("5:40:-1", "step must be > 0"),
        ("5:40", "three numbers"),
        ("5:40:1:2", "three numbers"),
        ("a:b:c", "not a number"),
        ("10,,20", "not a number"),
        ("nan,10", "must be > 0"),
        ("inf", "must be > 0"),
        ("1:1e300:1e-300", "more than 100000"),
        ("1:2:1e-10", "more than 100000"),
        // The actual reason (not "need start <= stop").
        ("1:inf:1", "stop must be finite"),
        ("5:inf:1", "stop must be finite"),
        ("-inf:5:1", "start must be finite"),
        ("10:5:1", "start 10 > stop 5"),
        // Repeated and implausible speeds.
        ("10,20,10", "speed 10 appears twice (entries 1 and 3)"),
        ("100000", "outside the plausible range 0.1 to 200 m/s"),
        ("0.01", "outside the plausible range"),
        ("1e-300", "speed 1e-300 m/s"),
    ] {
        let m = parse_speeds(s).unwrap_err().to_string();
        assert!(m.contains("--speeds") && m.contains(why), "`{s}`: {m}");
    }
    assert_eq!(
        parse_speeds("5:40:5").unwrap(),
        vec![5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0]
    );
    assert_eq!(parse_speeds("12.5").unwrap(), vec![12.5]);
}

#[test]
fn pade_order_zero_or_absurd_is_rejected_fast() {
    for n in [0usize, 21, 100, 1_000_000, usize::MAX] {
        let t = std::time::Instant::now();
        rejects(&format!("[road]\npade_order = {n}\n"), &["road.pade_order"]);
        assert!(t.elapsed().as_secs_f64() < 5.0);
    }
    // The largest accepted order builds.
    let l = parse("[road]\npade_order = 20\n", "cfg.toml").unwrap();
    let p = Problem::from_config(&l).unwrap();
    assert_eq!(p.points[0].plant.plant.n_states(), 20 + 2 * 20);
}

#[test]
fn structure_entries_out_of_range_and_other_structure_errors() {
    let lin = |entries: &str| {
        format!("{QUARTER}[structure]\nkind = \"linear\"\n[[structure.parameters]]\nname = \"k\"\nentries = {entries}\nstart = 2e4\n")
    };
    rejects(
        &lin("[[5, 0, 1.0]]"),
        &["structure.parameters[0]", "(5, 0", "outside"],
    );
    rejects(
        &lin("[[0, 2, 1.0]]"),
        &["structure.parameters[0]", "outside"],
    );
    rejects(&lin("[]"), &["structure.parameters[0]", "drives no entry"]);
    // Repeated design and seat names.
    rejects(
        "[[designs]]\nname = \"a\"\nvalues = { kf = 1e4 }\n[[designs]]\nname = \"a\"\nvalues = { kf = 2e4 }\n",
        &["designs[1].name", "`a`", "designs[0]", "unique"],
    );
    let seat = "[[vehicle.seats]]\nname = \"driver\"\nx = 0.0\ny = 0.0\nmass = 80.0\nstiffness = 1e4\ndamping = 300.0\n";
    rejects(
        &format!("{QUARTER}{seat}{seat}"),
        &["seats[1].name", "duplicate seat name `driver`", "seats[0]"],
    );
    // A repeated name would hide the first parameter in the table and the JSON map.
    rejects(
        &format!(
            "{}[[structure.parameters]]\nname = \"k\"\nentries = [[0, 1, 1.0]]\nstart = 1e3\n",
            lin("[[0, 0, 1.0]]")
        ),
        &["structure.parameters[1]", "`k`", "parameter 0", "unique"],
    );
    rejects(
        &lin("[[0, 0, inf]]"),
        &["structure.parameters[0]", "not finite"],
    );
    rejects(
        &format!("{QUARTER}[structure]\nkind = \"linear\"\n"),
        &["structure.parameters"],
    );
    rejects(
        "[structure.bounds]\nkq = [0.0, 1.0]\n",
        &["unknown parameter `kq`"],
    );
    rejects(
        "[structure.bounds]\nkf = [3e4, 1e4]\n",
        &["structure.bounds.kf", "lo < hi"],
    );
    rejects(
        "[structure.bounds]\nkf = [1.0, 2.0]\n",
        &["kf", "outside `structure.bounds`"],
    );
    rejects("[start.values]\nkf = -5.0\n", &["start values", "negative"]);
    rejects(
        "[structure]\nkind = \"active-sof\"\n[start]\ngain = [[1.0, 2.0]]\n",
        &["start.gain", "4x8"],
    );
    rejects(
        "[structure]\nkind = \"active-sof\"\n[start]\ngain = [[1.0, 2.0], [1.0]]\n",
        &["start.gain", "row 1"],
    );
    rejects(
        "[optimizer]\nstop = \"loose\"\n",
        &["stop", "loose", "`tight` or `paper`"],
    );
    rejects("[optimizer]\nmax_iterations = 0\n", &["max_iterations"]);
    rejects(
        "[road]\nclass = \"Z\"\n",
        &["road.class", "unknown road class"],
    );
}

const PLANT: &str = r#"{"A": [[0, 1], [-4, -0.4]], "B1": [[0], [1]], "B2": [[0], [1]],
  "C1": [[1, 0], [0, 0]], "D12": [[0], [0.1]], "C2": [[1, 0]]}"#;

fn plant_error(text: &str, needles: &[&str]) {
    let m = match parse_plant(text, "plant.json") {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.chain_message(),
    };
    assert!(m.contains("plant.json"), "{m}");
    for n in needles {
        assert!(m.contains(n), "`{n}` missing in: {m}");
    }
}

#[test]
fn plant_json_dimensions_and_values() {
    let (p, _) = parse_plant(PLANT, "plant.json").unwrap();
    assert_eq!(
        (p.n_states(), p.n_disturbances(), p.n_controls()),
        (2, 1, 1)
    );
    let with = |k: &str, v: &str| {
        let mut doc: serde_json::Value = serde_json::from_str(PLANT).unwrap();
        doc[k] = serde_json::from_str(v).unwrap();
        doc.to_string()
    };
    plant_error(&with("A", "[[0, 1]]"), &["`A`", "1x2", "expected 1x1"]);
    plant_error(&with("A", "[[0, 1], [2]]"), &["`A`", "row 1"]);
    plant_error(&with("A", "[]"), &["`A`", "empty"]);
    plant_error(
        &with("B1", "[[0], [1], [2]]"),
        &["`B1`", "3x1", "expected 2x1"],
    );
    plant_error(&with("B2", "[[0, 1], [1]]"), &["`B2`", "row 1"]);
    plant_error(
        &with("C1", "[[1, 0, 0], [0, 0, 0]]"),
        &["`C1`", "expected 2x2"],
    );
    plant_error(
        &with("D12", "[[0], [0.1], [0]]"),
        &["`D12`", "expected 2x1"],
    );
    plant_error(&with("C2", "[[1]]"), &["`C2`", "expected 1x2"]);
    plant_error(&with("D11", "[[0, 0]]"), &["`D11`", "expected 2x1"]);
    plant_error(&with("D21", "[[0], [0]]"), &["`D21`", "expected 1x1"]);
    plant_error(&with("D22", "[[0, 0]]"), &["`D22`", "expected 1x1"]);
    plant_error(&PLANT.replace("\"A\"", "\"AA\""), &["AA"]);
    plant_error(&PLANT.replace("-0.4", "NaN"), &["line"]);
    plant_error(&PLANT.replace("-0.4", "1e400"), &["line"]);
    plant_error(&PLANT.replace("-0.4", "\"x\""), &["line"]);
}

#[test]
fn structure_json_entries_and_fields() {
    let (p, _) = parse_plant(PLANT, "plant.json").unwrap();
    let err = |t: &str, needles: &[&str]| {
        let m = parse_structure(t, "s.json", &p)
            .unwrap_err()
            .chain_message();
        assert!(m.contains("s.json"), "{m}");
        for n in needles {
            assert!(m.contains(n), "`{n}` missing in: {m}");
        }
    };
    let one = |e: &str, extra: &str| {
        format!(r#"{{"parameters": [{{"name": "k", "entries": {e}, "start": 1.0{extra}}}]}}"#)
    };
    let (s, theta) = parse_structure(&one("[[0, 0, 1.0]]", ""), "s.json", &p).unwrap();
    assert_eq!(theta, vec![1.0]);
    assert_eq!(s.parameters().len(), 1);
    err(
        &one("[[1, 0, 1.0]]", ""),
        &["parameters[0] (k).entries", "(1, 0)", "outside the 1x1"],
    );
    err(
        &one("[[0, 3, 1.0]]", ""),
        &["parameters[0] (k).entries", "outside"],
    );
    err(&one("[]", ""), &["parameters[0] (k).entries", "empty"]);
    err(
        r#"{"parameters": [{"name": "k", "entries": [[0, 0, 1.0]], "start": 1.0},
                           {"name": "k", "entries": [[0, 0, 2.0]], "start": 1.0}]}"#,
        &["parameters[1] (k)", "parameter 0", "unique"],
    );
    err(
        &one("[[0, 0, 1.0]]", r#", "transform": "log""#),
        &["transform", "log"],
    );
    err(
        &one("[[0, 0, 1.0]]", r#", "bounds": [2, 1]"#),
        &["bounds", "lo < hi"],
    );
    err(
        &one("[[0, 0, 1.0]]", r#", "bounds": [2, 3]"#),
        &["start values", "outside"],
    );
    err(
        r#"{"parameters": [{"name": "k", "entries": [[0, 0, 1.0]], "start": -1, "transform": "square"}]}"#,
        &["start values", "negative"],
    );
    err(
        &one("[[0, 0, 1.0]]", r#", "start": 2"#),
        &["duplicate field", "line"],
    );
    err(&one("[[-1, 0, 1.0]]", ""), &["line"]);
    err(r#"{"parameters": []}"#, &["parameters", "empty"]);
    err(r#"{"parameters": [], "extra": 1}"#, &["extra"]);
}
