//! A persistent evaluator for Python: `structured_h2.Evaluator(plant, structure)` builds one
//! `structured_h2::Evaluator` (or `MultiModel`) and keeps it, with its workspaces and its
//! cache of the last `θ`, across calls.
//!
//! The one-shot functions (`h2.evaluate`, `h2.cost_and_gradient`) build an evaluator per call:
//! its state balancing and Schur/Lyapunov workspaces cost more than the binding itself on a
//! small plant. `structured_h2::Evaluator<'a>` borrows its plant and structure, so the Python
//! object owns both next to the evaluator borrowing them: a self-referential pair built by
//! `self_cell` (no `unsafe` here, and no change to `structured-h2`). The numbers are those of
//! the one-shot functions bit for bit (same code, same arithmetic; the evaluator's cache only
//! returns the value it computed at the same `θ`).
//!
//! Threads: the class is `frozen` (shared `&self` only) and keeps the evaluator behind a
//! `Mutex`: calls from several threads at once are serialized, each one sees a consistent
//! evaluator, none raises. The lock is taken inside the GIL-free section and released before
//! the GIL is taken back, so a thread waiting for it never holds the GIL.

use crate::convert::{shape_text, vector};
use crate::h2::{report_dict, Gs, Models};
use crate::{h2_err, H2Error};
use numpy::{
    IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Mutex;
use structured_h2::{ClosedLoopStability, Evaluator, MultiModel, Objective, Stability};

/// What the Python object owns: the plant(s) and the gain structure (shared with the Python
/// `Plant`/`LinearStructure` objects through `Arc`s; those are immutable once built).
struct Owner {
    models: Models,
    structure: Gs,
}

/// The objective borrowing the [`Owner`]: one plant or a weighted sum. (The size difference
/// of the variants does not matter: the cell lives in one heap allocation per object.)
#[allow(clippy::large_enum_variant)]
enum Objectives<'a> {
    One(Evaluator<'a>),
    Many(MultiModel<'a>),
}

self_cell::self_cell!(
    /// An [`Owner`] and the [`Objectives`] borrowing it.
    struct Cell {
        owner: Owner,
        #[covariant]
        dependent: Objectives,
    }
);

impl<'a> Objectives<'a> {
    fn cost(&mut self, theta: &[f64]) -> structured_h2::Result<f64> {
        match self {
            Objectives::One(e) => e.cost(theta),
            Objectives::Many(m) => m.cost(theta),
        }
    }
    fn cost_and_gradient(&mut self, theta: &[f64], g: &mut [f64]) -> structured_h2::Result<f64> {
        match self {
            Objectives::One(e) => e.cost_and_gradient(theta, g),
            Objectives::Many(m) => m.cost_and_gradient(theta, g),
        }
    }
    fn stability(&mut self, theta: &[f64]) -> structured_h2::Result<Stability> {
        match self {
            Objectives::One(e) => e.stability(theta),
            Objectives::Many(m) => m.stability(theta),
        }
    }
    fn evaluators(&mut self) -> &mut [Evaluator<'a>] {
        match self {
            Objectives::One(e) => std::slice::from_mut(e),
            Objectives::Many(m) => m.evaluators_mut(),
        }
    }
}

/// A persistent evaluator of `J(θ)` and `∂J/∂θ` (eqs. 22-31) for one plant or a weighted sum
/// of plants (a list of `(Plant, weight)`) and one gain structure.
#[pyclass(name = "Evaluator", module = "structured_h2._native", frozen, subclass)]
pub struct PyEvaluator {
    cell: Mutex<Cell>,
    n_params: usize,
    n_models: usize,
    /// Built from a list of `(Plant, weight)` (reports are then a list).
    multi: bool,
    n_states: usize,
    release_gil: bool,
    plant: Py<PyAny>,
    structure: Py<PyAny>,
}

impl PyEvaluator {
    /// Runs `f` on the objective, without the GIL when `release_gil`; the lock is held only
    /// inside.
    fn run<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Objectives<'_>) -> structured_h2::Result<T> + Send,
    ) -> PyResult<T> {
        let work = || -> Result<structured_h2::Result<T>, ()> {
            // A poisoned lock means a panic inside a previous call: the evaluator's cache may
            // be inconsistent, so it is not used again.
            let mut cell = self.cell.lock().map_err(|_| ())?;
            Ok(cell.with_dependent_mut(|_, d| f(d)))
        };
        let r = if self.release_gil {
            py.detach(work)
        } else {
            work()
        };
        match r {
            Ok(r) => r.map_err(h2_err),
            Err(()) => Err(H2Error::new_err(
                "this Evaluator is unusable after an internal error in an earlier call; build a \
                 new one",
            )),
        }
    }

    fn theta(&self, theta: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let th = vector("theta", theta)?;
        if th.len() != self.n_params {
            return Err(PyValueError::new_err(format!(
                "`theta` has {} entries, the structure has {} parameters",
                th.len(),
                self.n_params
            )));
        }
        Ok(th)
    }
}

/// What `__reduce__` returns: the constructor and its arguments `(plant, structure)`.
type Reduced<'py> = (Bound<'py, PyAny>, (Py<PyAny>, Py<PyAny>));

/// `out` as a writeable 1-D float64 array of length `n`; `ValueError` naming `out` otherwise.
fn out_array<'py>(obj: &Bound<'py, PyAny>, n: usize) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let a = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!(
            "`out` must be a float64 numpy array of shape ({n},), got {}",
            obj.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_default()
        ))
    })?;
    let dt = a.dtype();
    if !dt.is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
        return Err(PyValueError::new_err(format!(
            "`out` must be a float64 array, got dtype {}",
            dt.str()?
        )));
    }
    if a.ndim() != 1 || a.shape()[0] != n {
        return Err(PyValueError::new_err(format!(
            "`out` must have shape ({n},), got {}",
            shape_text(a)
        )));
    }
    Ok(a.cast::<PyArray1<f64>>()?.clone())
}

#[pymethods]
impl PyEvaluator {
    /// Builds the evaluator once (state balancing, workspaces). `plant` is a `Plant` or a list
    /// of `(Plant, weight)` pairs (a multi-model objective, `J = Σ w_k J_k`); `structure` a
    /// `LinearStructure` or `FullStaticOutputFeedback`. With `release_gil=False` the calls keep
    /// the GIL (other Python threads do not run during them).
    #[new]
    #[pyo3(signature = (plant, structure, *, release_gil=true))]
    fn new(
        plant: &Bound<'_, PyAny>,
        structure: &Bound<'_, PyAny>,
        release_gil: bool,
    ) -> PyResult<Self> {
        let models = Models::from_py(plant)?;
        let s = Gs::from_py(structure)?;
        let n_params = s.as_dyn().n_params();
        let (n_models, multi, n_states) = match &models {
            Models::One(p) => (1, false, p.n_states()),
            Models::Many(v) => (v.len(), true, v.first().map_or(0, |(p, _)| p.n_states())),
        };
        let cell = Cell::try_new(
            Owner {
                models,
                structure: s,
            },
            |o| -> structured_h2::Result<Objectives<'_>> {
                let s = o.structure.as_dyn();
                Ok(match &o.models {
                    Models::One(p) => Objectives::One(Evaluator::new(p, s)?),
                    Models::Many(v) => {
                        let refs: Vec<_> = v.iter().map(|(p, w)| (&**p, *w)).collect();
                        Objectives::Many(MultiModel::new(&refs, s)?)
                    }
                })
            },
        )
        .map_err(h2_err)?;
        Ok(Self {
            cell: Mutex::new(cell),
            n_params,
            n_models,
            multi,
            n_states,
            release_gil,
            plant: plant.clone().unbind(),
            structure: structure.clone().unbind(),
        })
    }

    /// `J(θ)` (one Schur factorization and one Lyapunov solve; `inf` when `F(θ)` does not
    /// stabilize the plant).
    fn cost(&self, py: Python<'_>, theta: &Bound<'_, PyAny>) -> PyResult<f64> {
        let th = self.theta(theta)?;
        self.run(py, |d| d.cost(&th))
    }

    /// `(J, ∂J/∂θ)` (eqs. 22-31); `J = inf` and a zero gradient when the loop is unstable. The
    /// gradient is a new array, or written into `out` (a writeable float64 array of shape
    /// `(n_params,)`, any stride), which is then returned.
    #[pyo3(signature = (theta, out=None))]
    fn cost_and_gradient<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(f64, Bound<'py, PyAny>)> {
        let th = self.theta(theta)?;
        let out = match out {
            Some(o) if !o.is_none() => Some(out_array(o, self.n_params)?),
            _ => None,
        };
        let mut g = vec![0.0; self.n_params];
        let j = self.run(py, |d| d.cost_and_gradient(&th, &mut g))?;
        match out {
            None => Ok((j, g.into_pyarray(py).into_any())),
            Some(a) if !a.is_aligned() => {
                // The Rust views need aligned elements: numpy writes into an unaligned `out`.
                let writeable: bool = a.getattr("flags")?.getattr("writeable")?.extract()?;
                if !writeable {
                    return Err(PyValueError::new_err(
                        "`out` must be a writeable array: it is read-only",
                    ));
                }
                a.set_item(py.Ellipsis(), g.into_pyarray(py))?;
                Ok((j, a.into_any()))
            }
            Some(a) => {
                {
                    let mut rw = a.try_readwrite().map_err(|e| {
                        PyValueError::new_err(format!("`out` must be a writeable array: {e}"))
                    })?;
                    for (o, v) in rw.as_array_mut().iter_mut().zip(&g) {
                        *o = *v;
                    }
                }
                Ok((j, a.into_any()))
            }
        }
    }

    /// Closed-loop report at `θ`: a dict with `cost`, `h2_norm`, `output_rms`, `abscissa`,
    /// `stable`, `gain`, `values` (a list of such dicts, one per plant, for a multi-model).
    fn report<'py>(&self, py: Python<'py>, theta: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let th = self.theta(theta)?;
        let reports = self.run(py, |d| {
            d.evaluators()
                .iter_mut()
                .map(|e| e.report(&th))
                .collect::<structured_h2::Result<Vec<_>>>()
        })?;
        if !self.multi {
            return Ok(report_dict(py, &reports[0])?.into_any().unbind());
        }
        let list = PyList::empty(py);
        for r in &reports {
            list.append(report_dict(py, r)?)?;
        }
        Ok(list.into_any().unbind())
    }

    /// Stability of the closed loop at `θ` by the workspace's rule: a dict with `abscissa`
    /// (`max Re λ(Ac)`, 1/s), `margin` (the loop is stable when `abscissa < -margin`) and
    /// `stable`; for a multi-model, the least stable plant with a positive weight.
    fn stability<'py>(
        &self,
        py: Python<'py>,
        theta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let th = self.theta(theta)?;
        let st = self.run(py, |d| d.stability(&th))?;
        let dict = PyDict::new(py);
        dict.set_item("abscissa", st.abscissa)?;
        dict.set_item("margin", st.margin)?;
        dict.set_item("stable", st.is_stable())?;
        Ok(dict)
    }

    /// Number of parameters `θ`.
    #[getter]
    fn n_params(&self) -> usize {
        self.n_params
    }
    /// Number of plants (1, or the length of the multi-model list).
    #[getter]
    fn n_models(&self) -> usize {
        self.n_models
    }
    /// Whether calls release the GIL.
    #[getter]
    fn release_gil(&self) -> bool {
        self.release_gil
    }
    /// The plant argument the evaluator was built from.
    #[getter]
    fn plant(&self, py: Python<'_>) -> Py<PyAny> {
        self.plant.clone_ref(py)
    }
    /// The gain structure the evaluator was built from.
    #[getter]
    fn structure(&self, py: Python<'_>) -> Py<PyAny> {
        self.structure.clone_ref(py)
    }
    /// Closed-loop factorizations so far, summed over the plants (one per new `θ`; a call at
    /// the `θ` of the preceding finite cost reuses it).
    #[getter]
    fn evaluations(&self, py: Python<'_>) -> PyResult<usize> {
        self.run(py, |d| {
            Ok(d.evaluators().iter().map(|e| e.evaluations()).sum())
        })
    }
    /// Pickling (process pools, Dask): rebuilt by the constructor (of the object's own class,
    /// so a Python subclass stays one) from its plant argument, its structure and
    /// `release_gil`. The Rust workspaces and the cache are not data: the unpickled evaluator
    /// is built afresh, gives the same numbers, and counts `evaluations` from 0.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let py = slf.py();
        let e = slf.get();
        let kwargs = PyDict::new(py);
        kwargs.set_item("release_gil", e.release_gil)?;
        let ctor = py
            .import("functools")?
            .getattr("partial")?
            .call((slf.get_type(),), Some(&kwargs))?;
        Ok((ctor, (e.plant.clone_ref(py), e.structure.clone_ref(py))))
    }
    fn __len__(&self) -> usize {
        self.n_params
    }
    fn __repr__(&self) -> String {
        format!(
            "Evaluator(n_states={}, n_params={}, n_models={}, release_gil={})",
            self.n_states,
            self.n_params,
            self.n_models,
            if self.release_gil { "True" } else { "False" }
        )
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEvaluator>()
}
