//! `suspension plant PLANT.json --structure STRUCTURE.json|full`: the generic structured H2
//! optimizer on a user's own generalized plant (e.g. exported from MATLAB or Python), through
//! [`suspension_study::user_plant`]; this module reads the files and prints the table.

use crate::report::{fmt_num, h2_reason, not_converged_note, termination_name, Align, Table};
use anyhow::{bail, Result};
use serde_json::Value;
use std::fmt::Write;
use std::path::Path;
use structured_h2::Settings;
use suspension_study::config::is_stdin;
use suspension_study::user_plant::{self, StructureChoice, UserPlantRun};
use suspension_study::Observer;

/// Runs the subcommand; returns the text table and the JSON document. With
/// `settings.interrupt` triggered the run ends at the best point so far, reported with
/// termination `Interrupted`.
pub fn run(
    plant_path: &Path,
    structure: &str,
    evaluate_only: bool,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Result<(String, Value)> {
    if is_stdin(plant_path) && structure == "-" {
        bail!(
            "the plant and the structure cannot both be read from standard input (`-`): give one \
             of them as a file"
        );
    }
    let (plant_file, text) = crate::input::read(plant_path, "plant file", "plant")?;
    let (plant, pf) = user_plant::parse_plant(&text, &plant_file)?;
    let mut notices = Vec::new();
    let built = if structure == "full" {
        user_plant::structure_for(
            StructureChoice::Full,
            &plant,
            &pf,
            &plant_file,
            &mut notices,
        )?
    } else {
        let (source, text) =
            crate::input::read(Path::new(structure), "structure file", "structure")?;
        user_plant::structure_for(
            StructureChoice::File {
                text: &text,
                source: &source,
            },
            &plant,
            &pf,
            &plant_file,
            &mut notices,
        )?
    };
    for n in &notices {
        observer.notice(n);
    }
    let run = user_plant::run(
        (plant, pf),
        &plant_file,
        built,
        evaluate_only,
        settings,
        observer,
    )?;
    Ok((table(&run), user_plant::document(&run)))
}

/// The text table of a user-plant run.
pub fn table(run: &UserPlantRun) -> String {
    let (plant, rep, s) = (&run.plant, &run.report, run.structure.as_dyn());
    let why = h2_reason(&run.stability, rep.h2_norm);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Plant {}: {} states, {} disturbances, {} controls, {} costs, {} measurements",
        run.source,
        plant.n_states(),
        plant.n_disturbances(),
        plant.n_controls(),
        plant.n_costs(),
        plant.n_measurements()
    );
    if let Some(o) = &run.outcome {
        let _ = writeln!(
            t,
            "Optimizer: {} after {} iterations, {} evaluations, {} restarts{}",
            termination_name(&o.termination),
            o.iterations,
            o.evaluations,
            o.restarts,
            if o.start_search.is_some() {
                " (stabilizing start searched)"
            } else {
                ""
            }
        );
        if let Some(note) = not_converged_note(&o.termination) {
            let _ = writeln!(t, "{note}");
        }
        if let Some(st) = &o.stationarity {
            let _ = writeln!(t, "{}", crate::report::optimality_line(st));
        }
    }
    let start_vals = s.physical_values(&run.theta0);
    let _ = writeln!(t);
    let mut pt = Table::new(&[
        ("parameter", Align::Left, 14),
        ("start", Align::Right, 14),
        ("value", Align::Right, 14),
        ("dJ/dp", Align::Right, 11),
    ]);
    for (i, n) in run.names.iter().enumerate() {
        pt.row(vec![
            n.clone(),
            fmt_num(start_vals[i]),
            fmt_num(rep.values[i]),
            run.gradients
                .as_ref()
                .map_or("-".to_string(), |g| format!("{:.3e}", g.0[i])),
        ]);
    }
    t.push_str(&pt.render());
    if run.restricted() {
        let _ = writeln!(
            t,
            "\nD12 != 0 and D21 != 0: searched in the {}-dimensional subspace of the {}x{} gains \
             with D12 F D21 as at the start; gain F:",
            s.n_params(),
            rep.gain.nrows(),
            rep.gain.ncols()
        );
        for row in rep.gain.row_iter() {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:>14.6e}")).collect();
            let _ = writeln!(t, "  {}", cells.join(" "));
        }
    }
    let c = &rep.conditioning;
    if !c.is_reliable() {
        let _ = writeln!(
            t,
            "\nwarning: accuracy not guaranteed: estimated relative error of J {:.1e} \
             (closed-loop imbalance {:.1e}, Lyapunov condition {:.1e}); rescale the plant's states",
            c.relative_error_estimate, c.closed_loop_imbalance, c.lyapunov_condition
        );
    }
    let _ = writeln!(
        t,
        "\nH2 norm: {}   (J = {:.6e}, spectral abscissa {:.4e})",
        if rep.h2_norm.is_finite() {
            format!("{:.6}", rep.h2_norm)
        } else {
            "inf".into()
        },
        rep.cost,
        rep.abscissa
    );
    if let Some(w) = &why {
        let _ = writeln!(t, "H2 norm not finite: {w}");
    }
    let mut ot = Table::new(&[("output", Align::Left, 14), ("RMS", Align::Right, 14)]);
    for (n, r) in run.cost_names.iter().zip(&rep.output_rms) {
        ot.row(vec![n.clone(), format!("{r:.6e}")]);
    }
    t.push_str(&ot.render());
    t
}
