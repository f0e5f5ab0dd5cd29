//! `suspension optimize|evaluate NETWORK.toml`: the presentation of network studies
//! ([`suspension_study::network`]): the parameter table, every output's RMS, and the JSON
//! document.

use crate::report::{fmt_num, not_converged_note, termination_name, Align, Table};
use anyhow::Result;
use std::fmt::Write;
use std::path::Path;
use suspension_study::network::{NetworkDesign, NetworkStudy};

/// The network study of an input already read (`source`, `text`), stopped by Ctrl-C.
pub fn open(source: &str, text: &str) -> Result<NetworkStudy> {
    let mut study = NetworkStudy::parse(text, source)?;
    study.set_interrupt(crate::interrupt::global());
    for n in &study.notices {
        eprintln!("{n}");
    }
    Ok(study)
}

/// The text table of a design (`start`: the start values, shown beside an optimum).
pub fn design_table(study: &NetworkStudy, d: &NetworkDesign, start: Option<&[f64]>) -> String {
    let mut s = String::new();
    let title = study.network.name().unwrap_or("network");
    let _ = writeln!(
        s,
        "Network: {title} ({} states)",
        study.plant.plant.n_states()
    );
    let _ = writeln!(s, "Design: {}", d.name);
    if let Some(o) = &d.outcome {
        let g = o.gradient.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let _ = writeln!(
            s,
            "Optimizer: {} after {} iterations, {} evaluations, max |dJ/dθ| = {g:.3e}",
            termination_name(&o.termination),
            o.iterations,
            o.evaluations,
        );
        if let Some(note) = not_converged_note(&o.termination) {
            let _ = writeln!(s, "{note}");
        }
    }
    if let Some(c) = &d.constrained {
        let _ = writeln!(s, "Constrained optimization: {c:?}");
    }
    if !d.stability.is_stable() {
        let _ = writeln!(
            s,
            "warning: the closed loop is not stable (spectral abscissa {} 1/s): every RMS is infinite",
            fmt_num(d.stability.abscissa)
        );
    }
    let _ = writeln!(s);
    let mut cols = vec![("parameter", Align::Left, 12)];
    if start.is_some() {
        cols.push(("start", Align::Right, 12));
    }
    cols.extend([("value", Align::Right, 12), ("dJ/dp", Align::Right, 11)]);
    let reference = study.reference.as_ref().filter(|_| d.outcome.is_some());
    if reference.is_some() {
        cols.extend([("reference", Align::Right, 12), ("Δ", Align::Right, 9)]);
    }
    cols.push(("unit", Align::Left, 0));
    let mut t = Table::new(&cols);
    for (i, n) in d.names.iter().enumerate() {
        let mut row = vec![n.clone()];
        if let Some(st) = start {
            row.push(fmt_num(st[i]));
        }
        row.push(fmt_num(d.values[i]));
        row.push(
            d.gradient
                .as_ref()
                .map_or("-".into(), |g| format!("{:.3e}", g[i])),
        );
        if let Some((_, values)) = reference {
            match values[i] {
                Some(r) => {
                    row.push(fmt_num(r));
                    row.push(format!(
                        "{:+.2e}",
                        (d.values[i] - r) / r.abs().max(f64::MIN_POSITIVE)
                    ));
                }
                None => row.extend(["-".to_string(), "-".to_string()]),
            }
        }
        row.push(d.units[i].clone());
        t.row(row);
    }
    s.push_str(&t.render());
    if let Some((name, _)) = reference {
        let _ = writeln!(s, "reference: {name} (Δ: relative difference of the value)");
    }
    let _ = writeln!(s);
    let mut t = Table::new(&[
        ("output", Align::Left, 12),
        ("RMS", Align::Right, 12),
        ("unit", Align::Left, 6),
        ("weight", Align::Right, 10),
    ]);
    for o in &d.outputs {
        t.row(vec![
            o.name.clone(),
            fmt_num(o.rms),
            o.unit.clone(),
            fmt_num(o.weight),
        ]);
    }
    s.push_str(&t.render());
    let _ = writeln!(
        s,
        "H2 norm (sqrt of Σ weight · RMS²): {}",
        fmt_num(d.h2_norm)
    );
    for c in &d.constraints {
        let _ = writeln!(
            s,
            "constraint: RMS of {} = {} {} (limit {}){}",
            c.output,
            fmt_num(c.value),
            c.unit,
            fmt_num(c.limit),
            if c.active { ", active" } else { "" }
        );
    }
    for b in &d.active_bounds {
        let _ = writeln!(
            s,
            "on a bound: {} = {} ({} bound, {})",
            b.parameter,
            fmt_num(b.bound),
            b.side,
            b.source
        );
    }
    s
}

/// `suspension optimize NETWORK`.
pub fn optimize(source: &str, text: &str, json: Option<&Path>) -> Result<()> {
    let study = open(source, text)?;
    let mut bar = crate::progress::Progress::new("optimize", None, true);
    let d = study.optimize(
        "optimized",
        &mut suspension_study::observer::Labelled {
            inner: &mut bar,
            what: "",
        },
    )?;
    bar.finish();
    if !d.converged() {
        eprintln!(
            "note: the optimizer stopped before converging; the best point found is reported"
        );
    }
    let start = study.structure().physical_values(&study.plant.theta0);
    crate::longrun::table_and_json(&|| design_table(&study, &d, Some(&start)), json, &|| {
        study.document(&d)
    })
}

/// `suspension evaluate NETWORK`: the start or every `[[designs]]`.
pub fn evaluate(source: &str, text: &str, json: Option<&Path>) -> Result<()> {
    let study = open(source, text)?;
    let designs = study.evaluate_designs()?;
    for d in &designs {
        if !d.stability.is_stable() {
            eprintln!(
                "warning: design `{}`: the closed loop is not stable (spectral abscissa {} 1/s)",
                d.name,
                fmt_num(d.stability.abscissa)
            );
        }
    }
    let tables = || {
        designs
            .iter()
            .map(|d| design_table(&study, d, None))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let doc = || match &designs[..] {
        [one] => study.document(one),
        all => serde_json::Value::Array(all.iter().map(|d| study.document(d)).collect()),
    };
    crate::longrun::table_and_json(&tables, json, &doc)
}

/// `suspension freqresp NETWORK --out DIR`: `|H(j2πf)|` from every excitation to every output
/// for the start design and the optimum, as `DIR/network_freqresp.csv` (one column per
/// design, output and excitation), with each column's peak printed.
/// `(fmin, fmax)` in Hz and `points` give the log grid, `out` the folder, `quiet` no progress.
pub fn freqresp(
    source: &str,
    text: &str,
    (fmin, fmax, points): (f64, f64, usize),
    out: &Path,
    quiet: bool,
) -> Result<()> {
    let grid = suspension_study::freqresp::log_grid(fmin, fmax, points)?;
    let study = open(source, text)?;
    let mut bar = crate::progress::Progress::new("freqresp", None, !quiet);
    let opt = study.optimize(
        "optimized",
        &mut suspension_study::observer::Labelled {
            inner: &mut bar,
            what: "",
        },
    )?;
    bar.finish();
    let designs = [
        ("start".to_string(), study.plant.theta0.clone()),
        ("optimized".to_string(), opt.theta.clone()),
    ];
    let p = &study.plant;
    let mut header = vec!["frequency_hz".to_string()];
    let mut rows: Vec<Vec<f64>> = grid.iter().map(|&f| vec![f]).collect();
    let mut t = Table::new(&[
        ("design", Align::Left, 8),
        ("output / excitation", Align::Left, 20),
        ("peak |H|", Align::Right, 12),
        ("at Hz", Align::Right, 10),
    ]);
    for (name, theta) in &designs {
        let h = study.frequency_response(theta, &grid)?;
        for (o, out) in p.outputs.iter().enumerate() {
            for (e, exc) in p.disturbance_names.iter().enumerate() {
                header.push(format!("{name}: {} / {exc}", out.name));
                let mut peak = (0.0f64, grid[0]);
                for (k, row) in rows.iter_mut().enumerate() {
                    let v = h[k][(o, e)];
                    row.push(v);
                    if v > peak.0 {
                        peak = (v, grid[k]);
                    }
                }
                t.row(vec![
                    name.clone(),
                    format!("{} / {exc}", out.name),
                    fmt_num(peak.0),
                    fmt_num(peak.1),
                ]);
            }
        }
    }
    crate::outdir::create(out)?;
    let path = out.join("network_freqresp.csv");
    crate::output::write_csv(&path, &header, &rows)?;
    print!("{}", t.render());
    println!(
        "|H| from each excitation's unit white noise to each output (SI), {} frequencies: {}",
        grid.len(),
        path.display()
    );
    Ok(())
}
