//! Unit tests of the profile reader, checks, spectra and synthesis.

use super::*;
use crate::error::FilterError;
use crate::road::RoadClass;
use crate::spectrum::RoadSpectrum;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    move || r.random::<f64>()
}

fn csv(rows: usize, f: impl Fn(usize) -> String) -> String {
    let mut s = String::from("# a survey\ndistance_m,left_m,right_m\n");
    for i in 0..rows {
        s.push_str(&f(i));
        s.push('\n');
    }
    s
}

#[test]
fn csv_reads_header_comments_and_two_tracks() {
    let text = csv(100, |i| {
        format!("{}, {}, {}", i as f64 * 0.1, 1e-3 * i as f64, -1e-3)
    });
    let p = Profile::parse_csv(&text, "r.csv").unwrap();
    assert_eq!(p.len(), 100);
    assert!((p.dx - 0.1).abs() < 1e-12);
    assert_eq!(p.names, vec!["left_m", "right_m"]);
    assert_eq!(p.tracks[1][5], -1e-3);
    let one: String = (0..80)
        .map(|i| format!("{},{}\n", i as f64 * 0.25, 0.0))
        .collect();
    let p = Profile::parse_csv(&one, "one.csv").unwrap();
    assert_eq!((p.tracks.len(), p.names[0].as_str()), (1, "track"));
    // Round trip through the writer.
    let q = Profile::parse_csv(&p.to_csv(), "w").unwrap();
    assert_eq!(q.len(), p.len());
}

#[test]
fn each_bad_row_names_file_line_and_column() {
    let base = |i: usize| format!("{},0.001,0.002", i as f64 * 0.1);
    let err = |text: String| Profile::parse_csv(&text, "r.csv").unwrap_err();
    // Data line i is file line i + 3 (comment, header).
    let e = err(csv(
        100,
        |i| if i == 10 { "1.0,abc,0".into() } else { base(i) },
    ));
    assert_eq!(
        e,
        FilterError::ProfileRow {
            file: "r.csv".into(),
            line: 13,
            column: 2,
            reason: "`abc` is not a number".into()
        }
    );
    assert_eq!(e.to_string(), "r.csv:13: column 2: `abc` is not a number");
    let e = err(csv(
        100,
        |i| if i == 4 { "0.4,0.0".into() } else { base(i) },
    ));
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 7,
                column: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = err(csv(
        100,
        |i| if i == 7 { "0.5,0,0".into() } else { base(i) },
    ));
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 10,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("not greater"), "{e}");
    let e = err(csv(
        100,
        |i| if i == 20 { "2.05,0,0".into() } else { base(i) },
    ));
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 23,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = err(csv(
        100,
        |i| if i == 3 { "0.3,inf,0".into() } else { base(i) },
    ));
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 6,
                column: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = err(csv(10, base));
    assert!(e.to_string().contains("at least 64"), "{e}");
    let e = err(csv(100, |i| format!("{},0,0,0", i)));
    assert!(matches!(e, FilterError::ProfileRow { line: 3, .. }), "{e}");
    let e = Profile::read_csv(Path::new("/nonexistent/road.csv")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/road.csv: cannot read"),
        "{e}"
    );
}

#[test]
fn detrend_removes_a_line() {
    let mut v: Vec<f64> = (0..50).map(|i| 3.0 + 0.2 * i as f64).collect();
    detrend_linear(&mut v);
    assert!(v.iter().all(|x| x.abs() < 1e-12));
}

#[test]
fn welch_of_white_noise_is_flat_at_twice_the_variance_times_dx() {
    let mut u = rng(1);
    let dx = 0.05;
    let sigma = 2e-3;
    let n = 1 << 15;
    let track: Vec<f64> = (0..n).map(|_| sigma * (u() - 0.5) * 12f64.sqrt()).collect();
    let p = Profile::new(dx, vec![track]).unwrap();
    let psd = p.welch(Some(1024)).unwrap();
    let mean = psd.gd[0][1..512].iter().sum::<f64>() / 511.0;
    // One-sided density of white noise: 2 σ² dx; the mean over 511 bins of 63 segments has
    // a relative standard error well below 1 %.
    assert!(
        (mean / (2.0 * sigma * sigma * dx) - 1.0).abs() < 0.03,
        "{mean}"
    );
    assert!(p.welch(Some(1000)).is_err());
    assert!(p.welch(Some(1 << 16)).is_err());
}

#[test]
fn synthesized_profiles_recover_class_waviness_and_variance() {
    for (w, seed) in [(2.0, 11), (2.5, 12), (3.0, 13), (1.8, 14)] {
        let truth = RoadSpectrum::iso(256e-6, w).unwrap(); // class C
        let p = synthesize(&truth, 0.001, 1 << 16, 0.05, None, &mut rng(seed)).unwrap();
        let c = p.analyze().unwrap().classification;
        assert_eq!(c.class, RoadClass::C, "w = {w}: {c:?}");
        assert!(
            (c.waviness - w).abs() < 4.0 * c.waviness_stderr + 0.02,
            "w = {w}: {} ± {}",
            c.waviness,
            c.waviness_stderr
        );
        assert!(
            (c.gd_n0 / 256e-6).ln().abs() < 4.0 * c.ln_gd_n0_stderr + 0.03,
            "w = {w}: {} ± {}",
            c.gd_n0,
            c.ln_gd_n0_stderr
        );
        assert!(c.waviness_stderr < 0.05, "{}", c.waviness_stderr);
    }
}

#[test]
fn synthesized_two_tracks_recover_the_coherence() {
    let truth = RoadSpectrum::iso(64e-6, 2.0).unwrap();
    let oc = 0.2;
    let gamma = move |n: f64| 1.0 / (1.0 + (n / oc) * (n / oc));
    let p = synthesize(&truth, 0.001, 1 << 16, 0.05, Some(&gamma), &mut rng(5)).unwrap();
    let a = p.analyze().unwrap();
    let coh = a.psd.coherence().unwrap();
    let k = a.psd.segments as f64;
    // Averages over 16 bins: standard error ≈ (1 − γ²)/√(16 K) per average (Bendat &
    // Piersol's for the coherence estimate), allow 4 of them plus the leakage of the window.
    for start in (4..400).step_by(16) {
        let bins = start..start + 16;
        let est = bins.clone().map(|b| coh[b]).sum::<f64>() / 16.0;
        let tru = bins.clone().map(|b| gamma(a.psd.n[b])).sum::<f64>() / 16.0;
        let se = (1.0 - tru * tru) / (16.0 * k).sqrt();
        assert!(
            (est - tru).abs() < 4.0 * se + 0.01,
            "n = {}: {est} vs {tru}",
            a.psd.n[start]
        );
    }
    // The fitted Ωc over 10 records (3.3 km each, 15 segments): measured spread 2.4 %
    // (one record of 11 is 13 % off), mean 2.6 % low (window leakage); each within 15 %,
    // the mean within 5 %.
    let mut fits = vec![a.coherence_cutoff.unwrap()];
    for seed in 20..30 {
        let p = synthesize(&truth, 0.001, 1 << 16, 0.05, Some(&gamma), &mut rng(seed)).unwrap();
        fits.push(p.analyze().unwrap().coherence_cutoff.unwrap());
    }
    assert!(fits.iter().all(|f| (f / oc - 1.0).abs() < 0.15), "{fits:?}");
    let mean = fits.iter().sum::<f64>() / fits.len() as f64;
    assert!((mean / oc - 1.0).abs() < 0.05, "{fits:?}");
    // Each track keeps the class.
    assert_eq!(a.classification.class, RoadClass::B);
    // Independent tracks: the coherence scatters about 0.
    let q = synthesize(&truth, 0.001, 1 << 15, 0.05, Some(&|_| 0.0), &mut rng(6)).unwrap();
    let c = q.analyze().unwrap().psd.coherence().unwrap();
    let mean = c[2..1000].iter().sum::<f64>() / 998.0;
    assert!(mean.abs() < 0.03, "{mean}");
}

#[test]
fn synthesized_variance_is_the_spectrum_variance() {
    let truth = RoadSpectrum::iso(256e-6, 2.5).unwrap();
    let n = 1 << 14;
    let dx = 0.1;
    // Variance of the periodic record over many seeds against Σ Gd(n_k) Δn.
    let dn = 1.0 / (n as f64 * dx);
    let expect: f64 = (1..n / 2)
        .map(|k| truth.gd(k as f64 * dn, 0.005) * dn)
        .sum();
    let runs = 40;
    let mut mean = 0.0;
    for seed in 0..runs {
        let p = synthesize(&truth, 0.005, n, dx, None, &mut rng(100 + seed)).unwrap();
        let t = &p.tracks[0];
        mean += t.iter().map(|v| v * v).sum::<f64>() / n as f64 / runs as f64;
    }
    // The low bins dominate; 40 runs give a few % standard error.
    assert!((mean / expect - 1.0).abs() < 0.15, "{mean} vs {expect}");
}

/// A rough, seeded one- or two-track road (mm-scale noise) as CSV rows at 0.1 m.
fn noisy(rows: usize, seed: u64, edit: impl Fn(usize, f64) -> String) -> String {
    let mut u = rng(seed);
    let mut s = String::from("distance_m,left_m,right_m\n");
    for i in 0..rows {
        let (l, r) = (1e-3 * (u() - 0.5), 1e-3 * (u() - 0.5));
        s.push_str(&edit(i, l));
        if !s.ends_with('\n') {
            s.push_str(&format!(",{r}\n"));
        }
    }
    s
}

/// A byte-order mark before a header-less file is ignored: without that, the first sample
/// would be a "header" (its first field `\u{feff}0` is no number), 99 samples from 100 rows.
#[test]
fn a_byte_order_mark_does_not_eat_the_first_row() {
    let rows: String = (0..100)
        .map(|i| format!("{},{}\n", i as f64 * 0.1, 1e-3 * ((i * 7) % 5) as f64))
        .collect();
    let p = Profile::parse_csv(&format!("\u{feff}{rows}"), "bom.csv").unwrap();
    assert_eq!(p.len(), 100);
    assert_eq!(p.x0, 0.0);
    assert_eq!(p.names, vec!["track"]);
    // With a header too, the header is still the header.
    let p = Profile::parse_csv(&format!("\u{feff}x,z\n{rows}"), "bom.csv").unwrap();
    assert_eq!((p.len(), p.names[0].as_str()), (100, "z"));
}

/// Elevations beyond ±MAX_ELEVATION (e.g. near 1e300 m, which would give inf/NaN tables) are
/// an error naming the line and column.
#[test]
fn non_physical_elevations_are_rejected_with_the_row() {
    let text = noisy(100, 1, |i, l| {
        if i == 20 {
            format!("{},1e300", i as f64 * 0.1)
        } else {
            format!("{},{l}", i as f64 * 0.1)
        }
    });
    let e = Profile::parse_csv(&text, "big.csv").unwrap_err();
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 22,
                column: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("beyond ±1000 m"), "{e}");
    // A 1e6 m spike (kilometres of suspension travel before the fix).
    let text = noisy(100, 2, |i, l| {
        format!("{},{}", i as f64 * 0.1, if i == 50 { 1e6 } else { l })
    });
    let e = Profile::parse_csv(&text, "spike.csv").unwrap_err();
    assert!(matches!(e, FilterError::ProfileRow { line: 52, .. }), "{e}");
    // Profile::new applies the same bound.
    let mut t = vec![0.0; 100];
    t[3] = -2e3;
    assert!(Profile::new(0.1, vec![t]).is_err());
}

/// A slope |Δz/Δx| beyond MAX_SLOPE (here 2 m over 0.1 m) names the row
/// and the track's column; a steep but physical grade passes.
#[test]
fn non_physical_slopes_are_rejected_with_the_row() {
    let text = noisy(100, 3, |i, l| {
        let r = if i >= 30 { 2.0 } else { 0.0 };
        format!("{},{l},{r}\n", i as f64 * 0.1)
    });
    let e = Profile::parse_csv(&text, "step.csv").unwrap_err();
    assert!(
        matches!(
            e,
            FilterError::ProfileRow {
                line: 32,
                column: 3,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("slope beyond 10"), "{e}");
    // A 30 % grade is a road.
    let text = noisy(100, 3, |i, l| {
        format!("{},{}", i as f64 * 0.1, 0.03 * i as f64 + l)
    });
    let p = Profile::parse_csv(&text, "grade.csv").unwrap();
    assert!(p.warnings.is_empty(), "{:?}", p.warnings);
}

/// An isolated spike within the bounds (0.4 m on a mm-rough road) is a
/// warning as data, with its line, track and size; a clean record has none.
#[test]
fn isolated_spikes_are_warnings_with_their_line() {
    let text = noisy(200, 4, |i, l| {
        format!("{},{}", i as f64 * 0.1, if i == 77 { 0.4 } else { l })
    });
    let p = Profile::parse_csv(&text, "s.csv").unwrap();
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    match &p.warnings[0] {
        ProfileWarning::Spike {
            track,
            line,
            sample,
            elevation,
            sigmas,
            ..
        } => {
            assert_eq!((track.as_str(), *line, *sample), ("left_m", Some(79), 77));
            assert_eq!(*elevation, 0.4);
            assert!(*sigmas > SPIKE_SIGMAS, "{sigmas}");
        }
        w => panic!("unexpected {w:?}"),
    }
    assert!(p.warnings[0].to_string().starts_with("line 79 "));
    let clean = Profile::parse_csv(
        &noisy(200, 4, |i, l| format!("{},{l}", i as f64 * 0.1)),
        "c.csv",
    )
    .unwrap();
    assert!(clean.warnings.is_empty(), "{:?}", clean.warnings);
}

/// A dead (all-zero) track of a two-track profile, which averaged into the analysis would
/// halve the class's Gd, is a warning naming the track, and `analyze` refuses it.
#[test]
fn a_dead_track_is_named_and_not_averaged_in() {
    let text = noisy(512, 5, |i, l| format!("{},{l},0\n", i as f64 * 0.1));
    let p = Profile::parse_csv(&text, "dead.csv").unwrap();
    assert_eq!(
        p.warnings,
        vec![ProfileWarning::DeadTrack {
            track: "right_m".into(),
            value: 0.0
        }]
    );
    let e = p.analyze().unwrap_err().to_string();
    assert!(e.contains("track `right_m` is constant"), "{e}");
    // The live track alone analyses.
    let one = Profile::new(p.dx, vec![p.tracks[0].clone()]).unwrap();
    assert!(one.warnings.is_empty());
    assert!(one.analyze().is_ok());
}
