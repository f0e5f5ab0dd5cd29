//! Unstructured H2 synthesis (`lti_core::synthesis`): the full-state gain and the full-order
//! (`h2syn`) controller of a `Plant`, as dicts of numpy arrays.

use crate::convert::to_py2;
use crate::h2::PyPlant;
use crate::lti_err;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The optimal full-state H2 (LQR) gain `u = F x`: a dict with `gain` (`F`, n_u × n), `X`
/// (the control Riccati solution), `cost` (`J = ‖T_zw‖₂² = trace(B1ᵀ X B1)`), `h2_norm`,
/// `closed_loop_abscissa`, `residual`.
#[pyfunction]
#[pyo3(name = "state_feedback_h2")]
fn py_state_feedback_h2<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyPlant>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = plant.get().inner.clone();
    let r = py
        .detach(|| lti_core::h2_state_feedback(&p))
        .map_err(lti_err)?;
    let d = PyDict::new(py);
    d.set_item("gain", to_py2(py, &r.gain))?;
    d.set_item("X", to_py2(py, &r.x))?;
    d.set_item("cost", r.cost)?;
    d.set_item("h2_norm", r.h2_norm)?;
    d.set_item("closed_loop_abscissa", r.closed_loop_abscissa)?;
    d.set_item("residual", r.residual)?;
    Ok(d)
}

/// The optimal full-order H2 controller `u = K(s) y` (`h2syn`): a dict with `A`, `B`, `C`,
/// `D` (the controller, `y` to `u`), `state_gain` (`F`), `filter_gain` (`L`), `X`, `Y`,
/// `cost` (`J = ‖T_zw‖₂²`), `h2_norm`, `closed_loop_abscissa`, `residuals` (control, filter).
#[pyfunction]
#[pyo3(name = "h2syn")]
fn py_h2syn<'py>(py: Python<'py>, plant: &Bound<'py, PyPlant>) -> PyResult<Bound<'py, PyDict>> {
    let p = plant.get().inner.clone();
    let r = py
        .detach(|| lti_core::h2_output_feedback(&p))
        .map_err(lti_err)?;
    let d = PyDict::new(py);
    let k = &r.controller;
    d.set_item("A", to_py2(py, k.a()))?;
    d.set_item("B", to_py2(py, k.b()))?;
    d.set_item("C", to_py2(py, k.c()))?;
    d.set_item("D", to_py2(py, k.d()))?;
    d.set_item("state_gain", to_py2(py, &r.state_gain))?;
    d.set_item("filter_gain", to_py2(py, &r.filter_gain))?;
    d.set_item("X", to_py2(py, &r.x))?;
    d.set_item("Y", to_py2(py, &r.y))?;
    d.set_item("cost", r.cost)?;
    d.set_item("h2_norm", r.h2_norm)?;
    d.set_item("closed_loop_abscissa", r.closed_loop_abscissa)?;
    d.set_item("residuals", r.residuals)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_state_feedback_h2, m)?)?;
    m.add_function(wrap_pyfunction!(py_h2syn, m)?)?;
    Ok(())
}
