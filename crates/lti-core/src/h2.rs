//! Gramians and the H2 norm of a [`StateSpace`] (Theorem 1 of Zuo & Nayfeh, eqs. 19-21).

use crate::error::Result;
use crate::schur::RealSchur;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;

/// Controllability Gramian `P`: `A P + P Aᵀ + B Bᵀ = 0` (eq. 20). `A` must be stable.
pub fn controllability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    let schur = stable_schur(sys)?;
    schur.solve_lyapunov(&(sys.b() * sys.b().transpose()))
}

/// Observability Gramian `K`: `Aᵀ K + K A + Cᵀ C = 0` (eq. 21). `A` must be stable.
pub fn observability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    let schur = stable_schur(sys)?;
    schur.solve_lyapunov_adjoint(&(sys.c().transpose() * sys.c()))
}

/// The H2 norm `‖H‖₂ = √trace(C P Cᵀ)` (eq. 19).
///
/// Returns `Ok(f64::INFINITY)` when `A` is not stable or `D ≠ 0` (Theorem 1: the norm is
/// infinite); errors are reserved for numerical breakdown.
pub fn h2_norm(sys: &StateSpace) -> Result<f64> {
    if sys.d().iter().any(|&v| v != 0.0) {
        return Ok(f64::INFINITY);
    }
    if sys.n_states() == 0 {
        return Ok(0.0);
    }
    let schur = RealSchur::new(sys.a())?;
    if !schur.is_stable() {
        return Ok(f64::INFINITY);
    }
    let p = schur.solve_lyapunov(&(sys.b() * sys.b().transpose()))?;
    let j = (sys.c() * p * sys.c().transpose()).trace();
    Ok(j.max(0.0).sqrt())
}

fn stable_schur(sys: &StateSpace) -> Result<RealSchur> {
    let schur = RealSchur::new(sys.a())?;
    if !schur.is_stable() {
        return Err(crate::LtiError::NotStable {
            what: "A",
            abscissa: schur.spectral_abscissa(),
        });
    }
    Ok(schur)
}
