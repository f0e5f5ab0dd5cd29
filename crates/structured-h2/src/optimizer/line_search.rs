//! The strong-Wolfe line search of [`super::bfgs`] (Nocedal & Wright, Algorithms 3.5-3.6) with
//! `J = +∞` treated as an upper bracket, cost-only trial points and the approximate Wolfe
//! conditions of Hager & Zhang near the minimizer (details in the [`super`] module docs).

use super::{Interrupt, Settings, Termination};
use crate::evaluator::Objective;
use crate::{H2Error, Result};

/// State shared by the line search.
pub(super) struct Ctx<'o, 's> {
    pub(super) obj: &'o mut dyn Objective,
    pub(super) settings: &'s Settings,
    pub(super) scales: Vec<f64>,
    pub(super) evaluations: usize,
    pub(super) gradient_evaluations: usize,
    /// θ buffer for trial points.
    pub(super) theta: Vec<f64>,
}

impl Ctx<'_, '_> {
    pub(super) fn set_theta(&mut self, xi: &[f64], p: &[f64], alpha: f64) {
        for i in 0..xi.len() {
            self.theta[i] = self.scales[i] * (xi[i] + alpha * p[i]);
        }
    }
    /// φ(α), cost only.
    pub(super) fn phi(&mut self, xi: &[f64], p: &[f64], alpha: f64) -> Result<f64> {
        self.set_theta(xi, p, alpha);
        self.evaluations += 1;
        let f = match self.obj.cost(&self.theta) {
            Ok(f) => f,
            // A trial point whose closed loop defeats the Schur iteration is rejected like a
            // destabilizing one (the start point was factored successfully).
            // Likewise a step so long that the factorization overflows.
            Err(H2Error::Lti(
                lti_core::LtiError::SchurNoConvergence { .. }
                | lti_core::LtiError::NonFinite { .. },
            )) => f64::INFINITY,
            Err(e) => return Err(e),
        };
        Ok(if f.is_nan() { f64::INFINITY } else { f })
    }
    /// Scaled gradient at the θ of the last `phi` call (reuses its factorization).
    pub(super) fn grad_at_last(&mut self, g_theta: &mut [f64], g_xi: &mut [f64]) -> Result<f64> {
        self.gradient_evaluations += 1;
        let theta = std::mem::take(&mut self.theta);
        let r = self.obj.cost_and_gradient(&theta, g_theta);
        self.theta = theta;
        let f = r?;
        for i in 0..g_xi.len() {
            g_xi[i] = self.scales[i] * g_theta[i];
        }
        Ok(f)
    }
}

pub(super) enum LineSearch {
    /// A step was accepted; `f`, gradients written to the buffers. `approx` marks a step accepted
    /// by the approximate Wolfe conditions (cost change within round-off).
    Step { alpha: f64, f: f64, approx: bool },
    /// No acceptable step; `limit` names a run-wide stop that cut it short (the global
    /// evaluation cap, an interrupt), `None` when the line search itself failed.
    Failed { limit: Option<Termination> },
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
pub(super) fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// The best sufficient-decrease point of a line search with its gradient (the "lo" end of the
/// bracket).
struct Lo {
    alpha: f64,
    f: f64,
    dphi: f64,
    g_theta: Vec<f64>,
    g_xi: Vec<f64>,
}

impl Lo {
    fn set(&mut self, alpha: f64, f: f64, dphi: f64, g_theta: &[f64], g_xi: &[f64]) {
        self.alpha = alpha;
        self.f = f;
        self.dphi = dphi;
        self.g_theta.copy_from_slice(g_theta);
        self.g_xi.copy_from_slice(g_xi);
    }
}

/// `Some(limit)` when the line search must stop before its next evaluation: the global
/// evaluation cap or an interrupt (`limit` names it), or its own cap `cap` (`limit = None`).
fn budget_limit(ctx: &Ctx<'_, '_>, used: usize, cap: usize) -> Option<Option<Termination>> {
    if ctx.evaluations >= ctx.settings.max_evaluations {
        return Some(Some(Termination::MaxEvaluations));
    }
    if ctx
        .settings
        .interrupt
        .as_ref()
        .is_some_and(Interrupt::is_triggered)
    {
        return Some(Some(Termination::Interrupted));
    }
    if used >= cap {
        return Some(None);
    }
    None
}

/// The approximate Wolfe test at the last trial point (Hager & Zhang 2005; see
/// [`line_search`]): evaluates the gradient there and checks
/// `σ φ'(0) ≤ φ'(α) ≤ (1 − 2 c1) |φ'(0)|`.
fn approx_wolfe(
    ctx: &mut Ctx<'_, '_>,
    p: &[f64],
    dphi0: f64,
    g_theta: &mut [f64],
    g_xi: &mut [f64],
) -> Result<bool> {
    let (c1, c2) = (ctx.settings.wolfe_c1, ctx.settings.wolfe_c2);
    ctx.grad_at_last(g_theta, g_xi)?;
    let dphi = dot(g_xi, p);
    Ok(dphi >= c2 * dphi0 && dphi <= -(1.0 - 2.0 * c1) * dphi0)
}

/// The zoom phase's trial step between `lo` and `hi_alpha`: the minimizer of the quadratic
/// through `(lo, f_lo, φ'_lo)` and `(hi, f_hi)`, kept 10 % inside the bracket; the midpoint
/// when `f_hi` is infinite (destabilizing at hi: bisect towards lo).
fn zoom_trial(lo: &Lo, hi_alpha: f64, hi_f: f64) -> f64 {
    let (lo_alpha, lo_f, lo_dphi) = (lo.alpha, lo.f, lo.dphi);
    let (a, b) = (lo_alpha.min(hi_alpha), lo_alpha.max(hi_alpha));
    if hi_f.is_finite() {
        let d = hi_alpha - lo_alpha;
        let denom = 2.0 * (hi_f - lo_f - lo_dphi * d);
        let q = if denom > 0.0 {
            lo_alpha - lo_dphi * d * d / denom
        } else {
            0.5 * (a + b)
        };
        q.clamp(a + 0.1 * (b - a), b - 0.1 * (b - a))
    } else {
        0.5 * (lo_alpha + hi_alpha)
    }
}

/// Strong-Wolfe line search along `p` from `xi` (Nocedal & Wright Alg. 3.5/3.6) with `+∞`
/// treated as an upper bracket. On success the gradient at the accepted point is in
/// `g_theta`/`g_xi`.
#[allow(clippy::too_many_arguments)] // Line-search state is passed explicitly on purpose.
pub(super) fn line_search(
    ctx: &mut Ctx<'_, '_>,
    xi: &[f64],
    p: &[f64],
    f0: f64,
    dphi0: f64,
    alpha0: f64,
    g_theta: &mut [f64],
    g_xi: &mut [f64],
) -> Result<LineSearch> {
    let (c1, c2) = (ctx.settings.wolfe_c1, ctx.settings.wolfe_c2);
    let cap = ctx.settings.max_line_search_evaluations;
    let alpha_max = 1e10 * alpha0.max(1.0);
    let n = xi.len();
    let mut lo = Lo {
        alpha: 0.0,
        f: f0,
        dphi: dphi0,
        g_theta: vec![0.0; n],
        g_xi: vec![0.0; n],
    };
    let mut hi_alpha;
    let mut hi_f;
    let mut used = 0usize;
    let armijo = |alpha: f64, f: f64| f <= f0 + c1 * alpha * dphi0;
    // Approximate Wolfe (Hager & Zhang 2005): near a minimizer the cost change drops below its
    // round-off, while the directional derivative stays accurate. A trial point whose cost is
    // within `eps_f` of `f0` is accepted when `σ φ'(0) ≤ φ'(α) ≤ (1 − 2 c1) |φ'(0)|`.
    // The window is 1e-10 |J|: the full car's cost near its optimum evaluates with ~2e-12
    // relative noise at some speeds (8.03 m/s), so a 1e-12 window failed there (vehicle-models'
    // convergence tests); an accepted step can raise J by at most this much.
    let eps_f = 1e-10 * f0.abs().max(f64::MIN_POSITIVE);
    let near = |f: f64| f.is_finite() && f <= f0 + eps_f;
    // Ends the search with the best sufficient-decrease point found so far (`limit`: a run-wide
    // stop, the global evaluation cap or an interrupt, rather than the line-search cap).
    macro_rules! give_up {
        ($limit:expr) => {
            return Ok(finish_weak(
                lo.alpha,
                lo.f,
                &lo.g_theta,
                &lo.g_xi,
                g_theta,
                g_xi,
                $limit,
            ))
        };
    }

    // Bracketing phase.
    let mut alpha = alpha0;
    let mut prev_f = f0;
    loop {
        if let Some(limit) = budget_limit(ctx, used, cap) {
            give_up!(limit);
        }
        used += 1;
        let f = ctx.phi(xi, p, alpha)?;
        if !armijo(alpha, f) && near(f) && approx_wolfe(ctx, p, dphi0, g_theta, g_xi)? {
            return Ok(LineSearch::Step {
                alpha,
                f,
                approx: true,
            });
        }
        if !f.is_finite() || !armijo(alpha, f) || (lo.alpha > 0.0 && f >= prev_f) {
            hi_alpha = alpha;
            hi_f = f;
            break;
        }
        ctx.grad_at_last(g_theta, g_xi)?;
        let dphi = dot(g_xi, p);
        if dphi.abs() <= -c2 * dphi0 {
            return Ok(LineSearch::Step {
                alpha,
                f,
                approx: false,
            });
        }
        if dphi >= 0.0 {
            // Minimum between the previous lo and alpha: alpha becomes lo, old lo becomes hi.
            hi_alpha = lo.alpha;
            hi_f = lo.f;
            lo.set(alpha, f, dphi, g_theta, g_xi);
            break;
        }
        lo.set(alpha, f, dphi, g_theta, g_xi);
        prev_f = f;
        if alpha >= alpha_max {
            return Ok(LineSearch::Step {
                alpha,
                f,
                approx: false,
            });
        }
        alpha = (4.0 * alpha).min(alpha_max);
    }

    // Zoom phase: lo satisfies sufficient decrease (or is 0), hi bounds the step.
    loop {
        let width = (hi_alpha - lo.alpha).abs();
        if width <= 1e-16 * lo.alpha.abs().max(hi_alpha.abs()) || width == 0.0 {
            give_up!(None);
        }
        if let Some(limit) = budget_limit(ctx, used, cap) {
            give_up!(limit);
        }
        used += 1;
        let trial = zoom_trial(&lo, hi_alpha, hi_f);
        let f = ctx.phi(xi, p, trial)?;
        if !armijo(trial, f) && near(f) && approx_wolfe(ctx, p, dphi0, g_theta, g_xi)? {
            return Ok(LineSearch::Step {
                alpha: trial,
                f,
                approx: true,
            });
        }
        if !f.is_finite() || !armijo(trial, f) || f >= lo.f {
            hi_alpha = trial;
            hi_f = f;
            continue;
        }
        ctx.grad_at_last(g_theta, g_xi)?;
        let dphi = dot(g_xi, p);
        if dphi.abs() <= -c2 * dphi0 {
            return Ok(LineSearch::Step {
                alpha: trial,
                f,
                approx: false,
            });
        }
        if dphi * (hi_alpha - lo.alpha) >= 0.0 {
            hi_alpha = lo.alpha;
            hi_f = lo.f;
        }
        lo.set(trial, f, dphi, g_theta, g_xi);
    }
}

/// Accepts the best sufficient-decrease point found, if any.
fn finish_weak(
    lo_alpha: f64,
    lo_f: f64,
    lo_g_theta: &[f64],
    lo_g_xi: &[f64],
    g_theta: &mut [f64],
    g_xi: &mut [f64],
    limit: Option<Termination>,
) -> LineSearch {
    if lo_alpha > 0.0 {
        g_theta.copy_from_slice(lo_g_theta);
        g_xi.copy_from_slice(lo_g_xi);
        LineSearch::Step {
            alpha: lo_alpha,
            f: lo_f,
            approx: false,
        }
    } else {
        LineSearch::Failed { limit }
    }
}
