//! `suspension bounds`: the ladder passive → skyhook → structured active → full-order output
//! feedback → full-state H2 on one plant and one cost, and the control-effort front
//! ([`suspension_study::bounds`], where the method and the orderings are described).
//!
//! Output: the ladder table on standard output; `ladder.csv`, `front.csv`, `front.svg`,
//! `front.png` and `bounds.json` (the manifest) into `--out` as one [`ResultSet`].

use crate::output::{csv_num, Csv, ResultSet};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::progress::Progress;
use crate::report::fmt_num;
use anyhow::{bail, Result};
use std::fmt::Write;
use std::path::PathBuf;
use suspension_study::bounds::{self, BoundsOverrides, BoundsRun, FrontPoint};

/// Every file of a bounds run; `bounds.json` is committed last.
pub const SET: [&str; 5] = [
    "ladder.csv",
    "front.csv",
    "front.svg",
    "front.png",
    "bounds.json",
];

/// Command-line options of `suspension bounds` (each overrides its `[bounds]` field).
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Prints the ladder (cost J with the effort term, H2 norm, performance without the effort,\n\
                  RMS actuator force, the Table 3 rows) and writes ladder.csv, front.csv, front.svg/.png and\n\
                  bounds.json into --out. Ctrl-C ends the optimization in progress and the run.\n\
                  Examples:\n  suspension bounds examples/paper_full_car.toml\n  \
                  suspension bounds examples/paper_full_car.toml --effort-weight 3e-3 --front none"
)]
pub struct Args {
    /// TOML configuration (one operating point).
    pub config: PathBuf,
    /// Control-effort weight ρ in 1/N on every channel's force (default: `bounds.effort_weight`,
    /// else `cost.weights.actuator_force`, else 1e-3). Must be positive.
    #[arg(long, value_name = "RHO")]
    pub effort_weight: Option<f64>,
    /// Effort weights of the front, comma separated, or `none` (default: `bounds.front`, else
    /// 1e-2,5e-3,2e-3,1e-3,5e-4,2e-4,1e-4).
    #[arg(long, value_name = "RHO,RHO,..|none")]
    pub front: Option<String>,
    /// Leave out the skyhook rung.
    #[arg(long)]
    pub no_skyhook: bool,
    /// Output folder.
    #[arg(long, default_value = "bounds")]
    pub out: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Also write the JSON to FILE (`-` for standard output, then no table is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// `--front`: `none` or comma-separated positive numbers.
pub fn parse_front(text: &str) -> Result<Vec<f64>> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("none") || t.is_empty() {
        return Ok(Vec::new());
    }
    t.split(',')
        .enumerate()
        .map(|(i, s)| match s.trim().parse::<f64>() {
            Ok(v) => Ok(v),
            Err(_) => bail!(
                "--front: entry {} `{}` is not a number (give effort weights in 1/N separated by \
                 commas, or `none`)",
                i + 1,
                s.trim()
            ),
        })
        .collect()
}

/// Runs `suspension bounds` (module docs).
pub fn run(args: &Args) -> Result<()> {
    let loaded = crate::input::load_config(&args.config)?;
    let overrides = BoundsOverrides {
        effort_weight: args.effort_weight,
        front: args.front.as_deref().map(parse_front).transpose()?,
        skyhook: args.no_skyhook.then_some(false),
    };
    for n in &loaded.notices {
        eprintln!("{n}");
    }
    let mut bar = Progress::new("bounds", None, !args.quiet);
    let interrupt = crate::interrupt::global();
    let result = bounds::run(
        &loaded,
        &overrides,
        Some(&interrupt),
        &mut suspension_study::observer::Labelled {
            inner: &mut bar,
            what: "",
        },
    );
    bar.finish();
    let run = result?;
    if run.ladder.spec.effort_weight_source == "default" {
        eprintln!(
            "note: no control-effort weight in the config: ρ = {} 1/N on every channel's force \
             (set `[bounds] effort_weight` or --effort-weight)",
            fmt_num(run.ladder.spec.effort_weight)
        );
    }
    let doc = bounds::to_json(&run);
    let mut set = ResultSet::new(&args.out, "bounds", &SET, "bounds.json")?;
    write_files(&mut set, &run, &doc)?;
    set.commit()?;
    let to_stdout = args.json.as_ref().is_some_and(|p| p.as_os_str() == "-");
    if !to_stdout {
        crate::output::print(&render(&run))?;
    }
    if let Some(p) = &args.json {
        let mut text = serde_json::to_string_pretty(&doc)?;
        text.push('\n');
        crate::output::write_atomic(p, text.as_bytes())?;
    }
    Ok(())
}

fn write_files(set: &mut ResultSet, run: &BoundsRun, doc: &serde_json::Value) -> Result<()> {
    let (header, rows) = bounds::ladder_table(&run.ladder);
    let mut t = Csv::new(&header)?;
    for (key, v) in &rows {
        t.row(std::iter::once(key.clone()).chain(v.iter().map(|x| csv_num(*x))))?;
    }
    set.write("ladder.csv", &t.into_bytes()?)?;
    let (header, rows) = bounds::front_table(&run.front);
    let mut t = Csv::new(&header)?;
    for r in &rows {
        t.row(r.iter().map(|x| csv_num(*x)))?;
    }
    set.write("front.csv", &t.into_bytes()?)?;
    let fig = figure(&run.front);
    set.write("front.svg", &fig.svg()?)?;
    set.write("front.png", &fig.png()?)?;
    let mut text = serde_json::to_string_pretty(doc)?;
    text.push('\n');
    set.write("bounds.json", text.as_bytes())?;
    Ok(())
}

/// Performance against RMS force along the front, structured and full-state.
pub fn figure(front: &[FrontPoint]) -> Figure {
    let line = |f: &dyn Fn(&FrontPoint) -> (f64, f64)| front.iter().map(f).collect::<Vec<_>>();
    Figure {
        cols: 1,
        panels: vec![Panel {
            title: "Control-effort front (ρ varies)".into(),
            x_label: "RMS actuator force over the channels [N]".into(),
            y_label: "H2 norm without the effort term [-]".into(),
            log_x: false,
            log_y: false,
            series: vec![
                Series {
                    label: "structured active (static output feedback)".into(),
                    points: line(&|p| (p.structured_force_rms, p.structured_h2)),
                    kind: LineKind::Solid,
                },
                Series {
                    label: "full-state H2 (LQR)".into(),
                    points: line(&|p| (p.full_state_force_rms, p.full_state_h2)),
                    kind: LineKind::Dashed,
                },
            ],
        }],
    }
}

/// The text report: the ladder, the orderings, the gap closed and the front.
pub fn render(run: &BoundsRun) -> String {
    let l = &run.ladder;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Active limits at V = {} m/s, control-effort weight ρ = {} 1/N on each channel's force ({})",
        fmt_num(l.speed),
        fmt_num(l.spec.effort_weight),
        l.spec.effort_weight_source
    );
    let _ = writeln!(
        s,
        "J includes ρ²·Σ RMS(u)²; \"perf.\" is √(J − ρ²·Σ RMS(u)²), the config's own weighted outputs."
    );
    let _ = writeln!(s);
    let keys: Vec<(String, String, String)> = l
        .rungs
        .first()
        .map(|r| {
            r.report
                .rows
                .iter()
                .filter(|row| row.key != "h2_norm")
                .map(|row| (row.key.clone(), row.label.clone(), row.unit.to_string()))
                .collect()
        })
        .unwrap_or_default();
    let _ = write!(s, "{:<38}", "");
    for r in &l.rungs {
        let _ = write!(s, " {:>12}", r.kind.key());
    }
    let _ = writeln!(s);
    let mut line = |label: &str, unit: &str, f: &dyn Fn(&bounds::Rung) -> f64| {
        let _ = write!(s, "{:<27} {:<10}", label, unit);
        for r in &l.rungs {
            let _ = write!(s, " {:>12}", fmt_num(f(r)));
        }
        let _ = writeln!(s);
    };
    line("J (with effort)", "-", &|r| r.report.cost);
    line("H2 norm", "-", &|r| r.report.h2_norm);
    line("perf. (without effort)", "-", &|r| r.performance_h2);
    line("RMS force, channel mean", "N", &|r| {
        (r.force_rms.iter().map(|f| f * f).sum::<f64>() / r.force_rms.len().max(1) as f64).sqrt()
    });
    for (key, label, unit) in &keys {
        let short: String = label.chars().take(27).collect();
        line(&short, unit, &|r| r.report.row(key).unwrap_or(f64::NAN));
    }
    let _ = writeln!(s);
    for r in &l.rungs {
        let how = match (&r.design, &r.controller) {
            (Some(d), _) => match &d.outcome {
                Some(o) => format!(
                    "{}, {} iterations{}",
                    r.termination,
                    o.iterations,
                    if r.converged { "" } else { " (NOT converged)" }
                ),
                None => r.termination.clone(),
            },
            (None, Some(k)) => format!(
                "controller of order {}; J with the measurement noise {}",
                k.n_states(),
                r.synthesis_cost.map_or("-".into(), fmt_num)
            ),
            (None, None) => "Riccati (state feedback on every state)".into(),
        };
        let _ = writeln!(s, "{:<12} {}: {how}", r.kind.key(), r.kind.label());
    }
    let _ = writeln!(s);
    for o in &l.orderings {
        let _ = writeln!(
            s,
            "{} {:<40} {} <= {}",
            if o.holds { "ok  " } else { "FAIL" },
            o.statement,
            fmt_num(o.lhs),
            fmt_num(o.rhs)
        );
    }
    let _ = writeln!(
        s,
        "The structured active design closes {:.1} % of the gap in J between the passive optimum and the full-state bound.",
        100.0 * l.gap_closed
    );
    if !run.front.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Control-effort front: {:>10} | {:>12} {:>12} | {:>12} {:>12}",
            "ρ [1/N]", "structured", "force [N]", "full-state", "force [N]"
        );
        for p in &run.front {
            let _ = writeln!(
                s,
                "                      {:>10} | {:>12} {:>12} | {:>12} {:>12}{}",
                fmt_num(p.effort_weight),
                fmt_num(p.structured_h2),
                fmt_num(p.structured_force_rms),
                fmt_num(p.full_state_h2),
                fmt_num(p.full_state_force_rms),
                if p.structured_converged { "" } else { "  *" }
            );
        }
    }
    s
}
