//! Continuous Lyapunov equations `A X + X Aᵀ + Q = 0` and `Aᵀ X + X A + Q = 0` on one real
//! Schur factorization of `A` (Bartels–Stewart).
//!
//! PLACEHOLDER (skeleton): dense Kronecker solve, O(n⁶). To be replaced by Bartels–Stewart on the
//! real Schur form with caller-owned workspaces.

use crate::check;
use crate::error::{LtiError, Result};
use crate::schur::RealSchur;
use nalgebra::DMatrix;

/// Scratch memory for the allocation-free `*_into` solvers. Create once per size and reuse.
#[derive(Debug, Clone, Default)]
pub struct LyapunovWorkspace {
    _buf: Vec<f64>,
}

impl LyapunovWorkspace {
    /// A workspace for equations of order `n`.
    pub fn new(n: usize) -> Self {
        Self {
            _buf: vec![0.0; n * n],
        }
    }
}

impl RealSchur {
    /// Solves `A X + X Aᵀ + Q = 0` for `X` (controllability-Gramian form).
    pub fn solve_lyapunov(&self, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let n = self.n();
        let mut x = DMatrix::zeros(n, n);
        let mut ws = LyapunovWorkspace::new(n);
        self.solve_lyapunov_into(q, &mut x, &mut ws)?;
        Ok(x)
    }

    /// Solves `Aᵀ X + X A + Q = 0` for `X` (observability-Gramian form).
    pub fn solve_lyapunov_adjoint(&self, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let n = self.n();
        let mut x = DMatrix::zeros(n, n);
        let mut ws = LyapunovWorkspace::new(n);
        self.solve_lyapunov_adjoint_into(q, &mut x, &mut ws)?;
        Ok(x)
    }

    /// Allocation-free form of [`RealSchur::solve_lyapunov`]: writes `X` into `x` (`n x n`).
    pub fn solve_lyapunov_into(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        _ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let a = &self.u * &self.t * self.u.transpose();
        kron_solve(&a, q, x)
    }

    /// Allocation-free form of [`RealSchur::solve_lyapunov_adjoint`].
    pub fn solve_lyapunov_adjoint_into(
        &self,
        q: &DMatrix<f64>,
        x: &mut DMatrix<f64>,
        _ws: &mut LyapunovWorkspace,
    ) -> Result<()> {
        let a = &self.u * self.t.transpose() * self.u.transpose();
        kron_solve(&a, q, x)
    }
}

/// Solves `A X + X Aᵀ + Q = 0` (one factorization, one solve). See [`RealSchur`] to reuse the
/// factorization for several right-hand sides or for the adjoint equation.
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    RealSchur::new(a)?.solve_lyapunov(q)
}

fn kron_solve(a: &DMatrix<f64>, q: &DMatrix<f64>, x: &mut DMatrix<f64>) -> Result<()> {
    let n = a.nrows();
    check::shape("Q", q, n, n)?;
    check::finite("Q", q)?;
    check::shape("X", x, n, n)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let big = eye.kronecker(a) + a.kronecker(&eye);
    let rhs = -DMatrix::from_column_slice(n * n, 1, q.as_slice());
    let sol = big.lu().solve(&rhs).ok_or(LtiError::SingularLyapunov {
        lambda_i: "?".into(),
        lambda_j: "?".into(),
        sum: 0.0,
        tol: 0.0,
    })?;
    x.copy_from_slice(sol.as_slice());
    let xt = x.transpose();
    *x += xt;
    *x *= 0.5;
    Ok(())
}
