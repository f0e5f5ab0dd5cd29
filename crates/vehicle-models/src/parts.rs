//! The plain-data parts of a [`VehicleDescription`](crate::VehicleDescription): the sprung
//! [`Body`], its suspension [`Corner`]s and its [`Seat`]s.

use crate::model::Track;
use serde::{Deserialize, Serialize};

/// The sprung body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Sprung mass `mb`, kg.
    pub mass: f64,
    /// Roll inertia `Ix` about the x axis through the centre of mass, kg m² (roll DOF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roll_inertia: Option<f64>,
    /// Pitch inertia `Iy` about the y axis through the centre of mass, kg m² (pitch DOF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_inertia: Option<f64>,
}

/// A suspension corner: an unsprung mass on a tyre, linked to the body by the designed
/// element. The designed spring `k` and damper `c` (and inerter `b`, if any) are replaced by
/// the control force `u = k d + c ḋ (+ b d̈)` (pushing the body up and the wheel down),
/// `d = z_wheel − z_body_corner`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Corner {
    /// Name, e.g. `"fl"` (used in output and parameter names).
    pub name: String,
    /// Longitudinal position in the body frame, m (forward positive).
    pub x: f64,
    /// Lateral position in the body frame, m (left positive).
    pub y: f64,
    /// Unsprung (wheel) mass, kg.
    pub unsprung_mass: f64,
    /// Tyre vertical stiffness `kt`, N/m (> 0: every corner needs a tyre).
    pub tyre_stiffness: f64,
    /// Tyre damping `ct`, N s/m (default 0).
    #[serde(default)]
    pub tyre_damping: f64,
    /// Nominal passive suspension stiffness `k`, N/m (≥ 0).
    pub spring: f64,
    /// Nominal passive suspension damping `c`, N s/m (≥ 0).
    pub damper: f64,
    /// Nominal inerter `b` (inertance, kg, ≥ 0) in parallel with the spring and damper,
    /// between the body and the wheel. When given, the corner's force is
    /// `u = k d + c ḋ + b d̈` and its channel also measures the deflection acceleration `d̈`
    /// (a designed parameter `b…` of the passive structures); absent (the default), the corner
    /// has no inerter and no such measurement.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inerter: Option<f64>,
    /// Road track; default from the sign of `y` (`y ≥ 0` left, `y < 0` right).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<Track>,
    /// Axle index, 0 = front. Either given for every corner or for none; when absent, axles
    /// are the distinct `x` values, front (largest `x`) first. Corners of one axle share `x`,
    /// and `x` decreases strictly with the axle index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle: Option<usize>,
}

/// A seat: a mass on a spring and damper attached to the body point `(x, y)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seat {
    /// Name, e.g. `"driver"`.
    pub name: String,
    /// Seat (plus occupant) mass `mp`, kg.
    pub mass: f64,
    /// Seat stiffness `kp`, N/m.
    pub stiffness: f64,
    /// Seat damping `cp`, N s/m (≥ 0).
    pub damping: f64,
    /// Longitudinal position, m (forward positive).
    pub x: f64,
    /// Lateral position, m (left positive).
    pub y: f64,
    /// Co-design the seat's spring and damper with the suspension (default `false`): the seat's
    /// `stiffness` and `damping` leave `K` and `C` and become a further channel of the gain
    /// (a `Bu` column and a deflection row `z_seat − z_body(x, y)`, measured with its rate), whose
    /// nominal values are `stiffness` and `damping`. With the nominal gain the closed loop is
    /// the passive-seat model's.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub designed: bool,
}
