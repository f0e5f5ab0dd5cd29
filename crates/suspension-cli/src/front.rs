//! `suspension front`: the trade-off front between two goals by the ε-constraint method
//! ([`suspension_study::front`], where the method is described).
//!
//! Output: the files of a run ([`SET`]) are one [`ResultSet`], as for the sweep: a complete run
//! replaces `--out`'s set; a run cut short by Ctrl-C or by an error after some points writes its
//! finished points to `OUT/partial/` (`complete: false`) and leaves `OUT` untouched.

use crate::longrun;
use crate::output::{csv_num, Csv, ResultSet};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::progress::Progress;
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;
use suspension_study::config;
use suspension_study::front::{
    self, FrontOverrides, FrontPoint, FrontSpec, Labels, Marked, PointKind, Trace,
};
use suspension_study::Study;

/// Every file a front may write into its folder; `front.json` (the manifest, with `complete`)
/// is committed last.
pub const SET: [&str; 6] = [
    "front.csv",
    "front.json",
    "front.svg",
    "front.png",
    "parameters.svg",
    "parameters.png",
];

/// The subfolder of `--out` that receives the finished points of an interrupted or failed run.
pub const PARTIAL: &str = longrun::PARTIAL;

/// Command-line options of `suspension front` (each overrides its `[front]` field).
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes front.csv, front.json, front.svg/.png (the front with the start design and any\n\
                  [[designs]] marked) and parameters.svg/.png (the parameters along the front) into --out, as\n\
                  one set. Ctrl-C stops the optimization in progress; the finished points go to OUT/partial/\n\
                  (complete: false), OUT is left as it was; exit status 130. A table goes to stdout.\n\
                  Examples:\n  suspension front examples/paper_full_car.toml --out front/\n  \
                  suspension front examples/front_comfort_road_holding.toml --points 9 --range 0.115:0.16"
)]
pub struct Args {
    /// TOML configuration.
    pub config: PathBuf,
    /// Goal 1 (minimized): `cost` or a physical output (default: `front.x`, `cost`).
    #[arg(long, value_name = "GOAL")]
    pub x: Option<String>,
    /// Goal 2 (bounded by ε): physical outputs, `name[*]` for all (default: `front.y`,
    /// `tyre_force[*]`).
    #[arg(long, value_name = "OUTPUTS")]
    pub y: Option<String>,
    /// Goal 2 as a ratio to the static load (the default for tyre forces).
    #[arg(long, overrides_with = "no_ratio")]
    pub ratio: bool,
    /// Goal 2 in SI units.
    #[arg(long, overrides_with = "ratio")]
    pub no_ratio: bool,
    /// Number of points (default: `front.points`, 15).
    #[arg(long, value_name = "N")]
    pub points: Option<usize>,
    /// ε range `LO:HI` in goal 2's units (default: `front.range`, else between the optima).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Output folder (an interrupted or failed run writes its finished points to OUT/partial/
    /// and leaves OUT's files as they were).
    #[arg(long, default_value = "front")]
    pub out: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Also write the JSON to FILE (`-` for standard output, then no table is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Runs `suspension front` (module docs).
pub fn run(args: &Args) -> Result<()> {
    let loaded = crate::input::load_config(&args.config)?;
    let problem = crate::input::open_study(&loaded)?;
    let overrides = FrontOverrides {
        x: args.x.clone(),
        y: args.y.clone(),
        ratio: if args.ratio {
            Some(true)
        } else if args.no_ratio {
            Some(false)
        } else {
            None
        },
        points: args.points,
        range: args.range.clone(),
    };
    let spec = FrontSpec::from_config(&loaded, &problem, &overrides)?;
    let mut bar = Progress::new("front", Some(spec.points as u64), !args.quiet);
    let designs = front::marked(&loaded, &problem, &spec, &mut bar)?;
    let t0 = Instant::now();
    let mut tr = Trace::default();
    let result = front::trace(&problem, &spec, &mut bar, &mut tr);
    bar.finish();
    front::finish(&mut tr);
    let elapsed = t0.elapsed().as_secs_f64();
    let was_interrupted = problem.is_interrupted();
    let complete = result.is_ok() && !was_interrupted && tr.points.len() == tr.planned.len();
    let lab = front::labels(&problem, &spec);
    let finished = longrun::Finished {
        command: "front",
        unit: "points",
        during: "while tracing the front",
        error: result.err(),
        interrupted: was_interrupted,
        done: tr.points.len(),
        complete,
        out: &args.out,
        set: &SET,
        json: args.json.as_deref(),
    };
    let write = |dir: &std::path::Path| -> Result<String> {
        let mut set = ResultSet::new(dir, "front", &SET, "front.json")?;
        let text = write_all(
            &mut set, &problem, &spec, &lab, &tr, &designs, elapsed, complete,
        )?;
        set.commit()?;
        Ok(text)
    };
    let notes = |_: bool| -> Vec<String> {
        let bad: Vec<String> = tr
            .points
            .iter()
            .filter(|p| !p.converged)
            .map(|p| format!("{} at ε = {}", p.termination, config::num(p.epsilon)))
            .collect();
        if bad.is_empty() {
            return Vec::new();
        }
        vec![format!(
            "warning: {} of {} points did not converge ({}): they are the best designs found, \
             marked `*` in the table, `converged = false` in front.csv and with crosses in the figures",
            bad.len(),
            tr.points.len(),
            bad.join("; ")
        )]
    };
    longrun::finish(
        finished,
        &write,
        &|| summary(&problem, &lab, &tr, &designs),
        &|dir| {
            format!(
                "front: {} of {} points in {elapsed:.2} s; files in {}",
                tr.points.len(),
                tr.planned.len(),
                dir.display()
            )
        },
        &notes,
    )
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        vehicle_models::format_sig(v, 5)
    } else {
        "inf".into()
    }
}

/// The table on standard output.
fn summary(problem: &Study, lab: &Labels, tr: &Trace, designs: &[Marked]) -> String {
    use crate::report::{Align, Table};
    let mut cols: Vec<(String, Align, usize)> = vec![
        ("#".into(), Align::Right, 2),
        (format!("ε [{}]", lab.y_unit), Align::Right, 10),
        (format!("{} [{}]", lab.x, lab.x_unit), Align::Right, 10),
        (format!("{} [{}]", lab.y, lab.y_unit), Align::Right, 10),
    ];
    for (n, u) in problem.names.iter().zip(&problem.units).take(8) {
        cols.push((format!("{n} [{u}]"), Align::Right, 10));
    }
    cols.push(("".into(), Align::Left, 0));
    let spec: Vec<(&str, Align, usize)> = cols.iter().map(|c| (c.0.as_str(), c.1, c.2)).collect();
    let mut t = Table::new(&spec);
    for (i, p) in tr.points.iter().enumerate() {
        let mut cells = vec![(i + 1).to_string(), fmt(p.epsilon), fmt(p.x), fmt(p.y)];
        cells.extend(p.values.iter().take(8).map(|v| fmt(*v)));
        let mut flag = Vec::new();
        match p.kind {
            PointKind::XOptimum => flag.push("goal-1 optimum".to_string()),
            PointKind::YOptimum => flag.push("goal-2 optimum".to_string()),
            PointKind::Epsilon => {}
        }
        if !p.converged {
            flag.push(format!("* {}", p.termination));
        }
        if p.dominated {
            flag.push("dominated".into());
        }
        cells.push(flag.join(", "));
        t.row(cells);
    }
    let mut s = t.render();
    if tr.points.iter().any(|p| !p.converged) {
        s.push_str(
            "* not converged: the optimizer stopped before meeting its tolerances; the row is the \
             best design it found\n",
        );
    }
    if !designs.is_empty() {
        let mut d = Table::new(&[
            ("design", Align::Left, 6),
            (&format!("{} [{}]", lab.x, lab.x_unit), Align::Right, 10),
            (&format!("{} [{}]", lab.y, lab.y_unit), Align::Right, 10),
        ]);
        for m in designs {
            d.row(vec![m.name.clone(), fmt(m.x), fmt(m.y)]);
        }
        s.push('\n');
        s.push_str(&d.render());
    }
    s
}

/// Stages the set's files in `set`; returns the JSON text (also for `--json`).
#[allow(clippy::too_many_arguments)]
fn write_all(
    set: &mut ResultSet,
    problem: &Study,
    spec: &FrontSpec,
    lab: &Labels,
    tr: &Trace,
    designs: &[Marked],
    elapsed: f64,
    complete: bool,
) -> Result<String> {
    // CSV.
    let mut header = vec![
        "index".to_string(),
        "kind".into(),
        format!("epsilon [{}]", lab.y_unit),
        format!("x: {} [{}]", lab.x, lab.x_unit),
        format!("y: {} [{}]", lab.y, lab.y_unit),
    ];
    for (n, u) in problem.names.iter().zip(&problem.units) {
        header.push(format!("{n} [{u}]"));
    }
    for h in [
        "slope dx/depsilon".to_string(),
        "active".into(),
        "iterations [-]".into(),
        "evaluations [-]".into(),
        "termination".into(),
        "converged".into(),
        "dominated".into(),
    ] {
        header.push(h);
    }
    let mut csv = Csv::new(&header)?;
    for (i, p) in tr.points.iter().enumerate() {
        let mut v = vec![
            i.to_string(),
            p.kind.name().to_string(),
            csv_num(p.epsilon),
            csv_num(p.x),
            csv_num(p.y),
        ];
        v.extend(p.values.iter().map(|x| csv_num(*x)));
        v.push(csv_num(p.slope));
        v.push(p.active.to_string());
        v.push(p.iterations.to_string());
        v.push(p.evaluations.to_string());
        v.push(p.termination.clone());
        v.push(p.converged.to_string());
        v.push(p.dominated.to_string());
        csv.row(v)?;
    }
    set.write("front.csv", &csv.into_bytes()?)?;
    let doc = front::document(problem, spec, lab, tr, designs, elapsed, complete);
    let mut text = serde_json::to_string_pretty(&doc).context("serializing JSON")?;
    text.push('\n');
    set.write("front.json", text.as_bytes())?;
    if tr.points.len() >= 2 {
        let (f, p) = figures(problem, lab, tr, designs);
        set.write("front.svg", &f.svg()?)?;
        set.write("front.png", &f.png()?)?;
        set.write("parameters.svg", &p.svg()?)?;
        set.write("parameters.png", &p.png()?)?;
    }
    Ok(text)
}

fn not_converged(tr: &Trace, f: &dyn Fn(&FrontPoint) -> Vec<(f64, f64)>) -> Option<Series> {
    let points: Vec<(f64, f64)> = tr
        .points
        .iter()
        .filter(|p| !p.converged)
        .flat_map(f)
        .collect();
    (!points.is_empty()).then(|| Series {
        label: "not converged".into(),
        points,
        kind: LineKind::Markers,
    })
}

/// The front (goal 2 against goal 1, the designs marked) and the parameters along it.
fn figures(problem: &Study, lab: &Labels, tr: &Trace, designs: &[Marked]) -> (Figure, Figure) {
    let on: Vec<&FrontPoint> = tr.points.iter().filter(|p| !p.dominated).collect();
    let mut front_line: Vec<(f64, f64)> = on.iter().map(|p| (p.x, p.y)).collect();
    front_line.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut series = vec![Series {
        label: "front (non-dominated)".into(),
        points: front_line,
        kind: LineKind::Solid,
    }];
    let dom: Vec<(f64, f64)> = tr
        .points
        .iter()
        .filter(|p| p.dominated)
        .map(|p| (p.x, p.y))
        .collect();
    if !dom.is_empty() {
        series.push(Series {
            label: "dominated".into(),
            points: dom,
            kind: LineKind::Markers,
        });
    }
    series.extend(not_converged(tr, &|p| vec![(p.x, p.y)]));
    for d in designs
        .iter()
        .filter(|d| d.x.is_finite() && d.y.is_finite())
    {
        series.push(Series {
            label: d.name.clone(),
            points: vec![(d.x, d.y)],
            kind: LineKind::Markers,
        });
    }
    let front = Figure {
        cols: 1,
        panels: vec![Panel {
            title: "Trade-off front".into(),
            x_label: format!("{} [{}]", lab.x, lab.x_unit),
            y_label: format!("{} [{}]", lab.y, lab.y_unit),
            log_x: false,
            log_y: false,
            series,
        }],
    };
    let mut units: Vec<&str> = Vec::new();
    for u in &problem.units {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    let kinds = [
        LineKind::Solid,
        LineKind::Dashed,
        LineKind::Dotted,
        LineKind::DashDot,
    ];
    let params = Figure {
        cols: units.len().clamp(1, 2),
        panels: units
            .iter()
            .map(|u| {
                let idx: Vec<usize> = (0..problem.names.len())
                    .filter(|&i| problem.units[i] == *u)
                    .collect();
                let what = match *u {
                    "N/m" => "stiffness",
                    "N s/m" => "damping",
                    "kg" => "inertance",
                    _ => "parameter",
                };
                Panel {
                    title: format!("{what} along the front"),
                    x_label: format!("{} [{}]", lab.y, lab.y_unit),
                    y_label: format!("{what} [{u}]"),
                    log_x: false,
                    log_y: false,
                    series: idx
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| Series {
                            label: problem.names[i].clone(),
                            points: tr.points.iter().map(|p| (p.y, p.values[i])).collect(),
                            kind: kinds[k % 4],
                        })
                        .chain(not_converged(tr, &|p| {
                            idx.iter().map(|&i| (p.y, p.values[i])).collect()
                        }))
                        .collect(),
                }
            })
            .collect(),
    };
    (front, params)
}
