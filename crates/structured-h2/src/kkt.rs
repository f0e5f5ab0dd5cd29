//! First-order optimality in the physical parameters: the projected-gradient (KKT) test that
//! every converged stop of the driver ([`crate::optimize`]) and of the constrained solver
//! ([`crate::optimize_constrained`]) must pass.
//!
//! ## Why the test is not on `∂J/∂θ`
//! The bounded maps of a [`crate::LinearStructure`] are stationary at their bounds: the sine
//! map of eq. (36), `g(θ) = ½(lo+hi) + ½(hi−lo) sin(αθ)`, has `g'(±π/(2α)) = 0`, and `θ²` and
//! `lo + θ²` have `g'(0) = 0`. There `∂J/∂θ_i = g_i'(θ_i) ∂J/∂p_i = 0` *whatever the sign of
//! the physical gradient* `∂J/∂p_i`, so a small gradient in `θ` (BFGS's own stopping test)
//! accepts a parameter sitting on its bound even when the cost falls into the interval (a
//! quarter-car spring started on its lower bound would be returned 2.1 % above the optimum
//! with `GradientTolerance`). The test here is the first-order condition of
//! `min J(p)` subject to `lo_i ≤ p_i ≤ hi_i` in the physical values `p = g(θ)`
//! ([`crate::GainStructure::physical_values`]):
//!
//! ```text
//! d_i = (clamp(p_i − S_i² ∂J/∂p_i, lo_i, hi_i) − p_i) / S_i,     max_i |d_i| ≤ tolerance
//! ```
//!
//! the projected steepest-descent step in the variables `p_i / S_i`. An interior parameter
//! passes when `|S_i ∂J/∂p_i| ≤ tolerance`; one on its lower bound passes when
//! `∂J/∂p_i ≥ 0` (its bound multiplier `ν_i = ∂J/∂p_i` is nonnegative), one on its upper bound
//! when `∂J/∂p_i ≤ 0`; complementarity holds by construction (a parameter off its bound has no
//! multiplier). Fixed parameters ([`crate::Transform::Fixed`]) are not free and are skipped.
//!
//! ## Scales
//! `S_i = max(|p_i|, |g_i(θ_i ± s_i) − p_i|, NATURAL_SCALE_FLOOR · N_i)` with `s_i` the
//! optimizer's scale of `θ_i` and `N_i` the parameter's natural size from the plant
//! ([`crate::Problem::natural_scales`]: the change of `p_i` whose feedback term `B2 ΔF C2` is as
//! large as `A`). The first two terms are the size of the parameter and of one optimizer unit
//! (for `p = θ²` with `s = |θ|`, `S = 3p`, so a stop that passes the scaled gradient test
//! `|s ∂J/∂θ| = 2p |∂J/∂p| ≤ tol` passes this one with room to spare); the third keeps a
//! parameter that sits at zero, or starts at `1e-11`, from getting a vanishing scale that would
//! make every gradient look small.

use crate::structure::{GainStructure, Transform};

/// Which side of its range a parameter sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BoundSide {
    /// At its lower bound.
    Lower,
    /// At its upper bound.
    Upper,
}

/// Fraction of the natural size `N_i` below which no physical scale `S_i` falls (module docs).
pub const NATURAL_SCALE_FLOOR: f64 = 1e-3;

/// A parameter within `ACTIVE_BOUND_TOLERANCE · S_i` of a bound is reported on it
/// ([`Stationarity::bounds`]).
pub const ACTIVE_BOUND_TOLERANCE: f64 = 1e-6;

/// A parameter that fails the test within `LIFT_BAND · S_i` of a bound with its gradient
/// pointing into the range is moved off the bound by the driver (it may be held there by the
/// stationary map, not by the cost).
pub const LIFT_BAND: f64 = 1e-2;

/// The projected-gradient test at one point (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Stationarity {
    /// `∂J/∂p_i` in the physical units of each parameter (N/m, N s/m, ...).
    pub physical_gradient: Vec<f64>,
    /// The physical values `p_i`.
    pub values: Vec<f64>,
    /// The scales `S_i` (physical units).
    pub scales: Vec<f64>,
    /// The bound each parameter sits on (within [`ACTIVE_BOUND_TOLERANCE`]` · S_i`), if any.
    pub bounds: Vec<Option<BoundSide>>,
    /// Bound multipliers `ν_i`: `∂J/∂p_i` on a lower bound, `−∂J/∂p_i` on an upper one, 0 off
    /// the bounds. Nonnegative at a KKT point.
    pub multipliers: Vec<f64>,
    /// The scaled projected steps `d_i` (0 for fixed parameters).
    pub projected_step: Vec<f64>,
    /// `max_i |d_i|`.
    pub measure: f64,
    /// The threshold the measure was tested against.
    pub tolerance: f64,
}

impl Stationarity {
    /// `true` when the projected-gradient test holds (`measure ≤ tolerance`).
    pub fn holds(&self) -> bool {
        self.measure <= self.tolerance
    }

    /// The parameters that fail the test near a bound (within [`LIFT_BAND`]` · S_i`) with the
    /// gradient pointing into the range: candidates to be moved off the bound.
    pub fn stuck_on_bounds(&self, structure: &dyn GainStructure) -> Vec<(usize, BoundSide)> {
        let mut out = Vec::new();
        for i in 0..self.values.len() {
            if self.projected_step[i].abs() <= self.tolerance {
                continue;
            }
            let (lo, hi) = structure.transform(i).range();
            let (p, s) = (self.values[i], self.scales[i]);
            if p - lo <= LIFT_BAND * s && self.projected_step[i] > 0.0 {
                out.push((i, BoundSide::Lower));
            } else if hi - p <= LIFT_BAND * s && self.projected_step[i] < 0.0 {
                out.push((i, BoundSide::Upper));
            }
        }
        out
    }
}

/// The physical scale `S_i` of parameter `i` at `theta` (module docs), from the optimizer's
/// scale `s_i` of `θ_i` and the natural size `natural_i` (0 or non-finite when unknown).
pub fn physical_scale(t: Transform, theta_i: f64, s_i: f64, natural_i: f64) -> f64 {
    let p = t.apply(theta_i);
    let mut s = p.abs();
    if s_i.is_finite() && s_i > 0.0 {
        s = s
            .max((t.apply(theta_i + s_i) - p).abs())
            .max((t.apply(theta_i - s_i) - p).abs());
    }
    if natural_i.is_finite() && natural_i > 0.0 {
        s = s.max(NATURAL_SCALE_FLOOR * natural_i);
    }
    if s.is_finite() && s > 0.0 {
        s
    } else {
        1.0
    }
}

/// The step `Δθ` (principal branch of the map) that moves parameter value `p` by about
/// `physical` towards the inside of its range: the optimizer scale of `θ` that matches a
/// physical scale (for `θ²` at `p = 0`, `√physical`). `fallback` where the map cannot be
/// inverted or the step vanishes.
pub fn theta_scale(t: Transform, p: f64, physical: f64, fallback: f64) -> f64 {
    let (lo, hi) = t.range();
    let target = if p + physical <= hi {
        p + physical
    } else if p - physical >= lo {
        p - physical
    } else {
        0.5 * (lo + hi)
    };
    match (t.inverse(target), t.inverse(p)) {
        (Ok(a), Ok(b)) if (a - b).abs().is_finite() && a != b => (a - b).abs(),
        _ => fallback,
    }
}

/// The projected-gradient test at `theta` (module docs) from the physical gradient, the
/// optimizer's scales of `θ` and the natural sizes of the parameters (`None`: unknown).
pub fn stationarity(
    structure: &dyn GainStructure,
    theta: &[f64],
    physical_gradient: Vec<f64>,
    theta_scales: &[f64],
    natural: Option<&[f64]>,
    tolerance: f64,
) -> Stationarity {
    let n = theta.len();
    let mut values = vec![0.0; n];
    let mut scales = vec![1.0; n];
    let mut bounds = vec![None; n];
    let mut multipliers = vec![0.0; n];
    let mut projected_step = vec![0.0; n];
    let mut measure = 0.0f64;
    let physical = structure.physical_values(theta);
    for i in 0..n {
        let t = structure.transform(i);
        let p = physical
            .get(i)
            .copied()
            .unwrap_or_else(|| t.apply(theta[i]));
        values[i] = p;
        let nat = natural.and_then(|v| v.get(i).copied()).unwrap_or(0.0);
        let s = physical_scale(
            t,
            theta[i],
            theta_scales.get(i).copied().unwrap_or(1.0),
            nat,
        );
        scales[i] = s;
        if t == Transform::Fixed {
            continue;
        }
        let g = physical_gradient[i];
        let (lo, hi) = t.range();
        if p - lo <= ACTIVE_BOUND_TOLERANCE * s {
            bounds[i] = Some(BoundSide::Lower);
            multipliers[i] = g;
        } else if hi - p <= ACTIVE_BOUND_TOLERANCE * s {
            bounds[i] = Some(BoundSide::Upper);
            multipliers[i] = -g;
        }
        let d = if g.is_finite() {
            ((p - s * s * g).clamp(lo, hi) - p) / s
        } else {
            f64::INFINITY
        };
        projected_step[i] = d;
        measure = measure.max(d.abs());
    }
    Stationarity {
        physical_gradient,
        values,
        scales,
        bounds,
        multipliers,
        projected_step,
        measure,
        tolerance,
    }
}
