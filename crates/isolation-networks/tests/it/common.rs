//! Shared helpers: loading the examples, closed-loop variances at a design.

use isolation_networks::{parse, Network, NetworkPlant};
use lti_core::nalgebra::DMatrix;
use structured_h2::GainStructure;

/// Parses `examples/<name>.toml` of the workspace.
pub fn example(name: &str) -> Network {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    parse(&text, &path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The text of `examples/<name>.toml`.
pub fn example_text(name: &str) -> String {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).unwrap()
}

/// Covariance of the weighted cost outputs of the closed loop at `theta` (through lti-core's
/// static interconnection, independent of the optimizer's evaluator).
pub fn cost_covariance(np: &NetworkPlant, theta: &[f64]) -> DMatrix<f64> {
    let f = np.structure.gain(theta).unwrap();
    let cl = np.plant.close_static(&f).unwrap();
    lti_core::h2::output_covariance(&cl).unwrap()
}

/// `J = trace` of [`cost_covariance`].
pub fn cost(np: &NetworkPlant, theta: &[f64]) -> f64 {
    cost_covariance(np, theta).trace()
}

/// Index of a parameter by name.
pub fn param(np: &NetworkPlant, name: &str) -> usize {
    np.param_names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no parameter {name} in {:?}", np.param_names))
}
