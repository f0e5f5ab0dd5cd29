//! Integration tests of the `suspension` command, one binary (`cargo test -p suspension-cli
//! --test it`): each runs the binary (or, for its output rules, the CLI's `output` module).
//! The design-study library's own tests (fronts through `front::trace`, the library workflow,
//! theory against simulation, the study crate's paper values) are in
//! `crates/suspension-study/tests/it/`.
//!
//! - `paper`: `suspension paper` reproduces Table 3 and eq. (39) (the acceptance numbers of
//!   the project).
//! - `cli`: every subcommand on the shipped example configs; JSON outputs parsed and checked;
//!   the table layout snapshot.
//! - `comfort_points`: body comfort points (own filters and weights, lateral from roll) end to
//!   end: named in tables and JSON, constrained, bad points named.
//! - `constraints`: `[[constraints]]` and `structure.max_sag` end to end.
//! - `data_safety`: the stale-temp cleaner keeps what it did not create, concurrent runs never
//!   mix result sets, replaced files keep their protection, `--json` may not name another
//!   output, CSV names quoted per RFC 4180, unique plant `cost_names`.
//! - `front`: `suspension front`: files, flags, errors, Ctrl-C, points equal to cold
//!   constrained optima, the lexicographic end of a several-output front.
//! - `hardware`: anti-roll bars, seat co-design and linear ties from `[structure]`.
//! - `inputs22`: load-case sweeps, fixed parameters under `max_sag`, configs from standard
//!   input, negative values, implausible inputs refused with the field named.
//! - `sweep_freq_sim`: `sweep`, `freqresp` and `simulate` end to end, their files and numbers.
//! - `reports`: honest reports: non-converged sweep points flagged, one JSON block per
//!   operating point, `null` + reason, physical gradients against central differences, table
//!   layout and bounded digits.
//! - `bad_input`: bad configs and plants exit with status 2 and name the field (the binary).
//! - `messages`: messages and limits (overflowing inputs, the start check's margin, clipped
//!   echoes, implausible inputs rejected or warned about, the default start search).
//! - `fuzz_cli`: the binary on random configurations, plants and output paths: no panic, no
//!   data loss, no debris (`FUZZ_CASES`).
//! - `interruption`: Ctrl-C (SIGINT) during long `plant`, `optimize` and `sweep` runs, the
//!   `plant` budgets, progress lines.
//! - `output_files`: full disk, stale temporary files, sweep result sets, plot output rules.
//! - `numerics`: badly scaled plants, `D21 ≠ 0` with `--structure full`, round-off feedthrough,
//!   the stability-boundary termination.
//! - `simulate_profile`: `simulate --profile`: time-domain RMS on a synthetic profile against the
//!   H2 prediction of its spectrum, the exact wheelbase delay, bad profiles.
//! - `networks`: network files (`[network]`) through `optimize`, `evaluate` and `freqresp`:
//!   tables beside reference values, JSON, standard input, |H| against the base isolator's
//!   transfer functions, a bad network refused with status 2.
//! - `road_compare`: `road compare`: correlated and independent tracks optimized side by side.

mod bad_input;
mod bounds;
mod cli;
mod comfort_points;
mod constraints;
mod data_safety;
mod front;
mod fuzz_cli;
mod hardware;
mod inputs22;
mod interruption;
mod messages;
mod networks;
mod numerics;
mod output_files;
mod paper;
mod reports;
mod road;
mod road_compare;
mod simulate_profile;
/// The random inputs of the study crate's fuzz tests (the vehicle generator is unused here).
#[allow(dead_code)]
#[path = "../../crates/suspension-study/tests/it/strategies.rs"]
mod strategies;
mod support;
mod sweep_freq_sim;
