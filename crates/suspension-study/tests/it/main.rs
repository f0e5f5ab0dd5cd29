//! Integration tests of the design-study library, as a program using it would
//! (`cargo test -p suspension-study --test it`):
//!
//! - `validation`: every rejected configuration or plant field (file, field, reason, line).
//! - `fuzz`: the configuration and plant parsers on arbitrary input (`FUZZ_CASES`).
//! - `seams`: notices as data, the observer, cancellation, error kinds, the files a study reads.
//! - `start_search`: zero starts, the stabilizing-start search and stall restarts.

mod fuzz;
mod seams;
mod start_search;
mod strategies;
mod validation;
