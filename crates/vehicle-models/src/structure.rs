//! The passive (decentralized) gain structure of a model (eqs. 6-8, 28-31).

use crate::error::Result;
use crate::model::LinearVehicle;
use serde::{Deserialize, Serialize};
use structured_h2::{LinearStructure, Transform};

/// How passive parameters are tied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Symmetry {
    /// One stiffness and one damping per axle, shared by all its corners (left = right,
    /// eq. 8), and one inertance per axle with inerters. Names `k<axle>`, `c<axle>`
    /// (`b<axle>`) with axle labels `""` (one axle), `f, r` (two: the
    /// paper's `kf, cf, kr, cr`), `f, m, r` (three), `1, 2, …` (more).
    #[default]
    LeftRight,
    /// One stiffness and one damping per corner (eq. 7), and one inertance per corner with an
    /// inerter: names `k<corner>`, `c<corner>` (e.g. `kfl`, `cfl`), `b<corner>`.
    PerWheel,
}

/// A passive gain structure with the nominal parameter values of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveStructure {
    /// `F(θ)` (`nu x ny`): parameter `k…` drives `F[i, 2i]`, `c…` drives `F[i, 2i+1]` and
    /// `b…` (the inerters) `F[i, j]`, `j` the channel's `d̈` measurement
    /// ([`LinearVehicle::acceleration_measurement`]), for each channel `i` of its group.
    pub structure: LinearStructure,
    /// Physical nominal values (N/m, N s/m, kg) in parameter order (for a tied group: the mean
    /// of the corners' nominal values).
    pub nominal_values: Vec<f64>,
}

impl PassiveStructure {
    /// Parameter names in order.
    pub fn names(&self) -> Vec<String> {
        self.structure
            .parameters()
            .iter()
            .map(|p| p.name.clone())
            .collect()
    }
    /// `θ` of the nominal values (inverse transforms).
    pub fn nominal_theta(&self) -> Result<Vec<f64>> {
        Ok(self.structure.theta_from_values(&self.nominal_values)?)
    }
}

/// Label of axle `a` of `n` used in parameter names (see [`Symmetry::LeftRight`]).
pub fn axle_label(a: usize, n: usize) -> String {
    match (n, a) {
        (1, _) => String::new(),
        (2, 0) => "f".into(),
        (2, _) => "r".into(),
        (3, 0) => "f".into(),
        (3, 1) => "m".into(),
        (3, _) => "r".into(),
        _ => format!("{}", a + 1),
    }
}

/// The passive structure of `vehicle`: per axle `[k, c]` (or per wheel), followed by `b`
/// (inertance, kg) for an axle (or wheel) whose corners have inerters (a tied `b` drives the
/// corners of the axle that have one), then per designed seat (a channel without contact) `[kp_<seat>, cp_<seat>]`, each parameter with
/// `transform`. [`Transform::Square`] (`g(θ) = θ²`, nonnegative values, section 3.2) is the
/// usual choice: [`passive_structure_default`].
pub fn passive_structure(
    vehicle: &LinearVehicle,
    symmetry: Symmetry,
    transform: Transform,
) -> Result<PassiveStructure> {
    let nu = vehicle.n_channels();
    let mut s = LinearStructure::new(nu, vehicle.n_measurements());
    let mut nominal = Vec::new();
    let mut groups: Vec<(String, Vec<usize>)> = match symmetry {
        Symmetry::PerWheel => vehicle
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.contact.is_some())
            .map(|(i, c)| (c.name.clone(), vec![i]))
            .collect(),
        Symmetry::LeftRight => {
            let na = vehicle.n_axles();
            (0..na)
                .map(|a| {
                    (
                        axle_label(a, na),
                        (0..nu)
                            .filter(|&i| {
                                vehicle.channels[i].axle == a
                                    && vehicle.channels[i].contact.is_some()
                            })
                            .collect::<Vec<_>>(),
                    )
                })
                .filter(|(_, g)| !g.is_empty())
                .collect()
        }
    };
    // Designed seats (channels without contact): `kp_<seat>`, `cp_<seat>` each.
    groups.extend(
        vehicle
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.contact.is_none())
            .map(|(i, c)| (format!("p_{}", c.name), vec![i])),
    );
    for (label, idx) in groups {
        let cnt = idx.len() as f64;
        s.add(
            format!("k{label}"),
            transform,
            idx.iter().map(|&i| (i, 2 * i, 1.0)).collect(),
        )?;
        nominal.push(
            idx.iter()
                .map(|&i| vehicle.channels[i].nominal_stiffness)
                .sum::<f64>()
                / cnt,
        );
        s.add(
            format!("c{label}"),
            transform,
            idx.iter().map(|&i| (i, 2 * i + 1, 1.0)).collect(),
        )?;
        nominal.push(
            idx.iter()
                .map(|&i| vehicle.channels[i].nominal_damping)
                .sum::<f64>()
                / cnt,
        );
        let inerters: Vec<(usize, usize, f64)> = idx
            .iter()
            .filter_map(|&i| {
                let j = vehicle.acceleration_measurement(i)?;
                Some((i, j, vehicle.channels[i].nominal_inertance?))
            })
            .collect();
        if !inerters.is_empty() {
            s.add(
                format!("b{label}"),
                transform,
                inerters.iter().map(|&(i, j, _)| (i, j, 1.0)).collect(),
            )?;
            nominal.push(inerters.iter().map(|e| e.2).sum::<f64>() / inerters.len() as f64);
        }
    }
    Ok(PassiveStructure {
        structure: s,
        nominal_values: nominal,
    })
}

/// [`passive_structure`] with [`Transform::Square`].
pub fn passive_structure_default(
    vehicle: &LinearVehicle,
    symmetry: Symmetry,
) -> Result<PassiveStructure> {
    passive_structure(vehicle, symmetry, Transform::Square)
}
