//! From a configuration to an optimization problem (plants, structure, start, settings), and
//! the results the subcommands print.

use crate::config::{Loaded, MaxSag, StructureKind, TransformKind};
use crate::error::{Context, Result, StudyError};
use crate::observer::{Notice, Observer};
use nalgebra::DMatrix;
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, H2Error, LinearStructure, MultiModel,
    Outcome, Settings, Stability, Transform,
};
use vehicle_models::{
    build_plant, infinite_report, passive_structure, report_at, rms_constraint, sag_bounds,
    OutputLimit, PlantSpec, Report, Symmetry, VehicleDescription, VehiclePlant,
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
    /// Speed, m/s.
    pub speed: f64,
    /// Roughness coefficient, m²/(cycle/m).
    pub gr: f64,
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

/// A road error of `road.points[i]` naming the point's field.
fn point_error(src: &str, i: usize, e: shaping_filters::FilterError) -> StudyError {
    match e {
        shaping_filters::FilterError::InvalidRoad { field, reason } => {
            invalid!("{src}: invalid `road.points[{i}].{field}`: {reason}")
        }
        e => StudyError::from(e).within(format!("{src}: road.points[{i}]")),
    }
}

fn transform(kind: TransformKind) -> Transform {
    match kind {
        TransformKind::Free => Transform::Free,
        TransformKind::Square => Transform::Square,
        TransformKind::Fixed => Transform::Fixed,
    }
}

impl Study {
    /// Builds the problem a configuration describes.
    pub fn from_config(loaded: &Loaded) -> Result<Study> {
        let src = loaded.source.clone();
        let cfg = &loaded.config;
        let mut vehicle = loaded.vehicle()?;
        crate::hardware::apply_design_seats(&cfg.structure, &mut vehicle)
            .with_context(|| src.clone())?;
        for (i, d) in cfg.designs.iter().enumerate() {
            if let Some(j) = cfg.designs[..i].iter().position(|e| e.name == d.name) {
                // Tables, legends and the JSON list would show two designs under one name.
                bail!(
                    "{src}: `designs[{i}].name` = `{}` repeats designs[{j}]: design names must be unique",
                    d.name
                );
            }
        }
        let mut notices: Vec<Notice> = vehicle
            .warnings()
            .into_iter()
            .map(|w| Notice::warning(format!("{src}: vehicle: {w}")))
            .collect();
        cfg.cost.weights.validate().map_err(|e| match e {
            vehicle_models::VehicleError::InvalidField { field, reason } => {
                invalid!("{src}: invalid `cost.{field}`: {reason}")
            }
            e => StudyError::from(e).within(src.clone()),
        })?;
        let road = &cfg.road;
        if road.spectrum.is_none()
            && road.profile.is_none()
            && road.fit != shaping_filters::FitOptions::default()
        {
            // Ignored otherwise (issue 22, item 14): the paper's filter (eq. 12) is exact.
            bail!(
                "{src}: `road.fit` applies to a fitted filter, for `road.spectrum` or \
                 `road.profile`; this road has neither (the class or `gr` gives the paper's \
                 filter, eq. 12, exactly): remove `road.fit` or give a spectrum"
            );
        }
        let base = road.spec_in(&loaded.dir).with_context(|| src.clone())?;
        if let Some(_) = &road.profile {
            if let (None, shaping_filters::TwoTrackRoad::Correlated { coherence_cutoff }) =
                (road.model, base.model)
            {
                notices.push(Notice::note(format!(
                    "{src}: `road.profile` has two tracks: designing for correlated tracks with the fitted coherence cutoff {} cycle/m (set `road.model` to choose)",
                    vehicle_models::format_sig(coherence_cutoff, 4))));
            }
        }
        let spec = PlantSpec {
            road: base.clone(),
            comfort_filter: cfg.cost.comfort_filter,
            weights: cfg.cost.weights.clone(),
        };
        let mut pts: Vec<(f64, f64, f64)> = Vec::new();
        let mut variants: Vec<(Option<String>, Option<VehicleDescription>)> = Vec::new();
        if road.points.is_empty() {
            pts.push((base.speed, base.gr, 1.0));
            variants.push((None, None));
        } else {
            for (i, p) in road.points.iter().enumerate() {
                let at = base
                    .at(p.speed, p.class, p.gr)
                    .map_err(|e| point_error(&src, i, e))?;
                if !(p.weight.is_finite() && p.weight >= 0.0) {
                    bail!(
                        "{src}: `road.points[{i}].weight` must be finite and >= 0, got {}",
                        p.weight
                    );
                }
                if p.weight > MAX_POINT_WEIGHT {
                    bail!(
                        "{src}: `road.points[{i}].weight` = {} is above the plausible range (at \
                         most {MAX_POINT_WEIGHT:e}; only the ratios of the weights matter: scale \
                         them all down)",
                        crate::config::short(p.weight)
                    );
                }
                if let Some(name) = &p.name {
                    if name.trim().is_empty() {
                        bail!(
                            "{src}: `road.points[{i}].name` is empty: give a name or leave it out"
                        );
                    }
                    if let Some(j) = road.points[..i]
                        .iter()
                        .position(|q| q.name.as_deref() == Some(name.as_str()))
                    {
                        // Tables, JSON and sweep columns are keyed by the point's name.
                        bail!(
                            "{src}: `road.points[{i}].name` = `{name}` repeats road.points[{j}]: \
                             point names must be unique"
                        );
                    }
                }
                pts.push((at.speed, at.gr, p.weight));
                let v = match &p.vehicle {
                    Some(t) => Some(loaded.vehicle_variant(
                        &vehicle,
                        t,
                        &format!("road.points[{i}].vehicle"),
                    )?),
                    None => None,
                };
                variants.push((p.name.clone(), v));
            }
        }
        if pts.iter().all(|p| p.2 == 0.0) {
            bail!(
                "{src}: every `road.points[].weight` is 0: the objective is identically zero; \
                 give at least one point a positive weight"
            );
        }
        let mut points = Vec::with_capacity(pts.len());
        for (i, (&(speed, gr, weight), (name, variant))) in pts.iter().zip(variants).enumerate() {
            let plant = plant_at(variant.as_ref().unwrap_or(&vehicle), &spec, speed, gr)
                .with_context(|| {
                    if road.points.is_empty() {
                        src.clone()
                    } else {
                        format!("{src}: road.points[{i}]")
                    }
                })?;
            points.push(Point {
                speed,
                gr,
                weight,
                plant,
                name,
                vehicle: variant,
            });
        }
        let (structure, names, units, theta0, scales, bound_sources) =
            build_structure(loaded, &vehicle, &points).with_context(|| src.clone())?;
        let mut constraints = Vec::with_capacity(cfg.constraints.len());
        for (i, c) in cfg.constraints.iter().enumerate() {
            let field = format!("constraints[{i}]");
            let limit = match (c.max, c.max_ratio) {
                (Some(v), None) => OutputLimit::Max(v),
                (None, Some(r)) => OutputLimit::MaxRatio(r),
                _ => bail!("{src}: `{field}` needs exactly one of `max` and `max_ratio`"),
            };
            for p in &points {
                rms_constraint(&p.plant, 0, &c.output, limit, &field)
                    .map_err(|e| invalid!("{src}: {e}"))?;
            }
            constraints.push(ConstraintSpec {
                output: c.output.clone(),
                limit,
                field,
            });
        }
        // All weights zero (or only weights on outputs this vehicle lacks): J = 0 everywhere,
        // and an "optimum" would be the start.
        let p0 = &points[0].plant.plant;
        if p0.n_costs() == 0
            || (p0.c1.iter().all(|&v| v == 0.0) && p0.d12.iter().all(|&v| v == 0.0))
        {
            bail!(
                "{src}: every cost weight in `[cost.weights]` that applies to vehicle `{}` is 0: \
                 the cost is identically zero and there is nothing to optimize or compare; give \
                 at least one output a positive weight",
                vehicle.name
            );
        }
        let mut settings = settings(loaded).with_context(|| src.clone())?;
        if let Some(sc) = scales {
            settings.scaling = structured_h2::Scaling::Custom(sc);
        }
        settings.find_stabilizing_start = cfg.find_stabilizing();
        let problem = Study {
            source: src,
            vehicle,
            spec,
            points,
            structure,
            names,
            units,
            theta0,
            settings,
            constraints,
            bound_sources,
            notices,
        };
        // `[[designs]]` are checked by every study of the config, not only by those that
        // evaluate them.
        problem.designs(loaded)?;
        Ok(problem)
    }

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
                p.gr,
            )
            .with_context(|| match &p.name {
                Some(n) => format!("operating point `{n}` at {speed} m/s"),
                None if self.points.len() > 1 => format!("road.points[{i}] at {speed} m/s"),
                None => format!("at {speed} m/s"),
            })?;
            points.push(Point {
                speed,
                gr: p.gr,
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
        let mut phys = match &self.structure {
            Structure::Linear(s) => s.values(base),
            Structure::DampingRatio(s) => s.physical_values(base),
            Structure::Full(_) => {
                if values.is_empty() {
                    return Ok(base.to_vec());
                }
                bail!("parameter values by name need a passive or linear structure; give `gain` for active-sof");
            }
        };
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
        Ok(match &self.structure {
            Structure::DampingRatio(s) => s.theta_from_values(&phys)?,
            Structure::Linear(s) => s.theta_from_values(&phys)?,
            Structure::Full(_) => base.to_vec(),
        })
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
            let at = || format!("design `{name}` at {} m/s", p.speed);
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

/// A spring (N/m) or damper (N s/m) value within the plausible ranges of a vehicle's own
/// fields (`vehicle_models::ranges`): `kf = 1e15` would otherwise surface as a closed loop too
/// badly scaled for the stability rule, far from its cause.
fn check_plausible(field: &str, v: f64, unit: &str) -> Result<()> {
    let max = match unit {
        "N/m" => vehicle_models::ranges::MAX_STIFFNESS,
        "N s/m" => vehicle_models::ranges::MAX_DAMPING,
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

fn plant_at(
    vehicle: &VehicleDescription,
    spec: &PlantSpec,
    speed: f64,
    gr: f64,
) -> Result<VehiclePlant> {
    let mut s = spec.clone();
    s.road.speed = speed;
    s.road.gr = gr;
    Ok(build_plant(vehicle, &s)?)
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

fn unit_of_measurement(name: &str) -> &'static str {
    if name.starts_with("ddot") || name.contains("rate") {
        "N s/m"
    } else {
        "N/m"
    }
}

type Built = (
    Structure,
    Vec<String>,
    Vec<String>,
    Vec<f64>,
    Option<Vec<f64>>,
    Vec<Option<String>>,
);

/// `built` (a passive structure with its bounds and fixed parameters applied) with every damper
/// tied to its spring by one damping ratio `zeta` (`structure.tie_damping_ratio`), starting at
/// the mean damping ratio of the start values. Bounds on, or fixing, a tied damper are errors.
fn tie_damping_ratio(
    sec: &crate::config::StructureSection,
    vehicle: &vehicle_models::LinearVehicle,
    built: Built,
) -> Result<Built> {
    let (structure, names, units, theta0, _, sources) = built;
    let Structure::Linear(s) = structure else {
        bail!("`structure.tie_damping_ratio` applies to the passive kinds only");
    };
    let values = s.values(&theta0);
    let ps = vehicle_models::PassiveStructure {
        structure: s,
        nominal_values: values,
    };
    let (tied, theta) = vehicle_models::SharedDampingRatio::new(vehicle, &ps, Transform::Square)
        .context("`structure.tie_damping_ratio`")?;
    let kept: Vec<usize> = (0..tied.n_params() - 1)
        .map(|o| {
            let n = tied.param_name(o);
            names.iter().position(|m| *m == n).unwrap_or(o)
        })
        .collect();
    for (i, n) in names.iter().enumerate() {
        if kept.contains(&i) {
            continue;
        }
        if sec.bounds.contains_key(n) || sec.fixed.contains(n) {
            bail!(
                "`structure.tie_damping_ratio`: damper `{n}` follows its spring (c = 2 zeta \
                 sqrt(k m)); it cannot have `structure.bounds` or be `fixed` (bound the spring, \
                 or leave the tie out)"
            );
        }
    }
    let mut out_names: Vec<String> = kept.iter().map(|&i| names[i].clone()).collect();
    out_names.push("zeta".into());
    let mut out_units: Vec<String> = kept.iter().map(|&i| units[i].clone()).collect();
    out_units.push("-".into());
    let mut out_sources: Vec<Option<String>> = kept.iter().map(|&i| sources[i].clone()).collect();
    out_sources.push(None);
    Ok((
        Structure::DampingRatio(tied),
        out_names,
        out_units,
        theta,
        None,
        out_sources,
    ))
}

fn build_structure(
    loaded: &Loaded,
    vehicle: &VehicleDescription,
    points: &[Point],
) -> Result<Built> {
    let plant = &points[0].plant;
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    let (nu, ny) = (plant.plant.n_controls(), plant.plant.n_measurements());
    let passive = matches!(
        sec.kind,
        StructureKind::Passive | StructureKind::PassivePerWheel
    );
    let linear_from = |base: LinearStructure,
                       starts: Vec<f64>,
                       units: Vec<String>,
                       sag: Vec<Option<(f64, String)>>|
     -> Result<Built> {
        // Re-apply transforms: bounds (eq. 36) and fixed parameters by name.
        let names: Vec<String> = base.parameters().iter().map(|p| p.name.clone()).collect();
        for k in sec
            .bounds
            .keys()
            .chain(sec.fixed.iter())
            .chain(cfg.start.values.keys())
        {
            if !names.contains(k) {
                bail!("unknown parameter `{k}` (parameters: {})", names.join(", "));
            }
        }
        let mut values = starts;
        for (k, v) in &cfg.start.values {
            let i = names.iter().position(|n| n == k).unwrap_or_default();
            if !v.is_finite() {
                bail!("`start.values.{k}` = {v} is not finite");
            }
            check_plausible(&format!("start.values.{k}"), *v, &units[i])?;
            values[i] = *v;
        }
        let mut s = LinearStructure::new(base.shape().0, base.shape().1)
            .with_offset(base.offset().clone())?;
        let mut sources = vec![None; names.len()];
        for (i, p) in base.parameters().iter().enumerate() {
            let mut t = p.transform;
            let user = match sec.bounds.get(&p.name) {
                Some(&[lo, hi]) => {
                    if passive && lo < 0.0 {
                        // A spring or damper of passive hardware is never negative (issue 22,
                        // item 14).
                        bail!(
                            "`structure.bounds.{}` = [{lo}, {hi}]: a passive spring or damper \
                             cannot be negative; give a lower bound >= 0",
                            p.name
                        );
                    }
                    if !(lo.is_finite() && !hi.is_nan() && lo < hi) {
                        bail!(
                            "`structure.bounds.{}` = [{lo}, {hi}]: need finite lo < hi \
                                 (hi may be inf)",
                            p.name
                        );
                    }
                    if !(values[i] >= lo && values[i] <= hi) {
                        bail!(
                            "start value {} of `{}` is outside `structure.bounds` [{lo}, {hi}]",
                            values[i],
                            p.name
                        );
                    }
                    Some((lo, hi, format!("structure.bounds.{}", p.name)))
                }
                None => None,
            };
            // The tighter lower bound of the user's and the sag limit's.
            let bound = match (user, sag.get(i).cloned().flatten()) {
                (None, None) => None,
                (Some(u), None) => Some(u),
                (None, Some((b, src))) => Some((b, f64::INFINITY, src)),
                (Some((lo, hi, usrc)), Some((b, src))) => {
                    Some(if b > lo { (b, hi, src) } else { (lo, hi, usrc) })
                }
            };
            // A fixed parameter (`fixed = [..]` or `transform = "fixed"`) keeps its value
            // exactly: a bound is checked, never applied (issue 22, item 5).
            let is_fixed = sec.fixed.contains(&p.name) || t == Transform::Fixed;
            if let (true, Some((lo, hi, src))) = (is_fixed, &bound) {
                let why = if values[i] < *lo {
                    Some(format!(
                        "below its lower bound {} ({src})",
                        vehicle_models::format_sig(*lo, 6)
                    ))
                } else if values[i] > *hi {
                    Some(format!(
                        "above its upper bound {} ({src})",
                        vehicle_models::format_sig(*hi, 6)
                    ))
                } else {
                    None
                };
                if let Some(why) = why {
                    let from = if cfg.start.values.contains_key(&p.name) {
                        format!("`start.values.{}`", p.name)
                    } else {
                        "the vehicle's nominal value".to_string()
                    };
                    bail!(
                        "fixed parameter `{}` = {} ({from}) is {why}: a fixed parameter keeps its \
                         value; give it a value within the bound, or do not fix it",
                        p.name,
                        crate::config::short(values[i]),
                    );
                }
            }
            if let (false, Some((lo, hi, src))) = (is_fixed, bound) {
                if lo >= hi {
                    bail!(
                        "`{}`: the lower bound {lo} ({src}) is not below the upper bound {hi} \
                             of `structure.bounds.{}`",
                        p.name,
                        p.name
                    );
                }
                if values[i] < lo {
                    if cfg.start.values.contains_key(&p.name) {
                        bail!(
                            "`start.values.{}` = {} is below its lower bound {lo} ({src})",
                            p.name,
                            values[i]
                        );
                    }
                    // The nominal start lifted inside the bound (10 % above it, or the
                    // middle of a narrow interval): the sine map is stationary at its ends.
                    values[i] = if hi.is_finite() {
                        (1.1 * lo).min(0.5 * (lo + hi))
                    } else {
                        1.1 * lo
                    };
                }
                t = if hi.is_finite() {
                    Transform::Interval { lo, hi, alpha: 1.0 }
                } else {
                    Transform::AtLeast { lo }
                };
                sources[i] = Some(src);
            }
            if is_fixed {
                t = Transform::Fixed;
                sources[i] = None;
            }
            s.add(p.name.clone(), t, p.entries.clone())?;
        }
        let theta0 = s.theta_from_values(&values).context("start values")?;
        Ok((Structure::Linear(s), names, units, theta0, None, sources))
    };
    match sec.kind {
        StructureKind::Passive | StructureKind::PassivePerWheel => {
            let sym = if sec.kind == StructureKind::Passive {
                Symmetry::LeftRight
            } else {
                Symmetry::PerWheel
            };
            let t = transform(sec.transform.unwrap_or(TransformKind::Square));
            let ps = passive_structure(&plant.vehicle, sym, t)?;
            let ps = crate::hardware::extend_passive(sec, &plant.vehicle, ps, t)?;
            let units = ps
                .names()
                .iter()
                .map(|n| {
                    if n.starts_with('k') {
                        "N/m".to_string()
                    } else {
                        "N s/m".to_string()
                    }
                })
                .collect();
            if cfg.start.gain.is_some() {
                bail!("`start.gain` is only for structure kind `active-sof`");
            }
            let _ = vehicle;
            let sag = match &sec.max_sag {
                None => vec![None; ps.nominal_values.len()],
                Some(m) => {
                    let v = &plant.vehicle;
                    let na = v.n_axles();
                    let per_axle = match m {
                        MaxSag::All(x) => vec![*x; na],
                        MaxSag::PerAxle(xs) => xs.clone(),
                    };
                    // The heaviest load case decides: the largest bound over the points.
                    let mut b = sag_bounds(v, &ps.structure, &per_axle, "structure.max_sag")?;
                    for p in &points[1..] {
                        let bk = sag_bounds(
                            &p.plant.vehicle,
                            &ps.structure,
                            &per_axle,
                            "structure.max_sag",
                        )?;
                        for (x, y) in b.iter_mut().zip(bk) {
                            if let (Some(x), Some(y)) = (x.as_mut(), y) {
                                *x = x.max(y);
                            }
                        }
                    }
                    b.into_iter()
                        .zip(ps.structure.parameters())
                        .map(|(b, p)| {
                            b.map(|lo| {
                                let axle =
                                    p.entries.first().map_or(0, |&(r, _, _)| v.channels[r].axle);
                                let label = match vehicle_models::axle_label(axle, na).as_str() {
                                    "" => String::new(),
                                    "f" => " front".into(),
                                    "m" => " middle".into(),
                                    "r" => " rear".into(),
                                    l => format!(" axle {l}"),
                                };
                                (
                                    lo,
                                    format!(
                                        "structure.max_sag{label}: {} m static deflection",
                                        per_axle[axle]
                                    ),
                                )
                            })
                        })
                        .collect()
                }
            };
            let built = linear_from(ps.structure, ps.nominal_values, units, sag)?;
            if sec.tie_damping_ratio {
                tie_damping_ratio(sec, &plant.vehicle, built)
            } else {
                Ok(built)
            }
        }
        StructureKind::Linear => {
            crate::hardware::reject_for_non_passive(sec)?;
            if sec.parameters.is_empty() {
                bail!(
                    "`structure.kind = \"linear\"` needs at least one `[[structure.parameters]]`"
                );
            }
            let mut s = LinearStructure::new(nu, ny);
            let mut starts = Vec::new();
            for (i, p) in sec.parameters.iter().enumerate() {
                if p.name.trim().is_empty() {
                    // Tables and JSON maps are keyed by name (issue 22, item 14).
                    bail!(
                        "`structure.parameters[{i}].name` is empty: every parameter needs a name"
                    );
                }
                let t = transform(p.transform.or(sec.transform).unwrap_or(TransformKind::Free));
                s.add(p.name.clone(), t, p.entries.clone())
                    .with_context(|| format!("`structure.parameters[{i}]`"))?;
                starts.push(p.start);
            }
            if sec.max_sag.is_some() {
                bail!("`structure.max_sag` applies to the passive kinds only");
            }
            let units = vec!["-".to_string(); starts.len()];
            let n = starts.len();
            linear_from(s, starts, units, vec![None; n])
        }
        StructureKind::ActiveSof => {
            crate::hardware::reject_for_non_passive(sec)?;
            if !sec.bounds.is_empty()
                || !sec.fixed.is_empty()
                || !cfg.start.values.is_empty()
                || sec.max_sag.is_some()
            {
                bail!("`structure.bounds`, `structure.max_sag`, `structure.fixed` and `start.values` do not apply to `active-sof`; give `start.gain`");
            }
            let s = FullStaticOutputFeedback::new(nu, ny);
            let f0 = match &cfg.start.gain {
                Some(rows) => matrix_from_rows("start.gain", rows)?,
                None => plant.vehicle.nominal_gain(),
            };
            let theta0 = s.theta_from_gain(&f0).context("`start.gain`")?;
            // Each entry scaled by the largest start entry of its column (zero entries included).
            let scales = s.column_scales(&f0).context("`start.gain`")?;
            let names: Vec<String> = (0..s.n_params()).map(|i| s.param_name(i)).collect();
            let units = (0..nu)
                .flat_map(|_| {
                    plant
                        .measurement_names
                        .iter()
                        .map(|m| unit_of_measurement(m).to_string())
                })
                .collect();
            let n = names.len();
            Ok((
                Structure::Full(s),
                names,
                units,
                theta0,
                Some(scales),
                vec![None; n],
            ))
        }
    }
}

fn settings(loaded: &Loaded) -> Result<Settings> {
    // Deserialized and validated as `structured_h2::Settings` when the config was parsed.
    Ok(loaded.config.optimizer.clone())
}

/// What a user can change when the driver refuses a start: the config's `[start]`, or the
/// start of a user plant (`--no-find-stabilizing`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    /// A config's study.
    Config,
    /// A user plant ([`crate::user_plant`]).
    UserPlant,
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
                Remedy::UserPlant => "change the start",
            };
            Err(StudyError::from(e).within(format!(
                "{source}: {why}; searching a stabilizing start failed ({fix})"
            )))
        }
        other => other.with_context(|| source.to_string()),
    }
}
