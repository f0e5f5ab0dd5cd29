//! `structured-h2` for Python: plants, gain structures, evaluation and the library driver.

use crate::convert::{matrix, opt_matrix, to_py1, to_py2, vector};
use crate::{h2_err, lti_err};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::sync::{Arc, Mutex};
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, Interrupt, IterationInfo, LinearStructure,
    MultiModel, Outcome, Settings, Transform,
};

/// A generalized plant (eq. 14): `ẋ = A x + B1 w + B2 u`, `z = C1 x + D11 w + D12 u`,
/// `y = C2 x + D21 w + D22 u` (`D22 ≠ 0`, e.g. inerters fed back on accelerations: the loop is
/// solved for `(I − F D22)⁻¹ F`, an infinite cost where it is ill posed).
#[pyclass(name = "Plant", module = "structured_h2._native", frozen)]
#[derive(Clone)]
pub struct PyPlant {
    pub(crate) inner: Arc<GeneralizedPlant>,
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (A, B1, B2, C1, D12, C2, D11=None, D21=None, D22=None))]
    #[allow(non_snake_case)]
    fn new(
        A: &Bound<'_, PyAny>,
        B1: &Bound<'_, PyAny>,
        B2: &Bound<'_, PyAny>,
        C1: &Bound<'_, PyAny>,
        D12: &Bound<'_, PyAny>,
        C2: &Bound<'_, PyAny>,
        D11: Option<&Bound<'_, PyAny>>,
        D21: Option<&Bound<'_, PyAny>>,
        D22: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (a, b1, b2) = (matrix("A", A)?, matrix("B1", B1)?, matrix("B2", B2)?);
        let (c1, d12, c2) = (matrix("C1", C1)?, matrix("D12", D12)?, matrix("C2", C2)?);
        let d11 = opt_matrix("D11", D11)?.unwrap_or_else(|| DMatrix::zeros(c1.nrows(), b1.ncols()));
        let d21 = opt_matrix("D21", D21)?.unwrap_or_else(|| DMatrix::zeros(c2.nrows(), b1.ncols()));
        let d22 = opt_matrix("D22", D22)?.unwrap_or_else(|| DMatrix::zeros(c2.nrows(), b2.ncols()));
        let p = GeneralizedPlant::new(a, b1, b2, c1, d11, d12, c2, d21, d22).map_err(lti_err)?;
        Ok(Self { inner: Arc::new(p) })
    }

    /// `A` (n × n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.a)
    }
    /// `B1` (n × n_w).
    #[getter(B1)]
    fn b1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.b1)
    }
    /// `B2` (n × n_u).
    #[getter(B2)]
    fn b2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.b2)
    }
    /// `C1` (n_z × n).
    #[getter(C1)]
    fn c1<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.c1)
    }
    /// `D11` (n_z × n_w).
    #[getter(D11)]
    fn d11<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.d11)
    }
    /// `D12` (n_z × n_u).
    #[getter(D12)]
    fn d12<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.d12)
    }
    /// `C2` (n_y × n).
    #[getter(C2)]
    fn c2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.c2)
    }
    /// `D21` (n_y × n_w).
    #[getter(D21)]
    fn d21<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.d21)
    }
    /// `D22` (n_y × n_u).
    #[getter(D22)]
    fn d22<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_py2(py, &self.inner.d22)
    }
    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    /// Number of disturbances `w`.
    #[getter]
    fn n_disturbances(&self) -> usize {
        self.inner.n_disturbances()
    }
    /// Number of controls `u`.
    #[getter]
    fn n_controls(&self) -> usize {
        self.inner.n_controls()
    }
    /// Number of cost outputs `z`.
    #[getter]
    fn n_costs(&self) -> usize {
        self.inner.n_costs()
    }
    /// Number of measurements `y`.
    #[getter]
    fn n_measurements(&self) -> usize {
        self.inner.n_measurements()
    }
    /// The closed loop `u = F y` as `(A, B, C, D)` from `w` to `z` (eq. 16).
    fn close<'py>(
        &self,
        py: Python<'py>,
        gain: &Bound<'py, PyAny>,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let f = matrix("gain", gain)?;
        let cl = self.inner.close_static(&f).map_err(lti_err)?;
        Ok(vec![
            to_py2(py, cl.a()),
            to_py2(py, cl.b()),
            to_py2(py, cl.c()),
            to_py2(py, cl.d()),
        ])
    }
    /// The plant with one measurement-noise disturbance per measurement appended:
    /// `B1 → [B1 0]`, `D11 → [D11 0]`, `D21 → [D21 diag(θ)]` (`θ = intensities`, finite
    /// `≥ 0`), the regular plant `h2syn` needs.
    fn with_measurement_noise(&self, intensities: &Bound<'_, PyAny>) -> PyResult<Self> {
        let theta = vector("intensities", intensities)?;
        let p = self.inner.with_measurement_noise(&theta).map_err(lti_err)?;
        Ok(Self { inner: Arc::new(p) })
    }
    /// The closed loop `u = K(s) y` with the controller `K = (A, B, C, D)` (`y` to `u`, any
    /// order; `D = None` is zero) as `(A, B, C, D)` from `w` to `z`.
    #[pyo3(signature = (a, b, c, d=None))]
    fn close_dynamic<'py>(
        &self,
        py: Python<'py>,
        a: &Bound<'py, PyAny>,
        b: &Bound<'py, PyAny>,
        c: &Bound<'py, PyAny>,
        d: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let (a, b, c) = (matrix("A", a)?, matrix("B", b)?, matrix("C", c)?);
        let d = opt_matrix("D", d)?.unwrap_or_else(|| DMatrix::zeros(c.nrows(), b.ncols()));
        let k = lti_core::StateSpace::new(a, b, c, d).map_err(lti_err)?;
        let cl = self.inner.close_dynamic(&k).map_err(lti_err)?;
        Ok(vec![
            to_py2(py, cl.a()),
            to_py2(py, cl.b()),
            to_py2(py, cl.c()),
            to_py2(py, cl.d()),
        ])
    }
    /// Pickling (process pools, Dask): rebuilt by the constructor from its nine matrices
    /// (`A, B1, B2, C1, D12, C2, D11, D21, D22`, float64 arrays, bit for bit).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let p = &slf.get().inner;
        let args = PyTuple::new(
            py,
            [
                &p.a, &p.b1, &p.b2, &p.c1, &p.d12, &p.c2, &p.d11, &p.d21, &p.d22,
            ]
            .map(|m| to_py2(py, m)),
        )?;
        Ok((slf.get_type().into_any(), args))
    }
    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "Plant(n_states={}, n_disturbances={}, n_controls={}, n_costs={}, n_measurements={})",
            p.n_states(),
            p.n_disturbances(),
            p.n_controls(),
            p.n_costs(),
            p.n_measurements()
        )
    }
}

fn transform_from(
    transform: &str,
    lo: Option<f64>,
    hi: Option<f64>,
    alpha: f64,
) -> PyResult<Transform> {
    Ok(match transform {
        "free" => Transform::Free,
        "square" => Transform::Square,
        "fixed" => Transform::Fixed,
        "interval" => match (lo, hi) {
            (Some(lo), Some(hi)) => Transform::Interval { lo, hi, alpha },
            _ => {
                return Err(PyValueError::new_err(
                    "`transform` = \"interval\" needs `lo` and `hi`",
                ))
            }
        },
        "at_least" => match lo {
            Some(lo) => Transform::AtLeast { lo },
            None => {
                return Err(PyValueError::new_err(
                    "`transform` = \"at_least\" needs `lo`",
                ))
            }
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "`transform` must be \"free\", \"square\", \"interval\", \"at_least\" or \"fixed\", got {other:?}"
            )))
        }
    })
}

fn transform_name(t: &Transform) -> &'static str {
    match t {
        Transform::Free => "free",
        Transform::Square => "square",
        Transform::Interval { .. } => "interval",
        Transform::Fixed => "fixed",
        Transform::AtLeast { .. } => "at_least",
    }
}

/// A linear gain structure `F(θ) = F0 + Σ_i g_i(θ_i) E_i` with named parameters.
#[pyclass(name = "LinearStructure", module = "structured_h2._native")]
#[derive(Clone)]
pub struct PyLinearStructure {
    pub(crate) inner: Arc<LinearStructure>,
}

#[pymethods]
impl PyLinearStructure {
    #[new]
    #[pyo3(signature = (n_controls, n_measurements, offset=None))]
    fn new(
        n_controls: usize,
        n_measurements: usize,
        offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut s = LinearStructure::new(n_controls, n_measurements);
        if let Some(f0) = opt_matrix("offset", offset)? {
            s = s.with_offset(f0).map_err(h2_err)?;
        }
        Ok(Self { inner: Arc::new(s) })
    }

    /// Adds parameter `name` driving `entries` `[(row, col, coefficient), ...]` of `F`
    /// through `transform` (`"free"`: g = θ, `"square"`: g = θ², `"interval"`: eq. 36 with
    /// `lo`, `hi`, `alpha`, `"at_least"`: g = lo + θ², a one-sided bound, `"fixed"`: not
    /// optimized). Returns its index.
    #[pyo3(signature = (name, entries, transform="free", lo=None, hi=None, alpha=1.0))]
    fn add(
        &mut self,
        name: String,
        entries: &Bound<'_, PyAny>,
        transform: &str,
        lo: Option<f64>,
        hi: Option<f64>,
        alpha: f64,
    ) -> PyResult<usize> {
        let entries: Vec<(usize, usize, f64)> = entries.extract().map_err(|e| {
            PyValueError::new_err(format!(
                "`entries` of parameter `{name}` must be a list of (row, col, coefficient) with \
                 row, col >= 0: {e}"
            ))
        })?;
        let t = transform_from(transform, lo, hi, alpha)?;
        Arc::make_mut(&mut self.inner)
            .add(name, t, entries)
            .map_err(h2_err)
    }

    /// Parameter names, in `θ` order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner
            .parameters()
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }
    /// Transform names, in `θ` order.
    #[getter]
    fn transforms(&self) -> Vec<&'static str> {
        self.inner
            .parameters()
            .iter()
            .map(|p| transform_name(&p.transform))
            .collect()
    }
    /// `(n_controls, n_measurements)`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        self.inner.shape()
    }
    /// Number of parameters.
    fn __len__(&self) -> usize {
        self.inner.n_params()
    }
    /// `F(θ)`.
    fn gain<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let th = vector("theta", theta)?;
        Ok(to_py2(py, &self.inner.gain(&th).map_err(h2_err)?))
    }
    /// Physical values `g_i(θ_i)`.
    fn values<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let th = vector("theta", theta)?;
        check_len(&*self.inner, &th)?;
        Ok(to_py1(py, &self.inner.values(&th)))
    }
    /// `θ` for physical values (inverse transforms).
    fn theta_from_values<'py>(
        &self,
        py: Python<'py>,
        values: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let v = vector("values", values)?;
        Ok(to_py1(
            py,
            &self.inner.theta_from_values(&v).map_err(h2_err)?,
        ))
    }
    /// Pickling (process pools, Dask): the constructor's arguments `(n_controls,
    /// n_measurements, offset)` and, as the state, one `(name, entries, transform, lo, hi,
    /// alpha)` per parameter (the arguments of `add`), replayed by `__setstate__`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>, Bound<'py, PyList>)> {
        let py = slf.py();
        let s = slf.borrow().inner.clone();
        let (m, p) = s.shape();
        let args = (m, p, to_py2(py, s.offset())).into_pyobject(py)?;
        let state = PyList::empty(py);
        for par in s.parameters() {
            let (lo, hi, alpha) = match par.transform {
                Transform::Interval { lo, hi, alpha } => (Some(lo), Some(hi), alpha),
                Transform::AtLeast { lo } => (Some(lo), None, 1.0),
                _ => (None, None, 1.0),
            };
            state.append((
                par.name.clone(),
                par.entries.clone(),
                transform_name(&par.transform),
                lo,
                hi,
                alpha,
            ))?;
        }
        Ok((slf.get_type().into_any(), args, state))
    }

    /// The other half of pickling: replaces the parameters by `state`, a list of `(name,
    /// entries, transform, lo, hi, alpha)` as `__reduce__` gives
    /// (the shape and the offset are kept). Checked as `add` checks.
    fn __setstate__(&mut self, state: &Bound<'_, PyAny>) -> PyResult<()> {
        type Param = (
            String,
            Vec<(usize, usize, f64)>,
            String,
            Option<f64>,
            Option<f64>,
            f64,
        );
        let params: Vec<Param> = state.extract().map_err(|e| {
            PyValueError::new_err(format!(
                "a LinearStructure state must be a list of (name, entries, transform, lo, hi, \
                 alpha): {e}"
            ))
        })?;
        let (m, p) = self.inner.shape();
        let mut s = LinearStructure::new(m, p)
            .with_offset(self.inner.offset().clone())
            .map_err(h2_err)?;
        for (name, entries, transform, lo, hi, alpha) in params {
            let t = transform_from(&transform, lo, hi, alpha)?;
            s.add(name, t, entries).map_err(h2_err)?;
        }
        self.inner = Arc::new(s);
        Ok(())
    }
    fn __repr__(&self) -> String {
        format!(
            "LinearStructure({}x{}, parameters={:?})",
            self.inner.shape().0,
            self.inner.shape().1,
            self.names()
        )
    }
}

/// Every entry of the `m × p` gain free, `θ` = `F` in row-major order: `θ[i·p + j]` is
/// `F[i, j]` (`p` = `n_measurements`), named `"F[i,j]"`.
#[pyclass(
    name = "FullStaticOutputFeedback",
    module = "structured_h2._native",
    frozen
)]
#[derive(Clone)]
pub struct PyFull {
    pub(crate) inner: Arc<FullStaticOutputFeedback>,
}

#[pymethods]
impl PyFull {
    #[new]
    fn new(n_controls: usize, n_measurements: usize) -> Self {
        Self {
            inner: Arc::new(FullStaticOutputFeedback::new(n_controls, n_measurements)),
        }
    }
    /// `(n_controls, n_measurements)`.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        self.inner.shape()
    }
    /// Parameter names (`F[i,j]`), in `θ` order.
    #[getter]
    fn names(&self) -> Vec<String> {
        (0..self.inner.n_params())
            .map(|i| self.inner.param_name(i))
            .collect()
    }
    /// Number of parameters.
    fn __len__(&self) -> usize {
        self.inner.n_params()
    }
    /// `F(θ)`.
    fn gain<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let th = vector("theta", theta)?;
        Ok(to_py2(py, &self.inner.gain(&th).map_err(h2_err)?))
    }
    /// `θ` of a gain matrix.
    fn theta_from_gain<'py>(
        &self,
        py: Python<'py>,
        gain: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let f = matrix("gain", gain)?;
        Ok(to_py1(py, &self.inner.theta_from_gain(&f).map_err(h2_err)?))
    }
    /// Pickling (process pools, Dask): rebuilt by the constructor from `(n_controls,
    /// n_measurements)`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> (Bound<'py, PyAny>, (usize, usize)) {
        (slf.get_type().into_any(), slf.get().inner.shape())
    }
    fn __repr__(&self) -> String {
        format!(
            "FullStaticOutputFeedback({}x{})",
            self.inner.shape().0,
            self.inner.shape().1
        )
    }
}

/// A gain structure taken from Python (any of the structure classes, behind the one trait).
#[derive(Clone)]
pub(crate) struct Gs(Arc<dyn GainStructure>);

impl Gs {
    pub(crate) fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = obj.cast::<PyLinearStructure>() {
            return Ok(Gs(s.borrow().inner.clone()));
        }
        if let Ok(s) = obj.cast::<PyFull>() {
            return Ok(Gs(s.get().inner.clone()));
        }
        Err(PyValueError::new_err(format!(
            "`structure` must be a LinearStructure or a FullStaticOutputFeedback, got {}",
            obj.get_type().name()?
        )))
    }
    pub(crate) fn as_dyn(&self) -> &dyn GainStructure {
        &*self.0
    }
}

pub(crate) fn check_len(s: &dyn GainStructure, theta: &[f64]) -> PyResult<()> {
    if theta.len() != s.n_params() {
        return Err(PyValueError::new_err(format!(
            "`theta` has {} entries, the structure has {} parameters",
            theta.len(),
            s.n_params()
        )));
    }
    Ok(())
}

/// One plant or several weighted ones (a multi-model objective).
pub(crate) enum Models {
    One(Arc<GeneralizedPlant>),
    Many(Vec<(Arc<GeneralizedPlant>, f64)>),
}

impl Models {
    pub(crate) fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(p) = obj.cast::<PyPlant>() {
            return Ok(Models::One(p.get().inner.clone()));
        }
        let list = obj.cast::<PyList>().map_err(|_| {
            PyValueError::new_err(
                "`plant` must be a Plant or a list of (Plant, weight) pairs (a MultiModel)",
            )
        })?;
        let mut v = Vec::with_capacity(list.len());
        for (i, item) in list.iter().enumerate() {
            let (p, w): (Bound<'_, PyAny>, f64) = item.extract().map_err(|_| {
                PyValueError::new_err(format!("`models[{i}]` must be a (Plant, weight) pair"))
            })?;
            let p = p.cast::<PyPlant>().map_err(|_| {
                PyValueError::new_err(format!("`models[{i}]`: the first item must be a Plant"))
            })?;
            v.push((p.get().inner.clone(), w));
        }
        Ok(Models::Many(v))
    }
}

pub(crate) fn report_dict<'py>(
    py: Python<'py>,
    r: &structured_h2::H2Report,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("cost", r.cost)?;
    d.set_item("h2_norm", r.h2_norm)?;
    d.set_item("output_rms", to_py1(py, &r.output_rms))?;
    d.set_item("abscissa", r.abscissa)?;
    d.set_item("stable", r.stable)?;
    d.set_item("gain", to_py2(py, &r.gain))?;
    d.set_item("values", to_py1(py, &r.values))?;
    Ok(d)
}

/// Closed-loop report at `θ`: a dict with `cost` (J), `h2_norm`, `output_rms` (one per `z`),
/// `abscissa`, `stable`, `gain`, `values`.
#[pyfunction]
#[pyo3(name = "evaluate")]
fn py_evaluate<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyPlant>,
    structure: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = plant.get().inner.clone();
    let s = Gs::from_py(structure)?;
    let th = vector("theta", theta)?;
    check_len(s.as_dyn(), &th)?;
    let r = py
        .detach(|| Evaluator::new(&p, s.as_dyn()).and_then(|mut ev| ev.report(&th)))
        .map_err(h2_err)?;
    report_dict(py, &r)
}

/// `(J, ∂J/∂θ)` at `θ` (eqs. 22-31); `J = inf` and a zero gradient when the loop is unstable.
#[pyfunction]
#[pyo3(name = "cost_and_gradient")]
fn py_cost_and_gradient<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyAny>,
    structure: &Bound<'py, PyAny>,
    theta: &Bound<'py, PyAny>,
) -> PyResult<(f64, Bound<'py, numpy::PyArray1<f64>>)> {
    let models = Models::from_py(plant)?;
    let s = Gs::from_py(structure)?;
    let th = vector("theta", theta)?;
    check_len(s.as_dyn(), &th)?;
    let mut g = vec![0.0; th.len()];
    let j = py
        .detach(|| -> structured_h2::Result<f64> {
            use structured_h2::Objective;
            match &models {
                Models::One(p) => Evaluator::new(p, s.as_dyn())?.cost_and_gradient(&th, &mut g),
                Models::Many(v) => {
                    let refs: Vec<(&GeneralizedPlant, f64)> =
                        v.iter().map(|(p, w)| (&**p, *w)).collect();
                    let mut mm = MultiModel::new(&refs, s.as_dyn())?;
                    mm.cost_and_gradient(&th, &mut g)
                }
            }
        })
        .map_err(h2_err)?;
    Ok((j, to_py1(py, &g)))
}

/// Parses the settings JSON (the CLI's `[optimizer]` keys).
pub(crate) fn settings_from_json(json: Option<&str>) -> PyResult<Settings> {
    match json {
        None => Ok(Settings::default()),
        Some(text) => serde_json::from_str::<Settings>(text)
            .map_err(|e| PyValueError::new_err(format!("invalid `settings`: {e}"))),
    }
}

pub(crate) fn info_dict<'py>(py: Python<'py>, i: &IterationInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("iteration", i.iteration)?;
    d.set_item("cost", i.cost)?;
    d.set_item("gradient_inf", i.gradient_inf)?;
    d.set_item("scaled_gradient_inf", i.scaled_gradient_inf)?;
    d.set_item("step_inf", i.step_inf)?;
    d.set_item("step_length", i.step_length)?;
    d.set_item("evaluations", i.evaluations)?;
    d.set_item("elapsed", i.elapsed.as_secs_f64())?;
    Ok(d)
}

/// An `Outcome` as a dict of plain values and arrays.
pub(crate) fn outcome_dict<'py>(
    py: Python<'py>,
    o: &Outcome,
    s: &dyn GainStructure,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("theta", to_py1(py, &o.theta))?;
    d.set_item("values", to_py1(py, &o.values(s)))?;
    d.set_item("gain", to_py2(py, &o.gain(s).map_err(h2_err)?))?;
    d.set_item("cost", o.cost)?;
    d.set_item("gradient", to_py1(py, &o.gradient))?;
    d.set_item("scales", to_py1(py, &o.scales))?;
    d.set_item("iterations", o.iterations)?;
    d.set_item("evaluations", o.evaluations)?;
    d.set_item("gradient_evaluations", o.gradient_evaluations)?;
    d.set_item("skipped_updates", o.skipped_updates)?;
    d.set_item("termination", format!("{:?}", o.termination))?;
    d.set_item("converged", o.termination.is_converged())?;
    d.set_item("restarts", o.restarts)?;
    let hist = PyList::empty(py);
    for h in &o.history {
        hist.append(info_dict(py, h)?)?;
    }
    d.set_item("history", hist)?;
    d.set_item("inverse_hessian", to_py2(py, &o.inverse_hessian))?;
    Ok(d)
}

/// What stopped a run from Python: a `KeyboardInterrupt` (or another signal handler's
/// exception), or the callback's exception.
#[derive(Default)]
pub(crate) struct Stop {
    pub(crate) error: Option<PyErr>,
}

/// The observer every long call uses: with the GIL re-acquired once per iteration it runs the
/// pending signal handlers (Ctrl-C → `KeyboardInterrupt`) and the user's callback (`True`
/// stops the run at the best point); either one raising stops the run through `interrupt`.
pub(crate) fn observer<'a>(
    callback: Option<&'a Py<PyAny>>,
    interrupt: &'a Interrupt,
    stop: &'a Mutex<Stop>,
) -> impl FnMut(&IterationInfo) + 'a {
    move |info: &IterationInfo| {
        Python::attach(|py| {
            let mut st = stop.lock().unwrap_or_else(|e| e.into_inner());
            if st.error.is_some() {
                return;
            }
            if let Err(e) = py.check_signals() {
                st.error = Some(e);
                interrupt.trigger();
                return;
            }
            if let Some(cb) = callback {
                let r = info_dict(py, info).and_then(|d| cb.call1(py, (d,)));
                match r {
                    Ok(v) => {
                        if v.bind(py).is_truthy().unwrap_or(false) {
                            interrupt.trigger();
                        }
                    }
                    Err(e) => {
                        st.error = Some(e);
                        interrupt.trigger();
                    }
                }
            }
        })
    }
}

/// Raises what stopped the run (if anything); a `KeyboardInterrupt` keeps its type.
pub(crate) fn finish(stop: Mutex<Stop>) -> PyResult<()> {
    let st = stop.into_inner().unwrap_or_else(|e| e.into_inner());
    match st.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Minimizes `J` with the library driver `structured_h2::optimize`; returns the outcome as a
/// dict. `plant` is a Plant or a list of `(Plant, weight)`; `settings_json` the JSON of the
/// settings dict (the CLI's `[optimizer]` keys).
#[pyfunction]
#[pyo3(name = "optimize", signature = (plant, structure, theta0, settings_json=None, callback=None))]
fn py_optimize<'py>(
    py: Python<'py>,
    plant: &Bound<'py, PyAny>,
    structure: &Bound<'py, PyAny>,
    theta0: &Bound<'py, PyAny>,
    settings_json: Option<&str>,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let models = Models::from_py(plant)?;
    let s = Gs::from_py(structure)?;
    let th = vector("theta0", theta0)?;
    check_len(s.as_dyn(), &th)?;
    let mut settings = settings_from_json(settings_json)?;
    let interrupt = Interrupt::new();
    settings.interrupt = Some(interrupt.clone());
    let stop = Mutex::new(Stop::default());
    let run = py.detach(|| {
        let mut obs = observer(callback.as_ref(), &interrupt, &stop);
        match &models {
            Models::One(p) => {
                let mut ev = Evaluator::new(p, s.as_dyn())?;
                structured_h2::optimize_with_observer(&mut ev, &th, &settings, &mut obs)
            }
            Models::Many(v) => {
                let refs: Vec<(&GeneralizedPlant, f64)> =
                    v.iter().map(|(p, w)| (&**p, *w)).collect();
                let mut mm = MultiModel::new(&refs, s.as_dyn())?;
                structured_h2::optimize_with_observer(&mut mm, &th, &settings, &mut obs)
            }
        }
    });
    finish(stop)?;
    let o = run.map_err(h2_err)?;
    outcome_dict(py, &o, s.as_dyn())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlant>()?;
    m.add_class::<PyLinearStructure>()?;
    m.add_class::<PyFull>()?;
    m.add_function(wrap_pyfunction!(py_evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(py_cost_and_gradient, m)?)?;
    m.add_function(wrap_pyfunction!(py_optimize, m)?)?;
    Ok(())
}
