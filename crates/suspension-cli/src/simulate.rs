//! `suspension simulate`: a time-domain run of the closed loop over a random road generated
//! from the same spectrum (eq. 12: each track's unit white noise through the road filter), and
//! the sample RMS of every physical output beside the H2 (Lyapunov) prediction.
//!
//! Method: the closed loop `ẋ = A_c x + B_c w` (eq. 16) is discretized exactly for white noise
//! (`lti_core::discrete`, Van Loan): `x_{k+1} = A_d x_k + L_q ξ_k`, `ξ_k ~ N(0, I)` from a
//! seeded ChaCha8 generator with the Box-Muller transform. The samples are then exactly those
//! of the continuous process for any step. The initial state is drawn from the stationary
//! distribution `N(0, P)` (`P` the controllability Gramian, eq. 20), so there is no warm-up
//! and every sample counts. With several `[[road.points]]` the first point is simulated.
//!
//! Statistical error: the mean square of each output is split into `B = 20` batches; the
//! standard error of the overall mean square is `sd(batch means)/√B` and the relative error of
//! the RMS is half its relative error. Written as `√(τ_eff / T)`, this defines the effective
//! correlation time `τ_eff` printed beside it.

use crate::config;
use crate::output::{write_atomic, Csv};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::problem::Problem;
use anyhow::{anyhow, bail, Context, Result};
use lti_core::discrete::{discretize, psd_factor};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::path::PathBuf;
use vehicle_models::{report, OutputKind};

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

/// Most rows written to `simulate.csv` (samples are decimated beyond it; also on a profile).
pub(crate) const MAX_ROWS: usize = 20_000;
/// Batches for the batch-means standard error.
pub(crate) const BATCHES: usize = 20;
/// Seconds of history plotted.
pub(crate) const PLOT_SECONDS: f64 = 10.0;
/// Most points per plotted series.
pub(crate) const PLOT_POINTS: usize = 2500;

/// The relative standard error of the RMS and `τ_eff` (module docs) of a run of `duration`
/// seconds whose overall mean square is `ms` and whose batch mean squares are `means`:
/// `se(ms) = sd(means)/√B`, relative RMS error `se(ms) / (2 ms)`, `τ_eff = rel² T`.
pub(crate) fn batch_error(means: &[f64], ms: f64, duration: f64) -> (f64, f64) {
    let nb = means.len() as f64;
    let mbar = means.iter().sum::<f64>() / nb;
    let var = means.iter().map(|m| (m - mbar).powi(2)).sum::<f64>() / (nb - 1.0).max(1.0);
    let se_ms = (var / nb).sqrt();
    let rel = if ms > 0.0 { 0.5 * se_ms / ms } else { 0.0 };
    (rel, rel * rel * duration)
}

/// Standard normal samples by the Box-Muller transform (pairs).
pub struct Normal {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normal {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }
    /// One `N(0, 1)` sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // (0, 1]
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

/// Runs `suspension simulate`.
pub fn run(args: &Args) -> Result<()> {
    let loaded = config::load(&args.config)?;
    let src = loaded.source.clone();
    let sec = &loaded.config.simulate;
    let duration = args.duration.unwrap_or(sec.duration);
    let dt = args.dt.unwrap_or(sec.dt);
    let seed = args.seed.unwrap_or(sec.seed);
    if !(duration.is_finite() && duration > 0.0) {
        bail!("{src}: duration must be > 0 s, got {duration}");
    }
    if !(dt.is_finite() && dt > 0.0 && dt <= duration) {
        bail!("{src}: `simulate.dt` must be > 0 and <= the duration, got {dt}");
    }
    let steps = (duration / dt).round() as usize;
    if steps > 200_000_000 {
        bail!("{src}: {steps} steps (duration/dt) is too many; use a larger dt");
    }
    let problem = Problem::from_config(&loaded)?;
    let name = args.design.clone().unwrap_or_else(|| "nominal".into());
    let theta = match name.as_str() {
        "nominal" | "start" => problem.theta0.clone(),
        "optimal" => {
            let d = problem.optimize("optimal", &problem.theta0, &mut |_| {})?;
            d.outcome
                .map(|o| o.theta)
                .unwrap_or_else(|| problem.theta0.clone())
        }
        other => {
            let (i, ds) = loaded
                .config
                .designs
                .iter()
                .enumerate()
                .find(|(_, d)| d.name == other)
                .ok_or_else(|| {
                    anyhow!(
                        "{src}: --design `{other}`: not `nominal`, `optimal` or a [[designs]] name"
                    )
                })?;
            match &ds.gain {
                Some(rows) => problem.theta_from_gain_rows(rows),
                None => problem.theta_from_named(&problem.theta0, &ds.values),
            }
            .with_context(|| format!("{src}: designs[{i}] ({other})"))?
        }
    };
    let f = problem.structure.as_dyn().gain(&theta)?;
    if args.profile.is_some() {
        return crate::simprofile::run(args, &loaded, &problem, &name, &f);
    }
    let point = &problem.points[0];
    let plant = &point.plant;
    let prediction =
        report(plant, &f).map_err(|e| anyhow!("design `{name}` at {} m/s: {e}", point.speed))?;
    let cl = plant.plant.close_static(&f)?;
    let cpc = &plant.cp + &plant.dp * &f * &plant.plant.c2;
    if (&plant.dp * &f * &plant.plant.d21)
        .iter()
        .any(|&v| v != 0.0)
    {
        bail!("a physical output has a direct feedthrough from the road noise (infinite variance); cannot simulate");
    }
    let n = cl.n_states();
    let disc = discretize(cl.a(), cl.b(), dt).context("discretizing the closed loop")?;
    let p = vehicle_models::closed_loop_gramian(plant, &f).context("stationary covariance")?;
    let lp = psd_factor(&((&p + p.transpose()) * 0.5)).context("stationary covariance")?;
    let road_idx: Vec<(usize, String)> = plant
        .state_names
        .iter()
        .enumerate()
        .filter(|(_, s)| s.starts_with("road "))
        .map(|(i, s)| (i, s.replace(' ', "_")))
        .collect();
    let np = plant.physical.len();
    let mut rng = Normal::new(seed);
    let mut xi = vec![0.0; n];
    xi.iter_mut().for_each(|v| *v = rng.sample());
    let mut x: Vec<f64> = (&lp * DMatrix::from_column_slice(n, 1, &xi))
        .iter()
        .copied()
        .collect();
    let mut xn = vec![0.0; n];
    let mut y = vec![0.0; np];
    let stride = (steps + 1).div_ceil(MAX_ROWS).max(1);
    let batch_len = (steps + 1).div_ceil(BATCHES);
    let mut sumsq = vec![0.0; np];
    let mut batch = vec![vec![0.0; np]; BATCHES];
    let mut batch_n = [0usize; BATCHES];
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
    let mut hist_t = Vec::new();
    let mut hist_road: Vec<Vec<f64>> = vec![Vec::new(); road_idx.len()];
    let mut hist_y: Vec<Vec<f64>> = vec![Vec::new(); plot_idx.len()];
    let mut rows = 0usize;
    let plot_rows = ((PLOT_SECONDS.min(duration) / dt).round() as usize + 1).div_ceil(stride);
    let plot_stride = plot_rows.div_ceil(PLOT_POINTS).max(1);
    for k in 0..=steps {
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for j in 0..n {
                s += cpc[(i, j)] * x[j];
            }
            *yi = s;
            sumsq[i] += s * s;
        }
        let b = (k / batch_len).min(BATCHES - 1);
        for i in 0..np {
            batch[b][i] += y[i] * y[i];
        }
        batch_n[b] += 1;
        if k % stride == 0 {
            let t = k as f64 * dt;
            fields.clear();
            fields.push(format!("{t:.6}"));
            fields.extend(road_idx.iter().map(|(ri, _)| format!("{:.6e}", x[*ri])));
            fields.extend(y.iter().map(|v| format!("{v:.6e}")));
            csv.row(&fields)?;
            rows += 1;
            if t <= PLOT_SECONDS && (rows - 1) % plot_stride == 0 {
                hist_t.push(t);
                for (h, (ri, _)) in hist_road.iter_mut().zip(&road_idx) {
                    h.push(x[*ri]);
                }
                for (h, &i) in hist_y.iter_mut().zip(&plot_idx) {
                    h.push(y[i]);
                }
            }
        }
        if k == steps {
            break;
        }
        xi.iter_mut().for_each(|v| *v = rng.sample());
        disc.step(&x, &xi, &mut xn);
        std::mem::swap(&mut x, &mut xn);
    }
    let samples = steps + 1;
    crate::outdir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    write_atomic(&args.out.join("simulate.csv"), &csv.into_bytes()?)?;
    // Figure: road profiles, seat acceleration(s), deflections.
    let series_of = |label: &str, v: &[f64], kind| Series {
        label: label.to_string(),
        points: hist_t.iter().copied().zip(v.iter().copied()).collect(),
        kind,
    };
    // Dense random histories: solid lines, told apart by colour.
    let kinds = [LineKind::Solid; 4];
    let mut panels = vec![Panel {
        title: format!("Road profiles ({} m/s)", point.speed),
        x_label: "time [s]".into(),
        y_label: "road displacement [m]".into(),
        log_x: false,
        log_y: false,
        series: road_idx
            .iter()
            .zip(&hist_road)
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
    fig.write_svg(&args.out.join("simulate.svg"))?;
    fig.write_png(&args.out.join("simulate.png"))?;
    // The table.
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Simulation of design `{name}` at V = {} m/s: T = {duration} s, dt = {dt} s, {samples} samples, seed {seed}; x0 ~ stationary N(0, P)",
        point.speed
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
    for i in 0..np {
        let ms = sumsq[i] / samples as f64;
        let means: Vec<f64> = (0..BATCHES)
            .filter(|&b| batch_n[b] > 0)
            .map(|b| batch[b][i] / batch_n[b] as f64)
            .collect();
        let (rel_rms, tau) = batch_error(&means, ms, duration);
        let rms = ms.sqrt();
        let pred = prediction.outputs[i].rms;
        let o = &plant.physical[i];
        table.row(vec![
            o.name.clone(),
            o.unit.to_string(),
            format!("{rms:.5e}"),
            format!("{pred:.5e}"),
            format!("{:.4}", rms / pred),
            format!("{:.2}%", 100.0 * rel_rms),
            format!("{tau:.3}"),
        ]);
    }
    out.push_str(&table.render());
    crate::output::print(&out)?;
    eprintln!(
        "simulate: {rows} rows ({}) written to {}",
        sampling_note(stride, samples),
        args.out.display()
    );
    Ok(())
}

/// How `simulate.csv` samples the run: `every sample of 6001`, or `one sample in 4 of 240001`.
pub fn sampling_note(stride: usize, samples: usize) -> String {
    if stride <= 1 {
        format!("every sample of {samples}")
    } else {
        format!("one sample in {stride} of {samples}")
    }
}
