//! `suspension freqresp`: Figure 8 of the paper (section 4.2), the magnitude of the closed-loop
//! frequency response from each road track's white noise to the comfort-weighted seat
//! acceleration and to the roll rate, for several designs, at the config's speed.
//!
//! The closed loop `u = F y` is eq. (16); the physical output rows are `Cp + Dp F C2` (with
//! feedthrough `Dp F D21` from the road noise, zero for the built-in models). The inputs are
//! the unit-intensity white noises `w` of the tracks (eq. 12), so a magnitude reads "output
//! units per unit white noise"; the PSD of the output is its square. With several
//! `[[road.points]]` the first point's plant is used (the optimum is still the multi-model one).

use crate::config::{self, Loaded, StartSection, StructureKind, StructureSection};
use crate::output::write_csv;
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::problem::{Problem, Structure};
use anyhow::{anyhow, bail, Context, Result};
use lti_core::{freqresp, StateSpace};
use nalgebra::DMatrix;
use std::fmt::Write as _;
use std::path::PathBuf;
use vehicle_models::{OutputKind, VehiclePlant};

/// Command-line options of `suspension freqresp`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes freqresp.csv and fig8 (.svg, .png) into --out; peak magnitudes go to stdout.\n\
                  Designs: the config's [[designs]], or by default nominal (the start point), the optimum of\n\
                  the config's structure and, for a passive structure with >= 2 channels, the optimal\n\
                  active static output feedback started from the passive optimum.\n\
                  Example:\n  suspension freqresp examples/paper_full_car.toml --wmin 0.1 --wmax 100"
)]
pub struct Args {
    /// TOML configuration.
    pub config: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "freqresp")]
    pub out: PathBuf,
    /// Lowest frequency, Hz.
    #[arg(long = "wmin", default_value_t = 0.1, value_name = "HZ")]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long = "wmax", default_value_t = 100.0, value_name = "HZ")]
    pub fmax: f64,
    /// Number of logarithmically spaced frequencies.
    #[arg(long, default_value_t = 400)]
    pub points: usize,
    /// Leave the optimal active design out of the default set.
    #[arg(long)]
    pub no_active: bool,
}

/// A named gain with its line style.
pub struct NamedGain {
    /// Legend label.
    pub name: String,
    /// `F`.
    pub gain: DMatrix<f64>,
    /// Line style.
    pub kind: LineKind,
}

/// The designs to compare: the config's `[[designs]]`, or by default `nominal` (the start
/// point), `optimal` (the config's structure optimized at its operating point(s)) and, when
/// the structure is passive/linear and the vehicle has at least two channels, `optimal active`
/// (full static output feedback started from the passive optimum).
pub fn designs(loaded: &Loaded, problem: &Problem, with_active: bool) -> Result<Vec<NamedGain>> {
    let src = &loaded.source;
    let mut out = Vec::new();
    if !loaded.config.designs.is_empty() {
        let kinds = [
            LineKind::Solid,
            LineKind::Dotted,
            LineKind::Dashed,
            LineKind::DashDot,
        ];
        for (i, ds) in loaded.config.designs.iter().enumerate() {
            let theta = match &ds.gain {
                Some(rows) => problem.theta_from_gain_rows(rows),
                None => problem.theta_from_named(&problem.theta0, &ds.values),
            }
            .map_err(|e| anyhow!("{src}: designs[{i}] ({}): {e:#}", ds.name))?;
            let gain = problem.structure.as_dyn().gain(&theta)?;
            out.push(NamedGain {
                name: ds.name.clone(),
                gain,
                kind: kinds[i % 4],
            });
        }
        return Ok(out);
    }
    let nominal = problem.structure.as_dyn().gain(&problem.theta0)?;
    out.push(NamedGain {
        name: "nominal".into(),
        gain: nominal,
        kind: LineKind::Dotted,
    });
    let opt = problem.optimize("optimal", &problem.theta0, &mut |_| {})?;
    let passive = !matches!(problem.structure, Structure::Full(_));
    let label = if passive {
        "optimal passive"
    } else {
        "optimal"
    };
    let opt_gain = opt.gain.clone();
    out.push(NamedGain {
        name: label.into(),
        gain: opt.gain,
        kind: LineKind::Solid,
    });
    if with_active && passive && problem.points[0].plant.plant.n_controls() >= 2 {
        let mut l2 = loaded.clone();
        l2.config.structure = StructureSection {
            kind: StructureKind::ActiveSof,
            ..Default::default()
        };
        l2.config.start = StartSection {
            gain: Some(
                opt_gain
                    .row_iter()
                    .map(|r| r.iter().copied().collect())
                    .collect(),
            ),
            ..Default::default()
        };
        let p2 = Problem::from_config(&l2)?;
        let act = p2
            .optimize("optimal active", &p2.theta0, &mut |_| {})
            .context("optimizing the active static output feedback")?;
        out.push(NamedGain {
            name: "optimal active".into(),
            gain: act.gain,
            kind: LineKind::Dashed,
        });
    }
    Ok(out)
}

/// The closed loop from the road noise to the physical outputs `idx`.
pub fn physical_loop(plant: &VehiclePlant, f: &DMatrix<f64>, idx: &[usize]) -> Result<StateSpace> {
    let cl = plant.plant.close_static(f)?;
    let cpc = &plant.cp + &plant.dp * f * &plant.plant.c2;
    let dpc = &plant.dp * f * &plant.plant.d21;
    let c = DMatrix::from_fn(idx.len(), cpc.ncols(), |i, j| cpc[(idx[i], j)]);
    let d = DMatrix::from_fn(idx.len(), dpc.ncols(), |i, j| dpc[(idx[i], j)]);
    let (a, b, _, _) = cl.into_parts();
    Ok(StateSpace::new(a, b, c, d)?)
}

/// Frequencies `--wmin`/`--wmax` accept, Hz: far beyond the 0.1-400 Hz of vehicle dynamics
/// and the ISO 2631 weightings; `--wmax 1e300` used to be accepted silently.
pub const FREQUENCY_RANGE: (f64, f64) = (1e-4, 1e5);

/// Runs `suspension freqresp`.
pub fn run(args: &Args) -> Result<()> {
    if !(args.fmin.is_finite() && args.fmin > 0.0 && args.fmax.is_finite() && args.fmax > args.fmin)
    {
        bail!(
            "--wmin/--wmax: need 0 < wmin < wmax (Hz), got {} and {}",
            crate::config::short(args.fmin),
            crate::config::short(args.fmax)
        );
    }
    let (lo, hi) = FREQUENCY_RANGE;
    if args.fmin < lo || args.fmax > hi {
        bail!(
            "--wmin/--wmax: the frequencies must lie in {lo:e}..{hi:e} Hz (vehicle dynamics and \
             ISO 2631 weighting live in 0.1-400 Hz), got {} and {} Hz",
            crate::config::short(args.fmin),
            crate::config::short(args.fmax)
        );
    }
    if !(2..=100_000).contains(&args.points) {
        bail!("--points: need 2..=100000, got {}", args.points);
    }
    let loaded = config::load(&args.config)?;
    let problem = Problem::from_config(&loaded)?;
    let point = &problem.points[0];
    let plant = &point.plant;
    let designs = designs(&loaded, &problem, !args.no_active)?;
    // Outputs: every comfort point's weighted acceleration and the roll rate (if present).
    let idx: Vec<usize> = plant
        .physical
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            matches!(
                o.kind,
                OutputKind::ComfortAcceleration(_) | OutputKind::RollRate
            )
        })
        .map(|(i, _)| i)
        .collect();
    if idx.is_empty() {
        bail!(
            "{}: the vehicle has no comfort point and no roll rate to plot",
            loaded.source
        );
    }
    let freqs = lti_core::logspace(args.fmin.log10(), args.fmax.log10(), args.points);
    let omegas: Vec<f64> = freqs
        .iter()
        .map(|f| 2.0 * std::f64::consts::PI * f)
        .collect();
    let nin = plant.disturbance_names.len();
    // mags[design][output][input][freq]
    let mut mags: Vec<Vec<Vec<Vec<f64>>>> = Vec::new();
    for d in &designs {
        let stability = vehicle_models::closed_loop_stability(plant, &d.gain)?;
        if !stability.is_stable() {
            bail!(
                "design `{}` does not stabilize the closed loop at {} m/s (spectral abscissa {:.3e})",
                d.name,
                point.speed,
                stability.abscissa
            );
        }
        let sys = physical_loop(plant, &d.gain, &idx)?;
        let h = freqresp(&sys, &omegas).map_err(|e| anyhow!("design `{}`: {e}", d.name))?;
        mags.push(
            (0..idx.len())
                .map(|o| {
                    (0..nin)
                        .map(|i| h.iter().map(|hk| hk[(o, i)].norm()).collect())
                        .collect()
                })
                .collect(),
        );
    }
    let out_label = |k: usize| -> (String, String) {
        let o = &plant.physical[idx[k]];
        let nice = match o.kind {
            OutputKind::ComfortAcceleration(_) => format!("weighted {}", o.name),
            _ => o.name.clone(),
        };
        (nice, o.unit.to_string())
    };
    let mut header = vec!["frequency [Hz]".to_string()];
    for d in &designs {
        for k in 0..idx.len() {
            let (n, u) = out_label(k);
            for inp in &plant.disturbance_names {
                header.push(format!(
                    "{}: |{n} / {inp}| [{u} per unit white noise]",
                    d.name
                ));
            }
        }
    }
    let rows: Vec<Vec<f64>> = (0..freqs.len())
        .map(|j| {
            let mut r = vec![freqs[j]];
            for m in &mags {
                for mo in m {
                    for mi in mo {
                        r.push(mi[j]);
                    }
                }
            }
            r
        })
        .collect();
    crate::outdir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    write_csv(&args.out.join("freqresp.csv"), &header, &rows)?;
    let mut panels = Vec::new();
    for k in 0..idx.len() {
        let (n, u) = out_label(k);
        for (i, inp) in plant.disturbance_names.iter().enumerate() {
            panels.push(Panel {
                title: format!("{n} from {inp} ({} m/s)", point.speed),
                x_label: "frequency [Hz]".into(),
                y_label: format!("|H| [{u} per unit white noise]"),
                log_x: true,
                log_y: false,
                series: designs
                    .iter()
                    .zip(&mags)
                    .map(|(d, m)| Series {
                        label: d.name.clone(),
                        points: freqs.iter().copied().zip(m[k][i].iter().copied()).collect(),
                        kind: d.kind,
                    })
                    .collect(),
            });
        }
    }
    let fig = Figure {
        cols: nin.clamp(1, 3),
        panels,
    };
    fig.write_svg(&args.out.join("fig8.svg"))?;
    fig.write_png(&args.out.join("fig8.png"))?;
    // Summary: peak magnitude per design and channel.
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Frequency responses at V = {} m/s, {} frequencies {}..{} Hz",
        point.speed,
        freqs.len(),
        args.fmin,
        args.fmax
    );
    let _ = writeln!(
        out,
        "{:<20} {:<44} {:>12} {:>10}",
        "design", "channel", "peak |H|", "at Hz"
    );
    for (d, m) in designs.iter().zip(&mags) {
        for k in 0..idx.len() {
            let (n, _) = out_label(k);
            for (i, inp) in plant.disturbance_names.iter().enumerate() {
                let (j, peak) = m[k][i]
                    .iter()
                    .copied()
                    .enumerate()
                    .fold((0, 0.0), |a, (j, v)| if v > a.1 { (j, v) } else { a });
                let _ = writeln!(
                    out,
                    "{:<20} {:<44} {:>12.5e} {:>10.3}",
                    d.name,
                    format!("{n} / {inp}"),
                    peak,
                    freqs[j]
                );
            }
        }
    }
    crate::output::print(&out)?;
    eprintln!(
        "freqresp: {} designs; files in {}",
        designs.len(),
        args.out.display()
    );
    Ok(())
}
