//! # suspension-cli
//!
//! The library behind the `suspension` command: configuration parsing and validation
//! ([`config`]), the `example-config` template generated from the defaults ([`example`]),
//! problem assembly from a configuration ([`problem`]), the paper's main job ([`paper`]), user
//! plants from JSON ([`plantcmd`]), speed sweeps ([`sweep`], Figures 4-7), trade-off fronts
//! ([`front`]), frequency responses ([`freqresp`], Figure 8), time-domain runs ([`simulate`],
//! on a measured profile [`simprofile`]), road comparisons ([`roadcompare`]), tables and JSON
//! documents
//! ([`report`]), atomic output files ([`output`]), plots ([`plot`]), Ctrl-C
//! ([`interrupt`]) and progress on standard error ([`progress`]). The binary
//! (`src/main.rs`) only parses flags and dispatches; everything it does can be called (and
//! fuzzed) from here. Optimization goes through the library driver
//! [`structured_h2::optimize`], evaluation through [`structured_h2::Evaluator`].
//!
//! ```
//! // The paper's problem is the default configuration.
//! let loaded = suspension_cli::config::parse("", "<inline>")?;
//! let problem = suspension_cli::problem::Problem::from_config(&loaded)?;
//! let nominal = problem.evaluate("nominal", &problem.theta0)?;
//! assert!((nominal.reports[0].h2_norm - 7.142).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod config;
pub mod example;
pub mod freqresp;
pub mod front;
pub mod hardware;
pub mod interrupt;
pub mod outdir;
pub mod output;
pub mod paper;
pub mod plantcmd;
pub mod plot;
pub mod problem;
pub mod progress;
pub mod report;
pub mod roadcmd;
pub mod roadcompare;
pub mod simprofile;
pub mod simulate;
pub mod sweep;
