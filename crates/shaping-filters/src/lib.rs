//! # shaping-filters
//!
//! Disturbance and weighting models of section 2 of Zuo & Nayfeh (2003), each realized as an
//! [`lti_core::StateSpace`]: the ISO 8608 road-roughness shaping filter (eqs. 9-12), the Padé
//! approximation of the wheelbase delay, and the ISO 2631 vertical-comfort weighting (eq. 13).
//!
//! SKELETON: minimal working versions; the issue "shaping-filters" completes them.
#![deny(missing_docs)]

use lti_core::StateSpace;
use nalgebra::{dmatrix, DMatrix};

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FilterError {
    /// A scalar argument is out of range or not finite.
    #[error("invalid `{what}` = {value}: {reason}")]
    InvalidParameter {
        /// Which parameter.
        what: &'static str,
        /// The value given.
        value: f64,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// Building the state space failed.
    #[error(transparent)]
    Lti(#[from] lti_core::LtiError),
}

/// `Result` with [`FilterError`].
pub type Result<T, E = FilterError> = std::result::Result<T, E>;

fn positive(what: &'static str, value: f64) -> Result<()> {
    if !(value.is_finite() && value > 0.0) {
        return Err(FilterError::InvalidParameter {
            what,
            value,
            reason: "must be finite and > 0",
        });
    }
    Ok(())
}

/// Road shaping filter `G(s) = √(2π Gr V)/(s + ω0)`, `ω0 = 2π V Ω0` (eq. 12), driven by unit
/// white noise. `gr` in m²/(cycle/m), `cutoff` Ω0 in cycle/m, `speed` V in m/s.
pub fn road_filter(gr: f64, cutoff: f64, speed: f64) -> Result<StateSpace> {
    positive("Gr", gr)?;
    positive("cutoff", cutoff)?;
    positive("speed", speed)?;
    let w0 = 2.0 * std::f64::consts::PI * speed * cutoff;
    let g = (2.0 * std::f64::consts::PI * gr * speed).sqrt();
    Ok(StateSpace::strictly_proper(
        dmatrix![-w0],
        dmatrix![g],
        dmatrix![1.0],
    )?)
}

/// `[N/N]` Padé approximation of `e^{-sT}` as a state space (companion form; SKELETON).
pub fn pade_delay(order: usize, delay: f64) -> Result<StateSpace> {
    if order == 0 {
        return Err(FilterError::InvalidParameter {
            what: "order",
            value: 0.0,
            reason: "Padé order must be >= 1",
        });
    }
    positive("delay", delay)?;
    let n = order;
    // c_k = (2N-k)! N! / ((2N)! k! (N-k)!), den(s) = Σ c_k (sT)^k, num(s) = Σ c_k (-sT)^k.
    let mut c = vec![1.0f64; n + 1];
    for k in 1..=n {
        c[k] = c[k - 1] * ((n - k + 1) as f64) / (((2 * n - k + 1) * k) as f64);
    }
    // Monic denominator in s: s^n + a_{n-1} s^{n-1} + ... ; a_k = c_k T^k / (c_n T^n).
    let lead = c[n] * delay.powi(n as i32);
    let den: Vec<f64> = (0..n).map(|k| c[k] * delay.powi(k as i32) / lead).collect();
    let num: Vec<f64> = (0..=n)
        .map(|k| c[k] * (-delay).powi(k as i32) / lead)
        .collect();
    // H = d + (num_low - d den)/den with d = num[n] (= (-1)^n).
    let d = num[n];
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for k in 0..n {
        a[(n - 1, k)] = -den[k];
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    let cm = DMatrix::from_fn(1, n, |_, k| num[k] - d * den[k]);
    Ok(StateSpace::new(a, b, cm, dmatrix![d])?)
}

/// The paper's ISO 2631 approximation `H(s) = (50 s + 500)/(s² + 50 s + 1200)` (eq. 13).
pub fn iso2631_paper() -> StateSpace {
    StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -1200.0, -50.0],
        dmatrix![0.0; 1.0],
        dmatrix![500.0, 50.0],
    )
    .expect("constant, valid matrices")
}
