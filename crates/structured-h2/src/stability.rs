//! The one stability rule of the workspace.
//!
//! A closed loop `Ac = A + B2 F C2` counts as stable when its spectral abscissa
//! `α = max Re λ(Ac)` is below `−NUMERICAL_MARGIN · n · ε · ‖Ac‖_F` ([`Stability::is_stable`]).
//! The optimizer's cost (`J = +∞` otherwise), the start checks and the start search of
//! [`crate::optimize`], the reports of `vehicle-models` and the CLI's frequency responses and
//! simulations all decide stability through this rule, so that a design near the boundary is
//! treated the same everywhere. `‖Ac‖_F` is that of the closed loop the evaluator factors: in the
//! balanced coordinates when the plant needed balancing ([`crate::Balancing`]), so that a state
//! scaling of the plant does not move the threshold.
//!
//! Why a margin: the Lyapunov operator's separation is at most `2|α|`, so the relative error of
//! the Gramian `L` (eq. 27) and of `J` grows like `ε ‖Ac‖ / |α|`. Measured on the half car at
//! 10 m/s, whose optimum drives the rear spring to zero (an eigenvalue `α ∝ kr → 0` whose mode
//! is nearly uncontrollable), `J` is noisy at 5e-6 relative at `α / ‖Ac‖_F = 9e-15` and at 1e-8
//! at 1e-11, and BFGS on that noise returned a cost 3e-5 *below* the true infimum. With the
//! margin (≈ 6e-12 `‖Ac‖_F` for `n = 28`) such points are infeasible and reported costs stay
//! accurate to ~1e-8. An undamped oscillator that rounding puts at `α = −1e-17` is unstable by
//! the rule, as it should be.

use crate::Result;

/// Relative stability margin: a closed loop whose spectral abscissa is above
/// `−NUMERICAL_MARGIN · n · ε · ‖Ac‖_F` is not stable (module docs). `1e3` keeps the relative
/// error of `J` near such points below ~1e-8 (measured) while excluding only loops stable by
/// less than `2.2e-13 · n · ‖Ac‖_F` (`6e-12 ‖Ac‖_F` for the 28-state full car).
pub const NUMERICAL_MARGIN: f64 = 1e3;

/// Spectral abscissa of a closed loop and the margin it must stay below (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stability {
    /// `α = max Re λ(Ac)`, 1/s (`+∞` when `Ac` overflowed).
    pub abscissa: f64,
    /// The margin `NUMERICAL_MARGIN · n · ε · ‖Ac‖_F` (1/s).
    pub margin: f64,
}

impl Stability {
    /// The margin of an `n`-state closed loop with Frobenius norm `ac_frobenius`.
    pub fn margin_for(n: usize, ac_frobenius: f64) -> f64 {
        NUMERICAL_MARGIN * n as f64 * f64::EPSILON * ac_frobenius
    }

    /// The stability of a loop with spectral abscissa `abscissa`, `n` states and
    /// `‖Ac‖_F = ac_frobenius`.
    pub fn new(abscissa: f64, n: usize, ac_frobenius: f64) -> Self {
        Self {
            abscissa,
            margin: Self::margin_for(n, ac_frobenius),
        }
    }

    /// A loop whose matrices overflowed (a gain far outside any meaningful range).
    pub fn overflowed() -> Self {
        Self {
            abscissa: f64::INFINITY,
            margin: 0.0,
        }
    }

    /// The rule: `α < −margin` (`false` for NaN).
    pub fn is_stable(&self) -> bool {
        self.abscissa < -self.margin
    }

    /// How far the loop is from the boundary, `α + margin` (negative when stable). The
    /// least stable of several loops is the one where this is largest.
    pub fn excess(&self) -> f64 {
        self.abscissa + self.margin
    }
}

/// What the start search ([`crate::find_stabilizing_start`]) and the driver's start check need:
/// the stability of the closed loop at `θ`. Implemented by [`crate::Evaluator`] (one plant) and
/// [`crate::MultiModel`] (the least stable of its models with a positive weight).
pub trait ClosedLoopStability {
    /// The spectral abscissa of `Ac(θ)` and its margin.
    fn stability(&mut self, theta: &[f64]) -> Result<Stability>;
}
