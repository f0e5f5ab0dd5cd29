//! Integration tests of the whole workspace, one binary (`cargo test --test it`).
//!
//! - `paper`: the main job reproduces Table 3 and eq. (39) (the acceptance numbers of the
//!   project), through the binary and through the libraries.
//! - `cli`: every subcommand on the shipped example configs; JSON outputs parsed and checked;
//!   the table layout snapshot.
//! - `bad_input`: bad configs and plants exit with status 2 and name the field.
//! - `workflow`: the libraries used as a user would (own vehicle, own gain structure).

mod bad_input;
mod cli;
mod paper;
mod support;
mod workflow;
