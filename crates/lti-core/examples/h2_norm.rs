//! Computes the H2 norm of a lightly damped oscillator and compares it with the closed form.
//!
//! `G(s) = 1/(s² + 2ζω s + ω²)` has `‖G‖₂² = 1/(4ζω³)`.
use lti_core::{h2_norm, StateSpace};
use nalgebra::dmatrix;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (zeta, omega) = (0.05_f64, 2.0 * std::f64::consts::PI);
    let sys = StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -omega * omega, -2.0 * zeta * omega],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
    )?;
    let h2 = h2_norm(&sys)?;
    let exact = (1.0 / (4.0 * zeta * omega.powi(3))).sqrt();
    println!(
        "H2 norm: {h2:.12}  closed form: {exact:.12}  rel. diff: {:.2e}",
        (h2 - exact).abs() / exact
    );
    Ok(())
}
