//! Design limits of a vehicle: hard RMS constraints on named physical outputs (issue 16,
//! part 2) and static-deflection (sag) bounds on the springs (part 3), in the terms of
//! `structured_h2`'s [`RmsConstraint`] and [`structured_h2::Transform::AtLeast`].
//!
//! - Outputs are named as in [`crate::VehiclePlant::physical`]: `deflection[<corner>]` (m),
//!   `tyre_force[<corner>]` (dynamic tyre force, N), `seat_acceleration[<seat>]` (comfort
//!   filtered, m/s²), `heave_velocity` (m/s), `roll_rate`, `pitch_rate` (rad/s). A limit is an
//!   RMS in SI ([`OutputLimit::Max`]) or, for a tyre force, a ratio to the contact's static load
//!   ([`OutputLimit::MaxRatio`], the Table 3 "normalized contact force").
//! - Sag: the spring of a corner carries the static wheel load less the wheel's own weight,
//!   `W_s = W − m_u g` (`g` = [`crate::GRAVITY`]); a static deflection of at most `s_max` (per
//!   axle) needs `k ≥ W_s / s_max`. For a parameter shared by several corners (left = right)
//!   the bound is the largest of theirs.

use crate::error::{invalid, Result};
use crate::model::{LinearVehicle, GRAVITY};
use crate::plant::{OutputKind, VehiclePlant};
use structured_h2::{LinearStructure, RmsConstraint};

/// A limit on the RMS of one physical output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutputLimit {
    /// RMS at most this value, in the output's SI unit.
    Max(f64),
    /// RMS at most this fraction of the contact's static load (tyre forces only).
    MaxRatio(f64),
}

/// The constraint `RMS(output) ≤ limit` on `plant` (model index `model` of a multi-model
/// problem). Errors ([`crate::VehicleError::InvalidField`] naming `field`): an unknown output
/// (the message lists the plant's outputs), a limit that is not finite and `> 0`, a ratio on an
/// output that is not a tyre force.
pub fn rms_constraint(
    plant: &VehiclePlant,
    model: usize,
    output: &str,
    limit: OutputLimit,
    field: &str,
) -> Result<RmsConstraint> {
    let Some(i) = plant.physical_index(output) else {
        let names: Vec<&str> = plant.physical.iter().map(|p| p.name.as_str()).collect();
        return Err(invalid(
            field,
            format!("unknown output `{output}` (outputs: {})", names.join(", ")),
        ));
    };
    let p = &plant.physical[i];
    let max_rms = match limit {
        OutputLimit::Max(v) => {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(field, format!("limit {v} must be finite and > 0")));
            }
            v
        }
        OutputLimit::MaxRatio(r) => {
            if !(r.is_finite() && r > 0.0) {
                return Err(invalid(field, format!("ratio {r} must be finite and > 0")));
            }
            let OutputKind::TyreForce(j) = p.kind else {
                return Err(invalid(
                    field,
                    format!(
                        "a ratio to the static load applies to tyre forces only, not to `{output}`"
                    ),
                ));
            };
            r * plant.vehicle.contacts[j].static_load
        }
    };
    Ok(RmsConstraint {
        name: output.to_string(),
        model,
        cp: plant.cp.rows(i, 1).into_owned(),
        dp: plant.dp.rows(i, 1).into_owned(),
        max_rms,
    })
}

/// The static load carried by each suspension channel's spring: the contact's static wheel
/// load less the unsprung weight (`M[w, w] g` of the wheel DOF `w`), N.
pub fn spring_loads(vehicle: &LinearVehicle) -> Vec<f64> {
    vehicle
        .channels
        .iter()
        .map(|ch| {
            let c = &vehicle.contacts[ch.contact];
            c.static_load - vehicle.m[(c.wheel_dof, c.wheel_dof)] * GRAVITY
        })
        .collect()
}

/// Lower bounds `k ≥ W_s / s_max` for the stiffness parameters of a passive structure
/// (parameters driving `F[i, 2i]`, the deflection feedback of channel `i`), from the maximum
/// sag per axle `max_sag[a]` (m, front first). One entry per parameter: `Some(bound)` for a
/// stiffness, `None` for the others. Errors: `max_sag` not one value per axle, or a value that
/// is not finite and `> 0`.
pub fn sag_bounds(
    vehicle: &LinearVehicle,
    structure: &LinearStructure,
    max_sag: &[f64],
    field: &str,
) -> Result<Vec<Option<f64>>> {
    let na = vehicle.n_axles();
    if max_sag.len() != na {
        return Err(invalid(
            field,
            format!(
                "{} values for {na} axles (give one per axle, front first, or one for all)",
                max_sag.len()
            ),
        ));
    }
    if let Some(s) = max_sag.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        return Err(invalid(field, format!("sag {s} m must be finite and > 0")));
    }
    let loads = spring_loads(vehicle);
    Ok(structure
        .parameters()
        .iter()
        .map(|p| {
            p.entries
                .iter()
                .filter(|&&(r, c, _)| c == 2 * r && r < vehicle.channels.len())
                .map(|&(r, _, _)| loads[r] / max_sag[vehicle.channels[r].axle])
                .reduce(f64::max)
        })
        .collect())
}
