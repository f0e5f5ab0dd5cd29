//! A nonlinear gain structure whose entries are sums of monomials of the physical parameters:
//!
//! ```text
//! F(θ)[r, c] = F0[r, c] + Σ_(terms t at (r, c)) coeff_t · Π_j p_j^(e_tj),   p_j = g_j(θ_j)
//! ```
//!
//! with each `g_j` a [`Transform`] (free, `θ²`, interval eq. 36, at least, fixed). One parameter
//! may appear in any number of terms (ties: left and right mounts sharing one stiffness) and with
//! any integer exponent (ratios `k / c`, products `k c`). The structure knows nothing about what
//! the parameters mean.
//!
//! The chain rule is exact: with `P_t = coeff_t Π_j p_j^(e_tj)`,
//! `∂J/∂p_j = Σ_t (∂J/∂F)[r_t, c_t] · coeff_t · e_tj · p_j^(e_tj − 1) · Π_(i≠j) p_i^(e_ti)`
//! ([`GainStructure::physical_gradient`], computed without dividing by `p_j`, so defined at
//! `p_j = 0` for nonnegative exponents) and `∂J/∂θ_j = g_j'(θ_j) ∂J/∂p_j`
//! ([`GainStructure::pullback`]).
//!
//! ```
//! use nalgebra::DMatrix;
//! use structured_h2::{GainStructure, MonomialStructure, Transform};
//!
//! // F = [k, c, k / c]: a spring-damper channel and a first-order node's ratio gain.
//! let mut s = MonomialStructure::new(2, 2);
//! let k = s.add_parameter("k", Transform::Square)?;
//! let c = s.add_parameter("c", Transform::AtLeast { lo: 1.0 })?;
//! s.add_term(0, 0, 1.0, &[(k, 1)])?;
//! s.add_term(0, 1, 1.0, &[(c, 1)])?;
//! s.add_term(1, 0, 1.0, &[(k, 1), (c, -1)])?;
//! let theta = s.theta_from_values(&[4.0, 2.0])?;
//! let f = s.gain(&theta)?;
//! assert!((f[(1, 0)] - 2.0).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::structure::{GainStructure, Transform};
use crate::{H2Error, Result};
use nalgebra::DMatrix;

/// One named parameter of a [`MonomialStructure`]: its name and the map `θ_j ↦ p_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct MonomialParameter {
    /// Name (for reports, unique within the structure).
    pub name: String,
    /// Map from `θ_j` to the physical value `p_j`.
    pub transform: Transform,
}

/// One term `coeff · Π_j p_j^(e_j)` added to the entry `F[row, col]`.
#[derive(Debug, Clone, PartialEq)]
pub struct MonomialTerm {
    /// Row of `F` (the control).
    pub row: usize,
    /// Column of `F` (the measurement).
    pub col: usize,
    /// Constant factor.
    pub coeff: f64,
    /// `(parameter index, exponent)`, each parameter at most once, exponents nonzero.
    pub factors: Vec<(usize, i32)>,
}

/// `F(θ) = F0 + Σ_terms coeff · Π_j g_j(θ_j)^(e_j)` (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct MonomialStructure {
    m: usize,
    p: usize,
    offset: DMatrix<f64>,
    params: Vec<MonomialParameter>,
    terms: Vec<MonomialTerm>,
}

impl MonomialStructure {
    /// An empty structure for `m x p` gains (`F = 0`).
    pub fn new(m: usize, p: usize) -> Self {
        Self {
            m,
            p,
            offset: DMatrix::zeros(m, p),
            params: Vec::new(),
            terms: Vec::new(),
        }
    }

    /// Sets the constant part `F0` (`m x p`, finite).
    pub fn with_offset(mut self, f0: DMatrix<f64>) -> Result<Self> {
        self.set_offset(f0)?;
        Ok(self)
    }

    /// Replaces the constant part `F0` (`m x p`, finite).
    pub fn set_offset(&mut self, f0: DMatrix<f64>) -> Result<()> {
        if f0.shape() != (self.m, self.p) || f0.iter().any(|v| !v.is_finite()) {
            return Err(H2Error::InvalidStructure(format!(
                "offset F0 is {}x{} (or not finite), expected a finite {}x{} matrix",
                f0.nrows(),
                f0.ncols(),
                self.m,
                self.p
            )));
        }
        self.offset = f0;
        Ok(())
    }

    /// Adds a parameter and returns its index. The name must be new; an interval needs finite
    /// `lo < hi` and a finite nonzero `α`, an at-least bound a finite `lo`.
    pub fn add_parameter(
        &mut self,
        name: impl Into<String>,
        transform: Transform,
    ) -> Result<usize> {
        let name = name.into();
        if let Some(first) = self.params.iter().position(|p| p.name == name) {
            return Err(H2Error::InvalidStructure(format!(
                "parameter {} `{name}` has the name of parameter {first}: names must be unique",
                self.params.len()
            )));
        }
        match transform {
            Transform::Interval { lo, hi, alpha }
                if !(lo.is_finite()
                    && hi.is_finite()
                    && lo < hi
                    && alpha.is_finite()
                    && alpha != 0.0) =>
            {
                return Err(H2Error::InvalidStructure(format!(
                    "parameter `{name}`: interval transform needs finite lo < hi and a finite \
                     nonzero alpha, got lo = {lo}, hi = {hi}, alpha = {alpha}"
                )));
            }
            Transform::AtLeast { lo } if !lo.is_finite() => {
                return Err(H2Error::InvalidStructure(format!(
                    "parameter `{name}`: lower bound {lo} is not finite"
                )));
            }
            _ => {}
        }
        self.params.push(MonomialParameter { name, transform });
        Ok(self.params.len() - 1)
    }

    /// Adds `coeff · Π p_j^(e_j)` to `F[row, col]`. The entry must lie inside the gain, `coeff`
    /// be finite, every parameter index exist, appear once and have a nonzero exponent. A term
    /// with no factor is a constant: it is added to the offset.
    pub fn add_term(
        &mut self,
        row: usize,
        col: usize,
        coeff: f64,
        factors: &[(usize, i32)],
    ) -> Result<()> {
        if row >= self.m || col >= self.p || !coeff.is_finite() {
            return Err(H2Error::InvalidStructure(format!(
                "term ({row}, {col}, {coeff}) is outside the {}x{} gain or not finite",
                self.m, self.p
            )));
        }
        for (k, &(j, e)) in factors.iter().enumerate() {
            if j >= self.params.len() || e == 0 || factors[..k].iter().any(|&(i, _)| i == j) {
                return Err(H2Error::InvalidStructure(format!(
                    "term at ({row}, {col}): factor (parameter {j}, exponent {e}) refers to no \
                     parameter, repeats one, or has a zero exponent"
                )));
            }
        }
        if factors.is_empty() {
            self.offset[(row, col)] += coeff;
        } else {
            self.terms.push(MonomialTerm {
                row,
                col,
                coeff,
                factors: factors.to_vec(),
            });
        }
        Ok(())
    }

    /// The constant part `F0`.
    pub fn offset(&self) -> &DMatrix<f64> {
        &self.offset
    }

    /// The parameters, in order.
    pub fn parameters(&self) -> &[MonomialParameter] {
        &self.params
    }

    /// The terms, in the order they were added.
    pub fn terms(&self) -> &[MonomialTerm] {
        &self.terms
    }

    /// Physical values `p_j = g_j(θ_j)`.
    pub fn values(&self, theta: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(theta)
            .map(|(p, &t)| p.transform.apply(t))
            .collect()
    }

    /// `θ` from physical values (inverse transforms, principal branches).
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
            .map(|(p, &v)| {
                p.transform
                    .inverse(v)
                    .map_err(|e| H2Error::InvalidParameters(format!("parameter `{}`: {e}", p.name)))
            })
            .collect()
    }

    /// `Π_j p_j^(e_j)` over the factors of `term`, leaving out factor `skip` (by position).
    fn product(term: &MonomialTerm, values: &[f64], skip: Option<usize>) -> f64 {
        term.factors
            .iter()
            .enumerate()
            .filter(|&(k, _)| Some(k) != skip)
            .map(|(_, &(j, e))| values[j].powi(e))
            .product()
    }

    /// Writes `∂J/∂p` into `grad` given the physical values.
    fn gradient_in_values(&self, values: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        grad.iter_mut().for_each(|g| *g = 0.0);
        for t in &self.terms {
            let d = dj_df[(t.row, t.col)] * t.coeff;
            if d == 0.0 {
                continue;
            }
            for (k, &(j, e)) in t.factors.iter().enumerate() {
                let own = f64::from(e) * values[j].powi(e - 1);
                grad[j] += d * own * Self::product(t, values, Some(k));
            }
        }
    }
}

impl GainStructure for MonomialStructure {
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
        let values = self.values(theta);
        for t in &self.terms {
            f[(t.row, t.col)] += t.coeff * Self::product(t, &values, None);
        }
    }
    fn pullback(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        let values = self.values(theta);
        self.gradient_in_values(&values, dj_df, grad);
        for ((p, &t), g) in self.params.iter().zip(theta).zip(grad.iter_mut()) {
            *g *= p.transform.derivative(t);
        }
    }
    fn physical_values(&self, theta: &[f64]) -> Vec<f64> {
        self.values(theta)
    }
    fn physical_gradient(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        let values = self.values(theta);
        self.gradient_in_values(&values, dj_df, grad);
    }
    fn zero_is_stationary(&self, i: usize) -> bool {
        self.params
            .get(i)
            .is_some_and(|p| matches!(p.transform, Transform::Square | Transform::AtLeast { .. }))
    }
    fn transform(&self, i: usize) -> Transform {
        self.params.get(i).map_or(Transform::Free, |p| p.transform)
    }
    fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        MonomialStructure::theta_from_values(self, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `J(F) = Σ W ∘ F + ½ Σ (F ∘ F)` so that `∂J/∂F = W + F`.
    fn cost(s: &MonomialStructure, theta: &[f64], w: &DMatrix<f64>) -> (f64, DMatrix<f64>) {
        let f = s.gain(theta).unwrap();
        let j = w.component_mul(&f).sum() + 0.5 * f.component_mul(&f).sum();
        (j, w + &f)
    }

    fn sample() -> MonomialStructure {
        let mut s = MonomialStructure::new(2, 3);
        let k = s.add_parameter("k", Transform::Square).unwrap();
        let c = s
            .add_parameter("c", Transform::AtLeast { lo: 0.5 })
            .unwrap();
        let b = s
            .add_parameter(
                "b",
                Transform::Interval {
                    lo: 1.0,
                    hi: 3.0,
                    alpha: 0.7,
                },
            )
            .unwrap();
        let g = s.add_parameter("g", Transform::Free).unwrap();
        let h = s.add_parameter("h", Transform::Fixed).unwrap();
        s.add_term(0, 0, 1.0, &[(k, 1)]).unwrap();
        s.add_term(0, 1, 2.0, &[(c, 1)]).unwrap();
        s.add_term(1, 0, -1.5, &[(k, 1), (c, -1)]).unwrap();
        s.add_term(1, 1, 0.3, &[(b, 2), (g, 1)]).unwrap();
        s.add_term(1, 2, 1.0, &[(k, 1), (h, -2)]).unwrap();
        s.add_term(0, 0, 0.5, &[(k, 1)]).unwrap(); // a tie: k drives (0, 0) twice
        s.add_term(0, 2, 4.0, &[]).unwrap(); // a constant
        s
    }

    #[test]
    fn pullback_and_physical_gradient_match_finite_differences() {
        let s = sample();
        let w = DMatrix::from_row_slice(2, 3, &[0.3, -1.1, 0.4, 2.0, -0.7, 1.3]);
        for theta in [
            vec![1.3, 0.8, 0.4, -0.9, 1.7],
            vec![-0.6, 1.9, -1.1, 2.2, 0.8],
        ] {
            let (_, dj_df) = cost(&s, &theta, &w);
            let mut grad = vec![0.0; 5];
            s.pullback(&theta, &dj_df, &mut grad);
            for i in 0..5 {
                let h = 1e-6 * theta[i].abs().max(1.0);
                let (mut tp, mut tm) = (theta.clone(), theta.clone());
                tp[i] += h;
                tm[i] -= h;
                let fd = (cost(&s, &tp, &w).0 - cost(&s, &tm, &w).0) / (2.0 * h);
                let fd = if i == 4 { 0.0 } else { fd }; // fixed: zero derivative
                assert!(
                    (grad[i] - fd).abs() <= 1e-7 * (1.0 + fd.abs()),
                    "θ{i}: {} vs {fd}",
                    grad[i]
                );
            }
            // Physical gradient: differences in p (through θ_from_values).
            let values = s.values(&theta);
            let mut pg = vec![0.0; 5];
            s.physical_gradient(&theta, &dj_df, &mut pg);
            for i in 0..4 {
                let h = 1e-6 * values[i].abs().max(1.0);
                let (mut vp, mut vm) = (values.clone(), values.clone());
                vp[i] += h;
                vm[i] -= h;
                let jp = cost(&s, &s.theta_from_values(&vp).unwrap(), &w).0;
                let jm = cost(&s, &s.theta_from_values(&vm).unwrap(), &w).0;
                let fd = (jp - jm) / (2.0 * h);
                assert!(
                    (pg[i] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "p{i}: {} vs {fd}",
                    pg[i]
                );
            }
        }
    }

    #[test]
    fn gain_values_and_inverse() {
        let s = sample();
        let v = [4.0, 2.0, 2.0, -1.0, 0.5];
        let theta = s.theta_from_values(&v).unwrap();
        let back = s.physical_values(&theta);
        for (a, b) in v.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12);
        }
        let f = s.gain(&theta).unwrap();
        assert!((f[(0, 0)] - 6.0).abs() < 1e-12);
        assert!((f[(0, 1)] - 4.0).abs() < 1e-12);
        assert!((f[(0, 2)] - 4.0).abs() < 1e-12);
        assert!((f[(1, 0)] + 3.0).abs() < 1e-12);
        assert!((f[(1, 1)] + 1.2).abs() < 1e-12);
        assert!((f[(1, 2)] - 16.0).abs() < 1e-12);
        assert!(s.zero_is_stationary(0) && s.zero_is_stationary(1) && !s.zero_is_stationary(3));
        assert_eq!(s.transform(4), Transform::Fixed);
    }

    #[test]
    fn physical_gradient_is_defined_at_zero() {
        let mut s = MonomialStructure::new(1, 1);
        let k = s.add_parameter("k", Transform::Square).unwrap();
        s.add_term(0, 0, 3.0, &[(k, 1)]).unwrap();
        let mut g = [0.0];
        s.physical_gradient(&[0.0], &DMatrix::from_element(1, 1, 2.0), &mut g);
        assert_eq!(g[0], 6.0);
        s.pullback(&[0.0], &DMatrix::from_element(1, 1, 2.0), &mut g);
        assert_eq!(g[0], 0.0);
    }

    #[test]
    fn invalid_inputs_are_errors() {
        let mut s = MonomialStructure::new(1, 1);
        let k = s.add_parameter("k", Transform::Square).unwrap();
        assert!(s.add_parameter("k", Transform::Free).is_err());
        assert!(s
            .add_parameter(
                "i",
                Transform::Interval {
                    lo: 2.0,
                    hi: 1.0,
                    alpha: 1.0
                }
            )
            .is_err());
        assert!(s.add_term(1, 0, 1.0, &[(k, 1)]).is_err());
        assert!(s.add_term(0, 0, 1.0, &[(k, 0)]).is_err());
        assert!(s.add_term(0, 0, 1.0, &[(k, 1), (k, 1)]).is_err());
        assert!(s.add_term(0, 0, 1.0, &[(7, 1)]).is_err());
        assert!(s.add_term(0, 0, f64::NAN, &[(k, 1)]).is_err());
        assert!(s.theta_from_values(&[-1.0]).is_err());
        assert!(s.clone().with_offset(DMatrix::zeros(2, 1)).is_err());
    }
}
