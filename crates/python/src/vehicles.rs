//! Vehicles and configurations for Python: presets, `build_plant`, the `Config` of the
//! `suspension` command and its `optimize`/`evaluate`/`sweep`/`freqresp`/`simulate`, all
//! through the `suspension-study` library (one configuration parser, one study, one sweep and
//! one simulation for the command and Python).

use crate::convert::{rows_to_py2, to_py1, to_py2, vector};
use crate::h2::{
    finish, observer, outcome_dict, settings_from_json, PyFull, PyLinearStructure, PyPlant, Stop,
};
use crate::study_err;
use numpy::IntoPyArray;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use structured_h2::{Interrupt, IterationInfo};
use suspension_study::config::{self, Loaded};
use suspension_study::study::Structure;
use suspension_study::{Design, Notice, Observer, Study as Problem};
use vehicle_models::{PlantSpec, VehicleDescription};

/// A configuration of the `suspension` command (the TOML format of the user guide), parsed
/// and validated by the command's own parser.
#[pyclass(name = "Config", module = "structured_h2._native", frozen)]
#[derive(Clone)]
pub struct PyConfig {
    text: String,
    source: String,
    dir: PathBuf,
    loaded: Arc<Loaded>,
}

impl PyConfig {
    /// Writes a dict's JSON value as TOML and parses it; a parse error names the dotted path
    /// of the offending key (not a line of the written text).
    fn from_value(v: serde_json::Value, source: String, dir: Option<PathBuf>) -> PyResult<Self> {
        let table = match toml::Value::try_from(v) {
            Ok(toml::Value::Table(t)) => t,
            Ok(_) => {
                return Err(PyValueError::new_err(format!(
                    "{source}: a configuration is a table (a dict)"
                )))
            }
            Err(e) => {
                return Err(PyValueError::new_err(format!(
                    "{source}: not representable as TOML (None values are not allowed): {e}"
                )))
            }
        };
        let toml_text = crate::config_dict::TomlText::new(&table);
        if let Err(e) = toml::from_str::<config::Config>(&toml_text.text) {
            let msg = config::clip_message(e.message().trim_end());
            let at = e.span().and_then(|s| toml_text.path_at(s.start));
            return Err(PyValueError::new_err(match at {
                Some(p) => format!("{source}: `{p}`: {msg}"),
                None => format!("{source}: {msg}"),
            }));
        }
        Self::parse(
            toml_text.text,
            source,
            dir.unwrap_or_else(|| PathBuf::from(".")),
        )
    }

    fn parse(text: String, source: String, dir: PathBuf) -> PyResult<Self> {
        let loaded = config::parse_in(&text, &source, Some(&dir)).map_err(study_err)?;
        // Vehicle descriptions and problems are validated on use; check them now so that a
        // bad configuration fails where it is made.
        let study = Problem::from_config(&loaded).map_err(study_err)?;
        Python::attach(|py| {
            warn_notices(py, &loaded.notices)?;
            warn_notices(py, &study.notices)
        })?;
        Ok(Self {
            text,
            source,
            dir,
            loaded: Arc::new(loaded),
        })
    }
}

#[pymethods]
impl PyConfig {
    /// Parses TOML text; `source` names it in error messages, `dir` resolves relative
    /// `vehicle.file` paths.
    #[staticmethod]
    #[pyo3(signature = (text, source="<string>".to_string(), dir=None))]
    fn from_toml(text: String, source: String, dir: Option<PathBuf>) -> PyResult<Self> {
        Self::parse(text, source, dir.unwrap_or_else(|| PathBuf::from(".")))
    }

    /// Reads and parses a TOML file.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            PyValueError::new_err(format!("cannot read config file {}: {e}", path.display()))
        })?;
        let dir = path.parent().map(PathBuf::from).unwrap_or_default();
        Self::parse(text, path.display().to_string(), dir)
    }

    /// Parses the JSON text of a dict with the TOML file's tables and keys (converted to TOML
    /// and parsed by the same parser, so the same fields are accepted and rejected; errors name
    /// the dotted path of the key).
    #[staticmethod]
    #[pyo3(signature = (json, source="<dict>".to_string(), dir=None))]
    fn from_json(json: &str, source: String, dir: Option<PathBuf>) -> PyResult<Self> {
        let v: serde_json::Value = serde_json::from_str(json)
            .map_err(|e| PyValueError::new_err(format!("{source}: {e}")))?;
        Self::from_value(v, source, dir)
    }

    /// A configuration from a dict with the TOML file's tables and keys (written as TOML and
    /// parsed by the same parser: the same fields are accepted and rejected). Numbers may be
    /// numpy scalars and lists numpy arrays; a NaN, an infinity or `None` raises `ValueError`
    /// naming its dotted path (`road.points[1].speed`), and so does a key of the wrong type.
    #[staticmethod]
    #[pyo3(signature = (d, source="<dict>".to_string(), dir=None))]
    fn from_dict(d: &Bound<'_, PyAny>, source: String, dir: Option<PathBuf>) -> PyResult<Self> {
        if !(d.is_instance_of::<PyDict>() || d.cast::<pyo3::types::PyMapping>().is_ok()) {
            return Err(PyValueError::new_err("`Config.from_dict` needs a dict"));
        }
        let v = crate::config_dict::json_value(d, "", &source)?;
        Self::from_value(v, source, dir)
    }

    /// The paper's problem (Table 2 full car, 30 m/s, class B road, passive left = right):
    /// the empty configuration.
    #[staticmethod]
    fn paper() -> PyResult<Self> {
        Self::parse(
            String::new(),
            "<built-in paper problem>".into(),
            PathBuf::from("."),
        )
    }

    /// The TOML text.
    #[getter]
    fn text(&self) -> &str {
        &self.text
    }
    /// Where it came from.
    #[getter]
    fn source(&self) -> &str {
        &self.source
    }
    /// Folder for relative paths.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }
    /// Pickling (Dask, multiprocessing): rebuilt from its text.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, String, PathBuf))> {
        let c = slf.get();
        let ctor = slf.get_type().getattr("from_toml")?;
        Ok((ctor, (c.text.clone(), c.source.clone(), c.dir.clone())))
    }
    fn __repr__(&self) -> String {
        format!("Config(source={:?})", self.source)
    }
}

/// The notices of a study as Python warnings (`UserWarning`).
pub(crate) fn warn_notices(py: Python<'_>, notices: &[Notice]) -> PyResult<()> {
    for n in notices {
        let msg = std::ffi::CString::new(n.to_string().replace('\0', " "))
            .unwrap_or_else(|_| c"(unprintable notice)".to_owned());
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &msg,
            2,
        )?;
    }
    Ok(())
}

/// A study observer for Python: iterates to the callback (which also checks Ctrl-C), notices
/// collected for [`warn_notices`].
pub(crate) struct PyObserver<F> {
    pub(crate) on_iterate: F,
    pub(crate) notices: Vec<Notice>,
}

impl<F: FnMut(&IterationInfo)> Observer for PyObserver<F> {
    fn iteration(&mut self, _what: &str, info: &IterationInfo) {
        (self.on_iterate)(info)
    }
    fn notice(&mut self, notice: &Notice) {
        self.notices.push(notice.clone());
    }
}

fn problem_of(cfg: &PyConfig) -> PyResult<Problem> {
    Problem::from_config(&cfg.loaded).map_err(study_err)
}

fn design_dict<'py>(
    py: Python<'py>,
    problem: &Problem,
    d: &Design,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("name", &d.name)?;
    out.set_item("names", d.names.clone())?;
    out.set_item("units", d.units.clone())?;
    out.set_item("values", to_py1(py, &d.values))?;
    out.set_item("gain", to_py2(py, &d.gain))?;
    out.set_item("objective", d.cost)?;
    let points = PyList::empty(py);
    for (p, r) in problem.points.iter().zip(&d.reports) {
        let pd = PyDict::new(py);
        pd.set_item("speed", p.speed())?;
        pd.set_item("gr", p.gr())?;
        pd.set_item("weight", p.weight)?;
        pd.set_item("cost", r.cost)?;
        pd.set_item("h2_norm", r.h2_norm)?;
        let rows = PyDict::new(py);
        let units = PyDict::new(py);
        let labels = PyDict::new(py);
        for row in &r.rows {
            rows.set_item(&row.key, row.value)?;
            units.set_item(&row.key, row.unit)?;
            labels.set_item(&row.key, &row.label)?;
        }
        pd.set_item("rows", rows)?;
        pd.set_item("row_units", units)?;
        pd.set_item("row_labels", labels)?;
        let outputs = PyDict::new(py);
        for o in &r.outputs {
            outputs.set_item(&o.name, o.rms)?;
        }
        pd.set_item("outputs", outputs)?;
        points.append(pd)?;
    }
    out.set_item("points", points)?;
    out.set_item(
        "h2_norm",
        if d.reports.len() == 1 {
            d.reports[0].h2_norm
        } else {
            d.cost.sqrt()
        },
    )?;
    // The design's verdict (the outer loop's for a constrained run); `None` and `True` for a
    // design only evaluated.
    let optimized = d.outcome.is_some() || d.constrained.is_some();
    out.set_item("termination", optimized.then(|| d.termination()))?;
    out.set_item("converged", d.converged())?;
    match &d.outcome {
        Some(o) => out.set_item("outcome", outcome_dict(py, o, problem.structure.as_dyn())?)?,
        None => out.set_item("outcome", py.None())?,
    }
    // The document of `suspension optimize/evaluate --json`, as JSON text.
    let json = serde_json::to_string(&suspension_study::document::design_json(problem, d))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    out.set_item("json", json)?;
    Ok(out)
}

/// Optimizes a configuration with the library driver (the `suspension optimize` run);
/// returns the design as a dict.
#[pyfunction]
#[pyo3(name = "optimize_config", signature = (config, callback=None))]
fn py_optimize_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut problem = problem_of(config.get())?;
    let interrupt = Interrupt::new();
    problem.settings.interrupt = Some(interrupt.clone());
    let stop = Mutex::new(Stop::default());
    let mut obs = PyObserver {
        on_iterate: observer(callback.as_ref(), &interrupt, &stop),
        notices: Vec::new(),
    };
    let run = py.detach(|| problem.optimize("optimized", &problem.theta0, &mut obs));
    let notices = std::mem::take(&mut obs.notices);
    drop(obs);
    finish(stop)?;
    let d = run.map_err(study_err)?;
    warn_notices(py, &notices)?;
    design_dict(py, &problem, &d)
}

fn theta_for(problem: &Problem, values: Option<BTreeMap<String, f64>>) -> PyResult<Vec<f64>> {
    match values {
        None => Ok(problem.theta0.clone()),
        Some(v) => problem
            .theta_from_named(&problem.theta0, &v)
            .map_err(study_err),
    }
}

/// Evaluates designs of a configuration (the `suspension evaluate` run): the given parameter
/// values by name (missing ones keep the start), or, without `values`, the `[[designs]]` of
/// the configuration (the start point when there are none). Returns a list of design dicts.
#[pyfunction]
#[pyo3(name = "evaluate_config", signature = (config, values=None))]
fn py_evaluate_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    values: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyList>> {
    let cfg = config.get();
    let problem = problem_of(cfg)?;
    let mut todo: Vec<(String, Vec<f64>)> = Vec::new();
    if values.is_some() || cfg.loaded.config.designs.is_empty() {
        let name = if values.is_some() { "given" } else { "start" };
        todo.push((name.into(), theta_for(&problem, values)?));
    } else {
        todo = problem.designs(&cfg.loaded).map_err(study_err)?;
    }
    let designs = py.detach(|| {
        todo.iter()
            .map(|(n, t)| problem.evaluate(n, t))
            .collect::<suspension_study::Result<Vec<Design>>>()
    });
    let designs = designs.map_err(study_err)?;
    let out = PyList::empty(py);
    for d in &designs {
        out.append(design_dict(py, &problem, d)?)?;
    }
    Ok(out)
}

/// The speed sweep of a configuration, the run of `suspension sweep` (the same warm starts
/// and chunks over `threads`, so the same numbers and evaluation counts): a dict with
/// `designs` (the optimal design dict at each finished speed), `nominal` and `fixed` (their
/// H2 norms per speed), `fixed_at`, `fixed` design, `complete`, `threads`. With
/// `optimize=False` the start design is evaluated at each speed instead (`designs` only).
#[pyfunction]
#[pyo3(name = "sweep_config", signature = (config, speeds, optimize=true, fixed_at=None, threads=None, callback=None))]
fn py_sweep_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    speeds: &Bound<'py, PyAny>,
    optimize: bool,
    fixed_at: Option<f64>,
    threads: Option<usize>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = config.get();
    let speeds = vector("speeds", speeds)?;
    if let Some(i) = speeds.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(PyValueError::new_err(format!(
            "`speeds[{i}]` = {} must be finite and > 0 (m/s)",
            speeds[i]
        )));
    }
    let mut problem = problem_of(cfg)?;
    let interrupt = Interrupt::new();
    problem.set_interrupt(interrupt.clone());
    let out = PyDict::new(py);
    if !optimize {
        let designs = py.detach(|| {
            speeds
                .iter()
                .map(|&v| {
                    let p = problem.at_speed(v)?;
                    let d = p.evaluate("start", &p.theta0)?;
                    Ok((p, d))
                })
                .collect::<suspension_study::Result<Vec<(Problem, Design)>>>()
        });
        let designs = designs.map_err(study_err)?;
        let list = PyList::empty(py);
        for (p, d) in &designs {
            list.append(design_dict(py, p, d)?)?;
        }
        out.set_item("designs", list)?;
        return Ok(out);
    }
    let spec = suspension_study::sweep::SweepSpec {
        speeds,
        fixed_at: fixed_at.unwrap_or(cfg.loaded.config.sweep.fixed_at),
        threads,
    };
    if !(spec.fixed_at.is_finite() && spec.fixed_at > 0.0) {
        return Err(PyValueError::new_err(format!(
            "`fixed_at` = {} must be a speed > 0 m/s",
            spec.fixed_at
        )));
    }
    let stop = Mutex::new(Stop::default());
    let mut obs = PyObserver {
        on_iterate: observer(callback.as_ref(), &interrupt, &stop),
        notices: Vec::new(),
    };
    let run = py.detach(|| suspension_study::sweep::run(problem, &spec, &mut obs));
    let notices = std::mem::take(&mut obs.notices);
    drop(obs);
    finish(stop)?;
    let sweep = run.map_err(study_err)?;
    warn_notices(py, &notices)?;
    if let Some(e) = sweep.error {
        return Err(study_err(e));
    }
    let designs = PyList::empty(py);
    for r in &sweep.rows {
        let p = sweep.template.at_speed(r.speed).map_err(study_err)?;
        designs.append(design_dict(py, &p, &r.design)?)?;
    }
    out.set_item("designs", designs)?;
    let h2 = |f: &dyn Fn(&suspension_study::sweep::Row) -> f64| -> Vec<f64> {
        sweep.rows.iter().map(f).collect()
    };
    out.set_item("speeds", to_py1(py, &h2(&|r| r.speed)))?;
    out.set_item("nominal_h2_norm", to_py1(py, &h2(&|r| r.nominal.rows[0])))?;
    out.set_item("fixed_h2_norm", to_py1(py, &h2(&|r| r.fixed.rows[0])))?;
    out.set_item("fixed_at", sweep.fixed_at)?;
    out.set_item("complete", sweep.complete())?;
    out.set_item("threads", sweep.threads)?;
    let pf = sweep.template.at_speed(sweep.fixed_at).map_err(study_err)?;
    out.set_item("fixed", design_dict(py, &pf, &sweep.fixed)?)?;
    Ok(out)
}

/// The physical outputs' frequency response from the road inputs (Figure 8) of a design:
/// a dict with `frequency` (Hz), `outputs` (names), `units`, `inputs` (road input names) and
/// `magnitude`, an array `(n_frequencies, n_outputs, n_inputs)` of |H| in SI units per unit
/// white-noise input.
#[pyfunction]
#[pyo3(name = "freqresp_config", signature = (config, frequencies, values=None))]
fn py_freqresp_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    frequencies: &Bound<'py, PyAny>,
    values: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let problem = problem_of(config.get())?;
    let hz = vector("frequencies", frequencies)?;
    if let Some(i) = hz.iter().position(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(PyValueError::new_err(format!(
            "`frequencies[{i}]` = {} must be finite and > 0 (Hz)",
            hz[i]
        )));
    }
    let theta = theta_for(&problem, values)?;
    let plant = &problem.points[0].plant;
    let f = problem
        .structure
        .as_dyn()
        .gain(&theta)
        .map_err(crate::h2_err)?;
    let idx: Vec<usize> = (0..plant.physical.len()).collect();
    let omegas: Vec<f64> = hz.iter().map(|f| 2.0 * std::f64::consts::PI * f).collect();
    let h = py.detach(|| -> suspension_study::Result<_> {
        let sys = plant.physical_closed_loop(&f, &idx)?;
        Ok(lti_core::freqresp(&sys, &omegas)?)
    });
    let h = h.map_err(study_err)?;
    let nw = plant.plant.n_disturbances();
    let mag = numpy::ndarray::Array3::from_shape_fn((h.len(), idx.len(), nw), |(k, i, j)| {
        h[k][(i, j)].norm()
    });
    let d = PyDict::new(py);
    d.set_item("frequency", to_py1(py, &hz))?;
    d.set_item(
        "outputs",
        plant
            .physical
            .iter()
            .map(|o| o.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "units",
        plant.physical.iter().map(|o| o.unit).collect::<Vec<_>>(),
    )?;
    d.set_item("inputs", plant.disturbance_names.clone())?;
    d.set_item("magnitude", mag.into_pyarray(py))?;
    Ok(d)
}

/// A time-domain run of a design under the road noise (exact discretization of the closed
/// loop, started in its stationary distribution): a dict with `time` (s), `outputs` (names),
/// `units`, `y` (`(n_steps + 1, n_outputs)`, SI), `rms` (measured) and `predicted_rms` (from
/// the Lyapunov equation).
#[pyfunction]
#[pyo3(name = "simulate_config", signature = (config, duration=None, dt=None, seed=None, values=None))]
fn py_simulate_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    duration: Option<f64>,
    dt: Option<f64>,
    seed: Option<u64>,
    values: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = config.get();
    let spec = suspension_study::simulate::SimSpec::from_config(&cfg.loaded, duration, dt, seed)
        .map_err(study_err)?;
    let (steps, dt) = (spec.steps(), spec.dt);
    let problem = problem_of(cfg)?;
    let theta = theta_for(&problem, values)?;
    let plant = &problem.points[0].plant;
    let f = problem
        .structure
        .as_dyn()
        .gain(&theta)
        .map_err(crate::h2_err)?;
    let np = plant.physical.len();
    let mut ys: Vec<Vec<f64>> = Vec::with_capacity(steps + 1);
    let run = py.detach(|| {
        suspension_study::simulate::run(plant, &f, &spec, None, &mut |smp| ys.push(smp.y.to_vec()))
    });
    let sim = run.map_err(study_err)?;
    let rms: Vec<f64> = sim.outputs.iter().map(|o| o.rms).collect();
    let predicted: Vec<f64> = sim.outputs.iter().map(|o| o.predicted_rms).collect();
    let time: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let d = PyDict::new(py);
    d.set_item("time", to_py1(py, &time))?;
    d.set_item(
        "outputs",
        plant
            .physical
            .iter()
            .map(|o| o.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "units",
        plant.physical.iter().map(|o| o.unit).collect::<Vec<_>>(),
    )?;
    d.set_item("y", rows_to_py2(py, &ys, np))?;
    d.set_item("rms", to_py1(py, &rms))?;
    d.set_item("predicted_rms", to_py1(py, &predicted))?;
    Ok(d)
}

/// The names of the built-in vehicles with a one-line summary each.
#[pyfunction]
#[pyo3(name = "presets")]
fn py_presets() -> Vec<(&'static str, &'static str)> {
    vehicle_models::preset_list()
}

/// A built-in vehicle description as JSON text.
#[pyfunction]
#[pyo3(name = "preset_json")]
fn py_preset_json(name: &str) -> PyResult<String> {
    let d = vehicle_models::preset(name).map_err(|e| PyValueError::new_err(e.to_string()))?;
    serde_json::to_string(&d).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A vehicle description file (TOML or JSON, by extension) as JSON text, validated.
#[pyfunction]
#[pyo3(name = "vehicle_file_json")]
fn py_vehicle_file_json(path: PathBuf) -> PyResult<String> {
    let d = VehicleDescription::from_file(&path)
        .and_then(|d| d.validate().map(|_| d))
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
    serde_json::to_string(&d).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Builds the generalized plant (eq. 14) of a vehicle description (JSON text) with plant
/// options (JSON text of `{"road": {...}, "comfort_filter": ..., "weights": {...}}`, every key
/// optional); returns a dict with `plant`, the passive `structure` (left = right per axle,
/// θ² transforms), `theta0` (its nominal values), `names`, and the state/input/output names,
/// `Cp`, `Dp` (unweighted physical outputs).
#[pyfunction]
#[pyo3(name = "build_plant", signature = (vehicle_json, spec_json=None))]
fn py_build_plant<'py>(
    py: Python<'py>,
    vehicle_json: &str,
    spec_json: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let vehicle: VehicleDescription = serde_json::from_str(vehicle_json)
        .map_err(|e| PyValueError::new_err(format!("invalid vehicle description: {e}")))?;
    let spec: PlantSpec = match spec_json {
        Some(s) => serde_json::from_str(s)
            .map_err(|e| PyValueError::new_err(format!("invalid plant options: {e}")))?,
        None => PlantSpec::default(),
    };
    let vp = py
        .detach(|| vehicle_models::build_plant(&vehicle, &spec))
        .map_err(|e| study_err(e.into()))?;
    let ps = vp
        .passive_structure(vehicle_models::Symmetry::LeftRight)
        .map_err(|e| study_err(e.into()))?;
    let theta0 = ps
        .structure
        .theta_from_values(&ps.nominal_values)
        .map_err(crate::h2_err)?;
    let d = PyDict::new(py);
    d.set_item(
        "plant",
        PyPlant {
            inner: Arc::new(vp.plant.clone()),
        },
    )?;
    d.set_item(
        "structure",
        PyLinearStructure {
            inner: Arc::new(ps.structure.clone()),
        },
    )?;
    d.set_item("theta0", to_py1(py, &theta0))?;
    d.set_item("names", ps.names())?;
    d.set_item("nominal_values", to_py1(py, &ps.nominal_values))?;
    d.set_item("state_names", vp.state_names.clone())?;
    d.set_item("disturbance_names", vp.disturbance_names.clone())?;
    d.set_item("control_names", vp.control_names.clone())?;
    d.set_item("measurement_names", vp.measurement_names.clone())?;
    d.set_item("cost_names", vp.cost_names.clone())?;
    d.set_item(
        "output_names",
        vp.physical
            .iter()
            .map(|o| o.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "output_units",
        vp.physical.iter().map(|o| o.unit).collect::<Vec<_>>(),
    )?;
    d.set_item("Cp", to_py2(py, &vp.cp))?;
    d.set_item("Dp", to_py2(py, &vp.dp))?;
    Ok(d)
}

/// The problem a configuration describes, for the `h2` layer: a dict with `plants` (one
/// `(Plant, weight)` per operating point), `structure`, `theta0`, `names`, `units`,
/// `settings` is not included (pass your own to `h2.optimize`).
#[pyfunction]
#[pyo3(name = "config_problem")]
fn py_config_problem<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
) -> PyResult<Bound<'py, PyDict>> {
    let problem = problem_of(config.get())?;
    let d = PyDict::new(py);
    let plants = PyList::empty(py);
    for p in &problem.points {
        plants.append((
            PyPlant {
                inner: Arc::new(p.plant.plant.clone()),
            },
            p.weight,
        ))?;
    }
    d.set_item("plants", plants)?;
    match &problem.structure {
        Structure::Linear(s) => d.set_item(
            "structure",
            PyLinearStructure {
                inner: Arc::new(s.clone()),
            },
        )?,
        Structure::Full(s) => d.set_item(
            "structure",
            PyFull {
                inner: Arc::new(*s),
            },
        )?,
        Structure::DampingRatio(_) => {
            return Err(PyValueError::new_err(
                "`structure.tie_damping_ratio` (a nonlinear structure) is not available from \
                 Python yet: optimize it with the `suspension` command",
            ))
        }
    }
    d.set_item("theta0", to_py1(py, &problem.theta0))?;
    d.set_item("names", problem.names.clone())?;
    d.set_item("units", problem.units.clone())?;
    d.set_item(
        "speeds",
        problem.points.iter().map(|p| p.speed()).collect::<Vec<_>>(),
    )?;
    Ok(d)
}

/// The active-limits ladder and the control-effort front of a configuration (the run of
/// `suspension bounds`), as the JSON text of its `bounds.json`. `effort_weight`, `front` and
/// `skyhook` override `[bounds]`; `callback` as in `optimize_config` (for every optimization
/// of the run). The GIL is released; Ctrl-C raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(name = "bounds_config", signature = (config, effort_weight=None, front=None, skyhook=None, callback=None))]
fn py_bounds_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    effort_weight: Option<f64>,
    front: Option<Vec<f64>>,
    skyhook: Option<bool>,
    callback: Option<Py<PyAny>>,
) -> PyResult<String> {
    let cfg = config.get();
    let overrides = suspension_study::bounds::BoundsOverrides {
        effort_weight,
        front,
        skyhook,
    };
    let interrupt = Interrupt::new();
    let stop = Mutex::new(Stop::default());
    let mut obs = PyObserver {
        on_iterate: observer(callback.as_ref(), &interrupt, &stop),
        notices: Vec::new(),
    };
    let run = py.detach(|| {
        suspension_study::bounds::run(&cfg.loaded, &overrides, Some(&interrupt), &mut obs)
    });
    let notices = std::mem::take(&mut obs.notices);
    drop(obs);
    finish(stop)?;
    let run = run.map_err(study_err)?;
    warn_notices(py, &notices)?;
    serde_json::to_string(&suspension_study::bounds::to_json(&run))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Validates settings given as JSON (the CLI's `[optimizer]` keys); `ValueError` naming the key.
#[pyfunction]
#[pyo3(name = "check_settings")]
fn py_check_settings(json: &str) -> PyResult<()> {
    settings_from_json(Some(json)).map(|_| ())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConfig>()?;
    m.add_function(wrap_pyfunction!(py_optimize_config, m)?)?;
    m.add_function(wrap_pyfunction!(py_evaluate_config, m)?)?;
    m.add_function(wrap_pyfunction!(py_sweep_config, m)?)?;
    m.add_function(wrap_pyfunction!(py_freqresp_config, m)?)?;
    m.add_function(wrap_pyfunction!(py_simulate_config, m)?)?;
    m.add_function(wrap_pyfunction!(py_presets, m)?)?;
    m.add_function(wrap_pyfunction!(py_preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(py_build_plant, m)?)?;
    m.add_function(wrap_pyfunction!(py_vehicle_file_json, m)?)?;
    m.add_function(wrap_pyfunction!(py_config_problem, m)?)?;
    m.add_function(wrap_pyfunction!(py_check_settings, m)?)?;
    m.add_function(wrap_pyfunction!(py_bounds_config, m)?)?;
    Ok(())
}
