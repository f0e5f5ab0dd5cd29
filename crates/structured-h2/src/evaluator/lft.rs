//! The algebraic loop of a plant with a direct measurement feedthrough `D22 ≠ 0`.
//!
//! With `y = C2 x + D21 w + D22 u` the loop `u = F y` solves to `u = Φ (C2 x + D21 w)` with the
//! effective gain `Φ = (I − F D22)⁻¹ F`; the loop is well posed where `I − F D22` is
//! invertible (for a mechanical network whose inerters are feedback on relative accelerations,
//! exactly where the total mass matrix is nonsingular). Everything after it (eq. 16, the
//! Lyapunov equations, eq. 25) is the `D22 = 0` machinery applied to `Φ`, and the gradient
//! follows from `dΦ = P dF Q` with `P = (I − F D22)⁻¹`, `Q = (I − D22 F)⁻¹ = I + D22 Φ`:
//! `∂J/∂F = Pᵀ (∂J/∂Φ) Qᵀ`. The `m x m` and `p x p` work is small beside the `n x n`
//! Lyapunov solves; the `D22 = 0` path never enters this module.

use lti_core::kernels::{gemm_into, gemm_nt_into, gemm_tn_into};
use nalgebra::DMatrix;

/// `I − F D22` counts as singular (the loop as ill posed) when its 1-norm condition number
/// exceeds `1 / (ILL_POSED_MARGIN ε)`: beyond it `Φ` has no correct digits to speak of.
pub const ILL_POSED_MARGIN: f64 = 1e3;

/// Workspaces of the algebraic loop (all sized once in `Evaluator::new`).
#[derive(Debug, Clone)]
pub(super) struct AlgebraicLoop {
    /// The structure's gain `F(θ)` (`m x p`).
    pub(super) f: DMatrix<f64>,
    /// `P = (I − F D22)⁻¹` (`m x m`).
    p: DMatrix<f64>,
    /// `Q = I + D22 Φ = (I − D22 F)⁻¹` (`p x p`).
    q: DMatrix<f64>,
    /// `I − F D22`.
    imfd: DMatrix<f64>,
    /// `Pᵀ G` in the pullback (`m x p`).
    tmp: DMatrix<f64>,
    /// `I − F D22` was singular at the last `close`.
    pub(super) ill_posed: bool,
}

fn norm1(m: &DMatrix<f64>) -> f64 {
    (0..m.ncols())
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

impl AlgebraicLoop {
    pub(super) fn new(d22: &DMatrix<f64>) -> Self {
        let (p, m) = d22.shape();
        Self {
            f: DMatrix::zeros(m, p),
            p: DMatrix::zeros(m, m),
            q: DMatrix::zeros(p, p),
            imfd: DMatrix::zeros(m, m),
            tmp: DMatrix::zeros(m, p),
            ill_posed: false,
        }
    }

    /// Forms `Φ = (I − F D22)⁻¹ F` from `self.f` into `phi`; `false` (and `ill_posed`) when
    /// `I − F D22` is singular to working precision.
    pub(super) fn close(&mut self, d22: &DMatrix<f64>, phi: &mut DMatrix<f64>) -> bool {
        self.imfd.fill_with_identity();
        if gemm_into(&mut self.imfd, -1.0, &self.f, d22, 1.0).is_err() {
            self.ill_posed = true;
            return false;
        }
        let inverse = if self.imfd.iter().all(|v| v.is_finite()) {
            self.imfd.clone().lu().try_inverse()
        } else {
            None
        };
        let posed = match inverse {
            Some(inv) => {
                let cond = norm1(&self.imfd) * norm1(&inv);
                self.p.copy_from(&inv);
                cond.is_finite() && cond * ILL_POSED_MARGIN * f64::EPSILON < 1.0
            }
            None => false,
        };
        self.ill_posed = !posed;
        if self.ill_posed {
            return false;
        }
        let ok = gemm_into(phi, 1.0, &self.p, &self.f, 0.0).is_ok() && {
            self.q.fill_with_identity();
            gemm_into(&mut self.q, 1.0, d22, phi, 1.0).is_ok()
        };
        self.ill_posed = !ok;
        ok
    }

    /// `G ← Pᵀ G Qᵀ`: `∂J/∂Φ` into `∂J/∂F`.
    pub(super) fn pull_back(&mut self, g: &mut DMatrix<f64>) {
        // Shapes are fixed at construction, so the kernels cannot fail.
        let _ = gemm_tn_into(&mut self.tmp, 1.0, &self.p, g, 0.0);
        let _ = gemm_nt_into(g, 1.0, &self.tmp, &self.q, 0.0);
    }
}
