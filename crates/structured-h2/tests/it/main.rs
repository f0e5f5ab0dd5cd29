//! Integration tests of `structured-h2`, one binary (modules below).
//!
//! - `common`: seeded generators of random stable plants and structures.
//! - `gradient`: analytic gradient vs central finite differences (proptest), transforms.
//! - `closed_forms`: scalar optimal gain, double-integrator LQR, cost vs `lti_core::h2_norm`.
//! - `algebraic_loop`: plants with `D22 ≠ 0` (inerters as acceleration feedback): cost against
//!   the inerter in the mass matrix, gradients against finite differences, ill-posed loops.
//! - `bad_input`: every rejected input and its error.
//! - `inverse`: `theta_from_values` (physical values to `θ`) of each structure.
//! - `optimizer`: convergence, termination reasons, the `+∞` line-search path, start search.
//! - `multimodel`: weighted multi-plant objective.
//! - `constrained`: hard RMS constraints (variance gradients, quarter car vs a brute-force grid,
//!   KKT, infeasible limits) and lower bounds.
//! - `kkt`: optimality in the physical parameters (starts on bounds, parameters
//!   resting on a bound, tiny starts, one total budget for constrained runs, and a property test
//!   of the KKT conditions of random bounded, constrained problems).
//! - `robustness`: BFGS curvature safeguard, line-search cap, non-stabilizing and marginal
//!   starts, overflowing trial steps.

mod algebraic_loop;
mod bad_input;
mod closed_forms;
mod common;
mod constrained;
mod feedthrough;
mod gradient;
mod inverse;
mod kkt;
mod multimodel;
mod optimizer;
mod robustness;
mod scaling;
