//! The end of a long run that writes a result set (`sweep`, `front`): a complete set replaces
//! `--out`'s, an incomplete one (Ctrl-C, or an error after some points) goes to
//! `OUT/partial/` and leaves `OUT` as it was, a run with no finished point writes nothing;
//! `--json` (a file, or `-` for standard output and no table) and the table; the closing line
//! on standard error; what did not converge; the interruption.

use crate::output::{remove_set, write_atomic};
use anyhow::Result;
use std::path::Path;

/// The subfolder of `--out` that receives the finished points of an incomplete run.
pub const PARTIAL: &str = "partial";

/// What a long run finished and how to present it.
pub struct Finished<'a> {
    /// The command (`sweep`, `front`).
    pub command: &'a str,
    /// What its points are (`speeds`, `points`).
    pub unit: &'a str,
    /// What it was doing, for the error line (`during the sweep`).
    pub during: &'a str,
    /// The error that ended the run after some points.
    pub error: Option<suspension_study::StudyError>,
    /// Whether Ctrl-C ended it.
    pub interrupted: bool,
    /// Points finished.
    pub done: usize,
    /// Whether every point is there, without error or interruption.
    pub complete: bool,
    /// `--out`.
    pub out: &'a Path,
    /// The files of a set.
    pub set: &'a [&'a str],
    /// `--json`.
    pub json: Option<&'a Path>,
}

/// Writes the set (`write(dir)` returns the JSON text) and presents the end of the run (module
/// docs); `table()` is printed unless the JSON goes to standard output; `closing(dir)` is the
/// line on standard error; `notes(table_printed)` the warnings after it.
pub fn finish(
    run: Finished<'_>,
    write: &dyn Fn(&Path) -> Result<String>,
    table: &dyn Fn() -> String,
    closing: &dyn Fn(&Path) -> String,
    notes: &dyn Fn(bool) -> Vec<String>,
) -> Result<()> {
    let (command, unit, out) = (run.command, run.unit, run.out);
    let partial_dir = out.join(PARTIAL);
    let dir = if run.complete { out } else { &partial_dir };
    if run.done == 0 {
        if let Some(e) = run.error {
            return Err(e.into());
        }
        eprintln!(
            "{command}: interrupted before the first {} was finished: nothing written, {} left as it was",
            unit.trim_end_matches('s'),
            out.display()
        );
        return Ok(());
    }
    if let Some(e) = run.error {
        write(dir)?;
        eprintln!(
            "error {}; the {} finished {unit} were written to {} (complete: false), {} left as it was",
            run.during,
            run.done,
            partial_dir.display(),
            out.display()
        );
        return Err(e.into());
    }
    let text = write(dir)?;
    if run.complete {
        remove_set(&partial_dir, run.set);
    }
    match run.json {
        Some(p) if run.complete || p.as_os_str() == "-" => write_atomic(p, text.as_bytes())?,
        Some(p) => eprintln!(
            "note: {} not written: the {command} is incomplete (its JSON is in {})",
            p.display(),
            partial_dir.display()
        ),
        None => {}
    }
    let table_printed = run.json.is_none_or(|p| p.as_os_str() != "-");
    if table_printed {
        crate::output::print(&table())?;
    }
    eprintln!("{}", closing(dir));
    for n in notes(table_printed) {
        eprintln!("{n}");
    }
    if run.interrupted {
        eprintln!(
            "interrupted: the {} {unit} finished so far were written to {} (complete: false); {} left as it was",
            run.done,
            partial_dir.display(),
            out.display()
        );
    }
    Ok(())
}

/// Writes `doc` as JSON to `json` (a file, or `-` for standard output) when given, and prints
/// `table()` unless the JSON went to standard output: the output of every command that
/// reports one result.
pub fn table_and_json(
    table: &dyn Fn() -> String,
    json: Option<&Path>,
    doc: &dyn Fn() -> serde_json::Value,
) -> Result<()> {
    let to_stdout = json.is_some_and(|p| p.as_os_str() == "-");
    if !to_stdout {
        crate::output::print(&table())?;
    }
    if let Some(p) = json {
        let mut text = serde_json::to_string_pretty(&doc())?;
        text.push('\n');
        write_atomic(p, text.as_bytes())?;
    }
    Ok(())
}
