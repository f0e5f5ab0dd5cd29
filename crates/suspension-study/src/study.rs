//! The resolved study ([`Study`]: vehicle, operating points, structure, start, settings,
//! constraints) and what is done with it: designs evaluated ([`Design`]) and optimized (one
//! translation of the driver's errors into the user's terms, [`driver_result`]). Building one
//! from a config is in `build.rs`.

use crate::config::Loaded;
use crate::error::{Context, Result, StudyError};
use crate::observer::{Notice, Observer};
use nalgebra::DMatrix;
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, H2Error, LinearStructure, MultiModel,
    Outcome, Settings, Stability,
};
use vehicle_models::{
    infinite_report, report_at, rms_constraint, OutputLimit, PlantSpec, Report, VehicleDescription,
    VehiclePlant,
};

/// Largest Padé order of the wheelbase delay a configuration may ask for
/// (`shaping_filters::delay::MAX_PADE_ORDER`).
pub const MAX_PADE_ORDER: usize = shaping_filters::delay::MAX_PADE_ORDER;

/// Largest weight of an operating point (`road.points[].weight`); only ratios matter.
pub const MAX_POINT_WEIGHT: f64 = 1e6;

/// The message for a start the stability rule rejects: the abscissa, the margin it must stay
/// below and what that usually means. `n` states, `stability` at the start.
pub fn not_stabilizing_message(stability: &structured_h2::Stability, n: usize) -> String {
    use crate::config::num;
    let (a, m) = (stability.abscissa, stability.margin);
    let what = if a > m {
        "it is unstable (a mode grows)".to_string()
    } else if a >= 0.0 {
        "it is marginal (abscissa within rounding of 0: an undamped or rigid-body mode, e.g. a \
         zero spring or damper)"
            .to_string()
    } else {
        format!(
            "it is stable only by {} 1/s, less than the stability rule's margin {} 1/s \
             (1e3·n·ε·‖Ac‖_F with n = {n}, ‖Ac‖_F = {}), so its cost cannot be computed reliably; \
             this usually means badly scaled input (a value orders of magnitude outside the \
             others')",
            num(-a),
            num(m),
            num(m / (structured_h2::stability::NUMERICAL_MARGIN * n as f64 * f64::EPSILON))
        )
    };
    format!(
        "the start does not stabilize the closed loop: spectral abscissa {} 1/s, a stable loop \
         needs < -{} 1/s; {what}",
        num(a),
        num(m)
    )
}

/// The gain structure of a problem.
#[derive(Debug, Clone)]
pub enum Structure {
    /// A linear pattern (passive kinds and `linear`).
    Linear(LinearStructure),
    /// Every entry free (`active-sof`).
    Full(FullStaticOutputFeedback),
    /// A passive structure whose dampers share one damping ratio
    /// (`structure.tie_damping_ratio`; nonlinear in its parameters).
    DampingRatio(vehicle_models::SharedDampingRatio),
}

impl Structure {
    /// As the trait object the optimizer takes.
    pub fn as_dyn(&self) -> &dyn GainStructure {
        match self {
            Structure::Linear(s) => s,
            Structure::Full(s) => s,
            Structure::DampingRatio(s) => s,
        }
    }
}

/// One operating point of a (multi-model) problem.
#[derive(Debug, Clone)]
pub struct Point {
    /// Weight in the objective.
    pub weight: f64,
    /// The generalized plant.
    pub plant: VehiclePlant,
    /// Name of a load case (`road.points[i].name`).
    pub name: Option<String>,
    /// The load case's vehicle (`road.points[i].vehicle` merged over the config's), `None`
    /// when the point uses the problem's vehicle: what [`Study::at_speed`] rebuilds.
    pub vehicle: Option<VehicleDescription>,
}

impl Point {
    /// The point's resolved road (speed, roughness, cutoff, delay order, track model): the
    /// one its plant was built with.
    pub fn road(&self) -> &shaping_filters::RoadSpec {
        &self.plant.spec.road
    }
    /// Speed, m/s.
    pub fn speed(&self) -> f64 {
        self.road().speed
    }
    /// Roughness coefficient, m²/(cycle/m).
    pub fn gr(&self) -> f64 {
        self.road().gr
    }
}

/// A design problem.
#[derive(Debug, Clone)]
pub struct Study {
    /// Where it came from (for messages).
    pub source: String,
    /// The vehicle.
    pub vehicle: VehicleDescription,
    /// Plant options shared by all points (speed and roughness are per point).
    pub spec: PlantSpec,
    /// Operating points.
    pub points: Vec<Point>,
    /// Gain structure.
    pub structure: Structure,
    /// Parameter names.
    pub names: Vec<String>,
    /// Parameter units.
    pub units: Vec<String>,
    /// Start `θ`.
    pub theta0: Vec<f64>,
    /// Optimizer settings (including the driver's start search and restarts; `interrupt` is
    /// the caller's cancellation, [`Study::set_interrupt`]).
    pub settings: Settings,
    /// `[[constraints]]`: hard RMS limits, held at every point.
    pub constraints: Vec<ConstraintSpec>,
    /// Per parameter: where its bound comes from (`structure.bounds.<name>`, the sag limit),
    /// `None` for parameters without an explicit bound.
    pub bound_sources: Vec<Option<String>>,
    /// Warnings and notes found while the study was resolved from its config (the config's
    /// own are [`Loaded::notices`]).
    pub notices: Vec<Notice>,
}

/// One `[[constraints]]` entry, checked against the plant's outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintSpec {
    /// The physical output's name.
    pub output: String,
    /// Its limit.
    pub limit: OutputLimit,
    /// The config field (`constraints[i]`), for messages.
    pub field: String,
}

/// One constraint at a design (per operating point).
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintReport {
    /// Output name.
    pub output: String,
    /// Index of the operating point.
    pub point: usize,
    /// SI unit of the output.
    pub unit: &'static str,
    /// RMS value at the design, SI.
    pub value: f64,
    /// Limit, SI (a ratio converted with the static load).
    pub limit: f64,
    /// On (or beyond) its limit.
    pub active: bool,
    /// KKT multiplier `μ ≥ 0` (`dJ*/d limit = −μ`), 0 when inactive; NaN for a design
    /// that was not optimized with the constraints (`evaluate`).
    pub multiplier: f64,
}

/// A parameter on a bound at a design.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundReport {
    /// Parameter name.
    pub parameter: String,
    /// `"lower"` or `"upper"`.
    pub side: &'static str,
    /// The bound (physical units).
    pub bound: f64,
    /// Where the bound comes from (`structure.bounds.kf`, `structure.max_sag (front: 0.12 m)`,
    /// `nonnegative` for a `θ²` parameter at 0).
    pub source: String,
}

/// The outer loop's summary for a constrained design.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedSummary {
    /// Why it stopped.
    pub termination: structured_h2::ConstrainedTermination,
    /// Outer iterations.
    pub outer_iterations: usize,
    /// `max_i (σ_i / b_i − 1)⁺`.
    pub max_violation: f64,
    /// `max_k |θ_k (∇J + Σ μ_i ∇σ_i)_k|`: the Lagrangian's gradient in relative units.
    pub lagrangian_gradient_inf: f64,
}

/// A design evaluated (and possibly optimized) on a problem's points.
#[derive(Debug, Clone)]
pub struct Design {
    /// Name (e.g. `optimal passive`).
    pub name: String,
    /// Parameter names.
    pub names: Vec<String>,
    /// Parameter units.
    pub units: Vec<String>,
    /// Physical parameter values.
    pub values: Vec<f64>,
    /// The gain `F`.
    pub gain: DMatrix<f64>,
    /// The objective `Σ w_k J_k`.
    pub cost: f64,
    /// Reports per operating point (every value `+∞` at a point whose closed loop is not
    /// stable, [`vehicle_models::infinite_report`]).
    pub reports: Vec<Report>,
    /// Stability of the closed loop at each operating point (the workspace's one rule).
    pub stability: Vec<Stability>,
    /// `∂cost/∂p`: the gradient of the objective `Σ w_k J_k` with respect to the physical
    /// parameter values (per N/m, per N s/m; [`GainStructure::physical_gradient`]); `None` when
    /// the objective is infinite.
    pub gradient: Option<Vec<f64>>,
    /// `∂cost/∂θ`: the same gradient with respect to the optimizer's variables `θ` (for the
    /// square transform `p = θ²`, `∂cost/∂θ = 2θ ∂cost/∂p`); `None` when the objective is
    /// infinite.
    pub gradient_theta: Option<Vec<f64>>,
    /// The optimizer's outcome, when optimized (its `restarts` counts the driver's BFGS
    /// restarts after a stall). For a constrained run: the last inner run, with the
    /// iterations and evaluations of all of them, the cost `J` and, as `gradient`, the
    /// Lagrangian's `∇J + Σ μ_i ∇σ_i`.
    pub outcome: Option<Outcome>,
    /// Constraint values per point (when the problem has `[[constraints]]`).
    pub constraints: Vec<ConstraintReport>,
    /// The outer loop's summary (constrained runs only).
    pub constrained: Option<ConstrainedSummary>,
    /// Parameters on a bound of their range (optimized designs).
    pub active_bounds: Vec<BoundReport>,
}

impl Design {
    /// Whether the optimizer converged (the outer loop's verdict for a constrained run).
    pub fn converged(&self) -> bool {
        match (&self.constrained, &self.outcome) {
            (Some(c), _) => c.termination.is_converged(),
            (None, Some(o)) => o.termination.is_converged(),
            (None, None) => true,
        }
    }
    /// The termination's name (`GradientTolerance`, …; `Converged`, `Infeasible`, … for a
    /// constrained run).
    pub fn termination(&self) -> String {
        match (&self.constrained, &self.outcome) {
            (Some(c), _) => format!("{:?}", c.termination),
            (None, Some(o)) => format!("{:?}", o.termination),
            (None, None) => "-".into(),
        }
    }
}

impl Study {
    /// `θ` of each `[[designs]]` entry of `loaded`, by name: its `gain` rows, or its
    /// `values` over the start (the structure's parameters it does not name keep the start's).
    pub fn design_thetas(&self, loaded: &Loaded) -> Vec<(String, Result<Vec<f64>>)> {
        loaded
            .config
            .designs
            .iter()
            .map(|ds| {
                let theta = match &ds.gain {
                    Some(rows) => self.theta_from_gain_rows(rows),
                    None => self.theta_from_named(&self.theta0, &ds.values),
                };
                (ds.name.clone(), theta)
            })
            .collect()
    }

    /// Every `[[designs]]` entry as `(name, θ)` ([`Study::design_thetas`]); the first that
    /// the structure cannot represent is an error naming it.
    pub fn designs(&self, loaded: &Loaded) -> Result<Vec<(String, Vec<f64>)>> {
        self.design_thetas(loaded)
            .into_iter()
            .enumerate()
            .map(|(i, (name, theta))| {
                let theta = theta.map_err(|e| {
                    invalid!(
                        "{}: designs[{i}] ({name}): {}",
                        self.source,
                        e.chain_message()
                    )
                })?;
                Ok((name, theta))
            })
            .collect()
    }

    /// The designs `suspension evaluate` reports: the start when the config has no
    /// `[[designs]]`, else each of them ([`Study::designs`]), evaluated.
    pub fn evaluate_designs(&self, loaded: &Loaded) -> Result<Vec<Design>> {
        if loaded.config.designs.is_empty() {
            return Ok(vec![self.evaluate("start", &self.theta0)?]);
        }
        self.designs(loaded)?
            .into_iter()
            .map(|(name, theta)| self.evaluate(&name, &theta))
            .collect()
    }

    /// The stability of the closed loop at `theta` by the one rule (the least stable point),
    /// `None` if it cannot be computed.
    pub fn start_stability(&self, theta: &[f64]) -> Option<structured_h2::Stability> {
        let s = self.structure.as_dyn();
        let mut worst: Option<structured_h2::Stability> = None;
        for p in self.points.iter().filter(|p| p.weight > 0.0) {
            let st = Evaluator::new(&p.plant.plant, s)
                .ok()?
                .stability(theta)
                .ok()?;
            if worst.is_none_or(|w| st.excess() > w.excess()) {
                worst = Some(st);
            }
        }
        worst
    }

    /// The plant of this problem's vehicle at another speed/roughness.
    pub fn plant_at(&self, speed: f64, gr: f64) -> Result<VehiclePlant> {
        plant_at(&self.vehicle, &self.spec, speed, gr)
    }

    /// The whole study at another speed: every operating point (its load case, roughness and
    /// weight) rebuilt at `speed`, the structure, start, settings and `[[constraints]]` kept
    /// (what `suspension sweep` optimizes at each speed).
    pub fn at_speed(&self, speed: f64) -> Result<Study> {
        let mut points = Vec::with_capacity(self.points.len());
        for (i, p) in self.points.iter().enumerate() {
            let plant = plant_at(
                p.vehicle.as_ref().unwrap_or(&self.vehicle),
                &self.spec,
                speed,
                p.gr(),
            )
            .with_context(|| match &p.name {
                Some(n) => format!("operating point `{n}` at {speed} m/s"),
                None if self.points.len() > 1 => format!("road.points[{i}] at {speed} m/s"),
                None => format!("at {speed} m/s"),
            })?;
            points.push(Point {
                weight: p.weight,
                plant,
                name: p.name.clone(),
                vehicle: p.vehicle.clone(),
            });
        }
        Ok(Study {
            source: self.source.clone(),
            vehicle: self.vehicle.clone(),
            spec: self.spec.clone(),
            points,
            structure: self.structure.clone(),
            names: self.names.clone(),
            units: self.units.clone(),
            theta0: self.theta0.clone(),
            settings: self.settings.clone(),
            constraints: self.constraints.clone(),
            bound_sources: self.bound_sources.clone(),
            notices: Vec::new(),
        })
    }

    /// Makes `interrupt` (the caller's cancellation: Ctrl-C, `KeyboardInterrupt`, a cancel
    /// button) stop every optimization of this study at its best point, and multi-point
    /// studies between points.
    pub fn set_interrupt(&mut self, interrupt: structured_h2::Interrupt) {
        self.settings.interrupt = Some(interrupt);
    }

    /// Whether the caller's cancellation ([`Study::set_interrupt`]) was triggered.
    pub fn is_interrupted(&self) -> bool {
        self.settings
            .interrupt
            .as_ref()
            .is_some_and(structured_h2::Interrupt::is_triggered)
    }

    /// `θ` for physical values by name (missing names keep `base`).
    pub fn theta_from_named(
        &self,
        base: &[f64],
        values: &std::collections::BTreeMap<String, f64>,
    ) -> Result<Vec<f64>> {
        if matches!(self.structure, Structure::Full(_)) {
            if values.is_empty() {
                return Ok(base.to_vec());
            }
            bail!("parameter values by name need a passive or linear structure; give `gain` for active-sof");
        }
        let s = self.structure.as_dyn();
        let mut phys = s.physical_values(base);
        for (k, v) in values {
            let i = self.names.iter().position(|n| n == k).ok_or_else(|| {
                invalid!(
                    "unknown parameter `{k}` (parameters: {})",
                    self.names.join(", ")
                )
            })?;
            if !v.is_finite() {
                bail!("parameter `{k}` = {v} is not finite");
            }
            check_plausible(&format!("values.{k}"), *v, &self.units[i])?;
            phys[i] = *v;
        }
        // The structure's own inverse of its parameter transforms.
        Ok(s.theta_from_values(&phys)?)
    }

    /// `θ` of a full gain given as rows (active-sof only).
    pub fn theta_from_gain_rows(&self, rows: &[Vec<f64>]) -> Result<Vec<f64>> {
        let Structure::Full(s) = &self.structure else {
            bail!("`gain` is only for structure kind `active-sof`");
        };
        let f = matrix_from_rows("gain", rows)?;
        Ok(s.theta_from_gain(&f)?)
    }

    /// Evaluates `θ` on every point (through the optimizer's own evaluator: one cost route and
    /// one stability rule for tables and optimization): the reports, the stability and the
    /// gradient of the objective in physical units and in `θ`. A point whose closed loop is not
    /// stable is reported with infinite values (not an error), so that a design can be shown
    /// as unstable next to the others.
    pub fn evaluate(&self, name: &str, theta: &[f64]) -> Result<Design> {
        let s = self.structure.as_dyn();
        let gain = s.gain(theta)?;
        let values = s.physical_values(theta);
        let mut reports = Vec::new();
        let mut stability = Vec::new();
        let mut cost = 0.0;
        // Σ w_k ∂J_k/∂F, while every weighted point is finite.
        let mut djdf = Some(DMatrix::zeros(gain.nrows(), gain.ncols()));
        for p in &self.points {
            let at = || format!("design `{name}` at {} m/s", p.speed());
            let mut ev = Evaluator::new(&p.plant.plant, s)
                .map_err(vehicle_models::VehicleError::from)
                .with_context(at)?;
            // The report first: at a stable θ its factorization serves the stability and the
            // gradient below (one Schur factorization per point).
            let r = match report_at(&p.plant, &mut ev, theta) {
                Err(vehicle_models::VehicleError::Unstable { .. }) => infinite_report(&p.plant),
                other => other.with_context(at)?,
            };
            let st = ev.stability(theta).with_context(at)?;
            // A point of weight 0 does not enter the objective (0 · ∞ would be NaN).
            if p.weight > 0.0 {
                cost += p.weight * r.cost;
                if let Some(sum) = djdf.as_mut() {
                    match ev.gain_gradient(theta).with_context(at)? {
                        Some(g) if r.cost.is_finite() => *sum += g * p.weight,
                        _ => djdf = None,
                    }
                }
            }
            stability.push(st);
            reports.push(r);
        }
        let (gradient, gradient_theta) = match djdf.filter(|_| cost.is_finite()) {
            Some(g) => {
                let mut gp = vec![0.0; s.n_params()];
                let mut gt = vec![0.0; s.n_params()];
                s.physical_gradient(theta, &g, &mut gp);
                s.pullback(theta, &g, &mut gt);
                (Some(gp), Some(gt))
            }
            None => (None, None),
        };
        Ok(Design {
            name: name.into(),
            names: self.names.clone(),
            units: self.units.clone(),
            values,
            gain,
            cost,
            reports,
            stability,
            gradient,
            gradient_theta,
            outcome: None,
            constraints: if self.constraints.is_empty() {
                Vec::new()
            } else {
                self.constraint_values(theta)
                    .with_context(|| format!("constraints of design `{name}`"))?
            },
            constrained: None,
            active_bounds: Vec::new(),
        })
    }

    /// The constraints of every point, in `structured_h2`'s terms (point-major).
    pub(crate) fn rms_constraints(&self) -> Result<Vec<(usize, structured_h2::RmsConstraint)>> {
        let mut out = Vec::new();
        for (k, p) in self.points.iter().enumerate() {
            for c in &self.constraints {
                let rc = rms_constraint(&p.plant, k, &c.output, c.limit, &c.field)?;
                out.push((k, rc));
            }
        }
        Ok(out)
    }

    /// The parameters of `theta` on a bound, with the bound's source.
    pub fn active_bounds(&self, theta: &[f64]) -> Vec<BoundReport> {
        let untied;
        let (s, theta) = match &self.structure {
            Structure::Linear(s) => (s, theta),
            // The springs and untied parameters carry the bounds; `ζ` (last) has none.
            Structure::DampingRatio(d) => match d.untied_part() {
                Ok(u) => {
                    untied = u;
                    (&untied, &theta[..theta.len().saturating_sub(1)])
                }
                Err(_) => return Vec::new(),
            },
            Structure::Full(_) => return Vec::new(),
        };
        structured_h2::active_bounds(s, theta, 1e-6)
            .into_iter()
            .map(|a| BoundReport {
                parameter: a.name.clone(),
                side: match a.side {
                    structured_h2::BoundSide::Lower => "lower",
                    structured_h2::BoundSide::Upper => "upper",
                },
                bound: a.bound,
                source: self
                    .bound_sources
                    .get(a.index)
                    .cloned()
                    .flatten()
                    .unwrap_or_else(|| "nonnegative".into()),
            })
            .collect()
    }

    /// The constraint values of `theta` (every point), without multipliers.
    pub fn constraint_values(&self, theta: &[f64]) -> Result<Vec<ConstraintReport>> {
        let s = self.structure.as_dyn();
        let mut out = Vec::new();
        // One evaluator per point (the constraints come point by point): its factorization at
        // `theta` serves every constraint of the point.
        let mut current: Option<(usize, Evaluator)> = None;
        for (k, c) in self.rms_constraints()? {
            let p = &self.points[k].plant;
            if current.as_ref().is_some_and(|(j, _)| *j != k) {
                current = None;
            }
            let (_, ev) = match current {
                Some(ref mut c) => c,
                None => current.insert((k, Evaluator::new(&p.plant, s)?)),
            };
            let v = ev.output_variances(theta, &c.cp, &c.dp)?[0].sqrt();
            let unit = p
                .physical_index(&c.name)
                .map_or("-", |i| p.physical[i].unit);
            out.push(ConstraintReport {
                output: c.name.clone(),
                point: k,
                unit,
                value: v,
                limit: c.max_rms,
                active: v >= c.max_rms * (1.0 - 1e-6),
                multiplier: f64::NAN,
            });
        }
        Ok(out)
    }

    /// Optimizes from `theta0` with the library driver ([`structured_h2::optimize`]: start check
    /// or search, zero-start lift, stall restarts), on one point or all of them.
    pub fn optimize(
        &self,
        name: &str,
        theta0: &[f64],
        observer: &mut dyn Observer,
    ) -> Result<Design> {
        let s = self.structure.as_dyn();
        let models: Vec<(&lti_core::GeneralizedPlant, f64)> = self
            .points
            .iter()
            .map(|p| (&p.plant.plant, p.weight))
            .collect();
        if !self.constraints.is_empty() {
            return self.optimize_constrained(name, theta0, &models, observer);
        }
        let run = {
            let mut on_iterate = crate::observer::iterations(observer, name);
            if models.len() == 1 {
                let mut ev = Evaluator::new(models[0].0, s)?;
                structured_h2::optimize_with_observer(
                    &mut ev,
                    theta0,
                    &self.settings,
                    &mut on_iterate,
                )
            } else {
                let mut mm = MultiModel::new(&models, s)?;
                structured_h2::optimize_with_observer(
                    &mut mm,
                    theta0,
                    &self.settings,
                    &mut on_iterate,
                )
            }
        };
        let outcome = self.driver_result(run, theta0)?;
        if let Some(found) = &outcome.start_search {
            let s = self.structure.as_dyn();
            let show = |theta: &[f64]| -> String {
                self.names
                    .iter()
                    .zip(s.physical_values(theta))
                    .take(8)
                    .map(|(n, v)| format!("{n} = {}", crate::config::num(v)))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let before = self.start_stability(theta0).map_or(String::new(), |st| {
                format!(
                    " (spectral abscissa {} 1/s)",
                    crate::config::num(st.abscissa)
                )
            });
            observer.notice(&Notice::note(format!(
                "{}: `{name}`: the start{before} does not stabilize the closed loop; searched a \
                 stabilizing start in {} evaluations (abscissa {} 1/s) and optimized from it: {}{} \
                 (`start.find_stabilizing = false` refuses such a start instead)",
                self.source,
                found.evaluations,
                crate::config::num(found.abscissa),
                show(&found.theta),
                if self.names.len() > 8 { ", …" } else { "" }
            )));
        }
        let mut d = self.evaluate(name, &outcome.theta)?;
        d.active_bounds = self.active_bounds(&outcome.theta);
        d.outcome = Some(outcome);
        Ok(d)
    }

    /// The driver's errors in the terms of the config (`theta0`: the start, to explain why it
    /// was refused).
    pub fn driver_result<T>(&self, run: structured_h2::Result<T>, theta0: &[f64]) -> Result<T> {
        let start = self.start_stability(theta0);
        driver_result(
            run,
            &self.source,
            start.as_ref(),
            self.points[0].plant.plant.n_states(),
            Remedy::Config,
        )
    }

    /// [`Study::optimize`] with `[[constraints]]`: the augmented Lagrangian of
    /// `structured_h2::constrained` over every point.
    fn optimize_constrained(
        &self,
        name: &str,
        theta0: &[f64],
        models: &[(&lti_core::GeneralizedPlant, f64)],
        observer: &mut dyn Observer,
    ) -> Result<Design> {
        let s = self.structure.as_dyn();
        let cons = self.rms_constraints()?;
        let mm = MultiModel::new(models, s)?;
        let mut cp = structured_h2::ConstrainedProblem::new(
            mm,
            cons.iter().map(|(_, c)| c.clone()).collect(),
        )?;
        let settings = structured_h2::ConstrainedSettings::with_inner(self.settings.clone());
        let run = structured_h2::optimize_constrained_with_observer(
            &mut cp,
            theta0,
            &settings,
            &mut |_, info| observer.iteration(name, info),
        );
        let out = self.driver_result(run, theta0)?;
        let mut d = self.evaluate(name, &out.theta)?;
        d.constraints = cons
            .iter()
            .zip(&out.constraints)
            .map(|((k, _), c)| {
                let p = &self.points[*k].plant;
                ConstraintReport {
                    output: c.name.clone(),
                    point: *k,
                    unit: p
                        .physical_index(&c.name)
                        .map_or("-", |i| p.physical[i].unit),
                    value: c.value,
                    limit: c.limit,
                    active: c.active,
                    multiplier: c.multiplier,
                }
            })
            .collect();
        d.constrained = Some(ConstrainedSummary {
            termination: out.termination,
            outer_iterations: out.outer_iterations,
            max_violation: out.max_violation,
            lagrangian_gradient_inf: out
                .lagrangian_gradient
                .iter()
                .zip(&out.theta)
                .fold(0.0f64, |m, (g, t)| m.max((g * t).abs())),
        });
        d.active_bounds = self.active_bounds(&out.theta);
        let mut o = out.last_inner;
        // The optimality test of the constrained problem (the Lagrangian's projected gradient).
        o.stationarity.clone_from(&out.stationarity);
        o.theta.clone_from(&out.theta);
        o.cost = out.cost;
        o.h2_norm = out.cost.sqrt();
        o.gradient.clone_from(&out.lagrangian_gradient);
        o.iterations = out.iterations;
        o.evaluations = out.evaluations;
        o.gradient_evaluations = out.gradient_evaluations;
        d.outcome = Some(o);
        Ok(d)
    }
}

/// A matrix from rows, checking they have equal lengths and finite entries.
pub fn matrix_from_rows(what: &str, rows: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    if let Some(i) = rows.iter().position(|r| r.len() != nc) {
        bail!(
            "`{what}`: row {i} has {} entries, row 0 has {nc}",
            rows[i].len()
        );
    }
    for (i, r) in rows.iter().enumerate() {
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            bail!("`{what}`: entry ({i}, {j}) is not finite");
        }
    }
    Ok(DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}

/// What a user can change when the driver refuses a start: the config's `[start]`, or the
/// start of a user plant (`--no-find-stabilizing`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// A config's study.
    Config,
    /// A user plant ([`crate::user_plant`]).
    UserPlant,
    /// A network file ([`crate::network`]).
    Network,
}

/// The driver's errors in the user's terms, the one translation for every study: the start
/// refused (why, from its `stability`, and what to change), an infinite start cost; other
/// errors get `source` as context. The numerical errors keep their kind
/// ([`StudyError::Explained`]).
pub fn driver_result<T>(
    run: structured_h2::Result<T>,
    source: &str,
    start: Option<&Stability>,
    n_states: usize,
    remedy: Remedy,
) -> Result<T> {
    let explained = |message: String, cause: H2Error| StudyError::Explained {
        message,
        cause: Box::new(cause),
    };
    match run {
        Err(H2Error::NotStabilizing { abscissa }) => {
            let why = match start {
                Some(st) => not_stabilizing_message(st, n_states),
                None => format!(
                    "the start does not stabilize the closed loop (spectral abscissa {})",
                    crate::config::num(abscissa)
                ),
            };
            let fix = match remedy {
                Remedy::Config => {
                    "change [start], or let the optimizer search a stabilizing start \
                     (remove `start.find_stabilizing = false`)"
                }
                Remedy::UserPlant => {
                    "change the start, or drop --no-find-stabilizing to search a stabilizing start"
                }
                Remedy::Network => {
                    "change the start values of the coefficients, or let the optimizer search a \
                     stabilizing start (`optimizer.find_stabilizing_start = true`)"
                }
            };
            Err(explained(
                format!("{source}: {why}; {fix}"),
                H2Error::NotStabilizing { abscissa },
            ))
        }
        Err(e @ H2Error::InfiniteStartCost) => {
            let fix = match remedy {
                Remedy::Config => {
                    "the H2 norm overflows (check the scale of `[cost.weights]`, the road and \
                     the vehicle's fields)"
                }
                Remedy::UserPlant => "the H2 norm overflows f64 (rescale B1, C1 or D12)",
                Remedy::Network => {
                    "the H2 norm overflows (check the scale of the outputs' weights and the \
                     excitations' intensities)"
                }
            };
            Err(explained(
                format!(
                    "{source}: the cost is infinite at the start although the closed loop is \
                     stable: {fix}"
                ),
                e,
            ))
        }
        Err(e @ H2Error::NoStabilizingStart { .. }) => {
            let why = match start {
                Some(st) => not_stabilizing_message(st, n_states),
                None => "the start does not stabilize the closed loop".into(),
            };
            let fix = match remedy {
                Remedy::Config => "change [start]",
                Remedy::UserPlant | Remedy::Network => "change the start",
            };
            Err(StudyError::from(e).within(format!(
                "{source}: {why}; searching a stabilizing start failed ({fix})"
            )))
        }
        other => other.with_context(|| source.to_string()),
    }
}

/// A spring (N/m), damper (N s/m) or inerter (kg) value within the plausible ranges of a vehicle's own
/// fields (`vehicle_models::ranges`): `kf = 1e15` would otherwise surface as a closed loop too
/// badly scaled for the stability rule, far from its cause.
pub(crate) fn check_plausible(field: &str, v: f64, unit: &str) -> Result<()> {
    let max = match unit {
        "N/m" => vehicle_models::ranges::MAX_STIFFNESS,
        "N s/m" => vehicle_models::ranges::MAX_DAMPING,
        "kg" => vehicle_models::ranges::MAX_INERTANCE,
        _ => return Ok(()),
    };
    if v.abs() > max {
        bail!(
            "`{field}` = {} {unit} is above the plausible range (at most {} {unit}, as for the \
             vehicle's own springs and dampers; a typo?)",
            crate::config::short(v),
            crate::config::short(max)
        );
    }
    Ok(())
}

pub(crate) fn plant_at(
    vehicle: &VehicleDescription,
    spec: &PlantSpec,
    speed: f64,
    gr: f64,
) -> Result<VehiclePlant> {
    let mut s = spec.clone();
    s.road.speed = speed;
    s.road.gr = gr;
    Ok(vehicle_models::build_plant(vehicle, &s)?)
}
