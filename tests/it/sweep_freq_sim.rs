//! End-to-end tests of `suspension sweep`, `freqresp` and `simulate`: run the binary on small
//! configs written to a temporary folder and check the files it writes and their numbers.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use test_support::paper::{self, Column, EQ39};

const BIN: &str = env!("CARGO_BIN_EXE_suspension");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("suspension-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .expect("running the binary")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// Header and rows of a CSV file of numbers (a text field, e.g. sweep.csv's
/// `optimal_termination`, `optimal_converged` and `status`, or an empty one, reads as NaN).
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    for r in &rows {
        assert_eq!(r.len(), header.len(), "{}: row length", path.display());
    }
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

#[test]
fn sweep_full_car_files_and_numbers() {
    let d = tmp("sweep");
    // The paper's car (default vehicle), class B; fixed design at 30 m/s.
    let cfg = write(&d, "car.toml", "[sweep]\nfixed_at = 30.0\n");
    let out = d.join("out");
    let json = d.join("copy.json");
    let o = run(&[
        "sweep",
        cfg.to_str().unwrap(),
        "--speeds",
        "10:30:10",
        "--out",
        out.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    let stdout = ok(&o);
    // Summary table on stdout: header + one line per speed, nothing else.
    assert_eq!(stdout.lines().count(), 4, "{stdout}");
    assert!(stdout.lines().next().unwrap().contains("H2 opt"));
    for f in [
        "sweep.csv",
        "sweep.json",
        "fig4.svg",
        "fig5.svg",
        "fig6.svg",
        "fig7.svg",
        "fig4.png",
        "fig7.png",
    ] {
        let m = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("missing {f}"));
        assert!(m.len() > 1000, "{f} is only {} bytes", m.len());
    }
    let svg = std::fs::read_to_string(out.join("fig5.svg")).unwrap();
    assert!(svg.contains("vehicle speed [m/s]") && svg.starts_with("<svg"));

    let (h, rows) = csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 3);
    assert_eq!(h[0], "speed [m/s]");
    // 1 + 4 parameters + 3 designs x 9 rows + iterations, termination, converged, status.
    assert_eq!(h.len(), 1 + 4 + 3 * 9 + 4, "{h:?}");
    let (opt, nom, fix) = (
        col(&h, "optimal_h2_norm [-]"),
        col(&h, "nominal_h2_norm [-]"),
        col(&h, "fixed_h2_norm [-]"),
    );
    col(&h, "optimal_kf [N/m]");
    col(&h, "optimal_cr [N s/m]");
    col(&h, "fixed_travel_rear [mm]");
    for r in &rows {
        assert!(
            r[opt] <= r[nom] * (1.0 + 1e-9),
            "optimal {} > nominal {} at {}",
            r[opt],
            r[nom],
            r[0]
        );
        assert!(
            r[opt] <= r[fix] * (1.0 + 1e-9),
            "optimal {} > fixed {} at {}",
            r[opt],
            r[fix],
            r[0]
        );
    }
    // Nominal and optimal H2 at 30 m/s are Table 3's.
    let r30 = rows.iter().find(|r| (r[0] - 30.0).abs() < 1e-9).unwrap();
    let h2 = paper::table3("h2_norm");
    let (h2_nom, h2_opt) = (h2.value(Column::Nominal), h2.value(Column::Passive));
    assert!((r30[nom] - h2_nom).abs() < 1e-3, "nominal {}", r30[nom]);
    assert!((r30[opt] - h2_opt).abs() < 1e-3, "optimal {}", r30[opt]);
    // The fixed design is the optimum at 30 m/s.
    assert!((r30[fix] - r30[opt]).abs() <= 1e-7 * r30[opt]);
    // Speed matters: the fixed design loses at 10 m/s.
    let r10 = &rows[0];
    assert!(r10[fix] > r10[opt] * (1.0 + 1e-4));

    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let j2: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(j, j2);
    assert_eq!(j["complete"], Value::Bool(true));
    assert_eq!(j["speeds"].as_array().unwrap().len(), 3);
    assert_eq!(j["fixed"]["speed"].as_f64(), Some(30.0));
    let pts = j["points"].as_array().unwrap();
    let p30 = &pts[2];
    for k in ["kf", "cf", "kr", "cr"] {
        let a = p30["optimal"]["parameters"][k].as_f64().unwrap();
        let b = j["fixed"]["parameters"][k].as_f64().unwrap();
        assert!(
            (a - b).abs() <= 1e-4 * b,
            "{k}: optimal at 30 {a} vs fixed {b}"
        );
        assert!(j["nominal"]["parameters"][k].as_f64().unwrap() > 0.0);
    }
    // eq. (39) within 0.2 %.
    for paper::Parameter {
        name: k, value: v, ..
    } in EQ39
    {
        let a = p30["optimal"]["parameters"][k].as_f64().unwrap();
        assert!((a / v - 1.0).abs() < 2e-3, "{k} = {a}, eq. (39) {v}");
    }
    for p in pts {
        for dsg in ["optimal", "nominal", "fixed"] {
            assert!(p[dsg]["h2_norm"].as_f64().unwrap() > 0.0);
            for key in [
                "seat_acceleration",
                "travel_front",
                "travel_rear",
                "contact_force_front",
                "contact_force_rear",
                "heave",
                "pitch",
                "roll",
            ] {
                assert!(
                    p[dsg]["rows"][key].as_f64().unwrap() > 0.0,
                    "{dsg}.rows.{key}"
                );
            }
        }
        assert!(p["optimal"]["termination"].is_string());
        assert!(p["optimal"]["iterations"].is_u64());
    }
    assert_eq!(j["rows"][0]["key"], "h2_norm");
    assert_eq!(j["parameter_units"]["kf"], "N/m");
}

#[test]
fn sweep_generic_parameters_and_json_stdout() {
    let d = tmp("sweep-q");
    let cfg = write(
        &d,
        "q.toml",
        "[vehicle]\npreset = \"quarter-car\"\n[sweep]\nfixed_at = 20.0\n",
    );
    let out = d.join("out");
    let o = run(&[
        "sweep",
        cfg.to_str().unwrap(),
        "--speeds",
        "10,20",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
        "--quiet",
    ]);
    let stdout = ok(&o);
    // With `--json -` stdout is exactly the JSON document.
    let j: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(j["points"].as_array().unwrap().len(), 2);
    assert!(j["fixed"]["parameters"]["k"].as_f64().unwrap() > 0.0);
    let (h, rows) = csv(&out.join("sweep.csv"));
    col(&h, "optimal_k [N/m]");
    col(&h, "optimal_c [N s/m]");
    assert_eq!(rows.len(), 2);
    assert!(out.join("fig4.svg").exists());
}

#[test]
fn sweep_bad_speeds_exit_2() {
    let d = tmp("sweep-bad");
    let cfg = write(&d, "car.toml", "");
    for bad in ["0:10:1", "10:5:1", "a,b", "10:20:0"] {
        let o = run(&[
            "sweep",
            cfg.to_str().unwrap(),
            "--speeds",
            bad,
            "--out",
            d.join("o").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "--speeds {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--speeds"), "{err}");
        assert!(o.stdout.is_empty());
    }
    let bad_cfg = write(&d, "bad.toml", "[sweep]\nfixed_at = -3.0\n");
    let o = run(&[
        "sweep",
        bad_cfg.to_str().unwrap(),
        "--speeds",
        "10,20",
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fixed_at"));
}

/// Trapezoid rule of `y dx` on the given grid.
fn trapz(x: &[f64], y: &[f64]) -> f64 {
    x.windows(2)
        .zip(y.windows(2))
        .map(|(a, b)| 0.5 * (a[1] - a[0]) * (b[0] + b[1]))
        .sum()
}

#[test]
fn freqresp_default_designs_and_parseval() {
    let d = tmp("freq");
    let cfg = write(&d, "car.toml", "");
    let out = d.join("out");
    let o = run(&[
        "freqresp",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--wmin",
        "0.001",
        "--wmax",
        "1000",
        "--points",
        "3000",
    ]);
    let stdout = ok(&o);
    assert!(stdout.contains("optimal active") && stdout.contains("optimal passive"));
    assert!(out.join("fig8.svg").exists() && out.join("fig8.png").exists());
    let (h, rows) = csv(&out.join("freqresp.csv"));
    assert_eq!(rows.len(), 3000);
    // frequency + 3 designs x (seat acceleration, roll rate) x (left, right).
    assert_eq!(h.len(), 1 + 3 * 2 * 2, "{h:?}");
    assert_eq!(h[0], "frequency [Hz]");
    let f: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert!((f[0] - 0.001).abs() < 1e-12 && (f[2999] - 1000.0).abs() < 1e-9);
    // Parseval: variance = Σ_tracks 2 ∫₀^∞ |H(j2πf)|² df, against Table 3's nominal RMS
    // (seat acceleration in m/s², roll rate in 1e-2 rad/s).
    let var = |prefix: &str| -> f64 {
        h.iter()
            .enumerate()
            .filter(|(_, name)| name.starts_with(prefix))
            .map(|(c, _)| {
                let y: Vec<f64> = rows.iter().map(|r| r[c] * r[c]).collect();
                2.0 * trapz(&f, &y)
            })
            .sum()
    };
    let acc = var("nominal: |weighted seat_acceleration").sqrt();
    let roll = var("nominal: |roll_rate").sqrt();
    let acc_paper = paper::table3("seat_acceleration").value(Column::Nominal);
    let roll_paper = paper::table3("roll").value(Column::Nominal) * 1e-2;
    assert!(
        (acc / acc_paper - 1.0).abs() < 5e-3,
        "seat acceleration RMS from |H|: {acc}"
    );
    assert!(
        (roll / roll_paper - 1.0).abs() < 5e-3,
        "roll rate RMS from |H|: {roll}"
    );
    // The optimal active design has the smallest peak seat response from the left track.
    let peak = |prefix: &str| -> f64 {
        let c = h.iter().position(|n| n.starts_with(prefix)).unwrap();
        rows.iter().map(|r| r[c]).fold(0.0, f64::max)
    };
    assert!(peak("optimal active: |weighted seat") < peak("nominal: |weighted seat"));
}

#[test]
fn freqresp_config_designs_and_bad_range() {
    let d = tmp("freq-designs");
    let cfg = write(&d, "car.toml", &crate::support::eq39_design());
    let out = d.join("out");
    let o = run(&[
        "freqresp",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "20",
    ]);
    ok(&o);
    let (h, rows) = csv(&out.join("freqresp.csv"));
    assert_eq!(rows.len(), 20);
    assert_eq!(h.len(), 1 + 2 * 2);
    assert!(h[1].starts_with("eq39: "));
    let o = run(&[
        "freqresp",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--wmin",
        "10",
        "--wmax",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--wmin"));
}

/// Parses the RMS table: output name -> (sample RMS, prediction, ratio, rel. s.e. %).
fn rms_table(stdout: &str) -> Vec<(String, f64, f64, f64, f64)> {
    stdout
        .lines()
        .skip(2)
        .map(|l| {
            let t: Vec<&str> = l.split_whitespace().collect();
            let num = |s: &str| s.trim_end_matches('%').parse::<f64>().unwrap();
            (t[0].to_string(), num(t[2]), num(t[3]), num(t[4]), num(t[5]))
        })
        .collect()
}

#[test]
fn simulate_files_statistics_and_seed() {
    let d = tmp("sim");
    let cfg = write(&d, "car.toml", "[simulate]\nseed = 3\n");
    let out = d.join("out");
    let args = |seed: &str, out: &Path| -> Vec<String> {
        [
            "simulate",
            cfg.to_str().unwrap(),
            "--duration",
            "300",
            "--dt",
            "0.01",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let a = args("11", &out);
    let stdout = ok(&run(&a.iter().map(String::as_str).collect::<Vec<_>>()));
    let table = rms_table(&stdout);
    // 12 outputs of Table 3 and the four channel forces.
    assert_eq!(table.len(), 16, "{stdout}");
    for (name, rms, pred, ratio, se) in &table {
        assert!((rms / pred - ratio).abs() < 1e-3);
        // 300 s: relative standard errors of 1-3 %; a sanity bound of 15 % (> 5 s.e.).
        assert!(*se > 0.0 && *se < 5.0, "{name}: s.e. {se} %");
        assert!((ratio - 1.0).abs() < 0.15, "{name}: ratio {ratio}");
    }
    let seat = table
        .iter()
        .find(|t| t.0.starts_with("seat_acceleration"))
        .unwrap();
    let want = paper::table3("seat_acceleration").value(Column::Nominal);
    assert!((seat.2 - want).abs() < 1e-4, "prediction {}", seat.2);
    let (h, rows) = csv(&out.join("simulate.csv"));
    assert_eq!(h[0], "time [s]");
    col(&h, "road_left [m]");
    col(&h, "road_right [m]");
    col(&h, "seat_acceleration[driver] [m/s^2]");
    col(&h, "deflection[rr] [m]");
    assert_eq!(h.len(), 1 + 2 + 12 + 4);
    col(&h, "actuator_force[fl] [N]");
    // 30001 samples, decimated by 2 to at most 20000 rows.
    assert!(
        rows.len() <= 20_001 && rows.len() >= 15_000,
        "{} rows",
        rows.len()
    );
    assert!((rows.last().unwrap()[0] - 300.0).abs() < 0.02);
    assert!(out.join("simulate.svg").exists() && out.join("simulate.png").exists());
    // Same seed, same run; another seed, another road.
    let out2 = d.join("out2");
    ok(&run(&args("11", &out2)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()));
    assert_eq!(
        std::fs::read(out.join("simulate.csv")).unwrap(),
        std::fs::read(out2.join("simulate.csv")).unwrap()
    );
    let out3 = d.join("out3");
    ok(&run(&args("12", &out3)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()));
    assert_ne!(
        std::fs::read(out.join("simulate.csv")).unwrap(),
        std::fs::read(out3.join("simulate.csv")).unwrap()
    );
}

#[test]
fn simulate_named_design_and_bad_input() {
    let d = tmp("sim-design");
    let cfg = write(&d, "car.toml", &crate::support::eq39_design());
    let out = d.join("out");
    let stdout = ok(&run(&[
        "simulate",
        cfg.to_str().unwrap(),
        "--design",
        "eq39",
        "--duration",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]));
    let table = rms_table(&stdout);
    let seat = table
        .iter()
        .find(|t| t.0.starts_with("seat_acceleration"))
        .unwrap();
    // Table 3, optimal passive column.
    let want = paper::table3("seat_acceleration").value(Column::Passive);
    assert!((seat.2 - want).abs() < 2e-4, "prediction {}", seat.2);
    for bad in [
        vec!["--design", "nope"],
        vec!["--duration", "0"],
        vec!["--duration", "1", "--dt", "-1"],
    ] {
        let mut a = vec![
            "simulate",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(bad.iter());
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert!(o.stdout.is_empty());
    }
}

/// Ctrl-C (SIGINT) during a long sweep: exit status 130 and the finished speeds written as a
/// set of their own in `OUT/partial/` (JSON marked incomplete, CSV and JSON consistent, no
/// truncated or temporary file), nothing else in `OUT`.
#[cfg(unix)]
#[test]
fn sweep_interrupted_keeps_finished_speeds() {
    let d = tmp("sweep-int");
    let cfg = write(&d, "car.toml", "");
    let out = d.join("out");
    // 35001 speeds: minutes of work, so the interrupt always arrives mid-sweep.
    let child = Command::new(BIN)
        .args([
            "sweep",
            cfg.to_str().unwrap(),
            "--speeds",
            "5:40:0.001",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["partial".to_string()]);
    let out = out.join("partial");
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(j["complete"], Value::Bool(false));
    let n = j["points"].as_array().unwrap().len();
    assert!(n < 35001);
    let (_, rows) = csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), n);
    // No temporary files left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("suspension-tmp"), "left-over {name}");
    }
}

/// `freqresp` on the 40-corner bus (examples/bus_40_corners.toml, 244 states) honours
/// `--time-limit`: 100 000 frequencies (tens of minutes with a dense complex LU each) stop after the budget with the
/// frequencies done written to OUT/partial/, flagged partial on stdout and stderr, and OUT
/// itself untouched; the numbers written agree with a complete short run at the same
/// frequencies (the first ones of both grids are `--wmin`).
#[test]
fn freqresp_on_a_40_corner_bus_honours_its_budget() {
    let d = tmp("freq-bus");
    let cfg = crate::support::root().join("examples/bus_40_corners.toml");
    let out = d.join("out");
    let t = std::time::Instant::now();
    let o = run(&[
        "freqresp",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "100000",
        "--time-limit",
        "3",
    ]);
    let secs = t.elapsed().as_secs_f64();
    let stdout = ok(&o);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(stdout.contains("partial, time limit"), "{stdout}");
    assert!(
        stderr.contains("time limit") && stderr.contains("(partial)"),
        "{stderr}"
    );
    // Building the plant and its closed loop comes before the budget's frequencies; the
    // bound leaves room for a loaded machine.
    assert!(secs < 60.0, "took {secs:.1} s");
    assert!(
        !out.join("freqresp.csv").exists(),
        "OUT must be left as it was"
    );
    let part = out.join("partial");
    assert!(part.join("fig8.svg").exists() && part.join("fig8.png").exists());
    let (h, rows) = csv(&part.join("freqresp.csv"));
    assert!(
        !rows.is_empty() && rows.len() < 100_000,
        "{} rows",
        rows.len()
    );
    assert_eq!(h.len(), 1 + 2 * 2, "{h:?}");
    assert!((rows[0][0] - 0.1).abs() < 1e-12);
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(rows.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
    // A complete short run: OUT gets its set, the partial one is removed.
    let o = run(&[
        "freqresp",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--points",
        "5",
    ]);
    let stdout = ok(&o);
    assert!(!stdout.contains("partial"), "{stdout}");
    assert!(!part.exists(), "the superseded partial set is removed");
    let (_, full) = csv(&out.join("freqresp.csv"));
    assert_eq!(full.len(), 5);
    for c in 1..h.len() {
        let (a, b) = (rows[0][c], full[0][c]);
        assert!((a - b).abs() <= 1e-12 * b.abs(), "column {c}: {a} vs {b}");
    }
    std::fs::remove_dir_all(&d).ok();
}
