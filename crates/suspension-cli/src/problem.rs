//! From a configuration to an optimization problem (plants, structure, start, settings), and
//! the results the subcommands print.

use crate::config::{Loaded, StructureKind, TransformKind};
use anyhow::{anyhow, bail, Context, Result};
use nalgebra::DMatrix;
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, H2Error, LinearStructure, MultiModel,
    Outcome, Settings, Transform,
};
use vehicle_models::{
    build_plant, passive_structure, report_at, PlantSpec, Report, Symmetry, VehicleDescription,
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
    /// Optimizer settings (including the driver's start search and restarts).
    pub settings: Settings,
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
    /// The optimizer's outcome, when optimized (its `restarts` counts the driver's BFGS
    /// restarts after a stall).
    pub outcome: Option<Outcome>,
}

/// A road error of `road.points[i]` naming the point's field.
fn point_error(src: &str, i: usize, e: shaping_filters::FilterError) -> anyhow::Error {
    match e {
        shaping_filters::FilterError::InvalidRoad { field, reason } => {
            anyhow!("{src}: invalid `road.points[{i}].{field}`: {reason}")
        }
        e => anyhow::Error::new(e).context(format!("{src}: road.points[{i}]")),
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
        for (i, d) in cfg.designs.iter().enumerate() {
            if let Some(j) = cfg.designs[..i].iter().position(|e| e.name == d.name) {
                // Tables, legends and the JSON list would show two designs under one name.
                bail!(
                    "{src}: `designs[{i}].name` = `{}` repeats designs[{j}]: design names must be unique",
                    d.name
                );
            }
        }
        let road = &cfg.road;
        let base = road.spec_in(&loaded.dir).with_context(|| src.clone())?;
        if let Some(p) = &road.profile {
            crate::output::register_input(&loaded.dir.join(p));
        }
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
            let plant = plant_at(&vehicle, &spec, speed, gr).with_context(|| {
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
            });
        }
        let (structure, names, units, theta0, scales) =
            build_structure(loaded, &vehicle, &points[0].plant).with_context(|| src.clone())?;
        let mut settings = settings(loaded).with_context(|| src.clone())?;
        if let Some(sc) = scales {
            settings.scaling = structured_h2::Scaling::Custom(sc);
        }
        settings.find_stabilizing_start = cfg.start.find_stabilizing;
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
    /// one stability rule for tables and optimization).
    pub fn evaluate(&self, name: &str, theta: &[f64]) -> Result<Design> {
        let s = self.structure.as_dyn();
        let gain = s.gain(theta)?;
        let values = s.physical_values(theta);
        let mut reports = Vec::new();
        let mut cost = 0.0;
        for p in &self.points {
            let r = Evaluator::new(&p.plant.plant, s)
                .map_err(vehicle_models::VehicleError::from)
                .and_then(|mut ev| report_at(&p.plant, &mut ev, theta))
                .with_context(|| format!("design `{name}` at {} m/s", p.speed))?;
            cost += p.weight * r.cost;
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
        })
    }

    /// Optimizes from `theta0` with the library driver ([`structured_h2::optimize`]: start check
    /// or search, zero-start lift, stall restarts), on one point or all of them.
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
        let run = if models.len() == 1 {
            let mut ev = Evaluator::new(models[0].0, s)?;
            structured_h2::optimize_with_observer(&mut ev, theta0, &self.settings, observer)
        } else {
            let mut mm = MultiModel::new(&models, s)?;
            structured_h2::optimize_with_observer(&mut mm, theta0, &self.settings, observer)
        };
        let outcome = match run {
            Err(H2Error::NotStabilizing { abscissa }) => bail!(
                "{}: the start point does not stabilize the closed loop (spectral abscissa \
                 {abscissa:.3e} is not safely below 0); change [start] or set \
                 `start.find_stabilizing = true`",
                self.source
            ),
            Err(e @ H2Error::NoStabilizingStart { .. }) => {
                return Err(anyhow::Error::new(e).context("searching a stabilizing start"))
            }
            other => other?,
        };
        let mut d = self.evaluate(name, &outcome.theta)?;
        d.outcome = Some(outcome);
        Ok(d)
    }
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
                .with_offset(base.offset().clone())?;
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
                s.add(p.name.clone(), t, p.entries.clone())?;
            }
            let theta0 = s.theta_from_values(&values).context("start values")?;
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
            let ps = passive_structure(&plant.vehicle, sym, t)?;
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
                    .with_context(|| format!("`structure.parameters[{i}]`"))?;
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
            let theta0 = s.theta_from_gain(&f0).context("`start.gain`")?;
            // Each entry scaled by the largest start entry of its column (zero entries included).
            let scales = s.column_scales(&f0).context("`start.gain`")?;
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
    // Deserialized and validated as `structured_h2::Settings` when the config was parsed.
    Ok(loaded.config.optimizer.clone())
}
