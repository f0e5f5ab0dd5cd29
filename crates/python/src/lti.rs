//! `lti-core` for Python: Lyapunov, H2 norm, Gramians, CARE/LQR, frequency response.

use crate::convert::{matrix, opt_matrix, to_py2, vector};
use crate::lti_err;
use lti_core::{Complex64, StateSpace};
use nalgebra::DMatrix;
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Two matrices (`(K, P)` of `lqr`).
type Pair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

fn state_space(
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: Option<DMatrix<f64>>,
) -> PyResult<StateSpace> {
    let d = d.unwrap_or_else(|| DMatrix::zeros(c.nrows(), b.ncols()));
    StateSpace::new(a, b, c, d).map_err(lti_err)
}

/// `Q` must be symmetric: the solver solves the symmetric equation (`lti-core` takes the
/// symmetric part), so a nonsymmetric `Q` would be answered silently for `(Q + Qᵀ)/2`.
/// Tolerance: `|Q_ij − Q_ji| ≤ 1e-12 · max|Q|`.
fn check_symmetric(q: &DMatrix<f64>) -> PyResult<()> {
    if q.nrows() != q.ncols() {
        return Ok(()); // the solver reports the shape
    }
    let scale = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..q.nrows() {
        for j in 0..i {
            let d = (q[(i, j)] - q[(j, i)]).abs();
            if d > 1e-12 * scale {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "`Q` must be symmetric: |Q[{i}, {j}] - Q[{j}, {i}]| = {d:e} (the Lyapunov \
                     solvers solve the symmetric equation; pass (Q + Q.T) / 2)"
                )));
            }
        }
    }
    Ok(())
}

/// `X` with `A X + X Aᵀ + Q = 0` (Bartels–Stewart on one real Schur factorization).
#[pyfunction]
#[pyo3(name = "lyap")]
fn py_lyap<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, q) = (matrix("A", a)?, matrix("Q", q)?);
    check_symmetric(&q)?;
    let x = py
        .detach(|| lti_core::solve_lyapunov(&a, &q))
        .map_err(lti_err)?;
    Ok(to_py2(py, &x))
}

/// `X` with `Aᵀ X + X A + Q = 0`.
#[pyfunction]
#[pyo3(name = "lyap_adjoint")]
fn py_lyap_adjoint<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, q) = (matrix("A", a)?, matrix("Q", q)?);
    check_symmetric(&q)?;
    let x = py
        .detach(|| lti_core::solve_lyapunov_adjoint(&a, &q))
        .map_err(lti_err)?;
    Ok(to_py2(py, &x))
}

/// H2 norm of `(A, B, C, D)`; `D` must be zero (or `None`) for a finite norm.
#[pyfunction]
#[pyo3(name = "h2_norm", signature = (a, b, c, d=None))]
fn py_h2_norm(
    py: Python<'_>,
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    c: &Bound<'_, PyAny>,
    d: Option<&Bound<'_, PyAny>>,
) -> PyResult<f64> {
    let sys = state_space(
        matrix("A", a)?,
        matrix("B", b)?,
        matrix("C", c)?,
        opt_matrix("D", d)?,
    )?;
    py.detach(|| lti_core::h2_norm(&sys)).map_err(lti_err)
}

/// Controllability Gramian `P`: `A P + P Aᵀ + B Bᵀ = 0`.
#[pyfunction]
#[pyo3(name = "controllability_gramian")]
fn py_ctrb_gramian<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, b) = (matrix("A", a)?, matrix("B", b)?);
    let c = DMatrix::zeros(1, a.nrows());
    let sys = state_space(a, b, c, None)?;
    let p = py
        .detach(|| lti_core::h2::controllability_gramian(&sys))
        .map_err(lti_err)?;
    Ok(to_py2(py, &p))
}

/// Observability Gramian `K`: `Aᵀ K + K A + Cᵀ C = 0`.
#[pyfunction]
#[pyo3(name = "observability_gramian")]
fn py_obsv_gramian<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    c: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, c) = (matrix("A", a)?, matrix("C", c)?);
    let b = DMatrix::zeros(a.nrows(), 1);
    let sys = state_space(a, b, c, None)?;
    let k = py
        .detach(|| lti_core::h2::observability_gramian(&sys))
        .map_err(lti_err)?;
    Ok(to_py2(py, &k))
}

/// Stabilizing solution of `AᵀP + PA − (PB + N)R⁻¹(BᵀP + Nᵀ) + Q = 0`: a dict with `P`, `K`
/// (`= R⁻¹(BᵀP + Nᵀ)`), `closed_loop_abscissa`, `residual`, `sign_iterations`,
/// `newton_steps`.
#[pyfunction]
#[pyo3(name = "care", signature = (a, b, q, r, n=None))]
fn py_care<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
    n: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (a, b, q, r) = (
        matrix("A", a)?,
        matrix("B", b)?,
        matrix("Q", q)?,
        matrix("R", r)?,
    );
    let n = opt_matrix("N", n)?;
    let sol = py
        .detach(|| match &n {
            Some(n) => lti_core::care_with_cross(&a, &b, &q, &r, n),
            None => lti_core::care(&a, &b, &q, &r),
        })
        .map_err(lti_err)?;
    let d = PyDict::new(py);
    d.set_item("P", to_py2(py, &sol.p))?;
    d.set_item("K", to_py2(py, &sol.k))?;
    d.set_item("closed_loop_abscissa", sol.closed_loop_abscissa)?;
    d.set_item("residual", sol.residual)?;
    d.set_item("sign_iterations", sol.sign_iterations)?;
    d.set_item("newton_steps", sol.newton_steps)?;
    Ok(d)
}

/// LQR gain: `(K, P)` with `u = −K x` minimizing `∫ xᵀQx + uᵀRu dt`.
#[pyfunction]
#[pyo3(name = "lqr")]
fn py_lqr<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    r: &Bound<'py, PyAny>,
) -> PyResult<Pair<'py>> {
    let (a, b, q, r) = (
        matrix("A", a)?,
        matrix("B", b)?,
        matrix("Q", q)?,
        matrix("R", r)?,
    );
    let (k, p) = py
        .detach(|| lti_core::lqr(&a, &b, &q, &r))
        .map_err(lti_err)?;
    Ok((to_py2(py, &k), to_py2(py, &p)))
}

/// Frequency response `H(jω) = C (jωI − A)⁻¹ B + D` at `omega` (rad/s): a complex array of
/// shape `(len(omega), n_outputs, n_inputs)`.
#[pyfunction]
#[pyo3(name = "freqresp", signature = (a, b, c, d, omega))]
fn py_freqresp<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    b: &Bound<'py, PyAny>,
    c: &Bound<'py, PyAny>,
    d: Option<&Bound<'py, PyAny>>,
    omega: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray3<Complex64>>> {
    let sys = state_space(
        matrix("A", a)?,
        matrix("B", b)?,
        matrix("C", c)?,
        opt_matrix("D", d)?,
    )?;
    let w = vector("omega", omega)?;
    let h = py
        .detach(|| lti_core::freqresp(&sys, &w))
        .map_err(lti_err)?;
    Ok(freq_array(&h, sys.n_outputs(), sys.n_inputs()).into_pyarray(py))
}

/// Stacks responses into an `(n_freq, rows, cols)` array.
pub(crate) fn freq_array(h: &[DMatrix<Complex64>], rows: usize, cols: usize) -> Array3<Complex64> {
    Array3::from_shape_fn((h.len(), rows, cols), |(k, i, j)| h[k][(i, j)])
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(py_lyap, m)?)?;
    m.add_function(wrap_pyfunction!(py_lyap_adjoint, m)?)?;
    m.add_function(wrap_pyfunction!(py_h2_norm, m)?)?;
    m.add_function(wrap_pyfunction!(py_ctrb_gramian, m)?)?;
    m.add_function(wrap_pyfunction!(py_obsv_gramian, m)?)?;
    m.add_function(wrap_pyfunction!(py_care, m)?)?;
    m.add_function(wrap_pyfunction!(py_lqr, m)?)?;
    m.add_function(wrap_pyfunction!(py_freqresp, m)?)?;
    Ok(())
}
