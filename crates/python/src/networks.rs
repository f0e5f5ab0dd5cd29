//! Network studies for Python (`structured_h2.networks`): an isolation network from a TOML
//! text ([`suspension_study::network`]) evaluated and optimized by the library driver — the
//! same numbers as `suspension optimize|evaluate NETWORK.toml` — and its plant and closed loop
//! as arrays for the `lti` and `h2` layers or python-control.

use crate::convert::{to_py1, to_py2};
use crate::h2::{finish, observer, outcome_dict, PyPlant, Stop};
use crate::study_err;
use crate::vehicles::{warn_notices, PyObserver};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use structured_h2::Interrupt;
use suspension_study::network::{NetworkDesign, NetworkStudy};

fn study(text: &str, source: &str) -> PyResult<NetworkStudy> {
    NetworkStudy::parse(text, source).map_err(study_err)
}

fn design_dict<'py>(
    py: Python<'py>,
    study: &NetworkStudy,
    d: &NetworkDesign,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("name", &d.name)?;
    out.set_item("names", &d.names)?;
    out.set_item("units", &d.units)?;
    let values = PyDict::new(py);
    for (n, v) in d.names.iter().zip(&d.values) {
        values.set_item(n, v)?;
    }
    out.set_item("values", values)?;
    out.set_item("theta", to_py1(py, &d.theta))?;
    out.set_item("cost", d.cost)?;
    out.set_item("h2_norm", d.h2_norm)?;
    let rms = PyDict::new(py);
    let units = PyDict::new(py);
    let weights = PyDict::new(py);
    for o in &d.outputs {
        rms.set_item(&o.name, o.rms)?;
        units.set_item(&o.name, &o.unit)?;
        weights.set_item(&o.name, o.weight)?;
    }
    out.set_item("outputs", rms)?;
    out.set_item("output_units", units)?;
    out.set_item("output_weights", weights)?;
    out.set_item("stable", d.stability.is_stable())?;
    out.set_item("spectral_abscissa", d.stability.abscissa)?;
    match &d.gradient {
        Some(g) => {
            let gd = PyDict::new(py);
            for (n, v) in d.names.iter().zip(g) {
                gd.set_item(n, v)?;
            }
            out.set_item("gradient", gd)?;
        }
        None => out.set_item("gradient", py.None())?,
    }
    out.set_item("converged", d.converged())?;
    // The outer loop's termination for a constrained run, the driver's otherwise; `None` for a
    // design only evaluated.
    let termination = match (&d.constrained, &d.outcome) {
        (Some(c), _) => Some(format!("{c:?}")),
        (None, Some(o)) => Some(suspension_study::document::termination_name(&o.termination)),
        (None, None) => None,
    };
    out.set_item("termination", termination)?;
    match &d.outcome {
        Some(o) => out.set_item("outcome", outcome_dict(py, o, study.structure())?)?,
        None => out.set_item("outcome", py.None())?,
    }
    let json = serde_json::to_string(&study.document(d))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    out.set_item("json", json)?;
    Ok(out)
}

/// Optimizes a network study (the `suspension optimize NETWORK.toml` run); returns the design
/// as a dict. The GIL is released; Ctrl-C raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(name = "network_optimize", signature = (text, source, callback=None))]
fn py_network_optimize<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut s = study(text, source)?;
    let interrupt = Interrupt::new();
    s.set_interrupt(interrupt.clone());
    let stop = Mutex::new(Stop::default());
    let mut obs = PyObserver {
        on_iterate: observer(callback.as_ref(), &interrupt, &stop),
        notices: Vec::new(),
    };
    let run = py.detach(|| s.optimize("optimized", &mut obs));
    let notices = std::mem::take(&mut obs.notices);
    drop(obs);
    finish(stop)?;
    let d = run.map_err(study_err)?;
    warn_notices(py, &notices)?;
    design_dict(py, &s, &d)
}

/// Evaluates designs of a network study: the given values by name (missing ones keep the
/// start), or, without `values`, the `[[designs]]` (the start when there are none).
#[pyfunction]
#[pyo3(name = "network_evaluate", signature = (text, source, values=None))]
fn py_network_evaluate<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    values: Option<BTreeMap<String, f64>>,
) -> PyResult<Bound<'py, PyList>> {
    let s = study(text, source)?;
    let todo = match values {
        None => s.design_thetas(),
        Some(v) => vec![("given".to_string(), theta_of(&s, &v)?)],
    };
    let designs = py.detach(|| {
        todo.iter()
            .map(|(n, t)| s.evaluate(n, t))
            .collect::<suspension_study::Result<Vec<_>>>()
    });
    let designs = designs.map_err(study_err)?;
    let out = PyList::empty(py);
    for d in &designs {
        out.append(design_dict(py, &s, d)?)?;
    }
    Ok(out)
}

fn theta_of(s: &NetworkStudy, values: &BTreeMap<String, f64>) -> PyResult<Vec<f64>> {
    let st = s.structure();
    let mut v = st.physical_values(&s.plant.theta0);
    for (name, x) in values {
        let k = s
            .plant
            .param_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| {
                pyo3::exceptions::PyValueError::new_err(format!(
                    "`{name}` names no parameter of the network (parameters: {})",
                    s.plant.param_names.join(", ")
                ))
            })?;
        v[k] = *x;
    }
    st.theta_from_values(&v)
        .map_err(|e| study_err(suspension_study::StudyError::from(e)))
}

/// The network's generalized plant and names: a dict with `plant` (an `h2.Plant`, `D22 ≠ 0`
/// with inerters), `names`, `units`, `start` (values), `theta0`, `state_names`,
/// `disturbance_names`, `output_names`, `output_units`, `output_weights`, `Cp`, `Dp`.
#[pyfunction]
#[pyo3(name = "network_plant")]
fn py_network_plant<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let s = study(text, source)?;
    let p = &s.plant;
    let out = PyDict::new(py);
    out.set_item(
        "plant",
        Py::new(
            py,
            PyPlant {
                inner: Arc::new(p.plant.clone()),
            },
        )?,
    )?;
    out.set_item("names", &p.param_names)?;
    out.set_item("units", &p.param_units)?;
    out.set_item(
        "start",
        to_py1(py, &s.structure().physical_values(&p.theta0)),
    )?;
    out.set_item("theta0", to_py1(py, &p.theta0))?;
    out.set_item("state_names", &p.state_names)?;
    out.set_item("disturbance_names", &p.disturbance_names)?;
    let names: Vec<&str> = p.outputs.iter().map(|o| o.name.as_str()).collect();
    let units: Vec<&str> = p.outputs.iter().map(|o| o.unit.as_str()).collect();
    let weights: Vec<f64> = p.outputs.iter().map(|o| o.weight).collect();
    out.set_item("output_names", names)?;
    out.set_item("output_units", units)?;
    out.set_item("output_weights", weights)?;
    out.set_item("Cp", to_py2(py, &p.cp))?;
    out.set_item("Dp", to_py2(py, &p.dp))?;
    Ok(out)
}

/// The closed loop at a design (values by name; missing ones keep the start) from the
/// excitations `w` to the unweighted physical outputs: `(A, B, C, D)` arrays.
#[pyfunction]
#[pyo3(name = "network_closed_loop", signature = (text, source, values=None))]
#[allow(clippy::type_complexity)]
fn py_network_closed_loop<'py>(
    py: Python<'py>,
    text: &str,
    source: &str,
    values: Option<BTreeMap<String, f64>>,
) -> PyResult<(
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
)> {
    let s = study(text, source)?;
    let theta = match values {
        None => s.plant.theta0.clone(),
        Some(v) => theta_of(&s, &v)?,
    };
    let cl = s.closed_loop(&theta).map_err(study_err)?;
    Ok((
        to_py2(py, cl.a()),
        to_py2(py, cl.b()),
        to_py2(py, cl.c()),
        to_py2(py, cl.d()),
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_network_optimize, m)?)?;
    m.add_function(wrap_pyfunction!(py_network_evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(py_network_plant, m)?)?;
    m.add_function(wrap_pyfunction!(py_network_closed_loop, m)?)?;
    Ok(())
}
