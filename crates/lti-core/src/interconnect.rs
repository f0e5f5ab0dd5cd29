//! Interconnections of state-space systems: series, parallel, append (block diagonal) and
//! feedback.
//!
//! In every result the state vector is `[x₁; x₂]` (the states of the first system, then those
//! of the second). Transfer-function identities (checked by the tests):
//! `series(G₁, G₂) = G₂ G₁`, `parallel(G₁, G₂) = G₁ + G₂`, `append(G₁, G₂) = diag(G₁, G₂)`,
//! `feedback(G₁, G₂, Negative) = (I + G₁ G₂)⁻¹ G₁`.

use crate::error::{LtiError, Result};
use crate::statespace::StateSpace;
use nalgebra::DMatrix;

/// Sign of the feedback connection in [`feedback`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeedbackSign {
    /// `u₁ = r − y₂` (the usual negative feedback).
    Negative,
    /// `u₁ = r + y₂`.
    Positive,
}

impl FeedbackSign {
    fn value(self) -> f64 {
        match self {
            FeedbackSign::Negative => -1.0,
            FeedbackSign::Positive => 1.0,
        }
    }
}

fn mismatch(what: &'static str, expected: usize, got: usize) -> LtiError {
    LtiError::DimensionMismatch {
        what,
        expected: expected.to_string(),
        got: got.to_string(),
    }
}

/// Block-diagonal matrix `diag(m1, m2)`.
fn blkdiag(m1: &DMatrix<f64>, m2: &DMatrix<f64>) -> DMatrix<f64> {
    let (r1, c1) = m1.shape();
    let (r2, c2) = m2.shape();
    let mut out = DMatrix::zeros(r1 + r2, c1 + c2);
    out.view_mut((0, 0), (r1, c1)).copy_from(m1);
    out.view_mut((r1, c1), (r2, c2)).copy_from(m2);
    out
}

/// Stacks `top` over `bottom` (same number of columns).
fn vstack(top: &DMatrix<f64>, bottom: &DMatrix<f64>) -> DMatrix<f64> {
    let (r1, c) = top.shape();
    let r2 = bottom.nrows();
    let mut out = DMatrix::zeros(r1 + r2, c);
    out.view_mut((0, 0), (r1, c)).copy_from(top);
    out.view_mut((r1, 0), (r2, c)).copy_from(bottom);
    out
}

/// Puts `left` beside `right` (same number of rows).
fn hstack(left: &DMatrix<f64>, right: &DMatrix<f64>) -> DMatrix<f64> {
    let (r, c1) = left.shape();
    let c2 = right.ncols();
    let mut out = DMatrix::zeros(r, c1 + c2);
    out.view_mut((0, 0), (r, c1)).copy_from(left);
    out.view_mut((0, c1), (r, c2)).copy_from(right);
    out
}

/// Series connection: the output of `g1` drives the input of `g2`, `y = G₂ G₁ u`.
///
/// ```text
/// A = [A₁ 0; B₂C₁ A₂],  B = [B₁; B₂D₁],  C = [D₂C₁ C₂],  D = D₂D₁
/// ```
///
/// Errors with [`LtiError::DimensionMismatch`] unless `g2` has as many inputs as `g1` has
/// outputs.
pub fn series(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    if g2.n_inputs() != g1.n_outputs() {
        return Err(mismatch(
            "series: inputs of g2 (must equal outputs of g1)",
            g1.n_outputs(),
            g2.n_inputs(),
        ));
    }
    let (n1, n2) = (g1.n_states(), g2.n_states());
    let mut a = blkdiag(g1.a(), g2.a());
    a.view_mut((n1, 0), (n2, n1)).copy_from(&(g2.b() * g1.c()));
    let b = vstack(g1.b(), &(g2.b() * g1.d()));
    let c = hstack(&(g2.d() * g1.c()), g2.c());
    let d = g2.d() * g1.d();
    StateSpace::new(a, b, c, d)
}

/// Parallel connection: both systems see the same input and their outputs add,
/// `y = (G₁ + G₂) u`.
///
/// Errors with [`LtiError::DimensionMismatch`] unless the input counts and the output counts
/// agree.
pub fn parallel(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    if g2.n_inputs() != g1.n_inputs() {
        return Err(mismatch(
            "parallel: inputs of g2 (must equal inputs of g1)",
            g1.n_inputs(),
            g2.n_inputs(),
        ));
    }
    if g2.n_outputs() != g1.n_outputs() {
        return Err(mismatch(
            "parallel: outputs of g2 (must equal outputs of g1)",
            g1.n_outputs(),
            g2.n_outputs(),
        ));
    }
    StateSpace::new(
        blkdiag(g1.a(), g2.a()),
        vstack(g1.b(), g2.b()),
        hstack(g1.c(), g2.c()),
        g1.d() + g2.d(),
    )
}

/// Block-diagonal append: inputs `[u₁; u₂]`, outputs `[y₁; y₂]`, `G = diag(G₁, G₂)`.
/// Never fails on valid systems (the `Result` is for uniformity).
pub fn append(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    StateSpace::new(
        blkdiag(g1.a(), g2.a()),
        blkdiag(g1.b(), g2.b()),
        blkdiag(g1.c(), g2.c()),
        blkdiag(g1.d(), g2.d()),
    )
}

/// Feedback connection: `g1` in the forward path, `g2` in the return path,
/// `u₁ = r ± y₂`, `u₂ = y₁`, output `y₁`. The transfer function is
/// `(I ∓ G₁ G₂)⁻¹ G₁` (so `FeedbackSign::Negative` gives `(I + G₁ G₂)⁻¹ G₁`).
///
/// Errors: [`LtiError::DimensionMismatch`] unless `g2` maps the outputs of `g1` to its
/// inputs; [`LtiError::InvalidArgument`] when the loop is algebraically ill posed
/// (`I ∓ D₁ D₂` singular).
pub fn feedback(g1: &StateSpace, g2: &StateSpace, sign: FeedbackSign) -> Result<StateSpace> {
    let (m1, p1) = (g1.n_inputs(), g1.n_outputs());
    if g2.n_inputs() != p1 {
        return Err(mismatch(
            "feedback: inputs of g2 (must equal outputs of g1)",
            p1,
            g2.n_inputs(),
        ));
    }
    if g2.n_outputs() != m1 {
        return Err(mismatch(
            "feedback: outputs of g2 (must equal inputs of g1)",
            m1,
            g2.n_outputs(),
        ));
    }
    let s = sign.value();
    let (n1, n2) = (g1.n_states(), g2.n_states());
    // (I − s D₁ D₂) y₁ = C₁ x₁ + s D₁ C₂ x₂ + D₁ r
    let e = DMatrix::<f64>::identity(p1, p1) - g1.d() * g2.d() * s;
    let lu = e.lu();
    let rhs_c = hstack(g1.c(), &(g1.d() * g2.c() * s));
    let ill_posed = || LtiError::InvalidArgument {
        what: "feedback",
        reason: "the loop is ill posed: I - sign * D1 D2 is singular".into(),
    };
    let cy = lu.solve(&rhs_c).ok_or_else(ill_posed)?;
    let dy = lu.solve(g1.d()).ok_or_else(ill_posed)?;
    if !cy.iter().chain(dy.iter()).all(|v| v.is_finite()) {
        return Err(ill_posed());
    }
    // u₁ = r + s C₂ x₂ + s D₂ y₁
    let mut cu = g2.d() * &cy * s;
    {
        let mut right = cu.view_mut((0, n1), (m1, n2));
        right += g2.c() * s;
    }
    let du = DMatrix::<f64>::identity(m1, m1) + g2.d() * &dy * s;
    let mut a = blkdiag(g1.a(), g2.a());
    {
        let mut top = a.view_mut((0, 0), (n1, n1 + n2));
        top += g1.b() * &cu;
    }
    {
        let mut bottom = a.view_mut((n1, 0), (n2, n1 + n2));
        bottom += g2.b() * &cy;
    }
    let b = vstack(&(g1.b() * &du), &(g2.b() * &dy));
    StateSpace::new(a, b, cy, dy)
}
