//! `suspension road analyze` and `[road] profile` / `[road] spectrum` end to end.

use crate::support::{root, run, stderr, stdout, tempdir, write};

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn analyze_recovers_the_example_profiles_spectrum_and_writes_its_outputs() {
    let d = tempdir("road-analyze");
    let out = d.join("out");
    let j = d.join("road.json");
    let o = run(&[
        "road",
        "analyze",
        "examples/measured_road.csv",
        "--out",
        out.to_str().unwrap(),
        "--json",
        j.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("ISO 8608 class C"), "{text}");
    let v = json(&j);
    // The generator's truth (crates/shaping-filters/examples/measured_road.rs): Gd(n0) =
    // 200e-6 m³, w = 2.4, coherence cutoff 0.15 cycle/m; recovered within the reported
    // statistical error (4 standard errors, plus 0.02 for the band averaging).
    assert_eq!(v["class"], "C");
    let (gd, se_gd) = (
        v["gd_n0"].as_f64().unwrap(),
        v["ln_gd_n0_stderr"].as_f64().unwrap(),
    );
    assert!(
        (gd / 200e-6).ln().abs() < 4.0 * se_gd + 0.02,
        "{gd} ± {se_gd}"
    );
    let (w, se_w) = (
        v["waviness"].as_f64().unwrap(),
        v["waviness_stderr"].as_f64().unwrap(),
    );
    assert!((w - 2.4).abs() < 4.0 * se_w + 0.02, "{w} ± {se_w}");
    let oc = v["coherence"]["cutoff_cycle_per_m"].as_f64().unwrap();
    assert!((oc / 0.15 - 1.0).abs() < 0.15, "{oc}");
    assert_eq!(v["n0"], 0.1);
    let f = &v["filter"];
    assert_eq!(f["order"], 6);
    assert!(f["max_db_error"].as_f64().unwrap() < 0.1);
    assert!(f["variance_error"].as_f64().unwrap().abs() < 0.05);
    // fit.csv holds the fitted filter's error, within the reported maximum.
    let fit = std::fs::read_to_string(out.join("fit.csv")).unwrap();
    let max = f["max_db_error"].as_f64().unwrap();
    for line in fit.lines().skip(1) {
        let e: f64 = line.rsplit(',').next().unwrap().parse().unwrap();
        assert!(e.abs() <= max + 1e-9, "{line}");
    }
    let psd = std::fs::read_to_string(out.join("psd.csv")).unwrap();
    assert!(psd.starts_with("n_cycle_per_m,gd_left_m_m3,gd_right_m_m3,gd_iso_fit_m3,coherence,"));
    for name in ["road.svg", "road.png"] {
        assert!(out.join(name).metadata().unwrap().len() > 1000, "{name}");
    }
    // `--json -`: the document alone on standard output.
    let o = run(&[
        "road",
        "analyze",
        "examples/measured_road.csv",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    let v2: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v2["gd_n0"], v["gd_n0"]);
}

#[test]
fn analyze_names_file_line_and_column_of_a_bad_row() {
    let d = tempdir("road-bad");
    let mut text = String::from("distance_m,left_m\n");
    for i in 0..100 {
        if i == 41 {
            text.push_str("10.25,1e-3;\n");
        } else {
            text.push_str(&format!("{},0.001\n", i as f64 * 0.25));
        }
    }
    let p = write(&d, "bad.csv", &text);
    let o = run(&[
        "road",
        "analyze",
        &p,
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{p}:43: column 2: `1e-3;` is not a number")),
        "{e}"
    );
    assert!(!d.join("o").exists(), "no output for a failed analysis");
    // A profile as its own JSON output is refused.
    let good = root().join("examples/measured_road.csv");
    let copy = d.join("copy.csv");
    std::fs::copy(&good, &copy).unwrap();
    let o = run(&[
        "road",
        "analyze",
        copy.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
        "--json",
        copy.to_str().unwrap(),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("input file"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&copy).unwrap(), std::fs::read(&good).unwrap());
}

fn h2(config: &str) -> f64 {
    let o = run(&["evaluate", config, "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    v["h2_norm"].as_f64().unwrap()
}

#[test]
fn road_profile_designs_for_its_iso_fit_and_w2_spectrum_is_the_papers_road() {
    let d = tempdir("road-profile");
    std::fs::copy(root().join("examples/measured_road.csv"), d.join("m.csv")).unwrap();
    // Relative to the config's folder.
    let by_profile = write(
        &d,
        "p.toml",
        "[road]\nprofile = \"m.csv\"\nmodel = \"independent\"\n",
    );
    let o = run(&[
        "road",
        "analyze",
        d.join("m.csv").to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
        "--json",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let (gd, w) = (
        v["gd_n0"].as_f64().unwrap(),
        v["waviness"].as_f64().unwrap(),
    );
    let by_spectrum = write(
        &d,
        "s.toml",
        &format!("[road]\nspectrum = {{ gd_n0 = {gd:e}, waviness = {w:e} }}\n"),
    );
    let (hp, hs) = (h2(&by_profile), h2(&by_spectrum));
    // The JSON numbers round-trip to within an ulp (serde_json's default float parsing), which
    // the iterative fit turns into ~1e-10 of the norm.
    assert!((hp / hs - 1.0).abs() < 1e-8, "{hp} vs {hs}");
    // Without `model` the two-track profile designs for correlated tracks with the coherence
    // cutoff `road analyze` fits, and says so.
    let oc = v["coherence"]["cutoff_cycle_per_m"].as_f64().unwrap();
    let auto = write(&d, "a.toml", "[road]\nprofile = \"m.csv\"\n");
    let by_correlated = write(
        &d,
        "c.toml",
        &format!(
            "[road]\nspectrum = {{ gd_n0 = {gd:e}, waviness = {w:e} }}\nmodel = {{ correlated = {{ coherence_cutoff = {oc:e} }} }}\n"
        ),
    );
    let o = run(&["evaluate", &auto, "--json", "-"]);
    assert!(
        stderr(&o).contains("designing for correlated tracks with the fitted coherence cutoff"),
        "{}",
        stderr(&o)
    );
    let (ha, hc) = (h2(&auto), h2(&by_correlated));
    assert!((ha / hc - 1.0).abs() < 1e-8, "{ha} vs {hc}");
    assert!((ha / hp - 1.0).abs() > 1e-3, "{ha} vs {hp}");
    // Rougher than the paper's class B road (class C, and w > 2 adds long-wave content).
    let paper = h2(&write(&d, "paper.toml", ""));
    assert!(hp > paper, "{hp} vs {paper}");
    // w = 2 with Gd(n0) = Gr/(π n0²) of the paper's class B: the paper's nominal norm.
    let gd_b = 16e-7 / (std::f64::consts::PI * 0.01);
    let w2 = write(
        &d,
        "w2.toml",
        &format!("[road]\nspectrum = {{ gd_n0 = {gd_b:e}, waviness = 2.0 }}\n"),
    );
    assert!(
        (h2(&w2) / paper - 1.0).abs() < 1e-10,
        "{} vs {paper}",
        h2(&w2)
    );
    // Errors name the field.
    let missing = write(&d, "x.toml", "[road]\nprofile = \"nope.csv\"\n");
    let o = run(&["evaluate", &missing]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("invalid `road.profile`") && stderr(&o).contains("nope.csv"),
        "{}",
        stderr(&o)
    );
    let both = write(&d, "y.toml", "[road]\nprofile = \"m.csv\"\nclass = \"B\"\n");
    let o = run(&["evaluate", &both]);
    assert!(
        !o.status.success() && stderr(&o).contains("road.profile"),
        "{}",
        stderr(&o)
    );
}

fn optimize(config: &str) -> serde_json::Value {
    let o = run(&["optimize", config, "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap()
}

/// Correlated left and right tracks (coherence 1/(1 + (n/0.15)²), the
/// example profile's) against the paper's independent tracks, side by side. The common part
/// `(z_L + z_R)/2` has the PSD `S (1 + γ)/2` and the difference part `S (1 − γ)/2`, so the car
/// sees less roll input and more heave input: roll rate RMS falls, heave rises, and the optimum
/// moves (softer springs, a different front/rear balance).
#[test]
fn correlated_tracks_move_the_full_car_optimum_as_expected() {
    let d = tempdir("road-corr");
    let ind = optimize(&write(&d, "ind.toml", ""));
    let corr = optimize(&write(
        &d,
        "corr.toml",
        "[road]\nmodel = { correlated = { coherence_cutoff = 0.15 } }\n",
    ));
    let rms = |v: &serde_json::Value, k: &str| v["rms"][k].as_f64().unwrap();
    let par = |v: &serde_json::Value, k: &str| v["parameters"][k].as_f64().unwrap();
    assert!(rms(&corr, "roll") < 0.5 * rms(&ind, "roll"));
    assert!(rms(&corr, "heave") > 1.1 * rms(&ind, "heave"));
    let balance = |v: &serde_json::Value| par(v, "kr") / par(v, "kf");
    assert!((balance(&corr) / balance(&ind) - 1.0).abs() > 0.05);
    assert!(par(&corr, "kf") < par(&ind, "kf") && par(&corr, "kr") < par(&ind, "kr"));
    // A fitted (w = 2.5) spectrum road with correlated tracks evaluates too.
    let both = write(
        &d,
        "both.toml",
        "[road]\nspectrum = { gd_n0 = 64e-6, waviness = 2.5 }\nmodel = { correlated = { coherence_cutoff = 0.15 } }\n",
    );
    assert!(h2(&both).is_finite());
}

#[test]
fn analyze_one_track_has_no_coherence_and_bad_options_are_errors() {
    let d = tempdir("road-one");
    let text = std::fs::read_to_string(root().join("examples/measured_road.csv")).unwrap();
    let one: String = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    let p = write(&d, "one.csv", &one);
    let out = d.join("o");
    let o = run(&[
        "road",
        "analyze",
        &p,
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["class"], "C");
    assert!(v.get("coherence").is_none());
    assert_eq!(v["tracks"], serde_json::json!(["left_m"]));
    for (flag, msg) in [
        ("--order=0", "fit.order"),
        ("--speed=-1", "speed"),
        ("--cutoff=0", "cutoff"),
    ] {
        let o = run(&["road", "analyze", &p, "--out", out.to_str().unwrap(), flag]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        assert!(stderr(&o).contains(msg), "{flag}: {}", stderr(&o));
    }
}

/// `road analyze --cutoff 1e9` (a spectrum flat over the whole band, a "fit" of nothing
/// measured) is refused: a cutoff above the analysed band is an error naming the band; the default cutoff still works.
#[test]
fn analyze_rejects_a_cutoff_outside_the_analysed_band() {
    let d = tempdir("road-cutoff");
    let out = d.join("o");
    let o = run(&[
        "road",
        "analyze",
        "examples/measured_road.csv",
        "--out",
        out.to_str().unwrap(),
        "--cutoff",
        "1e9",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--cutoff 1000000000") && e.contains("band"),
        "{e}"
    );
    assert!(!out.join("fit.csv").exists());
}

/// Through the CLI: a dead right track is refused by `road analyze`
/// naming the track; an isolated spike is printed as a warning naming the line, and the run
/// goes on.
#[test]
fn analyze_names_a_dead_track_and_warns_on_a_spike() {
    let d = tempdir("road-dead");
    let text = std::fs::read_to_string(root().join("examples/measured_road.csv")).unwrap();
    let mut line = 0;
    let dead: String = text
        .lines()
        .map(|l| {
            line += 1;
            if l.starts_with('#') || l.starts_with("distance") {
                format!("{l}\n")
            } else {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{},0\n", f[0], f[1])
            }
        })
        .collect();
    let p = write(&d, "dead.csv", &dead);
    let out = d.join("o");
    let o = run(&["road", "analyze", &p, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("track `right_m` is constant"),
        "{}",
        stderr(&o)
    );
    // One 0.3 m spike on line 500 of the two-track example.
    let spiky: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == 500 {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},0.3,{}\n", f[0], f[2])
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let p = write(&d, "spike.csv", &spiky);
    let o = run(&["road", "analyze", &p, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning:") && e.contains("line 500") && e.contains("isolated spike"),
        "{e}"
    );
}

/// Through the CLI: an elevation of 1e300 m is refused (not inf/NaN tables with exit 0): exit 2
/// naming the file, line and column, and nothing written.
#[test]
fn analyze_rejects_a_non_physical_elevation_with_its_row() {
    let d = tempdir("road-huge");
    let text = std::fs::read_to_string(root().join("examples/measured_road.csv")).unwrap();
    let huge: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == 300 {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},1e300,{}\n", f[0], f[2])
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let p = write(&d, "huge.csv", &huge);
    let out = d.join("o");
    let o = run(&["road", "analyze", &p, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(
        e.contains("huge.csv:300: column 2") && e.contains("1000 m"),
        "{e}"
    );
    assert!(!out.join("psd.csv").exists());
}
