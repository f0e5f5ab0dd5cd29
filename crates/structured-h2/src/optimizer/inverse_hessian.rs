//! The BFGS inverse-Hessian approximation `H ≈ (∇²J)⁻¹` in the scaled variables `ξ` of
//! [`super::bfgs`], with its resets to steepest descent, the Shanno–Phua scaling of the first
//! update (Nocedal & Wright eq. 6.20) and the curvature safeguard.

use super::line_search::dot;
use nalgebra::DMatrix;

/// `H` in scaled variables, whether it is the identity (steepest descent), and whether the
/// next accepted update is the first one since a reset (then `H₀ = I` is first scaled by
/// `yᵀs / yᵀy`).
pub(super) struct InverseHessian {
    h: DMatrix<f64>,
    is_identity: bool,
    first_update: bool,
    /// `H y` of the current update.
    hy: Vec<f64>,
}

impl InverseHessian {
    /// The identity (steepest descent), first update pending.
    pub(super) fn identity(n: usize) -> Self {
        Self {
            h: DMatrix::identity(n, n),
            is_identity: true,
            first_update: true,
            hy: vec![0.0; n],
        }
    }

    /// A warm start given in the units of `θ`: `H_ξ = S⁻¹ H_θ S⁻¹`, `S = diag(scales)`.
    pub(super) fn from_theta_units(h0: &DMatrix<f64>, scales: &[f64]) -> Self {
        let n = scales.len();
        let mut h = Self::identity(n);
        for i in 0..n {
            for j in 0..n {
                h.h[(i, j)] = h0[(i, j)] / (scales[i] * scales[j]);
            }
        }
        h.is_identity = false;
        h.first_update = false;
        h
    }

    /// `true` while `H = I` (the last direction was steepest descent).
    pub(super) fn is_identity(&self) -> bool {
        self.is_identity
    }

    /// Back to steepest descent; the next update is scaled again.
    pub(super) fn reset(&mut self) {
        self.h.fill_with_identity();
        self.is_identity = true;
        self.first_update = true;
    }

    /// The search direction `p = −H g`.
    pub(super) fn direction(&self, g: &[f64], p: &mut [f64]) {
        let n = g.len();
        for i in 0..n {
            p[i] = -(0..n).map(|j| self.h[(i, j)] * g[j]).sum::<f64>();
        }
    }

    /// The BFGS update with the step `s` and the gradient change `y`, skipped (returns
    /// `false`) when the curvature `yᵀs ≤ 1e-10 ‖s‖ ‖y‖` or is not finite.
    pub(super) fn update(&mut self, s: &[f64], y: &[f64]) -> bool {
        let n = s.len();
        let ys = dot(y, s);
        let (sn, yn) = (dot(s, s).sqrt(), dot(y, y).sqrt());
        if !(ys > 1e-10 * sn * yn && ys.is_finite()) {
            return false;
        }
        if self.first_update {
            // Nocedal & Wright (6.20): scale H0 = I by yᵀs / yᵀy before the first update.
            let gamma = ys / dot(y, y);
            self.h.fill_with_identity();
            self.h *= gamma;
            self.first_update = false;
        }
        let rho = 1.0 / ys;
        for i in 0..n {
            self.hy[i] = (0..n).map(|j| self.h[(i, j)] * y[j]).sum();
        }
        let hy = &self.hy;
        let yhy = dot(y, hy);
        let c = rho * rho * yhy + rho;
        for i in 0..n {
            for j in 0..n {
                self.h[(i, j)] += c * s[i] * s[j] - rho * (hy[i] * s[j] + s[i] * hy[j]);
            }
        }
        self.is_identity = false;
        true
    }

    /// `H` in the units of `θ`: `S H_ξ S`.
    pub(super) fn into_theta_units(mut self, scales: &[f64]) -> DMatrix<f64> {
        let n = scales.len();
        for i in 0..n {
            for j in 0..n {
                self.h[(i, j)] *= scales[i] * scales[j];
            }
        }
        self.h
    }
}
