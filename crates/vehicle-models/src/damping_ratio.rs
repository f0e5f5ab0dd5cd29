//! "Front and rear share one damping ratio": the tie `c_a = 2 ζ √(k_a m_a)` with one `ζ` for
//! every axle `a` of a passive structure, a [`GainStructure`] that is nonlinear in its
//! parameters (`k_a`, the other parameters, and `ζ`), with its exact Jacobian.
//!
//! `m_a` is the axle's quarter-car sprung mass per corner: the static load its springs carry
//! ([`crate::spring_loads`], the wheel load less the unsprung weight) over `g`
//! ([`crate::GRAVITY`]), averaged over the axle's corners. `ζ = c / (2 √(k m))` is then the
//! damping ratio of the quarter car of that corner (body mass `m`, tyre rigid).

use crate::error::{invalid, Result};
use crate::limits::spring_loads;
use crate::model::{LinearVehicle, GRAVITY};
use crate::structure::PassiveStructure;
use nalgebra::DMatrix;
use structured_h2::{GainStructure, H2Error, LinearStructure, Transform};

/// A passive structure whose dampers follow `c_a = 2 ζ √(k_a m_a)` (module docs). Parameters:
/// those of the passive structure without its dampers, in order, then `zeta` (transform
/// `zeta_transform`). Build it with [`SharedDampingRatio::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct SharedDampingRatio {
    base: LinearStructure,
    /// Per base parameter: its outer index, or `None` for a tied damper.
    outer_of: Vec<Option<usize>>,
    /// Outer index → base index (for every outer parameter but `zeta`).
    kept: Vec<usize>,
    /// `(damper base index, spring base index, m_a)`.
    dampers: Vec<(usize, usize, f64)>,
    zeta: Transform,
}

impl SharedDampingRatio {
    /// Ties every damper `c<label>` of `ps` to its spring `k<label>` (the pairs of
    /// [`crate::passive_structure`], per axle or per wheel) with one damping ratio. Returns the
    /// structure and the start `θ` (the other parameters at `ps`'s nominal values, `ζ` the mean
    /// nominal damping ratio). Errors: a damper without its spring, a spring carrying no load.
    pub fn new(
        vehicle: &LinearVehicle,
        ps: &PassiveStructure,
        zeta_transform: Transform,
    ) -> Result<(Self, Vec<f64>)> {
        let params = ps.structure.parameters();
        let loads = spring_loads(vehicle);
        let mut outer_of = vec![None; params.len()];
        let mut kept = Vec::new();
        let mut dampers = Vec::new();
        let mut zetas = Vec::new();
        for (i, p) in params.iter().enumerate() {
            let is_damper =
                p.name.starts_with('c') && p.entries.iter().all(|&(r, c, _)| c == 2 * r + 1);
            if !is_damper {
                outer_of[i] = Some(kept.len());
                kept.push(i);
                continue;
            }
            let spring = format!("k{}", &p.name[1..]);
            let j = params
                .iter()
                .position(|q| q.name == spring)
                .ok_or_else(|| {
                    invalid(
                        "structure.tie_damping_ratio",
                        format!("damper `{}` has no spring `{spring}`", p.name),
                    )
                })?;
            let rows: Vec<usize> = p.entries.iter().map(|&(r, _, _)| r).collect();
            let m = rows.iter().map(|&r| loads[r]).sum::<f64>() / (rows.len() as f64 * GRAVITY);
            if !(m.is_finite() && m > 0.0) {
                return Err(invalid(
                    "structure.tie_damping_ratio",
                    format!("spring `{spring}` carries no static load (m = {m} kg)"),
                ));
            }
            let (k0, c0) = (ps.nominal_values[j], ps.nominal_values[i]);
            if k0 > 0.0 {
                zetas.push(c0 / (2.0 * (k0 * m).sqrt()));
            }
            dampers.push((i, j, m));
        }
        if dampers.is_empty() {
            return Err(invalid(
                "structure.tie_damping_ratio",
                "the structure has no damper to tie",
            ));
        }
        let zeta0 = zetas.iter().sum::<f64>() / zetas.len().max(1) as f64;
        let mut theta = Vec::with_capacity(kept.len() + 1);
        for &i in &kept {
            theta.push(params[i].transform.inverse(ps.nominal_values[i])?);
        }
        theta.push(zeta_transform.inverse(zeta0)?);
        Ok((
            Self {
                base: ps.structure.clone(),
                outer_of,
                kept,
                dampers,
                zeta: zeta_transform,
            },
            theta,
        ))
    }

    /// `θ` of the outer physical values (`k_a` and the other untied parameters in order, then
    /// `ζ`), by the inverse transforms. Errors: a wrong count, a value outside its transform's
    /// range.
    pub fn theta_from_values(&self, values: &[f64]) -> Result<Vec<f64>> {
        if values.len() != self.kept.len() + 1 {
            return Err(invalid(
                "structure.tie_damping_ratio",
                format!(
                    "{} values for {} parameters",
                    values.len(),
                    self.kept.len() + 1
                ),
            ));
        }
        Ok(self.inverse_transforms(values)?)
    }

    /// `θ` of `values` (`n_params` of them, checked by the callers) by the inverse transforms.
    fn inverse_transforms(&self, values: &[f64]) -> structured_h2::Result<Vec<f64>> {
        let params = self.base.parameters();
        let mut theta = Vec::with_capacity(values.len());
        for (i, (&b, &v)) in self.kept.iter().zip(values).enumerate() {
            theta.push(
                params[b]
                    .transform
                    .inverse(v)
                    .map_err(|e| named(e, i, &params[b].name))?,
            );
        }
        let z = self.kept.len();
        theta.push(
            self.zeta
                .inverse(values[z])
                .map_err(|e| named(e, z, "zeta"))?,
        );
        Ok(theta)
    }

    /// The parameters other than `ζ` (springs and the untied parameters, with their transforms
    /// and entries) as a linear structure whose `θ` is `θ[..n_params − 1]` of this one: for
    /// reading bounds ([`structured_h2::active_bounds`]) of the untied parameters.
    pub fn untied_part(&self) -> Result<LinearStructure> {
        let (m, p) = self.base.shape();
        let mut s = LinearStructure::new(m, p);
        for &b in &self.kept {
            let q = &self.base.parameters()[b];
            s.add(q.name.clone(), q.transform, q.entries.clone())?;
        }
        Ok(s)
    }

    /// The physical value of base parameter `i` at `θ`.
    fn base_value(&self, theta: &[f64], i: usize) -> f64 {
        let params = self.base.parameters();
        match self.outer_of[i] {
            Some(o) => params[i].transform.apply(theta[o]),
            None => {
                // Every base parameter without an outer index is a damper, whose spring has one.
                match self.dampers.iter().find(|d| d.0 == i) {
                    Some(&(_, j, m)) if self.outer_of[j].is_some() => {
                        let k = self.base_value(theta, j).max(0.0);
                        2.0 * self.zeta_value(theta) * (k * m).sqrt()
                    }
                    _ => 0.0,
                }
            }
        }
    }

    fn zeta_value(&self, theta: &[f64]) -> f64 {
        self.zeta.apply(theta[self.kept.len()])
    }

    /// `∂J/∂(physical value)` of base parameter `i`: `Σ coef ∂J/∂F[r, c]`.
    fn base_gradient(&self, i: usize, dj_df: &DMatrix<f64>) -> f64 {
        self.base.parameters()[i]
            .entries
            .iter()
            .map(|&(r, c, coef)| coef * dj_df[(r, c)])
            .sum()
    }

    /// The gradient with respect to the outer physical values (`k_a`, …, `ζ`).
    fn gradient_physical(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        for (o, &i) in self.kept.iter().enumerate() {
            grad[o] = self.base_gradient(i, dj_df);
        }
        let zeta = self.zeta_value(theta);
        let mut gz = 0.0;
        for &(ci, kj, m) in &self.dampers {
            let gc = self.base_gradient(ci, dj_df);
            let k = self.base_value(theta, kj).max(0.0);
            gz += gc * 2.0 * (k * m).sqrt();
            // ∂c/∂k = ζ √(m / k); at k = 0 (no spring, not a stable loop) taken as 0.
            if k > 0.0 {
                if let Some(o) = self.outer_of[kj] {
                    grad[o] += gc * zeta * (m / k).sqrt();
                }
            }
        }
        grad[self.kept.len()] = gz;
    }
}

impl GainStructure for SharedDampingRatio {
    fn n_params(&self) -> usize {
        self.kept.len() + 1
    }
    fn shape(&self) -> (usize, usize) {
        self.base.shape()
    }
    fn param_name(&self, i: usize) -> String {
        match self.kept.get(i) {
            Some(&b) => self.base.parameters()[b].name.clone(),
            None => "zeta".into(),
        }
    }
    fn gain_into(&self, theta: &[f64], f: &mut DMatrix<f64>) {
        f.copy_from(self.base.offset());
        for (i, p) in self.base.parameters().iter().enumerate() {
            let v = self.base_value(theta, i);
            for &(r, c, coef) in &p.entries {
                f[(r, c)] += coef * v;
            }
        }
    }
    fn pullback(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        self.gradient_physical(theta, dj_df, grad);
        for (o, &b) in self.kept.iter().enumerate() {
            grad[o] *= self.base.parameters()[b].transform.derivative(theta[o]);
        }
        let z = self.kept.len();
        grad[z] *= self.zeta.derivative(theta[z]);
    }
    fn physical_values(&self, theta: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .kept
            .iter()
            .map(|&b| self.base_value(theta, b))
            .collect();
        v.push(self.zeta_value(theta));
        v
    }
    fn physical_gradient(&self, theta: &[f64], dj_df: &DMatrix<f64>, grad: &mut [f64]) {
        self.gradient_physical(theta, dj_df, grad);
    }
    fn zero_is_stationary(&self, i: usize) -> bool {
        matches!(
            self.transform(i),
            Transform::Square | Transform::AtLeast { .. }
        )
    }
    fn transform(&self, i: usize) -> Transform {
        match self.kept.get(i) {
            Some(&b) => self.base.parameters()[b].transform,
            None => self.zeta,
        }
    }
    /// The values are those of [`GainStructure::physical_values`]: the untied parameters
    /// (springs `k_a`, ...) in order, then `ζ`. Errors: [`H2Error::ParameterCount`] for a wrong
    /// count, [`H2Error::InvalidParameters`] naming the parameter for a value outside its
    /// transform's range (a negative spring of a `θ²` parameter, `ζ` outside its interval).
    fn theta_from_values(&self, values: &[f64]) -> structured_h2::Result<Vec<f64>> {
        if values.len() != self.n_params() {
            return Err(H2Error::ParameterCount {
                expected: self.n_params(),
                got: values.len(),
            });
        }
        self.inverse_transforms(values)
    }
}

/// `e` with the index and name of the parameter whose value it rejects.
fn named(e: H2Error, index: usize, name: &str) -> H2Error {
    match e {
        H2Error::InvalidParameters(m) => {
            H2Error::InvalidParameters(format!("parameter {index} (`{name}`): {m}"))
        }
        other => other,
    }
}
