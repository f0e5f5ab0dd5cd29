//! `suspension freqresp`: Figure 8 of the paper (section 4.2), through
//! [`suspension_study::freqresp`] (where the response is described): the magnitude of the
//! closed-loop frequency response from each road track's white noise to the comfort-weighted
//! seat acceleration and to the roll rate, for several designs, at the config's speed. With
//! several `[[road.points]]` the first point's plant is used (the optimum is still the
//! multi-model one).
//!
//! Progress (the designs' optimizations, then the frequencies done) goes to stderr.
//! `--time-limit` is one budget for the whole run (the optimizations of the default designs
//! get what is left of it); when it runs out, or on Ctrl-C, the frequencies finished for every
//! design are written to `OUT/partial/` (`freqresp.csv` and `fig8`), `OUT`'s files are left as
//! they were, and the summary says `partial`.

use crate::output::write_csv;
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::progress::Progress;
use anyhow::{bail, Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension_study::freqresp::{self, Budget, DesignRole, NamedGain, Response};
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

/// Every file `freqresp` writes into its folder (`OUT` or `OUT/partial/`).
pub const SET: [&str; 3] = ["freqresp.csv", "fig8.svg", "fig8.png"];

/// The line style of a design.
fn line_kind(role: DesignRole) -> LineKind {
    const KINDS: [LineKind; 4] = [
        LineKind::Solid,
        LineKind::Dotted,
        LineKind::Dashed,
        LineKind::DashDot,
    ];
    match role {
        DesignRole::Config(i) => KINDS[i % 4],
        DesignRole::Nominal => LineKind::Dotted,
        DesignRole::Optimal => LineKind::Solid,
        DesignRole::OptimalActive => LineKind::Dashed,
    }
}

/// Runs `suspension freqresp`.
pub fn run(args: &Args) -> Result<()> {
    let loaded = match crate::input::load_study_input(&args.config)? {
        crate::input::StudyInput::Network { source, text } => {
            return crate::networkcmd::freqresp(
                &source,
                &text,
                (args.fmin, args.fmax, args.points),
                &args.out,
                args.quiet,
            );
        }
        crate::input::StudyInput::Config(loaded) => loaded,
    };
    let grid = freqresp::log_grid(args.fmin, args.fmax, args.points)?;
    let budget = Budget::new(args.time_limit)?;
    let problem = crate::input::open_study(&loaded)?;
    let point = &problem.points[0];
    let plant = &point.plant;
    let mut bar = Progress::new("freqresp", Some(args.points as u64), !args.quiet);
    let designs = freqresp::designs(&loaded, &problem, !args.no_active, &budget, &mut bar)?;
    let idx = freqresp::figure8_outputs(plant);
    if idx.is_empty() {
        bail!(
            "{}: the vehicle has no comfort point and no roll rate to plot",
            loaded.source
        );
    }
    let resp = freqresp::response(&problem, &designs, &idx, &grid, &budget, &mut bar);
    bar.finish();
    let resp = resp?;
    let stopped = resp.stopped;
    let done = resp.frequencies.len();
    let freqs = &resp.frequencies[..];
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
    crate::outdir::create(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_table(dir, plant, &designs, &idx, &resp)?;
    write_figure(dir, plant, point.speed(), &designs, &idx, &resp)?;
    if complete {
        crate::output::remove_set(&partial_dir, &SET);
    }
    crate::output::print(&summary(args, plant, point.speed(), &designs, &idx, &resp))?;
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

/// The name (`weighted …` for a comfort point) and unit of plotted output `k` (`idx[k]`).
fn out_label(plant: &VehiclePlant, idx: &[usize], k: usize) -> (String, String) {
    let o = &plant.physical[idx[k]];
    let nice = match o.kind {
        OutputKind::ComfortAcceleration(_) => format!("weighted {}", o.name),
        _ => o.name.clone(),
    };
    (nice, o.unit.to_string())
}

/// Writes `freqresp.csv` into `dir`: the frequency, then every design's magnitude per output
/// and road input.
fn write_table(
    dir: &Path,
    plant: &VehiclePlant,
    designs: &[NamedGain],
    idx: &[usize],
    resp: &Response,
) -> Result<()> {
    let (mags, freqs) = (&resp.magnitude, &resp.frequencies[..]);
    let mut header = vec!["frequency [Hz]".to_string()];
    for d in designs {
        for k in 0..idx.len() {
            let (n, u) = out_label(plant, idx, k);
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
            for m in mags {
                for mo in m {
                    for mi in mo {
                        r.push(mi[j]);
                    }
                }
            }
            r
        })
        .collect();
    write_csv(&dir.join("freqresp.csv"), &header, &rows)?;
    Ok(())
}

/// Writes the figure `fig8` (.svg, .png) into `dir`: one panel per output and road input.
fn write_figure(
    dir: &Path,
    plant: &VehiclePlant,
    speed: f64,
    designs: &[NamedGain],
    idx: &[usize],
    resp: &Response,
) -> Result<()> {
    let (mags, freqs) = (&resp.magnitude, &resp.frequencies[..]);
    let nin = plant.disturbance_names.len();
    let mut panels = Vec::new();
    for k in 0..idx.len() {
        let (n, u) = out_label(plant, idx, k);
        for (i, inp) in plant.disturbance_names.iter().enumerate() {
            panels.push(Panel {
                title: format!("{n} from {inp} ({speed} m/s)"),
                x_label: "frequency [Hz]".into(),
                y_label: format!("|H| [{u} per unit white noise]"),
                log_x: true,
                log_y: false,
                series: designs
                    .iter()
                    .zip(mags)
                    .map(|(d, m)| Series {
                        label: d.name.clone(),
                        points: freqs.iter().copied().zip(m[k][i].iter().copied()).collect(),
                        kind: line_kind(d.role),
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
    Ok(())
}

/// The summary: peak magnitude per design and channel.
fn summary(
    args: &Args,
    plant: &VehiclePlant,
    speed: f64,
    designs: &[NamedGain],
    idx: &[usize],
    resp: &Response,
) -> String {
    let (mags, stopped) = (&resp.magnitude, resp.stopped);
    let done = resp.frequencies.len();
    let freqs = &resp.frequencies[..];
    let complete = stopped.is_none();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Frequency responses at V = {} m/s, {} frequencies {}..{} Hz{}",
        speed,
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
    for (d, m) in designs.iter().zip(mags) {
        for k in 0..idx.len() {
            let (n, _) = out_label(plant, idx, k);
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
    out
}
