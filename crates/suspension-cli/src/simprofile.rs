//! `suspension simulate --profile ROAD.csv`: the closed loop driven by a measured (or
//! synthetic) road profile at the design speed ([`suspension_study::profile_run`], where the
//! road under each contact, the discretization, the warm-up and the metrics are described);
//! this module writes `simulate.csv`, the figure, the JSON and the tables.

use crate::output::{register_input, write_atomic, Csv};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::report::{Align, Table};
use anyhow::{Context, Result};
use nalgebra::DMatrix;
use std::fmt::Write as _;
use std::path::Path;
use suspension_study::config::Loaded;
use suspension_study::profile_run::{self, ProfileOptions};
use suspension_study::Study;
use vehicle_models::OutputKind;

/// Most rows written to `simulate.csv` (samples are decimated beyond it; also on a profile).
pub const MAX_ROWS: usize = 20_000;
/// Seconds of history plotted.
pub const PLOT_SECONDS: f64 = 10.0;
/// Most points per plotted series.
pub const PLOT_POINTS: usize = 2500;

/// Where a profile run writes and what it was asked for.
pub struct Request<'a> {
    /// Output folder.
    pub out: &'a Path,
    /// `--json FILE` (`-`: standard output, no table).
    pub json: Option<&'a Path>,
    /// The run's options.
    pub opts: ProfileOptions,
}

/// Runs `suspension simulate --profile FILE` for design `name` with gain `f`.
pub fn run(
    args: &Request<'_>,
    path: &Path,
    loaded: &Loaded,
    problem: &Study,
    name: &str,
    f: &DMatrix<f64>,
) -> Result<()> {
    register_input(path);
    let prof = suspension_study::road::load_profile(path, &mut crate::input::Stderr)?;
    let r = profile_run::run(loaded, problem, name, f, (prof, path), &args.opts)?;
    // Files.
    crate::outdir::create(args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let (written, stride) = write_csv(args.out, &r)?;
    write_figure(args.out, &r, name)?;
    crate::longrun::table_and_json(&|| tables(&r, name), args.json, &|| {
        profile_run::document(&r)
    })?;
    if args.json == Some(Path::new("-")) {
        return Ok(());
    }
    eprintln!(
        "simulate: {written} rows ({}) written to {}",
        sampling_note(stride, r.samples),
        args.out.display()
    );
    Ok(())
}

/// Writes `simulate.csv` (decimated to at most [`MAX_ROWS`] rows); returns the rows written
/// and the stride.
fn write_csv(dir: &Path, r: &profile_run::ProfileRun) -> Result<(usize, usize)> {
    let (speed, dt, samples) = (r.speed, r.dt, r.samples);
    let (k_w, span, prof) = (r.warmup_steps, r.span, &r.profile);
    let (out, road, physical) = (&r.output, &r.road, &r.outputs);
    let stride = samples.div_ceil(MAX_ROWS).max(1);
    let mut header = vec!["time [s]".to_string(), "distance_front [m]".to_string()];
    header.extend(r.contact_names.iter().map(|c| format!("road[{c}] [m]")));
    header.extend(physical.iter().map(|o| format!("{} [{}]", o.name, o.unit)));
    let mut csv = Csv::new(&header)?;
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    let mut written = 0usize;
    for k in (0..samples).step_by(stride) {
        let t = k as f64 * dt;
        let s = prof.x0 + span + speed * (k + k_w) as f64 * dt;
        fields.clear();
        fields.push(format!("{t:.6}"));
        fields.push(format!("{s:.4}"));
        fields.extend(road.iter().map(|r| format!("{:.6e}", r[k])));
        fields.extend(out.iter().map(|o| format!("{:.6e}", o[k])));
        csv.row(&fields)?;
        written += 1;
    }
    write_atomic(&dir.join("simulate.csv"), &csv.into_bytes()?)?;
    Ok((written, stride))
}

/// Writes the figure `simulate` (.svg, .png): the road, the seat accelerations, the travel
/// against the rattle space and the tyre loads over the first [`PLOT_SECONDS`].
fn write_figure(dir: &Path, r: &profile_run::ProfileRun, name: &str) -> Result<()> {
    let (speed, file, dt, duration, samples) = (r.speed, &r.file, r.dt, r.duration, r.samples);
    let (nc, np) = (r.contact_names.len(), r.outputs.len());
    let (out, road, rattle) = (&r.output, &r.road, &r.rattle);
    let physical = &r.outputs;
    let plot_n = ((PLOT_SECONDS.min(duration) / dt).round() as usize + 1).min(samples);
    let pstride = plot_n.div_ceil(PLOT_POINTS).max(1);
    let series = |label: String, vals: &dyn Fn(usize) -> f64, kind| Series {
        label,
        points: (0..plot_n)
            .step_by(pstride)
            .map(|k| (k as f64 * dt, vals(k)))
            .collect(),
        kind,
    };
    let panel = |title: String, y_label: &str, series: Vec<Series>| Panel {
        title,
        x_label: "time [s]".into(),
        y_label: y_label.into(),
        log_x: false,
        log_y: false,
        series,
    };
    let pick = |want: fn(&OutputKind) -> bool| -> Vec<usize> {
        (0..np).filter(|&i| want(&physical[i].kind)).collect()
    };
    let mut panels = vec![panel(
        format!("Road under each contact ({speed} m/s, {file})"),
        "road displacement [m]",
        (0..nc)
            .map(|j| {
                series(
                    format!("road[{}]", r.contact_names[j]),
                    &|k| road[j][k],
                    LineKind::Solid,
                )
            })
            .collect(),
    )];
    let acc = pick(|k| matches!(k, OutputKind::ComfortAcceleration(_)));
    panels.push(panel(
        format!("Comfort-weighted seat acceleration (design {name})"),
        "acceleration [m/s^2]",
        acc.iter()
            .map(|&i| series(physical[i].name.clone(), &|k| out[i][k], LineKind::Solid))
            .collect(),
    ));
    let defl = pick(|k| matches!(k, OutputKind::Deflection(_)));
    let mut travel_series: Vec<Series> = defl
        .iter()
        .map(|&i| series(physical[i].name.clone(), &|k| out[i][k], LineKind::Solid))
        .collect();
    if let Some(r) = &rattle {
        let mut seen: Vec<f64> = Vec::new();
        for &x in r {
            if !seen.contains(&x) {
                seen.push(x);
                travel_series.push(series(
                    format!("+rattle space {x} m"),
                    &|_| x,
                    LineKind::Dashed,
                ));
                travel_series.push(series(
                    format!("-rattle space {x} m"),
                    &|_| -x,
                    LineKind::Dashed,
                ));
            }
        }
    }
    panels.push(panel(
        format!("Suspension travel (design {name})"),
        "deflection [m]",
        travel_series,
    ));
    let tyre_idx = pick(|k| matches!(k, OutputKind::TyreForce(_)));
    let mut tyre_series: Vec<Series> = tyre_idx
        .iter()
        .map(|&i| {
            let st = match physical[i].kind {
                OutputKind::TyreForce(j) => r.static_loads[j],
                _ => 1.0,
            };
            series(
                format!("{} / static load", physical[i].name),
                &|k| out[i][k] / st,
                LineKind::Solid,
            )
        })
        .collect();
    tyre_series.push(series("lift-off (-1)".into(), &|_| -1.0, LineKind::Dashed));
    panels.push(panel(
        "Dynamic tyre load over static load".into(),
        "F_dyn / F_static [-]",
        tyre_series,
    ));
    let fig = Figure { cols: 1, panels };
    fig.write_svg(&dir.join("simulate.svg"))?;
    fig.write_png(&dir.join("simulate.png"))?;
    Ok(())
}

/// The tables of a profile run: the heading, the RMS against the H2 prediction, then
/// [`metric_tables`].
fn tables(r: &profile_run::ProfileRun, name: &str) -> String {
    let (speed, file, dt, warmup, duration, samples) =
        (r.speed, &r.file, r.dt, r.warmup, r.duration, r.samples);
    let prof = &r.profile;
    let (physical, rms_rows, model) = (&r.outputs, &r.rms, r.road_model);
    let mut text = String::new();
    let _ = writeln!(
        text,
        "Simulation of design `{name}` on {file} at V = {speed} m/s: T = {duration:.3} s after a {:.3} s warm-up, dt = {dt} s, {samples} samples; {} track{}{}; first-order hold",
        warmup,
        prof.tracks.len(),
        if prof.tracks.len() == 1 { "" } else { "s" },
        if prof.tracks.len() == 1 { " (both sides the same)" } else { "" },
    );
    let _ = writeln!(
        text,
        "H2 RMS: the configured road ({} tracks)",
        if model.is_independent() {
            "independent"
        } else {
            "correlated"
        }
    );
    let mut t = Table::new(&[
        ("output", Align::Left, 28),
        ("unit", Align::Right, 6),
        ("sample RMS", Align::Right, 13),
        ("H2 RMS", Align::Right, 13),
        ("ratio", Align::Right, 8),
        ("rel. s.e.", Align::Right, 10),
        ("tau_eff s", Align::Right, 9),
    ]);
    for (o, &(rms, h2, rel, tau)) in physical.iter().zip(rms_rows.iter()) {
        t.row(vec![
            o.name.clone(),
            o.unit.to_string(),
            format!("{rms:.5e}"),
            format!("{h2:.5e}"),
            format!("{:.4}", rms / h2),
            format!("{:.2}%", 100.0 * rel),
            format!("{tau:.3}"),
        ]);
    }
    text.push_str(&t.render());
    metric_tables(r, &mut text);
    text
}

/// Appends the comfort (VDV, crest factor), travel and tyre lift-off tables to `text`.
fn metric_tables(r: &profile_run::ProfileRun, text: &mut String) {
    let (comfort, travel, tyres) = (&r.comfort, &r.travel, &r.tyres);
    let mut t = Table::new(&[
        ("comfort point", Align::Left, 28),
        ("RMS m/s^2", Align::Right, 11),
        ("VDV m/s^1.75", Align::Right, 13),
        ("crest", Align::Right, 7),
        ("peak m/s^2", Align::Right, 11),
    ]);
    for c in comfort {
        t.row(vec![
            c.name.clone(),
            format!("{:.4}", c.rms),
            format!("{:.4}", c.vdv),
            c.crest.map_or_else(|| "-".into(), |x| format!("{x:.2}")),
            format!("{:.4}", c.peak),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
    let mut t = Table::new(&[
        ("suspension", Align::Left, 12),
        ("axle", Align::Right, 5),
        ("max |travel| m", Align::Right, 15),
        ("rattle space m", Align::Right, 15),
        ("margin m", Align::Right, 10),
    ]);
    for tr in travel {
        t.row(vec![
            tr.name.clone(),
            tr.axle.to_string(),
            format!("{:.5}", tr.max),
            tr.rattle.map_or_else(|| "-".into(), |r| format!("{r}")),
            tr.rattle
                .map_or_else(|| "-".into(), |r| format!("{:.5}", r - tr.max)),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
    let mut t = Table::new(&[
        ("tyre", Align::Left, 12),
        ("static load N", Align::Right, 14),
        ("lift-off", Align::Right, 9),
        ("min F_dyn/F_static", Align::Right, 19),
    ]);
    for ty in tyres {
        t.row(vec![
            ty.name.clone(),
            format!("{:.1}", ty.static_load),
            format!("{:.3}%", 100.0 * ty.lift_off),
            format!("{:.4}", ty.min_ratio),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
}

/// How `simulate.csv` samples the run: `every sample of 6001`, or `one sample in 4 of 240001`.
pub fn sampling_note(stride: usize, samples: usize) -> String {
    if stride <= 1 {
        format!("every sample of {samples}")
    } else {
        format!("one sample in {stride} of {samples}")
    }
}
