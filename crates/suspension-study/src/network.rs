//! Network studies: an isolation system described as a mechanical network
//! ([`isolation_networks`]: bodies, mounts, springs, dampers, inerters, series elements,
//! actuators, excitations and outputs) evaluated and optimized by the library driver — the
//! same start check or search, zero-start lift, stall restarts, `[[constraints]]` (the
//! augmented Lagrangian of [`structured_h2::constrained`]) and result documents as a vehicle
//! study.
//!
//! A network file is recognized by its top-level `[network]` table ([`is_network`]). Besides
//! the network itself it may hold the study sections a vehicle config has:
//! - `[optimizer]`: the library's [`structured_h2::Settings`] (same keys as a vehicle config);
//! - `[[constraints]]`: `output = "<name>"`, `max_rms = <SI>`: a hard limit on the RMS of a
//!   named output (its weight may be 0: an output only constrained);
//! - `[[designs]]`: `name = "..."`, `values = { "<parameter>" = <SI>, ... }`: designs for
//!   `evaluate` (parameters not named keep their start values);
//! - `[reference]`: `name = "..."`, `values = { "<parameter>" = <SI>, ... }`: published or
//!   closed-form values (e.g. Warburton's tuned-mass-damper optimum) printed beside an
//!   optimum with the relative difference, and written in the JSON.

use crate::error::{Context, Result, StudyError};
use crate::observer::{Notice, Observer};
use crate::study::{driver_result, BoundReport, Remedy};
use isolation_networks::{Network, NetworkPlant};
use serde::Deserialize;
use serde_json::{json, Map, Value};
use std::path::Path;
use structured_h2::{
    ConstrainedSettings, ConstrainedTermination, Evaluator, GainStructure, MultiModel, Outcome,
    RmsConstraint, Settings, Stability, Transform,
};

/// `true` when `text` is a network study (a TOML file with a top-level `[network]` table).
pub fn is_network(text: &str) -> bool {
    isolation_networks::is_network_file(text)
}

/// The study sections of a network file (everything else belongs to the network).
#[derive(Debug, Default, Deserialize)]
struct StudySections {
    #[serde(default)]
    optimizer: Option<Settings>,
    #[serde(default)]
    constraints: Vec<ConstraintSection>,
    #[serde(default)]
    designs: Vec<DesignSection>,
    #[serde(default)]
    reference: Option<DesignSection>,
}

/// One `[[constraints]]` entry of a network file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintSection {
    output: String,
    max_rms: f64,
}

/// One `[[designs]]` entry of a network file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct DesignSection {
    name: String,
    #[serde(default)]
    values: std::collections::BTreeMap<String, f64>,
}

/// A hard RMS limit on a named output.
#[derive(Debug, Clone, PartialEq)]
pub struct NetworkConstraint {
    /// The output's name.
    pub output: String,
    /// Its row in the plant's physical outputs.
    pub index: usize,
    /// The limit, SI.
    pub max_rms: f64,
    /// The file's field (`constraints[i]`), for messages.
    pub field: String,
}

/// A network design problem.
#[derive(Debug, Clone)]
pub struct NetworkStudy {
    /// Where it came from (for messages).
    pub source: String,
    /// The validated network.
    pub network: Network,
    /// Its generalized plant, gain structure and names.
    pub plant: NetworkPlant,
    /// Optimizer settings (`interrupt`: the caller's cancellation).
    pub settings: Settings,
    /// `[[constraints]]`.
    pub constraints: Vec<NetworkConstraint>,
    /// `[[designs]]`: name and `θ`.
    pub designs: Vec<(String, Vec<f64>)>,
    /// `[reference]`: its name and a value (SI) per parameter it names.
    pub reference: Option<(String, Vec<Option<f64>>)>,
    /// Notes found while the study was read.
    pub notices: Vec<Notice>,
}

/// One output of a design: its RMS under the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputValue {
    /// Name.
    pub name: String,
    /// SI unit.
    pub unit: String,
    /// Weight on its variance in the cost.
    pub weight: f64,
    /// RMS, SI (`+∞` for an unstable loop).
    pub rms: f64,
}

/// One constraint at a design.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintValue {
    /// Output name.
    pub output: String,
    /// SI unit.
    pub unit: String,
    /// RMS at the design.
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// On (or beyond) its limit.
    pub active: bool,
    /// KKT multiplier (NaN when the design was not optimized with the constraints).
    pub multiplier: f64,
}

/// A network design evaluated (and possibly optimized).
#[derive(Debug, Clone)]
pub struct NetworkDesign {
    /// Name.
    pub name: String,
    /// Parameter names.
    pub names: Vec<String>,
    /// Parameter units.
    pub units: Vec<String>,
    /// Physical parameter values.
    pub values: Vec<f64>,
    /// `θ`.
    pub theta: Vec<f64>,
    /// `J = Σ weight σ²`.
    pub cost: f64,
    /// `√J`.
    pub h2_norm: f64,
    /// Every output's RMS.
    pub outputs: Vec<OutputValue>,
    /// Stability of the closed loop (the workspace's one rule).
    pub stability: Stability,
    /// `∂J/∂p` in the physical values, `None` where the cost is infinite.
    pub gradient: Option<Vec<f64>>,
    /// The optimizer's outcome, when optimized.
    pub outcome: Option<Outcome>,
    /// The outer loop's termination of a constrained run.
    pub constrained: Option<ConstrainedTermination>,
    /// Constraint values.
    pub constraints: Vec<ConstraintValue>,
    /// Parameters on a bound.
    pub active_bounds: Vec<BoundReport>,
    /// Relative error estimate of `J` ([`structured_h2::Conditioning`]).
    pub relative_error_estimate: f64,
}

impl NetworkDesign {
    /// The optimizer met its convergence test (a design only evaluated: `true`).
    pub fn converged(&self) -> bool {
        match (&self.constrained, &self.outcome) {
            (Some(c), _) => c.is_converged(),
            (None, Some(o)) => o.termination.is_converged(),
            (None, None) => true,
        }
    }
    /// The value of the parameter `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i])
    }
    /// The RMS of the output `name`.
    pub fn rms(&self, name: &str) -> Option<f64> {
        self.outputs.iter().find(|o| o.name == name).map(|o| o.rms)
    }
}

impl NetworkStudy {
    /// Reads a network study from a file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::config::read_file(path, "network file")?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses and validates a network study; `source` names it in messages.
    pub fn parse(text: &str, source: &str) -> Result<Self> {
        let network = isolation_networks::parse(text, source).map_err(|e| match e {
            // The parser's message names the file already.
            isolation_networks::NetworkError::Parse { .. } => invalid!("{e}"),
            other => invalid!("{source}: {other}"),
        })?;
        let file = network.file();
        let mut sections = toml::Table::new();
        for (key, v) in [
            ("optimizer", &file.optimizer),
            ("constraints", &file.constraints),
            ("designs", &file.designs),
            ("reference", &file.reference),
        ] {
            if let Some(v) = v {
                sections.insert(key.to_string(), v.clone());
            }
        }
        let sections: StudySections = toml::Value::Table(sections)
            .try_into()
            .map_err(|e: toml::de::Error| invalid!("{source}: {}", e.to_string().trim_end()))?;
        Self::from_parts(network, sections, source)
    }

    fn from_parts(network: Network, sections: StudySections, source: &str) -> Result<Self> {
        let plant = network.plant().map_err(|e| invalid!("{e}"))?;
        let mut constraints = Vec::new();
        for (i, c) in sections.constraints.iter().enumerate() {
            let field = format!("constraints[{i}]");
            let index = plant
                .outputs
                .iter()
                .position(|o| o.name == c.output)
                .ok_or_else(|| {
                    invalid!(
                        "{source}: `{field}.output = \"{}\"` names no output (outputs: {})",
                        crate::config::clip(&c.output),
                        plant
                            .outputs
                            .iter()
                            .map(|o| o.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?;
            if !(c.max_rms.is_finite() && c.max_rms > 0.0) {
                bail!(
                    "{source}: `{field}.max_rms = {}` must be finite and > 0 ({})",
                    c.max_rms,
                    plant.outputs[index].unit
                );
            }
            constraints.push(NetworkConstraint {
                output: c.output.clone(),
                index,
                max_rms: c.max_rms,
                field,
            });
        }
        let mut designs = Vec::new();
        let start = plant.structure.physical_values(&plant.theta0);
        for (i, d) in sections.designs.iter().enumerate() {
            let mut values = start.clone();
            for (name, v) in &d.values {
                let k = plant
                    .param_names
                    .iter()
                    .position(|n| n == name)
                    .ok_or_else(|| {
                        invalid!(
                            "{source}: `designs[{i}].values.{}` names no parameter (parameters: {})",
                            crate::config::clip(name),
                            plant.param_names.join(", ")
                        )
                    })?;
                if !v.is_finite() {
                    bail!("{source}: `designs[{i}].values.{name}` is not finite");
                }
                values[k] = *v;
            }
            let theta = plant
                .structure
                .theta_from_values(&values)
                .with_context(|| format!("{source}: `designs[{i}]` ({})", d.name))?;
            designs.push((d.name.clone(), theta));
        }
        let reference = match &sections.reference {
            None => None,
            Some(r) => {
                let mut values = vec![None; plant.param_names.len()];
                for (name, v) in &r.values {
                    let k = plant
                        .param_names
                        .iter()
                        .position(|n| n == name)
                        .ok_or_else(|| {
                            invalid!(
                                "{source}: `reference.values.{}` names no parameter (parameters: {})",
                                crate::config::clip(name),
                                plant.param_names.join(", ")
                            )
                        })?;
                    if !v.is_finite() {
                        bail!("{source}: `reference.values.{name}` is not finite");
                    }
                    values[k] = Some(*v);
                }
                Some((r.name.clone(), values))
            }
        };
        Ok(Self {
            source: source.to_string(),
            network,
            reference,
            plant,
            settings: sections.optimizer.unwrap_or_default(),
            constraints,
            designs,
            notices: Vec::new(),
        })
    }

    /// The gain structure as the optimizer takes it.
    pub fn structure(&self) -> &dyn GainStructure {
        &self.plant.structure
    }

    /// Sets the caller's cancellation.
    pub fn set_interrupt(&mut self, interrupt: structured_h2::Interrupt) {
        self.settings.interrupt = Some(interrupt);
    }

    /// The designs `evaluate` reports: the `[[designs]]`, or the start when there are none.
    pub fn design_thetas(&self) -> Vec<(String, Vec<f64>)> {
        if self.designs.is_empty() {
            vec![("start".to_string(), self.plant.theta0.clone())]
        } else {
            self.designs.clone()
        }
    }

    /// Evaluates the design `theta` (named `name`).
    pub fn evaluate(&self, name: &str, theta: &[f64]) -> Result<NetworkDesign> {
        let p = &self.plant;
        let s = self.structure();
        let mut ev = Evaluator::new(&p.plant, s).with_context(|| self.source.clone())?;
        let mut grad = vec![0.0; s.n_params()];
        let cost = ev.cost_and_physical_gradient(theta, &mut grad)?;
        let rms = ev.output_rms(theta, &p.cp, &p.dp)?;
        let report = ev.report(theta)?;
        let stability = ev.stability(theta)?;
        let outputs = p
            .outputs
            .iter()
            .zip(&rms)
            .map(|(o, &r)| OutputValue {
                name: o.name.clone(),
                unit: o.unit.clone(),
                weight: o.weight,
                rms: r,
            })
            .collect();
        let constraints = self
            .constraints
            .iter()
            .map(|c| ConstraintValue {
                output: c.output.clone(),
                unit: p.outputs[c.index].unit.clone(),
                value: rms[c.index],
                limit: c.max_rms,
                active: rms[c.index] >= c.max_rms * (1.0 - 1e-6),
                multiplier: f64::NAN,
            })
            .collect();
        Ok(NetworkDesign {
            name: name.to_string(),
            names: p.param_names.clone(),
            units: p.param_units.clone(),
            values: s.physical_values(theta),
            theta: theta.to_vec(),
            cost,
            h2_norm: cost.sqrt(),
            outputs,
            stability,
            gradient: cost.is_finite().then_some(grad),
            outcome: None,
            constrained: None,
            constraints,
            active_bounds: self.active_bounds(theta),
            relative_error_estimate: report.conditioning.relative_error_estimate,
        })
    }

    /// Evaluates every design of [`NetworkStudy::design_thetas`].
    pub fn evaluate_designs(&self) -> Result<Vec<NetworkDesign>> {
        self.design_thetas()
            .iter()
            .map(|(n, t)| self.evaluate(n, t))
            .collect()
    }

    fn driver<T>(&self, run: structured_h2::Result<T>, theta0: &[f64]) -> Result<T> {
        let start = Evaluator::new(&self.plant.plant, self.structure())
            .and_then(|mut ev| ev.stability(theta0))
            .ok();
        driver_result(
            run,
            &self.source,
            start.as_ref(),
            self.plant.plant.n_states(),
            Remedy::Network,
        )
    }

    /// Optimizes from the start design with the library driver (with the `[[constraints]]`
    /// when there are any).
    pub fn optimize(&self, name: &str, observer: &mut dyn Observer) -> Result<NetworkDesign> {
        self.optimize_from(name, &self.plant.theta0.clone(), observer)
    }

    /// Optimizes from `theta0`.
    pub fn optimize_from(
        &self,
        name: &str,
        theta0: &[f64],
        observer: &mut dyn Observer,
    ) -> Result<NetworkDesign> {
        let s = self.structure();
        if !self.constraints.is_empty() {
            return self.optimize_constrained(name, theta0, observer);
        }
        let run = {
            let mut ev =
                Evaluator::new(&self.plant.plant, s).with_context(|| self.source.clone())?;
            let mut on_iterate = crate::observer::iterations(observer, name);
            structured_h2::optimize_with_observer(&mut ev, theta0, &self.settings, &mut on_iterate)
        };
        let outcome = self.driver(run, theta0)?;
        if let Some(found) = &outcome.start_search {
            observer.notice(&Notice::note(format!(
                "{}: `{name}`: the start does not stabilize the closed loop; searched a \
                 stabilizing start in {} evaluations (abscissa {} 1/s) and optimized from it",
                self.source,
                found.evaluations,
                crate::config::num(found.abscissa)
            )));
        }
        let mut d = self.evaluate(name, &outcome.theta)?;
        d.outcome = Some(outcome);
        Ok(d)
    }

    fn optimize_constrained(
        &self,
        name: &str,
        theta0: &[f64],
        observer: &mut dyn Observer,
    ) -> Result<NetworkDesign> {
        let p = &self.plant;
        let cons: Vec<RmsConstraint> = self
            .constraints
            .iter()
            .map(|c| RmsConstraint {
                name: c.output.clone(),
                model: 0,
                cp: p.cp.rows(c.index, 1).into_owned(),
                dp: p.dp.rows(c.index, 1).into_owned(),
                max_rms: c.max_rms,
            })
            .collect();
        let models = [(&p.plant, 1.0)];
        let mm = MultiModel::new(&models, self.structure())?;
        let mut problem = structured_h2::ConstrainedProblem::new(mm, cons)?;
        let settings = ConstrainedSettings::with_inner(self.settings.clone());
        let run = structured_h2::optimize_constrained_with_observer(
            &mut problem,
            theta0,
            &settings,
            &mut |_, info| observer.iteration(name, info),
        );
        let out = self.driver(run, theta0)?;
        let mut d = self.evaluate(name, &out.theta)?;
        for (c, v) in d.constraints.iter_mut().zip(&out.constraints) {
            c.active = v.active;
            c.multiplier = v.multiplier;
        }
        d.constrained = Some(out.termination);
        let mut o = out.last_inner;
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

    /// The parameters of `theta` on a bound of their transform.
    pub fn active_bounds(&self, theta: &[f64]) -> Vec<BoundReport> {
        let s = self.structure();
        let values = s.physical_values(theta);
        let mut out = Vec::new();
        for (i, &v) in values.iter().enumerate() {
            let near = |b: f64| (v - b).abs() <= 1e-6 * b.abs().max(1e-12 * v.abs().max(1.0));
            let hit = match s.transform(i) {
                Transform::Square if v.abs() <= 1e-9 * values_scale(&values) => {
                    Some(("lower", 0.0, "nonnegative".to_string()))
                }
                Transform::AtLeast { lo } if near(lo) => Some(("lower", lo, "min".into())),
                Transform::Interval { lo, .. } if near(lo) => Some(("lower", lo, "min".into())),
                Transform::Interval { hi, .. } if near(hi) => Some(("upper", hi, "max".into())),
                _ => None,
            };
            if let Some((side, bound, source)) = hit {
                out.push(BoundReport {
                    parameter: s.param_name(i),
                    side,
                    bound,
                    source,
                });
            }
        }
        out
    }

    /// The result document of a design (the JSON the CLI writes).
    pub fn document(&self, d: &NetworkDesign) -> Value {
        let num = crate::document::num_or_null;
        let mut params = Map::new();
        for ((n, u), v) in d.names.iter().zip(&d.units).zip(&d.values) {
            params.insert(n.clone(), json!({ "value": num(*v), "unit": u }));
        }
        let outputs: Vec<Value> = d
            .outputs
            .iter()
            .map(|o| json!({ "name": o.name, "unit": o.unit, "weight": num(o.weight), "rms": num(o.rms) }))
            .collect();
        let gradient = d.gradient.as_ref().map(|g| {
            let mut m = Map::new();
            for (n, v) in d.names.iter().zip(g) {
                m.insert(n.clone(), num(*v));
            }
            Value::Object(m)
        });
        let mut doc = json!({
            "source": self.source,
            "network": self.network.name(),
            "design": d.name,
            "n_states": self.plant.plant.n_states(),
            "parameters": params,
            "h2_norm": num(d.h2_norm),
            "cost": num(d.cost),
            "stable": d.stability.is_stable(),
            "spectral_abscissa": num(d.stability.abscissa),
            "outputs": outputs,
            "gradient": gradient,
            "relative_error_estimate": num(d.relative_error_estimate),
            "active_bounds": d.active_bounds.iter().map(|b| json!({
                "parameter": b.parameter, "side": b.side, "bound": num(b.bound), "source": b.source
            })).collect::<Vec<_>>(),
        });
        if !d.constraints.is_empty() {
            doc["constraints"] = Value::Array(
                d.constraints
                    .iter()
                    .map(|c| {
                        json!({
                            "output": c.output, "unit": c.unit, "value": num(c.value),
                            "limit": num(c.limit), "active": c.active, "multiplier": num(c.multiplier)
                        })
                    })
                    .collect(),
            );
        }
        if let Some(o) = &d.outcome {
            doc["optimizer"] = json!({
                "termination": crate::document::termination_name(&o.termination),
                "converged": d.converged(),
                "iterations": o.iterations,
                "evaluations": o.evaluations,
            });
        }
        if let Some(c) = &d.constrained {
            doc["optimizer"]["constrained_termination"] = json!(format!("{c:?}"));
        }
        if let Some((name, values)) = &self.reference {
            let mut m = Map::new();
            for (n, v) in d.names.iter().zip(values) {
                if let Some(v) = v {
                    m.insert(n.clone(), num(*v));
                }
            }
            doc["reference"] = json!({ "name": name, "values": m });
        }
        doc
    }
}

fn values_scale(values: &[f64]) -> f64 {
    values.iter().fold(1.0f64, |m, v| m.max(v.abs()))
}

impl From<isolation_networks::NetworkError> for StudyError {
    fn from(e: isolation_networks::NetworkError) -> Self {
        invalid!("{e}")
    }
}
