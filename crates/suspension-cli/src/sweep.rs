//! `suspension sweep`: Figures 4-7 of the paper (section 4.1), the optimal design, the nominal
//! design and a design fixed at one speed's optimum, across vehicle speeds.
//!
//! For each speed `V` the plant is rebuilt at `V` (road filter eq. 12 and wheelbase delay
//! change with `V`; the roughness stays the config's), the structure is optimized warm-started
//! from the previous speed's optimum, and the nominal design (the config's start point) and the
//! fixed design (optimum at `sweep.fixed_at`, computed first) are evaluated there.
//!
//! Parallelism: the speed list is split into as many contiguous chunks as threads; each chunk
//! runs sequentially with warm starts inside it, its first speed starting from the fixed
//! design. Plants are built per speed and dropped once the speed's row is computed.
//!
//! Output: the files of a run ([`SET`]) are one [`ResultSet`], staged and committed to
//! `--out` as a whole, so the folder always holds one consistent set. A complete run replaces
//! the earlier set (and removes a superseded `partial/` set); a run cut short by Ctrl-C
//! ([`crate::interrupt`]) or by an error after some speeds writes its finished speeds as a set
//! of its own in `OUT/partial/` (`complete: false`) and leaves `OUT`'s set untouched; a run
//! with no finished speed writes nothing.

use crate::longrun;
use crate::output::{csv_num, Csv, ResultSet};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::progress::Progress;
use anyhow::{Context, Result};
use std::path::PathBuf;
use suspension_study::sweep::{self, Meta, Row, Sweep, SweepSpec, DESIGNS};

/// Every file a sweep may write into its folder; `sweep.json` (the manifest, with `complete`)
/// is committed last.
pub const SET: [&str; 10] = [
    "sweep.csv",
    "sweep.json",
    "fig4.svg",
    "fig4.png",
    "fig5.svg",
    "fig5.png",
    "fig6.svg",
    "fig6.png",
    "fig7.svg",
    "fig7.png",
];

/// The subfolder of `--out` that receives the finished speeds of an interrupted or failed run.
pub const PARTIAL: &str = longrun::PARTIAL;

/// Command-line options of `suspension sweep`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes sweep.csv, sweep.json and fig4..fig7 (.svg, .png) into --out, as one set (the earlier\n\
                  run's files are replaced together). Ctrl-C stops the optimizations in progress; the finished\n\
                  speeds go to OUT/partial/ (complete: false), OUT is left as it was; exit status 130.\n\
                  A summary table (speed, optimal parameters, H2 of the three designs) goes to stdout.\n\
                  Example:\n  suspension sweep examples/paper_full_car.toml --speeds 5:40:1 --out sweep/"
)]
pub struct Args {
    /// TOML configuration.
    pub config: PathBuf,
    /// Speeds in m/s: `start:stop:step` or a list `10,20,30` (default: `sweep.speeds`).
    #[arg(long, allow_hyphen_values = true)]
    pub speeds: Option<String>,
    /// Speed whose optimum is the fixed design, m/s (default: `sweep.fixed_at`, 30).
    #[arg(long, value_name = "SPEED")]
    pub fixed_at: Option<f64>,
    /// Output folder (an interrupted or failed run writes its finished speeds to OUT/partial/
    /// and leaves OUT's files as they were).
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// No progress on stderr (a live bar on a terminal, else a plain line every 5 s after the
    /// first second).
    #[arg(long)]
    pub quiet: bool,
    /// Also write the JSON to FILE (`-` for standard output, then no table is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Worker threads (default: all cores); the speeds are split in contiguous chunks.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// Runs the sweep and writes the files (module docs). Ctrl-C ([`crate::interrupt::global`],
/// the handler is the binary's) ends the optimizations in progress at once and starts no
/// further speed; the finished speeds are written to `OUT/partial/`.
pub fn run(args: &Args) -> Result<()> {
    let loaded = crate::input::load_config(&args.config)?;
    let spec =
        SweepSpec::from_config(&loaded, args.speeds.as_deref(), args.fixed_at, args.threads)?;
    let study = crate::input::open_study(&loaded)?;
    let mut bar = Progress::new("sweep", Some(spec.speeds.len() as u64), !args.quiet);
    let sweep = sweep::run(study, &spec, &mut bar);
    bar.finish();
    let sweep = sweep?;
    let mut sweep = sweep;
    let complete = sweep.complete();
    let finished = longrun::Finished {
        command: "sweep",
        unit: "speeds",
        during: "during the sweep",
        error: sweep.error.take(),
        interrupted: sweep.interrupted,
        done: sweep.rows.len(),
        complete,
        out: &args.out,
        set: &SET,
        json: args.json.as_deref(),
    };
    let write = |dir: &std::path::Path| -> Result<String> {
        let mut set = ResultSet::new(dir, "sweep", &SET, "sweep.json")?;
        let text = write_all(&mut set, &sweep)?;
        set.commit()?;
        Ok(text)
    };
    longrun::finish(
        finished,
        &write,
        &|| summary(&sweep.meta, &sweep.rows),
        &|dir| {
            format!(
                "sweep: {} of {} speeds in {:.2} s on {} thread(s); files in {}",
                sweep.rows.len(),
                sweep.speeds.len(),
                sweep.elapsed,
                sweep.threads,
                dir.display()
            )
        },
        &|table_printed| {
            non_converged_note(&sweep.rows, table_printed)
                .into_iter()
                .collect()
        },
    )
}

/// The stderr summary of the speeds whose optimization did not converge (`None` when all did):
/// `17 of 36 speeds did not converge (LineSearchFailed at 5, 7, 8 m/s); ...`, grouped by the
/// termination's name. The table is named only when it was printed (`--json -` prints none).
fn non_converged_note(rows: &[Row], table_printed: bool) -> Option<String> {
    let bad: Vec<&Row> = rows.iter().filter(|r| !r.converged).collect();
    if bad.is_empty() {
        return None;
    }
    let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
    for r in &bad {
        let v = vehicle_models::format_sig(r.speed, 6);
        match groups.iter_mut().find(|g| g.0 == r.termination) {
            Some(g) => g.1.push(v),
            None => groups.push((&r.termination, vec![v])),
        }
    }
    let list: Vec<String> = groups
        .iter()
        .map(|(t, v)| format!("{t} at {} m/s", v.join(", ")))
        .collect();
    let table = if table_printed {
        "marked `*` in the table, "
    } else {
        "`\"converged\": false` in the JSON, "
    };
    Some(format!(
        "warning: {} of {} speeds did not converge ({}): the optimizer stopped before meeting the \
         gradient tolerance; their rows are the best points found, {table}\
         `optimal_converged = false` in sweep.csv and with crosses in the figures",
        bad.len(),
        rows.len(),
        list.join("; ")
    ))
}

/// The table printed on standard output: speed, the optimal parameters (at most 8), the H2
/// norm of the three designs, and a `*` (with a legend) on speeds that did not converge.
fn summary(meta: &Meta, rows: &[Row]) -> String {
    use crate::report::{Align, Table};
    use vehicle_models::format_sig;
    let mut cols: Vec<(String, Align, usize)> = vec![("V [m/s]".into(), Align::Right, 8)];
    for (n, u) in meta.names.iter().zip(&meta.units).take(8) {
        cols.push((format!("{n} [{u}]"), Align::Right, 14));
    }
    for h in ["H2 opt", "H2 nom", "H2 fixed"] {
        cols.push((h.into(), Align::Right, 10));
    }
    cols.push(("".into(), Align::Left, 0));
    let spec: Vec<(&str, Align, usize)> = cols.iter().map(|c| (c.0.as_str(), c.1, c.2)).collect();
    let mut t = Table::new(&spec);
    let h2 = |v: f64| {
        if v.is_finite() {
            format!("{v:.4}")
        } else {
            "inf".into()
        }
    };
    for r in rows {
        let mut cells = vec![format!("{:.2}", r.speed)];
        for v in r.optimal_values.iter().take(8) {
            // Significant digits, so that a spring near zero is not printed as 0.0.
            cells.push(if v.abs() >= 1.0 || *v == 0.0 {
                format!("{v:.1}")
            } else {
                format_sig(*v, 3)
            });
        }
        cells.push(h2(r.optimal.rows[0]));
        cells.push(h2(r.nominal.rows[0]));
        cells.push(h2(r.fixed.rows[0]));
        cells.push(if r.converged {
            String::new()
        } else {
            format!("* {}", r.termination)
        });
        t.row(cells);
    }
    let mut s = t.render();
    let n_bad = rows.iter().filter(|r| !r.converged).count();
    if n_bad > 0 {
        s.push_str(&format!(
            "* not converged ({n_bad} of {} speeds): the optimizer stopped before meeting the gradient \
             tolerance; the row is the best point it found\n",
            rows.len()
        ));
    }
    let unstable: Vec<String> = rows
        .iter()
        .flat_map(|r| {
            [
                ("nominal", &r.nominal),
                ("fixed", &r.fixed),
                ("optimal", &r.optimal),
            ]
            .into_iter()
            .filter_map(move |(d, p)| {
                p.reason
                    .as_ref()
                    .map(|w| format!("{d} at {} m/s: {w}", format_sig(r.speed, 6)))
            })
        })
        .collect();
    for u in &unstable {
        s.push_str(&format!("inf: {u}\n"));
    }
    s
}

/// Stages the set's files in `set`; returns the JSON text (also for `--json`).
fn write_all(set: &mut ResultSet, sweep: &Sweep) -> Result<String> {
    let (meta, rows, fixed_at, all_speeds) =
        (&sweep.meta, &sweep.rows, sweep.fixed_at, &sweep.speeds);
    // CSV.
    let mut header = vec!["speed [m/s]".to_string()];
    for (n, u) in meta.names.iter().zip(&meta.units) {
        header.push(format!("optimal_{n} [{u}]"));
    }
    for d in DESIGNS {
        for (k, u) in meta.keys.iter().zip(&meta.row_units) {
            header.push(format!("{d}_{k} [{u}]"));
        }
    }
    header.push("optimal_iterations [-]".into());
    header.push("optimal_termination".into());
    header.push("optimal_converged".into());
    header.push("status".into());
    let mut csv = Csv::new(&header)?;
    for r in rows {
        let mut v: Vec<String> = vec![csv_num(r.speed)];
        for x in r
            .optimal_values
            .iter()
            .chain(&r.optimal.rows)
            .chain(&r.nominal.rows)
            .chain(&r.fixed.rows)
        {
            v.push(csv_num(*x));
        }
        v.push(csv_num(r.iterations as f64));
        v.push(r.termination.clone());
        v.push(r.converged.to_string());
        // `ok`, or why fields of this row are empty (a design not stable at this speed).
        let reasons: Vec<String> = DESIGNS
            .iter()
            .zip([&r.optimal, &r.nominal, &r.fixed])
            .filter_map(|(d, p)| p.reason.as_ref().map(|w| format!("{d}: {w}")))
            .collect();
        v.push(if reasons.is_empty() {
            "ok".into()
        } else {
            reasons.join("; ")
        });
        csv.row(v)?;
    }
    set.write("sweep.csv", &csv.into_bytes()?)?;
    let doc = sweep::document(sweep);
    let mut text = serde_json::to_string_pretty(&doc).context("serializing JSON")?;
    text.push('\n');
    set.write("sweep.json", text.as_bytes())?;
    // Figures.
    if rows.len() >= 2 {
        for (name, fig) in figures(meta, rows, fixed_at, all_speeds) {
            set.write(&format!("{name}.svg"), &fig.svg()?)?;
            set.write(&format!("{name}.png"), &fig.png()?)?;
        }
    }
    Ok(text)
}

fn line_kind(i: usize) -> LineKind {
    [
        LineKind::Solid,
        LineKind::Dashed,
        LineKind::Dotted,
        LineKind::DashDot,
    ][i % 4]
}

/// Crosses on the points of the speeds whose optimization did not converge (`None` when all
/// did), `y` from `f`.
fn not_converged_series(rows: &[Row], f: &dyn Fn(&Row) -> Vec<f64>) -> Option<Series> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| !r.converged)
        .flat_map(|r| f(r).into_iter().map(move |y| (r.speed, y)))
        .collect();
    (!points.is_empty()).then(|| Series {
        label: "not converged".into(),
        points,
        kind: LineKind::Markers,
    })
}

/// The points `(speed, f(row))` of a curve, with a break (a `NaN` point) wherever requested
/// speeds between two finished rows are missing (a partial sweep's figure never joins two
/// finished chunks with a line).
fn line(rows: &[Row], all: &[f64], f: &dyn Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        if let Some(prev) = i.checked_sub(1).map(|j| rows[j].speed) {
            if all.iter().any(|&v| v > prev && v < r.speed) {
                out.push((f64::NAN, f64::NAN));
            }
        }
        out.push((r.speed, f(r)));
    }
    out
}

fn design_series(meta: &Meta, rows: &[Row], col: usize, fixed_at: f64, all: &[f64]) -> Vec<Series> {
    let _ = meta;
    let get = |f: &dyn Fn(&Row) -> f64| line(rows, all, f);
    let mut v = vec![
        Series {
            label: "optimal".into(),
            points: get(&|r| r.optimal.rows[col]),
            kind: LineKind::Solid,
        },
        Series {
            label: "nominal".into(),
            points: get(&|r| r.nominal.rows[col]),
            kind: LineKind::Dotted,
        },
        Series {
            label: format!("optimized for {fixed_at} m/s"),
            points: get(&|r| r.fixed.rows[col]),
            kind: LineKind::DashDot,
        },
    ];
    v.extend(not_converged_series(rows, &|r| vec![r.optimal.rows[col]]));
    v
}

fn row_panel(meta: &Meta, rows: &[Row], col: usize, fixed_at: f64, all: &[f64]) -> Panel {
    Panel {
        title: meta.labels[col].clone(),
        x_label: "vehicle speed [m/s]".into(),
        y_label: format!("{} [{}]", meta.keys[col], meta.row_units[col]),
        log_x: false,
        log_y: false,
        series: design_series(meta, rows, col, fixed_at, all),
    }
}

fn figures(meta: &Meta, rows: &[Row], fixed_at: f64, all: &[f64]) -> Vec<(&'static str, Figure)> {
    // Figure 4: optimal parameters, one panel per unit (stiffness, damping, other).
    let mut units: Vec<&str> = Vec::new();
    for u in &meta.units {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    let fig4 = Figure {
        cols: units.len().min(2),
        panels: units
            .iter()
            .map(|u| {
                let idx: Vec<usize> = (0..meta.names.len())
                    .filter(|&i| meta.units[i] == *u)
                    .collect();
                let what = match *u {
                    "N/m" => "stiffness",
                    "N s/m" => "damping",
                    "kg" => "inertance",
                    _ => "parameter",
                };
                Panel {
                    title: format!("Optimal {what} vs speed"),
                    x_label: "vehicle speed [m/s]".into(),
                    y_label: format!("{what} [{u}]"),
                    log_x: false,
                    log_y: false,
                    series: idx
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| Series {
                            label: meta.names[i].clone(),
                            points: line(rows, all, &|r| r.optimal_values[i]),
                            kind: line_kind(k),
                        })
                        .chain(not_converged_series(rows, &|r| {
                            idx.iter().map(|&i| r.optimal_values[i]).collect()
                        }))
                        .collect(),
                }
            })
            .collect(),
    };
    let fig5 = Figure {
        cols: 1,
        panels: vec![row_panel(meta, rows, 0, fixed_at, all)],
    };
    let pick = |pred: &dyn Fn(&str) -> bool| -> Vec<Panel> {
        (0..meta.keys.len())
            .filter(|&c| pred(&meta.keys[c]))
            .map(|c| row_panel(meta, rows, c, fixed_at, all))
            .collect()
    };
    let fig6 = Figure {
        cols: 2,
        panels: pick(&|k| {
            k.starts_with("seat_acceleration")
                || k.starts_with("comfort[")
                || k == "heave"
                || k == "pitch"
                || k == "roll"
        }),
    };
    let fig7 = Figure {
        cols: 2,
        panels: pick(&|k| k.starts_with("travel") || k.starts_with("contact_force")),
    };
    vec![
        ("fig4", fig4),
        ("fig5", fig5),
        ("fig6", fig6),
        ("fig7", fig7),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(speed: f64) -> Row {
        let loaded = suspension_study::config::parse("", "<test>").unwrap();
        let study = suspension_study::Study::from_config(&loaded).unwrap();
        let design = study.evaluate("nominal", &study.theta0).unwrap();
        let p = || suspension_study::sweep::Perf {
            rows: vec![speed],
            reason: None,
        };
        Row {
            speed,
            optimal_values: Vec::new(),
            iterations: 0,
            evaluations: 0,
            termination: String::new(),
            converged: true,
            constraints: Vec::new(),
            optimal: p(),
            nominal: p(),
            fixed: p(),
            design,
        }
    }

    /// A partial sweep's curve breaks where requested speeds are missing (two finished chunks
    /// are never joined by a line), and only there.
    #[test]
    fn a_partial_sweep_breaks_its_curves_at_missing_speeds() {
        let all: Vec<f64> = (5..=10).map(f64::from).collect();
        let rows: Vec<Row> = [5.0, 6.0, 9.0, 10.0].into_iter().map(row).collect();
        let pts = line(&rows, &all, &|r| r.optimal.rows[0]);
        let xs: Vec<String> = pts.iter().map(|p| format!("{}", p.0)).collect();
        assert_eq!(xs, ["5", "6", "NaN", "9", "10"]);
        let complete: Vec<Row> = all.iter().copied().map(row).collect();
        assert!(line(&complete, &all, &|r| r.speed)
            .iter()
            .all(|p| p.0.is_finite()));
    }
}
