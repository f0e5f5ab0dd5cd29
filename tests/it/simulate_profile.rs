//! `suspension simulate --profile` end to end: the closed loop driven by a
//! road profile at the design speed.
//!
//! Bound: a synthetic two-track profile drawn from the configured road's own spectrum (the
//! paper's class B, `Gd(n) = Gr/(π (n² + Ω0²))` one-sided, seeded spectral synthesis, 6.5 km
//! at 5 cm) driven at 20 m/s for about 320 s; every output's sample RMS must match the H2
//! (Lyapunov) prediction within 4 batch-means standard errors plus 1.5 % for what the
//! profile cannot hold: the H2 model's Padé delays (the time run delays exactly), the missing
//! content above the profile's Nyquist wavenumber (10 cycle/m, 200 Hz) and below its first
//! bin (1.5e-4 cycle/m), and the detrending.

use crate::support::{run, stderr, stdout, tempdir, write};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shaping_filters::{synthesize, RoadSpectrum};

const GR: f64 = 16e-7; // the paper's class B
const CUTOFF: f64 = 0.005;

fn config(dir: &std::path::Path, extra: &str) -> String {
    write(
        dir,
        "car.toml",
        &format!(
            "[vehicle]\npreset = \"full-car-8dof\"\n[road]\nclass = \"B\"\ncutoff = {CUTOFF}\nspeed = 20.0\npade_order = 6\n{extra}"
        ),
    )
}

fn profile(dir: &std::path::Path, samples: usize, two_tracks: bool, seed: u64) -> String {
    let spectrum = RoadSpectrum::iso(GR / (std::f64::consts::PI * 0.01), 2.0).unwrap();
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    let mut uniform = move || r.random::<f64>();
    let independent = |_: f64| 0.0;
    let p = synthesize(
        &spectrum,
        CUTOFF,
        samples,
        0.05,
        if two_tracks { Some(&independent) } else { None },
        &mut uniform,
    )
    .unwrap();
    write(
        dir,
        if two_tracks { "road2.csv" } else { "road1.csv" },
        &p.to_csv(),
    )
}

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_str(&stdout(o)).unwrap()
}

#[test]
fn profile_run_matches_the_h2_prediction_of_the_profiles_spectrum() {
    let d = tempdir("simprofile-h2");
    let cfg = config(&d, "");
    let road = profile(&d, 1 << 17, true, 2003);
    let out = d.join("out");
    let o = run(&[
        "simulate",
        &cfg,
        "--profile",
        &road,
        "--dt",
        "0.002",
        "--rattle-space",
        "0.1,0.09",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "-",
    ]);
    let v = json(&o);
    assert_eq!(v["speed"], 20.0);
    assert_eq!(v["profile"]["tracks"], 2);
    let duration = v["duration"].as_f64().unwrap();
    assert!(duration > 300.0, "{duration}");
    let outputs = v["outputs"].as_array().unwrap();
    // 12 outputs of Table 3 and the four channel forces.
    assert_eq!(outputs.len(), 16);
    for o in outputs {
        let (ratio, se) = (
            o["ratio"].as_f64().unwrap(),
            o["rel_stderr"].as_f64().unwrap(),
        );
        eprintln!("{}: ratio {ratio:.4}, rel. s.e. {se:.4}", o["name"]);
        assert!(se > 0.0 && se < 0.05, "{o}");
        assert!((ratio - 1.0).abs() <= 4.0 * se + 0.015, "{o}");
    }
    // Gaussian comfort output: VDV ≈ 3^{1/4} σ T^{1/4} (the sample fourth moment of a
    // correlated Gaussian record within 15 %, the quarter power within 4 %); crest factor of a
    // long Gaussian record between 3 and 6.
    for c in v["comfort"].as_array().unwrap() {
        let (rms, vdv) = (c["rms"].as_f64().unwrap(), c["vdv"].as_f64().unwrap());
        let gauss = 3f64.powf(0.25) * rms * duration.powf(0.25);
        assert!((vdv / gauss - 1.0).abs() < 0.04, "{c} vs {gauss}");
        let cf = c["crest_factor"].as_f64().unwrap();
        assert!((3.0..6.0).contains(&cf), "{c}");
        assert!((c["peak"].as_f64().unwrap() / rms - cf).abs() < 1e-9 * cf);
    }
    // Travel against the rattle space of its axle; the margin is the difference.
    for t in v["travel"].as_array().unwrap() {
        let rattle = if t["axle"] == 0 { 0.1 } else { 0.09 };
        assert_eq!(t["rattle_space"], rattle);
        let m = t["max_abs"].as_f64().unwrap();
        assert!((t["margin"].as_f64().unwrap() - (rattle - m)).abs() < 1e-12);
        assert!(m > 0.0 && m < rattle);
    }
    // Class B at 20 m/s never unloads a tyre (σ_F ≈ 300 N against 3-4.5 kN).
    for t in v["tyres"].as_array().unwrap() {
        assert_eq!(t["lift_off_fraction"], 0.0, "{t}");
        assert!(t["min_dynamic_over_static"].as_f64().unwrap() > -1.0);
    }
    let csv = std::fs::read_to_string(out.join("simulate.csv")).unwrap();
    assert!(csv.starts_with("time [s],distance_front [m],road[fl] [m],road[fr] [m],road[rl] [m],road[rr] [m],seat_acceleration[driver] [m/s^2]"), "{}", &csv[..200]);
    for f in ["simulate.svg", "simulate.png"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn rear_axle_sees_the_front_track_delayed_by_wheelbase_over_speed() {
    let d = tempdir("simprofile-delay");
    let cfg = config(&d, "");
    let road = profile(&d, 1 << 12, false, 5);
    let out = d.join("out");
    // dt = 0.1 ms: L/V = 2.636/20 = 0.1318 s is 1318 steps exactly (Table 2's wheelbase
    // 1.016 + 1.620 m), so the road under rl at step k is the road under fl at step k − 1318
    // (to the CSV's 7 digits); a Padé delay or an error of one step would not be.
    let o = run(&[
        "simulate",
        &cfg,
        "--profile",
        &road,
        "--dt",
        "0.0001",
        "--duration",
        "1.5",
        "--warmup",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("(both sides the same)"), "{text}");
    let csv = std::fs::read_to_string(out.join("simulate.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 15001);
    let (fl, fr, rl, rr) = (2, 3, 4, 5);
    let scale = rows.iter().map(|r| r[fl].abs()).fold(0.0, f64::max);
    let mut moved = 0.0f64;
    for k in 1318..rows.len() {
        assert!(
            (rows[k][rl] - rows[k - 1318][fl]).abs() <= 1e-6 * scale,
            "t = {}: {} vs {}",
            rows[k][0],
            rows[k][rl],
            rows[k - 1318][fl]
        );
        assert_eq!(rows[k][fl], rows[k][fr]);
        assert_eq!(rows[k][rl], rows[k][rr]);
        moved = moved.max((rows[k][rl] - rows[k][fl]).abs());
    }
    assert!(
        moved > 0.1 * scale,
        "the road under rl differs from fl's: {moved} vs {scale}"
    );
    // One track: both sides the same, so the car rolls only through its off-centre seat: far
    // less than the H2 prediction for independent tracks.
    let ratio: f64 = text
        .lines()
        .find(|l| l.starts_with("roll_rate"))
        .and_then(|l| l.split_whitespace().nth(4))
        .unwrap()
        .parse()
        .unwrap();
    assert!(ratio < 0.1, "{text}");
}

#[test]
fn bad_profiles_and_options_are_errors_naming_the_file_and_row() {
    let d = tempdir("simprofile-bad");
    let cfg = config(&d, "[simulate]\nrattle_space = [0.1, 0.1, 0.1]\n");
    let road = profile(&d, 1 << 12, true, 9); // 204.8 m: 10 s at 20 m/s
                                              // Too short for the duration asked: the file, its last row's line and the length needed.
    let o = run(&[
        "simulate",
        &cfg,
        "--profile",
        &road,
        "--duration",
        "60",
        "--rattle-space",
        "0.1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("road2.csv: profile too short for the run"),
        "{e}"
    );
    assert!(e.contains("4096 rows, the last at line 4097"), "{e}");
    // A non-monotone distance: the file and line of the row.
    let mut text = std::fs::read_to_string(&road).unwrap();
    text = text.replacen("\n0.2000,", "\n0.1000,", 1);
    let bad = write(&d, "bad.csv", &text);
    let o = run(&["simulate", &cfg, "--profile", &bad, "--rattle-space", "0.1"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv:6: column 1: distance 0.1 is not greater than the previous one"),
        "{e}"
    );
    // The configured rattle spaces must be one or one per axle.
    let o = run(&["simulate", &cfg, "--profile", &road]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "`simulate.rattle_space`: 3 values; give one (every axle) or one per axle (2)"
        ),
        "{}",
        stderr(&o)
    );
    // The profile options need --profile.
    let o = run(&["simulate", &cfg, "--json", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--profile"), "{}", stderr(&o));
}

#[test]
fn example_config_runs_on_the_example_profile_with_its_rattle_spaces() {
    let d = tempdir("simprofile-example");
    let o = run(&[
        "simulate",
        "examples/measured_road.toml",
        "--profile",
        "examples/measured_road.csv",
        "--out",
        d.join("out").to_str().unwrap(),
        "--json",
        "-",
    ]);
    let v = json(&o);
    assert_eq!(v["prediction_road_model"], "correlated");
    assert_eq!(v["speed"], 20.0);
    for t in v["travel"].as_array().unwrap() {
        assert_eq!(t["rattle_space"], 0.08, "{t}");
    }
    // Designed for the profile's own ISO fit: the comfort and travel outputs (below the
    // profile's 2 cycle/m Nyquist wavenumber, 40 Hz at 20 m/s) agree with the prediction
    // within 4 standard errors plus 5 % for the fit; the tyre forces, which need the missing
    // short wavelengths, come out lower.
    for o in v["outputs"].as_array().unwrap() {
        let name = o["name"].as_str().unwrap();
        let (ratio, se) = (
            o["ratio"].as_f64().unwrap(),
            o["rel_stderr"].as_f64().unwrap(),
        );
        if name.starts_with("tyre_force") {
            assert!(ratio < 1.0 && ratio > 0.8, "{o}");
        } else {
            assert!((ratio - 1.0).abs() <= 4.0 * se + 0.05, "{o}");
        }
    }
}

/// `simulate --profile --dt` coarser than the profile's spacing would skip profile rows (0.05 m
/// rows at 20 m/s are 2.5 ms apart; dt = 10 ms steps over four of them): an error naming both
/// and the largest dt that reads every row.
#[test]
fn a_time_step_coarser_than_the_profile_spacing_is_an_error() {
    let d = tempdir("simprofile-dt");
    let cfg = config(&d, "");
    let road = profile(&d, 1 << 12, true, 11);
    let out = d.join("out");
    let o = run(&[
        "simulate",
        &cfg,
        "--profile",
        &road,
        "--dt",
        "0.01",
        "--rattle-space",
        "0.1,0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(
        e.contains("dt = 0.01 s") && e.contains("dx = 0.05 m") && e.contains("0.0025 s"),
        "{e}"
    );
    assert!(!out.join("simulate.csv").exists());
}
