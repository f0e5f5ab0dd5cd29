//! Integration tests of the whole workspace and of the `suspension` command, one binary
//! (`cargo test -p suspension-cli --test it`).
//!
//! - `paper`: the main job reproduces Table 3 and eq. (39) (the acceptance numbers of the
//!   project), through the binary and through the libraries.
//! - `cli`: every subcommand on the shipped example configs; JSON outputs parsed and checked;
//!   the table layout snapshot.
//! - `sweep_freq_sim`: `sweep`, `freqresp` and `simulate` end to end, their files and numbers.
//! - `bad_input`: bad configs and plants exit with status 2 and name the field (the binary).
//! - `validation`: every rejected configuration or plant field, through the library (file,
//!   field, reason, line).
//! - `fuzz`: the configuration and plant parsers on arbitrary input (`FUZZ_CASES`).
//! - `numerics`: badly scaled plants, `D21 ≠ 0` with `--structure full`, round-off feedthrough,
//!   the stability-boundary termination (issue 14).
//! - `start_search`: zero starts, the stabilizing-start search and stall restarts.
//! - `theory_vs_simulation`: simulated RMS of the full car against the Lyapunov prediction.
//! - `workflow`: the libraries used as a user would (own vehicle, own gain structure).

mod bad_input;
mod cli;
mod fuzz;
mod numerics;
mod paper;
mod start_search;
mod support;
mod sweep_freq_sim;
mod theory_vs_simulation;
mod validation;
mod workflow;
