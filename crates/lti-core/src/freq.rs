//! Frequency response `H(jω) = C (jω I − A)⁻¹ B + D` and its magnitude helpers.
//!
//! Each frequency costs one dense complex LU of `jω I − A` (order `n`), which is cheap for the
//! sizes this crate targets (`n` up to a few hundred). The eigenvalues of `A` are computed once
//! per call so that a frequency that hits an eigenvalue is reported by name instead of
//! producing huge or non-finite entries.

use crate::error::{LtiError, Result};
use crate::schur::RealSchur;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Relative tolerance (in units of `ε ‖A‖_F`) below which `s` counts as an eigenvalue of `A`.
const SINGULAR_FACTOR: f64 = 1e3;

/// Precomputed data to evaluate one system's transfer function at many points.
pub(crate) struct TransferEvaluator<'a> {
    sys: &'a StateSpace,
    eigs: Vec<Complex64>,
    tol: f64,
}

impl<'a> TransferEvaluator<'a> {
    pub(crate) fn new(sys: &'a StateSpace) -> Result<Self> {
        let (eigs, tol) = if sys.n_states() == 0 {
            (Vec::new(), 0.0)
        } else {
            let schur = RealSchur::new(sys.a())?;
            let tol = SINGULAR_FACTOR * f64::EPSILON * sys.a().norm();
            (schur.eigenvalues(), tol)
        };
        Ok(Self { sys, eigs, tol })
    }

    fn nearest_eigenvalue(&self, s: Complex64) -> Option<(Complex64, f64)> {
        self.eigs
            .iter()
            .map(|&l| (l, (s - l).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    }

    pub(crate) fn eval(&self, s: Complex64) -> Result<DMatrix<Complex64>> {
        let sys = self.sys;
        let n = sys.n_states();
        let d = sys.d().map(|v| Complex64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        let singular = |(eigenvalue, distance): (Complex64, f64)| LtiError::SingularFrequency {
            s,
            eigenvalue,
            distance,
        };
        if let Some((l, dist)) = self.nearest_eigenvalue(s) {
            if dist <= self.tol {
                return Err(singular((l, dist)));
            }
        }
        let mut m = sys.a().map(|v| Complex64::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += s;
        }
        let b = sys.b().map(|v| Complex64::new(v, 0.0));
        let x = m.lu().solve(&b);
        let x = match x {
            Some(x) if x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => x,
            _ => {
                let near = self
                    .nearest_eigenvalue(s)
                    .unwrap_or((Complex64::new(f64::NAN, f64::NAN), f64::NAN));
                return Err(singular(near));
            }
        };
        let c = sys.c().map(|v| Complex64::new(v, 0.0));
        let h = c * x + d;
        // Entries near f64::MAX can overflow in C x (∞ − ∞ = NaN): an error, never Ok(NaN).
        if let Some(k) = h
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(LtiError::NonFinite {
                what: "H(jω) (overflow in C (jωI − A)⁻¹ B + D)",
                row: k % h.nrows(),
                col: k / h.nrows(),
                value: h[k].re,
            });
        }
        Ok(h)
    }
}

/// The frequency response `H(jω) = C (jω I − A)⁻¹ B + D` at each `ω` in `omegas` (rad/s),
/// one `p x m` complex matrix per frequency.
///
/// Errors: a non-finite `ω` ([`LtiError::InvalidArgument`] naming its index), `jω`
/// numerically an eigenvalue of `A` ([`LtiError::SingularFrequency`] naming `ω` and the
/// eigenvalue), or a failed eigenvalue computation. An empty `omegas` gives an empty vector.
///
/// ```
/// use lti_core::{freqresp, StateSpace};
/// use nalgebra::dmatrix;
/// // 1/(s + 1) at ω = 1: 1/(1 + j) = (1 - j)/2
/// let g = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0])?;
/// let h = freqresp(&g, &[1.0])?;
/// assert!((h[0][(0, 0)].re - 0.5).abs() < 1e-15 && (h[0][(0, 0)].im + 0.5).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn freqresp(sys: &StateSpace, omegas: &[f64]) -> Result<Vec<DMatrix<Complex64>>> {
    check_omegas(omegas)?;
    let ev = TransferEvaluator::new(sys)?;
    omegas
        .iter()
        .map(|&w| ev.eval(Complex64::new(0.0, w)))
        .collect()
}

/// Singular values of `H(jω)` at each `ω`, largest first (the "sigma plot").
///
/// Same errors as [`freqresp`].
pub fn sigma(sys: &StateSpace, omegas: &[f64]) -> Result<Vec<Vec<f64>>> {
    Ok(freqresp(sys, omegas)?.iter().map(singular_values).collect())
}

/// Singular values of a complex matrix, largest first (empty for an empty matrix).
pub fn singular_values(h: &DMatrix<Complex64>) -> Vec<f64> {
    if h.is_empty() {
        return Vec::new();
    }
    let mut sv: Vec<f64> = h
        .clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    sv
}

/// Largest singular value `σ̄(H)` (the induced 2-norm; `0` for an empty matrix).
pub fn max_singular_value(h: &DMatrix<Complex64>) -> f64 {
    singular_values(h).first().copied().unwrap_or(0.0)
}

/// Magnitude `|H[out, inp]|` of one channel (output `out`, input `inp`, both zero-based).
///
/// Errors with [`LtiError::InvalidArgument`] when an index is out of range.
pub fn magnitude(h: &DMatrix<Complex64>, out: usize, inp: usize) -> Result<f64> {
    if out >= h.nrows() {
        return Err(LtiError::InvalidArgument {
            what: "out",
            reason: format!("output index {out} out of range for {} outputs", h.nrows()),
        });
    }
    if inp >= h.ncols() {
        return Err(LtiError::InvalidArgument {
            what: "inp",
            reason: format!("input index {inp} out of range for {} inputs", h.ncols()),
        });
    }
    Ok(h[(out, inp)].norm())
}

/// `n` logarithmically spaced points from `10^lo` to `10^hi` (inclusive), like NumPy's
/// `logspace`. `n = 1` gives `[10^lo]`; `n = 0` gives an empty vector.
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![10f64.powf(lo)],
        _ => (0..n)
            .map(|k| 10f64.powf(lo + (hi - lo) * k as f64 / (n - 1) as f64))
            .collect(),
    }
}

fn check_omegas(omegas: &[f64]) -> Result<()> {
    if let Some((i, w)) = omegas.iter().enumerate().find(|(_, w)| !w.is_finite()) {
        return Err(LtiError::InvalidArgument {
            what: "omegas",
            reason: format!("omegas[{i}] = {w} is not finite"),
        });
    }
    Ok(())
}
