//! Inputs of the command: load-case sweeps, fixed parameters under `max_sag`, configs from
//! standard input, negative values on the command line, and inputs that are errors naming the
//! field rather than silently accepted.

use crate::support::{run, stderr, stdout, tempdir, write};
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

fn json_ok(args: &[&str]) -> Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&o)))
}

/// Runs the binary with `input` on standard input.
fn run_stdin(args: &[&str], input: &str) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args(args)
        .current_dir(crate::support::root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the suspension binary runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// Exit status 2 and every piece of `needles` in the message.
fn fails_with(args: &[&str], needles: &[&str]) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?} should fail: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: message lacks `{n}`: {err}");
    }
    err
}

/// `sweep` of the load-case example sweeps the whole study. Its point at the config's
/// own speed is `optimize` of the config (the same cost to 1e-9), and the gross-load travel
/// limit holds at every swept speed (the gross case is not dropped; dropped, its front
/// deflection would be 4.67 mm against 4.5 mm).
#[test]
fn sweep_of_load_cases_sweeps_the_whole_study() {
    let cfg = "examples/load_cases.toml";
    let opt = json_ok(&["optimize", cfg, "--json", "-"]);
    let dir = tempdir("load-case-sweep");
    let out = dir.join("sw").display().to_string();
    let o = run(&[
        "sweep",
        cfg,
        "--speeds",
        "25,30",
        "--fixed-at",
        "30",
        "--out",
        &out,
        "--quiet",
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 operating points (curb, gross)"),
        "{}",
        stderr(&o)
    );
    let sw: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let points = sw["points"].as_array().unwrap();
    let at30 = points.iter().find(|p| p["speed"] == 30.0).unwrap();
    let j_sweep = at30["optimal"]["h2_norm"].as_f64().unwrap().powi(2);
    let j_opt = opt["objective"]["cost"].as_f64().unwrap();
    assert!(
        (j_sweep - j_opt).abs() <= 1e-9 * j_opt,
        "sweep at 30 m/s: J = {j_sweep}, optimize: J = {j_opt}"
    );
    for (k, v) in opt["parameters"].as_object().unwrap() {
        let s = at30["optimal"]["parameters"][k].as_f64().unwrap();
        let v = v.as_f64().unwrap();
        assert!(
            (s - v).abs() <= 1e-9 * v.abs(),
            "{k}: sweep {s}, optimize {v}"
        );
    }
    // Every case's rows are in the sweep (per point), and its constraints hold at every speed.
    assert!(at30["optimal"]["rows"]["travel_front@gross"].is_number());
    for p in points {
        let cons = p["optimal"]["constraints"].as_array().unwrap();
        assert_eq!(cons.len(), 4, "2 constraints at 2 points: {cons:?}");
        let gross = cons
            .iter()
            .find(|c| c["output"] == "deflection[fl]" && c["point"] == "gross")
            .unwrap();
        let (v, lim) = (
            gross["value"].as_f64().unwrap(),
            gross["limit"].as_f64().unwrap(),
        );
        assert_eq!(lim, 0.0045);
        assert!(v <= lim * (1.0 + 1e-6), "at {}: {v} > {lim}", p["speed"]);
    }
    let csv = std::fs::read_to_string(dir.join("sw/sweep.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .contains("optimal_travel_front@gross [mm]"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Points that differ in speed and in roughness (or load) cannot be swept over speed
/// (every point would be put at each speed); points differing in speed only are swept one
/// speed at a time.
#[test]
fn sweep_refuses_a_study_across_speeds_and_loads() {
    let dir = tempdir("sweep-speeds");
    let cfg = write(
        &dir,
        "two_speeds.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\n\
         [[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = 20.0\nclass = \"C\"\n",
    );
    let out = dir.join("sw").display().to_string();
    fails_with(
        &["sweep", &cfg, "--speeds", "10,20", "--out", &out, "--quiet"],
        &["differ in speed", "10", "20"],
    );
    assert!(!dir.join("sw").exists());
    let cfg = write(
        &dir,
        "speeds_only.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\n\
         [[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = 20.0\n",
    );
    let o = run(&["sweep", &cfg, "--speeds", "10,20", "--out", &out, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("differ only in speed"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

const FULL_CAR: &str = "[vehicle]\npreset = \"full-car-8dof\"\n[road]\nclass = \"B\"\n\
                        speed = 30.0\n[structure]\nkind = \"passive\"\n";

/// `transform = "fixed"` with `max_sag` keeps every fixed value exactly (the sag bound does
/// not replace the fixed transform; the springs are not optimized).
#[test]
fn max_sag_does_not_move_fixed_parameters() {
    let dir = tempdir("sag-fixed");
    let cfg = write(
        &dir,
        "fixed.toml",
        &format!(
            "{FULL_CAR}transform = \"fixed\"\nmax_sag = 0.15\n\
             [start.values]\nkf = 30000.0\nkr = 31000.0\ncf = 1500.0\ncr = 1400.0\n"
        ),
    );
    for cmd in ["optimize", "evaluate"] {
        let j = json_ok(&[cmd, &cfg, "--json", "-"]);
        for (k, v) in [
            ("kf", 30000.0),
            ("kr", 31000.0),
            ("cf", 1500.0),
            ("cr", 1400.0),
        ] {
            assert_eq!(
                j["parameters"][k].as_f64(),
                Some(v),
                "{cmd}: {k}: {}",
                j["parameters"]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A fixed value below its sag bound is an error naming the parameter, its value, the
/// bound and the `max_sag` source (the value is not lifted above the bound).
#[test]
fn a_fixed_value_below_its_sag_bound_is_an_error() {
    let dir = tempdir("sag-fixed-low");
    for (name, extra) in [
        ("list.toml", "fixed = [\"kf\"]\nmax_sag = 0.05\n"),
        ("transform.toml", "transform = \"fixed\"\nmax_sag = 0.15\n"),
    ] {
        let cfg = write(&dir, name, &format!("{FULL_CAR}{extra}"));
        for cmd in ["optimize", "evaluate"] {
            fails_with(
                &[cmd, &cfg],
                &[
                    "fixed parameter `kf` = 20984.8",
                    "below its lower bound",
                    "structure.max_sag",
                ],
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `-` reads the config (or the plant) from standard input.
#[test]
fn a_config_can_come_from_standard_input() {
    let text =
        std::fs::read_to_string(crate::support::root().join("examples/quarter_car.toml")).unwrap();
    let o = run_stdin(&["optimize", "-", "--json", "-"], &text);
    assert!(o.status.success(), "{}", stderr(&o));
    let from_stdin: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let from_file = json_ok(&["optimize", "examples/quarter_car.toml", "--json", "-"]);
    assert_eq!(from_stdin["objective"], from_file["objective"]);
    // Errors name standard input.
    let o = run_stdin(&["evaluate", "-"], "[road]\nspeed = -1.0\n");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("<stdin>"), "{}", stderr(&o));
    let o = run_stdin(&["evaluate", "-"], "");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("standard input"), "{}", stderr(&o));
    // The plant command too.
    let plant =
        std::fs::read_to_string(crate::support::root().join("examples/plant.json")).unwrap();
    let o = run_stdin(
        &[
            "plant",
            "-",
            "--structure",
            "examples/structure.json",
            "--evaluate",
            "--json",
            "-",
        ],
        &plant,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A negative number is a value (`--fixed-at -5` reaches the speed check; clap's
/// tip `-- -5` made it a positional argument).
#[test]
fn negative_values_reach_their_own_checks() {
    let dir = tempdir("negative");
    let out = dir.join("sw").display().to_string();
    let cfg = "examples/quarter_car.toml";
    let err = fails_with(
        &["sweep", cfg, "--fixed-at", "-5", "--out", &out],
        &["fixed_at", "-5"],
    );
    assert!(!err.contains("-- -5"), "{err}");
    fails_with(
        &["sweep", cfg, "--speeds", "-5:40:1", "--out", &out],
        &["--speeds", "-5"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A missing output folder is created with a note naming it.
#[test]
fn a_created_output_folder_is_noted() {
    let dir = tempdir("created-folder");
    let out = dir.join("a/b");
    let o = run(&[
        "sweep",
        "examples/quarter_car.toml",
        "--speeds",
        "10,20",
        "--out",
        &out.display().to_string(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("note: created output folder {}", out.display())),
        "{}",
        stderr(&o)
    );
    // An existing folder: no note.
    let o = run(&[
        "sweep",
        "examples/quarter_car.toml",
        "--speeds",
        "10,20",
        "--out",
        &out.display().to_string(),
        "--quiet",
    ]);
    assert!(
        !stderr(&o).contains("created output folder"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Inputs that were silently accepted are errors naming the field and the numbers.
#[test]
fn suspicious_structure_and_config_inputs_are_refused() {
    let dir = tempdir("refused");
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "neg_bound.toml",
            "[structure.bounds]\ncf = [-500.0, 3000.0]\n",
            &["structure.bounds.cf", "cannot be negative"],
        ),
        (
            "neg_tie.toml",
            "[[structure.ties]]\nparameter = \"cr\"\nto = \"cf\"\nratio = -0.8\n",
            &["structure.ties[0].ratio", "-0.8", "> 0"],
        ),
        (
            "zero_tie.toml",
            "[[structure.ties]]\nparameter = \"cr\"\nto = \"cf\"\nratio = 0.0\n",
            &["structure.ties[0].ratio", "> 0"],
        ),
        (
            "bar.toml",
            "anti_roll_bars = { f = 1e12 }\n",
            &["structure.anti_roll_bars.f", "1e12"],
        ),
        (
            "design.toml",
            "[[designs]]\nname = \"bad\"\nvalues = { kq = 1.0 }\n",
            &["designs[0] (bad)", "unknown parameter `kq`"],
        ),
        (
            "points.toml",
            "[[road.points]]\nname = \"a\"\nspeed = 30.0\n[[road.points]]\nname = \"a\"\nspeed = 30.0\n",
            &["road.points[1].name", "repeats road.points[0]"],
        ),
    ];
    for (name, extra, needles) in cases {
        // Keys of `[structure]` go right after its header; other tables after the base.
        let text = if extra.starts_with('[') {
            format!("{FULL_CAR}{extra}")
        } else {
            FULL_CAR.replace(
                "kind = \"passive\"\n",
                &format!("kind = \"passive\"\n{extra}"),
            )
        };
        let cfg = write(&dir, name, &text);
        fails_with(&["optimize", &cfg], needles);
    }
    // `gradient_tolerance` under the paper's rule: a warning.
    let cfg = write(
        &dir,
        "paper_tol.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[optimizer]\nstop = \"paper\"\ngradient_tolerance = 1e-12\n",
    );
    let o = run(&["evaluate", &cfg]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning") && stderr(&o).contains("gradient_tolerance"));
    // A plant with B1 = 0: no disturbance reaches the cost.
    let plant = write(
        &dir,
        "b1.json",
        r#"{"A": [[-1.0]], "B1": [[0.0]], "B2": [[1.0]], "C1": [[1.0]], "D12": [[1.0]], "C2": [[1.0]]}"#,
    );
    fails_with(
        &["plant", &plant, "--structure", "full"],
        &["B1", "no disturbance"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ignored keys and a seat far outside the body are errors naming the field.
#[test]
fn ignored_keys_and_a_seat_outside_the_body_are_refused() {
    let dir = tempdir("ignored-keys");
    let cases: [(&str, &str, &[&str]); 3] = [
        (
            "fit.toml",
            "[vehicle]\npreset = \"quarter-car\"\n[road]\nclass = \"B\"\nfit = { order = 4 }\n",
            &["road.fit", "neither"],
        ),
        (
            "z.toml",
            "[vehicle]\npreset = \"full-car-7dof\"\n[[vehicle.comfort_points]]\n\
             name = \"floor\"\nx = 1.0\ny = 0.35\nz = 0.8\n",
            &["comfort_points[0] (floor).z", "vertical"],
        ),
        (
            "seat.toml",
            "[vehicle]\npreset = \"full-car-8dof\"\n[[vehicle.seats]]\nname = \"driver\"\n\
             mass = 80.0\nstiffness = 50000.0\ndamping = 1000.0\nx = 0.3\ny = 30.0\n",
            &["seats[0]", ".y", "30 m lies outside the vehicle", "a seat"],
        ),
    ];
    for (name, text, needles) in cases {
        let cfg = write(&dir, name, text);
        fails_with(&["evaluate", &cfg], needles);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Empty parameter names are refused (duplicates already were) in a config's linear
/// structure and in a plant's structure JSON.
#[test]
fn empty_and_duplicate_parameter_names_are_refused() {
    let dir = tempdir("param-names");
    let linear = |a: &str, b: &str| {
        format!(
            "[vehicle]\npreset = \"quarter-car\"\n[structure]\nkind = \"linear\"\n\
             [[structure.parameters]]\nname = \"{a}\"\nentries = [[0, 0, -1.0]]\nstart = 20000.0\n\
             [[structure.parameters]]\nname = \"{b}\"\nentries = [[0, 1, -1.0]]\nstart = 1000.0\n"
        )
    };
    let cfg = write(&dir, "empty.toml", &linear("", "c"));
    fails_with(
        &["evaluate", &cfg],
        &["structure.parameters[0].name", "empty"],
    );
    let cfg = write(&dir, "dup.toml", &linear("k", "k"));
    fails_with(&["evaluate", &cfg], &["`k`", "unique"]);
    let s = write(
        &dir,
        "s.json",
        r#"{"parameters": [{"name": " ", "entries": [[0, 0, 1.0]], "start": 1.0}]}"#,
    );
    fails_with(
        &[
            "plant",
            "examples/plant.json",
            "--structure",
            &s,
            "--evaluate",
        ],
        &["parameters[0].name", "empty"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
