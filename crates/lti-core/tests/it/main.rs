//! lti-core's integration tests, one binary: each module is one area of the public API.

mod bad_input;
mod common;
mod discrete;
mod freq;
mod fuzz;
mod h2;
mod interconnect;
mod lyapunov;
mod riccati;
mod robustness;
mod schur;
mod synthesis;
