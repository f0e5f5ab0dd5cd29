//! Trade-off fronts between two goals by the
//! ε-constraint method on the hard-constraint machinery of [`structured_h2::constrained`].
//!
//! Goal 1 (`x`) is minimized: the whole cost `J = Σ_k w_k J_k`, or one physical output, whose
//! objective is `Σ_k w_k (s σ_k)²` (the plant of [`structured_h2::output_cost_plant`] at each
//! operating point; `s = 1/W` for a ratio to the static load `W`, else 1), reported as the
//! weighted RMS `x = √(Σ_k w_k (s σ_k)² / Σ_k w_k)` (`σ` itself on one point). Goal 2 (`y`) is
//! bounded: one or several physical outputs (`tyre_force[*]`: every tyre), `y = max_{k,i}
//! s_i σ_{k,i}` over every output and every operating point. Each point of the front solves
//!
//! ```text
//! minimize goal 1   subject to   s_i σ_{k,i} ≤ ε  for every goal-2 output i and point k,
//!                                and the config's [[constraints]] at every point
//! ```
//!
//! for a grid of `ε`, from the largest `ε` down, each warm-started at the previous point's
//! design. The default grid runs between the goals' individual optima: `ε_max = y(θ₁)` at the
//! minimizer `θ₁` of goal 1 (the front's first point, no constraint binds there) and
//! `ε_min = y(θ₂)` at the minimizer `θ₂` of `Σ_k w_k Σ_i (s_i σ_{k,i})²` (the last point; for
//! one output on one point that is the minimizer of goal 2 itself, otherwise a smooth stand-in
//! for the largest, so the front may stop short of the true minimum of the largest; give
//! `range` to go further). With several outputs or points that end is then solved as the
//! lexicographic optimum it stands for: goal 1 minimized subject to goal 2 ≤ `y(θ₂)`, from
//! `θ₂`. The points in between are ε-constraint solves. A user range makes
//! every point an ε-constraint solve.
//!
//! Results are filtered for dominance ([`dominated`]): a point another point beats in both
//! goals (beyond a relative tolerance) is flagged `dominated`; points whose optimization did not
//! converge are flagged as in the sweep (`*` in the table, `converged = false`, crosses in the
//! figures). `slope` is `dx/dε` from the multipliers of the goal-2 constraints (the KKT
//! sensitivity `dJ*/db = −μ`, [`structured_h2::constrained`]).
//!
//! Cancellation ([`Study::set_interrupt`]) and errors after some points leave the finished
//! points in the [`Trace`], as data.

mod goals;

use crate::config::{self, FrontSection, Loaded};
use crate::error::{Context, Result};
use crate::observer::{iterations, Notice, Observer};
use crate::study::{ConstraintReport, Study};
use goals::Goals;
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use serde_json::{json, Value};
use structured_h2::{
    ConstrainedProblem, ConstrainedSettings, ConstrainedTermination, Evaluator, MultiModel,
    RmsConstraint, Termination,
};
use vehicle_models::{rms_constraint, OutputKind, OutputLimit};

/// Default number of points.
pub const DEFAULT_POINTS: usize = 15;

/// Largest number of points.
pub const MAX_POINTS: usize = 500;

/// Relative tolerance of the dominance test ([`dominated`]): differences below it (relative to
/// each goal's largest magnitude on the front) are ties.
pub const DOMINANCE_TOLERANCE: f64 = 1e-6;

/// Goal 1.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal1 {
    /// The whole cost `J = Σ_k w_k J_k`.
    Cost,
    /// One physical output (as a ratio to the static load when `ratio`).
    Output {
        /// Output name.
        name: String,
        /// Divided by the contact's static load.
        ratio: bool,
    },
}

/// What a front traces (the `[front]` section with the flags applied, checked).
#[derive(Debug, Clone, PartialEq)]
pub struct FrontSpec {
    /// Goal 1.
    pub x: Goal1,
    /// Goal 2 as written (`tyre_force[*]`).
    pub y: String,
    /// The outputs goal 2 bounds (the pattern expanded).
    pub y_outputs: Vec<String>,
    /// Goal 2 as a ratio to the static load.
    pub ratio: bool,
    /// Number of points.
    pub points: usize,
    /// The ε range, when given.
    pub range: Option<(f64, f64)>,
    /// Where the range comes from (`front.range`, `--range`), for the JSON.
    pub range_source: &'static str,
}

/// Is `name` a tyre force of `problem`'s plant?
fn is_tyre(problem: &Study, name: &str) -> bool {
    let p = &problem.points[0].plant;
    p.physical_index(name)
        .is_some_and(|i| matches!(p.physical[i].kind, OutputKind::TyreForce(_)))
}

fn output_list(problem: &Study) -> String {
    problem.points[0]
        .plant
        .physical
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

impl FrontSpec {
    /// The spec of `section` (the config's `[front]` with the flags applied) for `problem`.
    /// Errors name the field: an unknown output (with the list of outputs), `cost` or a
    /// pattern for a goal that cannot take it, a ratio on an output that is not a tyre force,
    /// `points` outside `2..=500`, a range that is not `0 < lo < hi`, finite.
    pub fn from_section(section: &FrontSection, problem: &Study) -> Result<FrontSpec> {
        let src = &problem.source;
        let x = match section.x.as_deref().unwrap_or("cost") {
            "cost" | "J" => {
                if section.x_ratio == Some(true) {
                    bail!("{src}: `front.x_ratio` applies to a tyre force, not to `cost`");
                }
                Goal1::Cost
            }
            name => {
                if name.contains('*') {
                    bail!(
                        "{src}: `front.x` = `{name}`: goal 1 is one output or `cost` (a pattern \
                         applies to `front.y` only)"
                    );
                }
                let ratio = section.x_ratio.unwrap_or_else(|| is_tyre(problem, name));
                let limit = if ratio {
                    OutputLimit::MaxRatio(1.0)
                } else {
                    OutputLimit::Max(1.0)
                };
                rms_constraint(&problem.points[0].plant, 0, name, limit, "front.x")
                    .map_err(|e| invalid!("{src}: {e}"))?;
                Goal1::Output {
                    name: name.to_string(),
                    ratio,
                }
            }
        };
        let y = section.y.clone().unwrap_or_else(|| "tyre_force[*]".into());
        if y == "cost" || y == "J" {
            bail!(
                "{src}: `front.y` = `{y}`: goal 2 is bounded by hard constraints, so it must be \
                 physical outputs (outputs: {}); put `cost` in `front.x`",
                output_list(problem)
            );
        }
        let y_outputs: Vec<String> = match y.strip_suffix("[*]") {
            Some(stem) => {
                let prefix = format!("{stem}[");
                let v: Vec<String> = problem.points[0]
                    .plant
                    .physical
                    .iter()
                    .filter(|p| p.name.starts_with(&prefix))
                    .map(|p| p.name.clone())
                    .collect();
                if v.is_empty() {
                    bail!(
                        "{src}: `front.y` = `{y}` matches no output (outputs: {})",
                        output_list(problem)
                    );
                }
                v
            }
            None if y.contains('*') => bail!(
                "{src}: `front.y` = `{y}`: the only pattern is `name[*]` (every corner or seat)"
            ),
            None => vec![y.clone()],
        };
        let ratio = section
            .ratio
            .unwrap_or_else(|| y_outputs.iter().all(|n| is_tyre(problem, n)));
        let limit = if ratio {
            OutputLimit::MaxRatio(1.0)
        } else {
            OutputLimit::Max(1.0)
        };
        for n in &y_outputs {
            let field = if section.ratio == Some(true) {
                "front.ratio"
            } else {
                "front.y"
            };
            rms_constraint(&problem.points[0].plant, 0, n, limit, field)
                .map_err(|e| invalid!("{src}: {e}"))?;
        }
        let points = section.points.unwrap_or(DEFAULT_POINTS);
        if !(2..=MAX_POINTS).contains(&points) {
            bail!("{src}: `front.points` = {points}: give 2 to {MAX_POINTS} points");
        }
        let range =
            match &section.range {
                None => None,
                Some(r) => {
                    let [lo, hi] = r[..] else {
                        bail!(
                            "{src}: `front.range` has {} numbers: give exactly two, [lo, hi]",
                            r.len()
                        );
                    };
                    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
                        bail!(
                        "{src}: `front.range` = [{}, {}]: need finite 0 < lo < hi (in goal 2's \
                         units{})",
                        config::short(lo),
                        config::short(hi),
                        if ratio { ": a ratio to the static load" } else { "" }
                    );
                    }
                    Some((lo, hi))
                }
            };
        Ok(FrontSpec {
            x,
            y,
            y_outputs,
            ratio,
            points,
            range,
            range_source: "front.range",
        })
    }

    /// Goal 1's name (`cost`, `seat_acceleration[driver]`).
    pub fn x_name(&self) -> String {
        match &self.x {
            Goal1::Cost => "cost".into(),
            Goal1::Output { name, .. } => name.clone(),
        }
    }

    /// Goal 1 as a ratio.
    pub fn x_ratio(&self) -> bool {
        matches!(self.x, Goal1::Output { ratio: true, .. })
    }
}

/// `LO:HI` of `--range`.
pub fn parse_range(s: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = s.split(':').collect();
    let [lo, hi] = parts[..] else {
        bail!("--range `{}`: give LO:HI", config::clip(s));
    };
    let num = |t: &str| -> Result<f64> {
        t.trim().parse::<f64>().map_err(|_| {
            invalid!(
                "--range `{}`: `{}` is not a number",
                config::clip(s),
                config::clip(t)
            )
        })
    };
    Ok(vec![num(lo)?, num(hi)?])
}

/// How a point of the front was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointKind {
    /// The minimizer of goal 1 (the largest ε of the default range; no goal-2 constraint).
    XOptimum,
    /// The minimizer of goal 2 (its smooth stand-in for several outputs or points; the
    /// smallest ε of the default range).
    YOptimum,
    /// `min goal 1 s.t. goal 2 ≤ ε`.
    Epsilon,
}

impl PointKind {
    /// Name in the CSV and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            PointKind::XOptimum => "x_optimum",
            PointKind::YOptimum => "y_optimum",
            PointKind::Epsilon => "epsilon",
        }
    }
}

/// One point of the front.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// The bound on goal 2 (for the optima: their goal-2 value).
    pub epsilon: f64,
    /// How it was obtained.
    pub kind: PointKind,
    /// The design `θ`.
    pub theta: Vec<f64>,
    /// Its physical parameter values.
    pub values: Vec<f64>,
    /// Goal 1 at the design (exact, from the evaluator).
    pub x: f64,
    /// Goal 2 at the design (exact).
    pub y: f64,
    /// The optimizer's termination (`GradientTolerance`, …; `Converged`, `Infeasible`, … for
    /// a constrained solve).
    pub termination: String,
    /// It met its tolerances.
    pub converged: bool,
    /// Another point beats it in both goals ([`dominated`]).
    pub dominated: bool,
    /// A goal-2 constraint is on its limit.
    pub active: bool,
    /// `dx/dε` from the goal-2 multipliers (`0` at the goal-1 optimum, NaN where unknown).
    pub slope: f64,
    /// Every constraint at the design (the config's and goal 2's, every point) with its
    /// multiplier (of goal 1's objective, per unit of the output).
    pub constraints: Vec<ConstraintReport>,
    /// BFGS iterations.
    pub iterations: usize,
    /// Cost evaluations.
    pub evaluations: usize,
}

/// A marked design (the start, `[[designs]]`).
#[derive(Debug, Clone)]
pub struct Marked {
    /// Its name.
    pub name: String,
    /// Physical parameter values.
    pub values: Vec<f64>,
    /// Goal 1 (`+∞` when a point is not stabilized).
    pub x: f64,
    /// Goal 2.
    pub y: f64,
}

/// A front being traced.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// The ε grid, largest first (empty until the range is known).
    pub planned: Vec<f64>,
    /// The finished points, in the order they were solved (largest ε first).
    pub points: Vec<FrontPoint>,
    /// `y` at the goal-1 optimum and at the goal-2 optimum, when computed.
    pub optima: (Option<f64>, Option<f64>),
}

/// `flags[i]`: point `i` is dominated: another point `j` has `x_j ≤ x_i + tx`, `y_j ≤ y_i + ty`
/// and `x_j < x_i − tx` or `y_j < y_i − ty` (`tx`, `ty`: [`DOMINANCE_TOLERANCE`] times each
/// goal's largest finite magnitude). A point with a non-finite goal is dominated (it is not on
/// the front) and dominates nothing.
pub fn dominated(points: &[(f64, f64)]) -> Vec<bool> {
    let fin = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let scale = |f: &dyn Fn(&(f64, f64)) -> f64| {
        points
            .iter()
            .filter(|p| fin(p))
            .fold(0.0f64, |m, p| m.max(f(p).abs()))
    };
    let tx = DOMINANCE_TOLERANCE * scale(&|p| p.0);
    let ty = DOMINANCE_TOLERANCE * scale(&|p| p.1);
    points
        .iter()
        .map(|p| {
            !fin(p)
                || points.iter().any(|q| {
                    fin(q)
                        && q.0 <= p.0 + tx
                        && q.1 <= p.1 + ty
                        && (q.0 < p.0 - tx || q.1 < p.1 - ty)
                })
        })
        .collect()
}

/// Traces the front of `spec` on `problem` into `trace` (module docs), reporting to `obs`.
/// Returns early with the points finished so far when the study's cancellation
/// ([`Study::set_interrupt`]) is triggered; on an error `trace` keeps the finished points.
/// The dominance flags are set at the end ([`finish`]).
pub fn trace(
    problem: &Study,
    spec: &FrontSpec,
    obs: &mut dyn Observer,
    trace: &mut Trace,
) -> Result<()> {
    let goals = Goals::new(problem, spec)?;
    let n = spec.points;
    let what = "goal-1 optimum".to_string();
    obs.stage(&format!("{what}: evaluating the start"));
    let sx = goals.solve(false, None, &problem.theta0, &mut iterations(obs, &what))?;
    if sx.interrupted {
        return Ok(());
    }
    let theta_x = sx.theta.clone();
    let px = goals.point(PointKind::XOptimum, f64::NAN, sx)?;
    let y_hi = px.y;
    trace.optima.0 = Some(y_hi);
    let (lo, hi) = match spec.range {
        Some(r) => r,
        None => {
            let what = "goal-2 optimum".to_string();
            let sy = goals.solve(true, None, &problem.theta0, &mut iterations(obs, &what))?;
            if sy.interrupted {
                let mut px = px;
                px.epsilon = y_hi;
                trace.points.push(px);
                return Ok(());
            }
            let py = goals.point(PointKind::YOptimum, f64::NAN, sy)?;
            let py = lexicographic_y_end(&goals, py, obs)?;
            let y_lo = py.y;
            trace.optima.1 = Some(y_lo);
            if y_lo.is_nan() || y_lo >= y_hi * (1.0 - DOMINANCE_TOLERANCE) {
                // No trade-off: goal 1's optimum is also goal 2's (within the tolerance).
                obs.notice(&Notice::note(format!(
                    "goal 2 at goal 1's optimum ({}) is not above goal 2's own optimum ({}): \
                     the goals do not conflict, the front is one point",
                    config::num(y_hi),
                    config::num(y_lo)
                )));
                let mut px = px;
                px.epsilon = y_hi;
                trace.planned = vec![y_hi];
                trace.points.push(px);
                return Ok(());
            }
            let mut py = py;
            py.epsilon = y_lo;
            trace.planned = grid(y_lo, y_hi, n);
            let mut px = px;
            px.epsilon = y_hi;
            trace.points.push(px);
            obs.step();
            let inner = trace.planned[1..n - 1].to_vec();
            let last = solve_interior(&goals, &inner, &theta_x, obs, trace)?;
            if last && !problem.is_interrupted() {
                trace.points.push(py);
                obs.step();
            }
            return Ok(());
        }
    };
    trace.planned = grid(lo, hi, n);
    let planned = trace.planned.clone();
    solve_interior(&goals, &planned, &theta_x, obs, trace)?;
    Ok(())
}

/// Goal 2's end of the front as the lexicographic optimum it claims to be:
/// with several goal-2 outputs or points, the minimizer `θ₂` of the smooth stand-in leaves goal
/// 1 unoptimized (on the full car a design with the same largest tyre ratio and 1.7 % less seat
/// acceleration exists), so goal 1 is minimized subject to goal 2 ≤ `y(θ₂)`, from `θ₂`. For one
/// output at one point the stand-in is goal 2 itself and its minimizer is the whole feasible
/// set of that constraint: `py` is kept. The stand-in's point is kept too when the ε solve does
/// not converge or is not better.
fn lexicographic_y_end(
    goals: &Goals<'_>,
    py: FrontPoint,
    obs: &mut dyn Observer,
) -> Result<FrontPoint> {
    let single = goals.spec.y_outputs.len() * goals.problem.points.len() == 1;
    if single || !py.y.is_finite() {
        return Ok(py);
    }
    let what = "goal-2 optimum (goal 1 at its level)".to_string();
    let Ok(sol) = goals.solve(false, Some(py.y), &py.theta, &mut iterations(obs, &what)) else {
        return Ok(py);
    };
    if sol.interrupted || !sol.converged {
        return Ok(py);
    }
    let p = goals.point(PointKind::YOptimum, f64::NAN, sol)?;
    Ok(
        if p.y <= py.y * (1.0 + DOMINANCE_TOLERANCE) && p.x <= py.x {
            p
        } else {
            py
        },
    )
}

/// `n` values from `hi` down to `lo`, evenly spaced.
fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i + 1 == n {
                lo
            } else {
                hi - (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// ε-constraint solves for `eps` (descending), warm-started along the front from `theta_x`.
/// Returns `false` when stopped by Ctrl-C.
fn solve_interior(
    goals: &Goals<'_>,
    eps: &[f64],
    theta_x: &[f64],
    obs: &mut dyn Observer,
    trace: &mut Trace,
) -> Result<bool> {
    let total = trace.planned.len();
    let mut warm = theta_x.to_vec();
    for &e in eps {
        if goals.problem.is_interrupted() {
            return Ok(false);
        }
        let what = format!(
            "point {}/{total}, ε = {}",
            trace.points.len() + 1,
            config::num(e)
        );
        obs.stage(&format!("{what}: starting"));
        // Warm start; from goal 1's optimum if the previous design is refused.
        let first = goals.solve(false, Some(e), &warm, &mut iterations(obs, &what));
        let sol = match first {
            Ok(s) => s,
            Err(_) => goals
                .solve(false, Some(e), theta_x, &mut iterations(obs, &what))
                .with_context(|| format!("front point at ε = {}", config::num(e)))?,
        };
        if sol.interrupted {
            return Ok(false);
        }
        let p = goals.point(PointKind::Epsilon, e, sol)?;
        if p.converged {
            warm.clone_from(&p.theta);
        }
        trace.points.push(p);
        obs.step();
    }
    Ok(true)
}

/// Sorts the points by ε (ascending) and sets their dominance flags.
pub fn finish(trace: &mut Trace) {
    trace.points.sort_by(|a, b| a.epsilon.total_cmp(&b.epsilon));
    let xy: Vec<(f64, f64)> = trace.points.iter().map(|p| (p.x, p.y)).collect();
    for (p, d) in trace.points.iter_mut().zip(dominated(&xy)) {
        p.dominated = d;
    }
}

/// The start design and the `[[designs]]` with their goals (a design equal to the start
/// names the start's marker).
pub fn marked(
    loaded: &Loaded,
    problem: &Study,
    spec: &FrontSpec,
    obs: &mut dyn Observer,
) -> Result<Vec<Marked>> {
    let goals = Goals::new(problem, spec)?;
    let mut list: Vec<(String, Vec<f64>)> = vec![("start".into(), problem.theta0.clone())];
    for (i, (name, theta)) in problem.design_thetas(loaded).into_iter().enumerate() {
        // A design outside the structure's bounds has no θ: said, not marked.
        let theta = match theta {
            Ok(t) => t,
            Err(e) => {
                obs.notice(&Notice::note(format!(
                    "{}: designs[{i}] (`{name}`) is not marked on the front: {}",
                    loaded.source,
                    e.chain_message()
                )));
                continue;
            }
        };
        if theta == problem.theta0 && list[0].0 == "start" {
            list[0].0 = name;
        } else {
            list.push((name, theta));
        }
    }
    list.into_iter()
        .map(|(name, theta)| {
            let (x, y) = goals.evaluate(&theta)?;
            Ok(Marked {
                name,
                values: problem.structure.as_dyn().physical_values(&theta),
                x,
                y,
            })
        })
        .collect()
}

/// Units and labels of the goals.
pub struct Labels {
    /// Goal 1.
    pub x: String,
    /// Goal 2.
    pub y: String,
    /// Goal 1's unit.
    pub x_unit: String,
    /// Goal 2's unit.
    pub y_unit: String,
}

/// The goals' labels and units for tables and figures.
pub fn labels(problem: &Study, spec: &FrontSpec) -> Labels {
    let p = &problem.points[0].plant;
    let unit = |name: &str, ratio: bool| -> String {
        if ratio {
            "-".into()
        } else {
            p.physical_index(name)
                .map_or("-", |i| p.physical[i].unit)
                .to_string()
        }
    };
    let (x, x_unit) = match &spec.x {
        Goal1::Cost => ("cost".to_string(), "-".to_string()),
        Goal1::Output { name, ratio } => (
            if *ratio {
                format!("{name} / static load")
            } else {
                name.clone()
            },
            unit(name, *ratio),
        ),
    };
    let y = if spec.ratio {
        format!("{} / static load", spec.y)
    } else {
        spec.y.clone()
    };
    Labels {
        x,
        y,
        x_unit,
        y_unit: unit(&spec.y_outputs[0], spec.ratio),
    }
}

/// Flags that override the config's `[front]` fields (`None`: the config's).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrontOverrides {
    /// Goal 1 (`cost` or an output).
    pub x: Option<String>,
    /// Goal 2 (outputs, `name[*]` for all).
    pub y: Option<String>,
    /// Goal 2 as a ratio to the static load (`Some(false)`: in SI units).
    pub ratio: Option<bool>,
    /// Number of points.
    pub points: Option<usize>,
    /// The ε range as `LO:HI`.
    pub range: Option<String>,
}

impl FrontSpec {
    /// The spec of the config's `[front]` with `overrides` applied, for `problem` (see
    /// [`FrontSpec::from_section`]); `range_source` says where the range comes from
    /// (`front.range`, `--range`, or `optima` when none is given).
    pub fn from_config(
        loaded: &Loaded,
        problem: &Study,
        overrides: &FrontOverrides,
    ) -> Result<FrontSpec> {
        let mut section = loaded.config.front.clone();
        if overrides.x.is_some() {
            section.x.clone_from(&overrides.x);
            if overrides.x.as_deref() == Some("cost") {
                section.x_ratio = None;
            }
        }
        if overrides.y.is_some() {
            section.y.clone_from(&overrides.y);
            section.ratio = None;
        }
        if overrides.ratio.is_some() {
            section.ratio = overrides.ratio;
        }
        if let Some(n) = overrides.points {
            section.points = Some(n);
        }
        let mut range_source = "front.range";
        if let Some(r) = &overrides.range {
            section.range = Some(parse_range(r)?);
            range_source = "--range";
        }
        let mut spec = FrontSpec::from_section(&section, problem).map_err(|e| {
            if range_source == "--range" {
                invalid!("{} (from --range)", e.chain_message())
            } else {
                e
            }
        })?;
        spec.range_source = if spec.range.is_some() {
            range_source
        } else {
            "optima"
        };
        Ok(spec)
    }
}

/// The JSON document of a front (`front.json`): the goals, the planned and finished points
/// (kind, ε, goals, parameters, termination, dominance, slope, constraints), the marked
/// designs, and whether it is complete.
pub fn document(
    problem: &Study,
    spec: &FrontSpec,
    lab: &Labels,
    tr: &Trace,
    designs: &[Marked],
    elapsed: f64,
    complete: bool,
) -> Value {
    use crate::document::num_or_null;
    let named = |vals: &[f64]| crate::document::named(&problem.names, vals);
    let points: Vec<Value> = tr
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            json!({
                "index": i,
                "kind": p.kind.name(),
                "epsilon": num_or_null(p.epsilon),
                "x": num_or_null(p.x),
                "y": num_or_null(p.y),
                "parameters": named(&p.values),
                "termination": p.termination,
                "converged": p.converged,
                "dominated": p.dominated,
                "active": p.active,
                "slope": num_or_null(p.slope),
                "iterations": p.iterations,
                "evaluations": p.evaluations,
                "constraints": p.constraints.iter().map(|c| json!({
                    "output": c.output,
                    "point": c.point,
                    "unit": c.unit,
                    "value": num_or_null(c.value),
                    "limit": num_or_null(c.limit),
                    "active": c.active,
                    "multiplier": num_or_null(c.multiplier),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let units = crate::document::units(&problem.names, &problem.units);
    let doc = json!({
        "complete": complete,
        "method": "epsilon-constraint",
        "x": { "goal": spec.x_name(), "label": lab.x, "unit": lab.x_unit, "ratio": spec.x_ratio() },
        "y": {
            "goal": spec.y, "label": lab.y, "unit": lab.y_unit, "ratio": spec.ratio,
            "outputs": spec.y_outputs,
        },
        "range_source": spec.range_source,
        "optima_y": [
            tr.optima.0.map_or(Value::Null, num_or_null),
            tr.optima.1.map_or(Value::Null, num_or_null),
        ],
        "planned_epsilon": tr.planned,
        "operating_points": problem.points.len(),
        "parameter_units": units,
        "points": points,
        "designs": designs.iter().map(|d| json!({
            "name": d.name,
            "x": num_or_null(d.x),
            "y": num_or_null(d.y),
            "parameters": named(&d.values),
        })).collect::<Vec<_>>(),
        "converged": tr.points.iter().filter(|p| p.converged).count(),
        "not_converged": tr.points.iter().filter(|p| !p.converged).map(|p| p.epsilon).collect::<Vec<_>>(),
        "dominated": tr.points.iter().filter(|p| p.dominated).count(),
        "elapsed_s": elapsed,
    });
    doc
}
