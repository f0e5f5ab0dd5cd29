//! Structures for real hardware on top of the passive structure: anti-roll bars coupling the
//! left and right corners of an axle, and linear ties between parameters (`cr = 0.8 cf`).
//!
//! # Anti-roll bars: units and roll stiffness
//!
//! A bar on axle `a` with left channel `l` and right channel `r` adds the forces
//! `u_l += k_arb (d_l − d_r)` and `u_r += k_arb (d_r − d_l)`, `d` the suspension deflections of
//! [`crate::SuspensionChannel`] (m). `k_arb` is therefore a force per metre of deflection
//! *difference*, N/m. In the gain `F` (`u = F y`, `y_{2i} = d_i`, eq. 37) the bar is one
//! parameter with the entries `(l, 2l, +1)`, `(l, 2r, −1)`, `(r, 2r, +1)`, `(r, 2l, −1)`:
//! the structure stays linear in the physical values.
//!
//! Since `Bu = −Cdᵀ`, the bar adds `k_arb w wᵀ` to the stiffness matrix, `w = Cd_l − Cd_r`
//! (the difference of the two deflection rows). With `d = z_w − (z_b + y φ − x θ)` the row
//! `w` has `w_heave = 0` (a pure heave, equal deflections, does not twist the bar) and
//! `w_roll = −(y_l − y_r)`, so the bar's body roll stiffness (wheels held) is exactly
//! `K_φ = k_arb · t²` N m/rad with the track `t = y_l − y_r` (m). For comparison, the two
//! corner springs `k` of a symmetric axle give `k · t² / 2`. [`roll_stiffness`] converts.

use crate::error::{invalid, Result};
use crate::model::{LinearVehicle, Track};
use crate::structure::{axle_label, PassiveStructure};
use structured_h2::{GainStructure, LinearStructure, Transform};

/// The left and right channel of axle `axle`, or an error naming `field` unless the axle has
/// exactly one channel on each track (a bar couples two corners).
pub fn axle_pair(vehicle: &LinearVehicle, axle: usize, field: &str) -> Result<(usize, usize)> {
    let on = |t: Track| -> Vec<usize> {
        vehicle
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.axle == axle && c.track == t && c.contact.is_some())
            .map(|(i, _)| i)
            .collect()
    };
    let (l, r) = (on(Track::Left), on(Track::Right));
    match (&l[..], &r[..]) {
        (&[l], &[r]) => Ok((l, r)),
        _ => Err(invalid(
            field,
            format!(
                "axle {axle} of `{}` has {} left and {} right corners: an anti-roll bar couples \
                 exactly one left and one right corner",
                vehicle.name,
                l.len(),
                r.len()
            ),
        )),
    }
}

/// The axle index of the label `label` (`"f"`, `"r"`, `"m"`, `"1"`, …, as in
/// [`axle_label`]; `""` for a one-axle vehicle), or an error naming `field` and the labels.
pub fn axle_of_label(vehicle: &LinearVehicle, label: &str, field: &str) -> Result<usize> {
    let na = vehicle.n_axles();
    (0..na)
        .find(|&a| axle_label(a, na) == label)
        .ok_or_else(|| {
            let labels: Vec<String> = (0..na)
                .map(|a| format!("`{}`", axle_label(a, na)))
                .collect();
            invalid(
                field,
                format!(
                    "unknown axle `{label}` (axles of `{}`: {})",
                    vehicle.name,
                    labels.join(", ")
                ),
            )
        })
}

/// The track `t = y_l − y_r` (m) of the bar on channels `(l, r)`: from the roll column of the
/// deflection rows (`∂d/∂φ = −y`). `None` without a roll DOF.
pub fn bar_track(vehicle: &LinearVehicle, l: usize, r: usize) -> Option<f64> {
    let roll = vehicle.roll_dof?;
    Some(vehicle.deflection[(r, roll)] - vehicle.deflection[(l, roll)])
}

/// The body roll stiffness (N m/rad) of a bar of stiffness `k_arb` (N/m) on channels
/// `(l, r)`: `k_arb · t²` (module docs). `None` without a roll DOF.
pub fn roll_stiffness(vehicle: &LinearVehicle, l: usize, r: usize, k_arb: f64) -> Option<f64> {
    bar_track(vehicle, l, r).map(|t| k_arb * t * t)
}

/// Adds an anti-roll bar on `axle` to `ps` as the parameter `karb_<label>` (`karb` for a
/// one-axle vehicle) with `transform` and the nominal value `nominal` (N/m). Errors: the axle
/// has not exactly one left and one right corner, a negative or non-finite nominal value, or
/// the name is taken (a second bar on the axle).
pub fn add_anti_roll_bar(
    ps: &mut PassiveStructure,
    vehicle: &LinearVehicle,
    axle: usize,
    nominal: f64,
    transform: Transform,
    field: &str,
) -> Result<usize> {
    if !(nominal.is_finite() && nominal >= 0.0) {
        return Err(invalid(
            field,
            format!("bar stiffness must be finite and >= 0 N/m, got {nominal}"),
        ));
    }
    let (l, r) = axle_pair(vehicle, axle, field)?;
    let name = format!("karb_{}", axle_label(axle, vehicle.n_axles()));
    let name = name.trim_end_matches('_').to_string();
    let i = ps.structure.add(
        name,
        transform,
        vec![
            (l, 2 * l, 1.0),
            (l, 2 * r, -1.0),
            (r, 2 * r, 1.0),
            (r, 2 * l, -1.0),
        ],
    )?;
    ps.nominal_values.push(nominal);
    Ok(i)
}

/// One linear tie: parameter `name` is removed and its entries join parameter `to`'s, scaled
/// by `ratio` (`name = ratio · to`, e.g. `cr = 0.8 cf`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearTie {
    /// The parameter that is tied away.
    pub name: String,
    /// The parameter it follows.
    pub to: String,
    /// `name = ratio · to`.
    pub ratio: f64,
}

/// `structure` with the ties applied in order, and the indices (into the original parameters)
/// of the parameters that remain (to carry their start values over). `F(θ)` is still
/// `F0 + Σ g_i(θ_i) E_i`: a tied parameter's pattern becomes `E_to + ratio · E_name`, so the
/// structure stays linear in the physical values and its Jacobian is exact. Errors name `field`:
/// unknown names, a parameter tied to itself or to one tied away, a non-finite ratio.
pub fn tie_linear(
    structure: &LinearStructure,
    ties: &[LinearTie],
    field: &str,
) -> Result<(LinearStructure, Vec<usize>)> {
    let params = structure.parameters();
    let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
    let find = |n: &str, k: usize, what: &str| {
        names.iter().position(|m| *m == n).ok_or_else(|| {
            invalid(
                format!("{field}[{k}].{what}"),
                format!("unknown parameter `{n}` (parameters: {})", names.join(", ")),
            )
        })
    };
    let mut entries: Vec<Vec<(usize, usize, f64)>> =
        params.iter().map(|p| p.entries.clone()).collect();
    let mut alive = vec![true; params.len()];
    for (k, t) in ties.iter().enumerate() {
        let i = find(&t.name, k, "parameter")?;
        let j = find(&t.to, k, "to")?;
        if !t.ratio.is_finite() {
            return Err(invalid(
                format!("{field}[{k}].ratio"),
                format!("must be finite, got {}", t.ratio),
            ));
        }
        if i == j {
            return Err(invalid(
                format!("{field}[{k}]"),
                format!("`{}` cannot be tied to itself", t.name),
            ));
        }
        if !alive[i] || !alive[j] {
            let gone = if alive[i] { &t.to } else { &t.name };
            return Err(invalid(
                format!("{field}[{k}]"),
                format!("`{gone}` is already tied to another parameter by an earlier tie"),
            ));
        }
        let moved: Vec<_> = entries[i]
            .iter()
            .map(|&(r, c, v)| (r, c, t.ratio * v))
            .collect();
        entries[j].extend(moved);
        alive[i] = false;
    }
    let (m, p) = structure.shape();
    let mut s = LinearStructure::new(m, p).with_offset(structure.offset().clone())?;
    let mut kept = Vec::new();
    for (i, par) in params.iter().enumerate() {
        if alive[i] {
            s.add(par.name.clone(), par.transform, entries[i].clone())?;
            kept.push(i);
        }
    }
    Ok((s, kept))
}
