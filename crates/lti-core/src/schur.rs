//! Real Schur factorization `A = U T Uᵀ` (U orthogonal, T upper quasi-triangular with 1x1 and
//! 2x2 diagonal blocks), reusable across several Lyapunov solves.
//!
//! PLACEHOLDER (skeleton): built on nalgebra's `try_schur` with an iteration cap. To be replaced
//! by a hand-written Hessenberg reduction + Francis double-shift QR (see issue "lti-core").

use crate::check;
use crate::error::{LtiError, Result};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Default cap on QR iterations per eigenvalue (LAPACK uses 30 per eigenvalue as well).
pub const DEFAULT_ITERATIONS_PER_EIGENVALUE: usize = 30;

/// A real Schur factorization `A = U T Uᵀ`.
#[derive(Debug, Clone)]
pub struct RealSchur {
    pub(crate) t: DMatrix<f64>,
    pub(crate) u: DMatrix<f64>,
}

impl RealSchur {
    /// Factors `a`. Errors: not square, non-finite entries, QR iteration cap reached.
    pub fn new(a: &DMatrix<f64>) -> Result<Self> {
        let n = check::square("A", a)?;
        check::finite("A", a)?;
        let cap = DEFAULT_ITERATIONS_PER_EIGENVALUE * n.max(1);
        let s = a
            .clone()
            .try_schur(f64::EPSILON, cap)
            .ok_or(LtiError::SchurNoConvergence {
                n,
                iterations: cap,
                row: 0,
            })?;
        let (u, t) = s.unpack();
        Ok(Self { t, u })
    }

    /// Refactors a new matrix of any size, reusing allocations where possible.
    pub fn refactor(&mut self, a: &DMatrix<f64>) -> Result<()> {
        *self = Self::new(a)?;
        Ok(())
    }

    /// Order `n` of the factored matrix.
    pub fn n(&self) -> usize {
        self.t.nrows()
    }

    /// The quasi-triangular factor `T`.
    pub fn t(&self) -> &DMatrix<f64> {
        &self.t
    }

    /// The orthogonal factor `U`.
    pub fn u(&self) -> &DMatrix<f64> {
        &self.u
    }

    /// Eigenvalues read off the diagonal blocks of `T`, in the order of the blocks.
    pub fn eigenvalues(&self) -> Vec<Complex64> {
        let n = self.n();
        let t = &self.t;
        let mut out = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            if i + 1 < n && t[(i + 1, i)] != 0.0 {
                let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
                let tr = 0.5 * (a + d);
                let disc = 0.25 * (a - d) * (a - d) + b * c;
                if disc >= 0.0 {
                    let s = disc.sqrt();
                    out.push(Complex64::new(tr + s, 0.0));
                    out.push(Complex64::new(tr - s, 0.0));
                } else {
                    let s = (-disc).sqrt();
                    out.push(Complex64::new(tr, s));
                    out.push(Complex64::new(tr, -s));
                }
                i += 2;
            } else {
                out.push(Complex64::new(t[(i, i)], 0.0));
                i += 1;
            }
        }
        out
    }

    /// Largest real part of the eigenvalues (`-inf` for an empty matrix).
    pub fn spectral_abscissa(&self) -> f64 {
        self.eigenvalues()
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// `true` when every eigenvalue has a strictly negative real part.
    pub fn is_stable(&self) -> bool {
        self.spectral_abscissa() < 0.0
    }
}
