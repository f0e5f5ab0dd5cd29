//! # structured-h2-python
//!
//! The native part (`structured_h2._native`) of the Python package `structured_h2`: thin PyO3
//! wrappers over `lti-core`, `structured-h2`, `vehicle-models` and the `suspension-cli`
//! library. The Python modules `structured_h2.lti`, `.h2`, `.vehicles` and `.study`
//! (under `python/structured_h2/`) re-export these functions with result classes and
//! docstrings; the signatures are in `python/structured_h2/_native.pyi`.
//!
//! Conventions of every function here:
//! - matrices are 2-D numpy arrays of dtype float64 in any memory order (C, Fortran or
//!   strided; one copy into the column-major `nalgebra` matrix, none other); Python lists
//!   are converted by `numpy.asarray(x, dtype=float64)`; other dtypes and shapes raise
//!   `ValueError` naming the argument;
//! - results are new C-ordered float64 arrays;
//! - bad input raises `ValueError`, numerical failures `structured_h2.H2Error` (a
//!   `RuntimeError`), both with the Rust message;
//! - long calls release the GIL (`Python::detach`).

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod convert;
mod evaluator;
mod h2;
mod lti;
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
    if is_numerical_lti(&e) {
        H2Error::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// The Python exception for a `structured-h2` error (see [`lti_err`]).
pub(crate) fn h2_err(e: structured_h2::H2Error) -> PyErr {
    if is_numerical_h2(&e) {
        H2Error::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// The Python exception for an error of the CLI library or the vehicle crates: `H2Error` when
/// the cause is a numerical failure of `structured-h2`/`lti-core`, `ValueError` otherwise
/// (configuration and validation errors), with the whole context chain as message.
pub(crate) fn any_err(e: anyhow::Error) -> PyErr {
    let msg = format!("{e:#}");
    for cause in e.chain() {
        let numerical = if let Some(h) = cause.downcast_ref::<structured_h2::H2Error>() {
            is_numerical_h2(h)
        } else if let Some(l) = cause.downcast_ref::<lti_core::LtiError>() {
            is_numerical_lti(l)
        } else if let Some(v) = cause.downcast_ref::<vehicle_models::VehicleError>() {
            vehicle_is_numerical(v)
        } else {
            false
        };
        if numerical {
            return H2Error::new_err(msg);
        }
    }
    PyValueError::new_err(msg)
}

fn vehicle_is_numerical(v: &vehicle_models::VehicleError) -> bool {
    use vehicle_models::VehicleError as E;
    match v {
        E::Unstable { .. } => true,
        E::Lti(l) => is_numerical_lti(l),
        E::Structure(h) => is_numerical_h2(h),
        _ => false,
    }
}

/// Whether an `lti-core` error is a numerical failure (not bad input).
pub(crate) fn is_numerical_lti(e: &lti_core::LtiError) -> bool {
    use lti_core::LtiError as E;
    !matches!(
        e,
        E::NotSquare { .. }
            | E::DimensionMismatch { .. }
            | E::NonFinite { .. }
            | E::Empty { .. }
            | E::NotPositiveDefinite { .. }
            | E::NotSymmetric { .. }
            | E::InvalidArgument { .. }
    )
}

/// Whether a `structured-h2` error is a numerical failure (not bad input).
pub(crate) fn is_numerical_h2(e: &structured_h2::H2Error) -> bool {
    use structured_h2::H2Error as E;
    match e {
        E::Lti(inner) => is_numerical_lti(inner),
        E::NotStabilizing { .. } | E::InfiniteStartCost | E::NoStabilizingStart { .. } => true,
        _ => false,
    }
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("H2Error", m.py().get_type::<H2Error>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    lti::register(m)?;
    h2::register(m)?;
    vehicles::register(m)?;
    Ok(())
}
