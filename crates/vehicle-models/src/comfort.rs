//! Where comfort is measured: comfort points on the body without a seat
//! model ([`BodyComfortPoint`], the description's `[[comfort_points]]`), each with its own
//! name, direction, comfort filter and weight, beside the seats.
//!
//! # What a comfort point measures
//! - `direction = "vertical"` (default): the absolute vertical acceleration of the body point
//!   `(x, y)`, `a = z̈b + y φ̈ − x θ̈` (the rigid-body row `zb + y φ − x θ` of the description,
//!   small angles).
//! - `direction = "lateral"`: the lateral (`y`) acceleration that roll induces at a point `z`
//!   above the roll axis (the body's `x` axis through the centre of mass): a point at height
//!   `z` moves sideways by `−z φ` (right-hand roll, `y` left), so `a = −z φ̈`; it needs the roll
//!   DOF. The gravity component `g φ` that a body-fixed accelerometer would also sense is not
//!   included (the model has no lateral DOF and `φ̈` is what the suspension shapes).
//!
//! The acceleration drives the point's comfort filter ([`shaping_filters::ComfortFilter`]:
//! `paper`, eq. 13; `wk`, ISO 2631-1 vertical; `wd`, ISO 2631-1 horizontal, the one for lateral
//! points), default: the plant's [`crate::PlantSpec::comfort_filter`] for vertical points and
//! `wd` for lateral ones. The filtered acceleration is the physical output
//! `comfort[<name>]` (m/s²).
//!
//! # Weight
//! A point's `weight` **multiplies** `e1` (`weights.seat_acceleration`, eq. 38): its term in
//! `z` is `e1 · weight · a_filtered`. The default 1 gives every point the seats' weight `e1`;
//! 0 leaves the point out of the cost (it is still reported and can be constrained); scaling
//! `e1` scales every comfort term together. Seats carry `e1` (factor 1).
//!
//! # Which points a vehicle has
//! The seats (outputs `seat_acceleration[<seat>]`) and then the comfort points in the order
//! given. A description with neither has one implicit point, the body's centre of mass, `seat_acceleration[body]` with the plant's filter.

use crate::error::{invalid, Result};
use crate::fields::{num, ranges};
pub use crate::model::{ComfortDirection, ComfortKind};
use crate::parts::Seat;
use crate::weights::CostWeights;
use serde::{Deserialize, Serialize};
use shaping_filters::ComfortFilter;

/// Largest height `z` of a lateral comfort point above (or below) the roll axis, m.
pub const MAX_HEIGHT: f64 = 10.0;

/// A comfort point on the body without a seat model: the description's `[[comfort_points]]`
/// (see the module docs for what it measures).
///
/// ```toml
/// [[comfort_points]]
/// name = "driver_floor"
/// x = 1.0           # m, forward of the centre of mass
/// y = 0.35          # m, left
/// filter = "wk"     # "paper" (eq. 13), "wk", "wd"; default: the plant's (vertical), "wd" (lateral)
/// weight = 1.0      # factor on e1 (weights.seat_acceleration)
///
/// [[comfort_points]]
/// name = "head_lateral"
/// direction = "lateral"
/// z = 0.8           # m above the roll axis
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyComfortPoint {
    /// Name, e.g. `"driver_floor"` (output `comfort[<name>]`); unique among the comfort points
    /// and the seats.
    pub name: String,
    /// Longitudinal position, m (forward positive; default 0). Enters only with a pitch DOF.
    #[serde(default)]
    pub x: f64,
    /// Lateral position, m (left positive; default 0). Enters only with a roll DOF.
    #[serde(default)]
    pub y: f64,
    /// Height above the roll axis (the `x` axis through the centre of mass), m; required for a
    /// lateral point, unused by a vertical one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
    /// `"vertical"` (default) or `"lateral"`.
    #[serde(default, skip_serializing_if = "is_vertical")]
    pub direction: ComfortDirection,
    /// Comfort filter; default: the plant's [`crate::PlantSpec::comfort_filter`] for a vertical
    /// point, [`ComfortFilter::Wd`] for a lateral one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<ComfortFilter>,
    /// Factor on `e1` (`weights.seat_acceleration`): the point's weight in the cost is
    /// `e1 · weight` (default 1; 0 reports the point without weighting it).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub weight: f64,
}

fn is_vertical(d: &ComfortDirection) -> bool {
    *d == ComfortDirection::Vertical
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl BodyComfortPoint {
    /// A vertical point at `(x, y)` with the plant's filter and weight factor 1.
    pub fn vertical(name: impl Into<String>, x: f64, y: f64) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            z: None,
            direction: ComfortDirection::Vertical,
            filter: None,
            weight: 1.0,
        }
    }

    /// A lateral point at height `z` above the roll axis with the `wd` filter and weight
    /// factor 1.
    pub fn lateral(name: impl Into<String>, z: f64) -> Self {
        Self {
            name: name.into(),
            x: 0.0,
            y: 0.0,
            z: Some(z),
            direction: ComfortDirection::Lateral,
            filter: None,
            weight: 1.0,
        }
    }

    /// The filter this point uses when the plant's default is `default`.
    pub fn effective_filter(&self, default: ComfortFilter) -> ComfortFilter {
        self.filter.unwrap_or(match self.direction {
            ComfortDirection::Vertical => default,
            ComfortDirection::Lateral => ComfortFilter::Wd,
        })
    }
}

/// The extent of the corners along one axis: `(min, max)`.
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// Checks `v` lies within the corners' extent `(lo, hi)` along `axis` enlarged by the extent
/// itself (at least 1 m) on each side: a point far outside the vehicle is a typo.
fn near_vehicle(field: String, v: f64, span: (f64, f64), what: &str) -> Result<()> {
    near_vehicle_for(field, v, span, what, "a comfort point")
}

/// [`near_vehicle`] for `noun` (`a comfort point`, `a seat`): `v` within the corners' extent
/// `(lo, hi)` along `what` (`x`, `y`) plus one extent (at least 1 m) on each side.
pub(crate) fn near_vehicle_for(
    field: String,
    v: f64,
    (lo, hi): (f64, f64),
    what: &str,
    noun: &str,
) -> Result<()> {
    let margin = (hi - lo).max(1.0);
    if v < lo - margin || v > hi + margin {
        return Err(invalid(
            field,
            format!(
                "{} m lies outside the vehicle: the corners span {what} {} to {} m, and {noun} \
                 may lie at most {} m beyond them (a typo?)",
                num(v),
                num(lo),
                num(hi),
                num(margin)
            ),
        ));
    }
    Ok(())
}

/// Validates the comfort points of a description: names (non-empty, unique among the points
/// and the seats), positions (finite, within [`ranges::MAX_POSITION`] and near the corners'
/// extent along the axes the model moves in), `z` (required for a lateral point, within
/// [`MAX_HEIGHT`]), the direction (lateral needs the roll DOF) and the weight (finite, `≥ 0`,
/// at most [`CostWeights::MAX`]). Errors name the field, e.g.
/// `comfort_points[1] (head).direction`.
pub(crate) fn validate_points(
    points: &[BodyComfortPoint],
    seats: &[Seat],
    corners: &[(f64, f64)],
    has_roll: bool,
    has_pitch: bool,
) -> Result<()> {
    let xs = extent(corners.iter().map(|c| c.0));
    let ys = extent(corners.iter().map(|c| c.1));
    for (i, p) in points.iter().enumerate() {
        let f = |name: &str| format!("comfort_points[{i}] ({}).{name}", p.name);
        if p.name.trim().is_empty() {
            return Err(invalid(
                format!("comfort_points[{i}].name"),
                "must not be empty",
            ));
        }
        if let Some(j) = points[..i].iter().position(|q| q.name == p.name) {
            return Err(invalid(
                format!("comfort_points[{i}].name"),
                format!(
                    "duplicate comfort point name `{}` (also comfort_points[{j}])",
                    p.name
                ),
            ));
        }
        if let Some(j) = seats.iter().position(|s| s.name == p.name) {
            return Err(invalid(
                format!("comfort_points[{i}].name"),
                format!(
                    "`{}` is also the name of seats[{j}]: comfort points and seats share one \
                     namespace (report rows and outputs are keyed by it)",
                    p.name
                ),
            ));
        }
        for (field, v) in [("x", p.x), ("y", p.y)] {
            if !v.is_finite() {
                return Err(invalid(f(field), format!("must be finite, got {v}")));
            }
            if v.abs() > ranges::MAX_POSITION {
                return Err(invalid(
                    f(field),
                    format!(
                        "{} m is outside the plausible range (within {} m of the centre of mass)",
                        num(v),
                        num(ranges::MAX_POSITION)
                    ),
                ));
            }
        }
        if p.direction == ComfortDirection::Vertical {
            if has_pitch {
                near_vehicle(f("x"), p.x, xs, "x")?;
            }
            if has_roll {
                near_vehicle(f("y"), p.y, ys, "y")?;
            }
        }
        if let (Some(_), ComfortDirection::Vertical) = (p.z, p.direction) {
            // It would be ignored: a vertical point's acceleration does not
            // depend on its height.
            return Err(invalid(
                f("z"),
                "a vertical comfort point does not use `z` (the height enters only the lateral \
                 acceleration z·φ̈): remove it, or set `direction = \"lateral\"`",
            ));
        }
        if let Some(z) = p.z {
            if !z.is_finite() || z.abs() > MAX_HEIGHT {
                return Err(invalid(
                    f("z"),
                    format!(
                        "{} m is outside the plausible range (a height within {} m of the roll \
                         axis)",
                        num(z),
                        num(MAX_HEIGHT)
                    ),
                ));
            }
        }
        if p.direction == ComfortDirection::Lateral {
            if !has_roll {
                return Err(invalid(
                    f("direction"),
                    "\"lateral\" measures the roll-induced lateral acceleration z·φ̈, but this \
                     vehicle has no roll DOF (no `body.roll_inertia`): use a vertical point",
                ));
            }
            if p.z.is_none() {
                return Err(invalid(
                    f("z"),
                    "missing: a lateral point needs its height above the roll axis (m)",
                ));
            }
        }
        if !(p.weight.is_finite() && p.weight >= 0.0) {
            return Err(invalid(
                f("weight"),
                format!("must be finite and >= 0, got {}", num(p.weight)),
            ));
        }
        if p.weight > CostWeights::MAX {
            return Err(invalid(
                f("weight"),
                format!(
                    "{} is above the plausible range (at most {}; it multiplies \
                     weights.seat_acceleration)",
                    num(p.weight),
                    num(CostWeights::MAX)
                ),
            ));
        }
    }
    Ok(())
}
