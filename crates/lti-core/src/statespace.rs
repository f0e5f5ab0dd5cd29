//! Continuous-time state-space systems `ẋ = A x + B u, y = C x + D u`.

use crate::check;
use crate::error::Result;
use crate::schur::RealSchur;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// A continuous-time LTI system `ẋ = A x + B u`, `y = C x + D u`.
///
/// The fields are private so that every `StateSpace` has consistent dimensions and finite
/// entries; build one with [`StateSpace::new`] and read it with the accessors.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// Builds a system, checking that `A` is `n x n`, `B` is `n x m`, `C` is `p x n`,
    /// `D` is `p x m` and that every entry is finite. A static gain (`n = 0`) is allowed.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self> {
        let n = check::square("A", &a)?;
        let m = b.ncols();
        let p = c.nrows();
        check::shape("B", &b, n, m)?;
        check::shape("C", &c, p, n)?;
        check::shape("D", &d, p, m)?;
        check::finite("A", &a)?;
        check::finite("B", &b)?;
        check::finite("C", &c)?;
        check::finite("D", &d)?;
        Ok(Self { a, b, c, d })
    }

    /// Builds a strictly proper system (`D = 0`).
    pub fn strictly_proper(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>) -> Result<Self> {
        let d = DMatrix::zeros(c.nrows(), b.ncols());
        Self::new(a, b, c, d)
    }

    /// A static gain `y = D u` with no states.
    pub fn gain(d: DMatrix<f64>) -> Result<Self> {
        let (p, m) = d.shape();
        Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
        )
    }

    /// State matrix `A` (`n x n`).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// Input matrix `B` (`n x m`).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// Output matrix `C` (`p x n`).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// Feedthrough `D` (`p x m`).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// Number of states `n`.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs `m`.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs `p`.
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }
    /// The four matrices `(A, B, C, D)`.
    pub fn into_parts(self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        (self.a, self.b, self.c, self.d)
    }
    /// Eigenvalues of `A` (the poles of the system), via [`RealSchur`]. Empty for a static gain.
    pub fn eigenvalues(&self) -> Result<Vec<Complex64>> {
        if self.n_states() == 0 {
            return Ok(Vec::new());
        }
        Ok(RealSchur::new(&self.a)?.eigenvalues())
    }

    /// Largest real part of the eigenvalues of `A` (`-inf` for a static gain).
    pub fn spectral_abscissa(&self) -> Result<f64> {
        Ok(self
            .eigenvalues()?
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max))
    }

    /// `true` when `A` is Hurwitz (every eigenvalue has a negative real part). A static gain
    /// is stable. Errors only when the eigenvalue computation fails.
    pub fn is_stable(&self) -> Result<bool> {
        Ok(self.spectral_abscissa()? < 0.0)
    }
}
