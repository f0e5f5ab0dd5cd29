//! State scaling of an [`Evaluator`](crate::Evaluator)'s plant (see the module docs of
//! [`crate::evaluator`], "Badly scaled plants"): the [`Balancing`] policy, the balancing
//! similarity it applies, and the [`Conditioning`] estimates of a reported cost.

use crate::Result;
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;

/// Whether an [`Evaluator`](crate::Evaluator) works in balanced state coordinates (decided once
/// per plant, when it is built; nothing is added per evaluation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Balancing {
    /// Balance when the plant needs it (the default): when the power-of-two balancing of the
    /// closed-loop pattern `|A| + |B2| 𝟙 |C2|` (`𝟙` the all-ones gain) reduces its Frobenius
    /// norm by more than [`BALANCING_THRESHOLD`]. The paper's vehicles are below it, so they
    /// are evaluated in their own coordinates, bit for bit as without balancing.
    #[default]
    Auto,
    /// Always apply the balancing similarity (a no-op when it is the identity).
    Always,
    /// Never: the plant's own coordinates (for comparisons).
    Never,
}

/// [`Balancing::Auto`] balances a plant when balancing reduces `‖|A| + |B2| 𝟙 |C2|‖_F` by more
/// than this factor (2⁹). Measured on random 12- and 28-state plants rescaled by
/// `T = diag(logspace(−s, s, n))` and evaluated unbalanced (`tests/it/scaling.rs`,
/// `scaling_range_report`): norm ratio 5e1..1.7e2 (s = 1.5) gives `J` errors up to 1.2e-12,
/// 3.9e2..1.4e3 (s = 2) up to 1.1e-10, 2e6..1.2e7 (s = 4) up to 1.2e-2; balanced, every span
/// up to 1e±12 is within 4e-14. The preset vehicles are at 46..300 (5-40 m/s, Padé 1-8,
/// `vehicle-models/tests/it/plant.rs::vehicle_plants_are_not_rebalanced`) and agree with the
/// balanced H2 norm to 2.6e-13 in their own coordinates, so they stay unbalanced.
pub const BALANCING_THRESHOLD: f64 = 512.0;

/// The state scaling an [`Evaluator`](crate::Evaluator) applied to its plant (see [`Balancing`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateScaling {
    /// `true` when the evaluator works in the balanced coordinates `x = D x_b`.
    pub applied: bool,
    /// `max dᵢ / min dᵢ` of the balancing `D` (a power of two; 1 when not applied).
    pub span: f64,
    /// `‖M‖_F / ‖D⁻¹ M D‖_F` for `M = |A| + |B2| 𝟙 |C2|`: how much balancing reduces the
    /// pattern's norm (1 for a balanced plant), whether applied or not.
    pub imbalance: f64,
}

/// How far a reported cost can be trusted (see
/// [`H2Report::conditioning`](crate::H2Report::conditioning)): the state scaling
/// of the evaluator and two cheap estimates at the reported `θ`.
///
/// The relative error of `J` grows with the imbalance of the factored closed loop (measured: a
/// closed loop `‖Ac‖_F / ‖D⁻¹ Ac D‖_F ≈ 1e8` times too large gave 3e-4) and with the
/// conditioning of the Lyapunov equation `Ac L + L Acᵀ + Bc Bcᵀ = 0` (near the stability
/// boundary). Neither is a bound; [`Conditioning::relative_error_estimate`] combines them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// The state scaling of the evaluator
    /// ([`Evaluator::state_scaling`](crate::Evaluator::state_scaling)).
    pub scaling: StateScaling,
    /// `‖Ac‖_F / ‖D⁻¹ Ac D‖_F` of the closed loop at `θ` in the evaluator's coordinates, `D` its
    /// own balancing: ≈ 1 when those coordinates suit this gain, large when they do not.
    pub closed_loop_imbalance: f64,
    /// `2 ‖Ac‖_F ‖L‖_F / ‖Bc Bcᵀ‖_F` (a lower bound of the Lyapunov operator's condition
    /// number in the evaluator's coordinates; `+∞` for an unstable loop).
    pub lyapunov_condition: f64,
    /// `n ε · lyapunov_condition · closed_loop_imbalance`: an order-of-magnitude estimate of the
    /// relative error of `J` (not a bound; `+∞` for an unstable loop).
    pub relative_error_estimate: f64,
}

impl Conditioning {
    /// Estimates above this ([`Conditioning::is_reliable`] is `false`) are reported as "accuracy
    /// not guaranteed" by the CLI: `1e-4`, the tables' 4-5 significant digits. The estimate is
    /// pessimistic (measured 11-1300 times the actual error on rescaled plants); the paper's
    /// full car at 30 m/s reads 2.2e-5 while its Table 3 values reproduce to the printed digits,
    /// so a tighter threshold would flag the reference problem itself.
    pub const RELIABLE_ESTIMATE: f64 = 1e-4;

    /// `true` when the estimated relative error of `J` is at most
    /// [`Conditioning::RELIABLE_ESTIMATE`].
    pub fn is_reliable(&self) -> bool {
        self.relative_error_estimate <= Self::RELIABLE_ESTIMATE
    }
}

/// `‖m‖_F / ‖D⁻¹ m D‖_F` for the balancing `D` of `m` (1 for a zero matrix).
pub(super) fn imbalance_of(m: &DMatrix<f64>, d: &[f64]) -> f64 {
    let n = m.nrows();
    let bal = DMatrix::from_fn(n, n, |i, j| m[(i, j)] * d[j] / d[i]);
    let (a, b) = (m.norm(), bal.norm());
    if b > 0.0 && a.is_finite() {
        a / b
    } else {
        1.0
    }
}

/// The balancing of `plant` by the [`Balancing`] policy: `Some(d)` when it is applied.
pub(super) fn plant_balancing(
    plant: &GeneralizedPlant,
    policy: Balancing,
) -> Result<(Option<Vec<f64>>, StateScaling)> {
    let none = StateScaling {
        applied: false,
        span: 1.0,
        imbalance: 1.0,
    };
    if policy == Balancing::Never {
        return Ok((None, none));
    }
    let abs = |m: &DMatrix<f64>| m.map(f64::abs);
    let mut pattern = abs(&plant.a);
    // |B2| 𝟙 |C2| (𝟙 the all-ones nu x ny gain): the pattern of B2 F C2 for every gain, the
    // outer product of the row sums of |B2| and the column sums of |C2|.
    let rb: Vec<f64> = (0..plant.n_states())
        .map(|i| plant.b2.row(i).iter().map(|v| v.abs()).sum())
        .collect();
    let cc: Vec<f64> = (0..plant.n_states())
        .map(|j| plant.c2.column(j).iter().map(|v| v.abs()).sum())
        .collect();
    for j in 0..plant.n_states() {
        for i in 0..plant.n_states() {
            pattern[(i, j)] += rb[i] * cc[j];
        }
    }
    if !all_finite(&pattern) {
        // |B2| 𝟙 |C2| overflowed: balance the open loop alone.
        pattern = abs(&plant.a);
    }
    let d = lti_core::balancing_diagonal("A", &pattern)?;
    let imbalance = imbalance_of(&pattern, &d);
    let (lo, hi) = d.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    let identity = d.iter().all(|&v| v == 1.0);
    if identity || (policy == Balancing::Auto && imbalance <= BALANCING_THRESHOLD) {
        return Ok((None, StateScaling { imbalance, ..none }));
    }
    Ok((
        Some(d),
        StateScaling {
            applied: true,
            span: hi / lo,
            imbalance,
        },
    ))
}

/// `(D⁻¹AD, D⁻¹B1, D⁻¹B2, C1 D, C2 D)` with the `D` blocks unchanged (exact: powers of two).
pub(super) fn balanced_plant(p: &GeneralizedPlant, d: &[f64]) -> GeneralizedPlant {
    let n = p.n_states();
    let rows = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] / d[i]);
    let cols = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * d[j]);
    GeneralizedPlant {
        a: DMatrix::from_fn(n, n, |i, j| p.a[(i, j)] * d[j] / d[i]),
        b1: rows(&p.b1),
        b2: rows(&p.b2),
        c1: cols(&p.c1),
        c2: cols(&p.c2),
        ..p.clone()
    }
}

/// `true` when every entry of `m` is finite.
pub(super) fn all_finite(m: &DMatrix<f64>) -> bool {
    lti_core::check::all_finite(m.as_slice())
}
