//! Trade-off fronts through `suspension front` end to end: files, JSON keys, table, flags, bad
//! configs naming the field, exit codes, Ctrl-C keeping the finished points as the sweep does;
//! each ε point equal to a cold constrained `suspension optimize`, and goal 2's end of a
//! several-output front a lexicographic optimum. The front's numbers against a brute-force
//! grid, the multiplier slopes and the non-dominated filter are the study crate's tests
//! (`crates/suspension-study/tests/it/front.rs`).

use crate::support::{root, run, stderr, stdout, tempdir, write};
use serde_json::Value;

/// A quick front: the quarter car's cost against travel, seven points (the study crate's
/// front tests use the same problem).
const QUARTER: &str = r#"
[vehicle]
preset = "quarter-car"
[road]
class = "C"
speed = 20.0
[structure]
kind = "passive"
[structure.bounds]
k = [5000.0, 60000.0]
c = [300.0, 6000.0]
[front]
x = "cost"
y = "deflection[w]"
points = 7
"#;

fn json(p: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// End to end on the shipped example and on the paper's config (defaults: cost against the
/// largest tyre load ratio): exit 0, the six files, every point's JSON keys, the designs marked,
/// the table; flags override `[front]`; `--json -` prints the JSON instead of the table.
#[test]
fn front_command_end_to_end() {
    let d = tempdir("front-e2e");
    let out = d.join("out");
    let o = run(&[
        "front",
        "examples/front_comfort_road_holding.toml",
        "--points",
        "5",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in suspension_cli::front::SET {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j = json(&out.join("front.json"));
    assert_eq!(j["complete"], true);
    assert_eq!(j["x"]["goal"], "seat_acceleration[driver]");
    assert_eq!(j["y"]["outputs"].as_array().unwrap().len(), 4);
    let pts = j["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    for pt in pts {
        for key in [
            "epsilon",
            "x",
            "y",
            "parameters",
            "termination",
            "converged",
            "dominated",
            "constraints",
            "slope",
            "kind",
        ] {
            assert!(pt.get(key).is_some(), "missing {key} in {pt}");
        }
        assert_eq!(pt["parameters"].as_object().unwrap().len(), 4);
        if pt["kind"] == "epsilon" {
            let cons = pt["constraints"].as_array().unwrap();
            assert_eq!(cons.len(), 4);
            assert!(cons
                .iter()
                .all(|c| c["multiplier"].as_f64().unwrap() >= 0.0));
            assert!(cons.iter().any(|c| c["active"] == true));
        }
    }
    let names: Vec<&str> = j["designs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"nominal (Table 2)"), "{names:?}");
    let csv = std::fs::read_to_string(out.join("front.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.lines().next().unwrap().contains("dominated"));
    let t = stdout(&o);
    assert!(
        t.contains("goal-1 optimum") && t.contains("goal-2 optimum"),
        "{t}"
    );
    assert!(std::fs::read(out.join("front.svg"))
        .unwrap()
        .starts_with(b"<svg"));

    // The paper's config with the defaults; `--json -` instead of the table.
    let o = run(&[
        "front",
        "examples/paper_full_car.toml",
        "--points",
        "3",
        "--quiet",
        "--out",
        d.join("paper").to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["x"]["goal"], "cost");
    assert_eq!(j["y"]["goal"], "tyre_force[*]");
    assert_eq!(j["y"]["ratio"], true);
    // eq. (39) is (nearly) the cost's optimum: its cost within 1e-4 of the front's end.
    let pts = j["points"].as_array().unwrap();
    let xmin = pts.last().unwrap()["x"].as_f64().unwrap();
    let eq39 = j["designs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["name"] == "eq. (39)")
        .unwrap()["x"]
        .as_f64()
        .unwrap();
    assert!(eq39 >= xmin && eq39 < xmin * 1.0001, "{eq39} vs {xmin}");

    // Flags over [front]: a user range, SI units.
    let o = run(&[
        "front",
        "examples/front_comfort_road_holding.toml",
        "--y",
        "deflection[fl]",
        "--range",
        "0.004:0.005",
        "--points",
        "2",
        "--quiet",
        "--out",
        d.join("flags").to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["y"]["ratio"], false);
    assert_eq!(j["y"]["unit"], "m");
    assert_eq!(j["range_source"], "--range");
    let eps: Vec<f64> = j["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["epsilon"].as_f64().unwrap())
        .collect();
    assert_eq!(eps, vec![0.004, 0.005]);
    std::fs::remove_dir_all(&d).ok();
}

/// Bad `[front]` fields and flags: exit 2, the message names the field (or flag).
#[test]
fn bad_front_config_names_the_field() {
    let d = tempdir("front-bad");
    let cases: &[(&str, &[&str], &str)] = &[
        ("[front]\npoints = 1\n", &[], "front.points"),
        ("[front]\ny = \"cost\"\n", &[], "front.y"),
        ("[front]\nx = \"nope\"\n", &[], "front.x"),
        ("[front]\nx = \"tyre_force[*]\"\n", &[], "front.x"),
        ("[front]\ny = \"nope[*]\"\n", &[], "front.y"),
        (
            "[front]\ny = \"deflection[fl]\"\nratio = true\n",
            &[],
            "front.ratio",
        ),
        ("[front]\nrange = [0.2, 0.1]\n", &[], "front.range"),
        ("[front]\nrange = [0.1]\n", &[], "front.range"),
        ("[front]\nz = 1\n", &[], "unknown field `z`"),
        ("", &["--range", "1:x"], "--range"),
        ("", &["--range", "0:1"], "--range"),
        ("", &["--points", "1000"], "front.points"),
    ];
    for (i, (text, flags, word)) in cases.iter().enumerate() {
        let cfg = write(&d, &format!("c{i}.toml"), text);
        let mut args = vec!["front", cfg.as_str(), "--quiet", "--out"];
        let out = d.join(format!("o{i}"));
        args.push(out.to_str().unwrap());
        args.extend_from_slice(flags);
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{text:?} {flags:?}: {err}");
        assert!(
            err.contains(word),
            "{text:?} {flags:?}: `{word}` not in {err}"
        );
        assert!(!out.join("front.json").exists());
    }
    std::fs::remove_dir_all(&d).ok();
}

/// Ctrl-C after the first point: exit 130, the finished points in `OUT/partial/`
/// (`complete: false`), `OUT`'s earlier complete set byte for byte as it was.
#[cfg(unix)]
#[test]
fn interrupted_front_keeps_finished_points() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let d = tempdir("front-int");
    let out = d.join("out");
    let quick = write(&d, "quick.toml", QUARTER);
    let o = run(&["front", &quick, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let files = |dir: &std::path::Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .map(|p| {
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        v.sort();
        v
    };
    let before = files(&out);
    assert_eq!(before.len(), 6);
    // A full car with 40 extra seats (~110 states): each ε point takes about a second of CPU
    // time in the test profile, the 12 points 10-20 s.
    let mut slow = String::from_utf8(run(&["example-config", "full-car-8dof"]).stdout).unwrap();
    for i in 0..40 {
        slow.push_str(&format!(
            "\n[[vehicle.seats]]\nname = \"s{i}\"\nmass = {}.0\nstiffness = {}.0\ndamping = {}.0\nx = {:.3}\ny = {:.2}\n",
            30 + i % 40,
            9000 + 100 * (i % 40),
            700 + 10 * (i % 40),
            -1.0 + 0.05 * i as f64,
            if i % 2 == 0 { 0.3 } else { -0.3 }
        ));
    }
    let slow = write(&d, "slow.toml", &slow);
    let mut child = Command::new(env!("CARGO_BIN_EXE_suspension"))
        .args([
            "front",
            &slow,
            "--points",
            "12",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let err = child.stderr.take().unwrap();
    let mut lines = BufReader::new(err).lines().map_while(Result::ok);
    // Progress names the point being solved: once it is the second, the first is finished.
    let mut seen = Vec::new();
    for l in lines.by_ref() {
        // `front: 1/12 point 2/12, ε = …: iteration …`
        let solving = l
            .split("point ")
            .nth(1)
            .and_then(|t| t.split('/').next())
            .and_then(|t| t.parse::<usize>().ok());
        let hit = l.starts_with("front: ") && solving.is_some_and(|k| k >= 2);
        seen.push(l);
        if hit {
            break;
        }
    }
    assert!(
        seen.last().is_some_and(|l| l.contains("point ")),
        "no progress line: {seen:?}"
    );
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let status = child.wait().unwrap();
    let rest: Vec<String> = lines.collect();
    let err = rest.join("\n");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(files(&out), before, "the earlier complete set changed");
    let j = json(&out.join(suspension_cli::front::PARTIAL).join("front.json"));
    assert_eq!(j["complete"], false);
    let pts = j["points"].as_array().unwrap();
    assert!(!pts.is_empty());
    assert!(pts.iter().all(|p| p["termination"] != "Interrupted"));
    std::fs::remove_dir_all(&d).ok();
}

const QUARTER_COMFORT: &str = r#"
[vehicle]
preset = "quarter-car"
[road]
class = "C"
speed = 20.0
[cost.weights]
seat_acceleration = 1.0
heave_velocity = 0.0
deflection = 0.0
tyre_force = 0.0
[structure]
kind = "passive"
[structure.bounds]
k = [5000.0, 60000.0]
"#;

/// The front warm-starts each ε point from the previous design, and with the comfort goal that
/// design sits on the spring's lower bound (5000 N/m), where the sine map of eq. (36) is
/// stationary; a point left there would be 1.5 % above the optimum at ε = 680 N. Each point
/// equals an independent cold `suspension optimize` of the same problem (the config with
/// `[[constraints]] tyre_force[w] ≤ ε` from the config's start), and is reported converged
/// with the constraint active.
#[test]
fn front_points_equal_cold_constrained_optima_off_the_bounds() {
    let dir = tempdir("front-cold");
    let cfg = write(&dir, "q.toml", QUARTER_COMFORT);
    let out = dir.join("front");
    let o = run(&[
        "front",
        &cfg,
        "--x",
        "seat_acceleration[body]",
        "--y",
        "tyre_force[w]",
        "--no-ratio",
        "--range",
        "680:800",
        "--points",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    for p in points {
        let eps = p["epsilon"].as_f64().unwrap();
        assert_eq!(p["converged"], true, "{p}");
        let text = format!(
            "{QUARTER_COMFORT}\n[[constraints]]\noutput = \"tyre_force[w]\"\nmax = {eps}\n"
        );
        let c = write(&dir, &format!("cold-{eps}.toml"), &text);
        let oc = run(&["optimize", &c, "--json", "-"]);
        assert_eq!(oc.status.code(), Some(0), "{}", stderr(&oc));
        let cold: Value = serde_json::from_str(&stdout(&oc)).unwrap();
        assert_eq!(cold["converged"], true, "{cold}");
        let (xf, xc) = (p["x"].as_f64().unwrap(), cold["h2_norm"].as_f64().unwrap());
        assert!(
            (xf / xc - 1.0).abs() <= 1e-7,
            "ε = {eps}: front x = {xf}, cold optimum {xc}"
        );
        let k = p["parameters"]["k"].as_f64().unwrap();
        assert!(k > 5000.0 * 1.01, "ε = {eps}: k = {k} stayed on its bound");
    }
}

/// With four tyres, goal 2's end of the full-car front is the lexicographic optimum, not the
/// minimum of the smooth stand-in `Σ_i (σ_i / W_i)²` (which leaves comfort unoptimized:
/// 0.23414 m/s², while 0.23023 m/s² meets the same largest tyre ratio): equal to a cold
/// `suspension optimize` of comfort subject to every tyre ratio ≤ that end's ratio.
#[test]
fn the_goal_2_end_of_a_several_output_front_is_a_lexicographic_optimum() {
    let dir = tempdir("front-lex");
    let base =
        std::fs::read_to_string(root().join("examples/front_comfort_road_holding.toml")).unwrap();
    let cfg = write(&dir, "f.toml", &base);
    let out = dir.join("front");
    let o = run(&[
        "front",
        &cfg,
        "--points",
        "3",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let end = doc["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["kind"] == "y_optimum")
        .expect("goal-2 end")
        .clone();
    assert_eq!(end["converged"], true, "{end}");
    assert_eq!(end["dominated"], false, "{end}");
    let y = end["y"].as_f64().unwrap();
    // The same problem, solved cold: comfort only (the example's `[front]` and `[[designs]]`
    // cut off), every tyre at most the end's ratio.
    let mut cold = String::new();
    for line in base.lines() {
        if line.starts_with("[front]") || line.starts_with("[[designs]]") {
            break;
        }
        cold.push_str(line);
        cold.push('\n');
    }
    cold.push_str(
        "[cost.weights]\nseat_acceleration = 1.0\nheave_velocity = 0.0\nroll_rate = 0.0\n\
         pitch_rate = 0.0\ndeflection = 0.0\ntyre_force = 0.0\n",
    );
    for t in ["fl", "fr", "rl", "rr"] {
        cold.push_str(&format!(
            "[[constraints]]\noutput = \"tyre_force[{t}]\"\nmax_ratio = {y}\n"
        ));
    }
    let c = write(&dir, "cold.toml", &cold);
    let oc = run(&["optimize", &c, "--json", "-"]);
    assert_eq!(oc.status.code(), Some(0), "{}", stderr(&oc));
    let cold: Value = serde_json::from_str(&stdout(&oc)).unwrap();
    assert_eq!(cold["converged"], true, "{cold}");
    let (xf, xc) = (
        end["x"].as_f64().unwrap(),
        cold["h2_norm"].as_f64().unwrap(),
    );
    assert!(
        xf <= xc * (1.0 + 1e-6),
        "goal-2 end x = {xf}, cold comfort optimum at the same tyre ratio {xc}"
    );
}
