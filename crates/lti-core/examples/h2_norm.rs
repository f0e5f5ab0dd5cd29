//! Computes the H2 norm of a lightly damped oscillator and compares it with the closed form,
//! then prints its LQR bound and a few points of its frequency response.
//!
//! `G(s) = 1/(s² + 2ζω s + ω²)` has `‖G‖₂² = 1/(4ζω³)`.
//!
//! Run with `cargo run --release -p lti-core --example h2_norm`.
use lti_core::{freqresp, h2_norm, lqr, output_covariance, StateSpace};
use nalgebra::{dmatrix, DMatrix};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (zeta, omega) = (0.05_f64, 2.0 * std::f64::consts::PI);
    let a = dmatrix![0.0, 1.0; -omega * omega, -2.0 * zeta * omega];
    let b = dmatrix![0.0; 1.0];
    let sys = StateSpace::strictly_proper(a.clone(), b.clone(), dmatrix![1.0, 0.0])?;
    let h2 = h2_norm(&sys)?;
    let exact = (1.0 / (4.0 * zeta * omega.powi(3))).sqrt();
    println!(
        "H2 norm: {h2:.12}  closed form: {exact:.12}  rel. diff: {:.2e}",
        (h2 - exact).abs() / exact
    );

    // Position and velocity variances under unit white-noise force.
    let both = StateSpace::strictly_proper(a.clone(), b.clone(), DMatrix::identity(2, 2))?;
    let cov = output_covariance(&both)?;
    println!(
        "variances: position {:.6e}, velocity {:.6e}",
        cov[(0, 0)],
        cov[(1, 1)]
    );

    // LQR on the position (Q = diag(1, 0), R = 1e-4) and the closed-loop H2 norm.
    let (k, _p) = lqr(&a, &b, &dmatrix![1.0, 0.0; 0.0, 0.0], &dmatrix![1e-4])?;
    let cl = StateSpace::strictly_proper(&a - &b * &k, b.clone(), dmatrix![1.0, 0.0])?;
    println!("LQR gain K = [{:.4}, {:.4}]", k[(0, 0)], k[(0, 1)]);
    println!("closed-loop H2 norm of the position: {:.6e}", h2_norm(&cl)?);

    for (w, h) in [0.5 * omega, omega, 2.0 * omega]
        .iter()
        .zip(freqresp(&sys, &[0.5 * omega, omega, 2.0 * omega])?)
    {
        println!("|G(j{w:.3})| = {:.6e}", h[(0, 0)].norm());
    }
    Ok(())
}
