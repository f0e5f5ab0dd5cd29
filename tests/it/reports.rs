//! Honest reports, end to end through the binary:
//! non-converged sweep points flagged in the table, CSV, stderr and figures; one complete JSON
//! block per operating point and the objective named as such; `null` plus a reason for
//! non-finite numbers; gradients in physical units checked against central differences of
//! the cost; tables sized from their content; bounded digits in messages.

use crate::support::{root, run, stderr, stdout, tempdir, write};
use serde_json::Value;
use std::path::Path;

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}, stderr: {}",
        o.status.code(),
        stderr(o)
    );
    stdout(o)
}

fn json_of(o: &std::process::Output) -> Value {
    serde_json::from_str(&ok(o)).expect("stdout is one JSON document")
}

/// CSV header and rows as text fields.
fn csv_text(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    let header = split(lines.next().unwrap());
    let rows: Vec<Vec<String>> = lines.map(split).collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "row length: {r:?}");
    }
    (header, rows)
}

fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {h:?}"))
}

/// Checks that every non-converged speed of a sweep is flagged in the JSON, the CSV, the table
/// (`*` + legend), stderr (`N of M speeds did not converge`) and the figures; returns the
/// number of non-converged speeds.
fn check_flagging(o: &std::process::Output, out: &Path) -> usize {
    let table = ok(o);
    let err = stderr(o);
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let pts = j["points"].as_array().unwrap();
    let bad: Vec<f64> = pts
        .iter()
        .filter(|p| !p["optimal"]["converged"].as_bool().unwrap())
        .map(|p| p["speed"].as_f64().unwrap())
        .collect();
    // `converged` agrees with the termination name (only the gradient criteria converge).
    for p in pts {
        let t = p["optimal"]["termination"].as_str().unwrap();
        assert_eq!(
            p["optimal"]["converged"].as_bool().unwrap(),
            t == "GradientTolerance" || t == "PaperGradientTolerance",
            "{p}"
        );
    }
    assert_eq!(
        j["not_converged"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect::<Vec<_>>(),
        bad
    );
    // CSV: termination and converged columns, row by row as in the JSON.
    let (h, rows) = csv_text(&out.join("sweep.csv"));
    let (ct, cc) = (col(&h, "optimal_termination"), col(&h, "optimal_converged"));
    assert_eq!(rows.len(), pts.len());
    for (r, p) in rows.iter().zip(pts) {
        assert_eq!(r[ct], p["optimal"]["termination"].as_str().unwrap());
        assert_eq!(
            r[cc],
            p["optimal"]["converged"].as_bool().unwrap().to_string()
        );
    }
    // Table: a `*` with the termination on exactly the non-converged speeds, and a legend.
    let starred: Vec<f64> = table
        .lines()
        .filter(|l| l.contains(" * "))
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(starred, bad, "table:\n{table}");
    let n = bad.len();
    if n > 0 {
        assert!(
            table.contains(&format!("* not converged ({n} of {} speeds)", pts.len())),
            "{table}"
        );
        assert!(
            err.contains(&format!("{n} of {} speeds did not converge", pts.len())),
            "stderr: {err}"
        );
        for f in ["fig4.svg", "fig5.svg"] {
            let svg = std::fs::read_to_string(out.join(f)).unwrap();
            assert!(svg.contains("not converged"), "{f} has no marker legend");
        }
    } else {
        assert!(!table.contains("not converged") && !err.contains("did not converge"));
        let svg = std::fs::read_to_string(out.join("fig4.svg")).unwrap();
        assert!(!svg.contains("not converged"));
    }
    n
}

/// A deterministic non-convergence: an iteration budget of 2 ends every speed on
/// `MaxIterations`.
#[test]
fn sweep_flags_runs_stopped_by_a_limit() {
    let d = tempdir("rep-sweep-limit");
    let cfg = write(
        &d,
        "q.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[optimizer]\nmax_iterations = 2\n",
    );
    let out = d.join("out");
    let o = run(&[
        "sweep",
        &cfg,
        "--speeds",
        "10,20,30",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let n = check_flagging(&o, &out);
    assert_eq!(n, 3, "stdout: {}", stdout(&o));
    assert!(stderr(&o).contains("MaxIterations at 10, 20, 30 m/s"));
}

/// With `--json -` no table is printed, so the stderr note must point at the JSON instead of
/// a `*` in a table the user never sees.
#[test]
fn sweep_note_without_table_points_at_the_json() {
    let d = tempdir("rep-sweep-json");
    let cfg = write(
        &d,
        "q.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[optimizer]\nmax_iterations = 2\n",
    );
    let out = d.join("out");
    let o = run(&[
        "sweep",
        &cfg,
        "--speeds",
        "10,20",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
        "--quiet",
    ]);
    let j: Value = serde_json::from_str(&ok(&o)).expect("stdout is the JSON alone");
    assert_eq!(j["not_converged"].as_array().unwrap().len(), 2);
    let err = stderr(&o);
    assert!(err.contains("2 of 2 speeds did not converge"), "{err}");
    assert!(!err.contains("in the table"), "{err}");
    assert!(err.contains("`\"converged\": false` in the JSON"), "{err}");
}

/// `examples/half_car_pitch.toml` over 5:40:1, where the
/// optimum of the low speeds lies where a spring goes to zero. Whatever the optimizer ends
/// on there, every speed that is not converged is flagged, and the table prints the
/// near-zero springs with significant digits (never `0.0` for 0.0003 N/m): each
/// parameter cell reads back within its printed precision of the CSV value.
#[test]
fn half_car_sweep_flags_every_non_converged_speed() {
    let d = tempdir("rep-sweep-half");
    let out = d.join("out");
    let o = run(&[
        "sweep",
        "examples/half_car_pitch.toml",
        "--speeds",
        "5:40:1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    check_flagging(&o, &out);
    let table = stdout(&o);
    let (h, rows) = csv_text(&out.join("sweep.csv"));
    let names = ["kf [N/m]", "cf [N s/m]", "kr [N/m]", "cr [N s/m]"];
    let lines: Vec<&str> = table
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with('*'))
        .collect();
    assert_eq!(lines.len(), rows.len());
    for (line, r) in lines.iter().zip(&rows) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        for (k, n) in names.iter().enumerate() {
            let printed: f64 = cells[1 + k].parse().unwrap();
            let exact: f64 = r[col(&h, &format!("optimal_{n}"))].parse().unwrap();
            // One decimal from 1 on, 3 significant digits below (a spring of 2.7e-4 N/m
            // printed as `0.0` fails here).
            let tol = if exact.abs() >= 1.0 {
                0.05 + 1e-12 * exact.abs()
            } else {
                5e-3 * exact.abs()
            };
            assert!(
                (printed - exact).abs() <= tol,
                "{n}: printed {printed} for {exact} in `{line}`"
            );
        }
    }
}

/// With several operating points each point has its own complete block, the
/// objective is named `objective.cost = Σ w_k J_k`, and no top-level `h2_norm`/`rms` belongs
/// to one point only. Each block equals a single-point evaluation at that point's speed.
#[test]
fn several_operating_points_each_get_a_complete_block() {
    let d = tempdir("rep-multi");
    let cfg = write(
        &d,
        "m.toml",
        "[vehicle]\npreset = \"half-car-pitch\"\n[[road.points]]\nspeed = 15.0\nweight = 2.0\n\
         [[road.points]]\nspeed = 30.0\nweight = 0.5\n",
    );
    let j = json_of(&run(&["evaluate", &cfg, "--json", "-"]));
    let pts = j["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    assert!(j.get("h2_norm").is_none() && j.get("rms").is_none(), "{j}");
    let mut sum = 0.0;
    for (p, (speed, w)) in pts.iter().zip([(15.0, 2.0), (30.0, 0.5)]) {
        assert_eq!(p["speed"].as_f64().unwrap(), speed);
        assert_eq!(p["weight"].as_f64().unwrap(), w);
        let cost = p["cost"].as_f64().unwrap();
        let h2 = p["h2_norm"].as_f64().unwrap();
        assert!((h2 * h2 - cost).abs() <= 1e-12 * cost);
        assert!(p["stability"]["stable"].as_bool().unwrap());
        assert!(p["rms"]["seat_acceleration"].as_f64().unwrap() > 0.0);
        assert!(p["outputs"].as_object().unwrap().len() > 4);
        sum += w * cost;
        // The same point alone.
        let single = write(
            &d,
            &format!("s{speed}.toml"),
            &format!("[vehicle]\npreset = \"half-car-pitch\"\n[road]\nspeed = {speed:?}\n"),
        );
        let s = json_of(&run(&["evaluate", &single, "--json", "-"]));
        assert_eq!(s["h2_norm"], p["h2_norm"]);
        assert_eq!(s["rms"], p["rms"]);
        assert_eq!(s["outputs"], p["outputs"]);
        assert_eq!(s["points"][0]["h2_norm"], s["h2_norm"]);
        assert_eq!(s["objective"]["cost"], p["cost"]);
    }
    let cost = j["objective"]["cost"].as_f64().unwrap();
    assert!((cost - sum).abs() <= 1e-12 * sum, "{cost} vs {sum}");
    let sq = j["objective"]["sqrt_cost"].as_f64().unwrap();
    assert!((sq * sq - cost).abs() <= 1e-12 * cost);
    // The table names the objective too.
    let t = ok(&run(&["evaluate", &cfg]));
    assert!(
        t.contains("Objective (weighted sum over the operating points)"),
        "{t}"
    );
}

/// A non-finite H2 norm is `null` with a reason (never the string "inf"), in
/// `evaluate` and `plant`; `evaluate` of an unstable design reports it instead of failing.
#[test]
fn non_finite_numbers_are_null_with_a_reason() {
    let d = tempdir("rep-null");
    let cfg = write(
        &d,
        "u.toml",
        "[start.values]\nkf = 0.0\nkr = 0.0\ncf = 0.0\ncr = 0.0\n",
    );
    let o = run(&["evaluate", &cfg, "--json", "-"]);
    let j = json_of(&o);
    assert!(stderr(&o).contains("warning: design `start` at 30 m/s: unstable closed loop"));
    assert_eq!(j["h2_norm"], Value::Null);
    assert!(j["h2_norm_reason"]
        .as_str()
        .unwrap()
        .contains("unstable closed loop (spectral abscissa"));
    assert_eq!(j["objective"]["cost"], Value::Null);
    assert!(j["objective"]["reason"]
        .as_str()
        .unwrap()
        .contains("unstable"));
    assert_eq!(j["gradient"], Value::Null);
    assert!(j["gradient_reason"].is_string());
    assert_eq!(j["points"][0]["stability"]["stable"], Value::Bool(false));
    assert!(j["rms"].as_object().unwrap().values().all(Value::is_null));
    assert!(!j.to_string().contains("\"inf\""), "{j}");
    // The table says why.
    let t = ok(&run(&["evaluate", &cfg]));
    assert!(
        t.contains("H2 norm not finite: unstable closed loop"),
        "{t}"
    );

    // `plant --evaluate` at a start that does not stabilize the loop.
    let plant = std::fs::read_to_string(root().join("examples/plant.json")).unwrap();
    let pj = write(&d, "plant.json", &plant);
    let mut s: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("examples/structure.json")).unwrap(),
    )
    .unwrap();
    for p in s["parameters"].as_array_mut().unwrap() {
        p["start"] = serde_json::json!(0.0);
    }
    let sj = write(&d, "structure.json", &s.to_string());
    let j = json_of(&run(&[
        "plant",
        &pj,
        "--structure",
        &sj,
        "--evaluate",
        "--json",
        "-",
    ]));
    assert_eq!(j["h2_norm"], Value::Null, "{j}");
    assert!(j["h2_norm_reason"].as_str().unwrap().contains("unstable"));
    assert_eq!(j["stability"]["stable"], Value::Bool(false));
    assert_eq!(j["gradient"], Value::Null);
    assert!(!j.to_string().contains("\"inf\""), "{j}");
}

/// In the sweep CSV, a design that does not stabilize the vehicle (the nominal one
/// here: zero springs and dampers, with `start.find_stabilizing` for the optimum) leaves its
/// fields empty and says why in `status`; its JSON `h2_norm` is `null` with a reason.
#[test]
fn sweep_csv_leaves_non_finite_fields_empty_with_a_status() {
    let d = tempdir("rep-sweep-null");
    let cfg = write(
        &d,
        "z.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[start]\nfind_stabilizing = true\n\
         [start.values]\nk = 0.0\nc = 0.0\n",
    );
    let out = d.join("out");
    let o = run(&[
        "sweep",
        &cfg,
        "--speeds",
        "20,30",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let table = ok(&o);
    assert!(
        table.contains("inf: nominal at 20 m/s: unstable closed loop"),
        "{table}"
    );
    let (h, rows) = csv_text(&out.join("sweep.csv"));
    let (nom, opt, st) = (
        col(&h, "nominal_h2_norm [-]"),
        col(&h, "optimal_h2_norm [-]"),
        col(&h, "status"),
    );
    for r in &rows {
        assert_eq!(r[nom], "", "{r:?}");
        assert!(r[opt].parse::<f64>().unwrap() > 0.0);
        assert!(r[st].contains("nominal: unstable closed loop"), "{r:?}");
    }
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    for p in j["points"].as_array().unwrap() {
        assert_eq!(p["nominal"]["h2_norm"], Value::Null);
        assert!(p["nominal"]["h2_norm_reason"]
            .as_str()
            .unwrap()
            .contains("unstable"));
        assert!(p["optimal"].get("h2_norm_reason").is_none());
    }
}

/// The JSON `gradient` of `evaluate` is ∂J/∂p in physical units: it matches central
/// differences of the cost in the physical parameters, computed through the CLI itself
/// (`[[designs]]` at p ± h); `gradient_theta` is the gradient in θ = √p (`2 √p ∂J/∂p`).
#[test]
fn physical_gradient_matches_central_differences_of_the_cli_cost() {
    let d = tempdir("rep-grad");
    // The empty configuration is the paper's problem (Table 2 start, 30 m/s): the paper config
    // without its `[[designs]]`.
    let paper = String::new();
    let empty = write(&d, "paper.toml", &paper);
    let base = json_of(&run(&["evaluate", &empty, "--json", "-"]));
    let names = ["kf", "cf", "kr", "cr"];
    let p: Vec<f64> = names
        .iter()
        .map(|n| base["parameters"][n].as_f64().unwrap())
        .collect();
    let mut cfg = paper.clone();
    for (i, n) in names.iter().enumerate() {
        let h = 1e-4 * p[i];
        for (tag, v) in [("plus", p[i] + h), ("minus", p[i] - h)] {
            cfg.push_str(&format!(
                "\n[[designs]]\nname = \"{n}_{tag}\"\nvalues = {{ {n} = {v:?} }}\n"
            ));
        }
    }
    let path = write(&d, "fd.toml", &cfg);
    let list = json_of(&run(&["evaluate", &path, "--json", "-"]));
    let list = list.as_array().unwrap();
    let cost = |k: usize| list[k]["objective"]["cost"].as_f64().unwrap();
    let j0 = base["objective"]["cost"].as_f64().unwrap();
    for (i, n) in names.iter().enumerate() {
        let h = 1e-4 * p[i];
        let fd = (cost(2 * i) - cost(2 * i + 1)) / (2.0 * h);
        let g = base["gradient"][n].as_f64().unwrap();
        // Central-difference error ~ h² J''' plus round-off ~ 1e-13 J / h.
        assert!(
            (g - fd).abs() <= 1e-5 * g.abs() + 1e-12 * j0 / h,
            "{n}: gradient {g} vs central difference {fd}"
        );
        let gt = base["gradient_theta"][n].as_f64().unwrap();
        let chain = 2.0 * p[i].sqrt() * g;
        assert!(
            (gt - chain).abs() <= 1e-12 * chain.abs(),
            "{n}: {gt} vs {chain}"
        );
    }
}

/// `optimize` reports the physical gradient too; at the optimum it is stationary in
/// physical terms (`|∂J/∂p_i| p_i` tiny against `J`).
#[test]
fn optimize_reports_the_physical_gradient_at_the_optimum() {
    let j = json_of(&run(&[
        "optimize",
        "examples/paper_full_car.toml",
        "--json",
        "-",
    ]));
    assert!(j["converged"].as_bool().unwrap());
    let cost = j["objective"]["cost"].as_f64().unwrap();
    for n in ["kf", "cf", "kr", "cr"] {
        let g = j["gradient"][n].as_f64().unwrap();
        let p = j["parameters"][n].as_f64().unwrap();
        assert!((g * p).abs() <= 1e-7 * cost, "{n}: dJ/dp {g} at p = {p}");
        let gt = j["gradient_theta"][n].as_f64().unwrap();
        assert!((gt - 2.0 * p.sqrt() * g).abs() <= 1e-9 * (gt.abs() + 1e-300));
    }
}

/// `optimize` and `plant` tables say when the run did not converge.
#[test]
fn optimize_and_plant_tables_say_when_not_converged() {
    let d = tempdir("rep-notconv");
    let cfg = write(&d, "c.toml", "[optimizer]\nmax_iterations = 1\n");
    let o = run(&["optimize", &cfg]);
    let t = ok(&o);
    assert!(
        t.contains("NOT CONVERGED: the optimizer stopped on MaxIterations"),
        "{t}"
    );
    let j = json_of(&run(&["optimize", &cfg, "--json", "-"]));
    assert_eq!(j["converged"], Value::Bool(false));
    assert_eq!(j["termination"], "MaxIterations");
    // A converged run says nothing of the kind.
    let t = ok(&run(&["optimize", "examples/quarter_car.toml"]));
    assert!(!t.contains("NOT CONVERGED"), "{t}");

    // plant: through the library entry of the subcommand, with an iteration budget of 1.
    let mut settings = structured_h2::Settings::default();
    settings.max_iterations = 1;
    let (table, doc) = suspension_cli::plantcmd::run(
        &root().join("examples/plant.json"),
        root().join("examples/structure.json").to_str().unwrap(),
        false,
        &settings,
        &mut suspension_study::Silent,
    )
    .unwrap();
    assert!(
        table.contains("NOT CONVERGED: the optimizer stopped on MaxIterations"),
        "{table}"
    );
    assert_eq!(doc["converged"], Value::Bool(false));
}

/// The column of the last character of the value cell on each line of a table block (lines
/// between `header` and the next empty line): all equal when the values are aligned.
fn value_ends(table: &str, header: &str) -> Vec<usize> {
    table
        .lines()
        .skip_while(|l| !l.starts_with(header))
        .skip(1)
        .take_while(|l| !l.is_empty() && !l.starts_with("output RMS") && !l.starts_with('('))
        .map(|l| {
            // The value is the first token after the label that parses as a number.
            let mut end = 0;
            let mut pos = 0;
            for tok in l.split(' ') {
                if !tok.is_empty() && tok.parse::<f64>().is_ok() {
                    end = pos + tok.chars().count();
                    break;
                }
                pos += tok.chars().count() + 1;
            }
            end
        })
        .collect()
}

/// Long row labels (`RMS normalized dynamic contact force front`, 42 characters)
/// keep their values in the column, in `evaluate` and `optimize`.
#[test]
fn tables_align_long_row_labels() {
    for cmd in ["evaluate", "optimize"] {
        let t = ok(&run(&[cmd, "examples/paper_full_car.toml"]));
        assert!(t.contains("RMS normalized dynamic contact force front"));
        let ends = value_ends(&t, "row ");
        assert!(ends.len() >= 8, "{cmd}: {ends:?}\n{t}");
        assert!(ends.iter().all(|&e| e == ends[0]), "{cmd}: {ends:?}\n{t}");
        let ends = value_ends(&t, "parameter ");
        assert_eq!(ends.len(), 4, "{cmd}: {ends:?}\n{t}");
        assert!(ends.iter().all(|&e| e == ends[0]), "{cmd}: {ends:?}\n{t}");
    }
    // A per-wheel structure with long seat names: the output RMS block stays aligned too.
    let o = ok(&run(&["evaluate", "examples/three_axle_truck.toml"]));
    let ends = value_ends(&o, "row ");
    assert!(ends.iter().all(|&e| e == ends[0]), "{ends:?}\n{o}");
}

/// `simulate` says how the CSV samples the run in words (not `every 4. sample`).
#[test]
fn simulate_describes_its_sampling_in_words() {
    let d = tempdir("rep-sim");
    let out = d.join("out");
    let o = run(&[
        "simulate",
        "examples/quarter_car.toml",
        "--duration",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o);
    let err = stderr(&o);
    assert!(!err.contains(". sample"), "{err}");
    assert!(err.contains("one sample in 2 of 30001"), "{err}");
    assert_eq!(
        suspension_cli::simprofile::sampling_note(1, 6001),
        "every sample of 6001"
    );
}

/// Computed numbers in messages have a bounded number of significant digits (the
/// static wheel load of a body outside its axles was printed as `-2192.6099999999997 N`).
#[test]
fn messages_print_computed_numbers_with_bounded_digits() {
    let d = tempdir("rep-msg");
    let text = ok(&run(&["example-config", "half-car-pitch"]));
    // Move the rear axle in front of the body's centre of mass.
    let moved = text
        .replacen("x = -1.511", "x = 0.3", 1)
        .replacen("x = 1.125", "x = 1.0", 1);
    assert_ne!(moved, text);
    let cfg = write(&d, "h.toml", &moved);
    let o = run(&["evaluate", &cfg]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    let number = err
        .split("static wheel load ")
        .nth(1)
        .and_then(|r| r.split(" N").next())
        .unwrap_or_else(|| panic!("{err}"));
    let v: f64 = number.parse().unwrap();
    assert!(v < 0.0, "{err}");
    let digits = number.chars().filter(char::is_ascii_digit).count();
    assert!(digits <= 6, "`{number}` has {digits} digits: {err}");
}

/// Every operating point of an `optimize` JSON
/// carries the evaluator's conditioning estimate (the single-point document also at the top
/// level); the paper's car is not rebalanced and its estimate vouches for the numbers.
#[test]
fn optimize_json_carries_the_conditioning_estimate() {
    let o = run(&["optimize", "examples/paper_full_car.toml", "--json", "-"]);
    let j = json_of(&o);
    let c = &j["conditioning"];
    assert_eq!(c["balanced"], false, "{c}");
    assert_eq!(c["reliable"], true, "{c}");
    let e = c["relative_error_estimate"].as_f64().unwrap();
    assert!(e > 0.0 && e < 1e-4, "{c}");
    let table = ok(&run(&["optimize", "examples/paper_full_car.toml"]));
    assert!(!table.contains("accuracy not guaranteed"), "{table}");
    assert!(c["lyapunov_condition"].as_f64().unwrap() >= 1.0, "{c}");
    assert_eq!(&j["points"][0]["conditioning"], c);
    // Several points: one estimate per point.
    let dir = tempdir("conditioning-points");
    let cfg = write(
        &dir,
        "two.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[[road.points]]\nspeed = 10.0\n[[road.points]]\nspeed = 30.0\n",
    );
    let j = json_of(&run(&["evaluate", &cfg, "--json", "-"]));
    for p in j["points"].as_array().unwrap() {
        assert_eq!(p["conditioning"]["reliable"], true, "{p}");
    }
}
