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
//!    without being optimal. A [`Termination::GradientTolerance`] stop is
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
//! 6. **Optimality in the physical parameters** ([`crate::kkt`]). Every stop is tested by the
//!    projected-gradient condition in the physical values `p = g(θ)`, with each bound's own
//!    multiplier (a parameter on its lower bound is optimal only if `∂J/∂p ≥ 0`), not by a small
//!    gradient in `θ`: the maps of bounded parameters (eq. 36, `lo + θ²`, `θ²`) are stationary
//!    on their bounds, so `∂J/∂θ = 0` there whatever the cost does. A
//!    parameter that fails it on (or within [`crate::kkt::LIFT_BAND`] of) a bound with its
//!    gradient pointing into the range is **lifted**: moved [`crate::kkt::LIFT_BAND`]` · S` into
//!    the range (halved until the cost decreases), given the optimizer scale that matches its
//!    physical scale `S`, and the run continues (at most [`MAX_LIFT_ROUNDS`] times, within the
//!    budgets). A gradient stop that fails the test away from the bounds restarts once more
//!    with scales that match the physical ones (floored by the plant's natural sizes,
//!    [`Problem::natural_scales`]); a gradient stop that still fails is
//!    [`Termination::NotStationary`]. The test's result is [`Outcome::stationarity`].
//!
//! The start's scales ([`crate::Scaling::Start`]) are floored by [`crate::kkt::NATURAL_SCALE_FLOOR`]
//! times the parameters' natural sizes from the plant: a start whose entries are all ≈ 1e-11
//! would otherwise get scales of 1e-11 and pass the gradient test before its first step.

use crate::evaluator::{Evaluator, Objective};
use crate::kkt::{
    stationarity, theta_scale, BoundSide, Stationarity, LIFT_BAND, NATURAL_SCALE_FLOOR,
};
use crate::multi::MultiModel;
use crate::optimizer::{
    bfgs, check_run, start_scales, IterationInfo, Outcome, Scaling, Settings, Termination,
};
use crate::stability::ClosedLoopStability;
use crate::start::{find_stabilizing_start, StabilizingStart, StartSearch};
use crate::structure::{GainStructure, Transform};
use crate::{H2Error, Result};
use std::time::Instant;

/// Slack of the end-point confirmation of a gradient stop (module docs, step 4) and of the
/// optimality test in the physical parameters (step 6): the tests may exceed the optimizer's
/// tolerance by this factor (the scales of the start and of the end differ by ~10 % on the
/// suspension problems; a frozen parameter misses it by orders of magnitude).
pub const CONFIRM_SLACK: f64 = 100.0;

/// Most lift rounds (module docs, step 6) in one run.
pub const MAX_LIFT_ROUNDS: usize = 8;

/// `true` when `out` ended on the gradient test but fails it with the end point's scales.
fn gradient_stop_unconfirmed(out: &Outcome, settings: &Settings, floor: &[f64]) -> bool {
    if out.termination != Termination::GradientTolerance || settings.gradient_tolerance == 0.0 {
        return false;
    }
    let scales = restart_scales(out, floor);
    let g = out
        .gradient
        .iter()
        .zip(&scales)
        .fold(0.0f64, |m, (g, s)| m.max((g * s).abs()));
    g > CONFIRM_SLACK * settings.gradient_tolerance * out.cost.abs().max(1.0)
}

/// The scales of a restart from `out.theta`: [`start_scales`] there, but none below
/// [`crate::optimizer::SCALE_FLOOR`] times the scale the run used (a parameter that went to
/// zero would otherwise get a vanishing scale and be frozen by the restart), nor below `floor`
/// (the natural sizes in `θ` units, 0 where unknown).
fn restart_scales(out: &Outcome, floor: &[f64]) -> Vec<f64> {
    point_scales(&out.theta, floor)
        .into_iter()
        .zip(&out.scales)
        .zip(floor)
        .map(|((s, &old), &f)| s.max(crate::optimizer::SCALE_FLOOR * old).max(f))
        .collect()
}

/// The optimizer scales of a point `theta`: [`start_scales`], except that when every parameter
/// has a natural floor (`floor_i > 0`, from the plant) the floors replace the floor relative to
/// the largest entry ([`crate::optimizer::SCALE_FLOOR`]): a gain whose entries differ by
/// orders of magnitude for physical reasons (COMPleib AC18: columns of ~10 and ~1e-5) keeps
/// each entry's own size instead of 1e-3 of the largest.
fn point_scales(theta: &[f64], floor: &[f64]) -> Vec<f64> {
    if floor.is_empty() || floor.iter().any(|f| f.is_nan() || *f <= 0.0) {
        return start_scales(theta);
    }
    let mut nz: Vec<f64> = theta
        .iter()
        .filter(|v| **v != 0.0)
        .map(|v| v.abs())
        .collect();
    nz.sort_by(f64::total_cmp);
    let fill = if nz.is_empty() { 1.0 } else { nz[nz.len() / 2] };
    theta
        .iter()
        .zip(floor)
        .map(|(t, f)| if *t == 0.0 { fill } else { t.abs() }.max(*f))
        .collect()
}

/// What the driver needs of a problem: the cost and gradient (BFGS), the closed loop's
/// stability (start check and search) and the gain structure (zero-start lift, optimality
/// test). Implemented by [`Evaluator`] and [`MultiModel`].
pub trait Problem: Objective + ClosedLoopStability {
    /// The gain structure the parameters belong to.
    fn structure(&self) -> &dyn GainStructure;

    /// `J(θ)` and `∂J/∂p`, the gradient in the structure's physical values
    /// ([`GainStructure::physical_values`]), for the optimality test ([`crate::kkt`]); `grad`
    /// is zeroed when the cost is infinite. [`Evaluator`] and [`MultiModel`] compute it exactly
    /// from `∂J/∂F` ([`GainStructure::physical_gradient`]). The default divides `∂J/∂θ_i` by
    /// the map's derivative ([`GainStructure::transform`]) and, where that is 0 (a parameter on
    /// a bound), takes a one-sided difference of the cost into the parameter's range.
    fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        let j = self.cost_and_gradient(theta, grad)?;
        if !j.is_finite() {
            return Ok(j);
        }
        let mut probe = theta.to_vec();
        for i in 0..theta.len() {
            let t = self.structure().transform(i);
            let d = t.derivative(theta[i]);
            if t == Transform::Fixed {
                grad[i] = 0.0;
            } else if d != 0.0 && d.is_finite() {
                grad[i] /= d;
            } else {
                let p = t.apply(theta[i]);
                let (lo, hi) = t.range();
                let h = 1e-7 * p.abs().max(1e-3);
                let step = if p + h <= hi { h } else { -h.min(p - lo) };
                let Ok(th) = t.inverse(p + step) else {
                    grad[i] = 0.0;
                    continue;
                };
                probe[i] = th;
                let jp = self.cost(&probe)?;
                probe[i] = theta[i];
                grad[i] = if jp.is_finite() && step != 0.0 {
                    (jp - j) / step
                } else {
                    0.0
                };
            }
        }
        Ok(j)
    }

    /// The natural size of every parameter in its physical units (the change whose feedback
    /// term is as large as the plant's own dynamics, [`Evaluator::natural_scales`]), 0 where
    /// unknown; `None` (the default) when the problem cannot say. The driver floors its scales
    /// and the optimality test's with [`crate::kkt::NATURAL_SCALE_FLOOR`] times these.
    fn natural_scales(&mut self, theta: &[f64]) -> Result<Option<Vec<f64>>> {
        let _ = theta;
        Ok(None)
    }
}

impl Problem for Evaluator<'_> {
    fn structure(&self) -> &dyn GainStructure {
        self.gain_structure()
    }
    fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        Evaluator::cost_and_physical_gradient(self, theta, grad)
    }
    fn natural_scales(&mut self, theta: &[f64]) -> Result<Option<Vec<f64>>> {
        Evaluator::natural_scales(self, theta).map(Some)
    }
}

impl Problem for MultiModel<'_> {
    fn structure(&self) -> &dyn GainStructure {
        self.gain_structure()
    }
    fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        MultiModel::cost_and_physical_gradient(self, theta, grad)
    }
    fn natural_scales(&mut self, theta: &[f64]) -> Result<Option<Vec<f64>>> {
        MultiModel::natural_scales(self, theta).map(Some)
    }
}

/// The natural sizes of the parameters as floors of the optimizer's scales of `θ`
/// ([`NATURAL_SCALE_FLOOR`]` · N_i` mapped through each parameter's transform at `theta`), 0
/// where unknown.
fn theta_floors(structure: &dyn GainStructure, theta: &[f64], natural: Option<&[f64]>) -> Vec<f64> {
    (0..theta.len())
        .map(|i| {
            let n = natural.and_then(|v| v.get(i).copied()).unwrap_or(0.0);
            let t = structure.transform(i);
            if !(n > 0.0 && n.is_finite()) || t == Transform::Fixed {
                return 0.0;
            }
            theta_scale(t, t.apply(theta[i]), NATURAL_SCALE_FLOOR * n, 0.0)
        })
        .collect()
}

/// The tolerance of the optimality test for a run with `settings` at cost `cost`.
fn test_tolerance(settings: &Settings, cost: f64) -> f64 {
    let tol = if settings.gradient_tolerance > 0.0 {
        settings.gradient_tolerance
    } else {
        Settings::default().gradient_tolerance
    };
    CONFIRM_SLACK * tol * cost.abs().max(1.0)
}

/// The optimality test ([`crate::kkt`]) at `out.theta`, or `None` where the cost is infinite.
fn test_point(
    problem: &mut dyn Problem,
    out: &Outcome,
    settings: &Settings,
    natural: Option<&[f64]>,
) -> Result<Option<Stationarity>> {
    let mut g = vec![0.0; out.theta.len()];
    let j = problem.cost_and_physical_gradient(&out.theta, &mut g)?;
    if !j.is_finite() {
        return Ok(None);
    }
    Ok(Some(stationarity(
        problem.structure(),
        &out.theta,
        g,
        &out.scales,
        natural,
        test_tolerance(settings, j),
    )))
}

/// The remaining budget of a run that started at `started` and has spent `out`'s counts, as
/// settings for one more BFGS run with `scales`, or the limit that is spent.
fn remaining(
    settings: &Settings,
    out: &Outcome,
    started: Instant,
    scales: Vec<f64>,
) -> std::result::Result<Settings, Termination> {
    if out.iterations >= settings.max_iterations {
        return Err(Termination::MaxIterations);
    }
    if out.evaluations >= settings.max_evaluations {
        return Err(Termination::MaxEvaluations);
    }
    let time_limit = settings
        .time_limit
        .map(|t| t.saturating_sub(started.elapsed()));
    if time_limit.is_some_and(|t| t.is_zero()) {
        return Err(Termination::TimeLimit);
    }
    let mut again = settings.clone();
    again.scaling = Scaling::Custom(scales);
    again.initial_inverse_hessian = None;
    again.max_iterations = settings.max_iterations - out.iterations;
    again.max_evaluations = settings.max_evaluations - out.evaluations;
    again.time_limit = time_limit;
    Ok(again)
}

/// `next` continued from `first`: counts and history merged, one more restart.
fn merge(first: Outcome, mut next: Outcome) -> Outcome {
    next.iterations += first.iterations;
    next.evaluations += first.evaluations;
    next.gradient_evaluations += first.gradient_evaluations;
    next.skipped_updates += first.skipped_updates;
    next.restarts = first.restarts + 1;
    next.lifts = first.lifts;
    let mut history = first.history;
    history.append(&mut next.history);
    next.history = history;
    next
}

/// Moves the parameters of `stuck` off their bounds (module docs, step 6): the new `θ` and
/// scales, or `None` when no lift down to `LIFT_BAND · S / 2^20` lowers the cost. Adds the
/// evaluations it spends to `out`.
fn lift(
    problem: &mut dyn Problem,
    out: &mut Outcome,
    st: &Stationarity,
    stuck: &[(usize, BoundSide)],
    floor: &[f64],
) -> Result<Option<(Vec<f64>, Vec<f64>)>> {
    let mut scales = restart_scales(out, floor);
    let mut fraction = LIFT_BAND;
    for _ in 0..20 {
        let mut theta = out.theta.clone();
        for &(i, side) in stuck {
            let t = problem.structure().transform(i);
            let (lo, hi) = t.range();
            let s = st.scales[i];
            let mut delta = fraction * s;
            if hi.is_finite() && lo.is_finite() {
                delta = delta.min(0.25 * (hi - lo));
            }
            let p = st.values[i];
            let target = match side {
                BoundSide::Lower => p.max(lo + delta),
                BoundSide::Upper => p.min(hi - delta),
            };
            let Ok(th) = t.inverse(target) else {
                return Ok(None);
            };
            theta[i] = th;
            scales[i] = theta_scale(t, target, s, scales[i]).max(floor[i]);
        }
        out.evaluations += 1;
        let j = problem.cost(&theta)?;
        if j.is_finite() && j < out.cost {
            return Ok(Some((theta, scales)));
        }
        fraction *= 0.5;
    }
    Ok(None)
}

/// Step 1 of the driver (module docs): lifts the parameters of `structure` that start at a
/// stationary zero to 1e-3 of the start's own scale, and sets `settings.scaling` to the start's
/// scales floored by `floor` (or to the unfloored ones of a lift).
fn lift_zero_start(
    structure: &dyn GainStructure,
    start: &mut [f64],
    settings: &mut Settings,
    floor: &[f64],
) {
    let zeros: Vec<usize> = (0..start.len())
        .filter(|&i| start[i] == 0.0 && structure.zero_is_stationary(i))
        .collect();
    // The lift is 1e-3 of the start's own scale (not of the floored one below).
    let floor_scales = settings.scaling == Scaling::Start || !zeros.is_empty();
    let own = match &settings.scaling {
        Scaling::Custom(sc) => sc.clone(),
        _ => start_scales(start),
    };
    let base = if settings.scaling == Scaling::Start {
        point_scales(start, floor)
    } else {
        own.clone()
    };
    for &i in &zeros {
        start[i] = 1e-3 * own[i];
    }
    if !zeros.is_empty() {
        settings.scaling = Scaling::Custom(own.clone());
    }
    if floor_scales {
        let floored: Vec<f64> = base.iter().zip(floor).map(|(s, f)| s.max(*f)).collect();
        if floored != own {
            settings.scaling = Scaling::Custom(floored);
        }
    }
}

/// Step 2 of the driver (module docs): the first BFGS run from `start`, after the start check
/// and, if the start is not stable and `settings.find_stabilizing_start`, the start search
/// (`start` is then the found point, returned with the run). BFGS evaluates the start first: a
/// finite cost there means a stable loop by the one rule, so the stability is computed (one
/// more factorization) only when the cost is infinite.
fn first_run(
    problem: &mut dyn Problem,
    start: &mut Vec<f64>,
    settings: &Settings,
    observer: &mut dyn FnMut(&IterationInfo),
) -> Result<(Outcome, Option<StabilizingStart>)> {
    let mut start_search = None;
    let out = match bfgs(problem, start, settings, observer) {
        Err(H2Error::InfiniteStartCost) => {
            let stability = problem.stability(start)?;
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
            let found = find_stabilizing_start(problem, start, &demanding)
                .or_else(|_| find_stabilizing_start(problem, start, &StartSearch::default()))?;
            start.clone_from(&found.theta);
            start_search = Some(found);
            bfgs(problem, start, settings, observer)?
        }
        other => other?,
    };
    Ok((out, start_search))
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
    // The parameters' natural sizes from the plant, at the start (physical units).
    let natural = problem.natural_scales(&start)?;
    let floor = theta_floors(problem.structure(), &start, natural.as_deref());
    // 1. Zero-start lift, and the natural floor of the start's own scales.
    lift_zero_start(problem.structure(), &mut start, &mut settings, &floor);
    // 2. Start check and search.
    let (mut out, start_search) = first_run(problem, &mut start, &settings, observer)?;
    let mut restarts_left = settings.max_restarts;
    let mut lift_rounds = 0;
    loop {
        // 3. Stall restarts (and 4. unconfirmed gradient stops).
        while restarts_left > 0 {
            let stalled = matches!(
                out.termination,
                Termination::StepTolerance | Termination::LineSearchFailed
            );
            if !(stalled || gradient_stop_unconfirmed(&out, &settings, &floor)) {
                break;
            }
            let scales = restart_scales(&out, &floor);
            let again = match remaining(&settings, &out, started, scales) {
                Ok(again) => again,
                Err(Termination::TimeLimit) => {
                    out.termination = Termination::TimeLimit;
                    break;
                }
                // Out of iterations or evaluations: the stall stands as the reason.
                Err(_) => break,
            };
            restarts_left -= 1;
            // The restart accepts only descent steps: its end point is at least as good.
            let next = bfgs(problem, &out.theta, &again, observer)?;
            out = merge(out, next);
        }
        // 6. Optimality in the physical parameters.
        if out.termination == Termination::Interrupted {
            break;
        }
        let Some(st) = test_point(problem, &out, &settings, natural.as_deref())? else {
            break;
        };
        let stuck = st.stuck_on_bounds(problem.structure());
        let optimal = match out.termination {
            Termination::GradientTolerance => st.holds(),
            // The paper's rule is the user's choice away from the bounds.
            Termination::PaperGradientTolerance => stuck.is_empty(),
            // Stalls and budgets are not claimed to be optima.
            _ => true,
        };
        out.stationarity = Some(st.clone());
        let budget_spent = matches!(
            out.termination,
            Termination::MaxIterations | Termination::MaxEvaluations | Termination::TimeLimit
        );
        if budget_spent {
            break;
        }
        if !stuck.is_empty() && lift_rounds < MAX_LIFT_ROUNDS {
            if let Some((theta, scales)) = lift(problem, &mut out, &st, &stuck, &floor)? {
                lift_rounds += 1;
                match remaining(&settings, &out, started, scales) {
                    Ok(again) => {
                        let next = bfgs(problem, &theta, &again, observer)?;
                        let lifts = out.lifts + 1;
                        out = merge(out, next);
                        out.lifts = lifts;
                        out.stationarity = None;
                        continue;
                    }
                    Err(limit) => {
                        // A better point is known but no budget is left to go on from it.
                        out.termination = limit;
                        break;
                    }
                }
            }
        }
        if optimal {
            break;
        }
        // A gradient stop that fails away from the bounds: once more with scales that match
        // the physical ones (the test's own scales mapped to θ).
        if restarts_left > 0 && stuck.is_empty() {
            let mut scales = restart_scales(&out, &floor);
            for (i, sc) in scales.iter_mut().enumerate() {
                let t = problem.structure().transform(i);
                if t != Transform::Fixed {
                    *sc = sc.max(theta_scale(t, st.values[i], st.scales[i], *sc));
                }
            }
            match remaining(&settings, &out, started, scales) {
                Ok(again) => {
                    restarts_left -= 1;
                    let next = bfgs(problem, &out.theta, &again, observer)?;
                    out = merge(out, next);
                    out.stationarity = None;
                    continue;
                }
                Err(limit) => {
                    out.termination = limit;
                    break;
                }
            }
        }
        out.termination = Termination::NotStationary;
        break;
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
