//! The passive (decentralized) gain structure of a model (eqs. 6-8, 28-31).

use crate::error::{invalid, Result};
use crate::model::LinearVehicle;
use crate::plant::VehiclePlant;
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
    build(vehicle, symmetry, transform, None)
}

/// Which absolute-velocity dampers a [`hook_structure`] adds to the passive elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HookDampers {
    /// A skyhook damper `csky<label>` per group: `u_i = … − csky · vbody_i`, a damper from the
    /// corner's body point to the inertial frame (the force `u` pushes the body up).
    pub sky: bool,
    /// A groundhook damper `cgnd<label>` per group: `u_i = … + cgnd · vwheel_i`, a damper from
    /// the wheel to the ground (the force `u` pushes the wheel down).
    pub ground: bool,
}

/// Share of a group's mean nominal damping a [`hook_structure`] damper starts at: a start
/// off `θ = 0`, where `g(θ) = θ²` has zero gradient.
pub const HOOK_START_FRACTION: f64 = 0.1;

/// The passive structure of `plant`'s vehicle ([`passive_structure`]) with, per corner group
/// (axle or wheel), a skyhook damper `csky<label>` after the group's passive parameters
/// and/or a groundhook damper `cgnd<label>` (after `csky`): e.g. `kf, cf, cskyf, kr, cr,
/// cskyr` for [`HookDampers::sky`] on a car with [`Symmetry::LeftRight`]. They drive the gain
/// entries of the absolute velocity measurements (coefficient −1 on `vbody <c>` for `csky`,
/// +1 on `vwheel <c>` for `cgnd`), so the plant must be built with
/// [`crate::PlantSpec::absolute_velocities`]. The structure is `nu x ny` of the plant. A
/// designed seat (a channel without contact) keeps its passive `kp_<seat>, cp_<seat>` only.
/// Nominal values: the passive ones, and [`HOOK_START_FRACTION`] of the group's nominal
/// damping for each hook damper (a start, not the vehicle's hardware: its nominal design has
/// none).
///
/// Errors: a plant without the absolute velocity measurements, or no hook damper asked for
/// ([`VehicleError::InvalidField`] `structure`).
pub fn hook_structure(
    plant: &VehiclePlant,
    symmetry: Symmetry,
    dampers: HookDampers,
    transform: Transform,
) -> Result<PassiveStructure> {
    if !(dampers.sky || dampers.ground) {
        return Err(invalid(
            "structure",
            "a skyhook or groundhook structure needs a skyhook or a groundhook damper",
        ));
    }
    let v = &plant.vehicle;
    if let Some(ch) = v
        .channels
        .iter()
        .enumerate()
        .find(|(i, c)| c.contact.is_some() && plant.absolute_velocity_measurements(*i).is_none())
        .map(|(_, c)| c)
    {
        return Err(invalid(
            "structure",
            format!(
                "skyhook and groundhook dampers feed back absolute velocities, but the plant \
                 has no measurement `vbody {}`: build it with `absolute_velocities = true`",
                ch.name
            ),
        ));
    }
    build(v, symmetry, transform, Some((plant, dampers)))
}

/// [`passive_structure`], with the hook dampers of `hooks` (then `nu x ny` of the plant).
fn build(
    vehicle: &LinearVehicle,
    symmetry: Symmetry,
    transform: Transform,
    hooks: Option<(&VehiclePlant, HookDampers)>,
) -> Result<PassiveStructure> {
    let nu = vehicle.n_channels();
    let ny = hooks.map_or(vehicle.n_measurements(), |(p, _)| p.plant.n_measurements());
    let mut s = LinearStructure::new(nu, ny);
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
        if let Some((plant, d)) = hooks {
            let c_nominal = idx
                .iter()
                .map(|&i| vehicle.channels[i].nominal_damping)
                .sum::<f64>()
                / cnt;
            let meas: Vec<(usize, (usize, usize))> = idx
                .iter()
                .filter_map(|&i| Some((i, plant.absolute_velocity_measurements(i)?)))
                .collect();
            for (on, prefix, coef) in [(d.sky, "csky", -1.0), (d.ground, "cgnd", 1.0)] {
                if !on || meas.is_empty() {
                    continue;
                }
                let col = |&(i, (b, w)): &(usize, (usize, usize))| {
                    (i, if prefix == "csky" { b } else { w }, coef)
                };
                s.add(
                    format!("{prefix}{label}"),
                    transform,
                    meas.iter().map(col).collect(),
                )?;
                nominal.push(HOOK_START_FRACTION * c_nominal);
            }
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
