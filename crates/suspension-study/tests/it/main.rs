//! Integration tests of the design-study library, as a program using it would
//! (`cargo test -p suspension-study --test it`):
//!
//! - `bounds`: the active-limits ladder's orderings, its synthesis rungs against independent
//!   evaluations, the effort front's monotonicity, bad `[bounds]` input.
//! - `validation`: every rejected configuration or plant field (file, field, reason, line).
//! - `fuzz`: the configuration and plant parsers on arbitrary input (`FUZZ_CASES`).
//! - `fuzz_network`: network studies with random numbers, names and truncations.
//! - `inerters`: the full car with an inerter at each wheel against the spring–damper optimum
//!   (equal on the paper's problem, strictly lower with stiff springs), and its gradient in
//!   the inertances against central differences.
//! - `seams`: notices as data, the observer, cancellation, error kinds, the files a study reads.
//! - `skyhook`: the skyhook, groundhook and hybrid kinds: zero hook damping is the passive
//!   design, the skyhook optimum below the passive one, gradients, the dampers' signs.
//! - `start_search`: zero starts, the stabilizing-start search and stall restarts.
//! - `front`: `front::trace` on a quarter car against a brute-force `(k, c)` grid, multiplier
//!   slopes against finite differences, the non-dominated filter, a load-case front.
//! - `network`: network studies: the examples against closed forms (Warburton's TMD, a
//!   constrained base isolator), `[[designs]]`, `[reference]`, the study sections' errors.
//! - `paper`: the crate's copy of Table 3 and eq. (39) equals `test_support::paper`.
//! - `theory_vs_simulation`: simulated RMS of the full car against the Lyapunov prediction.
//! - `workflow`: the libraries used as a user would (own vehicle, own gain structure), and one
//!   cost route (the evaluator's) in the vehicle, study and CLI crates.

use std::path::{Path, PathBuf};

mod bounds;
mod front;
mod fuzz;
mod fuzz_network;
mod inerters;
mod network;
mod paper;
mod seams;
mod skyhook;
mod start_search;
mod strategies;
mod theory_vs_simulation;
mod validation;
mod workflow;

/// The workspace root (examples live there).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
