//! `suspension road analyze PROFILE.csv`: a measured road profile's ISO 8608 class, fitted
//! `Gd(n0)` and waviness `w`, two-track coherence, and the shaping filter fitted to it at a
//! design speed (the filter `[road] profile = "PROFILE.csv"` designs with).
//!
//! Everything is computed by [`suspension_study::road`] (on `shaping_filters`); this module
//! only formats it. Outputs in `--out` (default `road/`): `psd.csv` (the Welch PSD of
//! each track, the ISO fit and, for two tracks, the coherence), `fit.csv` (target and fitted
//! temporal PSD at the design speed, error in dB), `road.svg` and `road.png` (the same as
//! plots); `--json FILE` gives the numbers (`class`, `gd_n0` in m³ at `n0` = 0.1 cycle/m,
//! `waviness`, their standard errors, `coherence` for two tracks, the fit's errors).

use crate::output::{register_input, write_csv};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::report::{Align, Table};
use anyhow::{Context, Result};
use shaping_filters::{FitOptions, RoadSpec};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension_study::road::{self, Analysis, AnalysisSpec};

/// The files `road analyze` writes into `--out`.
pub const FILES: [&str; 4] = ["psd.csv", "fit.csv", "road.svg", "road.png"];

/// Command-line options of `suspension road`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: RoadCommand,
}

/// Subcommands of `suspension road`.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum RoadCommand {
    /// Classify a measured profile (ISO 8608) and fit its shaping filter.
    #[command(
        after_help = "Profile CSV: `distance_m,left_m[,right_m]`, one sample a line, uniform spacing;\n\
                      `#` lines are comments, an optional header names the tracks (docs/user-guide.md).\n\
                      Writes psd.csv, fit.csv and road (.svg, .png) into --out; prints the class.\n\
                      Example:\n  suspension road analyze examples/measured_road.csv --json road.json"
    )]
    Analyze(AnalyzeArgs),
    /// Optimize a configuration with correlated and with independent tracks, side by side.
    #[command(
        after_help = "The correlated model is the configuration's `road.model` if it is correlated, else\n\
                      --coherence-cutoff, else the coherence cutoff fitted to a two-track `road.profile`.\n\
                      Prints the optimal parameters, H2 norm, RMS of every output and the road's heave and\n\
                      roll input variances under each model (first operating point).\n\
                      Example:\n  suspension road compare examples/measured_road.toml --json compare.json"
    )]
    Compare(CompareArgs),
}

/// Options of `suspension road compare`.
#[derive(Debug, Clone, clap::Args)]
pub struct CompareArgs {
    /// TOML configuration.
    pub config: PathBuf,
    /// Coherence cutoff Ωc of `1/(1 + (n/Ωc)²)`, cycle/m, when the configuration's road is not
    /// correlated.
    #[arg(long)]
    pub coherence_cutoff: Option<f64>,
    /// Write the comparison as JSON (`-` for standard output, then no table is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Options of `suspension road analyze`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// Profile CSV file.
    pub profile: PathBuf,
    /// Write the numbers as JSON (`-` for standard output, then no summary is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Output folder for psd.csv, fit.csv and the plot.
    #[arg(long, default_value = "road")]
    pub out: PathBuf,
    /// Design speed for the fitted filter, m/s.
    #[arg(long, default_value_t = RoadSpec::DEFAULT_SPEED)]
    pub speed: f64,
    /// Order of the fitted filter.
    #[arg(long, default_value_t = FitOptions::DEFAULT_ORDER)]
    pub order: usize,
    /// Spatial cutoff Ω0 regularizing the fitted spectrum at long wavelengths, cycle/m.
    #[arg(long, default_value_t = RoadSpec::DEFAULT_CUTOFF)]
    pub cutoff: f64,
}

/// The human summary printed by `road analyze`.
pub fn summary(a: &Analysis) -> String {
    let args = &a.spec;
    let file = a.profile.source.as_str();
    let c = &a.analysis.classification;
    let p = &a.profile;
    let f = &a.filter;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} samples, dx = {} m, {:.1} m, {} track(s) ({})",
        file,
        p.len(),
        p.dx,
        p.length(),
        p.tracks.len(),
        p.names.join(", ")
    );
    let _ = writeln!(
        s,
        "ISO 8608 class {}: Gd(n0) = {:.4e} m^3 (x/÷ {:.3}) at n0 = 0.1 cycle/m, waviness w = {:.3} ± {:.3}  ({} third-octave bands, {:.4}-{:.3} cycle/m)",
        c.class,
        c.gd_n0,
        c.ln_gd_n0_stderr.exp(),
        c.waviness,
        c.waviness_stderr,
        c.bands.len(),
        c.band.0,
        c.band.1
    );
    if let Some(oc) = a.analysis.coherence_cutoff {
        let _ = writeln!(
            s,
            "coherence left/right: 1/(1 + (n/{oc:.4})^2) fits best (half coherent at {oc:.4} cycle/m, wavelength {:.1} m)",
            1.0 / oc
        );
    }
    let _ = writeln!(
        s,
        "shaping filter at {} m/s: order {}, max error {:.3} dB over {}-{} Hz, variance error {:+.2} %",
        args.speed,
        f.system.n_states(),
        f.max_db_error,
        FitOptions::DEFAULT_BAND_HZ[0],
        FitOptions::DEFAULT_BAND_HZ[1],
        100.0 * f.variance_error
    );
    s
}

/// Writes psd.csv, fit.csv and the plot into `out`.
pub fn write_outputs(out: &Path, args: &AnalyzeArgs, a: &Analysis) -> Result<()> {
    let psd = &a.analysis.psd;
    let c = &a.analysis.classification;
    let coh = psd.coherence();
    let msc = psd.msc();
    let mut header = vec!["n_cycle_per_m".to_string()];
    for name in &a.profile.names {
        header.push(format!("gd_{name}_m3"));
    }
    header.push("gd_iso_fit_m3".into());
    if coh.is_some() {
        header.push("coherence".into());
        header.push("coherence_squared_magnitude".into());
    }
    let iso = |n: f64| c.gd_n0 * (n / shaping_filters::spectrum::N0).powf(-c.waviness);
    let rows: Vec<Vec<f64>> = (1..psd.n.len())
        .map(|b| {
            let mut r = vec![psd.n[b]];
            r.extend(psd.gd.iter().map(|g| g[b]));
            r.push(iso(psd.n[b]));
            if let (Some(co), Some(m)) = (&coh, &msc) {
                r.push(co[b]);
                r.push(m[b]);
            }
            r
        })
        .collect();
    write_csv(&out.join("psd.csv"), &header, &rows)?;

    let spectrum = c.spectrum()?;
    let [lo, hi] = FitOptions::DEFAULT_BAND_HZ;
    let hz: Vec<f64> = (0..400)
        .map(|i| lo * (hi / lo).powf(i as f64 / 399.0))
        .collect();
    let omegas: Vec<f64> = hz.iter().map(|f| 2.0 * PI * f).collect();
    let resp = lti_core::freqresp(&a.filter.system, &omegas)?;
    let fit_rows: Vec<Vec<f64>> = hz
        .iter()
        .zip(&omegas)
        .zip(&resp)
        .map(|((&f, &w), h)| {
            let target = spectrum.temporal_psd(args.speed, w, args.cutoff);
            let fitted = h[(0, 0)].norm_sqr();
            vec![f, target, fitted, 10.0 * (fitted / target).log10()]
        })
        .collect();
    write_csv(
        &out.join("fit.csv"),
        &[
            "f_hz".into(),
            "target_psd_m2_per_rad_s".into(),
            "filter_psd_m2_per_rad_s".into(),
            "error_db".into(),
        ],
        &fit_rows,
    )?;

    let kinds = [LineKind::Solid, LineKind::Dashed];
    let mut spatial: Vec<Series> = a
        .profile
        .names
        .iter()
        .enumerate()
        .map(|(t, name)| Series {
            label: format!("Welch {name}"),
            points: (1..psd.n.len()).map(|b| (psd.n[b], psd.gd[t][b])).collect(),
            kind: kinds[t % 2],
        })
        .collect();
    spatial.push(Series {
        label: format!("ISO fit: class {}, w = {:.2}", c.class, c.waviness),
        points: (1..psd.n.len())
            .map(|b| (psd.n[b], iso(psd.n[b])))
            .collect(),
        kind: LineKind::Dotted,
    });
    let mut panels = vec![Panel {
        title: "Displacement PSD Gd(n)".into(),
        x_label: "spatial frequency n [cycle/m]".into(),
        y_label: "Gd [m^3]".into(),
        log_x: true,
        log_y: true,
        series: spatial,
    }];
    panels.push(Panel {
        title: format!("Shaping filter at {} m/s", args.speed),
        x_label: "frequency [Hz]".into(),
        y_label: "PSD [m^2/(rad/s)]".into(),
        log_x: true,
        log_y: true,
        series: vec![
            Series {
                label: "target (ISO fit)".into(),
                points: fit_rows.iter().map(|r| (r[0], r[1])).collect(),
                kind: LineKind::Solid,
            },
            Series {
                label: format!("fitted, order {}", a.filter.system.n_states()),
                points: fit_rows.iter().map(|r| (r[0], r[2])).collect(),
                kind: LineKind::Dashed,
            },
        ],
    });
    if let (Some(co), Some(oc)) = (&coh, a.analysis.coherence_cutoff) {
        let bands = road::third_octave(&psd.n, co);
        panels.push(Panel {
            title: "Coherence left/right".into(),
            x_label: "spatial frequency n [cycle/m]".into(),
            y_label: "coherence [-]".into(),
            log_x: true,
            log_y: false,
            series: vec![
                Series {
                    label: "estimate (third-octave means)".into(),
                    points: bands.clone(),
                    kind: LineKind::Solid,
                },
                Series {
                    label: format!("1/(1+(n/{oc:.3})^2)"),
                    points: bands
                        .iter()
                        .map(|&(n, _)| (n, 1.0 / (1.0 + (n / oc).powi(2))))
                        .collect(),
                    kind: LineKind::Dashed,
                },
            ],
        });
    }
    let fig = Figure {
        cols: panels.len().min(3),
        panels,
    };
    fig.write_svg(&out.join("road.svg"))?;
    fig.write_png(&out.join("road.png"))?;
    Ok(())
}

/// Runs `suspension road …`.
pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        RoadCommand::Analyze(a) => run_analyze(a),
        RoadCommand::Compare(a) => run_compare(a),
    }
}

fn run_analyze(args: &AnalyzeArgs) -> Result<()> {
    register_input(&args.profile);
    let profile = road::load_profile(&args.profile, &mut crate::input::Stderr)?;
    let a = road::analyze(
        profile,
        AnalysisSpec {
            speed: args.speed,
            order: args.order,
            cutoff: args.cutoff,
        },
    )?;
    crate::outdir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    write_outputs(&args.out, args, &a)?;
    let table = || {
        format!(
            "{}wrote {} (psd.csv, fit.csv, road.svg, road.png)\n",
            summary(&a),
            args.out.display()
        )
    };
    let doc = || road::analysis_document(&args.profile.display().to_string(), &a);
    crate::longrun::table_and_json(&table, args.json.as_deref(), &doc)
}

/// Runs `suspension road compare`: the table or the JSON of
/// [`suspension_study::road::compare`].
fn run_compare(args: &CompareArgs) -> Result<()> {
    let loaded = crate::input::load_config(&args.config)?;
    let interrupt = crate::interrupt::global();
    let c = road::compare(
        &loaded,
        args.coherence_cutoff,
        Some(&interrupt),
        &mut crate::input::Stderr,
    )?;
    let table = || -> String {
        let [corr, indep] = &c.sides;
        let (rc, ri) = (corr.rows(), indep.rows());
        let mut text = String::new();
        let _ = writeln!(
        text,
        "Optimal designs of {} with correlated tracks (coherence 1/(1 + (n/{})^2), Ωc from {}) and independent tracks",
        loaded.source,
        vehicle_models::format_sig(c.cutoff, 4),
        c.cutoff_from
    );
        let mut t = Table::new(&[
            ("", Align::Left, 28),
            ("unit", Align::Right, 6),
            (&corr.label, Align::Right, 22),
            ("independent", Align::Right, 13),
            ("ratio", Align::Right, 8),
        ]);
        for ((name, unit, a), (_, _, b)) in rc.iter().zip(&ri) {
            t.row(vec![
                name.clone(),
                unit.clone(),
                format!("{a:.6e}"),
                format!("{b:.6e}"),
                format!("{:.4}", a / b),
            ]);
        }
        text.push_str(&t.render());
        for s in &c.sides {
            if let Some(o) = &s.design.outcome {
                if !o.termination.is_converged() {
                    let _ = writeln!(
                        text,
                        "note: the optimization with {} did not converge",
                        s.label
                    );
                }
            }
        }
        text
    };
    crate::longrun::table_and_json(&table, args.json.as_deref(), &|| {
        road::comparison_document(&c)
    })
}
