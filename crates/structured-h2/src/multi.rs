//! Multi-model objective `J(θ) = Σ_k w_k J_k(θ)`: one gain structure shared by several plants
//! (e.g. one passive suspension for several speeds or road classes).

use crate::evaluator::{Evaluator, Objective};
use crate::stability::{ClosedLoopStability, Stability};
use crate::structure::GainStructure;
use crate::{H2Error, Result};
use lti_core::GeneralizedPlant;

/// A weighted sum of structured H2 costs over plants with the same `(n_controls,
/// n_measurements)`, sharing one structure. One [`Evaluator`] (with its workspaces) per plant;
/// the gradient is `Σ_k w_k ∂J_k/∂θ`. The cost is `+∞` as soon as one model with a positive
/// weight is not stabilized (later models are then not evaluated).
pub struct MultiModel<'a> {
    structure: &'a dyn GainStructure,
    evaluators: Vec<Evaluator<'a>>,
    weights: Vec<f64>,
    grad_k: Vec<f64>,
}

impl std::fmt::Debug for MultiModel<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MultiModel")
            .field("evaluators", &self.evaluators)
            .field("weights", &self.weights)
            .finish_non_exhaustive()
    }
}

impl<'a> MultiModel<'a> {
    /// Builds the objective from `(plant, weight)` pairs. Errors: no model, a weight that is
    /// negative or not finite, all weights zero ([`H2Error::InvalidModel`] naming the model), and
    /// the errors of [`Evaluator::new`] for each plant.
    pub fn new(
        models: &[(&'a GeneralizedPlant, f64)],
        structure: &'a dyn GainStructure,
    ) -> Result<Self> {
        if models.is_empty() {
            return Err(H2Error::InvalidModel {
                index: 0,
                reason: "no models given".into(),
            });
        }
        let mut evaluators = Vec::with_capacity(models.len());
        let mut weights = Vec::with_capacity(models.len());
        for (index, &(plant, w)) in models.iter().enumerate() {
            if !(w.is_finite() && w >= 0.0) {
                return Err(H2Error::InvalidModel {
                    index,
                    reason: format!("weight {w} must be finite and nonnegative"),
                });
            }
            let ev = Evaluator::new(plant, structure).map_err(|e| match e {
                H2Error::DimensionMismatch { .. } | H2Error::UnsupportedPlant(_) => {
                    H2Error::InvalidModel {
                        index,
                        reason: e.to_string(),
                    }
                }
                other => other,
            })?;
            evaluators.push(ev);
            weights.push(w);
        }
        if weights.iter().all(|&w| w == 0.0) {
            return Err(H2Error::InvalidModel {
                index: 0,
                reason: "all weights are zero".into(),
            });
        }
        Ok(Self {
            structure,
            evaluators,
            weights,
            grad_k: vec![0.0; structure.n_params()],
        })
    }

    /// Number of models.
    pub fn n_models(&self) -> usize {
        self.evaluators.len()
    }

    /// The plant of model `k` (panics when `k >= n_models()`).
    pub fn plant(&self, k: usize) -> &'a GeneralizedPlant {
        self.evaluators[k].plant()
    }

    /// The weights `w_k`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The shared gain structure.
    pub fn gain_structure(&self) -> &'a dyn GainStructure {
        self.structure
    }

    /// The per-model evaluators (e.g. for [`Evaluator::report`] at the optimum).
    pub fn evaluators_mut(&mut self) -> &mut [Evaluator<'a>] {
        &mut self.evaluators
    }

    /// `J(θ) = Σ_k w_k J_k` and `∂J/∂p` in the structure's physical values
    /// ([`Evaluator::cost_and_physical_gradient`] summed with the weights).
    pub fn cost_and_physical_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.cost_and_gradient_in(theta, grad, true)
    }

    /// The weighted cost and its gradient in `θ` or (`physical`) in the physical values.
    pub(crate) fn cost_and_gradient_in(
        &mut self,
        theta: &[f64],
        grad: &mut [f64],
        physical: bool,
    ) -> Result<f64> {
        if grad.len() != self.grad_k.len() {
            return Err(H2Error::ParameterCount {
                expected: self.grad_k.len(),
                got: grad.len(),
            });
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        let mut total = 0.0;
        for (ev, &w) in self.evaluators.iter_mut().zip(&self.weights) {
            if w == 0.0 {
                continue;
            }
            let j = if physical {
                ev.cost_and_physical_gradient(theta, &mut self.grad_k)?
            } else {
                ev.cost_and_gradient(theta, &mut self.grad_k)?
            };
            if !j.is_finite() {
                grad.iter_mut().for_each(|g| *g = 0.0);
                return Ok(f64::INFINITY);
            }
            total += w * j;
            for (g, gk) in grad.iter_mut().zip(&self.grad_k) {
                *g += w * gk;
            }
        }
        Ok(total)
    }

    /// The natural sizes of the parameters ([`Evaluator::natural_scales`]): the smallest
    /// positive one over the models with a positive weight.
    pub fn natural_scales(&self, theta: &[f64]) -> Result<Vec<f64>> {
        let mut out: Option<Vec<f64>> = None;
        for (ev, &w) in self.evaluators.iter().zip(&self.weights) {
            if w == 0.0 {
                continue;
            }
            let n = ev.natural_scales(theta)?;
            out = Some(match out {
                None => n,
                Some(o) => o
                    .into_iter()
                    .zip(n)
                    .map(|(a, b)| match (a > 0.0, b > 0.0) {
                        (true, true) => a.min(b),
                        (true, false) => a,
                        _ => b,
                    })
                    .collect(),
            });
        }
        Ok(out.unwrap_or_else(|| vec![0.0; self.structure.n_params()]))
    }

    /// The individual costs `J_k(θ)` (unweighted).
    pub fn costs(&mut self, theta: &[f64]) -> Result<Vec<f64>> {
        self.evaluators.iter_mut().map(|e| e.cost(theta)).collect()
    }
}

impl Objective for MultiModel<'_> {
    fn n_params(&self) -> usize {
        self.structure.n_params()
    }

    fn cost(&mut self, theta: &[f64]) -> Result<f64> {
        let mut total = 0.0;
        for (ev, &w) in self.evaluators.iter_mut().zip(&self.weights) {
            if w == 0.0 {
                continue;
            }
            let j = ev.cost(theta)?;
            if !j.is_finite() {
                return Ok(f64::INFINITY);
            }
            total += w * j;
        }
        Ok(total)
    }

    fn cost_and_gradient(&mut self, theta: &[f64], grad: &mut [f64]) -> Result<f64> {
        self.cost_and_gradient_in(theta, grad, false)
    }
}

impl ClosedLoopStability for MultiModel<'_> {
    /// The least stable model with a positive weight (largest [`Stability::excess`]).
    fn stability(&mut self, theta: &[f64]) -> Result<Stability> {
        let mut worst: Option<Stability> = None;
        for (ev, &w) in self.evaluators.iter_mut().zip(&self.weights) {
            if w > 0.0 {
                let s = ev.stability(theta)?;
                if worst.is_none_or(|b| s.excess() > b.excess() || s.excess().is_nan()) {
                    worst = Some(s);
                }
            }
        }
        // `new` rejects all-zero weights, so some model has a positive weight.
        Ok(worst.unwrap_or_else(Stability::overflowed))
    }
}
