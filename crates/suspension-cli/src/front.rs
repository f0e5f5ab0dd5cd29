//! `suspension front`: the trade-off front between two goals (issue 16, part 6) by the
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
//! `θ₂` ([`lexicographic_y_end`]). The points in between are ε-constraint solves. A user range makes
//! every point an ε-constraint solve.
//!
//! Results are filtered for dominance ([`dominated`]): a point another point beats in both
//! goals (beyond a relative tolerance) is flagged `dominated`; points whose optimization did not
//! converge are flagged as in the sweep (`*` in the table, `converged = false`, crosses in the
//! figures). `slope` is `dx/dε` from the multipliers of the goal-2 constraints (the KKT
//! sensitivity `dJ*/db = −μ`, [`structured_h2::constrained`]).
//!
//! Output: the files of a run ([`SET`]) are one [`ResultSet`], as for the sweep: a complete run
//! replaces `--out`'s set; a run cut short by Ctrl-C or by an error after some points writes its
//! finished points to `OUT/partial/` (`complete: false`) and leaves `OUT` untouched.

use crate::config::{self, FrontSection, Loaded};
use crate::output::{csv_num, write_atomic, Csv, ResultSet};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::problem::{ConstraintReport, Problem};
use crate::progress::Progress;
use crate::report::num_or_null;
use anyhow::{anyhow, bail, Context, Result};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use serde_json::{json, Map, Value};
use std::path::PathBuf;
use std::time::Instant;
use structured_h2::{
    ConstrainedProblem, ConstrainedSettings, ConstrainedTermination, Evaluator, MultiModel,
    RmsConstraint, Termination,
};
use vehicle_models::{rms_constraint, OutputKind, OutputLimit};

/// Every file a front may write into its folder; `front.json` (the manifest, with `complete`)
/// is committed last.
pub const SET: [&str; 6] = [
    "front.csv",
    "front.json",
    "front.svg",
    "front.png",
    "parameters.svg",
    "parameters.png",
];

/// The subfolder of `--out` that receives the finished points of an interrupted or failed run.
pub const PARTIAL: &str = "partial";

/// Default number of points.
pub const DEFAULT_POINTS: usize = 15;

/// Largest number of points.
pub const MAX_POINTS: usize = 500;

/// Relative tolerance of the dominance test ([`dominated`]): differences below it (relative to
/// each goal's largest magnitude on the front) are ties.
pub const DOMINANCE_TOLERANCE: f64 = 1e-6;

/// Command-line options of `suspension front` (each overrides its `[front]` field).
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Writes front.csv, front.json, front.svg/.png (the front with the start design and any\n\
                  [[designs]] marked) and parameters.svg/.png (the parameters along the front) into --out, as\n\
                  one set. Ctrl-C stops the optimization in progress; the finished points go to OUT/partial/\n\
                  (complete: false), OUT is left as it was; exit status 130. A table goes to stdout.\n\
                  Examples:\n  suspension front examples/paper_full_car.toml --out front/\n  \
                  suspension front examples/front_comfort_road_holding.toml --points 9 --range 0.115:0.16"
)]
pub struct Args {
    /// TOML configuration.
    pub config: PathBuf,
    /// Goal 1 (minimized): `cost` or a physical output (default: `front.x`, `cost`).
    #[arg(long, value_name = "GOAL")]
    pub x: Option<String>,
    /// Goal 2 (bounded by ε): physical outputs, `name[*]` for all (default: `front.y`,
    /// `tyre_force[*]`).
    #[arg(long, value_name = "OUTPUTS")]
    pub y: Option<String>,
    /// Goal 2 as a ratio to the static load (the default for tyre forces).
    #[arg(long, overrides_with = "no_ratio")]
    pub ratio: bool,
    /// Goal 2 in SI units.
    #[arg(long, overrides_with = "ratio")]
    pub no_ratio: bool,
    /// Number of points (default: `front.points`, 15).
    #[arg(long, value_name = "N")]
    pub points: Option<usize>,
    /// ε range `LO:HI` in goal 2's units (default: `front.range`, else between the optima).
    #[arg(long, value_name = "LO:HI", allow_hyphen_values = true)]
    pub range: Option<String>,
    /// Output folder (an interrupted or failed run writes its finished points to OUT/partial/
    /// and leaves OUT's files as they were).
    #[arg(long, default_value = "front")]
    pub out: PathBuf,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Also write the JSON to FILE (`-` for standard output, then no table is printed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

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
fn is_tyre(problem: &Problem, name: &str) -> bool {
    let p = &problem.points[0].plant;
    p.physical_index(name)
        .is_some_and(|i| matches!(p.physical[i].kind, OutputKind::TyreForce(_)))
}

fn output_list(problem: &Problem) -> String {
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
    pub fn from_section(section: &FrontSection, problem: &Problem) -> Result<FrontSpec> {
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
                    .map_err(|e| anyhow!("{src}: {e}"))?;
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
                .map_err(|e| anyhow!("{src}: {e}"))?;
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
            anyhow!(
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

/// The goals of a problem: the output rows at every point and the objectives' plants.
struct Goals<'p> {
    problem: &'p Problem,
    spec: &'p FrontSpec,
    /// Per point: goal 2's rows and their scales `s_i` (1/W or 1).
    y_rows: Vec<(DMatrix<f64>, DMatrix<f64>, Vec<f64>)>,
    /// Per point: goal 1's row, scaled (output goals).
    x_rows: Option<Vec<(DMatrix<f64>, DMatrix<f64>)>>,
    /// Plants whose H2 cost is goal 1's objective (output goals).
    x_plants: Option<Vec<GeneralizedPlant>>,
    /// Plants whose H2 cost is `Σ_i (s_i σ_i)²` (goal 2's smooth stand-in).
    y_plants: Vec<GeneralizedPlant>,
    /// The config's constraints, every point.
    user: Vec<(usize, RmsConstraint)>,
}

/// A row `(cp, dp)` and its scale for output `name` at point `k`.
fn row(
    problem: &Problem,
    k: usize,
    name: &str,
    ratio: bool,
    field: &str,
) -> Result<(DMatrix<f64>, DMatrix<f64>, f64)> {
    let limit = if ratio {
        OutputLimit::MaxRatio(1.0)
    } else {
        OutputLimit::Max(1.0)
    };
    let c = rms_constraint(&problem.points[k].plant, k, name, limit, field)
        .map_err(|e| anyhow!("{}: {e}", problem.source))?;
    Ok((c.cp, c.dp, 1.0 / c.max_rms))
}

fn stack_rows(rows: &[(DMatrix<f64>, DMatrix<f64>)]) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (rows[0].0.ncols(), rows[0].1.ncols());
    let cp = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].0[(0, j)]);
    let dp = DMatrix::from_fn(rows.len(), m, |i, j| rows[i].1[(0, j)]);
    (cp, dp)
}

/// The result of one optimization.
struct Solved {
    theta: Vec<f64>,
    termination: String,
    converged: bool,
    interrupted: bool,
    iterations: usize,
    evaluations: usize,
    /// `(point, output, value, limit, active, multiplier)` of every constraint, in the order
    /// given (the config's first).
    constraints: Vec<(usize, String, f64, f64, bool, f64)>,
}

impl<'p> Goals<'p> {
    fn new(problem: &'p Problem, spec: &'p FrontSpec) -> Result<Self> {
        let mut y_rows = Vec::new();
        let mut y_plants = Vec::new();
        let mut x_rows = Vec::new();
        let mut x_plants = Vec::new();
        for (k, p) in problem.points.iter().enumerate() {
            let mut rows = Vec::new();
            let mut scales = Vec::new();
            for n in &spec.y_outputs {
                let (cp, dp, s) = row(problem, k, n, spec.ratio, "front.y")?;
                rows.push((cp, dp));
                scales.push(s);
            }
            let (cp, dp) = stack_rows(&rows);
            let sc = DMatrix::from_fn(cp.nrows(), cp.ncols(), |i, j| cp[(i, j)] * scales[i]);
            let sd = DMatrix::from_fn(dp.nrows(), dp.ncols(), |i, j| dp[(i, j)] * scales[i]);
            y_plants.push(
                structured_h2::output_cost_plant(&p.plant.plant, &sc, &sd)
                    .with_context(|| format!("{}: goal 2 `{}`", problem.source, spec.y))?,
            );
            y_rows.push((cp, dp, scales));
            if let Goal1::Output { name, ratio } = &spec.x {
                let (cp, dp, s) = row(problem, k, name, *ratio, "front.x")?;
                let (cp, dp) = (cp * s, dp * s);
                x_plants.push(
                    structured_h2::output_cost_plant(&p.plant.plant, &cp, &dp)
                        .with_context(|| format!("{}: goal 1 `{name}`", problem.source))?,
                );
                x_rows.push((cp, dp));
            }
        }
        let is_output = matches!(spec.x, Goal1::Output { .. });
        Ok(Goals {
            problem,
            spec,
            y_rows,
            x_rows: is_output.then_some(x_rows),
            x_plants: is_output.then_some(x_plants),
            y_plants,
            user: problem.rms_constraints()?,
        })
    }

    fn weights(&self) -> Vec<f64> {
        self.problem.points.iter().map(|p| p.weight).collect()
    }

    /// `(x, y)` at `theta`, exactly (`+∞` where a point is not stabilized).
    fn evaluate(&self, theta: &[f64]) -> Result<(f64, f64)> {
        let s = self.problem.structure.as_dyn();
        let mut y = 0.0f64;
        let mut x = 0.0;
        let wsum: f64 = self.weights().iter().sum();
        for (k, p) in self.problem.points.iter().enumerate() {
            let mut ev = Evaluator::new(&p.plant.plant, s)?;
            let (cp, dp, sc) = &self.y_rows[k];
            let v = ev.output_variances(theta, cp, dp)?;
            for (vi, si) in v.iter().zip(sc) {
                y = y.max(vi.sqrt() * si);
            }
            if p.weight > 0.0 {
                x += p.weight
                    * match &self.x_rows {
                        None => ev.cost(theta)?,
                        Some(rows) => ev.output_variances(theta, &rows[k].0, &rows[k].1)?[0],
                    };
            }
        }
        if self.x_rows.is_some() {
            x = (x / wsum).sqrt();
        }
        Ok((if x.is_nan() { f64::INFINITY } else { x }, y))
    }

    /// Minimizes goal 1 (`y_objective = false`) or goal 2's stand-in from `theta0`, under the
    /// config's constraints and, with `eps`, goal 2 ≤ ε at every point.
    fn solve(
        &self,
        y_objective: bool,
        eps: Option<f64>,
        theta0: &[f64],
        observer: &mut dyn FnMut(&structured_h2::IterationInfo),
    ) -> Result<Solved> {
        let pr = self.problem;
        let s = pr.structure.as_dyn();
        let plants: Vec<&GeneralizedPlant> = match (y_objective, &self.x_plants) {
            (true, _) => self.y_plants.iter().collect(),
            (false, Some(xp)) => xp.iter().collect(),
            (false, None) => pr.points.iter().map(|p| &p.plant.plant).collect(),
        };
        let models: Vec<(&GeneralizedPlant, f64)> =
            plants.into_iter().zip(self.weights()).collect();
        let mut cons: Vec<RmsConstraint> = self.user.iter().map(|(_, c)| c.clone()).collect();
        if let Some(e) = eps {
            for (k, (cp, dp, sc)) in self.y_rows.iter().enumerate() {
                for (i, name) in self.spec.y_outputs.iter().enumerate() {
                    cons.push(RmsConstraint {
                        name: name.clone(),
                        model: k,
                        cp: cp.rows(i, 1).into_owned(),
                        dp: dp.rows(i, 1).into_owned(),
                        max_rms: e / sc[i],
                    });
                }
            }
        }
        let mut mm = MultiModel::new(&models, s)?;
        if cons.is_empty() {
            let run =
                structured_h2::optimize_with_observer(&mut mm, theta0, &pr.settings, observer);
            let o = pr.driver_result(run, theta0)?;
            return Ok(Solved {
                converged: o.termination.is_converged(),
                interrupted: o.termination == Termination::Interrupted,
                termination: crate::report::termination_name(&o.termination),
                iterations: o.iterations,
                evaluations: o.evaluations,
                theta: o.theta,
                constraints: Vec::new(),
            });
        }
        let points: Vec<usize> = cons.iter().map(|c| c.model).collect();
        let mut cp = ConstrainedProblem::new(mm, cons)?;
        let settings = ConstrainedSettings::with_inner(pr.settings.clone());
        let run = structured_h2::optimize_constrained_with_observer(
            &mut cp,
            theta0,
            &settings,
            &mut |_, info| observer(info),
        );
        let o = pr.driver_result(run, theta0)?;
        Ok(Solved {
            converged: o.termination.is_converged(),
            interrupted: o.termination == ConstrainedTermination::Interrupted,
            termination: format!("{:?}", o.termination),
            iterations: o.iterations,
            evaluations: o.evaluations,
            constraints: o
                .constraints
                .iter()
                .zip(points)
                .map(|(c, k)| (k, c.name.clone(), c.value, c.limit, c.active, c.multiplier))
                .collect(),
            theta: o.theta,
        })
    }

    /// A front point from a solve.
    fn point(&self, kind: PointKind, epsilon: f64, sol: Solved) -> Result<FrontPoint> {
        let (x, y) = self.evaluate(&sol.theta)?;
        let n_user = self.user.len();
        // dx/dε: Σ over goal 2's constraints of −μ_i ∂b_i/∂ε (b_i = ε/s_i); for an output
        // goal, x = √(J/Σw) and dx = dJ/(2 x Σw).
        let dj: f64 = sol.constraints[n_user.min(sol.constraints.len())..]
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (k, j) = (i / self.spec.y_outputs.len(), i % self.spec.y_outputs.len());
                -c.5 / self.y_rows[k].2[j]
            })
            .sum();
        let slope = match kind {
            PointKind::XOptimum => 0.0,
            PointKind::YOptimum => f64::NAN,
            PointKind::Epsilon if self.x_rows.is_some() => {
                let wsum: f64 = self.weights().iter().sum();
                dj / (2.0 * x * wsum)
            }
            PointKind::Epsilon => dj,
        };
        let active = kind == PointKind::YOptimum
            || sol.constraints[n_user.min(sol.constraints.len())..]
                .iter()
                .any(|c| c.4);
        let constraints = sol
            .constraints
            .iter()
            .map(|(k, name, v, l, a, m)| {
                let p = &self.problem.points[*k].plant;
                ConstraintReport {
                    output: name.clone(),
                    point: *k,
                    unit: p.physical_index(name).map_or("-", |i| p.physical[i].unit),
                    value: *v,
                    limit: *l,
                    active: *a,
                    multiplier: *m,
                }
            })
            .collect();
        Ok(FrontPoint {
            epsilon,
            kind,
            values: self.problem.structure.as_dyn().physical_values(&sol.theta),
            theta: sol.theta,
            x,
            y,
            termination: sol.termination,
            converged: sol.converged,
            dominated: false,
            active,
            slope,
            constraints,
            iterations: sol.iterations,
            evaluations: sol.evaluations,
        })
    }
}

/// Traces the front of `spec` on `problem` into `trace` (module docs), reporting on `bar`.
/// Returns early with the points finished so far when Ctrl-C
/// ([`crate::interrupt::global`]) is triggered; on an error `trace` keeps the finished points.
/// The dominance flags are set at the end ([`finish`]).
pub fn trace(problem: &Problem, spec: &FrontSpec, bar: &Progress, trace: &mut Trace) -> Result<()> {
    let interrupt = crate::interrupt::global();
    let goals = Goals::new(problem, spec)?;
    let n = spec.points;
    let what = "goal-1 optimum".to_string();
    bar.message(format!("{what}: evaluating the start"));
    let sx = goals.solve(false, None, &problem.theta0, &mut bar.observer(&what))?;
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
            let sy = goals.solve(true, None, &problem.theta0, &mut bar.observer(&what))?;
            if sy.interrupted {
                let mut px = px;
                px.epsilon = y_hi;
                trace.points.push(px);
                return Ok(());
            }
            let py = goals.point(PointKind::YOptimum, f64::NAN, sy)?;
            let py = lexicographic_y_end(&goals, py, bar)?;
            let y_lo = py.y;
            trace.optima.1 = Some(y_lo);
            if y_lo.is_nan() || y_lo >= y_hi * (1.0 - DOMINANCE_TOLERANCE) {
                // No trade-off: goal 1's optimum is also goal 2's (within the tolerance).
                eprintln!(
                    "note: goal 2 at goal 1's optimum ({}) is not above goal 2's own optimum ({}): \
                     the goals do not conflict, the front is one point",
                    config::num(y_hi),
                    config::num(y_lo)
                );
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
            bar.inc();
            let inner = trace.planned[1..n - 1].to_vec();
            let last = solve_interior(&goals, &inner, &theta_x, bar, trace)?;
            if last && !interrupt.is_triggered() {
                trace.points.push(py);
                bar.inc();
            }
            return Ok(());
        }
    };
    trace.planned = grid(lo, hi, n);
    let planned = trace.planned.clone();
    solve_interior(&goals, &planned, &theta_x, bar, trace)?;
    Ok(())
}

/// Goal 2's end of the front as the lexicographic optimum it claims to be (issue 22, item 6):
/// with several goal-2 outputs or points, the minimizer `θ₂` of the smooth stand-in leaves goal
/// 1 unoptimized (on the full car a design with the same largest tyre ratio and 1.7 % less seat
/// acceleration exists), so goal 1 is minimized subject to goal 2 ≤ `y(θ₂)`, from `θ₂`. For one
/// output at one point the stand-in is goal 2 itself and its minimizer is the whole feasible
/// set of that constraint: `py` is kept. The stand-in's point is kept too when the ε solve does
/// not converge or is not better.
fn lexicographic_y_end(goals: &Goals<'_>, py: FrontPoint, bar: &Progress) -> Result<FrontPoint> {
    let single = goals.spec.y_outputs.len() * goals.problem.points.len() == 1;
    if single || !py.y.is_finite() {
        return Ok(py);
    }
    let what = "goal-2 optimum (goal 1 at its level)".to_string();
    let Ok(sol) = goals.solve(false, Some(py.y), &py.theta, &mut bar.observer(&what)) else {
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
    bar: &Progress,
    trace: &mut Trace,
) -> Result<bool> {
    let interrupt = crate::interrupt::global();
    let total = trace.planned.len();
    let mut warm = theta_x.to_vec();
    for &e in eps {
        if interrupt.is_triggered() {
            return Ok(false);
        }
        let what = format!(
            "point {}/{total}, ε = {}",
            trace.points.len() + 1,
            config::num(e)
        );
        bar.message(format!("{what}: starting"));
        // Warm start; from goal 1's optimum if the previous design is refused.
        let sol = match goals.solve(false, Some(e), &warm, &mut bar.observer(&what)) {
            Ok(s) => s,
            Err(_) => goals
                .solve(false, Some(e), theta_x, &mut bar.observer(&what))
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
        bar.inc();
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
pub fn marked(loaded: &Loaded, problem: &Problem, spec: &FrontSpec) -> Result<Vec<Marked>> {
    let goals = Goals::new(problem, spec)?;
    let mut list: Vec<(String, Vec<f64>)> = vec![("start".into(), problem.theta0.clone())];
    for (i, ds) in loaded.config.designs.iter().enumerate() {
        let theta = match &ds.gain {
            Some(rows) => problem.theta_from_gain_rows(rows),
            None => problem.theta_from_named(&problem.theta0, &ds.values),
        };
        // A design outside the structure's bounds has no θ: said, not marked.
        let theta = match theta {
            Ok(t) => t,
            Err(e) => {
                eprintln!(
                    "note: {}: designs[{i}] (`{}`) is not marked on the front: {e:#}",
                    loaded.source, ds.name
                );
                continue;
            }
        };
        if theta == problem.theta0 && list[0].0 == "start" {
            list[0].0.clone_from(&ds.name);
        } else {
            list.push((ds.name.clone(), theta));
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
struct Labels {
    x: String,
    y: String,
    x_unit: String,
    y_unit: String,
}

fn labels(problem: &Problem, spec: &FrontSpec) -> Labels {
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

/// Runs `suspension front` (module docs).
pub fn run(args: &Args) -> Result<()> {
    let interrupt = crate::interrupt::global();
    let loaded = config::load(&args.config)?;
    let problem = Problem::from_config(&loaded)?;
    let mut section = loaded.config.front.clone();
    if args.x.is_some() {
        section.x.clone_from(&args.x);
        if args.x.as_deref() == Some("cost") {
            section.x_ratio = None;
        }
    }
    if args.y.is_some() {
        section.y.clone_from(&args.y);
        section.ratio = None;
    }
    if args.ratio {
        section.ratio = Some(true);
    } else if args.no_ratio {
        section.ratio = Some(false);
    }
    if let Some(n) = args.points {
        section.points = Some(n);
    }
    let mut range_source = "front.range";
    if let Some(r) = &args.range {
        section.range = Some(parse_range(r)?);
        range_source = "--range";
    }
    let mut spec = FrontSpec::from_section(&section, &problem).map_err(|e| {
        if range_source == "--range" {
            anyhow!("{e:#} (from --range)")
        } else {
            e
        }
    })?;
    if spec.range.is_some() {
        spec.range_source = range_source;
    } else {
        spec.range_source = "optima";
    }
    let designs = marked(&loaded, &problem, &spec)?;
    let t0 = Instant::now();
    let bar = Progress::new("front", Some(spec.points as u64), !args.quiet);
    let mut tr = Trace::default();
    let result = trace(&problem, &spec, &bar, &mut tr);
    bar.finish();
    finish(&mut tr);
    let elapsed = t0.elapsed().as_secs_f64();
    let was_interrupted = interrupt.is_triggered();
    let complete = result.is_ok() && !was_interrupted && tr.points.len() == tr.planned.len();
    let partial_dir = args.out.join(PARTIAL);
    let dir = if complete { &args.out } else { &partial_dir };
    let lab = labels(&problem, &spec);
    let write = || -> Result<String> {
        let mut set = ResultSet::new(dir, "front", &SET, "front.json")?;
        let text = write_all(
            &mut set, &problem, &spec, &lab, &tr, &designs, elapsed, complete,
        )?;
        set.commit()?;
        Ok(text)
    };
    if tr.points.is_empty() {
        result?;
        eprintln!(
            "front: interrupted before the first point was finished: nothing written, {} left as it was",
            args.out.display()
        );
        return Ok(());
    }
    if let Err(e) = result {
        write()?;
        eprintln!(
            "error while tracing the front; the {} finished points were written to {} (complete: false), {} left as it was",
            tr.points.len(),
            partial_dir.display(),
            args.out.display()
        );
        return Err(e);
    }
    let text = write()?;
    if complete {
        crate::output::remove_set(&partial_dir, &SET);
    }
    match &args.json {
        Some(p) if complete || p.as_os_str() == "-" => write_atomic(p, text.as_bytes())?,
        Some(p) => eprintln!(
            "note: {} not written: the front is incomplete (its JSON is in {})",
            p.display(),
            partial_dir.display()
        ),
        None => {}
    }
    if args.json.as_ref().is_none_or(|p| p.as_os_str() != "-") {
        crate::output::print(&summary(&problem, &lab, &tr, &designs))?;
    }
    eprintln!(
        "front: {} of {} points in {elapsed:.2} s; files in {}",
        tr.points.len(),
        tr.planned.len(),
        dir.display()
    );
    let bad: Vec<String> = tr
        .points
        .iter()
        .filter(|p| !p.converged)
        .map(|p| format!("{} at ε = {}", p.termination, config::num(p.epsilon)))
        .collect();
    if !bad.is_empty() {
        eprintln!(
            "warning: {} of {} points did not converge ({}): they are the best designs found, \
             marked `*` in the table, `converged = false` in front.csv and with crosses in the figures",
            bad.len(),
            tr.points.len(),
            bad.join("; ")
        );
    }
    if was_interrupted {
        eprintln!(
            "interrupted: the {} points finished so far were written to {} (complete: false); {} left as it was",
            tr.points.len(),
            partial_dir.display(),
            args.out.display()
        );
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        vehicle_models::format_sig(v, 5)
    } else {
        "inf".into()
    }
}

/// The table on standard output.
fn summary(problem: &Problem, lab: &Labels, tr: &Trace, designs: &[Marked]) -> String {
    use crate::report::{Align, Table};
    let mut cols: Vec<(String, Align, usize)> = vec![
        ("#".into(), Align::Right, 2),
        (format!("ε [{}]", lab.y_unit), Align::Right, 10),
        (format!("{} [{}]", lab.x, lab.x_unit), Align::Right, 10),
        (format!("{} [{}]", lab.y, lab.y_unit), Align::Right, 10),
    ];
    for (n, u) in problem.names.iter().zip(&problem.units).take(8) {
        cols.push((format!("{n} [{u}]"), Align::Right, 10));
    }
    cols.push(("".into(), Align::Left, 0));
    let spec: Vec<(&str, Align, usize)> = cols.iter().map(|c| (c.0.as_str(), c.1, c.2)).collect();
    let mut t = Table::new(&spec);
    for (i, p) in tr.points.iter().enumerate() {
        let mut cells = vec![(i + 1).to_string(), fmt(p.epsilon), fmt(p.x), fmt(p.y)];
        cells.extend(p.values.iter().take(8).map(|v| fmt(*v)));
        let mut flag = Vec::new();
        match p.kind {
            PointKind::XOptimum => flag.push("goal-1 optimum".to_string()),
            PointKind::YOptimum => flag.push("goal-2 optimum".to_string()),
            PointKind::Epsilon => {}
        }
        if !p.converged {
            flag.push(format!("* {}", p.termination));
        }
        if p.dominated {
            flag.push("dominated".into());
        }
        cells.push(flag.join(", "));
        t.row(cells);
    }
    let mut s = t.render();
    if tr.points.iter().any(|p| !p.converged) {
        s.push_str(
            "* not converged: the optimizer stopped before meeting its tolerances; the row is the \
             best design it found\n",
        );
    }
    if !designs.is_empty() {
        let mut d = Table::new(&[
            ("design", Align::Left, 6),
            (&format!("{} [{}]", lab.x, lab.x_unit), Align::Right, 10),
            (&format!("{} [{}]", lab.y, lab.y_unit), Align::Right, 10),
        ]);
        for m in designs {
            d.row(vec![m.name.clone(), fmt(m.x), fmt(m.y)]);
        }
        s.push('\n');
        s.push_str(&d.render());
    }
    s
}

/// Stages the set's files in `set`; returns the JSON text (also for `--json`).
#[allow(clippy::too_many_arguments)]
fn write_all(
    set: &mut ResultSet,
    problem: &Problem,
    spec: &FrontSpec,
    lab: &Labels,
    tr: &Trace,
    designs: &[Marked],
    elapsed: f64,
    complete: bool,
) -> Result<String> {
    // CSV.
    let mut header = vec![
        "index".to_string(),
        "kind".into(),
        format!("epsilon [{}]", lab.y_unit),
        format!("x: {} [{}]", lab.x, lab.x_unit),
        format!("y: {} [{}]", lab.y, lab.y_unit),
    ];
    for (n, u) in problem.names.iter().zip(&problem.units) {
        header.push(format!("{n} [{u}]"));
    }
    for h in [
        "slope dx/depsilon".to_string(),
        "active".into(),
        "iterations [-]".into(),
        "evaluations [-]".into(),
        "termination".into(),
        "converged".into(),
        "dominated".into(),
    ] {
        header.push(h);
    }
    let mut csv = Csv::new(&header)?;
    for (i, p) in tr.points.iter().enumerate() {
        let mut v = vec![
            i.to_string(),
            p.kind.name().to_string(),
            csv_num(p.epsilon),
            csv_num(p.x),
            csv_num(p.y),
        ];
        v.extend(p.values.iter().map(|x| csv_num(*x)));
        v.push(csv_num(p.slope));
        v.push(p.active.to_string());
        v.push(p.iterations.to_string());
        v.push(p.evaluations.to_string());
        v.push(p.termination.clone());
        v.push(p.converged.to_string());
        v.push(p.dominated.to_string());
        csv.row(v)?;
    }
    set.write("front.csv", &csv.into_bytes()?)?;
    // JSON.
    let named = |vals: &[f64]| -> Value {
        let mut m = Map::new();
        for (n, v) in problem.names.iter().zip(vals) {
            m.insert(n.clone(), num_or_null(*v));
        }
        Value::Object(m)
    };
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
    let units: Map<String, Value> = problem
        .names
        .iter()
        .zip(&problem.units)
        .map(|(n, u)| (n.clone(), json!(u)))
        .collect();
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
    let mut text = serde_json::to_string_pretty(&doc).context("serializing JSON")?;
    text.push('\n');
    set.write("front.json", text.as_bytes())?;
    if tr.points.len() >= 2 {
        let (f, p) = figures(problem, lab, tr, designs);
        set.write("front.svg", &f.svg()?)?;
        set.write("front.png", &f.png()?)?;
        set.write("parameters.svg", &p.svg()?)?;
        set.write("parameters.png", &p.png()?)?;
    }
    Ok(text)
}

fn not_converged(tr: &Trace, f: &dyn Fn(&FrontPoint) -> Vec<(f64, f64)>) -> Option<Series> {
    let points: Vec<(f64, f64)> = tr
        .points
        .iter()
        .filter(|p| !p.converged)
        .flat_map(f)
        .collect();
    (!points.is_empty()).then(|| Series {
        label: "not converged".into(),
        points,
        kind: LineKind::Markers,
    })
}

/// The front (goal 2 against goal 1, the designs marked) and the parameters along it.
fn figures(problem: &Problem, lab: &Labels, tr: &Trace, designs: &[Marked]) -> (Figure, Figure) {
    let on: Vec<&FrontPoint> = tr.points.iter().filter(|p| !p.dominated).collect();
    let mut front_line: Vec<(f64, f64)> = on.iter().map(|p| (p.x, p.y)).collect();
    front_line.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut series = vec![Series {
        label: "front (non-dominated)".into(),
        points: front_line,
        kind: LineKind::Solid,
    }];
    let dom: Vec<(f64, f64)> = tr
        .points
        .iter()
        .filter(|p| p.dominated)
        .map(|p| (p.x, p.y))
        .collect();
    if !dom.is_empty() {
        series.push(Series {
            label: "dominated".into(),
            points: dom,
            kind: LineKind::Markers,
        });
    }
    series.extend(not_converged(tr, &|p| vec![(p.x, p.y)]));
    for d in designs
        .iter()
        .filter(|d| d.x.is_finite() && d.y.is_finite())
    {
        series.push(Series {
            label: d.name.clone(),
            points: vec![(d.x, d.y)],
            kind: LineKind::Markers,
        });
    }
    let front = Figure {
        cols: 1,
        panels: vec![Panel {
            title: "Trade-off front".into(),
            x_label: format!("{} [{}]", lab.x, lab.x_unit),
            y_label: format!("{} [{}]", lab.y, lab.y_unit),
            log_x: false,
            log_y: false,
            series,
        }],
    };
    let mut units: Vec<&str> = Vec::new();
    for u in &problem.units {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    let kinds = [
        LineKind::Solid,
        LineKind::Dashed,
        LineKind::Dotted,
        LineKind::DashDot,
    ];
    let params = Figure {
        cols: units.len().clamp(1, 2),
        panels: units
            .iter()
            .map(|u| {
                let idx: Vec<usize> = (0..problem.names.len())
                    .filter(|&i| problem.units[i] == *u)
                    .collect();
                let what = match *u {
                    "N/m" => "stiffness",
                    "N s/m" => "damping",
                    _ => "parameter",
                };
                Panel {
                    title: format!("{what} along the front"),
                    x_label: format!("{} [{}]", lab.y, lab.y_unit),
                    y_label: format!("{what} [{u}]"),
                    log_x: false,
                    log_y: false,
                    series: idx
                        .iter()
                        .enumerate()
                        .map(|(k, &i)| Series {
                            label: problem.names[i].clone(),
                            points: tr.points.iter().map(|p| (p.y, p.values[i])).collect(),
                            kind: kinds[k % 4],
                        })
                        .chain(not_converged(tr, &|p| {
                            idx.iter().map(|&i| (p.y, p.values[i])).collect()
                        }))
                        .collect(),
                }
            })
            .collect(),
    };
    (front, params)
}
