//! `suspension`: structured H2 design of vehicle suspensions (Zuo & Nayfeh 2003).
//!
//! With no arguments it runs the paper's example and prints Table 3 and eq. (39) beside the
//! paper's values. Subcommands work from a TOML configuration; see `suspension --help`.

use suspension_cli::{
    bounds, freqresp, front, input, interrupt, longrun, networkcmd, output, paper, plantcmd,
    progress, report, roadcmd, simulate, sweep,
};
use suspension_study::{config, example};

use anyhow::{anyhow, Result};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "suspension",
    version,
    about = "Structured H2 optimization of vehicle suspensions (Zuo & Nayfeh 2003)",
    long_about = "Structured H2 optimization of vehicle suspensions (Zuo & Nayfeh 2003).\n\n\
                  With no subcommand, runs the paper's example (same as `suspension paper`).",
    after_help = "Examples:\n  suspension                                  # the paper's Table 3 and eq. (39)\n  \
                  suspension optimize examples/quarter_car.toml --json -\n  \
                  suspension sweep examples/paper_full_car.toml --speeds 5:40:1 --out sweep/\n  \
                  suspension example-config full-car-8dof > my_car.toml"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The paper's example: optimal passive and active designs, Table 3 and eq. (39).
    #[command(after_help = "Example:\n  suspension paper --json paper.json")]
    Paper {
        /// Also write the numbers as JSON (`-` for standard output, then no table is printed).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Optimize the design described by a config file.
    #[command(
        after_help = "Example:\n  suspension optimize examples/paper_full_car.toml --json result.json"
    )]
    Optimize {
        /// TOML configuration (see `suspension example-config`).
        config: PathBuf,
        /// Write the result as JSON (`-` for standard output, then no table is printed).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// H2 norm and RMS breakdown of the start point (or of each `[[designs]]`), no optimization.
    #[command(
        after_help = "Example:\n  suspension evaluate examples/paper_full_car.toml --json -"
    )]
    Evaluate {
        /// TOML configuration.
        config: PathBuf,
        /// Write the result as JSON (`-` for standard output).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Optimize (or evaluate) a structured static gain on your own generalized plant.
    #[command(
        after_help = "Plant JSON: {\"A\": [[..]], \"B1\", \"B2\", \"C1\", \"D12\", \"C2\", optional \"D11\", \"D21\", \"D22\",\n\
                            \"start_gain\" (for --structure full), \"cost_names\"}: matrices as arrays of rows.\n\
                            Structure JSON: {\"parameters\": [{\"name\", \"entries\": [[row, col, coef], ..], \"start\",\n\
                            \"transform\": \"free\"|\"square\"|\"fixed\", \"bounds\": [lo, hi]}], \"offset\": [[..]]}\n\n\
                            Example:\n  suspension plant examples/plant.json --structure examples/structure.json --json -"
    )]
    Plant {
        /// Plant JSON file.
        plant: PathBuf,
        /// Structure JSON file, or `full` (every entry free, start from the plant's `start_gain`).
        #[arg(long, value_name = "FILE|full")]
        structure: String,
        /// Only evaluate the H2 norm at the start point.
        #[arg(long)]
        evaluate: bool,
        /// Use the paper's stopping rule (every |dJ/dθ| < 1e-4) instead of the tight default.
        #[arg(long)]
        paper_stop: bool,
        /// If the start does not stabilize the loop, search one that does (minimizing the
        /// spectral abscissa; the default, reported on stderr and in the JSON).
        #[arg(long, overrides_with = "no_find_stabilizing")]
        find_stabilizing: bool,
        /// Refuse a start that does not stabilize the loop instead of searching one.
        #[arg(long, overrides_with = "find_stabilizing")]
        no_find_stabilizing: bool,
        /// Stop after N BFGS iterations (all restarts together; default 500), reporting the
        /// best point (termination `MaxIterations`).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        max_iterations: Option<u64>,
        /// Stop after about this many seconds of optimization (checked once per iteration),
        /// reporting the best point (termination `TimeLimit`).
        #[arg(long, value_name = "SECONDS")]
        time_limit: Option<f64>,
        /// Write the result as JSON (`-` for standard output).
        #[arg(long, value_name = "FILE")]
        json: Option<PathBuf>,
    },
    /// Figures 4-7: optimal, nominal and fixed designs across vehicle speeds (CSV, JSON, SVG/PNG).
    Sweep(sweep::Args),
    /// Trade-off front between two goals (ε-constraint method): CSV, JSON, SVG/PNG.
    Front(front::Args),
    /// The active limits: passive, skyhook, structured active, full-order and full-state H2 on
    /// one plant, and the control-effort front.
    Bounds(bounds::Args),
    /// Figure 8: frequency responses from each road track to the weighted seat acceleration and roll rate.
    Freqresp(freqresp::Args),
    /// Time-domain run over a random road from the same spectrum; sample RMS vs the H2 prediction.
    Simulate(simulate::Args),
    /// Measured road profiles: ISO 8608 class, waviness, coherence and the fitted shaping filter.
    Road(roadcmd::Args),
    /// List the built-in vehicle presets.
    Presets,
    /// Print a complete, commented configuration for a preset.
    #[command(after_help = "Example:\n  suspension example-config quarter-car > quarter.toml")]
    ExampleConfig {
        /// Preset name (see `suspension presets`).
        preset: String,
    },
}

/// Errors that are the user's (bad input, unwritable output): exit status 2. A standard output
/// closed early by its reader (`suspension sweep … | head`) exits quietly with status 141, as a
/// shell does for SIGPIPE: every table goes through [`output::print`], which reports the
/// closed pipe by its `io::ErrorKind` instead of panicking like `print!`. A run cut short by
/// Ctrl-C (see [`interrupt`]) reports its best point, says `interrupted` on standard error and
/// exits with status 130.
fn main() -> ExitCode {
    // Negative numbers are values, never flags (`--fixed-at -5` reaches the value's own check;
    // clap's tip `-- -5` would make it a positional argument): every subcommand, nested ones
    // included.
    fn negative_numbers(cmd: clap::Command) -> clap::Command {
        cmd.allow_negative_numbers(true)
            .mut_subcommands(negative_numbers)
    }
    let cli = match negative_numbers(<Cli as clap::CommandFactory>::command())
        .try_get_matches()
        .and_then(|m| <Cli as clap::FromArgMatches>::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = run(cli);
    let interrupted = interrupt::is_triggered();
    match result {
        Err(e) if e.downcast_ref::<output::StdoutClosed>().is_some() => ExitCode::from(141),
        Err(e) => {
            eprintln!("error: {}", config::clip_quoted(&format!("{e:#}")));
            if interrupted {
                eprintln!("interrupted");
                ExitCode::from(interrupt::EXIT_INTERRUPTED)
            } else {
                ExitCode::from(2)
            }
        }
        Ok(()) if interrupted => {
            eprintln!(
                "interrupted: the results reported are the best found before Ctrl-C \
                 (termination `Interrupted`); exit status {}",
                interrupt::EXIT_INTERRUPTED
            );
            ExitCode::from(interrupt::EXIT_INTERRUPTED)
        }
        Ok(()) => ExitCode::SUCCESS,
    }
}

/// Installs the Ctrl-C handler for a command that optimizes (the others keep the default:
/// Ctrl-C ends them at once, and their outputs are atomic).
fn catch_ctrl_c() {
    if let Err(e) = interrupt::install() {
        eprintln!("warning: {e:#}; Ctrl-C will end the run at once");
    }
}

/// Progress on standard error for a command (see [`progress`]).
fn progress_for(label: &str) -> progress::Progress {
    progress::Progress::new(label, None, true)
}

/// Runs the subcommand (the paper's example without one).
fn run(cli: Cli) -> Result<()> {
    match cli.command.unwrap_or(Command::Paper { json: None }) {
        Command::Paper { json } => run_paper(json.as_deref())?,
        Command::Optimize { config, json } => run_optimize(&config, json.as_deref())?,
        Command::Evaluate { config, json } => run_evaluate(&config, json.as_deref())?,
        Command::Plant {
            plant,
            structure,
            evaluate,
            paper_stop,
            find_stabilizing: _,
            no_find_stabilizing,
            max_iterations,
            time_limit,
            json,
        } => {
            let settings =
                plant_settings(paper_stop, no_find_stabilizing, max_iterations, time_limit)?;
            run_plant(&plant, &structure, evaluate, &settings, json.as_deref())?
        }
        Command::Sweep(args) => run_sweep(&args)?,
        Command::Front(args) => run_front(&args)?,
        Command::Bounds(args) => {
            if let Some(j) = &args.json {
                output::refuse_other_outputs("--json", j, &[&args.out], &bounds::SET)?;
            }
            catch_ctrl_c();
            bounds::run(&args)?
        }
        Command::Freqresp(args) => {
            catch_ctrl_c();
            freqresp::run(&args)?
        }
        Command::Simulate(args) => run_simulate(&args)?,
        Command::Road(args) => run_road(&args)?,
        Command::Presets => run_presets()?,
        Command::ExampleConfig { preset } => {
            output::print(&example::example_config(&preset)?)?;
        }
    }
    Ok(())
}

/// `suspension paper`: the paper's example, Table 3 and eq. (39).
fn run_paper(json: Option<&Path>) -> Result<()> {
    catch_ctrl_c();
    let bar = progress_for("paper");
    let mut bar = bar;
    let run =
        suspension_study::paper::run_with_observer(&mut suspension_study::observer::Labelled {
            inner: &mut bar,
            what: "",
        })?;
    bar.finish();
    longrun::table_and_json(&|| paper::render(&run), json, &|| {
        suspension_study::paper::to_json(&run)
    })
}

/// `suspension optimize CONFIG`: optimizes the config's design from its start point.
fn run_optimize(config: &Path, json: Option<&Path>) -> Result<()> {
    let loaded = match input::load_study_input(config)? {
        input::StudyInput::Config(loaded) => loaded,
        input::StudyInput::Network { source, text } => {
            catch_ctrl_c();
            return networkcmd::optimize(&source, &text, json);
        }
    };
    let problem = input::open_study(&loaded)?;
    catch_ctrl_c();
    let mut bar = progress_for("optimize");
    let d = problem.optimize(
        "optimized",
        &problem.theta0,
        &mut suspension_study::observer::Labelled {
            inner: &mut bar,
            what: "",
        },
    )?;
    bar.finish();
    note_unconverged(&d);
    let start = problem.structure.as_dyn().physical_values(&problem.theta0);
    longrun::table_and_json(
        &|| report::design_table(&problem, &d, Some(&start)),
        json,
        &|| report::design_json(&problem, &d),
    )
}

/// A note on stderr when the optimization of `d` stopped before converging.
fn note_unconverged(d: &suspension_study::Design) {
    if let Some(o) = &d.outcome {
        if let Some(c) = &d.constrained {
            if !c.termination.is_converged() {
                eprintln!(
                    "note: the constrained optimization ended {:?} (max violation {:.2e}); \
                     the {} design found is reported",
                    c.termination,
                    c.max_violation,
                    if c.max_violation > 0.0 {
                        "least-violating"
                    } else {
                        "best"
                    }
                );
            }
        } else if !o.termination.is_converged() {
            let g = o.gradient.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            eprintln!(
                "note: the optimizer stopped on {:?} before meeting the gradient tolerance \
                 (max |dJ/dθ| = {g:.2e}); the best point found is reported",
                o.termination
            );
        }
    }
}

/// `suspension evaluate CONFIG`: the H2 norm and RMS breakdown of the start point or of each
/// `[[designs]]`.
fn run_evaluate(config: &Path, json: Option<&Path>) -> Result<()> {
    let _bar = progress_for("evaluate");
    let loaded = match input::load_study_input(config)? {
        input::StudyInput::Config(loaded) => loaded,
        input::StudyInput::Network { source, text } => {
            return networkcmd::evaluate(&source, &text, json);
        }
    };
    let problem = input::open_study(&loaded)?;
    let designs = problem.evaluate_designs(&loaded)?;
    // An unstable design is a result (infinite values, `null` in JSON), said on stderr.
    for d in &designs {
        for ((p, st), r) in problem.points.iter().zip(&d.stability).zip(&d.reports) {
            if let Some(why) = report::h2_reason(st, r.h2_norm) {
                eprintln!(
                    "warning: design `{}` at {} m/s: {why}",
                    d.name,
                    vehicle_models::format_sig(p.speed(), 6)
                );
            }
        }
    }
    let tables = || -> String {
        let t: Vec<String> = designs
            .iter()
            .map(|d| report::design_table(&problem, d, None))
            .collect();
        t.join("\n")
    };
    let doc = || match &designs[..] {
        [one] => report::design_json(&problem, one),
        all => serde_json::Value::Array(
            all.iter()
                .map(|d| report::design_json(&problem, d))
                .collect(),
        ),
    };
    longrun::table_and_json(&tables, json, &doc)
}

/// The optimizer settings of `suspension plant` from its options.
fn plant_settings(
    paper_stop: bool,
    no_find_stabilizing: bool,
    max_iterations: Option<u64>,
    time_limit: Option<f64>,
) -> Result<structured_h2::Settings> {
    let mut settings = if paper_stop {
        structured_h2::Settings::paper()
    } else {
        structured_h2::Settings::default()
    };
    settings.find_stabilizing_start = !no_find_stabilizing;
    if let Some(n) = max_iterations {
        settings.max_iterations = usize::try_from(n).unwrap_or(usize::MAX);
    }
    if let Some(t) = time_limit {
        settings.time_limit = Some(
            std::time::Duration::try_from_secs_f64(t)
                .ok()
                .filter(|d| !d.is_zero())
                .ok_or_else(|| anyhow!("--time-limit {t}: need a finite number of seconds > 0"))?,
        );
    }
    settings.interrupt = Some(interrupt::global());
    Ok(settings)
}

/// `suspension plant PLANT --structure S`: a structured gain on the user's own plant.
fn run_plant(
    plant: &Path,
    structure: &str,
    evaluate: bool,
    settings: &structured_h2::Settings,
    json: Option<&Path>,
) -> Result<()> {
    catch_ctrl_c();
    let bar = progress_for("plant");
    let mut bar = bar;
    let (table, doc) = plantcmd::run(plant, structure, evaluate, settings, &mut bar)?;
    bar.finish();
    longrun::table_and_json(&|| table.clone(), json, &|| doc.clone())
}

/// `suspension sweep`: refuses a `--json` file among the outputs, then sweeps.
fn run_sweep(args: &sweep::Args) -> Result<()> {
    if let Some(j) = &args.json {
        let partial = args.out.join(sweep::PARTIAL);
        output::refuse_other_outputs("--json", j, &[&args.out, &partial], &sweep::SET)?;
    }
    catch_ctrl_c();
    sweep::run(args)
}

/// `suspension front`: refuses a `--json` file among the outputs, then traces the front.
fn run_front(args: &front::Args) -> Result<()> {
    if let Some(j) = &args.json {
        let partial = args.out.join(front::PARTIAL);
        output::refuse_other_outputs("--json", j, &[&args.out, &partial], &front::SET)?;
    }
    catch_ctrl_c();
    front::run(args)
}

/// `suspension simulate`: refuses a `--json` file among the outputs, then simulates.
fn run_simulate(args: &simulate::Args) -> Result<()> {
    if let Some(j) = &args.json {
        output::refuse_other_outputs("--json", j, &[&args.out], &simulate::FILES)?;
    }
    let _bar = progress_for("simulate");
    simulate::run(args)
}

/// `suspension road`: refuses a `--json` file among the outputs of `road analyze`, then runs.
fn run_road(args: &roadcmd::Args) -> Result<()> {
    if let roadcmd::RoadCommand::Analyze(a) = &args.command {
        if let Some(j) = &a.json {
            output::refuse_other_outputs("--json", j, &[&a.out], &roadcmd::FILES)?;
        }
    }
    roadcmd::run(args)
}

/// `suspension presets`: the built-in vehicle presets, one a line.
fn run_presets() -> Result<()> {
    let list: String = vehicle_models::preset_list()
        .into_iter()
        .map(|(name, summary)| format!("{name:<18} {summary}\n"))
        .collect();
    output::print(&list)?;
    Ok(())
}
