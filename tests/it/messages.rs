//! Messages and limits, end to end through the binary: every
//! rejection names the file, the field and the reason; inputs that are legal but almost surely
//! a mistake are rejected or warned about; a start that does not stabilize the loop is searched
//! by default, and the search is reported.

use crate::support::{run, stderr, stdout, tempdir, write};
use std::process::Output;

/// Runs `args` (after writing `cfg` to `dir/name.toml` when given, replacing `CFG` in `args`).
fn run_cfg(test: &str, cfg: &str, args: &[&str]) -> (Output, String) {
    let dir = tempdir(test);
    let path = write(&dir, &format!("{test}.toml"), cfg);
    let args: Vec<&str> = args
        .iter()
        .map(|a| if *a == "CFG" { path.as_str() } else { a })
        .collect();
    (run(&args), path)
}

/// Asserts exit 2, one message on stderr naming every needle and none of `absent`.
fn rejected(o: &Output, needles: &[&str], absent: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "expected exit 2: {e}");
    for n in needles {
        assert!(e.contains(n), "`{n}` missing in: {e}");
    }
    for n in absent {
        assert!(!e.contains(n), "`{n}` present in: {e}");
    }
    assert!(o.stdout.is_empty(), "stdout on error: {}", stdout(o));
    e
}

/// The full-car config written out by `example-config` (every corner and the seat explicit).
fn full_car_text() -> String {
    let o = run(&["example-config", "full-car-8dof"]);
    assert!(o.status.success());
    stdout(&o)
}

/// The text with the `n`-th (0-based) occurrence of `from` replaced by `to`.
fn replace_nth(text: &str, from: &str, to: &str, n: usize) -> String {
    let (i, _) = text.match_indices(from).nth(n).expect("occurrence");
    format!("{}{to}{}", &text[..i], &text[i + from.len()..])
}

/// Values that overflow the model are rejected at their field, before any plant is
/// built, not reported as "the cost is infinite at the start … D11 + D12 F D21 ≠ 0" or "the
/// start point does not stabilize" naming no field.
#[test]
fn overflowing_inputs_name_their_field() {
    let quarter = |spring: &str| {
        format!(
            "[vehicle]\nname = \"q\"\n[vehicle.body]\nmass = 300.0\n[[vehicle.corners]]\nname = \"w\"\nx = 0.0\ny = 0.0\nunsprung_mass = 40.0\ntyre_stiffness = 2e5\nspring = {spring}\ndamper = 1500.0\n"
        )
    };
    for (test, cfg, field) in [
        ("speed", "[road]\nspeed = 1e300\n".to_string(), "road.speed"),
        (
            "weight",
            "[cost.weights]\ntyre_force = 1e300\n".into(),
            "cost.weights.tyre_force",
        ),
        (
            "point-weight",
            "[[road.points]]\nspeed = 20.0\nweight = 1e300\n".into(),
            "road.points[0].weight",
        ),
        (
            "mass",
            "[vehicle]\npreset = \"full-car-8dof\"\n[vehicle.body]\nmass = 1e300\n".into(),
            "vehicle.body.mass",
        ),
        ("spring", quarter("1e9"), "vehicle.corners[0] (w).spring"),
        (
            "start",
            "[start.values]\nkf = 1e15\n".into(),
            "start.values.kf",
        ),
        ("gr", "[road]\ngr = 1e300\n".into(), "road.gr"),
        ("cutoff", "[road]\ncutoff = 1e300\n".into(), "road.cutoff"),
    ] {
        let (o, path) = run_cfg(&format!("overflow-{test}"), &cfg, &["optimize", "CFG"]);
        let e = rejected(
            &o,
            &[&path, field, "plausible"],
            &["D11", "does not stabilize"],
        );
        assert!(e.len() < 400, "{test}: {e}");
        // Numbers as written, not 300 digits.
        assert!(!e.contains("0000000000"), "{test}: {e}");
    }
    // A plant entry of 1e200: the matrix and the entry.
    let dir = tempdir("overflow-plant");
    let text = std::fs::read_to_string(crate::support::root().join("examples/plant.json"))
        .unwrap()
        .replace("-4552.175, 0, 0, 4552.175", "-4552.175, 0, 0, 1e200");
    let plant = write(&dir, "plant.json", &text);
    let o = run(&["plant", &plant, "--structure", "examples/structure.json"]);
    rejected(&o, &[&plant, "`A` entry (3, 4)", "1e200"], &["D11"]);
}

/// A start the stability rule rejects is explained with the margin it missed, the
/// numbers in a few digits; `plant` names its own option, not the library function.
#[test]
fn a_start_rejected_by_the_margin_is_explained() {
    let dir = tempdir("margin");
    // A spring of 1e15 on the quarter car: stable, but by far less than 1e3 n ε ‖Ac‖_F.
    let s = std::fs::read_to_string(crate::support::root().join("examples/structure.json"))
        .unwrap()
        .replace("\"start\": 20000.0", "\"start\": 1e15");
    let structure = write(&dir, "s.json", &s);
    let o = run(&[
        "plant",
        "examples/plant.json",
        "--structure",
        &structure,
        "--no-find-stabilizing",
    ]);
    let e = rejected(
        &o,
        &[
            "examples/plant.json",
            "stability rule's margin",
            "‖Ac‖_F",
            "--no-find-stabilizing",
        ],
        &["find_stabilizing_start", ">= 0", "not safely below"],
    );
    // Every number has at most 4 significant digits (e.g. `9.821e-4`, `39.6`).
    for w in e.split([' ', '(', ')', ',', ';']) {
        let digits = w
            .split('e')
            .next()
            .unwrap()
            .chars()
            .filter(char::is_ascii_digit)
            .count();
        assert!(digits <= 5 || w.contains('/'), "`{w}` in {e}");
    }
}

/// A seat far outside the axles is blamed on the seat (not on corner `rl`), `axle` on
/// one corner on that corner (it was another one).
#[test]
fn vehicle_errors_name_the_field_at_fault() {
    let full = full_car_text();
    let seat_far = full.replace("x = 0.24\n", "x = 50.0\n");
    assert_ne!(seat_far, full, "the seat's x is 0.24 in the template");
    let (o, path) = run_cfg("seat-far", &seat_far, &["evaluate", "CFG"]);
    rejected(
        &o,
        &[
            &path,
            "vehicle.seats[0] (driver).x",
            "outside the axles",
            "corner rl",
        ],
        &["corners[2] (rl).x"],
    );
    // `axle` given on the third corner only.
    let axle = replace_nth(
        &full,
        "track = \"left\"\n",
        "track = \"left\"\naxle = 1\n",
        1,
    );
    let (o, path) = run_cfg("axle-one", &axle, &["evaluate", "CFG"]);
    rejected(
        &o,
        &[&path, "vehicle.corners[2] (rl).axle", "corners[0] (fl)"],
        &["corners[0] (fl).axle"],
    );
}

/// Sweep speeds name where they came from and the actual reason; numbers are short.
#[test]
fn speed_messages_name_the_origin_and_the_reason() {
    let (o, _) = run_cfg("speeds-inf", "", &["sweep", "CFG", "--speeds", "5:inf:1"]);
    rejected(&o, &["--speeds", "stop must be finite"], &["start <= stop"]);
    let (o, path) = run_cfg(
        "speeds-cfg",
        "[vehicle]\npreset = \"quarter-car\"\n\n[sweep]\nspeeds = \"5:x:1\"\n",
        &["sweep", "CFG"],
    );
    rejected(
        &o,
        &[&path, "[sweep] speeds", "line 5", "`x` is not a number"],
        &["--speeds"],
    );
    let (o, _) = run_cfg("speeds-tiny", "", &["sweep", "CFG", "--speeds", "1e-300"]);
    let e = rejected(
        &o,
        &["--speeds", "1e-300", "0.1 to 200 m/s"],
        &["0000000000"],
    );
    assert!(e.len() < 300, "{e}");
}

/// A 1 MB unknown key (or a 1 MB preset name, or sweep list) is echoed in at most 60
/// characters; the message stays short and still names the file and the line.
#[test]
fn huge_echoed_input_is_clipped() {
    let key = "k".repeat(1 << 20);
    let (o, path) = run_cfg(
        "huge-key",
        &format!("[road]\n{key} = 1\n"),
        &["optimize", "CFG"],
    );
    let e = rejected(&o, &[&path, "line 2", "unknown field", "characters)"], &[]);
    assert!(e.len() < 2000, "{} bytes", e.len());
    let (o, _) = run_cfg(
        "huge-preset",
        &format!("[vehicle]\npreset = \"{key}\"\n"),
        &["optimize", "CFG"],
    );
    let e = rejected(&o, &["unknown vehicle preset"], &[]);
    assert!(e.len() < 2000, "{} bytes", e.len());
    let list = vec!["10"; 30_000].join(","); // 90 kB: below the 128 kB limit of one argument
    let (o, _) = run_cfg("huge-speeds", "", &["sweep", "CFG", "--speeds", &list]);
    let e = rejected(&o, &["--speeds"], &[]);
    assert!(e.len() < 1000, "{} bytes", e.len());
}

/// Implausible inputs are rejected with the reason, not accepted silently.
#[test]
fn almost_surely_wrong_inputs_are_rejected() {
    let zero = "[cost.weights]\nseat_acceleration = 0.0\nheave_velocity = 0.0\nroll_rate = 0.0\npitch_rate = 0.0\ndeflection = 0.0\ntyre_force = 0.0\n";
    let (o, path) = run_cfg("zero-weights", zero, &["optimize", "CFG"]);
    rejected(&o, &[&path, "cost.weights", "identically zero"], &[]);
    // Only a weight on an output the quarter car lacks: zero as well.
    let (o, _) = run_cfg(
        "zero-weights-quarter",
        &format!(
            "[vehicle]\npreset = \"quarter-car\"\n{}",
            zero.replace("roll_rate = 0.0", "roll_rate = 5.0")
        ),
        &["evaluate", "CFG"],
    );
    rejected(&o, &["identically zero"], &[]);
    let (o, path) = run_cfg(
        "bounds-three",
        "[structure.bounds]\nkf = [5000.0, 60000.0, 1.0]\n",
        &["optimize", "CFG"],
    );
    rejected(
        &o,
        &[&path, "structure.bounds.kf", "3 numbers", "exactly two"],
        &[],
    );
    let (o, path) = run_cfg(
        "entries-four",
        "[vehicle]\npreset = \"quarter-car\"\n[structure]\nkind = \"linear\"\n[[structure.parameters]]\nname = \"k\"\nentries = [[0, 0, 1.0, 5.0]]\nstart = 2e4\n",
        &["optimize", "CFG"],
    );
    rejected(
        &o,
        &[&path, "entries[0]", "4 numbers", "exactly three"],
        &[],
    );
    let (o, _) = run_cfg("dup-speeds", "", &["sweep", "CFG", "--speeds", "10,20,10"]);
    rejected(
        &o,
        &["--speeds", "speed 10 appears twice", "entries 1 and 3"],
        &[],
    );
    let (o, _) = run_cfg("fast", "", &["sweep", "CFG", "--speeds", "100000"]);
    rejected(&o, &["--speeds", "0.1 to 200 m/s"], &[]);
    let (o, path) = run_cfg("fast-road", "[road]\nspeed = 1e5\n", &["optimize", "CFG"]);
    rejected(&o, &[&path, "road.speed", "0.1 to 200 m/s"], &[]);
    let (o, _) = run_cfg("wmax", "", &["freqresp", "CFG", "--wmax", "1e300"]);
    rejected(&o, &["--wmax", "1e300"], &[]);
    // Two corners at one position.
    let full = full_car_text();
    let same = replace_nth(&full, "y = -0.72\n", "y = 0.72\n", 0);
    assert_ne!(same, full);
    let (o, path) = run_cfg("same-position", &same, &["evaluate", "CFG"]);
    rejected(
        &o,
        &[
            &path,
            "vehicle.corners[1] (fr)",
            "same position",
            "corners[0] (fl)",
        ],
        &[],
    );
}

/// A seat heavier than the body is legal but almost surely a mistake: a warning on
/// standard error naming the file and the field, and the run goes on.
#[test]
fn a_seat_heavier_than_the_body_is_warned_about() {
    let full = full_car_text();
    let heavy = full.replace("mass = 60.0\n", "mass = 5000.0\n");
    assert_ne!(heavy, full, "the seat's mass is 60 in the template");
    let (o, path) = run_cfg("heavy-seat", &heavy, &["evaluate", "CFG"]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("warning") && e.contains(&path) && e.contains("seats[0] (driver).mass"),
        "{e}"
    );
    let (o, _) = run_cfg("normal-seat", &full, &["evaluate", "CFG"]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

/// A start that does not stabilize the loop is searched by default, reported on
/// stderr and in the JSON; `--no-find-stabilizing` (plant) and `start.find_stabilizing =
/// false` (configs) refuse it instead.
#[test]
fn non_stabilizing_starts_are_searched_by_default_and_reported() {
    let dir = tempdir("search-default");
    // The quarter car of examples/plant.json with k = c = 0: an undamped, unsprung body.
    let s = std::fs::read_to_string(crate::support::root().join("examples/structure.json"))
        .unwrap()
        .replace("\"start\": 20000.0", "\"start\": 0.0")
        .replace("\"start\": 1500.0", "\"start\": 0.0");
    let structure = write(&dir, "zero.json", &s);
    let o = run(&[
        "plant",
        "examples/plant.json",
        "--structure",
        &structure,
        "--json",
        "-",
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("searched a stabilizing start") && e.contains("--no-find-stabilizing"),
        "{e}"
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["start_searched"], serde_json::json!(true), "{doc:#}");
    assert_eq!(doc["converged"], serde_json::json!(true), "{doc:#}");
    let search = &doc["start_search"];
    assert!(search["evaluations"].as_u64().unwrap() > 0, "{doc:#}");
    assert!(search["abscissa"].as_f64().unwrap() < 0.0, "{doc:#}");
    assert!(
        search["start_abscissa"].as_f64().unwrap() >= -1e-6,
        "{doc:#}"
    );
    assert!(search["start"]["k"].is_number(), "{doc:#}");
    // Refused on request, naming the option.
    let o = run(&[
        "plant",
        "examples/plant.json",
        "--structure",
        &structure,
        "--no-find-stabilizing",
    ]);
    rejected(
        &o,
        &["does not stabilize", "--no-find-stabilizing", "marginal"],
        &["find_stabilizing_start"],
    );
    // A stabilizing start is not searched and says nothing.
    let o = run(&[
        "plant",
        "examples/plant.json",
        "--structure",
        "examples/structure.json",
        "--json",
        "-",
    ]);
    assert!(o.status.success());
    assert!(!stderr(&o).contains("searched"), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["start_searched"], serde_json::json!(false));

    // Configs: zero springs and dampers on the full car.
    let zero = "[start.values]\nkf = 0.0\ncf = 0.0\nkr = 0.0\ncr = 0.0\n";
    let (o, path) = run_cfg("search-config", zero, &["optimize", "CFG", "--json", "-"]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains(&path) && e.contains("searched a stabilizing start"),
        "{e}"
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["start_searched"], serde_json::json!(true), "{doc:#}");
    assert_eq!(doc["converged"], serde_json::json!(true), "{doc:#}");
    let (o, path) = run_cfg(
        "search-config-off",
        &format!("[start]\nfind_stabilizing = false\n{zero}"),
        &["optimize", "CFG"],
    );
    rejected(
        &o,
        &[
            &path,
            "does not stabilize",
            "start.find_stabilizing = false",
        ],
        &[],
    );
    // The library's key says the same; a contradiction is an error.
    let (o, _) = run_cfg(
        "search-config-lib-key",
        &format!("[optimizer]\nfind_stabilizing_start = false\n{zero}"),
        &["optimize", "CFG"],
    );
    rejected(&o, &["does not stabilize"], &[]);
    let (o, path) = run_cfg(
        "search-config-conflict",
        "[start]\nfind_stabilizing = false\n[optimizer]\nfind_stabilizing_start = true\n",
        &["optimize", "CFG"],
    );
    rejected(&o, &[&path, "contradicts"], &[]);
}
