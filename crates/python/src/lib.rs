//! # structured-h2-python
//!
//! The native part (`structured_h2._native`) of the Python package `structured_h2`: thin PyO3
//! wrappers over `lti-core` (with its unstructured H2 synthesis), `structured-h2`,
//! `vehicle-models` and the `suspension-cli` library. The Python modules `structured_h2.lti`, `.h2`, `.vehicles` and `.study`
//! (under `python/structured_h2/`) re-export these functions with result classes and
//! docstrings; the signatures are in `python/structured_h2/_native.pyi`.
//!
//! Conventions of every function here:
//! - matrices are 2-D numpy arrays of dtype float64 in any memory order (C, Fortran or
//!   strided; one copy into the column-major `nalgebra` matrix, none other, except that an
//!   unaligned array is first copied into an aligned one); Python lists
//!   are converted by `numpy.asarray(x, dtype=float64)`; other dtypes and shapes raise
//!   `ValueError` naming the argument;
//! - results are new C-ordered float64 arrays;
//! - bad input raises `ValueError`, numerical failures `structured_h2.H2Error` (a
//!   `RuntimeError`), both with the Rust message;
//! - long calls release the GIL (`Python::detach`).

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod config_dict;
mod convert;
mod evaluator;
mod h2;
mod lti;
mod networks;
mod synthesis;
mod vehicles;

create_exception!(
    structured_h2,
    H2Error,
    PyRuntimeError,
    "A numerical failure of the Rust library (no convergence, a singular equation, an unstable \
     closed loop where a stable one is needed, no stabilizing start). The message is the Rust \
     error's. Bad input raises ValueError instead."
);

/// The Python exception for an `lti-core` error: input errors are `ValueError`, the rest
/// (numerical failures) [`H2Error`].
pub(crate) fn lti_err(e: lti_core::LtiError) -> PyErr {
    if suspension_study::error::lti_is_numerical(&e) {
        H2Error::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// The Python exception for a `structured-h2` error (see [`lti_err`]).
pub(crate) fn h2_err(e: structured_h2::H2Error) -> PyErr {
    if suspension_study::error::h2_is_numerical(&e) {
        H2Error::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// The Python exception for a study error, by its kind (the one mapping, whichever entry point
/// raised it): bad input `ValueError`, numerical failures [`H2Error`], unreadable files
/// `OSError`, cancellation `KeyboardInterrupt`; the message is the whole context chain.
pub(crate) fn study_err(e: suspension_study::StudyError) -> PyErr {
    use suspension_study::ErrorKind;
    let msg = e.chain_message();
    match e.kind() {
        ErrorKind::Numerical => H2Error::new_err(msg),
        ErrorKind::Io => pyo3::exceptions::PyOSError::new_err(msg),
        ErrorKind::Cancelled => pyo3::exceptions::PyKeyboardInterrupt::new_err(msg),
        _ => PyValueError::new_err(msg),
    }
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("H2Error", m.py().get_type::<H2Error>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    lti::register(m)?;
    h2::register(m)?;
    evaluator::register(m)?;
    vehicles::register(m)?;
    networks::register(m)?;
    synthesis::register(m)?;
    Ok(())
}
