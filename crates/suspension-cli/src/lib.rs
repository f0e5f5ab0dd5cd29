//! # suspension-cli
//!
//! The `suspension` command: a front end on the design-study library
//! [`suspension_study`]. This crate parses flags (`src/main.rs`), reads inputs ([`input`]:
//! files or standard input), calls one study function per command, and presents the result:
//! text tables ([`report`]), result files written atomically and as whole sets ([`output`],
//! [`outdir`]), figures ([`plot`]), progress on standard error ([`progress`]), Ctrl-C
//! ([`interrupt`]) and exit codes. The per-command modules ([`sweep`], [`front`],
//! [`freqresp`], [`simulate`], [`simprofile`], [`roadcmd`], [`plantcmd`], [`paper`],
//! [`networkcmd`]) hold
//! only that presentation.
//!
//! ```
//! // The table of the paper's nominal design, as `suspension evaluate` prints it.
//! let loaded = suspension_study::config::parse("", "<inline>")?;
//! let study = suspension_study::Study::from_config(&loaded)?;
//! let nominal = study.evaluate("nominal", &study.theta0)?;
//! let table = suspension_cli::report::design_table(&study, &nominal, None);
//! assert!(table.contains("H2 norm"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bounds;
pub mod freqresp;
pub mod front;
pub mod input;
pub mod interrupt;
pub mod longrun;
pub mod networkcmd;
pub mod paper;
pub mod plantcmd;
pub mod plot;
pub mod progress;
pub mod report;
pub mod roadcmd;
pub mod simprofile;
pub mod simulate;
pub mod sweep;

/// Result files (atomic, locked sets, never over an input): the `result-files` crate.
pub use result_files as output;
/// Output folders created with a note.
pub use result_files::outdir;
