//! From a configuration to an optimization problem (plants, structure, start, settings), and
//! the results the subcommands print.

use crate::config::{Loaded, StructureKind, TransformKind};
use anyhow::{anyhow, bail, Result};
use nalgebra::DMatrix;
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, LinearStructure, MultiModel, Objective,
    Outcome, Settings, Transform,
};
use vehicle_models::{
    build_plant, passive_structure, report, PlantSpec, Report, Symmetry, VehicleDescription,
    VehiclePlant,
};

/// Largest Padé order of the wheelbase delay a configuration may ask for
/// (`shaping_filters::delay::MAX_PADE_ORDER`).
pub const MAX_PADE_ORDER: usize = shaping_filters::delay::MAX_PADE_ORDER;

/// The gain structure of a problem.
#[derive(Debug, Clone)]
pub enum Structure {
    /// A linear pattern (passive kinds and `linear`).
    Linear(LinearStructure),
    /// Every entry free (`active-sof`).
    Full(FullStaticOutputFeedback),
}

impl Structure {
    /// As the trait object the optimizer takes.
    pub fn as_dyn(&self) -> &dyn GainStructure {
        match self {
            Structure::Linear(s) => s,
            Structure::Full(s) => s,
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
}

/// A design problem.
#[derive(Debug, Clone)]
pub struct Problem {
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
    /// Optimizer settings.
    pub settings: Settings,
    /// Search for a stabilizing start when the given one is not.
    pub find_stabilizing: bool,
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
    /// Reports per operating point.
    pub reports: Vec<Report>,
    /// The optimizer's outcome, when optimized.
    pub outcome: Option<Outcome>,
    /// BFGS restarts after a stall (step or line-search failure), at most 2; their
    /// iterations and evaluations are included in `outcome`.
    pub restarts: usize,
}

/// A road error of `road.points[i]` naming the point's field.
fn point_error(src: &str, i: usize, e: shaping_filters::FilterError) -> anyhow::Error {
    match e {
        shaping_filters::FilterError::InvalidRoad { field, reason } => {
            anyhow!("{src}: invalid `road.points[{i}].{field}`: {reason}")
        }
        e => anyhow!("{src}: road.points[{i}]: {e}"),
    }
}

fn transform(kind: TransformKind) -> Transform {
    match kind {
        TransformKind::Free => Transform::Free,
        TransformKind::Square => Transform::Square,
        TransformKind::Fixed => Transform::Fixed,
    }
}

impl Problem {
    /// Builds the problem a configuration describes.
    pub fn from_config(loaded: &Loaded) -> Result<Problem> {
        let src = loaded.source.clone();
        let cfg = &loaded.config;
        let vehicle = loaded.vehicle()?;
        let road = &cfg.road;
        let base = road.spec().map_err(|e| anyhow!("{src}: {e}"))?;
        let spec = PlantSpec {
            road: base.clone(),
            comfort_filter: cfg.cost.comfort_filter,
            weights: cfg.cost.weights.clone(),
        };
        let mut pts: Vec<(f64, f64, f64)> = Vec::new();
        if road.points.is_empty() {
            pts.push((base.speed, base.gr, 1.0));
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
                pts.push((at.speed, at.gr, p.weight));
            }
        }
        let mut points = Vec::with_capacity(pts.len());
        for (i, &(speed, gr, weight)) in pts.iter().enumerate() {
            let plant = plant_at(&vehicle, &spec, speed, gr).map_err(|e| {
                if road.points.is_empty() {
                    anyhow!("{src}: {e:#}")
                } else {
                    anyhow!("{src}: road.points[{i}]: {e:#}")
                }
            })?;
            points.push(Point {
                speed,
                gr,
                weight,
                plant,
            });
        }
        let (structure, names, units, theta0, scales) =
            build_structure(loaded, &vehicle, &points[0].plant)
                .map_err(|e| anyhow!("{src}: {e:#}"))?;
        let mut settings = settings(loaded).map_err(|e| anyhow!("{src}: {e:#}"))?;
        if let Some(sc) = scales {
            settings.scaling = structured_h2::optimizer::Scaling::Custom(sc);
        }
        Ok(Problem {
            source: src,
            vehicle,
            spec,
            points,
            structure,
            names,
            units,
            theta0,
            settings,
            find_stabilizing: cfg.start.find_stabilizing,
        })
    }

    /// The plant of this problem's vehicle at another speed/roughness.
    pub fn plant_at(&self, speed: f64, gr: f64) -> Result<VehiclePlant> {
        plant_at(&self.vehicle, &self.spec, speed, gr)
    }

    /// `θ` for physical values by name (missing names keep `base`).
    pub fn theta_from_named(
        &self,
        base: &[f64],
        values: &std::collections::BTreeMap<String, f64>,
    ) -> Result<Vec<f64>> {
        let Structure::Linear(s) = &self.structure else {
            if values.is_empty() {
                return Ok(base.to_vec());
            }
            bail!("parameter values by name need a passive or linear structure; give `gain` for active-sof");
        };
        let mut phys = s.values(base);
        for (k, v) in values {
            let i = self.names.iter().position(|n| n == k).ok_or_else(|| {
                anyhow!(
                    "unknown parameter `{k}` (parameters: {})",
                    self.names.join(", ")
                )
            })?;
            if !v.is_finite() {
                bail!("parameter `{k}` = {v} is not finite");
            }
            phys[i] = *v;
        }
        s.theta_from_values(&phys).map_err(|e| anyhow!("{e}"))
    }

    /// `θ` of a full gain given as rows (active-sof only).
    pub fn theta_from_gain_rows(&self, rows: &[Vec<f64>]) -> Result<Vec<f64>> {
        let Structure::Full(s) = &self.structure else {
            bail!("`gain` is only for structure kind `active-sof`");
        };
        let f = matrix_from_rows("gain", rows)?;
        s.theta_from_gain(&f).map_err(|e| anyhow!("{e}"))
    }

    /// Evaluates `θ` on every point.
    pub fn evaluate(&self, name: &str, theta: &[f64]) -> Result<Design> {
        let gain = self
            .structure
            .as_dyn()
            .gain(theta)
            .map_err(|e| anyhow!("{e}"))?;
        let values = self.structure.as_dyn().physical_values(theta);
        let mut reports = Vec::new();
        let mut cost = 0.0;
        for p in &self.points {
            let r = report(&p.plant, &gain)
                .map_err(|e| anyhow!("design `{name}` at {} m/s: {e}", p.speed))?;
            cost += p.weight * r.h2_norm * r.h2_norm;
            reports.push(r);
        }
        Ok(Design {
            name: name.into(),
            names: self.names.clone(),
            units: self.units.clone(),
            values,
            gain,
            cost,
            reports,
            outcome: None,
            restarts: 0,
        })
    }

    /// Optimizes from `theta0` (checked for stability; optionally searched).
    pub fn optimize(
        &self,
        name: &str,
        theta0: &[f64],
        observer: &mut dyn FnMut(&structured_h2::IterationInfo),
    ) -> Result<Design> {
        let s = self.structure.as_dyn();
        let models: Vec<(&lti_core::GeneralizedPlant, f64)> = self
            .points
            .iter()
            .map(|p| (&p.plant.plant, p.weight))
            .collect();
        let (outcome, restarts) = if models.len() == 1 {
            let mut ev = Evaluator::new(models[0].0, s).map_err(|e| anyhow!("{e}"))?;
            self.run(&mut ev, theta0, observer)?
        } else {
            let mut mm = MultiModel::new(&models, s).map_err(|e| anyhow!("{e}"))?;
            self.run(&mut mm, theta0, observer)?
        };
        let mut d = self.evaluate(name, &outcome.theta)?;
        d.outcome = Some(outcome);
        d.restarts = restarts;
        Ok(d)
    }

    fn run(
        &self,
        obj: &mut dyn Objective,
        theta0: &[f64],
        observer: &mut dyn FnMut(&structured_h2::IterationInfo),
    ) -> Result<(Outcome, usize)> {
        let started = std::time::Instant::now();
        let mut start = theta0.to_vec();
        let mut settings = self.settings.clone();
        // θ² parameters starting at exactly 0 sit on a stationary point of the parameterization
        // (∂J/∂θ = 2θ ∂J/∂k = 0): BFGS could never move them (a full car started with zero
        // dampers stays undamped). Start them at 1e-3 of the median nonzero |θ| (value 1e-6 of
        // its square) with the median as their scale.
        if let Structure::Linear(s) = &self.structure {
            let zeros: Vec<usize> = (0..start.len())
                .filter(|&i| start[i] == 0.0 && s.parameters()[i].transform == Transform::Square)
                .collect();
            if !zeros.is_empty() {
                let scales = match &settings.scaling {
                    structured_h2::optimizer::Scaling::Custom(sc) => sc.clone(),
                    _ => structured_h2::optimizer::start_scales(&start),
                };
                for &i in &zeros {
                    start[i] = 1e-3 * scales[i];
                }
                settings.scaling = structured_h2::optimizer::Scaling::Custom(scales);
            }
        }
        let abscissa = obj.spectral_abscissa(&start).map_err(|e| anyhow!("{e}"))?;
        // Marginal loops (eigenvalues on the axis up to rounding) count as not stabilizing.
        if abscissa >= -structured_h2::optimizer::MARGINAL_ABSCISSA {
            if !self.find_stabilizing {
                bail!(
                    "{}: the start point does not stabilize the closed loop (spectral abscissa {abscissa:.3e} >= 0); \
                     change [start] or set `start.find_stabilizing = true`",
                    self.source
                );
            }
            // Ask for a well-damped start first (abscissa ≤ −1 1/s): from a barely stable one
            // (the default target −1e-3) BFGS can slide to the stability boundary k → 0 and
            // stop there (crates/structured-h2/tests/robustness.rs); fall back to the default.
            let mut demanding = structured_h2::StartSearch::default();
            demanding.target = -1.0;
            let found = structured_h2::find_stabilizing_start(obj, &start, &demanding)
                .or_else(|_| {
                    structured_h2::find_stabilizing_start(
                        obj,
                        &start,
                        &structured_h2::StartSearch::default(),
                    )
                })
                .map_err(|e| anyhow!("searching a stabilizing start: {e}"))?;
            start = found.theta;
        }
        let mut out = structured_h2::optimize_with_observer(obj, &start, &settings, observer)
            .map_err(|e| anyhow!("{e}"))?;
        // A stall (step or line search failing) short of a stationary point is typically stale
        // BFGS curvature in badly matched units, e.g. after a start from zero whose scales are
        // 1 while the optimum has springs of 1e4: restart from where it stopped, rescaled to
        // that point, with a fresh inverse Hessian, at most twice, within the original budget.
        let mut restarts = 0;
        for _ in 0..MAX_RESTARTS {
            use structured_h2::optimizer::Termination;
            if !matches!(
                out.termination,
                Termination::StepTolerance | Termination::LineSearchFailed
            ) || out.iterations >= settings.max_iterations
                || out.evaluations >= settings.max_evaluations
            {
                break;
            }
            let mut again = settings.clone();
            again.scaling = structured_h2::optimizer::Scaling::Custom(
                structured_h2::optimizer::start_scales(&out.theta),
            );
            again.initial_inverse_hessian = None;
            again.max_iterations = settings.max_iterations - out.iterations;
            again.max_evaluations = settings.max_evaluations - out.evaluations;
            again.time_limit = settings
                .time_limit
                .map(|t| t.saturating_sub(started.elapsed()));
            let next = structured_h2::optimize_with_observer(obj, &out.theta, &again, observer)
                .map_err(|e| anyhow!("{e}"))?;
            // (The restart accepts only descent steps: its end point is at least as good.)
            let first = std::mem::replace(&mut out, next);
            out.iterations += first.iterations;
            out.evaluations += first.evaluations;
            out.gradient_evaluations += first.gradient_evaluations;
            out.skipped_updates += first.skipped_updates;
            let mut history = first.history;
            history.append(&mut out.history);
            out.history = history;
            restarts += 1;
        }
        Ok((out, restarts))
    }
}

/// BFGS restarts after a stall (see `Problem::run`).
const MAX_RESTARTS: usize = 2;

fn plant_at(
    vehicle: &VehicleDescription,
    spec: &PlantSpec,
    speed: f64,
    gr: f64,
) -> Result<VehiclePlant> {
    let mut s = spec.clone();
    s.road.speed = speed;
    s.road.gr = gr;
    build_plant(vehicle, &s).map_err(|e| anyhow!("{e}"))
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
);

fn build_structure(
    loaded: &Loaded,
    vehicle: &VehicleDescription,
    plant: &VehiclePlant,
) -> Result<Built> {
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    let (nu, ny) = (plant.plant.n_controls(), plant.plant.n_measurements());
    let linear_from =
        |base: LinearStructure, starts: Vec<f64>, units: Vec<String>| -> Result<Built> {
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
                values[i] = *v;
            }
            let mut s = LinearStructure::new(base.shape().0, base.shape().1)
                .with_offset(base.offset().clone())
                .map_err(|e| anyhow!("{e}"))?;
            for (i, p) in base.parameters().iter().enumerate() {
                let mut t = p.transform;
                if let Some(&[lo, hi]) = sec.bounds.get(&p.name) {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        bail!(
                            "`structure.bounds.{}` = [{lo}, {hi}]: need finite lo < hi",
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
                    t = Transform::Interval { lo, hi, alpha: 1.0 };
                }
                if sec.fixed.contains(&p.name) {
                    t = Transform::Fixed;
                }
                s.add(p.name.clone(), t, p.entries.clone())
                    .map_err(|e| anyhow!("{e}"))?;
            }
            let theta0 = s
                .theta_from_values(&values)
                .map_err(|e| anyhow!("start values: {e}"))?;
            Ok((Structure::Linear(s), names, units, theta0, None))
        };
    match sec.kind {
        StructureKind::Passive | StructureKind::PassivePerWheel => {
            let sym = if sec.kind == StructureKind::Passive {
                Symmetry::LeftRight
            } else {
                Symmetry::PerWheel
            };
            let t = transform(sec.transform.unwrap_or(TransformKind::Square));
            let ps = passive_structure(&plant.vehicle, sym, t).map_err(|e| anyhow!("{e}"))?;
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
            linear_from(ps.structure, ps.nominal_values, units)
        }
        StructureKind::Linear => {
            if sec.parameters.is_empty() {
                bail!(
                    "`structure.kind = \"linear\"` needs at least one `[[structure.parameters]]`"
                );
            }
            let mut s = LinearStructure::new(nu, ny);
            let mut starts = Vec::new();
            for (i, p) in sec.parameters.iter().enumerate() {
                let t = transform(p.transform.or(sec.transform).unwrap_or(TransformKind::Free));
                s.add(p.name.clone(), t, p.entries.clone())
                    .map_err(|e| anyhow!("`structure.parameters[{i}]`: {e}"))?;
                starts.push(p.start);
            }
            let units = vec!["-".to_string(); starts.len()];
            linear_from(s, starts, units)
        }
        StructureKind::ActiveSof => {
            if !sec.bounds.is_empty() || !sec.fixed.is_empty() || !cfg.start.values.is_empty() {
                bail!("`structure.bounds`, `structure.fixed` and `start.values` do not apply to `active-sof`; give `start.gain`");
            }
            let s = FullStaticOutputFeedback::new(nu, ny);
            let f0 = match &cfg.start.gain {
                Some(rows) => matrix_from_rows("start.gain", rows)?,
                None => plant.vehicle.nominal_gain(),
            };
            let theta0 = s
                .theta_from_gain(&f0)
                .map_err(|e| anyhow!("`start.gain`: {e}"))?;
            // Each entry scaled by the largest start entry of its column (zero entries included).
            let scales = s
                .column_scales(&f0)
                .map_err(|e| anyhow!("`start.gain`: {e}"))?;
            let names = (0..s.n_params()).map(|i| s.param_name(i)).collect();
            let units = (0..nu)
                .flat_map(|_| {
                    plant
                        .measurement_names
                        .iter()
                        .map(|m| unit_of_measurement(m).to_string())
                })
                .collect();
            Ok((Structure::Full(s), names, units, theta0, Some(scales)))
        }
    }
}

fn settings(loaded: &Loaded) -> Result<Settings> {
    let o = &loaded.config.optimizer;
    let mut s = match o.stop.as_str() {
        "tight" => Settings::default(),
        "paper" => Settings::paper(),
        other => bail!("`optimizer.stop` = `{other}`: use \"tight\" or \"paper\""),
    };
    if let Some(t) = o.gradient_tolerance {
        s.gradient_tolerance = t;
    }
    if let Some(t) = o.paper_gradient_tolerance {
        s.paper_gradient_tolerance = Some(t);
    }
    if let Some(n) = o.max_iterations {
        s.max_iterations = n;
    }
    if let Some(n) = o.max_evaluations {
        s.max_evaluations = n;
    }
    if let Some(t) = o.time_limit {
        let d = std::time::Duration::try_from_secs_f64(t)
            .ok()
            .filter(|_| t > 0.0)
            .ok_or_else(|| {
                anyhow!("`optimizer.time_limit` must be finite and > 0 seconds (at most ~5.8e11 years), got {t}")
            })?;
        s.time_limit = Some(d);
    }
    s.validate(1).map_err(|e| anyhow!("[optimizer]: {e}"))?;
    Ok(s)
}
