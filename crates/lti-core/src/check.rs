//! Input validation helpers shared by the crate's entry points (and usable by downstream crates).

use crate::error::{LtiError, Result};
use nalgebra::DMatrix;

/// Fails with [`LtiError::NonFinite`] naming `what` and the first non-finite entry.
pub fn finite(what: &'static str, m: &DMatrix<f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(LtiError::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// Fails with [`LtiError::NotSquare`] unless `m` is square.
pub fn square(what: &'static str, m: &DMatrix<f64>) -> Result<usize> {
    if m.nrows() != m.ncols() {
        return Err(LtiError::NotSquare {
            what,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(m.nrows())
}

/// Fails with [`LtiError::DimensionMismatch`] unless `m` is `rows x cols`.
pub fn shape(what: &'static str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LtiError::DimensionMismatch {
            what,
            expected: format!("{rows}x{cols}"),
            got: format!("{}x{}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}
