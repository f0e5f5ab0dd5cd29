//! Hard RMS constraints: `minimize J(θ) subject to σ_i(θ) ≤ b_i`, by an augmented Lagrangian
//! over the driver [`crate::optimize`].
//!
//! `J = Σ_k w_k J_k` is the (multi-model) H2 cost of a [`MultiModel`]; each constraint bounds the
//! RMS `σ_i = √v_i` of one extra output `z_p = Cp_i x + Dp_i u` of one model `k(i)` under unit
//! white noise (a suspension travel, a tyre force, a seat acceleration: any row combination of
//! the closed-loop state and control). Variances and their gradients come from
//! [`crate::Evaluator::output_variances`] and [`crate::Evaluator::weighted_output_variance_gradient`], on the
//! Schur factorization of the cost (one extra adjoint Lyapunov solve per model and gradient:
//! the Lagrange-multiplier argument of eqs. 22-27 with `C1` replaced by the output's row).
//!
//! ## The method (Powell–Hestenes–Rockafellar)
//! The constraints are scaled to `g_i = v_i / b_i² − 1 ≤ 0` and the cost to `J / J_s`
//! (`J_s = J(θ0)`), so that one tolerance fits every output and unit. Each outer iteration
//! minimizes, with the driver (BFGS, `+∞` outside the stability region, so every iterate is a
//! stable closed loop),
//!
//! ```text
//! Φ(θ; λ, ρ) = J(θ)/J_s + 1/(2ρ) Σ_i [ max(0, λ_i + ρ g_i(θ))² − λ_i² ]
//! ∇Φ       = ∇J/J_s + Σ_i max(0, λ_i + ρ g_i) ∇v_i / b_i²
//! ```
//!
//! then updates `λ_i ← max(0, λ_i + ρ g_i)` and multiplies the penalty `ρ` by
//! [`ConstrainedSettings::penalty_growth`] when the measure `max_i |max(g_i, −λ_i/ρ)|`
//! (feasibility and complementarity at once) did not fall below a quarter of its previous value.
//! It stops ([`ConstrainedTermination::Converged`]) when that measure is below
//! [`ConstrainedSettings::feasibility_tolerance`] and the inner run met its gradient tolerance.
//! When the penalty exceeds [`ConstrainedSettings::max_penalty`] with a constraint still
//! violated, the constraints cannot be met ([`ConstrainedTermination::Infeasible`]): the result
//! is the least-violating design seen (the AL iterates with a large penalty minimize the
//! violation).
//!
//! ## Multipliers
//! At the solution the KKT conditions of the original problem hold with
//! `μ_i = 2 J_s λ_i σ_i / b_i²` (units: cost per unit of the output):
//! `∇J + Σ μ_i ∇σ_i = 0`, `μ_i ≥ 0`, `μ_i (b_i − σ_i) = 0`, `σ_i ≤ b_i`. `μ_i` is the
//! sensitivity of the optimal cost to the limit, `dJ*/db_i = −μ_i`.

use crate::driver::{optimize_with_observer, Problem, CONFIRM_SLACK};
use crate::evaluator::Objective;
use crate::kkt;
use crate::multi::MultiModel;
use crate::optimizer::{IterationInfo, Outcome, Settings, Termination};
use crate::stability::{ClosedLoopStability, Stability};
use crate::structure::{GainStructure, LinearStructure, Transform};
use crate::{H2Error, Result};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use std::time::Instant;

/// One hard constraint `RMS(z_p) ≤ max_rms` on the output `z_p = cp x + dp u` of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct RmsConstraint {
    /// Name (e.g. `"deflection[fl]"`), for reports.
    pub name: String,
    /// Index of the model (the plant of [`MultiModel`]) it applies to; 0 for one plant.
    pub model: usize,
    /// `Cp` row (`1 x n_states` of that model's plant).
    pub cp: DMatrix<f64>,
    /// `Dp` row (`1 x n_controls`).
    pub dp: DMatrix<f64>,
    /// The limit `b > 0` on the RMS, in the output's units.
    pub max_rms: f64,
}

/// Settings of the augmented-Lagrangian outer loop.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ConstrainedSettings {
    /// Settings of every inner run of the driver (its interrupt also stops the outer loop).
    pub inner: Settings,
    /// Largest number of outer iterations (inner runs). Default 30.
    pub max_outer_iterations: usize,
    /// Tolerance on `max_i |max(g_i, −λ_i/ρ)|` with `g_i = σ_i²/b_i² − 1` (so a relative
    /// tolerance on the variance, half of it on the RMS). Default `1e-9`.
    pub feasibility_tolerance: f64,
    /// First penalty `ρ`. Default 10.
    pub initial_penalty: f64,
    /// Factor of the penalty when the measure stalls. Default 10.
    pub penalty_growth: f64,
    /// Penalty above which a violated problem is declared infeasible. Default `1e12`.
    pub max_penalty: f64,
    /// A constraint is reported active when `σ_i ≥ b_i (1 − active_tolerance)`. Default `1e-6`.
    pub active_tolerance: f64,
}

impl Default for ConstrainedSettings {
    fn default() -> Self {
        Self {
            inner: Settings::default(),
            max_outer_iterations: 30,
            feasibility_tolerance: 1e-9,
            initial_penalty: 10.0,
            penalty_growth: 10.0,
            max_penalty: 1e12,
            active_tolerance: 1e-6,
        }
    }
}

impl ConstrainedSettings {
    /// Outer settings with these inner settings.
    pub fn with_inner(inner: Settings) -> Self {
        Self {
            inner,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(H2Error::InvalidSettings { field, reason });
        if self.max_outer_iterations == 0 {
            return bad("max_outer_iterations", "must be at least 1".into());
        }
        for (field, v) in [
            ("feasibility_tolerance", self.feasibility_tolerance),
            ("initial_penalty", self.initial_penalty),
            ("max_penalty", self.max_penalty),
            ("active_tolerance", self.active_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be finite and > 0, got {v}"));
            }
        }
        if !(self.penalty_growth.is_finite() && self.penalty_growth > 1.0) {
            return bad(
                "penalty_growth",
                format!("must be finite and > 1, got {}", self.penalty_growth),
            );
        }
        Ok(())
    }
}

/// Why the outer loop stopped (not an error: every outcome carries a design).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ConstrainedTermination {
    /// Feasible to the tolerance, complementary, and the last inner run converged: a KKT point.
    Converged,
    /// The constraints cannot be met: the penalty reached its maximum with a constraint still
    /// violated. The design is the least-violating one found.
    Infeasible,
    /// The outer iteration limit was reached.
    MaxOuterIterations,
    /// The inner run stopped on a budget or a stall ([`Termination`] in
    /// [`ConstrainedOutcome::last_inner`]) at a point that is feasible and complementary to the
    /// tolerance but not stationary to the gradient tolerance.
    InnerNotConverged,
    /// [`Settings::interrupt`] was triggered.
    Interrupted,
    /// The run's iteration budget ([`Settings::max_iterations`] of the inner settings, one
    /// total over every inner run) is spent.
    MaxIterations,
    /// The run's evaluation budget ([`Settings::max_evaluations`], one total) is spent.
    MaxEvaluations,
    /// The run's wall-clock budget ([`Settings::time_limit`], one total) is spent.
    TimeLimit,
    /// Feasible and complementary, and the last inner run met its own gradient test, but the
    /// first-order conditions in the physical parameters ([`ConstrainedOutcome::stationarity`]:
    /// the projected gradient of the Lagrangian with the bounds' multipliers) do not hold.
    NotStationary,
}

impl ConstrainedTermination {
    /// `true` for [`ConstrainedTermination::Converged`].
    pub fn is_converged(&self) -> bool {
        *self == ConstrainedTermination::Converged
    }
}

/// One constraint at the result.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintValue {
    /// The constraint's name.
    pub name: String,
    /// The RMS `σ_i` at the result.
    pub value: f64,
    /// The limit `b_i`.
    pub limit: f64,
    /// `σ_i ≥ b_i (1 − active_tolerance)`: on (or beyond) its limit.
    pub active: bool,
    /// KKT multiplier `μ_i ≥ 0` of `σ_i ≤ b_i` for the unscaled cost (module docs): `0` for an
    /// inactive constraint, `dJ*/db_i = −μ_i`.
    pub multiplier: f64,
}

/// Result of [`optimize_constrained`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedOutcome {
    /// Final parameters (the least-violating design when infeasible).
    pub theta: Vec<f64>,
    /// The cost `J(θ) = Σ w_k J_k` (not the augmented Lagrangian).
    pub cost: f64,
    /// Every constraint's value, limit, activity and multiplier, in the given order.
    pub constraints: Vec<ConstraintValue>,
    /// `max_i (σ_i / b_i − 1)⁺`: 0 when every constraint holds.
    pub max_violation: f64,
    /// Why it stopped.
    pub termination: ConstrainedTermination,
    /// Outer iterations (inner runs of the driver).
    pub outer_iterations: usize,
    /// The final penalty `ρ`.
    pub penalty: f64,
    /// BFGS iterations of all inner runs.
    pub iterations: usize,
    /// Cost evaluations (closed-loop factorizations) of all inner runs.
    pub evaluations: usize,
    /// Gradient evaluations of all inner runs.
    pub gradient_evaluations: usize,
    /// The last inner run of the driver (on the augmented Lagrangian; its `cost` and
    /// `gradient` are those of `Φ`).
    pub last_inner: Outcome,
    /// `∇J(θ) + Σ μ_i ∇σ_i(θ)`: the gradient of the Lagrangian at the result (≈ 0 at a KKT
    /// point), in the units of `θ`.
    pub lagrangian_gradient: Vec<f64>,
    /// The first-order conditions in the physical parameters at the result: the projected
    /// gradient of the Lagrangian `∇_p J + Σ μ_i ∇_p σ_i` with each parameter's bounds and
    /// their multipliers ([`crate::kkt`]; the tolerance is [`crate::driver::CONFIRM_SLACK`]
    /// times the inner gradient tolerance times `max(1, |J|, J(θ0))`). `None` when the result
    /// is not stable. [`ConstrainedTermination::Converged`] requires it to hold.
    pub stationarity: Option<crate::kkt::Stationarity>,
}

/// Constraints of one model grouped as `Cp`, `Dp` and the indices into the constraint list.
#[derive(Debug, Clone)]
struct Group {
    model: usize,
    cp: DMatrix<f64>,
    dp: DMatrix<f64>,
    index: Vec<usize>,
}

/// A multi-model H2 cost with hard RMS constraints.
pub struct ConstrainedProblem<'a> {
    models: MultiModel<'a>,
    constraints: Vec<RmsConstraint>,
    groups: Vec<Group>,
    /// `b_i²`.
    b2: Vec<f64>,
}

impl std::fmt::Debug for ConstrainedProblem<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ConstrainedProblem")
            .field("models", &self.models)
            .field("constraints", &self.constraints.len())
            .finish_non_exhaustive()
    }
}

impl<'a> ConstrainedProblem<'a> {
    /// `models` with `constraints`. Errors: a constraint's model index out of range, a row of
    /// the wrong shape or with non-finite entries, a limit that is not finite and `> 0`
    /// (each naming the constraint).
    pub fn new(models: MultiModel<'a>, constraints: Vec<RmsConstraint>) -> Result<Self> {
        let nm = models.n_models();
        let mut groups: Vec<Group> = Vec::new();
        for (i, c) in constraints.iter().enumerate() {
            let bad = |reason: String| {
                Err(H2Error::InvalidParameters(format!(
                    "constraint {i} `{}`: {reason}",
                    c.name
                )))
            };
            if c.model >= nm {
                return bad(format!("model {} of {nm}", c.model));
            }
            if !(c.max_rms.is_finite() && c.max_rms > 0.0) {
                return bad(format!("limit {} must be finite and > 0", c.max_rms));
            }
            let plant = models.plant(c.model);
            let (n, m) = (plant.n_states(), plant.n_controls());
            if c.cp.shape() != (1, n) || c.dp.shape() != (1, m) {
                return bad(format!(
                    "rows are {}x{} and {}x{}, expected 1x{n} and 1x{m}",
                    c.cp.nrows(),
                    c.cp.ncols(),
                    c.dp.nrows(),
                    c.dp.ncols()
                ));
            }
            if c.cp.iter().chain(c.dp.iter()).any(|v| !v.is_finite()) {
                return bad("a row has a non-finite entry".into());
            }
            match groups.iter_mut().find(|g| g.model == c.model) {
                Some(g) => {
                    g.cp = stack(&g.cp, &c.cp);
                    g.dp = stack(&g.dp, &c.dp);
                    g.index.push(i);
                }
                None => groups.push(Group {
                    model: c.model,
                    cp: c.cp.clone(),
                    dp: c.dp.clone(),
                    index: vec![i],
                }),
            }
        }
        let b2 = constraints.iter().map(|c| c.max_rms * c.max_rms).collect();
        Ok(Self {
            models,
            constraints,
            groups,
            b2,
        })
    }

    /// The unconstrained objective.
    pub fn models_mut(&mut self) -> &mut MultiModel<'a> {
        &mut self.models
    }

    /// The constraints.
    pub fn constraints(&self) -> &[RmsConstraint] {
        &self.constraints
    }

    /// The variance `v_i = σ_i²` of every constraint's output at `θ` (`+∞` where the loop is
    /// not stable).
    pub fn variances(&mut self, theta: &[f64]) -> Result<Vec<f64>> {
        let mut v = vec![f64::INFINITY; self.constraints.len()];
        for g in &self.groups {
            let ev = &mut self.models.evaluators_mut()[g.model];
            let vg = ev.output_variances(theta, &g.cp, &g.dp)?;
            for (&i, x) in g.index.iter().zip(vg) {
                v[i] = x;
            }
        }
        Ok(v)
    }

    /// The RMS `σ_i` of every constraint's output at `θ`.
    pub fn rms(&mut self, theta: &[f64]) -> Result<Vec<f64>> {
        Ok(self.variances(theta)?.into_iter().map(f64::sqrt).collect())
    }

    /// Every constraint's RMS and its gradient `∂σ_i/∂θ` (row `i`; one adjoint solve per
    /// constraint), or `None` when a model is not stabilized at `θ`.
    pub fn rms_and_gradients(&mut self, theta: &[f64]) -> Result<Option<(Vec<f64>, DMatrix<f64>)>> {
        let q = self.constraints.len();
        let np = self.models.n_params();
        let mut s = vec![0.0; q];
        let mut grads = DMatrix::zeros(q, np);
        for g in &self.groups {
            let ev = &mut self.models.evaluators_mut()[g.model];
            let Some((v, dv)) = ev.output_variances_and_gradients(theta, &g.cp, &g.dp)? else {
                return Ok(None);
            };
            for (r, &i) in g.index.iter().enumerate() {
                s[i] = v[r].sqrt();
                for k in 0..np {
                    // ∂σ/∂θ = ∂v/∂θ / (2σ)
                    grads[(i, k)] = if s[i] > 0.0 {
                        dv[(r, k)] / (2.0 * s[i])
                    } else {
                        0.0
                    };
                }
            }
        }
        Ok(Some((s, grads)))
    }

    /// `Σ_i c_i ∂v_i/∂θ` added into `grad` (one adjoint solve per model with a positive
    /// coefficient); returns the variances. `c` nonnegative.
    fn add_weighted_gradient(
        &mut self,
        theta: &[f64],
        c: &[f64],
        grad: &mut [f64],
        physical: bool,
    ) -> Result<()> {
        let np = grad.len();
        let mut gk = vec![0.0; np];
        for g in &self.groups {
            let w: Vec<f64> = g.index.iter().map(|&i| c[i]).collect();
            if w.iter().all(|&x| x == 0.0) {
                continue;
            }
            let ev = &mut self.models.evaluators_mut()[g.model];
            if physical {
                ev.weighted_output_variance_physical_gradient(theta, &g.cp, &g.dp, &w, &mut gk)?;
            } else {
                ev.weighted_output_variance_gradient(theta, &g.cp, &g.dp, &w, &mut gk)?;
            }
            for (a, b) in grad.iter_mut().zip(&gk) {
                *a += b;
            }
        }
        Ok(())
    }
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((a.nrows(), 0), b.shape()).copy_from(b);
    m
}

/// The augmented Lagrangian `Φ(θ; λ, ρ)` of one outer iteration, as a driver [`Problem`].
struct Augmented<'p, 'a> {
    p: &'p mut ConstrainedProblem<'a>,
    lambda: Vec<f64>,
    rho: f64,
    js: f64,
}

impl Augmented<'_, '_> {
    /// `Φ` from `J` and the variances, and the coefficients `max(0, λ + ρ g)/b²`.
    fn phi(&self, j: f64, v: &[f64]) -> (f64, Vec<f64>) {
        let mut phi = j / self.js;
        let mut coef = vec![0.0; v.len()];
        for (i, &vi) in v.iter().enumerate() {
            if !vi.is_finite() {
                return (f64::INFINITY, coef);
            }
            let g = vi / self.p.b2[i] - 1.0;
            let t = (self.lambda[i] + self.rho * g).max(0.0);
            phi += (t * t - self.lambda[i] * self.lambda[i]) / (2.0 * self.rho);
            coef[i] = t / self.p.b2[i];
        }
        (phi, coef)
    }
}

impl Objective for Augmented<'_, '_> {
    fn n_params(&self) -> usize {
        self.p.models.n_params()
    }
    fn cost(&mut self, theta: &[f64]) -> Result<f64> {
        let j = self.p.models.cost(theta)?;
        if !j.is_finite() {
            return Ok(f64::INFINITY);
        }
        let v = self.p.variances(theta)?;
        Ok(self.phi(j, &v).0)
    }
    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.phi_and_gradient(theta, grad, false)
    }
}

impl Augmented<'_, '_> {
    /// `Φ` and `∂Φ/∂θ`, or (`physical`) `∂Φ/∂p` in the physical values (the driver's
    /// optimality test).
    fn phi_and_gradient(&mut self, theta: &[f64], grad: &mut [f64], physical: bool) -> Result<f64> {
        let j = self.p.models.cost_and_gradient_in(theta, grad, physical)?;
        if !j.is_finite() {
            return Ok(f64::INFINITY);
        }
        let v = self.p.variances(theta)?;
        let (phi, coef) = self.phi(j, &v);
        if !phi.is_finite() {
            grad.iter_mut().for_each(|g| *g = 0.0);
            return Ok(f64::INFINITY);
        }
        grad.iter_mut().for_each(|g| *g /= self.js);
        self.p.add_weighted_gradient(theta, &coef, grad, physical)?;
        Ok(phi)
    }
}

impl ClosedLoopStability for Augmented<'_, '_> {
    fn stability(&mut self, theta: &[f64]) -> Result<Stability> {
        self.p.models.stability(theta)
    }
}

impl Problem for Augmented<'_, '_> {
    fn structure(&self) -> &dyn GainStructure {
        self.p.models.gain_structure()
    }
    fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.phi_and_gradient(theta, grad, true)
    }
    fn natural_scales(&mut self, theta: &[f64]) -> Result<Option<Vec<f64>>> {
        self.p.models.natural_scales(theta).map(Some)
    }
}

/// Minimizes `J` subject to the problem's RMS constraints from `theta0` (module docs). See
/// [`optimize_constrained_with_observer`].
pub fn optimize_constrained(
    problem: &mut ConstrainedProblem<'_>,
    theta0: &[f64],
    settings: &ConstrainedSettings,
) -> Result<ConstrainedOutcome> {
    optimize_constrained_with_observer(problem, theta0, settings, &mut |_, _| {})
}

/// [`optimize_constrained`], calling `observer(outer_iteration, info)` at every accepted iterate
/// of every inner run. Errors: those of the driver (start not stabilizing, bad settings or
/// `θ0`), invalid outer settings. Infeasible constraints are an outcome
/// ([`ConstrainedTermination::Infeasible`]), not an error.
pub fn optimize_constrained_with_observer(
    problem: &mut ConstrainedProblem<'_>,
    theta0: &[f64],
    settings: &ConstrainedSettings,
    observer: &mut dyn FnMut(usize, &IterationInfo),
) -> Result<ConstrainedOutcome> {
    settings.validate()?;
    let q = problem.constraints.len();
    let j0 = problem.models.cost(theta0)?;
    let js = if j0.is_finite() && j0 > 0.0 { j0 } else { 1.0 };
    let mut lambda = vec![0.0; q];
    let mut rho = settings.initial_penalty;
    let mut theta = theta0.to_vec();
    let mut prev_measure = f64::INFINITY;
    let (mut iterations, mut evaluations, mut gradient_evaluations) = (0, 0, 0);
    // Least-violating design seen: (violation, cost, θ, λ at it).
    let mut best: Option<(f64, f64, Vec<f64>, Vec<f64>)> = None;
    let mut termination = ConstrainedTermination::MaxOuterIterations;
    let mut last_inner = None;
    let mut outer = 0;
    let started = Instant::now();
    while outer < settings.max_outer_iterations {
        // One total budget for the run: each inner run gets what the earlier ones left.
        let inner = match remaining_budget(&settings.inner, outer, iterations, evaluations, started)
        {
            Ok(inner) => inner,
            Err(limit) => {
                termination = limit;
                break;
            }
        };
        outer += 1;
        let mut aug = Augmented {
            p: problem,
            lambda: lambda.clone(),
            rho,
            js,
        };
        let out =
            optimize_with_observer(&mut aug, &theta, &inner, &mut |info| observer(outer, info))?;
        iterations += out.iterations;
        evaluations += out.evaluations;
        gradient_evaluations += out.gradient_evaluations;
        theta.clone_from(&out.theta);
        let v = problem.variances(&theta)?;
        let j = problem.models.cost(&theta)?;
        let g: Vec<f64> = v
            .iter()
            .zip(&problem.b2)
            .map(|(v, b2)| v / b2 - 1.0)
            .collect();
        let violation = g.iter().fold(0.0f64, |m, &x| m.max(x));
        let measure = g
            .iter()
            .zip(&lambda)
            .fold(0.0f64, |m, (&gi, &li)| m.max(gi.max(-li / rho).abs()));
        for (l, gi) in lambda.iter_mut().zip(&g) {
            *l = (*l + rho * gi).max(0.0);
        }
        let better = best
            .as_ref()
            .is_none_or(|(bv, bj, ..)| violation < *bv || (violation == *bv && j < *bj));
        if better && j.is_finite() {
            best = Some((violation, j, theta.clone(), lambda.clone()));
        }
        let inner_term = out.termination;
        last_inner = Some(out);
        if inner_term == Termination::Interrupted {
            termination = ConstrainedTermination::Interrupted;
            break;
        }
        if let Some(limit) = spent_budget(inner_term, iterations, evaluations, &settings.inner) {
            termination = limit;
            break;
        }
        if measure <= settings.feasibility_tolerance {
            termination = if inner_term.is_converged() {
                ConstrainedTermination::Converged
            } else {
                ConstrainedTermination::InnerNotConverged
            };
            // A feasible point whose inner run stalled: one more run from here with the
            // updated multipliers, unless the budget is spent.
            if termination.is_converged() || outer >= settings.max_outer_iterations {
                break;
            }
        }
        if measure > 0.25 * prev_measure {
            rho *= settings.penalty_growth;
        }
        prev_measure = measure;
        if rho > settings.max_penalty {
            termination = if violation > settings.feasibility_tolerance {
                ConstrainedTermination::Infeasible
            } else {
                ConstrainedTermination::MaxOuterIterations
            };
            break;
        }
    }
    if termination == ConstrainedTermination::Infeasible {
        if let Some((_, _, t, l)) = &best {
            theta.clone_from(t);
            lambda.clone_from(l);
        }
    }
    let Some(last_inner) = last_inner else {
        // No inner run fitted in the budget (e.g. `max_evaluations` below two runs' worth).
        return Err(H2Error::InvalidSettings {
            field: "max_iterations/max_evaluations/time_limit",
            reason: "the budget does not allow one inner run of the constrained solver".into(),
        });
    };
    let EndPoint {
        cost: j,
        constraints,
        max_violation,
        lagrangian_gradient,
        stationarity,
    } = end_point(problem, &theta, &lambda, js, settings, &last_inner)?;
    if termination == ConstrainedTermination::Converged
        && !stationarity.as_ref().is_some_and(|s| s.holds())
    {
        termination = ConstrainedTermination::NotStationary;
    }
    Ok(ConstrainedOutcome {
        stationarity,
        theta,
        cost: j,
        constraints,
        max_violation,
        termination,
        outer_iterations: outer,
        penalty: rho,
        iterations,
        evaluations,
        gradient_evaluations,
        last_inner,
        lagrangian_gradient,
    })
}

/// The run-wide budget an inner run ending with `inner_term` has spent, if any: the total
/// iterations or evaluations of `inner` (`iterations`, `evaluations` so far), or the time limit.
fn spent_budget(
    inner_term: Termination,
    iterations: usize,
    evaluations: usize,
    inner: &Settings,
) -> Option<ConstrainedTermination> {
    match inner_term {
        Termination::MaxIterations if iterations >= inner.max_iterations => {
            Some(ConstrainedTermination::MaxIterations)
        }
        Termination::MaxEvaluations if evaluations + 2 > inner.max_evaluations => {
            Some(ConstrainedTermination::MaxEvaluations)
        }
        Termination::TimeLimit => Some(ConstrainedTermination::TimeLimit),
        _ => None,
    }
}

/// The end point of a constrained run: its cost, the constraint values and multipliers, and
/// the optimality test of the Lagrangian in the physical parameters.
struct EndPoint {
    cost: f64,
    constraints: Vec<ConstraintValue>,
    max_violation: f64,
    lagrangian_gradient: Vec<f64>,
    stationarity: Option<kkt::Stationarity>,
}

/// The [`EndPoint`] at `theta` with multipliers `lambda` (of the scaled constraints
/// `v_i / b_i² − 1`, cost scale `js`); `last_inner` is the last inner run (its scales set the
/// optimality test's).
fn end_point(
    problem: &mut ConstrainedProblem<'_>,
    theta: &[f64],
    lambda: &[f64],
    js: f64,
    settings: &ConstrainedSettings,
    last_inner: &Outcome,
) -> Result<EndPoint> {
    let q = problem.constraints.len();
    let j = problem.models.cost(theta)?;
    let np = problem.models.n_params();
    let mut lagrangian_gradient = vec![0.0; np];
    problem
        .models
        .cost_and_gradient(theta, &mut lagrangian_gradient)?;
    let (sigma, dsigma) = match problem.rms_and_gradients(theta)? {
        Some(x) => x,
        None => (vec![f64::INFINITY; q], DMatrix::zeros(q, np)),
    };
    let mut constraints = Vec::with_capacity(q);
    let mut max_violation = 0.0f64;
    // ∂σ_i/∂p = ∂v_i/∂p / (2σ_i): the Lagrangian's physical gradient weights the variance
    // gradients by μ_i / (2σ_i).
    let mut variance_weights = vec![0.0; q];
    for (i, c) in problem.constraints.iter().enumerate() {
        let s = sigma[i];
        let mu = 2.0 * js * lambda[i] * s / problem.b2[i];
        if mu.is_finite() && mu > 0.0 && s > 0.0 {
            variance_weights[i] = mu / (2.0 * s);
        }
        for k in 0..np {
            lagrangian_gradient[k] += mu * dsigma[(i, k)];
        }
        max_violation = max_violation.max((s / c.max_rms - 1.0).max(0.0));
        constraints.push(ConstraintValue {
            name: c.name.clone(),
            value: s,
            limit: c.max_rms,
            active: s >= c.max_rms * (1.0 - settings.active_tolerance),
            multiplier: if mu.is_finite() { mu } else { 0.0 },
        });
    }
    let mut physical = vec![0.0; np];
    let jp = problem
        .models
        .cost_and_physical_gradient(theta, &mut physical)?;
    let stationarity = if jp.is_finite() {
        problem.add_weighted_gradient(theta, &variance_weights, &mut physical, true)?;
        let natural = problem.models.natural_scales(theta)?;
        let tol_base = if settings.inner.gradient_tolerance > 0.0 {
            settings.inner.gradient_tolerance
        } else {
            Settings::default().gradient_tolerance
        };
        Some(kkt::stationarity(
            problem.models.gain_structure(),
            theta,
            physical,
            &last_inner.scales,
            Some(&natural),
            CONFIRM_SLACK * tol_base * j.abs().max(js).max(1.0),
        ))
    } else {
        None
    };
    Ok(EndPoint {
        cost: j,
        constraints,
        max_violation,
        lagrangian_gradient,
        stationarity,
    })
}

/// The inner settings for the next inner run: the run's total budget less what was spent, or
/// the limit that is spent. The first inner run always starts (it ends on its own budget
/// test after evaluating the start).
fn remaining_budget(
    inner: &Settings,
    outer: usize,
    iterations: usize,
    evaluations: usize,
    started: Instant,
) -> std::result::Result<Settings, ConstrainedTermination> {
    if iterations >= inner.max_iterations {
        return Err(ConstrainedTermination::MaxIterations);
    }
    // An inner run needs at least two evaluations (`Settings::validate`).
    if evaluations + 2 > inner.max_evaluations {
        return Err(ConstrainedTermination::MaxEvaluations);
    }
    let time_limit = inner
        .time_limit
        .map(|t| t.saturating_sub(started.elapsed()));
    if outer > 0 && time_limit.is_some_and(|t| t.is_zero()) {
        return Err(ConstrainedTermination::TimeLimit);
    }
    let mut s = inner.clone();
    s.max_iterations = inner.max_iterations - iterations;
    s.max_evaluations = inner.max_evaluations - evaluations;
    s.time_limit = time_limit;
    Ok(s)
}

/// The plant whose H2 cost (eq. 23) is `Σ_i v_i`, the summed variances of the outputs
/// `z_p = Cp x + Dp u` of `plant` (`C1 → Cp`, `D12 → Dp`, `D11 → 0`; every other block kept):
/// a named output as the objective, e.g. one end of a trade-off between an output and a
/// constraint. Its [`crate::Evaluator`] gives `J = Σ_i v_i` and the gradient of eqs. (22-31),
/// the same numbers as [`crate::Evaluator::output_variances`] and
/// [`crate::Evaluator::weighted_output_variance_gradient`] with unit weights on `plant`.
/// Errors: `Cp` not `q x n_states` or `Dp` not `q x n_controls` (`q ≥ 1`), non-finite entries.
pub fn output_cost_plant(
    plant: &GeneralizedPlant,
    cp: &DMatrix<f64>,
    dp: &DMatrix<f64>,
) -> Result<GeneralizedPlant> {
    let (n, nu) = (plant.n_states(), plant.n_controls());
    let q = cp.nrows();
    if q == 0 || cp.ncols() != n {
        return Err(H2Error::DimensionMismatch {
            what: "Cp (objective outputs, q x n_states, q >= 1)",
            expected: format!("{}x{n}", q.max(1)),
            got: format!("{}x{}", cp.nrows(), cp.ncols()),
        });
    }
    if dp.shape() != (q, nu) {
        return Err(H2Error::DimensionMismatch {
            what: "Dp (objective outputs, q x n_controls)",
            expected: format!("{q}x{nu}"),
            got: format!("{}x{}", dp.nrows(), dp.ncols()),
        });
    }
    Ok(GeneralizedPlant::new(
        plant.a.clone(),
        plant.b1.clone(),
        plant.b2.clone(),
        cp.clone(),
        DMatrix::zeros(q, plant.n_disturbances()),
        dp.clone(),
        plant.c2.clone(),
        plant.d21.clone(),
        plant.d22.clone(),
    )?)
}

pub use crate::kkt::BoundSide;

/// A parameter of a [`LinearStructure`] on a bound of its transform.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveBound {
    /// Parameter index.
    pub index: usize,
    /// Parameter name.
    pub name: String,
    /// Lower or upper.
    pub side: BoundSide,
    /// The bound's value (physical units).
    pub bound: f64,
    /// The parameter's value.
    pub value: f64,
}

/// The parameters of `structure` at `theta` that sit on a bound of their transform within
/// `tolerance` (relative to the bound's size, `max(|bound|, hi − lo)` for intervals):
/// [`Transform::AtLeast`] at `lo`, [`Transform::Interval`] at `lo` or `hi`,
/// [`Transform::Square`] at 0 (absolute `tolerance` times the largest square-parameter value,
/// or `tolerance` when all are 0).
pub fn active_bounds(
    structure: &LinearStructure,
    theta: &[f64],
    tolerance: f64,
) -> Vec<ActiveBound> {
    let params = structure.parameters();
    let values = structure.values(theta);
    let sq_scale = params
        .iter()
        .zip(&values)
        .filter(|(p, _)| p.transform == Transform::Square)
        .fold(0.0f64, |m, (_, v)| m.max(v.abs()))
        .max(1.0);
    let mut out = Vec::new();
    for (i, (p, &v)) in params.iter().zip(&values).enumerate() {
        let hit = match p.transform {
            Transform::Square if v <= tolerance * sq_scale => Some((BoundSide::Lower, 0.0)),
            Transform::AtLeast { lo } if v - lo <= tolerance * lo.abs().max(1.0) => {
                Some((BoundSide::Lower, lo))
            }
            Transform::Interval { lo, hi, .. } => {
                let size = (hi - lo).max(lo.abs()).max(hi.abs());
                if v - lo <= tolerance * size {
                    Some((BoundSide::Lower, lo))
                } else if hi - v <= tolerance * size {
                    Some((BoundSide::Upper, hi))
                } else {
                    None
                }
            }
            _ => None,
        };
        if let Some((side, bound)) = hit {
            out.push(ActiveBound {
                index: i,
                name: p.name.clone(),
                side,
                bound,
                value: v,
            });
        }
    }
    out
}
