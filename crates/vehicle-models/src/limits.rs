//! Design limits of a vehicle: hard RMS constraints on named physical outputs and
//! static-deflection (sag) bounds on the springs, in the terms of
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

/// The static load carried by each suspension channel's spring, N: for a corner the contact's
/// static wheel load less the unsprung weight (`M[w, w] g` of the wheel DOF `w`); for a
/// channel without contact (a designed seat) the weight `M[p, p] g` of the masses it alone
/// carries (the non-body DOFs `p` its deflection row moves).
pub fn spring_loads(vehicle: &LinearVehicle) -> Vec<f64> {
    let body = [vehicle.heave_dof, vehicle.roll_dof, vehicle.pitch_dof];
    vehicle
        .channels
        .iter()
        .enumerate()
        .map(|(i, ch)| match ch.contact {
            Some(ct) => {
                let c = &vehicle.contacts[ct];
                c.static_load - vehicle.m[(c.wheel_dof, c.wheel_dof)] * GRAVITY
            }
            None => (0..vehicle.n_dof())
                .filter(|&q| !body.contains(&Some(q)) && vehicle.deflection[(i, q)] != 0.0)
                .map(|q| vehicle.m[(q, q)] * GRAVITY)
                .sum(),
        })
        .collect()
}

/// Lower bounds `k ≥ W_s / s_max` for the stiffness parameters of a passive structure
/// (parameters driving only entries `F[i, 2i]` with positive coefficients, the deflection
/// feedback of corner channels `i`; a coefficient `a` makes the bound `W_s / (a s_max)`;
/// anti-roll bars and seats get none), from the maximum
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
    let spring = |&(r, c, coef): &(usize, usize, f64)| {
        c == 2 * r
            && coef > 0.0
            && vehicle
                .channels
                .get(r)
                .is_some_and(|ch| ch.contact.is_some())
    };
    Ok(structure
        .parameters()
        .iter()
        .map(|p| {
            // Only pure springs of corners: an anti-roll bar (which also feeds back the other
            // side's deflection) or a seat carries no wheel load through this parameter.
            if !p.entries.iter().all(spring) {
                return None;
            }
            // Entry coefficient `coef`: the corner's stiffness is `coef · p`.
            p.entries
                .iter()
                .map(|&(r, _, coef)| loads[r] / (coef * max_sag[vehicle.channels[r].axle]))
                .reduce(f64::max)
        })
        .collect())
}
