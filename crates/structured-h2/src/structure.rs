//! Gain structures: how a parameter vector `θ` maps to a feedback gain `F(θ)` (`m x p`) and how
//! `∂J/∂F` pulls back to `∂J/∂θ` (chain rule, eqs. 28-31 and 36).

use crate::{H2Error, Result};
use nalgebra::DMatrix;

/// A gain structure `θ ↦ F(θ)`. Implement it to plug any structure into the optimizer.
///
/// `Send + Sync` so that evaluators and objectives built on `&dyn GainStructure` can be moved to
/// worker threads (parallel sweeps).
pub trait GainStructure: Send + Sync {
    /// Number of free parameters `θ`.
    fn n_params(&self) -> usize;
    /// Shape `(m, p)` of `F`: `m` controls, `p` measurements.
    fn shape(&self) -> (usize, usize);
    /// Name of parameter `i` (for reports).
    fn param_name(&self, i: usize) -> String;
    /// Writes `F(θ)` into `f` (already `m x p`). `theta.len() == n_params()` is checked by callers.
    fn gain_into(&self, theta: &[f64], f: &mut DMatrix<f64>);
    /// Writes `∂J/∂θ` into `grad` given `∂J/∂F` (`m x p`).
    fn pullback(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]);

    /// `F(θ)` as a new matrix, checking the length and finiteness of `θ`.
    fn gain(&self, theta: &[f64]) -> Result<DMatrix<f64>> {
        if theta.len() != self.n_params() {
            return Err(H2Error::ParameterCount {
                expected: self.n_params(),
                got: theta.len(),
            });
        }
        if let Some(i) = theta.iter().position(|v| !v.is_finite()) {
            return Err(H2Error::NonFiniteParameter {
                index: i,
                name: self.param_name(i),
                value: theta[i],
            });
        }
        let (m, p) = self.shape();
        let mut f = DMatrix::zeros(m, p);
        self.gain_into(theta, &mut f);
        Ok(f)
    }

    /// Physical parameter values `g_i(θ_i)` (for reports). The default is `θ` itself; structures
    /// with transforms override it.
    fn physical_values(&self, theta: &[f64]) -> Vec<f64> {
        theta.to_vec()
    }

    /// `∂J/∂p_i`, the gradient with respect to the physical values `p = physical_values(θ)`,
    /// given `∂J/∂F` (`m x p`, eq. 25; e.g. from [`crate::Evaluator::gain_gradient`]), written
    /// into `grad`: the gradient in physical units (N/m, N s/m for a suspension), where
    /// [`GainStructure::pullback`] gives it in the optimization variable `θ` (for `p = θ²`,
    /// `∂J/∂θ = 2θ ∂J/∂p`). It is computed from `∂J/∂F` directly, not by dividing by the
    /// transform's derivative, so it is defined also where `g'(θ) = 0` (a `θ²` parameter at
    /// zero, an interval parameter at its bound, a fixed parameter). The default is
    /// [`GainStructure::pullback`], right for structures whose `θ` is the physical value.
    fn physical_gradient(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        self.pullback(theta, dj_df, grad);
    }

    /// `true` when `θ_i = 0` is a stationary point of parameter `i`'s parameterization
    /// (`g_i'(0) = 0`, e.g. `θ²`), so that a start at exactly 0 could never move; the driver
    /// ([`crate::optimize`]) lifts such starts off zero. Default `false`.
    fn zero_is_stationary(&self, i: usize) -> bool {
        let _ = i;
        false
    }

    /// How parameter `i`'s physical value `p_i = g_i(θ_i)` depends on its own `θ_i` (the
    /// [`Transform`] of a separable map; [`GainStructure::physical_values`] must agree with it).
    /// The driver's optimality test ([`crate::kkt`]) reads the parameter's range from it (a
    /// parameter on a bound is optimal only if its physical gradient points out of the range)
    /// and moves a parameter off a bound its map cannot leave. Default [`Transform::Free`]
    /// (`θ` is the physical value and unbounded), right for structures without transforms.
    fn transform(&self, i: usize) -> Transform {
        let _ = i;
        Transform::Free
    }

    /// `θ` from the physical parameter values (the inverse of
    /// [`GainStructure::physical_values`]): `physical_values(theta_from_values(v)) == v` for every
    /// `v` in range. For [`Transform::Square`] the nonnegative root is taken, for
    /// [`Transform::Interval`] the branch with `|α θ| ≤ π/2`.
    ///
    /// Errors: a wrong number of values, a value outside its parameter's range. The default
    /// returns [`H2Error::InvalidStructure`]: a structure without an inverse map does not
    /// support it; [`LinearStructure`], [`FullStaticOutputFeedback`] and the structures of
    /// `vehicle-models` implement it.
    fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        let _ = values;
        Err(H2Error::InvalidStructure(
            "this gain structure does not map physical values back to θ".into(),
        ))
    }
}

/// How an optimization variable `θ_i` maps to the physical parameter value `g_i(θ_i)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transform {
    /// `g(θ) = θ`.
    Free,
    /// `g(θ) = θ²` (nonnegative parameters, section 3.2).
    Square,
    /// `g(θ) = ½(lo+hi) + ½(hi−lo) sin(α θ)` (eq. 36).
    Interval {
        /// Lower bound `r1`.
        lo: f64,
        /// Upper bound `r2`.
        hi: f64,
        /// Scaling coefficient `α`.
        alpha: f64,
    },
    /// `g(θ) = θ`, but held fixed: zero derivative.
    Fixed,
    /// `g(θ) = lo + θ²`: a one-sided bound `g ≥ lo` (e.g. a spring's static-deflection limit
    /// `k ≥ W / s_max`). Like [`Transform::Square`], `θ = 0` (the bound) is stationary: the
    /// optimizer stops there with a zero gradient when the bound is active.
    AtLeast {
        /// Lower bound.
        lo: f64,
    },
}

impl Transform {
    /// `g(θ)`.
    pub fn apply(&self, theta: f64) -> f64 {
        match *self {
            Transform::Free | Transform::Fixed => theta,
            Transform::Square => theta * theta,
            Transform::AtLeast { lo } => lo + theta * theta,
            Transform::Interval { lo, hi, alpha } => {
                0.5 * (lo + hi) + 0.5 * (hi - lo) * (alpha * theta).sin()
            }
        }
    }
    /// The range `[lo, hi]` of the physical values the map reaches (infinite ends where it is
    /// unbounded). [`Transform::Fixed`] has the whole line: it is not free, and the optimality
    /// test skips it.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            Transform::Free | Transform::Fixed => (f64::NEG_INFINITY, f64::INFINITY),
            Transform::Square => (0.0, f64::INFINITY),
            Transform::AtLeast { lo } => (lo, f64::INFINITY),
            Transform::Interval { lo, hi, .. } => (lo, hi),
        }
    }
    /// `g'(θ)`.
    pub fn derivative(&self, theta: f64) -> f64 {
        match *self {
            Transform::Free => 1.0,
            Transform::Fixed => 0.0,
            Transform::Square | Transform::AtLeast { .. } => 2.0 * theta,
            Transform::Interval { lo, hi, alpha } => {
                0.5 * (hi - lo) * alpha * (alpha * theta).cos()
            }
        }
    }
    /// A `θ` with `g(θ) = value` (the principal branch), or an error if `value` is out of range.
    pub fn inverse(&self, value: f64) -> Result<f64> {
        match *self {
            Transform::Free | Transform::Fixed => Ok(value),
            Transform::Square if value >= 0.0 => Ok(value.sqrt()),
            Transform::Square => Err(H2Error::InvalidParameters(format!(
                "value {value} is negative but the parameter is constrained nonnegative"
            ))),
            Transform::AtLeast { lo } if value >= lo => Ok((value - lo).sqrt()),
            Transform::AtLeast { lo } => Err(H2Error::InvalidParameters(format!(
                "value {value} is below the lower bound {lo}"
            ))),
            Transform::Interval { lo, hi, alpha } if value >= lo && value <= hi && hi > lo => {
                let s = (2.0 * value - (lo + hi)) / (hi - lo);
                Ok(s.clamp(-1.0, 1.0).asin() / alpha)
            }
            Transform::Interval { lo, hi, .. } => Err(H2Error::InvalidParameters(format!(
                "value {value} is outside the interval [{lo}, {hi}]"
            ))),
        }
    }
}

/// One named parameter of a [`LinearStructure`]: its transform and the entries of `F` it drives.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name (e.g. `"kf"`).
    pub name: String,
    /// Map from `θ_i` to the physical value.
    pub transform: Transform,
    /// `(row, col, coefficient)`: `F[row, col] += coefficient · g(θ_i)`.
    pub entries: Vec<(usize, usize, f64)>,
}

/// `F(θ) = F0 + Σ_i g_i(θ_i) E_i` with sparse patterns `E_i`: decentralized, block-diagonal,
/// tied (left = right, eq. 8) and sign-coupled gains.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearStructure {
    m: usize,
    p: usize,
    offset: DMatrix<f64>,
    params: Vec<Parameter>,
}

impl LinearStructure {
    /// An empty structure for `m x p` gains.
    pub fn new(m: usize, p: usize) -> Self {
        Self {
            m,
            p,
            offset: DMatrix::zeros(m, p),
            params: Vec::new(),
        }
    }

    /// Sets the constant part `F0`.
    pub fn with_offset(mut self, f0: DMatrix<f64>) -> Result<Self> {
        if f0.shape() != (self.m, self.p) {
            return Err(H2Error::InvalidStructure(format!(
                "offset F0 is {}x{}, expected {}x{}",
                f0.nrows(),
                f0.ncols(),
                self.m,
                self.p
            )));
        }
        self.offset = f0;
        Ok(self)
    }

    /// Adds a parameter; returns its index. Entries must lie inside `m x p`; the name must be new
    /// (an error names both parameters otherwise).
    pub fn add(
        &mut self,
        name: impl Into<String>,
        transform: Transform,
        entries: Vec<(usize, usize, f64)>,
    ) -> Result<usize> {
        let name = name.into();
        if let Some(first) = self.params.iter().position(|p| p.name == name) {
            // Reports, JSON maps and start values are keyed by name: a second parameter of the
            // same name would silently hide the first.
            return Err(H2Error::InvalidStructure(format!(
                "parameter {} `{name}` has the name of parameter {first}: names must be unique",
                self.params.len()
            )));
        }
        if let Transform::Interval { lo, hi, alpha } = transform {
            if !(lo.is_finite() && hi.is_finite() && lo < hi && alpha.is_finite() && alpha != 0.0) {
                return Err(H2Error::InvalidStructure(format!(
                    "parameter `{name}`: interval transform needs finite lo < hi and a finite \
                     nonzero alpha, got lo = {lo}, hi = {hi}, alpha = {alpha}"
                )));
            }
        }
        if let Transform::AtLeast { lo } = transform {
            if !lo.is_finite() {
                return Err(H2Error::InvalidStructure(format!(
                    "parameter `{name}`: lower bound {lo} is not finite"
                )));
            }
        }
        if entries.is_empty() {
            return Err(H2Error::InvalidStructure(format!(
                "parameter `{name}` drives no entry of F"
            )));
        }
        for &(r, c, coef) in &entries {
            if r >= self.m || c >= self.p || !coef.is_finite() {
                return Err(H2Error::InvalidStructure(format!(
                    "parameter `{name}`: entry ({r}, {c}, {coef}) is outside the {}x{} gain or not finite",
                    self.m, self.p
                )));
            }
        }
        self.params.push(Parameter {
            name,
            transform,
            entries,
        });
        Ok(self.params.len() - 1)
    }

    /// A decentralized structure: one free parameter per listed entry `(row, col)` of the
    /// `m x p` gain, named `"F[row,col]"`, all with `transform`.
    pub fn decentralized(
        m: usize,
        p: usize,
        entries: &[(usize, usize)],
        transform: Transform,
    ) -> Result<Self> {
        let mut s = Self::new(m, p);
        for &(r, c) in entries {
            s.add(format!("F[{r},{c}]"), transform, vec![(r, c, 1.0)])?;
        }
        Ok(s)
    }

    /// The constant part `F0`.
    pub fn offset(&self) -> &DMatrix<f64> {
        &self.offset
    }

    /// The parameters, in order.
    pub fn parameters(&self) -> &[Parameter] {
        &self.params
    }

    /// Physical values `g_i(θ_i)`.
    pub fn values(&self, theta: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(theta)
            .map(|(p, &t)| p.transform.apply(t))
            .collect()
    }

    /// `θ` from physical values (inverse transforms). For [`Transform::Square`] the nonnegative
    /// root is taken, for [`Transform::Interval`] the branch with `|α θ| ≤ π/2`.
    pub fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        if values.len() != self.params.len() {
            return Err(H2Error::InvalidParameters(format!(
                "expected {} values, got {}",
                self.params.len(),
                values.len()
            )));
        }
        self.params
            .iter()
            .zip(values)
            .map(|(p, &v)| p.transform.inverse(v))
            .collect()
    }
}

impl GainStructure for LinearStructure {
    fn n_params(&self) -> usize {
        self.params.len()
    }
    fn shape(&self) -> (usize, usize) {
        (self.m, self.p)
    }
    fn param_name(&self, i: usize) -> String {
        self.params[i].name.clone()
    }
    fn gain_into(&self, theta: &[f64], f: &mut DMatrix<f64>) {
        f.copy_from(&self.offset);
        for (p, &t) in self.params.iter().zip(theta) {
            let g = p.transform.apply(t);
            for &(r, c, coef) in &p.entries {
                f[(r, c)] += coef * g;
            }
        }
    }
    fn zero_is_stationary(&self, i: usize) -> bool {
        self.params
            .get(i)
            .is_some_and(|p| matches!(p.transform, Transform::Square | Transform::AtLeast { .. }))
    }
    fn physical_values(&self, theta: &[f64]) -> Vec<f64> {
        self.values(theta)
    }
    fn transform(&self, i: usize) -> Transform {
        self.params.get(i).map_or(Transform::Free, |p| p.transform)
    }
    fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        LinearStructure::theta_from_values(self, values)
    }
    fn physical_gradient(&self, _theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        // F = F0 + Σ p_i E_i is linear in the physical values: ∂J/∂p_i = Σ coef ∂J/∂F[r, c].
        for (p, gi) in self.params.iter().zip(grad.iter_mut()) {
            *gi = p
                .entries
                .iter()
                .map(|&(r, c, coef)| coef * dj_df[(r, c)])
                .sum();
        }
    }
    fn pullback(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        for ((p, &t), gi) in self.params.iter().zip(theta).zip(grad.iter_mut()) {
            let s: f64 = p
                .entries
                .iter()
                .map(|&(r, c, coef)| coef * dj_df[(r, c)])
                .sum();
            *gi = s * p.transform.derivative(t);
        }
    }
}

/// Every entry of the `m x p` gain free (static output feedback, the paper's active design of
/// section 4.2). Parameter `i·p + j` is `F[i,j]` (row-major), named `"F[i,j]"`.
///
/// State feedback `u = F x` is the special case of a plant with `C2 = I` (`p = n`):
/// use [`FullStaticOutputFeedback::state_feedback`] with such a plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FullStaticOutputFeedback {
    m: usize,
    p: usize,
}

impl FullStaticOutputFeedback {
    /// All `m·p` entries of an `m x p` gain free.
    pub fn new(m: usize, p: usize) -> Self {
        Self { m, p }
    }

    /// State feedback `u = F x` for `n` states and `m` controls: an `m x n` full gain. The plant
    /// must measure the whole state, `C2 = I` (and `D21 = 0`).
    pub fn state_feedback(n_states: usize, m: usize) -> Self {
        Self::new(m, n_states)
    }

    /// `DimensionMismatch` naming `what` unless `f` is `m x p`.
    fn check_gain_shape(&self, what: &'static str, f: &DMatrix<f64>) -> Result<()> {
        if f.shape() == (self.m, self.p) {
            return Ok(());
        }
        Err(H2Error::DimensionMismatch {
            what,
            expected: format!("{}x{}", self.m, self.p),
            got: format!("{}x{}", f.nrows(), f.ncols()),
        })
    }

    /// The full gains that keep `D12 F D21` unchanged: `F = F0 + Σ θ_k N_k` with `N_k` an
    /// orthogonal basis (scaled by `max(max|F0_ij|, 1)`) of the gains with `D12 N D21 = 0`, as a
    /// [`LinearStructure`] with offset `f0` and free parameters `"N[k]"` (start `θ = 0`).
    ///
    /// With `D21 ≠ 0` and `D12 ≠ 0`, every change of a full gain outside this subspace gives the
    /// closed loop a white-noise feedthrough `D11 + D12 F D21 ≠ 0` and `J = +∞`, so a search over
    /// all `m·p` entries cannot move; in this subspace it can. The subspace
    /// is the null space of `vec(F) ↦ vec(D12 F D21) = (D21ᵀ ⊗ D12) vec(F)`, from an SVD
    /// (singular values below `max(nz·nw, m·p) · ε · σ_max` count as zero). It is the whole
    /// gain space when `D12 = 0` or `D21 = 0`.
    ///
    /// Errors: shapes of `d12` (`nz x m`), `d21` (`p x nw`) or `f0` (`m x p`) that do not fit,
    /// non-finite entries, and [`H2Error::InvalidStructure`] when the subspace is `{0}` (no
    /// gain direction keeps the loop strictly proper).
    pub fn without_feedthrough(
        &self,
        d12: &DMatrix<f64>,
        d21: &DMatrix<f64>,
        f0: &DMatrix<f64>,
    ) -> Result<LinearStructure> {
        let (m, p) = (self.m, self.p);
        self.check_gain_shape("F0 (start gain)", f0)?;
        if d12.ncols() != m || d21.nrows() != p {
            return Err(H2Error::DimensionMismatch {
                what: "D12 (nz x m) and D21 (p x nw) vs the gain",
                expected: format!("nz x {m} and {p} x nw"),
                got: format!(
                    "{}x{} and {}x{}",
                    d12.nrows(),
                    d12.ncols(),
                    d21.nrows(),
                    d21.ncols()
                ),
            });
        }
        for (what, mat) in [("D12", d12), ("D21", d21), ("F0", f0)] {
            if let Some(v) = mat.iter().find(|v| !v.is_finite()) {
                return Err(H2Error::InvalidStructure(format!(
                    "{what} has a non-finite entry {v}"
                )));
            }
        }
        let (nz, nw) = (d12.nrows(), d21.ncols());
        // K = D21ᵀ ⊗ D12 acting on vec(F) (column-major): (D12 F D21)_(a,b) =
        // Σ_(i,j) D12[a,i] F[i,j] D21[j,b]; row a + nz·b, column i + m·j. Zero rows pad it to at
        // least m·p rows, so that the SVD's Vᵀ is square.
        let rows = (nz * nw).max(m * p);
        let mut k = DMatrix::zeros(rows, m * p);
        for b in 0..nw {
            for a in 0..nz {
                for j in 0..p {
                    for i in 0..m {
                        k[(a + nz * b, i + m * j)] = d12[(a, i)] * d21[(j, b)];
                    }
                }
            }
        }
        let svd = k.svd(false, true);
        let vt = svd.v_t.as_ref().expect("requested V");
        let smax = svd.singular_values.iter().fold(0.0f64, |a, &v| a.max(v));
        let tol = rows as f64 * f64::EPSILON * smax;
        let scale = f0.iter().fold(1.0f64, |a, &v| a.max(v.abs()));
        let mut s = LinearStructure::new(m, p).with_offset(f0.clone())?;
        for (r, &sv) in svd.singular_values.iter().enumerate() {
            if smax > 0.0 && sv > tol {
                continue;
            }
            // Entries at round-off level (≤ m·p·ε of the unit basis vector) are exact zeros of
            // the subspace blurred by the SVD: drop them.
            let cut = (m * p) as f64 * f64::EPSILON;
            let entries: Vec<(usize, usize, f64)> = (0..m * p)
                .filter(|&c| vt[(r, c)].abs() > cut)
                .map(|c| (c % m, c / m, scale * vt[(r, c)]))
                .collect();
            if entries.is_empty() {
                continue;
            }
            s.add(format!("N[{}]", s.n_params()), Transform::Free, entries)?;
        }
        if s.n_params() == 0 {
            return Err(H2Error::InvalidStructure(format!(
                "no {m}x{p} gain direction keeps D12 F D21 unchanged (D21ᵀ ⊗ D12 has full column                  rank {}): every change of F gives the closed loop a direct feedthrough from w                  to z and an infinite H2 norm",
                m * p
            )));
        }
        Ok(s)
    }

    /// `θ` of a given gain (row-major). Errors on a shape mismatch or non-finite entries.
    pub fn theta_from_gain(&self, f: &DMatrix<f64>) -> Result<Vec<f64>> {
        self.check_gain_shape("F (full static output feedback)", f)?;
        let mut theta = Vec::with_capacity(self.m * self.p);
        for i in 0..self.m {
            for j in 0..self.p {
                let v = f[(i, j)];
                if !v.is_finite() {
                    return Err(H2Error::NonFiniteParameter {
                        index: i * self.p + j,
                        name: format!("F[{i},{j}]"),
                        value: v,
                    });
                }
                theta.push(v);
            }
        }
        Ok(theta)
    }

    /// Per-parameter scales for [`crate::Scaling::Custom`] from a start gain `f0`: every entry
    /// of column `j` is scaled by `max_i |f0[i, j]|` (1 for an all-zero column), in the
    /// row-major order of `θ`. Suspension gains have stiffness-like columns (~1e4) and
    /// damping-like ones (~1e3), and entries that start at zero (the off-diagonal entries of a
    /// passive gain) get their column's size (scaled by 1 instead, the 28-state full car's
    /// active design needed more than 500 iterations). Errors on a shape mismatch.
    pub fn column_scales(&self, f0: &DMatrix<f64>) -> Result<Vec<f64>> {
        self.check_gain_shape("F0 (full static output feedback)", f0)?;
        let col: Vec<f64> = (0..self.p)
            .map(|j| {
                let m = f0.column(j).amax();
                if m > 0.0 && m.is_finite() {
                    m
                } else {
                    1.0
                }
            })
            .collect();
        Ok((0..self.m).flat_map(|_| col.iter().copied()).collect())
    }
}

impl GainStructure for FullStaticOutputFeedback {
    fn n_params(&self) -> usize {
        self.m * self.p
    }
    fn shape(&self) -> (usize, usize) {
        (self.m, self.p)
    }
    fn param_name(&self, i: usize) -> String {
        format!("F[{},{}]", i / self.p.max(1), i % self.p.max(1))
    }
    fn gain_into(&self, theta: &[f64], f: &mut DMatrix<f64>) {
        for i in 0..self.m {
            for j in 0..self.p {
                f[(i, j)] = theta[i * self.p + j];
            }
        }
    }
    fn pullback(&self, _theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        for i in 0..self.m {
            for j in 0..self.p {
                grad[i * self.p + j] = dj_df[(i, j)];
            }
        }
    }
    /// The values are the entries of `F` in row-major order, and `θ` is the values themselves.
    /// Errors: [`H2Error::ParameterCount`] unless there are `m·p` values,
    /// [`H2Error::NonFiniteParameter`] for a NaN or infinite entry.
    fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        if values.len() != self.n_params() {
            return Err(H2Error::ParameterCount {
                expected: self.n_params(),
                got: values.len(),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(H2Error::NonFiniteParameter {
                index: i,
                name: self.param_name(i),
                value: values[i],
            });
        }
        Ok(values.to_vec())
    }
}
