//! Variances of extra outputs `z_p = Cp x + Dp u` and their exact gradients, on the cost's own
//! real Schur factorization (the constrained problems of [`crate::constrained`]).
//!
//! With `c_i = Cp_i + Dp_i F C2` the closed-loop row of output `i`, its variance under unit
//! white noise is `v_i = c_i L c_iᵀ` (`L` of eq. 27). It is the cost `J` of eq. (23) with `C1`
//! replaced by `Cp_i` and `D12` by `Dp_i`, so the Lagrange-multiplier argument of eqs. (22-27)
//! gives its gradient verbatim:
//!
//! ```text
//! Acᵀ K_i + K_i Ac + c_iᵀ c_i = 0
//! ∂v_i/∂F = 2 (B2ᵀ K_i + Dp_iᵀ c_i) L C2ᵀ + 2 B2ᵀ K_i Bc D21ᵀ
//! ```
//!
//! and a nonnegative combination `Σ w_i v_i` needs one adjoint solve with right-hand side
//! `Σ w_i c_iᵀ c_i = Hwᵀ Hw` (`Hw` the rows `√w_i c_i`). Everything stays in the Schur basis of
//! `Ac = V T V⁻¹`, as for the cost: no further factorization, no `n³` basis change.

use super::scaling::all_finite;
use super::Evaluator;
use crate::{H2Error, Result};
use lti_core::kernels::{gemm_into, gemm_nt_into, gemm_tn_into};
use nalgebra::DMatrix;

impl Evaluator<'_> {
    /// Checks `Cp` (`q x n`) and `Dp` (`q x n_controls`).
    fn check_outputs(&self, cp: &DMatrix<f64>, dp: &DMatrix<f64>) -> Result<()> {
        let n = self.plant.n_states();
        let nu = self.plant.n_controls();
        if cp.ncols() != n {
            return Err(H2Error::DimensionMismatch {
                what: "Cp (constrained outputs, q x n_states)",
                expected: format!("{}x{n}", cp.nrows()),
                got: format!("{}x{}", cp.nrows(), cp.ncols()),
            });
        }
        if dp.shape() != (cp.nrows(), nu) {
            return Err(H2Error::DimensionMismatch {
                what: "Dp (constrained outputs, q x n_controls)",
                expected: format!("{}x{nu}", cp.nrows()),
                got: format!("{}x{}", dp.nrows(), dp.ncols()),
            });
        }
        for (what, m) in [("Cp", cp), ("Dp", dp)] {
            lti_core::check::finite(what, m)?;
        }
        Ok(())
    }

    /// At a stable `θ` (after `cost_inner`): `H_p = (Cp + Dp F C2) V` (`q x n`), `Dp F` and
    /// the variances `v_i = (H_p Yl H_pᵀ)_ii` (`+∞` for rows with a white-noise feedthrough
    /// `Dp F D21 ≠ 0` or an overflow).
    fn closed_loop_outputs(
        &mut self,
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
    ) -> Result<(DMatrix<f64>, Vec<f64>)> {
        // The factorization is in the evaluator's coordinates (the balanced plant when
        // `Evaluator::new` balanced it, `x = D x_b`): `Cp → Cp D`, and the working plant's
        // `B2`, `C2`, `D21` below.
        let pl = &*self.work;
        let q = cp.nrows();
        let n = pl.n_states();
        let dpf = dp * &self.f;
        let mut cpc = match &self.balance_d {
            Some(d) => DMatrix::from_fn(q, n, |i, j| cp[(i, j)] * d[j]),
            None => cp.clone(),
        };
        gemm_into(&mut cpc, 1.0, &dpf, &pl.c2, 1.0)?;
        let feed = if self.has_d21 {
            Some(&dpf * &pl.d21)
        } else {
            None
        };
        let mut hp = DMatrix::zeros(q, n);
        let schur = self.schur.as_ref().expect("factored");
        schur.schur_basis_right(&cpc, &mut hp, &mut self.lyap_ws)?;
        let mut hyl = DMatrix::zeros(q, n);
        gemm_into(&mut hyl, 1.0, &hp, &self.yl, 0.0)?;
        let v = (0..q)
            .map(|i| {
                let fed = feed
                    .as_ref()
                    .is_some_and(|d| d.row(i).iter().any(|&x| x != 0.0));
                let vi = hyl.row(i).dot(&hp.row(i));
                if fed || !vi.is_finite() {
                    f64::INFINITY
                } else {
                    vi.max(0.0)
                }
            })
            .collect();
        Ok((hp, v))
    }

    /// Variances `v_i = E[z_p,i²]` of the outputs `z_p = Cp x + Dp u` at `θ` under unit white
    /// noise (the squares of [`Evaluator::output_rms`], computed in the Schur basis of the
    /// cost's factorization). All `+∞` when the loop is not stable; `+∞` for a row with a
    /// white-noise feedthrough `Dp F D21 ≠ 0`. Errors: shapes of `Cp` (`q x n_states`) and `Dp`
    /// (`q x n_controls`), non-finite entries, bad `θ`.
    pub fn output_variances(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
    ) -> Result<Vec<f64>> {
        self.check_outputs(cp, dp)?;
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(vec![f64::INFINITY; cp.nrows()]);
        }
        Ok(self.closed_loop_outputs(cp, dp)?.1)
    }

    /// `∂(Σ_i w_i v_i)/∂F` (`m x p`) for nonnegative `w` at the current stable point, from one
    /// adjoint Lyapunov solve (module docs). `hp` is `(Cp + Dp F C2) V`.
    fn weighted_gain_gradient(
        &mut self,
        hp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
        w: &[f64],
    ) -> Result<Option<DMatrix<f64>>> {
        let pl = &*self.work;
        let (n, m, p) = (pl.n_states(), pl.n_controls(), pl.n_measurements());
        let q = hp.nrows();
        let mut hw = hp.clone();
        let mut dpw = dp.clone();
        for i in 0..q {
            let s = w[i].sqrt();
            hw.row_mut(i).scale_mut(s);
            dpw.row_mut(i).scale_mut(s);
        }
        if !all_finite(&hw) {
            return Ok(None);
        }
        let schur = self.schur.as_ref().expect("factored");
        let mut yk = DMatrix::zeros(n, n);
        schur.solve_lyapunov_adjoint_schur(&hw, &mut yk, &mut self.lyap_ws)?;
        let mut g2 = DMatrix::zeros(n, m);
        let mut h2 = DMatrix::zeros(p, n);
        schur.schur_basis_left(&pl.b2, &mut g2, &mut self.lyap_ws)?;
        schur.schur_basis_right(&pl.c2, &mut h2, &mut self.lyap_ws)?;
        let mut mn1 = DMatrix::zeros(m, n);
        let mut djdf = DMatrix::zeros(m, p);
        // mn1 = (V⁻¹B2)ᵀ Yk_w (= B2ᵀ K_w V)
        gemm_tn_into(&mut mn1, 1.0, &g2, &yk, 0.0)?;
        let beta = if self.has_d21 {
            // 2 B2ᵀ K_w Bc D21ᵀ = 2 (B2ᵀ K_w V) (V⁻¹ Bc) D21ᵀ
            let mut mw = DMatrix::zeros(m, self.g.ncols());
            gemm_into(&mut mw, 1.0, &mn1, &self.g, 0.0)?;
            gemm_into(&mut djdf, 2.0, &mw, &self.d21t, 0.0)?;
            1.0
        } else {
            0.0
        };
        // mn1 += Σ w_i Dp_iᵀ c_i V;  ∂/∂F += 2 mn1 Yl (C2 V)ᵀ
        gemm_tn_into(&mut mn1, 1.0, &dpw, &hw, 1.0)?;
        let mut mn2 = DMatrix::zeros(m, n);
        gemm_into(&mut mn2, 1.0, &mn1, &self.yl, 0.0)?;
        gemm_nt_into(&mut djdf, 2.0, &mn2, &h2, beta)?;
        if let Some(lft) = &mut self.lft {
            // ∂/∂Φ → ∂/∂F through the algebraic loop (module `lft`).
            lft.pull_back(&mut djdf);
        }
        Ok(all_finite(&djdf).then_some(djdf))
    }

    /// Variances of `z_p = Cp x + Dp u` (as [`Evaluator::output_variances`]) and the gradient
    /// `∂(Σ_i w_i v_i)/∂θ` of a nonnegative combination, written into `grad`, from one adjoint
    /// Lyapunov solve on the cost's Schur factorization (module docs; the multiplier argument of
    /// eqs. 22-27). `w` has one weight per row, each finite and `≥ 0`. When the loop is not
    /// stable, or a row with `w_i > 0` has an infinite variance, `grad` is zeroed. Allocates
    /// its temporaries (not on the unconstrained cost path).
    pub fn weighted_output_variance_gradient(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
        w: &[f64],
        grad: &mut [f64],
    ) -> Result<Vec<f64>> {
        self.weighted_output_variance_gradient_in(theta, cp, dp, w, grad, false)
    }

    /// [`Evaluator::weighted_output_variance_gradient`] with the gradient in the structure's
    /// physical values (`∂(Σ_i w_i v_i)/∂p`, [`crate::GainStructure::physical_gradient`]), defined also
    /// where a parameter's map is stationary (on a bound): the constrained solver's optimality
    /// test ([`crate::kkt`]).
    pub fn weighted_output_variance_physical_gradient(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
        w: &[f64],
        grad: &mut [f64],
    ) -> Result<Vec<f64>> {
        self.weighted_output_variance_gradient_in(theta, cp, dp, w, grad, true)
    }

    fn weighted_output_variance_gradient_in(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
        w: &[f64],
        grad: &mut [f64],
        physical: bool,
    ) -> Result<Vec<f64>> {
        self.check_outputs(cp, dp)?;
        let np = self.structure.n_params();
        if grad.len() != np {
            return Err(H2Error::ParameterCount {
                expected: np,
                got: grad.len(),
            });
        }
        if w.len() != cp.nrows() {
            return Err(H2Error::DimensionMismatch {
                what: "output weights (one per row of Cp)",
                expected: cp.nrows().to_string(),
                got: w.len().to_string(),
            });
        }
        if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(H2Error::InvalidParameters(format!(
                "output weight {i} is {}, must be finite and >= 0",
                w[i]
            )));
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(vec![f64::INFINITY; cp.nrows()]);
        }
        let (hp, v) = self.closed_loop_outputs(cp, dp)?;
        if v.iter().zip(w).any(|(vi, wi)| *wi > 0.0 && !vi.is_finite())
            || w.iter().all(|&x| x == 0.0)
        {
            return Ok(v);
        }
        if let Some(djdf) = self.weighted_gain_gradient(&hp, dp, w)? {
            if physical {
                self.structure.physical_gradient(theta, &djdf, grad);
            } else {
                self.structure.pullback(theta, &djdf, grad);
            }
        }
        Ok(v)
    }

    /// Variances of `z_p = Cp x + Dp u` and each one's gradient `∂v_i/∂θ` (row `i` of the
    /// returned `q x n_params` matrix; one adjoint solve per output on the cost's
    /// factorization). `None` when the loop is not stable at `θ`; a row with an infinite
    /// variance gets a zero gradient row.
    pub fn output_variances_and_gradients(
        &mut self,
        theta: &[f64],
        cp: &DMatrix<f64>,
        dp: &DMatrix<f64>,
    ) -> Result<Option<(Vec<f64>, DMatrix<f64>)>> {
        self.check_outputs(cp, dp)?;
        let j = self.cost_inner(theta)?;
        if !j.is_finite() {
            return Ok(None);
        }
        let (hp, v) = self.closed_loop_outputs(cp, dp)?;
        let q = cp.nrows();
        let np = self.structure.n_params();
        let mut grads = DMatrix::zeros(q, np);
        let mut gi = vec![0.0; np];
        for i in 0..q {
            if !v[i].is_finite() {
                continue;
            }
            let mut w = vec![0.0; q];
            w[i] = 1.0;
            if let Some(djdf) = self.weighted_gain_gradient(&hp, dp, &w)? {
                self.structure.pullback(theta, &djdf, &mut gi);
                for (k, g) in gi.iter().enumerate() {
                    grads[(i, k)] = *g;
                }
            }
        }
        Ok(Some((v, grads)))
    }
}
