//! `suspension simulate`: a time-domain run of the closed loop over a random road generated
//! from the same spectrum, and the sample RMS of every physical output beside the H2
//! (Lyapunov) prediction ([`suspension_study::simulate`], where the method and the
//! statistical error are described); with `--profile` on a measured road
//! ([`crate::simprofile`]).

use crate::output::{write_atomic, Csv};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::simprofile::{sampling_note, MAX_ROWS, PLOT_POINTS, PLOT_SECONDS};
use anyhow::{Context, Result};
use nalgebra::DMatrix;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use suspension_study::simulate::{self, SimSpec};
use suspension_study::Study;
use vehicle_models::{OutputKind, VehiclePlant};

/// Command-line options of `suspension simulate`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes simulate.csv (time, road displacements, every physical output; at most 20000 rows,\n\
                  decimated beyond) and simulate (.svg, .png: the first 10 s) into --out, and prints the\n\
                  sample RMS of every physical output beside the H2 (Lyapunov) prediction.\n\
                  With --profile ROAD.csv: the road is the profile at the design speed (rear axles delayed by\n\
                  wheelbase/speed), and the tables add VDV and crest factor per comfort point, max travel\n\
                  against the rattle space and tyre lift-off; --json FILE writes every metric.\n\
                  Example:\n  suspension simulate examples/paper_full_car.toml --duration 60 --seed 7\n\
                  \x20 suspension simulate examples/measured_road.toml --profile examples/measured_road.csv --json sim.json"
)]
pub struct Args {
    /// TOML configuration.
    pub config: PathBuf,
    /// Duration, s (default: `simulate.duration`, 60).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Random seed (default: `simulate.seed`, 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Sample time, s (default: `simulate.dt`, 0.001); the discretization is exact for any step.
    #[arg(long)]
    pub dt: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "simulate")]
    pub out: PathBuf,
    /// Design: `nominal` (the start point, default), `optimal` (optimized first) or a
    /// `[[designs]]` name.
    #[arg(long)]
    pub design: Option<String>,
    /// Drive the closed loop with this road profile (CSV: distance and one or two track
    /// elevations, as `road analyze` reads) at the design speed instead of a random road; adds
    /// VDV, crest factors, travel against the rattle space and tyre lift-off.
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Rattle space per axle, m (one value for every axle or one per axle, comma separated;
    /// default: `simulate.rattle_space`). With --profile.
    #[arg(long, value_delimiter = ',', requires = "profile")]
    pub rattle_space: Option<Vec<f64>>,
    /// Warm-up before the metrics, s (default: a transient decays by 1e4). With --profile.
    #[arg(long, requires = "profile")]
    pub warmup: Option<f64>,
    /// Write every metric as JSON to FILE (`-`: standard output, no table). With --profile.
    #[arg(long, requires = "profile")]
    pub json: Option<PathBuf>,
}

/// The files `simulate` (also with `--profile`) writes into `--out`.
pub const FILES: [&str; 3] = ["simulate.csv", "simulate.svg", "simulate.png"];

/// Runs `suspension simulate`.
pub fn run(args: &Args) -> Result<()> {
    let loaded = crate::input::load_config(&args.config)?;
    let spec = SimSpec::from_config(&loaded, args.duration, args.dt, args.seed)?;
    let problem = crate::input::open_study(&loaded)?;
    let name = args.design.clone().unwrap_or_else(|| "nominal".into());
    let theta = simulate::design_theta(&problem, &loaded, &name, &mut suspension_study::Silent)?;
    let f = problem.structure.as_dyn().gain(&theta)?;
    if args.profile.is_some() {
        let req = crate::simprofile::Request {
            out: &args.out,
            json: args.json.as_deref(),
            opts: suspension_study::profile_run::ProfileOptions {
                dt: args.dt,
                duration: args.duration,
                warmup: args.warmup,
                rattle_space: args.rattle_space.clone(),
            },
        };
        return crate::simprofile::run(&req, path_of(args), &loaded, &problem, &name, &f);
    }
    run_random(args, &problem, &spec, &name, &f)
}

/// The sampled histories plotted (the first [`PLOT_SECONDS`], at most [`PLOT_POINTS`] each).
#[derive(Default)]
struct History {
    /// Times, s.
    t: Vec<f64>,
    /// Per road state.
    road: Vec<Vec<f64>>,
    /// Per plotted output.
    y: Vec<Vec<f64>>,
}

/// The run over a random road: simulates, writes `simulate.csv` and the figure, prints the
/// table.
fn run_random(
    args: &Args,
    problem: &Study,
    spec: &SimSpec,
    name: &str,
    f: &DMatrix<f64>,
) -> Result<()> {
    let (duration, dt) = (spec.duration, spec.dt);
    let steps = spec.steps();
    let point = &problem.points[0];
    let plant = &point.plant;
    let road_idx = simulate::road_states(plant);
    let stride = (steps + 1).div_ceil(MAX_ROWS).max(1);
    let mut header = vec!["time [s]".to_string()];
    header.extend(road_idx.iter().map(|(_, r)| format!("{r} [m]")));
    header.extend(
        plant
            .physical
            .iter()
            .map(|o| format!("{} [{}]", o.name, o.unit)),
    );
    let mut csv = Csv::new(&header)?;
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    let plot_idx: Vec<usize> = plant
        .physical
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            matches!(
                o.kind,
                OutputKind::ComfortAcceleration(_) | OutputKind::Deflection(_)
            )
        })
        .map(|(i, _)| i)
        .collect();
    let mut hist = History {
        t: Vec::new(),
        road: vec![Vec::new(); road_idx.len()],
        y: vec![Vec::new(); plot_idx.len()],
    };
    let mut rows = 0usize;
    let plot_rows = ((PLOT_SECONDS.min(duration) / dt).round() as usize + 1).div_ceil(stride);
    let plot_stride = plot_rows.div_ceil(PLOT_POINTS).max(1);
    let mut csv_error = None;
    let sim = simulate::run(
        plant,
        f,
        spec,
        problem.settings.interrupt.as_ref(),
        &mut |smp| {
            let (k, x, y) = (smp.k, smp.x, smp.y);
            if k % stride == 0 {
                let t = smp.t;
                fields.clear();
                fields.push(format!("{t:.6}"));
                fields.extend(road_idx.iter().map(|(ri, _)| format!("{:.6e}", x[*ri])));
                fields.extend(y.iter().map(|v| format!("{v:.6e}")));
                if let Err(e) = csv.row(&fields) {
                    csv_error.get_or_insert(e);
                }
                rows += 1;
                if t <= PLOT_SECONDS && (rows - 1) % plot_stride == 0 {
                    hist.t.push(t);
                    for (h, (ri, _)) in hist.road.iter_mut().zip(&road_idx) {
                        h.push(x[*ri]);
                    }
                    for (h, &i) in hist.y.iter_mut().zip(&plot_idx) {
                        h.push(y[i]);
                    }
                }
            }
        },
    )
    .with_context(|| format!("design `{name}` at {} m/s", point.speed()))?;
    if let Some(e) = csv_error {
        return Err(e);
    }
    let samples = sim.samples;
    crate::outdir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    write_atomic(&args.out.join("simulate.csv"), &csv.into_bytes()?)?;
    write_figure(
        &args.out,
        plant,
        point.speed(),
        name,
        (&road_idx, &plot_idx),
        &hist,
    )?;
    crate::output::print(&table(plant, point.speed(), name, spec, &sim))?;
    eprintln!(
        "simulate: {rows} rows ({}) written to {}",
        sampling_note(stride, samples),
        args.out.display()
    );
    Ok(())
}

/// Writes the figure `simulate` (.svg, .png): road profiles, seat acceleration(s),
/// deflections; `road_idx` the road states, `plot_idx` the plotted outputs.
fn write_figure(
    dir: &Path,
    plant: &VehiclePlant,
    speed: f64,
    name: &str,
    (road_idx, plot_idx): (&[(usize, String)], &[usize]),
    hist: &History,
) -> Result<()> {
    let (hist_t, hist_road, hist_y) = (&hist.t, &hist.road, &hist.y);
    let series_of = |label: &str, v: &[f64], kind| Series {
        label: label.to_string(),
        points: hist_t.iter().copied().zip(v.iter().copied()).collect(),
        kind,
    };
    // Dense random histories: solid lines, told apart by colour.
    let kinds = [LineKind::Solid; 4];
    let mut panels = vec![Panel {
        title: format!("Road profiles ({speed} m/s)"),
        x_label: "time [s]".into(),
        y_label: "road displacement [m]".into(),
        log_x: false,
        log_y: false,
        series: road_idx
            .iter()
            .zip(hist_road)
            .enumerate()
            .map(|(i, ((_, n), h))| series_of(n, h, kinds[i % 4]))
            .collect(),
    }];
    let acc: Vec<usize> = (0..plot_idx.len())
        .filter(|&k| {
            matches!(
                plant.physical[plot_idx[k]].kind,
                OutputKind::ComfortAcceleration(_)
            )
        })
        .collect();
    let defl: Vec<usize> = (0..plot_idx.len())
        .filter(|&k| matches!(plant.physical[plot_idx[k]].kind, OutputKind::Deflection(_)))
        .collect();
    for (title, ylab, sel) in [
        (
            "Comfort-weighted seat acceleration",
            "acceleration [m/s^2]",
            &acc,
        ),
        ("Suspension travel", "deflection [m]", &defl),
    ] {
        if !sel.is_empty() {
            panels.push(Panel {
                title: format!("{title} (design {name})"),
                x_label: "time [s]".into(),
                y_label: ylab.into(),
                log_x: false,
                log_y: false,
                series: sel
                    .iter()
                    .enumerate()
                    .map(|(c, &k)| {
                        series_of(&plant.physical[plot_idx[k]].name, &hist_y[k], kinds[c % 4])
                    })
                    .collect(),
            });
        }
    }
    let fig = Figure { cols: 1, panels };
    fig.write_svg(&dir.join("simulate.svg"))?;
    fig.write_png(&dir.join("simulate.png"))?;
    Ok(())
}

/// The table: the sample RMS of every physical output beside the H2 prediction.
fn table(
    plant: &VehiclePlant,
    speed: f64,
    name: &str,
    spec: &SimSpec,
    sim: &simulate::Simulation,
) -> String {
    let (duration, dt, seed) = (spec.duration, spec.dt, spec.seed);
    let samples = sim.samples;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Simulation of design `{name}` at V = {} m/s: T = {duration} s, dt = {dt} s, {samples} samples, seed {seed}; x0 ~ stationary N(0, P)",
        speed
    );
    use crate::report::{Align, Table};
    let mut table = Table::new(&[
        ("output", Align::Left, 28),
        ("unit", Align::Right, 6),
        ("sample RMS", Align::Right, 13),
        ("H2 RMS", Align::Right, 13),
        ("ratio", Align::Right, 8),
        ("rel. s.e.", Align::Right, 10),
        ("tau_eff s", Align::Right, 9),
    ]);
    for (o, st) in plant.physical.iter().zip(&sim.outputs) {
        table.row(vec![
            o.name.clone(),
            o.unit.to_string(),
            format!("{:.5e}", st.rms),
            format!("{:.5e}", st.predicted_rms),
            format!("{:.4}", st.rms / st.predicted_rms),
            format!("{:.2}%", 100.0 * st.relative_error),
            format!("{:.3}", st.tau_eff),
        ]);
    }
    out.push_str(&table.render());
    out
}

/// The `--profile` path (checked by the caller).
fn path_of(args: &Args) -> &std::path::Path {
    args.profile.as_deref().unwrap_or(std::path::Path::new(""))
}
