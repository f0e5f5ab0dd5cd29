//! The library driver: the optimization policy every front end shares.
//!
//! [`optimize`] wraps the bare BFGS loop ([`crate::optimizer::bfgs`]) in the policy that makes it
//! robust on suspension problems, so that the CLI's `optimize`, `sweep`, `paper` and `plant`
//! commands, the library's users and the Python package get the same optimizer:
//!
//! 1. **Zero-start lift.** A parameter whose zero is a stationary point of its
//!    parameterization ([`GainStructure::zero_is_stationary`], e.g. `k = θ²`) and that starts at
//!    exactly 0 could never move (`∂J/∂θ = 2θ ∂J/∂k = 0`): a full car started with zero dampers
//!    would stay undamped. Such parameters start at `1e-3` of their scale (value `1e-6` of its
//!    square), and the scales of the start (before the lift) are kept.
//! 2. **Start check and search.** The start must be stable by the workspace's one rule
//!    ([`crate::stability`]); otherwise the result is [`H2Error::NotStabilizing`], or, with
//!    [`Settings::find_stabilizing_start`], a Nelder–Mead search on the spectral abscissa
//!    ([`find_stabilizing_start`]) for a well-damped start (abscissa ≤ −1 1/s: from a barely
//!    stable start BFGS can slide to the stability boundary `k → 0` and stop there), falling
//!    back to the search's default target (−1e-3 1/s).
//! 3. **Stall restarts.** A stall short of a stationary point ([`Termination::StepTolerance`]
//!    or [`Termination::LineSearchFailed`]) is typically stale BFGS curvature in badly matched
//!    units, e.g. after a start from zero whose scales are 1 while the optimum has springs of
//!    1e4: the run restarts from where it stopped, rescaled to that point (no scale below 1e-3 of the previous one), with a fresh inverse
//!    Hessian, at most [`Settings::max_restarts`] times, within the original budgets
//!    (iterations, evaluations, time). Counts and history are merged into one [`Outcome`].
//! 4. **Gradient stops confirmed at the end point.** The gradient test runs in the variables
//!    scaled at the start; a parameter whose start scale was far too small could pass it
//!    without being optimal (issue 14, item 14). A [`Termination::GradientTolerance`] stop is
//!    accepted only when `max_i |s'_i ∂J/∂θ_i| ≤ CONFIRM_SLACK · tol · max(1, |J|)` also holds
//!    with the scales `s'` a restart there would use ([`CONFIRM_SLACK`] = 100; `s'` are
//!    `start_scales(θ)` of the end point, none below 1e-3 of the run's own scales);
//!    otherwise the run restarts there with those scales, like a stall (same budgets).
//! 5. **Stability boundary.** When the run still stalls ([`Termination::LineSearchFailed`],
//!    [`Termination::StepTolerance`] or [`Termination::RelativeDecrease`]) after its restarts and its best point is stable but within
//!    [`BOUNDARY_BAND`] margins of the stability rule's threshold, the infimum lies on the
//!    boundary of the stable set (e.g. a spring driven to zero leaves a rigid-body mode whose
//!    eigenvalue goes to 0 with it, while its contribution to `J` stays finite: every step
//!    further is unstable, so no line search can succeed): the outcome is
//!    [`Termination::StabilityBoundary`], with the best stable point found.

use crate::evaluator::{Evaluator, Objective};
use crate::multi::MultiModel;
use crate::optimizer::{
    bfgs, check_run, start_scales, IterationInfo, Outcome, Scaling, Settings, Termination,
};
use crate::stability::ClosedLoopStability;
use crate::start::{find_stabilizing_start, StartSearch};
use crate::structure::GainStructure;
use crate::{H2Error, Result};
use std::time::Instant;

/// Slack of the end-point confirmation of a gradient stop (module docs, step 4): the test with
/// the end point's scales may exceed the tolerance by this factor (the scales of the start and
/// of the end differ by ~10 % on the suspension problems; a frozen parameter misses it by
/// orders of magnitude).
pub const CONFIRM_SLACK: f64 = 100.0;

/// `true` when `out` ended on the gradient test but fails it with the end point's scales.
fn gradient_stop_unconfirmed(out: &Outcome, settings: &Settings) -> bool {
    if out.termination != Termination::GradientTolerance || settings.gradient_tolerance == 0.0 {
        return false;
    }
    let scales = restart_scales(out);
    let g = out
        .gradient
        .iter()
        .zip(&scales)
        .fold(0.0f64, |m, (g, s)| m.max((g * s).abs()));
    g > CONFIRM_SLACK * settings.gradient_tolerance * out.cost.abs().max(1.0)
}

/// The scales of a restart from `out.theta`: [`start_scales`] there, but none below
/// [`crate::optimizer::SCALE_FLOOR`] times the scale the run used (a parameter that went to
/// zero would otherwise get a vanishing scale and be frozen by the restart).
fn restart_scales(out: &Outcome) -> Vec<f64> {
    start_scales(&out.theta)
        .into_iter()
        .zip(&out.scales)
        .map(|(s, &old)| s.max(crate::optimizer::SCALE_FLOOR * old))
        .collect()
}

/// What the driver needs of a problem: the cost and gradient (BFGS), the closed loop's
/// stability (start check and search) and the gain structure (zero-start lift). Implemented by
/// [`Evaluator`] and [`MultiModel`].
pub trait Problem: Objective + ClosedLoopStability {
    /// The gain structure the parameters belong to.
    fn structure(&self) -> &dyn GainStructure;
}

impl Problem for Evaluator<'_> {
    fn structure(&self) -> &dyn GainStructure {
        self.gain_structure()
    }
}

impl Problem for MultiModel<'_> {
    fn structure(&self) -> &dyn GainStructure {
        self.gain_structure()
    }
}

/// Minimizes `problem` from `theta0` with the driver's policy (module docs). See
/// [`optimize_with_observer`].
pub fn optimize(problem: &mut dyn Problem, theta0: &[f64], settings: &Settings) -> Result<Outcome> {
    optimize_with_observer(problem, theta0, settings, &mut |_| {})
}

/// Minimizes `problem` from `theta0` with the driver's policy (module docs), calling `observer`
/// at every accepted iterate of every BFGS run.
///
/// Errors: invalid settings, wrong length or non-finite `theta0`, a start that is not stable
/// ([`H2Error::NotStabilizing`], unless `settings.find_stabilizing_start`), a failed search
/// ([`H2Error::NoStabilizingStart`]), an infinite cost at a stable start
/// ([`H2Error::InfiniteStartCost`]: a white-noise feedthrough), numerical breakdown.
/// Non-convergence is an [`Outcome`] with its [`Termination`].
pub fn optimize_with_observer(
    problem: &mut dyn Problem,
    theta0: &[f64],
    settings: &Settings,
    observer: &mut dyn FnMut(&IterationInfo),
) -> Result<Outcome> {
    let started = Instant::now();
    let n = problem.n_params();
    check_run(n, theta0, settings)?;
    if let Some(index) = theta0.iter().position(|v| !v.is_finite()) {
        return Err(H2Error::NonFiniteParameter {
            index,
            name: problem.structure().param_name(index),
            value: theta0[index],
        });
    }
    let mut start = theta0.to_vec();
    let mut settings = settings.clone();
    // 1. Zero-start lift.
    let zeros: Vec<usize> = {
        let s = problem.structure();
        (0..n)
            .filter(|&i| start[i] == 0.0 && s.zero_is_stationary(i))
            .collect()
    };
    if !zeros.is_empty() {
        let scales = match &settings.scaling {
            Scaling::Custom(sc) => sc.clone(),
            _ => start_scales(&start),
        };
        for &i in &zeros {
            start[i] = 1e-3 * scales[i];
        }
        settings.scaling = Scaling::Custom(scales);
    }
    // 2. Start check and search. BFGS evaluates the start first: a finite cost there means a
    // stable loop by the one rule, so the stability is computed (one more factorization) only
    // when the cost is infinite.
    let mut start_search = None;
    let mut out = match bfgs(problem, &start, &settings, observer) {
        Err(H2Error::InfiniteStartCost) => {
            let stability = problem.stability(&start)?;
            if stability.is_stable() {
                // Stable but infinite: a white-noise feedthrough D11 + D12 F D21 ≠ 0.
                return Err(H2Error::InfiniteStartCost);
            }
            if !settings.find_stabilizing_start {
                return Err(H2Error::NotStabilizing {
                    abscissa: stability.abscissa,
                });
            }
            let demanding = StartSearch {
                target: -1.0,
                ..StartSearch::default()
            };
            let found = find_stabilizing_start(problem, &start, &demanding)
                .or_else(|_| find_stabilizing_start(problem, &start, &StartSearch::default()))?;
            start.clone_from(&found.theta);
            start_search = Some(found);
            bfgs(problem, &start, &settings, observer)?
        }
        other => other?,
    };
    // 3. Stall restarts (and 4. unconfirmed gradient stops).
    for _ in 0..settings.max_restarts {
        let stalled = matches!(
            out.termination,
            Termination::StepTolerance | Termination::LineSearchFailed
        );
        if !(stalled || gradient_stop_unconfirmed(&out, &settings))
            || out.iterations >= settings.max_iterations
            || out.evaluations >= settings.max_evaluations
        {
            break;
        }
        let mut again = settings.clone();
        again.scaling = Scaling::Custom(restart_scales(&out));
        again.initial_inverse_hessian = None;
        again.max_iterations = settings.max_iterations - out.iterations;
        again.max_evaluations = settings.max_evaluations - out.evaluations;
        again.time_limit = settings
            .time_limit
            .map(|t| t.saturating_sub(started.elapsed()));
        if again.time_limit.is_some_and(|t| t.is_zero()) {
            out.termination = Termination::TimeLimit;
            break;
        }
        let next = bfgs(problem, &out.theta, &again, observer)?;
        // The restart accepts only descent steps: its end point is at least as good.
        let first = std::mem::replace(&mut out, next);
        out.iterations += first.iterations;
        out.evaluations += first.evaluations;
        out.gradient_evaluations += first.gradient_evaluations;
        out.skipped_updates += first.skipped_updates;
        out.restarts = first.restarts + 1;
        let mut history = first.history;
        history.append(&mut out.history);
        out.history = history;
    }
    // 5. A stall at the stability boundary is that, not a failure.
    if matches!(
        out.termination,
        Termination::StepTolerance | Termination::LineSearchFailed | Termination::RelativeDecrease
    ) && at_stability_boundary(problem, &out.theta)?
    {
        out.termination = Termination::StabilityBoundary;
    }
    out.start_search = start_search;
    Ok(out)
}

/// How close to the stability rule's threshold a stalled run must end to be reported as
/// [`Termination::StabilityBoundary`]: `α ≥ −BOUNDARY_BAND · margin`, `margin` the rule's
/// `NUMERICAL_MARGIN · n · ε · ‖Ac‖_F` ([`crate::stability`]), i.e. `α ≥ −1e6 · n · ε · ‖Ac‖_F`.
/// Measured on the half car (pitch) at 10 m/s (15 states, margin 1.9e-7 1/s): the rear-spring
/// mode has `α ≈ −4.9e-4 kr` (1/s, kr in N/m), so the band is a rear spring below ~0.4 N/m; the
/// run ends at kr = 4.3e-4 N/m, `α` = 1.1 margins
/// (`vehicle-models/tests/it/convergence.rs::boundary_optimum_reports_an_accurate_cost`).
pub const BOUNDARY_BAND: f64 = 1e3;

/// `true` when the closed loop at `theta` is stable but within [`BOUNDARY_BAND`] margins of the
/// rule's threshold.
fn at_stability_boundary(problem: &mut dyn Problem, theta: &[f64]) -> Result<bool> {
    let s = problem.stability(theta)?;
    Ok(s.is_stable() && s.abscissa >= -BOUNDARY_BAND * s.margin)
}
