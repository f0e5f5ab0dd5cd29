//! Field checks shared by the description and its comfort points: the plausible [`ranges`],
//! the range and sign checks that name the offending field, and [`num`] for messages.

use crate::error::{invalid, Result};

/// Plausible ranges of the physical fields of a [`VehicleDescription`](crate::VehicleDescription), checked by
/// [`VehicleDescription::validate`](crate::VehicleDescription::validate). They are wide (one to three orders of magnitude beyond any
/// road vehicle, from a bicycle wheel to a 1000 t mining truck) and exist so that a typo such as
/// `mass = 1e300` or `spring = 1e9` is reported at its field instead of surfacing as a
/// marginally stable or overflowing closed loop far away: with `m = 40 kg` and `k = 1e9 N/m`
/// the closed loop's norm (~2.5e7) already puts the stability rule's margin above the slow
/// body modes.
pub mod ranges {
    /// Smallest mass (body, unsprung, seat), kg.
    pub const MIN_MASS: f64 = 0.1;
    /// Largest mass (body, unsprung, seat), kg.
    pub const MAX_MASS: f64 = 1e6;
    /// Smallest roll or pitch inertia, kg m².
    pub const MIN_INERTIA: f64 = 1e-3;
    /// Largest roll or pitch inertia, kg m².
    pub const MAX_INERTIA: f64 = 1e8;
    /// Largest stiffness (tyre, suspension spring, seat), N/m.
    pub const MAX_STIFFNESS: f64 = 1e8;
    /// Largest damping coefficient (tyre, suspension damper, seat), N s/m.
    pub const MAX_DAMPING: f64 = 1e7;
    /// Largest inerter inertance `b` of a corner, kg.
    pub const MAX_INERTANCE: f64 = 1e6;
    /// Largest distance of a corner or seat from the body's centre of mass along `x` or `y`, m.
    pub const MAX_POSITION: f64 = 100.0;
}

/// A number for a message: 6 significant digits, no binary noise (`-2192.61`, `1.5e-9`).
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let s = format!("{:.*}", (5 - a.log10().floor() as i32).max(0) as usize, v);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

fn in_range(field: String, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if !v.is_finite() {
        return Err(invalid(field, format!("must be finite, got {v}")));
    }
    if v > hi {
        return Err(invalid(
            field,
            format!(
                "{} {unit} is above the plausible range (at most {} {unit}; a typo?)",
                num(v),
                num(hi)
            ),
        ));
    }
    if v < lo {
        return Err(invalid(
            field,
            format!(
                "{} {unit} is below the plausible range (at least {} {unit})",
                num(v),
                num(lo)
            ),
        ));
    }
    Ok(())
}

pub(crate) fn finite(field: String, v: f64) -> Result<()> {
    if !v.is_finite() {
        return Err(invalid(field, format!("must be finite, got {v}")));
    }
    in_range(field, v, -ranges::MAX_POSITION, ranges::MAX_POSITION, "m")
}

pub(crate) fn mass(field: String, v: f64) -> Result<()> {
    positive(field.clone(), v)?;
    in_range(field, v, ranges::MIN_MASS, ranges::MAX_MASS, "kg")
}

pub(crate) fn inertia(field: String, v: f64) -> Result<()> {
    positive(field.clone(), v)?;
    in_range(field, v, ranges::MIN_INERTIA, ranges::MAX_INERTIA, "kg m²")
}

pub(crate) fn stiffness(field: String, v: f64) -> Result<()> {
    in_range(field, v, 0.0, ranges::MAX_STIFFNESS, "N/m")
}

pub(crate) fn damping(field: String, v: f64) -> Result<()> {
    in_range(field, v, 0.0, ranges::MAX_DAMPING, "N s/m")
}

pub(crate) fn inertance(field: String, v: f64) -> Result<()> {
    in_range(field, v, 0.0, ranges::MAX_INERTANCE, "kg")
}

pub(crate) fn positive(field: String, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite and > 0, got {}", num(v)),
        ))
    }
}

pub(crate) fn nonnegative(field: String, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite and >= 0, got {}", num(v)),
        ))
    }
}

pub(crate) fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for v in values {
        if !out.iter().any(|&u| (u - v).abs() <= 1e-9 * (1.0 + v.abs())) {
            out.push(v);
        }
    }
    out
}
