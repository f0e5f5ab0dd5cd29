//! Frequency response `H(jω) = C (jω I − A)⁻¹ B + D` and its magnitude helpers.
//!
//! [`FrequencyResponse`] prepares a system once: a power-of-two balancing `D⁻¹ A D` (exact),
//! the Householder reduction to upper Hessenberg form `D⁻¹ A D = Q H Qᵀ` (`O(n³)`, once),
//! `QᵀD⁻¹B` and `C D Q` (once), and the eigenvalues of `A` (one real Schur factorization, once)
//! so that a frequency that hits an eigenvalue is reported by name instead of producing huge or
//! non-finite entries. Each frequency then costs one Gaussian elimination with partial pivoting
//! of the Hessenberg matrix `jωI − H` (`O(n²)`: one row below the diagonal per column), a back
//! substitution for the `m` inputs (`O(n² m)`) and the product with `C D Q` (`O(p n m)`),
//! instead of a dense complex LU (`O(n³)`) per frequency.

use crate::error::{LtiError, Result};
use crate::schur::{balancing_diagonal, hessenberg_form, RealSchur};
use crate::statespace::StateSpace;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Relative tolerance (in units of `ε ‖A‖_F`) below which `s` counts as an eigenvalue of `A`.
const SINGULAR_FACTOR: f64 = 1e3;

/// One system prepared for its transfer function `H(s) = C (s I − A)⁻¹ B + D` at many points
/// (module docs): `O(n³)` once in [`FrequencyResponse::new`], then `O(n² m + p n m)` per point
/// in [`FrequencyResponse::at`] / [`FrequencyResponse::eval`].
///
/// ```
/// use lti_core::{freq::FrequencyResponse, StateSpace};
/// use nalgebra::dmatrix;
/// // 1/(s + 1) at ω = 1: 1/(1 + j) = (1 - j)/2
/// let g = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0])?;
/// let fr = FrequencyResponse::new(&g)?;
/// let h = fr.at(1.0)?;
/// assert!((h[(0, 0)].re - 0.5).abs() < 1e-15 && (h[(0, 0)].im + 0.5).abs() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    n: usize,
    m: usize,
    /// `H` (upper Hessenberg), row-major `n x n`.
    h: Vec<f64>,
    /// `Qᵀ D⁻¹ B`, row-major `n x m`.
    qtb: Vec<f64>,
    /// `C D Q` (`p x n`).
    cq: DMatrix<f64>,
    d: DMatrix<f64>,
    eigs: Vec<Complex64>,
    tol: f64,
}

impl FrequencyResponse {
    /// Prepares `sys` (module docs). Errors: a failed eigenvalue computation
    /// ([`LtiError::SchurNoConvergence`]).
    pub fn new(sys: &StateSpace) -> Result<Self> {
        let n = sys.n_states();
        let (m, p) = (sys.n_inputs(), sys.n_outputs());
        if n == 0 {
            return Ok(Self {
                n,
                m,
                h: Vec::new(),
                qtb: Vec::new(),
                cq: DMatrix::zeros(p, 0),
                d: sys.d().clone(),
                eigs: Vec::new(),
                tol: 0.0,
            });
        }
        let a = sys.a();
        let schur = RealSchur::new(a)?;
        let tol = SINGULAR_FACTOR * f64::EPSILON * a.norm();
        // D⁻¹ A D with D a power of two per state (exact), then A = Q H Qᵀ.
        let dg = balancing_diagonal("A", a)?;
        let ab = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * dg[j] / dg[i]);
        let (hm, q) = hessenberg_form(&ab);
        let bb = DMatrix::from_fn(n, m, |i, j| sys.b()[(i, j)] / dg[i]);
        let cb = DMatrix::from_fn(p, n, |i, j| sys.c()[(i, j)] * dg[j]);
        let qtb = q.tr_mul(&bb);
        let cq = cb * &q;
        Ok(Self {
            n,
            m,
            h: (0..n * n).map(|k| hm[(k / n, k % n)]).collect(),
            qtb: (0..n * m).map(|k| qtb[(k / m, k % m)]).collect(),
            cq,
            d: sys.d().clone(),
            eigs: schur.eigenvalues(),
            tol,
        })
    }

    /// Number of states `n`.
    pub fn n_states(&self) -> usize {
        self.n
    }

    fn nearest_eigenvalue(&self, s: Complex64) -> Option<(Complex64, f64)> {
        self.eigs
            .iter()
            .map(|&l| (l, (s - l).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    }

    fn singular(&self, s: Complex64) -> LtiError {
        let (eigenvalue, distance) = self
            .nearest_eigenvalue(s)
            .unwrap_or((Complex64::new(f64::NAN, f64::NAN), f64::NAN));
        LtiError::SingularFrequency {
            s,
            eigenvalue,
            distance,
        }
    }

    /// `H(jω)` at one angular frequency `ω` (rad/s), a `p x m` complex matrix.
    ///
    /// Errors: a non-finite `ω` ([`LtiError::InvalidArgument`]), `jω` numerically an
    /// eigenvalue of `A` ([`LtiError::SingularFrequency`]), an overflow in the product
    /// ([`LtiError::NonFinite`]).
    pub fn at(&self, omega: f64) -> Result<DMatrix<Complex64>> {
        if !omega.is_finite() {
            return Err(LtiError::InvalidArgument {
                what: "omega",
                reason: format!("omega = {omega} is not finite"),
            });
        }
        self.eval(Complex64::new(0.0, omega))
    }

    /// `H(s)` at one complex point `s` (`p x m`). Same errors as [`FrequencyResponse::at`].
    pub fn eval(&self, s: Complex64) -> Result<DMatrix<Complex64>> {
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(LtiError::InvalidArgument {
                what: "s",
                reason: format!("evaluation point {s} is not finite"),
            });
        }
        let (n, m) = (self.n, self.m);
        let d = self.d.map(|v| Complex64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        if let Some((l, dist)) = self.nearest_eigenvalue(s) {
            if dist <= self.tol {
                return Err(LtiError::SingularFrequency {
                    s,
                    eigenvalue: l,
                    distance: dist,
                });
            }
        }
        let x = self.solve(s).ok_or_else(|| self.singular(s))?;
        // H = (C D Q) X + D.
        let p = self.cq.nrows();
        let mut out = d;
        for c in 0..m {
            for r in 0..p {
                let mut acc = out[(r, c)];
                for j in 0..n {
                    acc += x[j * m + c] * self.cq[(r, j)];
                }
                out[(r, c)] = acc;
            }
        }
        // Entries near f64::MAX can overflow in C x (∞ − ∞ = NaN): an error, never Ok(NaN).
        if let Some(k) = out
            .iter()
            .position(|z| !(z.re.is_finite() && z.im.is_finite()))
        {
            return Err(LtiError::NonFinite {
                what: "H(jω) (overflow in C (jωI − A)⁻¹ B + D)",
                row: k % out.nrows(),
                col: k / out.nrows(),
                value: out[k].re,
            });
        }
        Ok(out)
    }

    /// `X = (s I − H)⁻¹ Qᵀ D⁻¹ B` (row-major `n x m`) by Gaussian elimination with partial
    /// pivoting on the Hessenberg structure (one subdiagonal entry per column: a choice
    /// between rows `k` and `k + 1`); `None` for a zero pivot or a non-finite result.
    fn solve(&self, s: Complex64) -> Option<Vec<Complex64>> {
        let (n, m) = (self.n, self.m);
        let mut w: Vec<Complex64> = self.h.iter().map(|&v| Complex64::new(-v, 0.0)).collect();
        for i in 0..n {
            w[i * n + i] += s;
        }
        let mut y: Vec<Complex64> = self.qtb.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        for k in 0..n.saturating_sub(1) {
            // Rows k and k + 1 are the only ones with an entry in column k (Hessenberg).
            if w[(k + 1) * n + k].l1_norm() > w[k * n + k].l1_norm() {
                for j in k..n {
                    w.swap(k * n + j, (k + 1) * n + j);
                }
                for c in 0..m {
                    y.swap(k * m + c, (k + 1) * m + c);
                }
            }
            let piv = w[k * n + k];
            if piv == Complex64::new(0.0, 0.0) {
                return None;
            }
            let l = w[(k + 1) * n + k] / piv;
            if l != Complex64::new(0.0, 0.0) {
                let (top, bottom) = w.split_at_mut((k + 1) * n);
                let (rk, rk1) = (&top[k * n..], &mut bottom[..n]);
                for j in k + 1..n {
                    rk1[j] -= l * rk[j];
                }
                for c in 0..m {
                    let v = y[k * m + c];
                    y[(k + 1) * m + c] -= l * v;
                }
            }
            w[(k + 1) * n + k] = Complex64::new(0.0, 0.0);
        }
        // Back substitution U X = Y, row by row from the bottom.
        for i in (0..n).rev() {
            let piv = w[i * n + i];
            if piv == Complex64::new(0.0, 0.0) {
                return None;
            }
            let (head, tail) = y.split_at_mut((i + 1) * m);
            let yi = &mut head[i * m..];
            for j in i + 1..n {
                let u = w[i * n + j];
                if u == Complex64::new(0.0, 0.0) {
                    continue;
                }
                let yj = &tail[(j - i - 1) * m..(j - i) * m];
                for c in 0..m {
                    yi[c] -= u * yj[c];
                }
            }
            let inv = piv.inv();
            for v in yi.iter_mut() {
                *v *= inv;
            }
        }
        y.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then_some(y)
    }
}

/// Transfer-matrix evaluation of a [`StateSpace`] at single points (through a
/// [`FrequencyResponse`]; for many frequencies use [`freqresp`]).
impl StateSpace {
    /// The transfer matrix `H(s) = C (s I − A)⁻¹ B + D` at one complex point `s` (`p x m`).
    ///
    /// Errors: non-finite `s` ([`LtiError::InvalidArgument`]); `s` numerically an eigenvalue
    /// of `A` ([`LtiError::SingularFrequency`]). For many frequencies use
    /// [`crate::freqresp`], which computes the eigenvalues once.
    pub fn transfer_at(&self, s: Complex64) -> Result<DMatrix<Complex64>> {
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(LtiError::InvalidArgument {
                what: "s",
                reason: format!("evaluation point {s} is not finite"),
            });
        }
        FrequencyResponse::new(self)?.eval(s)
    }

    /// The static (DC) gain `H(0) = D − C A⁻¹ B` (`p x m`).
    ///
    /// Errors with [`LtiError::SingularFrequency`] when `A` is (numerically) singular, i.e.
    /// the system has a pole at `s = 0`.
    pub fn dc_gain(&self) -> Result<DMatrix<f64>> {
        Ok(self.transfer_at(Complex64::new(0.0, 0.0))?.map(|z| z.re))
    }
}

/// The frequency response `H(jω) = C (jω I − A)⁻¹ B + D` at each `ω` in `omegas` (rad/s),
/// one `p x m` complex matrix per frequency, through one [`FrequencyResponse`] (one Hessenberg
/// reduction, one `O(n² m)` Hessenberg solve per frequency).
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
    let fr = FrequencyResponse::new(sys)?;
    omegas.iter().map(|&w| fr.at(w)).collect()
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
