//! Project chores, run as `cargo xtask <task>`.
//!
//! - `reproduce`: regenerates `docs/reproduction.md` (Table 3 and eq. 39 against the paper) and
//!   the figures `docs/figures/fig4..fig8.svg` by running the release `suspension` binary.
//! - `reproduce --check`: regenerates into a temporary folder and fails if the committed files
//!   differ (stale), listing them.
//! - `bench [--dry-run]`: runs the criterion benches of `lti-core`, `structured-h2` and the
//!   end-to-end pipeline, then the scipy reference scripts (which create `benches/.venv`), so
//!   that the Rust/scipy ratios of docs/performance.md come from one run.
//!
//! - `tidy`: the layout rules a program can check (module `tidy`): no crate depends on a front
//!   end (`suspension-cli`, `structured-h2-python`) and each library crate only on the layers
//!   below it, no printing macro in a library crate's
//!   `src/`, no source file over 900 lines, no reference to the project's history (ticket
//!   numbers, review rounds) in code and docs. Each violation is printed as `path:line: …`.
//! - `test`: the README's one test command: `tidy`, then `cargo test --workspace`, then the
//!   Python package (`crates/python`) installed with its test extras into a virtual environment
//!   under `target/python-venv` (created once, reused) and its pytest suite run against the
//!   `suspension` binary the Rust tests built.
//!
//! The numerics are in the `suspension` binary; this program only runs it, reads the source
//! tree and writes files.

mod tidy;

use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("reproduce") => reproduce(args.iter().any(|a| a == "--check")),
        Some("bench") => bench(args.iter().any(|a| a == "--dry-run")),
        Some("tidy") => tidy::tidy(&root()),
        Some("test") => test(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask <task>\n\ntasks:\n  reproduce [--check]   regenerate docs/reproduction.md and docs/figures (or check they are current)\n  \
                 bench [--dry-run]     criterion benches, then the scipy reference (same machine, one run)\n  \
                 tidy                  layout rules: dependency direction, no printing in libraries, file sizes, no history references\n  \
                 test [PYTEST ARGS]    tidy, cargo test --workspace, then the Python package's pytest suite in target/python-venv"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(cmd: &mut Command) -> Result<String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn suspension_binary() -> Result<PathBuf> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    run(Command::new(cargo).current_dir(root()).args([
        "build",
        "--release",
        "-q",
        "-p",
        "suspension-cli",
        "--bin",
        "suspension",
    ]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    Ok(target.join("release").join("suspension"))
}

/// Table 3 rows as this page prints them: key, label, unit. The paper's values come from the
/// `paper` block of `suspension paper --json` (`paper.table3.<column>.<key>`), the one copy the
/// CLI prints beside its own table.
const TABLE3: [(&str, &str, &str); 9] = [
    ("h2_norm", "Total H2 norm", "-"),
    (
        "seat_acceleration",
        "RMS ISO-weighted seat acceleration",
        "m/s²",
    ),
    ("travel_front", "RMS suspension travel, front ave.", "mm"),
    ("travel_rear", "RMS suspension travel, rear ave.", "mm"),
    (
        "contact_force_front",
        "RMS normalized contact force, front ave.",
        "%",
    ),
    (
        "contact_force_rear",
        "RMS normalized contact force, rear ave.",
        "%",
    ),
    ("heave", "RMS heave velocity", "cm/s"),
    ("pitch", "RMS pitch rate", "10⁻² rad/s"),
    ("roll", "RMS roll rate", "10⁻² rad/s"),
];

/// The paper's value of `path` (e.g. `["table3", "optimal_active", "h2_norm"]`) in the `paper`
/// block of the JSON document.
fn paper_value(doc: &Value, path: &[&str]) -> Result<f64> {
    path.iter()
        .fold(&doc["paper"], |v, k| &v[*k])
        .as_f64()
        .ok_or_else(|| format!("paper JSON lacks `paper.{}`", path.join(".")))
}

fn get(d: &Value, key: &str) -> Result<f64> {
    let v = if key == "h2_norm" {
        &d["h2_norm"]
    } else {
        &d["rms"][key]
    };
    v.as_f64()
        .ok_or_else(|| format!("paper JSON lacks `{key}`"))
}

fn reproduction_md(paper: &Value) -> Result<String> {
    let designs = &paper["designs"];
    let cols = ["optimal_active", "optimal_passive", "nominal_passive"];
    let mut s = String::new();
    let _ = writeln!(s, "# Reproduction of Zuo & Nayfeh (2003), section 4\n");
    let _ = writeln!(
        s,
        "Generated by `cargo xtask reproduce` (do not edit; `cargo xtask reproduce --check` fails when \
         this file is stale). The 8-DOF full car of Table 2 at 30 m/s on a class B road \
         (`Gr = 16e-7`), cutoff 0.005 cycle/m, [4/4] Padé wheelbase delay, the ISO filter of eq. (13) \
         and the paper's weights: a 28-state generalized plant. Designs optimized from the nominal \
         one with the default (tight) stopping rule; the active design is the full 4 × 8 static \
         output feedback started from the optimal passive gain.\n"
    );
    let _ = writeln!(s, "## Table 3\n");
    let _ = writeln!(
        s,
        "| row | unit | active (ours) | active (paper) | diff | passive (ours) | passive (paper) | diff | nominal (ours) | nominal (paper) | diff |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (key, label, unit) in TABLE3 {
        let _ = write!(s, "| {label} | {unit} |");
        for c in cols {
            let p = paper_value(paper, &["table3", c, key])?;
            let v = get(&designs[c], key)?;
            let _ = write!(s, " {v:.4} | {p} | {:+.2} % |", 100.0 * (v - p) / p);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\n## Eq. (39): optimal passive parameters at 30 m/s\n");
    let _ = writeln!(s, "| parameter | ours | paper | diff |");
    let _ = writeln!(s, "|---|---:|---:|---:|");
    for (name, unit) in [
        ("kf", "N/m"),
        ("cf", "N s/m"),
        ("kr", "N/m"),
        ("cr", "N s/m"),
    ] {
        let v = designs["optimal_passive"]["parameters"][name]
            .as_f64()
            .ok_or_else(|| format!("paper JSON lacks parameter `{name}`"))?;
        let p = paper_value(paper, &["eq39", name])?;
        let _ = writeln!(
            s,
            "| {name} ({unit}) | {v:.1} | {p} | {:+.3} % |",
            100.0 * (v - p) / p
        );
    }
    let _ = writeln!(
        s,
        "\nThe nominal and optimal-passive columns agree with the paper to its printed digits \
         (≤ 0.1 %). The active H2 norm agrees within 0.1 %; the other active rows differ by up to \
         about 2 %: our active optimum is converged (tight gradient tolerance), and the paper's run \
         likely was not (see docs/model.md and the notes in docs/theory.md).\n"
    );
    let _ = writeln!(s, "## Figures\n");
    for (f, cap) in [
        ("fig4", "Figure 4: optimal passive parameters vs speed (front solid, rear dashed)"),
        ("fig5", "Figure 5: closed-loop H2 norm vs speed: optimal, nominal, fixed at the 30 m/s optimum"),
        ("fig6", "Figure 6: ISO-weighted seat acceleration and body heave/pitch/roll vs speed"),
        ("fig7", "Figure 7: suspension travel and dynamic contact forces (front/rear averages) vs speed"),
        ("fig8", "Figure 8: frequency responses from each track to the weighted seat acceleration and the roll rate"),
    ] {
        let _ = writeln!(s, "![{cap}](figures/{f}.svg)\n\n*{cap}.*\n");
    }
    Ok(s)
}

fn generate(out: &Path) -> Result<Vec<PathBuf>> {
    let bin = suspension_binary()?;
    let tmp = out.join(".work");
    std::fs::create_dir_all(tmp.join("figures")).map_err(|e| e.to_string())?;
    let paper_json = tmp.join("paper.json");
    run(Command::new(&bin)
        .current_dir(root())
        .args(["paper", "--json"])
        .arg(&paper_json))?;
    let paper: Value =
        serde_json::from_str(&std::fs::read_to_string(&paper_json).map_err(|e| e.to_string())?)
            .map_err(|e| format!("paper JSON: {e}"))?;
    let mut files = Vec::new();
    let md = out.join("reproduction.md");
    std::fs::write(&md, reproduction_md(&paper)?).map_err(|e| e.to_string())?;
    files.push(PathBuf::from("reproduction.md"));
    // The paper's problem is the default configuration: an empty file. (Without `[[designs]]`,
    // `freqresp` compares nominal, optimal passive and optimal active, as Figure 8 does.)
    let cfg = tmp.join("paper.toml");
    std::fs::write(&cfg, "# the paper's problem: every default\n").map_err(|e| e.to_string())?;
    let sweep_dir = tmp.join("sweep");
    run(Command::new(&bin)
        .current_dir(root())
        .arg("sweep")
        .arg(&cfg)
        .args(["--speeds", "5:40:1", "--threads", "1", "--quiet", "--out"])
        .arg(&sweep_dir))?;
    let freq_dir = tmp.join("freq");
    run(Command::new(&bin)
        .current_dir(root())
        .arg("freqresp")
        .arg(&cfg)
        .arg("--out")
        .arg(&freq_dir))?;
    std::fs::create_dir_all(out.join("figures")).map_err(|e| e.to_string())?;
    for (dir, f) in [
        (&sweep_dir, "fig4.svg"),
        (&sweep_dir, "fig5.svg"),
        (&sweep_dir, "fig6.svg"),
        (&sweep_dir, "fig7.svg"),
        (&freq_dir, "fig8.svg"),
    ] {
        let dst = out.join("figures").join(f);
        std::fs::copy(dir.join(f), &dst).map_err(|e| format!("{}: {e}", dir.join(f).display()))?;
        files.push(PathBuf::from("figures").join(f));
    }
    std::fs::remove_dir_all(&tmp).map_err(|e| e.to_string())?;
    Ok(files)
}

fn reproduce(check: bool) -> Result<()> {
    let docs = root().join("docs");
    if !check {
        let files = generate(&docs)?;
        for f in files {
            println!("wrote docs/{}", f.display());
        }
        return Ok(());
    }
    let tmp = std::env::temp_dir().join(format!("xtask-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| e.to_string())?;
    let files = generate(&tmp)?;
    let mut stale = Vec::new();
    for f in &files {
        let new = std::fs::read(tmp.join(f)).map_err(|e| e.to_string())?;
        match std::fs::read(docs.join(f)) {
            Ok(old) if old == new => {}
            _ => stale.push(format!("docs/{}", f.display())),
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if stale.is_empty() {
        println!(
            "docs/reproduction.md and docs/figures are current ({} files)",
            files.len()
        );
        Ok(())
    } else {
        Err(format!(
            "stale (run `cargo xtask reproduce` and commit): {}",
            stale.join(", ")
        ))
    }
}

/// Runs every benchmark of docs/performance.md in one go (or prints the commands).
fn bench(dry_run: bool) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let crit = ["--", "--warm-up-time", "1", "--measurement-time", "3"];
    let mut steps: Vec<(String, Vec<String>, Option<PathBuf>)> = Vec::new();
    for (pkg, bench) in [
        ("lti-core", "lti_core"),
        ("structured-h2", "structured_h2"),
        ("vehicle-models", "pipeline"),
    ] {
        let mut a: Vec<String> = ["bench", "-p", pkg, "--bench", bench]
            .iter()
            .map(|s| s.to_string())
            .collect();
        a.extend(crit.iter().map(|s| s.to_string()));
        steps.push((cargo.clone(), a, None));
    }
    let export = root().join("target").join("pipeline.json");
    steps.push((
        cargo.clone(),
        [
            "run",
            "--release",
            "-q",
            "-p",
            "vehicle-models",
            "--example",
            "pipeline_export",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        Some(export.clone()),
    ));
    steps.push((
        "python3".into(),
        vec!["benches/scipy_lyapunov.py".into()],
        None,
    ));
    steps.push((
        "python3".into(),
        vec![
            "benches/scipy_pipeline.py".into(),
            export.display().to_string(),
        ],
        None,
    ));
    for (prog, args, stdout_to) in steps {
        let shown = format!(
            "{prog} {}{}",
            args.join(" "),
            stdout_to
                .as_ref()
                .map_or(String::new(), |p| format!(" > {}", p.display()))
        );
        println!("$ {shown}");
        if dry_run {
            continue;
        }
        let mut cmd = Command::new(&prog);
        cmd.current_dir(root()).args(&args);
        match stdout_to {
            Some(path) => {
                let out = run(&mut cmd)?;
                std::fs::write(&path, out).map_err(|e| format!("{}: {e}", path.display()))?;
            }
            None => {
                let status = cmd
                    .status()
                    .map_err(|e| format!("cannot run {shown}: {e}"))?;
                if !status.success() {
                    return Err(format!("`{shown}` failed ({status})"));
                }
            }
        }
    }
    Ok(())
}

/// Runs a command with inherited output; fails naming it.
fn step(cmd: &mut Command) -> Result<()> {
    println!("$ {cmd:?}");
    let status = cmd
        .status()
        .map_err(|e| format!("cannot run {cmd:?}: {e}"))?;
    if !status.success() {
        return Err(format!("{cmd:?} failed ({status})"));
    }
    Ok(())
}

/// `cargo xtask test`: the tidy rules, every Rust test, then the Python package's tests
/// (arguments after `test` go to pytest).
fn test(pytest_args: &[String]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = root();
    println!("$ cargo xtask tidy");
    tidy::tidy(&root)?;
    step(
        Command::new(&cargo)
            .current_dir(&root)
            .args(["test", "--workspace"]),
    )?;
    let started = std::time::Instant::now();
    let venv = root.join("target").join("python-venv");
    let bin = venv.join("bin");
    if !bin.join("python").exists() {
        let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        step(Command::new(python).args(["-m", "venv"]).arg(&venv))?;
    }
    let pip = |args: &[&str]| -> Result<()> {
        step(
            Command::new(bin.join("python"))
                .current_dir(&root)
                .args(["-m", "pip", "--disable-pip-version-check", "-q"])
                .args(args),
        )
    };
    // Installs (or updates) the package from source, building the extension with maturin
    // (release profile, `extension-module` feature), plus the test extras from the index.
    pip(&["install", "./crates/python[test]"])?;
    let suspension = root.join("target").join("debug").join("suspension");
    step(
        Command::new(bin.join("python"))
            .current_dir(&root)
            .env("SUSPENSION_BIN", &suspension)
            .env("MPLBACKEND", "Agg")
            // The suite and the docstring examples of the installed package.
            .args([
                "-m",
                "pytest",
                "-q",
                "--doctest-modules",
                "--pyargs",
                "structured_h2",
            ])
            .arg("crates/python/tests")
            .args(pytest_args),
    )?;
    println!(
        "xtask test: Python part (venv, install, pytest) took {:.0} s",
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
