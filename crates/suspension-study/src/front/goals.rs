//! The goals of a front as objectives on the study's plants: goal 1 (the cost or one output),
//! goal 2's outputs as hard RMS constraints at every point, and the solves of one front point.

use super::*;

/// The goals of a problem: the output rows at every point and the objectives' plants.
pub(super) struct Goals<'p> {
    pub(super) problem: &'p Study,
    pub(super) spec: &'p FrontSpec,
    /// Per point: goal 2's rows and their scales `s_i` (1/W or 1).
    pub(super) y_rows: Vec<(DMatrix<f64>, DMatrix<f64>, Vec<f64>)>,
    /// Per point: goal 1's row, scaled (output goals).
    pub(super) x_rows: Option<Vec<(DMatrix<f64>, DMatrix<f64>)>>,
    /// Plants whose H2 cost is goal 1's objective (output goals).
    pub(super) x_plants: Option<Vec<GeneralizedPlant>>,
    /// Plants whose H2 cost is `Σ_i (s_i σ_i)²` (goal 2's smooth stand-in).
    pub(super) y_plants: Vec<GeneralizedPlant>,
    /// The config's constraints, every point.
    pub(super) user: Vec<(usize, RmsConstraint)>,
}

/// A row `(cp, dp)` and its scale for output `name` at point `k`.
fn row(
    problem: &Study,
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
        .map_err(|e| invalid!("{}: {e}", problem.source))?;
    Ok((c.cp, c.dp, 1.0 / c.max_rms))
}

fn stack_rows(rows: &[(DMatrix<f64>, DMatrix<f64>)]) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (rows[0].0.ncols(), rows[0].1.ncols());
    let cp = DMatrix::from_fn(rows.len(), n, |i, j| rows[i].0[(0, j)]);
    let dp = DMatrix::from_fn(rows.len(), m, |i, j| rows[i].1[(0, j)]);
    (cp, dp)
}

/// The result of one optimization.
pub(super) struct Solved {
    pub(super) theta: Vec<f64>,
    pub(super) termination: String,
    pub(super) converged: bool,
    pub(super) interrupted: bool,
    pub(super) iterations: usize,
    pub(super) evaluations: usize,
    /// `(point, output, value, limit, active, multiplier)` of every constraint, in the order
    /// given (the config's first).
    pub(super) constraints: Vec<(usize, String, f64, f64, bool, f64)>,
}

impl<'p> Goals<'p> {
    pub(super) fn new(problem: &'p Study, spec: &'p FrontSpec) -> Result<Self> {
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

    pub(super) fn weights(&self) -> Vec<f64> {
        self.problem.points.iter().map(|p| p.weight).collect()
    }

    /// `(x, y)` at `theta`, exactly (`+∞` where a point is not stabilized).
    pub(super) fn evaluate(&self, theta: &[f64]) -> Result<(f64, f64)> {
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
    pub(super) fn solve(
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
                termination: crate::document::termination_name(&o.termination),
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
    pub(super) fn point(&self, kind: PointKind, epsilon: f64, sol: Solved) -> Result<FrontPoint> {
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
