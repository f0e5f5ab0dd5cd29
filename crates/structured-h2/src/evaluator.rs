//! Cost and gradient of the structured H2 problem (eqs. 22-27) with workspaces owned by an
//! [`Evaluator`], so that repeated evaluations allocate nothing.
//!
//! For the plant of eq. (14), extended by `D11`/`D21` (`D22 = 0` is required), and `u = F(θ) y`:
//!
//! ```text
//! Ac = A + B2 F C2,  Bc = B1 + B2 F D21,  Cc = C1 + D12 F C2,  Dc = D11 + D12 F D21
//! Ac L + L Acᵀ + Bc Bcᵀ = 0                  (eq. 27, L = controllability Gramian, eq. 20)
//! Acᵀ K + K Ac + Ccᵀ Cc = 0                  (eq. 22/26, K = observability Gramian, eq. 21)
//! J = trace(Cc L Ccᵀ) = trace(Bcᵀ K Bc)      (eqs. 19, 23)
//! ∂J/∂F = 2 (B2ᵀ K + D12ᵀ Cc) L C2ᵀ + 2 B2ᵀ K Bc D21ᵀ      (eq. 25, plus the D21 term)
//! ```
//!
//! `J = +∞` when `Ac` is not Hurwitz or `Dc ≠ 0` (Theorem 1; entries of `Dc` within the
//! round-off of its terms count as zero, [`FEEDTHROUGH_ROUNDOFF`]), and also when `Ac` is only
//! *numerically* Hurwitz: the workspace's one stability rule, [`crate::stability`]
//! (`α ≥ −NUMERICAL_MARGIN · n · ε · ‖Ac‖_F`), decides it. The factor 2 of eq. (25) is
//! confirmed by the finite-difference property tests. With `D21 = 0` the last term vanishes and
//! `2 (B2ᵀ K + D12ᵀ Cc) L C2ᵀ = 2 (D12ᵀ D12 F C2 + D12ᵀ C1 + B2ᵀ K) L C2ᵀ` is eq. (25) verbatim.
//!
//! Both Gramians are kept in the Schur basis of `Ac = V T V⁻¹` (`lti_core`'s
//! [`RealSchur::solve_lyapunov_schur`]): with `G = V⁻¹ Bc`, `H = Cc V`,
//! `L = V Yl Vᵀ` and `K = V⁻ᵀ Yk V⁻¹`, every quantity above is a product of thin matrices with
//! `Yl` and `Yk` (`J = trace(H Yl Hᵀ)`, `B2ᵀ K L C2ᵀ = (V⁻¹B2)ᵀ Yk Yl (C2 V)ᵀ`), so the four
//! `n³` basis changes of the Gramians are never done; `L` is formed only when asked for.
//!
//! ## Badly scaled plants
//! A state scaling `x̃ = T x` changes no transfer function, so no `J`, `∂J/∂F` or spectrum, but
//! an unbalanced factorization of a badly scaled `Ac` loses digits (3e-4 relative in `J` for
//! `T = diag(logspace(−4, 4, 12))`; at `logspace(−6, 6)` a stable loop came out unstable).
//! [`Evaluator::new`] therefore decides once per plant ([`Balancing`]) whether to work in the
//! balanced coordinates of the closed-loop pattern `|A| + |B2| 𝟙 |C2|` (a power-of-two diagonal
//! similarity from `lti_core::balancing_diagonal`; `B1, B2, C1, C2` are transformed once,
//! `F` is unchanged because `u` and `y` are not scaled): nothing is added per evaluation, and
//! plants that do not need it (the vehicles) are evaluated bit for bit as without balancing.
//! [`H2Report::conditioning`] says how far a reported cost can be trusted ([`Conditioning`]).

use crate::stability::{ClosedLoopStability, Stability};
use crate::structure::GainStructure;
use crate::{H2Error, Result};
use lti_core::kernels::{gemm_into, gemm_nt_into, gemm_tn_into};
use lti_core::{GeneralizedPlant, LyapunovWorkspace, RealSchur};
use nalgebra::DMatrix;
use std::borrow::Cow;

mod lft;
mod outputs;
mod scaling;

use lft::AlgebraicLoop;
pub use lft::ILL_POSED_MARGIN;

use scaling::{all_finite, balanced_plant, imbalance_of, plant_balancing};
pub use scaling::{Balancing, Conditioning, StateScaling, BALANCING_THRESHOLD};

/// A differentiable objective over a parameter vector `θ`: all that BFGS
/// ([`crate::optimizer::bfgs`]) sees.
///
/// Implemented by [`Evaluator`] (one plant) and [`crate::MultiModel`] (a weighted sum); the
/// driver ([`crate::optimize`]) also needs [`ClosedLoopStability`] for its start checks.
pub trait Objective {
    /// Number of parameters.
    fn n_params(&self) -> usize;
    /// Cost only (`+∞` when the closed loop is not stable).
    fn cost(&mut self, theta: &[f64]) -> Result<f64>;
    /// Cost and `∂J/∂θ` (written into `grad`, length `n_params`). When the cost is `+∞` the
    /// gradient is set to zero (it is undefined there).
    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64>;
}

/// What the last evaluation left in the workspaces (lets a gradient request at the point of the
/// last cost-only evaluation reuse its Schur factorization and `L`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cached {
    Nothing,
    /// `Ac`, `Bc`, `Cc`, its Schur form and `L` are valid for `last_theta`, and the loop is stable.
    CostStable,
}

/// Evaluates `J(θ)` and `∂J/∂θ` for one plant and one gain structure, reusing its workspaces.
///
/// One real Schur factorization of `Ac` per new `θ`; a cost-only evaluation solves one Lyapunov
/// equation (for `L`), a gradient evaluation solves the second one (for `K`) on the same
/// factorization. Calling [`Evaluator::cost_and_gradient`] at the `θ` of the preceding
/// [`Evaluator::cost`] call reuses that work (this is how line-search trial points stay cheap).
///
/// ```
/// use lti_core::{nalgebra::dmatrix, GeneralizedPlant};
/// use structured_h2::{Evaluator, LinearStructure, Transform};
/// // ẋ = −x + w + u, z = [x; u], y = x, u = f x:  J(f) = (1 + f²) / (−2(−1 + f))
/// let plant = GeneralizedPlant::from_eq14(
///     dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0],
///     dmatrix![1.0; 0.0], dmatrix![0.0; 1.0], dmatrix![1.0],
/// )?;
/// let mut s = LinearStructure::new(1, 1);
/// s.add("f", Transform::Free, vec![(0, 0, 1.0)])?;
/// let mut ev = Evaluator::new(&plant, &s)?;
/// let j = ev.cost(&[-0.5])?;
/// assert!((j - 1.25 / 3.0).abs() < 1e-12);
/// assert_eq!(ev.cost(&[2.0])?, f64::INFINITY); // destabilizing gain
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Evaluator<'a> {
    plant: &'a GeneralizedPlant,
    /// The plant in the coordinates the evaluator works in: `plant` itself, or its balanced
    /// copy `(D⁻¹AD, D⁻¹B1, D⁻¹B2, C1 D, C2 D)` ([`Balancing`], decided in [`Evaluator::new`]).
    work: Cow<'a, GeneralizedPlant>,
    scaling: StateScaling,
    /// The balancing `D` (`x = D x_b`) when applied.
    balance_d: Option<Vec<f64>>,
    structure: &'a dyn GainStructure,
    has_d21: bool,
    /// `D11 ≠ 0` or (`D12 ≠ 0` and `D21 ≠ 0`): `Dc` must be checked at every `θ`.
    check_dc: bool,
    /// The loop gain applied to `C2 x + D21 w`: `F(θ)` itself, or with `D22 ≠ 0` the effective
    /// gain `Φ = (I − F D22)⁻¹ F` ([`Evaluator::new`]).
    f: DMatrix<f64>,
    /// `D22 ≠ 0`: the loop is an algebraic loop through `lft`.
    lft: Option<AlgebraicLoop>,
    /// `B2 F` (n x p).
    b2f: DMatrix<f64>,
    /// `D12 F` (nz x p).
    d12f: DMatrix<f64>,
    ac: DMatrix<f64>,
    bc: DMatrix<f64>,
    cc: DMatrix<f64>,
    dc: DMatrix<f64>,
    /// `|D11|`, `|D12|`, `|D21|`, `|F|`, `|D12| |F|` and the round-off tolerance of `Dc` (only sized when
    /// `check_dc`).
    abs_d11: DMatrix<f64>,
    abs_d12: DMatrix<f64>,
    abs_d21: DMatrix<f64>,
    abs_f: DMatrix<f64>,
    abs_d12f: DMatrix<f64>,
    dc_tol: DMatrix<f64>,
    /// `D21ᵀ` (nw x p).
    d21t: DMatrix<f64>,
    schur: Option<RealSchur>,
    lyap_ws: LyapunovWorkspace,
    /// `G = V⁻¹ Bc` (n x nw), with `Ac = V T V⁻¹` from the Schur factorization.
    g: DMatrix<f64>,
    /// `V⁻¹ B2` (n x m).
    g2: DMatrix<f64>,
    /// `H = Cc V` (nz x n).
    h: DMatrix<f64>,
    /// `C2 V` (p x n).
    h2: DMatrix<f64>,
    /// `L` in Schur coordinates: `L = V Yl Vᵀ`, `T Yl + Yl Tᵀ + G Gᵀ = 0`.
    yl: DMatrix<f64>,
    /// `K` in Schur coordinates: `K = V⁻ᵀ Yk V⁻¹`, `Tᵀ Yk + Yk T + Hᵀ H = 0`.
    yk: DMatrix<f64>,
    /// `H Yl` (nz x n); `Cc L Ccᵀ = H Yl Hᵀ`.
    hyl: DMatrix<f64>,
    /// `L` itself, formed only on request (`l_valid`).
    l: DMatrix<f64>,
    l_valid: bool,
    /// m x n temporaries.
    mn1: DMatrix<f64>,
    mn2: DMatrix<f64>,
    /// m x nw temporary.
    mw: DMatrix<f64>,
    /// `∂J/∂F` (m x p).
    djdf: DMatrix<f64>,
    last_theta: Vec<f64>,
    cached: Cached,
    last_cost: f64,
    evaluations: usize,
}

impl std::fmt::Debug for Evaluator<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluator")
            .field("n_states", &self.plant.n_states())
            .field("n_params", &self.structure.n_params())
            .field("evaluations", &self.evaluations)
            .finish_non_exhaustive()
    }
}

/// The closed-loop quantities at one `θ` (see [`Evaluator::report`]).
#[derive(Debug, Clone, PartialEq)]
pub struct H2Report {
    /// `J = ‖H_zw‖₂²` (eq. 23).
    pub cost: f64,
    /// `‖H_zw‖₂ = √J`.
    pub h2_norm: f64,
    /// RMS of each cost output `z_i` under unit white noise: `√(Cc L Ccᵀ)_ii`.
    pub output_rms: Vec<f64>,
    /// Spectral abscissa of `Ac`.
    pub abscissa: f64,
    /// Whether `Ac` is stable by the workspace's rule ([`crate::stability`]); when it is and the
    /// cost is still `+∞`, the closed loop has a white-noise feedthrough `Dc ≠ 0`.
    pub stable: bool,
    /// The gain `F(θ)`.
    pub gain: DMatrix<f64>,
    /// Physical parameter values ([`GainStructure::physical_values`]).
    pub values: Vec<f64>,
    /// How far `cost` can be trusted ([`Conditioning`]).
    pub conditioning: Conditioning,
}

/// Round-off allowance of the feedthrough test: `Dc = D11 + D12 F D21` counts as zero when
/// `|Dc_ij| ≤ FEEDTHROUGH_ROUNDOFF · (m + p + 1) ε (|D11|_ij + max_kl (|D12| |F| |D21|)_kl)`
/// (`m x p` the gain), i.e. within a few times the error bound of the products relative to
/// their largest entry.
pub const FEEDTHROUGH_ROUNDOFF: f64 = 4.0;

fn is_zero(m: &DMatrix<f64>) -> bool {
    m.as_slice().iter().all(|&v| v == 0.0)
}

/// `true` when `m` is finite and no entry of a Gram product with inner dimension `k`
/// (`M Mᵀ` or `Mᵀ M`) can overflow: `k · max|mᵢⱼ|² < f64::MAX`.
fn gram_is_finite(m: &DMatrix<f64>, k: usize) -> bool {
    let mut amax = 0.0f64;
    for &v in m.as_slice() {
        if !v.is_finite() {
            return false;
        }
        amax = amax.max(v.abs());
    }
    (amax * amax * k.max(1) as f64).is_finite()
}

impl<'a> Evaluator<'a> {
    /// Builds an evaluator. Errors: empty structure ([`H2Error::EmptyStructure`]), structure
    /// shape ≠ `(n_controls, n_measurements)` ([`H2Error::DimensionMismatch`]), a plant with no
    /// states. A plant with `D22 ≠ 0` is accepted: the loop is solved for the effective gain
    /// `Φ = (I − F D22)⁻¹ F` at every `θ` (`J = +∞` where it is ill posed, [`ILL_POSED_MARGIN`])
    /// and the gradient is pulled back through it exactly.
    ///
    /// The plant's states are balanced when it needs it ([`Balancing::Auto`]); see
    /// [`Evaluator::with_balancing`].
    pub fn new(plant: &'a GeneralizedPlant, structure: &'a dyn GainStructure) -> Result<Self> {
        Self::with_balancing(plant, structure, Balancing::Auto)
    }

    /// Builds an evaluator with the given state-balancing policy ([`Balancing`]). Costs,
    /// gradients, stability, RMS values and the Gramian do not depend on the coordinates in
    /// exact arithmetic (`D` is a diagonal of powers of two, so the transformed plant is exact
    /// too); balancing only makes them accurate for badly scaled plants. Errors as
    /// [`Evaluator::new`].
    pub fn with_balancing(
        plant: &'a GeneralizedPlant,
        structure: &'a dyn GainStructure,
        balancing: Balancing,
    ) -> Result<Self> {
        if structure.n_params() == 0 {
            return Err(H2Error::EmptyStructure);
        }
        let (m, p) = structure.shape();
        let (nu, ny) = (plant.n_controls(), plant.n_measurements());
        if (m, p) != (nu, ny) {
            return Err(H2Error::DimensionMismatch {
                what: "gain structure F vs plant (n_controls x n_measurements)",
                expected: format!("{nu}x{ny}"),
                got: format!("{m}x{p}"),
            });
        }
        let lft = (!plant.d22_is_zero()).then(|| AlgebraicLoop::new(&plant.d22));
        let n = plant.n_states();
        if n == 0 {
            return Err(H2Error::UnsupportedPlant("the plant has no states".into()));
        }
        let (nw, nz) = (plant.n_disturbances(), plant.n_costs());
        let has_d21 = !is_zero(&plant.d21);
        let check_dc = !is_zero(&plant.d11) || (has_d21 && !is_zero(&plant.d12));
        let (d, scaling) = plant_balancing(plant, balancing)?;
        let work = match &d {
            Some(d) => Cow::Owned(balanced_plant(plant, d)),
            None => Cow::Borrowed(plant),
        };
        Ok(Self {
            plant,
            work,
            scaling,
            balance_d: d,
            structure,
            has_d21,
            check_dc,
            f: DMatrix::zeros(m, p),
            lft,
            b2f: DMatrix::zeros(n, p),
            d12f: DMatrix::zeros(nz, p),
            ac: DMatrix::zeros(n, n),
            bc: DMatrix::zeros(n, nw),
            cc: DMatrix::zeros(nz, n),
            dc: DMatrix::zeros(nz, nw),
            abs_d11: plant.d11.abs(),
            abs_d12: if check_dc {
                plant.d12.abs()
            } else {
                DMatrix::zeros(0, 0)
            },
            abs_d21: if check_dc {
                plant.d21.abs()
            } else {
                DMatrix::zeros(0, 0)
            },
            abs_f: DMatrix::zeros(m, p),
            abs_d12f: DMatrix::zeros(nz, p),
            dc_tol: DMatrix::zeros(nz, nw),
            d21t: plant.d21.transpose(),
            schur: None,
            lyap_ws: LyapunovWorkspace::new(n),
            g: DMatrix::zeros(n, nw),
            g2: DMatrix::zeros(n, m),
            h: DMatrix::zeros(nz, n),
            h2: DMatrix::zeros(p, n),
            yl: DMatrix::zeros(n, n),
            yk: DMatrix::zeros(n, n),
            hyl: DMatrix::zeros(nz, n),
            l: DMatrix::zeros(n, n),
            l_valid: false,
            mn1: DMatrix::zeros(m, n),
            mn2: DMatrix::zeros(m, n),
            mw: DMatrix::zeros(m, nw),
            djdf: DMatrix::zeros(m, p),
            last_theta: vec![f64::NAN; structure.n_params()],
            cached: Cached::Nothing,
            last_cost: f64::NAN,
            evaluations: 0,
        })
    }

    /// Forms `L = V Yl Vᵀ` from its Schur-coordinate form (valid after a finite cost).
    fn ensure_l(&mut self) -> Result<()> {
        if !self.l_valid {
            let schur = self.schur.as_ref().expect("factored");
            schur.gramian_from_schur(&self.yl, &mut self.l, &mut self.lyap_ws)?;
            self.l_valid = true;
        }
        Ok(())
    }

    /// The plant.
    pub fn plant(&self) -> &'a GeneralizedPlant {
        self.plant
    }

    /// The state scaling this evaluator applied to the plant ([`Balancing`]).
    pub fn state_scaling(&self) -> StateScaling {
        self.scaling
    }

    /// The gain structure.
    pub fn gain_structure(&self) -> &'a dyn GainStructure {
        self.structure
    }

    /// Number of closed-loop factorizations performed so far (one per new `θ`).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    fn check_theta(&self, theta: &[f64]) -> Result<()> {
        let np = self.structure.n_params();
        if theta.len() != np {
            return Err(H2Error::ParameterCount {
                expected: np,
                got: theta.len(),
            });
        }
        if let Some(i) = theta.iter().position(|v| !v.is_finite()) {
            return Err(H2Error::NonFiniteParameter {
                index: i,
                name: self.structure.param_name(i),
                value: theta[i],
            });
        }
        Ok(())
    }

    /// Forms `F`, `Ac`, `Bc`, `Cc`, `Dc` (allocation-free kernels of `lti_core::kernels`).
    /// Returns `false` when `Dc ≠ 0` (infinite cost).
    fn form_closed_loop(&mut self, theta: &[f64]) -> Result<bool> {
        let pl = &*self.work;
        match &mut self.lft {
            None => self.structure.gain_into(theta, &mut self.f),
            Some(lft) => {
                self.structure.gain_into(theta, &mut lft.f);
                if !lft.close(&pl.d22, &mut self.f) {
                    // Ill posed: no closed loop exists; `closed_loop_finite` says so.
                    return Ok(true);
                }
            }
        }
        gemm_into(&mut self.b2f, 1.0, &pl.b2, &self.f, 0.0)?;
        gemm_into(&mut self.d12f, 1.0, &pl.d12, &self.f, 0.0)?;
        self.ac.copy_from(&pl.a);
        gemm_into(&mut self.ac, 1.0, &self.b2f, &pl.c2, 1.0)?;
        self.cc.copy_from(&pl.c1);
        gemm_into(&mut self.cc, 1.0, &self.d12f, &pl.c2, 1.0)?;
        if self.has_d21 {
            self.bc.copy_from(&pl.b1);
            gemm_into(&mut self.bc, 1.0, &self.b2f, &pl.d21, 1.0)?;
        }
        if self.check_dc {
            self.dc.copy_from(&pl.d11);
            gemm_into(&mut self.dc, 1.0, &self.d12f, &pl.d21, 1.0)?;
            if !is_zero(&self.dc) && !self.dc_is_roundoff()? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// `true` when every entry of the computed `Dc = D11 + D12 F D21` is within the round-off of
    /// its terms, `|Dc_ij| ≤ FEEDTHROUGH_ROUNDOFF · (m + p + 1) ε (|D11|_ij + max(|D12| |F| |D21|))`
    /// (the error bound of the products, relative to their largest entry: a gain that lies in
    /// the subspace `D12 F D21 = 0` only to round-off, e.g. from an SVD, has a `D12 F D21` of that
    /// size): such a `Dc` is zero up to rounding and is treated as zero (e.g.
    /// `|D12 F D21| ≈ 2e-17` from a gain with `D12 F D21 = 0` in exact arithmetic).
    fn dc_is_roundoff(&mut self) -> Result<bool> {
        let (m, p) = self.f.shape();
        for (a, &v) in self.abs_f.iter_mut().zip(self.f.iter()) {
            *a = v.abs();
        }
        gemm_into(&mut self.abs_d12f, 1.0, &self.abs_d12, &self.abs_f, 0.0)?;
        gemm_into(&mut self.dc_tol, 1.0, &self.abs_d12f, &self.abs_d21, 0.0)?;
        let product = self.dc_tol.amax();
        let gamma = FEEDTHROUGH_ROUNDOFF * (m + p + 1) as f64 * f64::EPSILON;
        Ok(self
            .dc
            .iter()
            .zip(self.abs_d11.iter())
            .all(|(&d, &t)| d.abs() <= gamma * (t + product)))
    }

    /// `true` when the closed loop at `θ` has a white-noise feedthrough
    /// `Dc = D11 + D12 F(θ) D21 ≠ 0` beyond round-off (then `J = +∞` whatever the stability).
    /// Entries within the round-off of their terms count as zero (see the module docs).
    pub fn has_feedthrough(&mut self, theta: &[f64]) -> Result<bool> {
        self.check_theta(theta)?;
        self.cached = Cached::Nothing;
        Ok(!self.form_closed_loop(theta)?)
    }

    /// `false` when a gain so large that `Ac`, `Bc` or `Cc` overflowed: the cost is then `+∞`.
    fn closed_loop_finite(&self) -> bool {
        if self.lft.as_ref().is_some_and(|l| l.ill_posed) {
            return false;
        }
        let fin = |m: &DMatrix<f64>| all_finite(m);
        fin(&self.ac) && fin(&self.cc) && (!self.has_d21 || fin(&self.bc))
    }

    fn factor(&mut self) -> Result<()> {
        match &mut self.schur {
            Some(s) => s.refactor(&self.ac)?,
            None => self.schur = Some(RealSchur::new(&self.ac)?),
        }
        self.evaluations += 1;
        Ok(())
    }

    fn schur(&self) -> &RealSchur {
        self.schur.as_ref().expect("factored before use")
    }

    /// Cost-only core: after it, `cached == CostStable` iff the cost is finite.
    fn cost_inner(&mut self, theta: &[f64]) -> Result<f64> {
        self.check_theta(theta)?;
        if self.cached == Cached::CostStable && self.last_theta.as_slice() == theta {
            return Ok(self.last_cost);
        }
        self.cached = Cached::Nothing;
        self.l_valid = false;
        self.last_theta.copy_from_slice(theta);
        if !self.form_closed_loop(theta)? || !self.closed_loop_finite() {
            self.last_cost = f64::INFINITY;
            return Ok(f64::INFINITY);
        }
        self.factor()?;
        if !self.current_stability().is_stable() {
            self.last_cost = f64::INFINITY;
            return Ok(f64::INFINITY);
        }
        // Everything in the Schur basis of Ac = V T V⁻¹ (no n³ basis changes): with
        // G = V⁻¹ Bc and H = Cc V, L = V Yl Vᵀ where T Yl + Yl Tᵀ + G Gᵀ = 0 (eq. 27), and
        // J = trace(Cc L Ccᵀ) = trace(H Yl Hᵀ) (eq. 19).
        let schur = self.schur.as_ref().expect("factored");
        let pl = &*self.work;
        let b = if self.has_d21 { &self.bc } else { &pl.b1 };
        schur.schur_basis_left(b, &mut self.g, &mut self.lyap_ws)?;
        schur.schur_basis_right(&self.cc, &mut self.h, &mut self.lyap_ws)?;
        if !gram_is_finite(&self.g, self.g.ncols()) || !all_finite(&self.h) {
            self.last_cost = f64::INFINITY;
            return Ok(f64::INFINITY);
        }
        match schur.solve_lyapunov_schur(&self.g, &mut self.yl, &mut self.lyap_ws) {
            Ok(()) => {}
            // A (numerically) singular Lyapunov operator on a stable Ac means eigenvalues at
            // the stability boundary: the cost is infinite, not an error.
            Err(lti_core::LtiError::SingularLyapunov { .. }) => {
                self.last_cost = f64::INFINITY;
                return Ok(f64::INFINITY);
            }
            Err(e) => return Err(e.into()),
        }
        gemm_into(&mut self.hyl, 1.0, &self.h, &self.yl, 0.0)?;
        let j = self.hyl.dot(&self.h);
        // A nearly marginal Ac gives a badly conditioned L; a negative or non-finite trace is a
        // symptom of that, reported as an infinite cost rather than a wrong number.
        let j = if j.is_finite() && j >= 0.0 {
            j
        } else {
            f64::INFINITY
        };
        if j.is_finite() {
            self.cached = Cached::CostStable;
        }
        self.last_cost = j;
        Ok(j)
    }

    /// `J(θ)` only (one Schur factorization, one Lyapunov solve). `+∞` when `F(θ)` does not
    /// stabilize the plant or `D11 + D12 F D21 ≠ 0`. Errors: wrong length, non-finite `θ`,
    /// numerical breakdown in `lti-core`.
    pub fn cost(&mut self, theta: &[f64]) -> Result<f64> {
        self.cost_inner(theta)
    }

    /// `J(θ)` and `∂J/∂θ` (eqs. 25-31 through [`GainStructure::pullback`]). `grad` must have
    /// length `n_params`; it is zeroed when the cost is infinite.
    pub fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.cost_and_gradient_in(theta, grad, false)
    }

    /// `J(θ)` and `∂J/∂p`, the gradient in the structure's physical values
    /// ([`GainStructure::physical_gradient`], e.g. N/m and N s/m): defined also where the map
    /// `p = g(θ)` is stationary (a parameter on a bound), where [`Evaluator::cost_and_gradient`]
    /// is 0. `grad` is zeroed when the cost is infinite. The driver's optimality test
    /// ([`crate::kkt`]).
    pub fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.cost_and_gradient_in(theta, grad, true)
    }

    /// The cost and its gradient in `θ` or (`physical`) in the physical values.
    fn cost_and_gradient_in(
        &mut self,
        theta: &[f64],
        grad: &mut [f64],
        physical: bool,
    ) -> Result<f64> {
        if grad.len() != self.structure.n_params() {
            return Err(H2Error::ParameterCount {
                expected: self.structure.n_params(),
                got: grad.len(),
            });
        }
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            grad.iter_mut().for_each(|g| *g = 0.0);
            return Ok(j);
        }
        if !self.gradient_f()? {
            // Ccᵀ Cc overflowed: the gain is far outside any meaningful range.
            grad.iter_mut().for_each(|g| *g = 0.0);
            self.cached = Cached::Nothing;
            return Ok(f64::INFINITY);
        }
        if physical {
            self.structure.physical_gradient(theta, &self.djdf, grad);
        } else {
            self.structure.pullback(theta, &self.djdf, grad);
        }
        Ok(j)
    }

    /// The natural size `N_i` of every parameter (physical units) at `θ`: the change of `p_i`
    /// whose feedback term `B2 ΔF C2` is as large as `A` (`N_i = 1 / max_(r,c) |∂F_rc/∂p_i|
    /// ‖B2[:, r]‖ ‖C2[c, :]‖ / ‖A‖_F`, on the evaluator's working plant), 0 for a parameter that
    /// drives no entry reaching the loop. The floor of the optimizer's scales and of the
    /// optimality test's ([`crate::kkt`]): a start entry of 1e-11 says nothing of the size
    /// of the optimum.
    pub fn natural_scales(&self, theta: &[f64]) -> Result<Vec<f64>> {
        self.check_theta(theta)?;
        let pl = &*self.work;
        let (m, p) = (pl.n_controls(), pl.n_measurements());
        let np = self.structure.n_params();
        let na = pl.a.norm();
        let b2n: Vec<f64> = (0..m).map(|r| pl.b2.column(r).norm()).collect();
        let c2n: Vec<f64> = (0..p).map(|c| pl.c2.row(c).norm()).collect();
        // sensitivity[i] = max_(r,c) |∂F_rc/∂p_i| ‖B2_r‖ ‖C2_c‖, from the structure's physical
        // gradient of the unit matrices E_rc (exact for linear structures, local otherwise).
        let mut sens = vec![0.0f64; np];
        let mut e = DMatrix::zeros(m, p);
        let mut col = vec![0.0; np];
        for r in 0..m {
            for c in 0..p {
                let w = b2n[r] * c2n[c];
                if !(w > 0.0 && w.is_finite()) {
                    continue;
                }
                e[(r, c)] = 1.0;
                self.structure.physical_gradient(theta, &e, &mut col);
                e[(r, c)] = 0.0;
                for (s, d) in sens.iter_mut().zip(&col) {
                    if d.is_finite() {
                        *s = s.max(d.abs() * w);
                    }
                }
            }
        }
        Ok(sens
            .into_iter()
            .map(|s| {
                let v = na / s;
                if s > 0.0 && v.is_finite() && na > 0.0 {
                    v
                } else {
                    0.0
                }
            })
            .collect())
    }

    /// `∂J/∂F` at the cached stable point, into `self.djdf`; `false` when `Ccᵀ Cc` overflows.
    fn gradient_f(&mut self) -> Result<bool> {
        let pl = &*self.work;
        // K = V⁻ᵀ Yk V⁻¹ with Tᵀ Yk + Yk T + Hᵀ H = 0 (eq. 22), so that with L = V Yl Vᵀ
        //   B2ᵀ K L C2ᵀ = (V⁻¹B2)ᵀ Yk Yl (C2 V)ᵀ,   D12ᵀ Cc L C2ᵀ = D12ᵀ H Yl (C2 V)ᵀ,
        //   B2ᵀ K Bc D21ᵀ = (V⁻¹B2)ᵀ Yk G D21ᵀ.
        if !gram_is_finite(&self.h, self.h.nrows()) {
            // Hᵀ H = (Cc V)ᵀ (Cc V) overflows: the gain is far outside any meaningful range.
            return Ok(false);
        }
        let schur = self.schur.as_ref().expect("factored");
        schur.solve_lyapunov_adjoint_schur(&self.h, &mut self.yk, &mut self.lyap_ws)?;
        schur.schur_basis_left(&pl.b2, &mut self.g2, &mut self.lyap_ws)?;
        schur.schur_basis_right(&pl.c2, &mut self.h2, &mut self.lyap_ws)?;
        // mn1 = (V⁻¹B2)ᵀ Yk  (= B2ᵀ K V)
        gemm_tn_into(&mut self.mn1, 1.0, &self.g2, &self.yk, 0.0)?;
        let beta = if self.has_d21 {
            // ∂J/∂F (D21 part) = 2 B2ᵀ K Bc D21ᵀ
            gemm_into(&mut self.mw, 1.0, &self.mn1, &self.g, 0.0)?;
            gemm_into(&mut self.djdf, 2.0, &self.mw, &self.d21t, 0.0)?;
            1.0
        } else {
            0.0
        };
        // mn1 += D12ᵀ H; mn2 = mn1 Yl; ∂J/∂F += 2 mn2 (C2 V)ᵀ (eq. 25)
        gemm_tn_into(&mut self.mn1, 1.0, &pl.d12, &self.h, 1.0)?;
        gemm_into(&mut self.mn2, 1.0, &self.mn1, &self.yl, 0.0)?;
        gemm_nt_into(&mut self.djdf, 2.0, &self.mn2, &self.h2, beta)?;
        if let Some(lft) = &mut self.lft {
            lft.pull_back(&mut self.djdf);
        }
        Ok(true)
    }

    /// `∂J/∂F` (`m x p`, eq. 25) at `θ`, or `None` when the cost is infinite there.
    pub fn gain_gradient(&mut self, theta: &[f64]) -> Result<Option<DMatrix<f64>>> {
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(None);
        }
        Ok(self.gradient_f()?.then(|| self.djdf.clone()))
    }

    /// The stability of the factored `Ac` by the workspace's rule ([`crate::stability`]).
    fn current_stability(&self) -> Stability {
        Stability::new(
            self.schur().spectral_abscissa(),
            self.ac.nrows(),
            self.ac.norm(),
        )
    }

    /// Spectral abscissa of `Ac = A + B2 F(θ) C2` and its margin ([`crate::stability`]):
    /// [`Stability::is_stable`] is `false` exactly where the cost is `+∞` for instability.
    /// At the `θ` of a preceding finite cost evaluation it reuses that factorization.
    pub fn stability(&mut self, theta: &[f64]) -> Result<Stability> {
        self.check_theta(theta)?;
        if self.cached == Cached::CostStable && self.last_theta.as_slice() == theta {
            return Ok(self.current_stability());
        }
        self.cached = Cached::Nothing;
        self.form_closed_loop(theta)?;
        if !self.closed_loop_finite() {
            return Ok(Stability::overflowed());
        }
        self.factor()?;
        Ok(self.current_stability())
    }

    /// Spectral abscissa of `Ac = A + B2 F(θ) C2` (the maximal real part of its eigenvalues).
    pub fn spectral_abscissa(&mut self, theta: &[f64]) -> Result<f64> {
        Ok(self.stability(theta)?.abscissa)
    }

    /// The controllability Gramian `L` of the closed loop at `θ` (eq. 27), or `None` when the
    /// cost is infinite.
    pub fn controllability_gramian(&mut self, theta: &[f64]) -> Result<Option<DMatrix<f64>>> {
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(None);
        }
        self.ensure_l()?;
        let mut l = self.l.clone();
        if let Some(d) = &self.balance_d {
            // x = D x_b: L = D L_b D.
            let n = l.nrows();
            for j in 0..n {
                for i in 0..n {
                    l[(i, j)] *= d[i] * d[j];
                }
            }
        }
        Ok(Some(l))
    }

    /// The conditioning estimates at the current (factored) point; `finite` when its cost is.
    fn conditioning(&self, finite: bool) -> Result<Conditioning> {
        let d = lti_core::balancing_diagonal("Ac", &self.ac)?;
        let closed_loop_imbalance = imbalance_of(&self.ac, &d);
        let lyapunov_condition = if finite {
            // ‖L‖_F = ‖Yl‖_F (orthogonal basis change; the Schur factorization is unbalanced)
            // and ‖Bc Bcᵀ‖_F = ‖G Gᵀ‖_F.
            let ggt = &self.g * self.g.transpose();
            let q = ggt.norm();
            if q > 0.0 {
                2.0 * self.ac.norm() * self.yl.norm() / q
            } else {
                1.0
            }
        } else {
            f64::INFINITY
        };
        let n = self.ac.nrows() as f64;
        // Never NaN (an overflowed norm times a zero one): such a point is not trustworthy.
        let sane = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        let lyapunov_condition = sane(lyapunov_condition);
        Ok(Conditioning {
            scaling: self.scaling,
            closed_loop_imbalance,
            lyapunov_condition,
            relative_error_estimate: sane(
                n * f64::EPSILON * lyapunov_condition * closed_loop_imbalance,
            ),
        })
    }

    /// J, ‖H‖₂ and the RMS of every cost output at `θ` (Table 3 reports these). With an
    /// infinite cost the RMS values are `+∞` too.
    pub fn report(&mut self, theta: &[f64]) -> Result<H2Report> {
        let j = self.cost_inner(theta)?;
        let stability = match &self.schur {
            Some(_) if j.is_finite() => self.current_stability(),
            _ => self.stability(theta)?,
        };
        let nz = self.plant.n_costs();
        let output_rms = if j.is_finite() {
            (0..nz)
                .map(|i| self.hyl.row(i).dot(&self.h.row(i)).max(0.0).sqrt())
                .collect()
        } else {
            vec![f64::INFINITY; nz]
        };
        let gain = self.structure.gain(theta)?;
        let conditioning = if all_finite(&self.ac) {
            self.conditioning(j.is_finite())?
        } else {
            // Ac overflowed at θ.
            Conditioning {
                scaling: self.scaling,
                closed_loop_imbalance: f64::INFINITY,
                lyapunov_condition: f64::INFINITY,
                relative_error_estimate: f64::INFINITY,
            }
        };
        Ok(H2Report {
            conditioning,
            cost: j,
            h2_norm: j.sqrt(),
            output_rms,
            abscissa: stability.abscissa,
            stable: stability.is_stable(),
            gain,
            values: self.structure.physical_values(theta),
        })
    }

    /// RMS values of extra (unweighted, physical) outputs `z_p = Cp x + Dp u` under the closed
    /// loop at `θ`: `z_p = (Cp + Dp F C2) x + Dp F D21 w`, RMS_i = `√((Cp + Dp F C2) L (·)ᵀ)_ii`
    /// (`+∞` for rows with white-noise feedthrough `Dp F D21 ≠ 0`, and all `+∞` when the loop is
    /// unstable). `Cp` is `q x n`, `Dp` is `q x n_controls`.
    pub fn output_rms(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
    ) -> Result<Vec<f64>> {
        let n = self.plant.n_states();
        let nu = self.plant.n_controls();
        if cp.ncols() != n {
            return Err(H2Error::DimensionMismatch {
                what: "Cp (extra outputs, q x n_states)",
                expected: format!("{}x{n}", cp.nrows()),
                got: format!("{}x{}", cp.nrows(), cp.ncols()),
            });
        }
        if dp.shape() != (cp.nrows(), nu) {
            return Err(H2Error::DimensionMismatch {
                what: "Dp (extra outputs, q x n_controls)",
                expected: format!("{}x{nu}", cp.nrows()),
                got: format!("{}x{}", dp.nrows(), dp.ncols()),
            });
        }
        for (what, m) in [("Cp", cp), ("Dp", dp)] {
            lti_core::check::finite(what, m)?;
        }
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(vec![f64::INFINITY; cp.nrows()]);
        }
        self.ensure_l()?;
        let dpf = dp * &self.f;
        // In the evaluator's coordinates (x = D x_b): Cp → Cp D.
        let cpc = match &self.balance_d {
            Some(d) => DMatrix::from_fn(cp.nrows(), n, |i, j| cp[(i, j)] * d[j]),
            None => cp.clone_owned(),
        } + &dpf * &self.work.c2;
        let feed = &dpf * &self.work.d21;
        let cpl = &cpc * &self.l;
        Ok((0..cp.nrows())
            .map(|i| {
                if feed.row(i).iter().any(|&v| v != 0.0) {
                    f64::INFINITY
                } else {
                    cpl.row(i).dot(&cpc.row(i)).max(0.0).sqrt()
                }
            })
            .collect())
    }
}

impl Objective for Evaluator<'_> {
    fn n_params(&self) -> usize {
        self.structure.n_params()
    }
    fn cost(&mut self, theta: &[f64]) -> Result<f64> {
        Evaluator::cost(self, theta)
    }
    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        Evaluator::cost_and_gradient(self, theta, grad)
    }
}

impl ClosedLoopStability for Evaluator<'_> {
    fn stability(&mut self, theta: &[f64]) -> Result<Stability> {
        Evaluator::stability(self, theta)
    }
}
