//! Dense BFGS with a Wolfe line search that treats a destabilizing step (`J = +∞`) as too long.
//!
//! ## Why not `argmin`
//! `argmin` 0.11 supports neither nalgebra 0.35 nor faer 0.24 (its math back ends pin older
//! versions), and its line searches do not treat an infinite cost as "step too long": they need
//! finite function values at every trial point. The problems here have 4-100 parameters, so a
//! dense BFGS of ~200 lines is simpler than an adapter layer.
//!
//! ## Scaling
//! The optimizer works in scaled variables `ξ_i = θ_i / s_i` with, by default
//! ([`Scaling::Start`]), `s_i = |θ0_i|` (for `θ0_i = 0` the median of the nonzero `|θ0_j|`,
//! or 1 when all are zero). Suspension stiffnesses of
//! `2e4 N/m` and dampings of `1.5e3 N s/m` then all start at `|ξ_i| = 1`, and `∂J/∂ξ_i =
//! s_i ∂J/∂θ_i` measures the change of `J` per *relative* change of the parameter, so the
//! identity is a sensible first inverse-Hessian and one gradient tolerance fits every parameter.
//!
//! ## Stopping rules (checked in this order at every accepted point)
//! 1. [`Termination::GradientTolerance`]: `max_i |∂J/∂ξ_i| ≤ gradient_tolerance · max(1, |J|)`
//!    (scale-aware, default `1e-8`: converges to the true stationary point).
//! 2. [`Termination::PaperGradientTolerance`]: every `|∂J/∂θ_i| < tol` with `θ` in the
//!    structure's units (the paper's rule with `tol = 1e-4`; off by default because it is loose
//!    in N/m and N s/m).
//! 3. [`Termination::RelativeDecrease`]: `J_prev − J ≤ relative_decrease_tolerance · max(1, |J|)`.
//! 4. [`Termination::StepTolerance`]: `‖Δξ‖∞ ≤ step_tolerance · max(1, ‖ξ‖∞)`.
//! 5. Limits: iterations, evaluations, wall-clock time.
//!
//! The line search finds a step satisfying the strong Wolfe conditions (bracketing and zoom,
//! Nocedal & Wright, Algorithms 3.5-3.6). Trial points are evaluated cost-only; the gradient is
//! computed only at points that already satisfy sufficient decrease (where the curvature
//! condition must be checked), reusing that point's Schur factorization. An infinite cost puts
//! an upper bound on the bracket and the step is bisected. If the evaluation cap of a line search
//! is reached with a sufficient-decrease point in hand, that point is accepted (weak step);
//! BFGS updates are skipped when `yᵀs ≤ 1e-10 ‖s‖ ‖y‖` (curvature safeguard), and a failed line
//! search along a quasi-Newton direction is retried once along steepest descent. Close to the
//! minimizer, where the change of `J` drops below its round-off, a trial point is also accepted
//! under the approximate Wolfe conditions of Hager & Zhang (cost within `1e-10 |J|`, slope
//! condition on `φ'`), so the tight gradient tolerance stays reachable; three such steps in a
//! row end the run as [`Termination::RelativeDecrease`].
//!
//! ## Warm starts
//! Sweeps (speeds, weights) converge fastest when each run starts from the previous optimum
//! *and* its inverse Hessian: pass [`Outcome::inverse_hessian`] as
//! [`Settings::initial_inverse_hessian`] (both in the units of `θ`). On the full car's 36-speed
//! sweep this needs 227 evaluations instead of 494 (θ only) or 698 (cold starts), measured with
//! `initial_step` 0.1; 226 with the current default (`bfgs_counts` example).
//!
//! ## Iteration 0
//! The start is evaluated with its gradient; an infinite cost there is
//! [`H2Error::InfiniteStartCost`]. [`bfgs`] is the bare loop; front ends call the driver
//! [`crate::optimize`], which checks the start's stability (and can search a stabilizing one),
//! lifts `θ²` parameters off zero and restarts after a stall.

mod inverse_hessian;
mod line_search;

use crate::evaluator::Objective;
use crate::start::StabilizingStart;
use crate::{H2Error, Result};
use inverse_hessian::InverseHessian;
use line_search::{dot, inf_norm, line_search, Ctx, LineSearch};
use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A shared stop flag for a running optimization (Ctrl-C in the CLI, `KeyboardInterrupt` in
/// Python, a GUI's cancel button). Clones share one flag. [`bfgs`] checks it before every cost
/// evaluation; once triggered the run ends at the best point accepted so far with
/// [`Termination::Interrupted`] (a line search in progress keeps its best sufficient-decrease
/// point), and the driver starts no restart.
#[derive(Debug, Clone, Default)]
pub struct Interrupt(Arc<AtomicBool>);

impl Interrupt {
    /// A new, untriggered flag.
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks every run holding a clone of this flag to stop (safe from a signal handler's thread).
    pub fn trigger(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// `true` once [`Interrupt::trigger`] was called (and not [`Interrupt::reset`] since).
    pub fn is_triggered(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
    /// Clears the flag, so the next run is not stopped at once.
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }
}

/// Two interrupts are equal when they share one flag.
impl PartialEq for Interrupt {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// How the optimization variables are scaled: `θ_i = s_i ξ_i`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Scaling {
    /// `s_i = |θ0_i|`; for `θ0_i = 0` the median of the nonzero `|θ0_j|` (1 when all are zero).
    /// The default. (Filling zeros with 1 would leave, e.g., the off-diagonal entries of a full
    /// suspension gain started from a passive one 1e4 times too small: measured on the 28-state
    /// full car, 500+ iterations instead of ~250.)
    Start,
    /// No scaling: `s_i = 1`.
    Unit,
    /// Given positive finite scales, one per parameter.
    Custom(Vec<f64>),
}

/// Optimizer settings. Build with [`Settings::default`] and change fields; validated when the
/// optimizer starts ([`Settings::validate`]). With the `serde` feature they (de)serialize as one
/// table of optional keys over a `stop = "tight" | "paper"` preset (the CLI's `[optimizer]`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Settings {
    /// Scale-aware gradient tolerance: stop when `max_i |∂J/∂ξ_i| ≤ tol · max(1, |J|)` in the
    /// scaled variables. Default `1e-8`. `0` disables it. The driver ([`crate::optimize`])
    /// also confirms such a stop with the scales of the end point (see [`crate::driver`]).
    pub gradient_tolerance: f64,
    /// The paper's rule: stop when every `|∂J/∂θ_i| < tol` (`θ` unscaled). Default `None`;
    /// the paper uses `Some(1e-4)`.
    pub paper_gradient_tolerance: Option<f64>,
    /// Stop when `J_prev − J ≤ tol · max(1, |J|)`. Default `1e-15`. `0` disables it except for
    /// no decrease at all.
    pub relative_decrease_tolerance: f64,
    /// Stop when `‖Δξ‖∞ ≤ tol · max(1, ‖ξ‖∞)`. Default `1e-12`.
    pub step_tolerance: f64,
    /// Maximum number of BFGS iterations. Default 500.
    pub max_iterations: usize,
    /// Maximum number of cost evaluations (closed-loop factorizations). Default 10 000.
    pub max_evaluations: usize,
    /// Maximum cost evaluations in one line search. Default 40.
    pub max_line_search_evaluations: usize,
    /// Optional wall-clock limit, checked once per iteration. Default `None`.
    pub time_limit: Option<Duration>,
    /// Variable scaling. Default [`Scaling::Start`].
    pub scaling: Scaling,
    /// Length (in scaled variables, `‖Δξ‖∞`) of the first trial step along steepest descent
    /// (and after every reset to steepest descent). Default `2.0`: the first trial may change a
    /// parameter by 200 % of its starting value; a trial that destabilizes the loop or does not
    /// decrease `J` enough is cut back by the line search, and the first accepted step sets the
    /// Shanno–Phua scale of the inverse Hessian. Measured from the nominal designs (evaluations
    /// / iterations): 28-state full car at 30 m/s 17/15 instead of 19/18 with `0.1`; its
    /// 32-parameter active design 55/53 instead of 115/114; quarter, half and three-axle cars
    /// 0-20 % fewer evaluations. A small first step gives BFGS a poor first curvature pair.
    pub initial_step: f64,
    /// Sufficient-decrease constant `c1` of the Wolfe conditions. Default `1e-4`.
    pub wolfe_c1: f64,
    /// Curvature constant `c2` of the strong Wolfe conditions. Default `0.9`.
    pub wolfe_c2: f64,
    /// Keep the per-iteration history in the [`Outcome`]. Default `true`.
    pub record_history: bool,
    /// Warm start of the inverse Hessian, in the units of `θ` (`n x n`), e.g.
    /// [`Outcome::inverse_hessian`] of a neighbouring problem in a sweep. Default `None`
    /// (identity in the scaled variables, rescaled after the first step).
    pub initial_inverse_hessian: Option<DMatrix<f64>>,
    /// Driver ([`crate::optimize`]): search a stabilizing start ([`crate::find_stabilizing_start`])
    /// when the given one is not stable, instead of failing with [`H2Error::NotStabilizing`].
    /// Default `false`. Ignored by the bare [`bfgs`].
    pub find_stabilizing_start: bool,
    /// Driver ([`crate::optimize`]): BFGS restarts after a stall (step or line-search failure
    /// short of a stationary point), within the same budgets. Default 2. Ignored by the bare
    /// [`bfgs`].
    pub max_restarts: usize,
    /// A stop flag checked before every cost evaluation ([`Interrupt`]). Default `None`. Not
    /// part of the serialized settings.
    pub interrupt: Option<Interrupt>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            gradient_tolerance: 1e-8,
            paper_gradient_tolerance: None,
            relative_decrease_tolerance: 1e-15,
            step_tolerance: 1e-12,
            max_iterations: 500,
            max_evaluations: 10_000,
            max_line_search_evaluations: 40,
            time_limit: None,
            scaling: Scaling::Start,
            initial_step: 2.0,
            wolfe_c1: 1e-4,
            wolfe_c2: 0.9,
            record_history: true,
            initial_inverse_hessian: None,
            find_stabilizing_start: false,
            max_restarts: 2,
            interrupt: None,
        }
    }
}

fn bad(field: &'static str, reason: impl Into<String>) -> H2Error {
    H2Error::InvalidSettings {
        field,
        reason: reason.into(),
    }
}

impl Settings {
    /// The paper's stopping rule (every `|∂J/∂θ_i| < 1e-4`) in addition to the defaults.
    pub fn paper() -> Self {
        Self {
            paper_gradient_tolerance: Some(1e-4),
            ..Self::default()
        }
    }

    /// Checks every field (and the scales' length against `n_params`).
    pub fn validate(&self, n_params: usize) -> Result<()> {
        let nonneg = |field, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(field, format!("must be finite and >= 0, got {v}")))
            }
        };
        nonneg("gradient_tolerance", self.gradient_tolerance)?;
        nonneg(
            "relative_decrease_tolerance",
            self.relative_decrease_tolerance,
        )?;
        nonneg("step_tolerance", self.step_tolerance)?;
        if let Some(t) = self.paper_gradient_tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(bad(
                    "paper_gradient_tolerance",
                    format!("must be finite and > 0, got {t}"),
                ));
            }
        }
        if self.max_iterations == 0 {
            return Err(bad("max_iterations", "must be at least 1"));
        }
        if self.max_evaluations < 2 {
            return Err(bad("max_evaluations", "must be at least 2"));
        }
        if self.max_line_search_evaluations < 2 {
            return Err(bad("max_line_search_evaluations", "must be at least 2"));
        }
        if !(self.initial_step.is_finite() && self.initial_step > 0.0) {
            return Err(bad(
                "initial_step",
                format!("must be finite and > 0, got {}", self.initial_step),
            ));
        }
        if !(self.wolfe_c1 > 0.0 && self.wolfe_c1 < self.wolfe_c2 && self.wolfe_c2 < 1.0) {
            return Err(bad(
                "wolfe_c1/wolfe_c2",
                format!(
                    "need 0 < c1 < c2 < 1, got c1 = {}, c2 = {}",
                    self.wolfe_c1, self.wolfe_c2
                ),
            ));
        }
        if let Some(h) = &self.initial_inverse_hessian {
            if h.shape() != (n_params, n_params) {
                return Err(bad(
                    "initial_inverse_hessian",
                    format!(
                        "is {}x{}, expected {n_params}x{n_params}",
                        h.nrows(),
                        h.ncols()
                    ),
                ));
            }
            if h.iter().any(|v| !v.is_finite()) {
                return Err(bad("initial_inverse_hessian", "has a non-finite entry"));
            }
        }
        if let Scaling::Custom(s) = &self.scaling {
            if s.len() != n_params {
                return Err(bad(
                    "scaling",
                    format!("{} scales for {n_params} parameters", s.len()),
                ));
            }
            if let Some(i) = s.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(bad(
                    "scaling",
                    format!("scale {i} is {}, must be finite and > 0", s[i]),
                ));
            }
        }
        Ok(())
    }
}

/// Why the optimizer stopped. Not an error: every outcome carries the best point found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Termination {
    /// The scale-aware gradient criterion held.
    GradientTolerance,
    /// The paper's criterion (every `|∂J/∂θ_i| < tol`) held.
    PaperGradientTolerance,
    /// The cost no longer decreased by more than the relative tolerance.
    RelativeDecrease,
    /// The step became smaller than the step tolerance.
    StepTolerance,
    /// The iteration limit was reached.
    MaxIterations,
    /// The evaluation limit was reached.
    MaxEvaluations,
    /// The wall-clock limit was reached.
    TimeLimit,
    /// No acceptable step was found, even along steepest descent.
    LineSearchFailed,
    /// [`Settings::interrupt`] was triggered; the outcome is the best point accepted so far.
    Interrupted,
    /// Driver ([`crate::optimize`]) only: the run stalled (no acceptable step, no step or no
    /// decrease left) at a point whose
    /// closed loop is within a small band of the stability rule's threshold
    /// ([`crate::driver::BOUNDARY_BAND`]): the infimum lies on the stability boundary (e.g. a
    /// spring driven to zero) and every step beyond is unstable. The outcome is the best stable
    /// point found; not a stationary point ([`Termination::is_converged`] is `false`).
    StabilityBoundary,
    /// Driver ([`crate::optimize`]) only: the optimizer's own gradient test held in `θ`, but the
    /// first-order optimality test in the physical parameters ([`crate::kkt`]: the projected
    /// gradient with the bounds' multipliers) fails and neither lifting parameters off their
    /// bounds nor a rescaled restart fixed it. Not converged; [`Outcome::stationarity`] says
    /// which parameters fail.
    NotStationary,
}

impl Termination {
    /// `true` for the gradient criteria (a stationary point to the tolerance).
    pub fn is_converged(&self) -> bool {
        matches!(
            self,
            Termination::GradientTolerance | Termination::PaperGradientTolerance
        )
    }
}

/// One accepted iterate (iteration 0 is the start).
#[derive(Debug, Clone, PartialEq)]
pub struct IterationInfo {
    /// Iteration number.
    pub iteration: usize,
    /// Cost `J`.
    pub cost: f64,
    /// `max_i |∂J/∂θ_i|` (unscaled, the paper's measure).
    pub gradient_inf: f64,
    /// `max_i |∂J/∂ξ_i|` (scaled variables).
    pub scaled_gradient_inf: f64,
    /// `‖Δξ‖∞` of the step that led here (0 at iteration 0).
    pub step_inf: f64,
    /// Line-search step length `α` (0 at iteration 0).
    pub step_length: f64,
    /// Cost evaluations so far.
    pub evaluations: usize,
    /// Time since the start.
    pub elapsed: Duration,
}

/// Result of [`bfgs`] and of the driver [`crate::optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Final parameters `θ`: the best point found (up to round-off: an approximate-Wolfe step
    /// may raise `J` by at most `1e-10 |J|`).
    pub theta: Vec<f64>,
    /// Objective `J(θ)`.
    pub cost: f64,
    /// `√J` (the H2 norm for a single plant).
    pub h2_norm: f64,
    /// `∂J/∂θ` at `θ`.
    pub gradient: Vec<f64>,
    /// The scales `s_i` used (`θ_i = s_i ξ_i`).
    pub scales: Vec<f64>,
    /// BFGS iterations performed (over all restarts).
    pub iterations: usize,
    /// Cost evaluations (closed-loop factorizations).
    pub evaluations: usize,
    /// Gradient evaluations (each one extra Lyapunov solve).
    pub gradient_evaluations: usize,
    /// BFGS updates skipped by the curvature safeguard.
    pub skipped_updates: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// Accepted iterates (empty when `record_history` is off); a restart appends its own,
    /// numbered from 0 again.
    pub history: Vec<IterationInfo>,
    /// BFGS restarts after a stall ([`crate::optimize`]; 0 for the bare [`bfgs`]). Their
    /// iterations and evaluations are included above.
    pub restarts: usize,
    /// The start search's result when the driver had to search a stabilizing start.
    pub start_search: Option<StabilizingStart>,
    /// Parameters moved off a bound their map could not leave (the driver's lifts,
    /// [`crate::driver`] step 6; 0 for the bare [`bfgs`]).
    pub lifts: usize,
    /// The driver's optimality test in the physical parameters at `theta` ([`crate::kkt`]);
    /// `None` for the bare [`bfgs`], an interrupted run or an infinite cost.
    pub stationarity: Option<crate::kkt::Stationarity>,
    /// The final BFGS inverse-Hessian approximation in the units of `θ` (`S H_ξ S` with
    /// `S = diag(scales)`); pass it as [`Settings::initial_inverse_hessian`] to warm-start a
    /// neighbouring problem.
    pub inverse_hessian: DMatrix<f64>,
}

impl Outcome {
    /// Physical parameter values at the optimum, `θ` mapped through `structure`
    /// ([`crate::GainStructure::physical_values`]).
    pub fn values(&self, structure: &dyn crate::GainStructure) -> Vec<f64> {
        structure.physical_values(&self.theta)
    }
    /// The gain `F(θ)` at the optimum for `structure`.
    pub fn gain(&self, structure: &dyn crate::GainStructure) -> Result<DMatrix<f64>> {
        structure.gain(&self.theta)
    }
}

/// Floor of the [`Scaling::Start`] scales relative to the largest start magnitude: no scale is
/// below `SCALE_FLOOR · max_j |θ0_j|`. A start entry of 1e-11 beside entries of order 1 would
/// otherwise get the scale 1e-11 and be frozen (`∂J/∂ξ_i = s_i ∂J/∂θ_i ≈ 0` passes the gradient
/// test at any `θ`). The suspension problems (scales within a factor 20 of
/// each other) are not affected.
pub const SCALE_FLOOR: f64 = 1e-3;

/// The default scales of [`Scaling::Start`]: `|θ0_i|`, and for zero entries the median of the
/// nonzero `|θ0_j|` (1 when all are zero); every scale at least [`SCALE_FLOOR`] times the
/// largest `|θ0_j|`.
pub fn start_scales(theta0: &[f64]) -> Vec<f64> {
    let mut nz: Vec<f64> = theta0
        .iter()
        .filter(|v| **v != 0.0)
        .map(|v| v.abs())
        .collect();
    nz.sort_by(f64::total_cmp);
    let fill = if nz.is_empty() { 1.0 } else { nz[nz.len() / 2] };
    let floor = SCALE_FLOOR * nz.last().copied().unwrap_or(0.0);
    theta0
        .iter()
        .map(|t| if *t == 0.0 { fill } else { t.abs().max(floor) })
        .collect()
}

/// The checks every run starts with (bare loop and driver): a non-empty structure, valid
/// settings, `θ0` of the right length.
pub(crate) fn check_run(n: usize, theta0: &[f64], settings: &Settings) -> Result<()> {
    if n == 0 {
        return Err(H2Error::EmptyStructure);
    }
    settings.validate(n)?;
    if theta0.len() != n {
        return Err(H2Error::ParameterCount {
            expected: n,
            got: theta0.len(),
        });
    }
    Ok(())
}

/// `Some` termination when the gradient test of `settings` passes at cost `f` with gradients
/// `g_theta` (in `θ`) and `g_xi` (scaled variables).
fn gradient_converged(
    settings: &Settings,
    f: f64,
    g_theta: &[f64],
    g_xi: &[f64],
) -> Option<Termination> {
    if inf_norm(g_xi) <= settings.gradient_tolerance * f.abs().max(1.0) {
        return Some(Termination::GradientTolerance);
    }
    if let Some(t) = settings.paper_gradient_tolerance {
        if g_theta.iter().all(|g| g.abs() < t) {
            return Some(Termination::PaperGradientTolerance);
        }
    }
    None
}

/// `Some` termination when a budget of `settings` is spent (iterations, time since `start`,
/// evaluations) or the run was interrupted, checked before each iteration.
fn budget_stop(
    settings: &Settings,
    iterations: usize,
    evaluations: usize,
    start: Instant,
) -> Option<Termination> {
    if iterations >= settings.max_iterations {
        return Some(Termination::MaxIterations);
    }
    if let Some(limit) = settings.time_limit {
        if start.elapsed() >= limit {
            return Some(Termination::TimeLimit);
        }
    }
    if evaluations >= settings.max_evaluations {
        return Some(Termination::MaxEvaluations);
    }
    if settings
        .interrupt
        .as_ref()
        .is_some_and(Interrupt::is_triggered)
    {
        return Some(Termination::Interrupted);
    }
    None
}

/// One BFGS step's search: the direction `p = −H g` (reset to steepest descent if it is not a
/// descent one) and a line search along it, retried once from the identity `H` when it fails.
/// `Ok(Ok((alpha, f, approx)))` for an accepted step (the new gradients in `new_g_theta`,
/// `new_g_xi`), `Ok(Err(t))` when the run stops (a budget hit inside the line search, or
/// [`Termination::LineSearchFailed`]).
fn search_step(
    ctx: &mut Ctx<'_, '_>,
    h: &mut InverseHessian,
    xi: &[f64],
    g_xi: &[f64],
    f: f64,
    p: &mut [f64],
    new_g_theta: &mut [f64],
    new_g_xi: &mut [f64],
) -> Result<std::result::Result<(f64, f64, bool), Termination>> {
    let mut result = None;
    for attempt in 0..2 {
        if attempt == 1 {
            if h.is_identity() {
                break;
            }
            h.reset();
        }
        h.direction(g_xi, p);
        let mut dphi0 = dot(g_xi, p);
        if !(dphi0 < 0.0 && dphi0.is_finite()) {
            h.reset();
            for i in 0..p.len() {
                p[i] = -g_xi[i];
            }
            dphi0 = -dot(g_xi, g_xi);
        }
        let alpha0 = if h.is_identity() {
            ctx.settings.initial_step / inf_norm(p).max(f64::MIN_POSITIVE)
        } else {
            1.0
        };
        match line_search(ctx, xi, p, f, dphi0, alpha0, new_g_theta, new_g_xi)? {
            LineSearch::Step {
                alpha,
                f: fnew,
                approx,
            } => {
                result = Some((alpha, fnew, approx));
                break;
            }
            LineSearch::Failed { limit: Some(t) } => return Ok(Err(t)),
            LineSearch::Failed { limit: None } => {}
        }
    }
    Ok(result.ok_or(Termination::LineSearchFailed))
}

/// The scales of the optimization variables `ξ = θ / scale` for `settings.scaling`.
fn initial_scales(settings: &Settings, theta0: &[f64]) -> Vec<f64> {
    match &settings.scaling {
        Scaling::Start => start_scales(theta0),
        Scaling::Unit => vec![1.0; theta0.len()],
        Scaling::Custom(s) => s.clone(),
    }
}

/// A start `θ0` with a non-finite entry (for objectives that do not check it themselves) or an
/// infinite start cost `f` is an error.
fn check_start(theta0: &[f64], f: f64) -> Result<()> {
    if let Some(index) = theta0.iter().position(|v| !v.is_finite()) {
        return Err(H2Error::NonFiniteParameter {
            index,
            name: format!("theta[{index}]"),
            value: theta0[index],
        });
    }
    if !f.is_finite() {
        return Err(H2Error::InfiniteStartCost);
    }
    Ok(())
}

/// `Some` termination when an accepted step made too little progress: a cost `decrease` within
/// the relative tolerance (unless the step was an approximate-Wolfe one), three approximate
/// steps in a row (`approx_run`), or a step `step_inf` below the step tolerance at `xi`.
fn progress_stop(
    settings: &Settings,
    approx: bool,
    approx_run: usize,
    decrease: f64,
    f: f64,
    step_inf: f64,
    xi: &[f64],
) -> Option<Termination> {
    if (!approx && decrease <= settings.relative_decrease_tolerance * f.abs().max(1.0))
        || approx_run >= 3
    {
        return Some(Termination::RelativeDecrease);
    }
    if step_inf <= settings.step_tolerance * inf_norm(xi).max(1.0) {
        return Some(Termination::StepTolerance);
    }
    None
}

/// The bare BFGS loop: minimizes `objective` in scaled variables from the start `theta0`
/// (whose cost must be finite), calling `observer` at the start and after every accepted
/// iteration. Front ends call the driver [`crate::optimize`] instead, which adds the start
/// checks, the start search, the zero-start lift and the stall restarts.
///
/// Errors (bad input only): wrong length or non-finite `theta0`, invalid settings, an infinite
/// cost at the start ([`H2Error::InfiniteStartCost`]), numerical breakdown. Running out of
/// iterations, evaluations or time is an [`Outcome`] with the matching [`Termination`].
pub fn bfgs(
    objective: &mut dyn Objective,
    theta0: &[f64],
    settings: &Settings,
    observer: &mut dyn FnMut(&IterationInfo),
) -> Result<Outcome> {
    let start = Instant::now();
    let n = objective.n_params();
    check_run(n, theta0, settings)?;
    let scales = initial_scales(settings, theta0);
    let mut xi: Vec<f64> = theta0.iter().zip(&scales).map(|(t, s)| t / s).collect();
    let mut g_theta = vec![0.0; n];
    // The objective validates θ0 first (an Evaluator names the parameter); this catches
    // objectives that do not.
    let mut f = objective.cost_and_gradient(theta0, &mut g_theta)?;
    check_start(theta0, f)?;
    let mut ctx = Ctx {
        obj: objective,
        settings,
        scales,
        evaluations: 1,
        gradient_evaluations: 1,
        theta: theta0.to_vec(),
    };
    let mut g_xi: Vec<f64> = g_theta
        .iter()
        .zip(&ctx.scales)
        .map(|(g, s)| g * s)
        .collect();
    let mut h = match &settings.initial_inverse_hessian {
        Some(h0) => InverseHessian::from_theta_units(h0, &ctx.scales),
        None => InverseHessian::identity(n),
    };
    let mut history = Vec::new();
    let mut skipped = 0usize;
    let mut iterations = 0usize;
    let mut approx_run = 0usize;

    let mut info = IterationInfo {
        iteration: 0,
        cost: f,
        gradient_inf: inf_norm(&g_theta),
        scaled_gradient_inf: inf_norm(&g_xi),
        step_inf: 0.0,
        step_length: 0.0,
        evaluations: ctx.evaluations,
        elapsed: start.elapsed(),
    };
    observer(&info);
    if settings.record_history {
        history.push(info.clone());
    }

    let grad_converged =
        |f: f64, g_theta: &[f64], g_xi: &[f64]| gradient_converged(settings, f, g_theta, g_xi);

    let mut p = vec![0.0; n];
    let mut new_g_theta = vec![0.0; n];
    let mut new_g_xi = vec![0.0; n];
    let mut s = vec![0.0; n];
    let mut y = vec![0.0; n];

    let termination = 'outer: {
        if let Some(t) = grad_converged(f, &g_theta, &g_xi) {
            break 'outer t;
        }
        loop {
            if let Some(t) = budget_stop(settings, iterations, ctx.evaluations, start) {
                break 'outer t;
            }
            let (alpha, fnew, approx) = match search_step(
                &mut ctx,
                &mut h,
                &xi,
                &g_xi,
                f,
                &mut p,
                &mut new_g_theta,
                &mut new_g_xi,
            )? {
                Ok(step) => step,
                Err(t) => break 'outer t,
            };
            iterations += 1;
            for i in 0..n {
                s[i] = alpha * p[i];
                y[i] = new_g_xi[i] - g_xi[i];
                xi[i] += s[i];
            }
            // BFGS inverse-Hessian update with curvature safeguard.
            if !h.update(&s, &y) {
                skipped += 1;
            }
            let fold = f;
            f = fnew;
            g_theta.copy_from_slice(&new_g_theta);
            g_xi.copy_from_slice(&new_g_xi);
            let step_inf = inf_norm(&s);
            info = IterationInfo {
                iteration: iterations,
                cost: f,
                gradient_inf: inf_norm(&g_theta),
                scaled_gradient_inf: inf_norm(&g_xi),
                step_inf,
                step_length: alpha,
                evaluations: ctx.evaluations,
                elapsed: start.elapsed(),
            };
            observer(&info);
            if settings.record_history {
                history.push(info.clone());
            }
            if let Some(t) = grad_converged(f, &g_theta, &g_xi) {
                break 'outer t;
            }
            // Approximate-Wolfe steps (cost change within round-off) do not count as "no
            // decrease" unless three come in a row: the gradient is still informative there.
            approx_run = if approx { approx_run + 1 } else { 0 };
            if let Some(t) = progress_stop(settings, approx, approx_run, fold - f, f, step_inf, &xi)
            {
                break 'outer t;
            }
        }
    };

    let theta: Vec<f64> = xi.iter().zip(&ctx.scales).map(|(x, s)| x * s).collect();
    let inverse_hessian = h.into_theta_units(&ctx.scales);
    Ok(Outcome {
        cost: f,
        h2_norm: f.sqrt(),
        gradient: g_theta,
        scales: ctx.scales,
        iterations,
        evaluations: ctx.evaluations,
        gradient_evaluations: ctx.gradient_evaluations,
        skipped_updates: skipped,
        termination,
        history,
        inverse_hessian,
        theta,
        restarts: 0,
        lifts: 0,
        stationarity: None,
        start_search: None,
    })
}
