//! `suspension freqresp`: Figure 8 of the paper (section 4.2), the magnitude of the closed-loop
//! frequency response from each road track's white noise to the comfort-weighted seat
//! acceleration and to the roll rate, for several designs, at the config's speed.
//!
//! The closed loop `u = F y` is eq. (16); the physical output rows are `Cp + Dp F C2` (with
//! feedthrough `Dp F D21` from the road noise, zero for the built-in models). The inputs are
//! the unit-intensity white noises `w` of the tracks (eq. 12), so a magnitude reads "output
//! units per unit white noise"; the PSD of the output is its square. With several
//! `[[road.points]]` the first point's plant is used (the optimum is still the multi-model one).
//!
//! Cost: each design's closed loop is built once and prepared once by
//! [`lti_core::FrequencyResponse`] (one Hessenberg reduction), then each frequency is one
//! `O(n²)` Hessenberg solve per design. Progress (the designs' optimizations, then the
//! frequencies done) goes to stderr. `--time-limit` is one budget for the whole run (the
//! optimizations of the default designs get what is left of it); when it runs out, or on
//! Ctrl-C, the frequencies finished for every design are written to `OUT/partial/`
//! (`freqresp.csv` and `fig8`), `OUT`'s files are left as they were, and the summary says
//! `partial`.

use crate::config::{self, Loaded, StartSection, StructureKind, StructureSection};
use crate::output::write_csv;
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::problem::{Problem, Structure};
use crate::progress::Progress;
use anyhow::{anyhow, bail, Context, Result};
use lti_core::{FrequencyResponse, StateSpace};
use nalgebra::DMatrix;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use vehicle_models::{OutputKind, VehiclePlant};

/// Command-line options of `suspension freqresp`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes freqresp.csv and fig8 (.svg, .png) into --out; peak magnitudes go to stdout.\n\
                  Designs: the config's [[designs]], or by default nominal (the start point), the optimum of\n\
                  the config's structure and, for a passive structure with >= 2 channels, the optimal\n\
                  active static output feedback started from the passive optimum.\n\
                  --time-limit or Ctrl-C: the frequencies done go to OUT/partial/ (OUT is left as it was).\n\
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
    /// Budget for the whole run, seconds (optimizing the default designs, then the
    /// frequencies); when it runs out the frequencies done are written to OUT/partial/.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// No progress on stderr (a live bar on a terminal, else a plain line every 5 s after the
    /// first second).
    #[arg(long)]
    pub quiet: bool,
}

/// The subfolder of `--out` that receives the frequencies done by a run cut short by
/// `--time-limit` or Ctrl-C.
pub const PARTIAL: &str = "partial";

/// The run's budget: an optional deadline and the process-wide Ctrl-C flag.
struct Budget {
    deadline: Option<Instant>,
}

impl Budget {
    /// What stops the run now, if anything.
    fn stop(&self) -> Option<&'static str> {
        if crate::interrupt::is_triggered() {
            Some("interrupted")
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some("time limit")
        } else {
            None
        }
    }

    /// What is left of the budget (`None`: unlimited), at least 1 ms.
    fn left(&self) -> Option<Duration> {
        self.deadline.map(|d| {
            d.saturating_duration_since(Instant::now())
                .max(Duration::from_millis(1))
        })
    }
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
    designs_within(loaded, problem, with_active, None, None)
}

/// [`designs`] with a time budget for the optimizations (`None`: the config's settings) and
/// progress messages.
fn designs_within(
    loaded: &Loaded,
    problem: &Problem,
    with_active: bool,
    budget: Option<&Budget>,
    bar: Option<&Progress>,
) -> Result<Vec<NamedGain>> {
    let src = &loaded.source;
    let quiet = Progress::new("", None, false);
    let bar = bar.unwrap_or(&quiet);
    let limited = |p: &Problem| -> Problem {
        let mut p = p.clone();
        if let Some(left) = budget.and_then(Budget::left) {
            p.settings.time_limit = Some(p.settings.time_limit.map_or(left, |t| t.min(left)));
        }
        p
    };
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
    let opt = limited(problem).optimize(
        "optimal",
        &problem.theta0,
        &mut bar.observer("optimizing the optimal design"),
    )?;
    note_unconverged("optimal", &opt);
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
        let p2 = limited(&Problem::from_config(&l2)?);
        let act = p2
            .optimize(
                "optimal active",
                &p2.theta0,
                &mut bar.observer("optimizing the optimal active design"),
            )
            .context("optimizing the active static output feedback")?;
        note_unconverged("optimal active", &act);
        out.push(NamedGain {
            name: "optimal active".into(),
            gain: act.gain,
            kind: LineKind::Dashed,
        });
    }
    Ok(out)
}

/// Says on stderr when a default design's optimization stopped early (time limit, Ctrl-C,
/// another limit): its best point is plotted.
fn note_unconverged(name: &str, d: &crate::problem::Design) {
    if let Some(o) = &d.outcome {
        if !o.termination.is_converged() {
            eprintln!(
                "note: the optimization of design `{name}` ended {:?}; its best point is plotted",
                o.termination
            );
        }
    }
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

/// Every file `freqresp` writes into its folder (`OUT` or `OUT/partial/`).
pub const SET: [&str; 3] = ["freqresp.csv", "fig8.svg", "fig8.png"];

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
    let deadline = match args.time_limit {
        None => None,
        Some(t) => Some(
            Duration::try_from_secs_f64(t)
                .ok()
                .filter(|d| !d.is_zero())
                .and_then(|d| Instant::now().checked_add(d))
                .ok_or_else(|| anyhow!("--time-limit {t}: need a finite number of seconds > 0"))?,
        ),
    };
    let budget = Budget { deadline };
    let loaded = config::load(&args.config)?;
    let problem = Problem::from_config(&loaded)?;
    let point = &problem.points[0];
    let plant = &point.plant;
    let bar = Progress::new("freqresp", Some(args.points as u64), !args.quiet);
    let designs = designs_within(
        &loaded,
        &problem,
        !args.no_active,
        Some(&budget),
        Some(&bar),
    )?;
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
    // Each design's closed loop, prepared once (one Hessenberg reduction).
    bar.message("preparing the closed loops".into());
    let mut prepared = Vec::with_capacity(designs.len());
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
        prepared
            .push(FrequencyResponse::new(&sys).map_err(|e| anyhow!("design `{}`: {e}", d.name))?);
    }
    // mags[design][output][input][freq]; frequency by frequency, so that a run cut short has
    // the same frequencies for every design.
    let mut mags: Vec<Vec<Vec<Vec<f64>>>> =
        vec![vec![vec![Vec::with_capacity(freqs.len()); nin]; idx.len()]; designs.len()];
    bar.message(format!("frequencies ({} designs)", designs.len()));
    let mut stopped = None;
    for (j, &w) in omegas.iter().enumerate() {
        if let Some(why) = budget.stop() {
            stopped = Some(why);
            break;
        }
        for ((d, fr), m) in designs.iter().zip(&prepared).zip(&mut mags) {
            let h = fr
                .at(w)
                .map_err(|e| anyhow!("design `{}` at {} Hz: {e}", d.name, freqs[j]))?;
            for (o, mo) in m.iter_mut().enumerate() {
                for (i, mi) in mo.iter_mut().enumerate() {
                    mi.push(h[(o, i)].norm());
                }
            }
        }
        bar.inc();
    }
    bar.finish();
    let done = mags
        .first()
        .and_then(|m| m.first())
        .and_then(|m| m.first())
        .map_or(0, Vec::len);
    let freqs = &freqs[..done];
    if done == 0 {
        eprintln!(
            "freqresp: {} before the first frequency: nothing written, {} left as it was",
            stopped.unwrap_or("stopped"),
            args.out.display()
        );
        return Ok(());
    }
    let complete = stopped.is_none();
    let partial_dir = args.out.join(PARTIAL);
    let dir = if complete { &args.out } else { &partial_dir };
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
    crate::outdir::create(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_csv(&dir.join("freqresp.csv"), &header, &rows)?;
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
    fig.write_svg(&dir.join("fig8.svg"))?;
    fig.write_png(&dir.join("fig8.png"))?;
    if complete {
        crate::output::remove_set(&partial_dir, &SET);
    }
    // Summary: peak magnitude per design and channel.
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Frequency responses at V = {} m/s, {} frequencies {}..{} Hz{}",
        point.speed,
        freqs.len(),
        args.fmin,
        if complete { args.fmax } else { freqs[done - 1] },
        match stopped {
            None => String::new(),
            Some(why) => format!(
                " (partial, {why}: {done} of the {} frequencies requested up to {} Hz)",
                args.points, args.fmax
            ),
        }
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
    match stopped {
        None => eprintln!(
            "freqresp: {} designs; files in {}",
            designs.len(),
            dir.display()
        ),
        Some(why) => eprintln!(
            "freqresp: {why}: {done} of {} frequencies ({}..{} Hz) for {} designs written to {} \
             (partial); {} left as it was",
            args.points,
            args.fmin,
            freqs[done - 1],
            designs.len(),
            dir.display(),
            args.out.display()
        ),
    }
    Ok(())
}
