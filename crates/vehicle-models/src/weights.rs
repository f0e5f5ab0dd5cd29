//! The cost weights `e_i` of eq. (38).

use crate::error::{invalid, Result};
use serde::{Deserialize, Serialize};

/// Weights `e_i` of the cost outputs (eq. 38). A weight of 0 leaves the output out of `z`
/// (it stays among the physical outputs for reporting). Default: the paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostWeights {
    /// `e1`, on the ISO-weighted absolute seat acceleration (m/s²), each comfort point (times
    /// the point's own weight factor, [`crate::ComfortPoint::weight`], 1 for seats). Paper: 1.
    pub seat_acceleration: f64,
    /// `e2`, on the body heave velocity (m/s). Paper: 8.3.
    pub heave_velocity: f64,
    /// `e3`, on the roll rate (rad/s), if the model rolls. Paper: 8.3.
    pub roll_rate: f64,
    /// `e4`, on the pitch rate (rad/s), if the model pitches. Paper: 120.
    pub pitch_rate: f64,
    /// `e5…e8`, on each suspension deflection (m). Paper: 120.
    pub deflection: f64,
    /// `e9…e12`, on each dynamic tyre force `kt (q0 − z_wheel)` in N (not normalized).
    /// Paper: 8.3e-3.
    pub tyre_force: f64,
    /// `ρ`, on each channel's force `u_i` in N (output `actuator_force[<channel>]`): the
    /// actuator force of an active suspension, for a passive one the spring–damper(–inerter)
    /// force. Not one of the paper's weights (default 0, leaving the forces out of `z`); with
    /// `ρ > 0` the cost rows `ρ u_i` give `D12` full column rank, as the H2 synthesis bounds
    /// need (`D12ᵀ D12 ⪰ ρ² I`). Left out of the serialized form when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub actuator_force: f64,
}

/// `v == 0` (serde: a zero [`CostWeights::actuator_force`] is not written).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl CostWeights {
    /// The paper's weights (section 4): 1, 8.3, 8.3, 120, 120, 8.3e-3 (and no weight on the
    /// channel forces, [`CostWeights::actuator_force`] = 0).
    pub fn paper() -> Self {
        Self {
            seat_acceleration: 1.0,
            heave_velocity: 8.3,
            roll_rate: 8.3,
            pitch_rate: 120.0,
            deflection: 120.0,
            tyre_force: 8.3e-3,
            actuator_force: 0.0,
        }
    }
    /// Largest weight accepted by [`CostWeights::validate`]: 1e4 times the paper's largest
    /// (120). A weight enters `J` squared, so 1e300 overflows the cost (it would surface as
    /// an "infinite cost at a stable start"); only the ratios of the weights matter for the
    /// optimum.
    pub const MAX: f64 = 1e6;

    /// Checks every weight is finite, ≥ 0 and at most [`CostWeights::MAX`].
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("weights.seat_acceleration", self.seat_acceleration),
            ("weights.heave_velocity", self.heave_velocity),
            ("weights.roll_rate", self.roll_rate),
            ("weights.pitch_rate", self.pitch_rate),
            ("weights.deflection", self.deflection),
            ("weights.tyre_force", self.tyre_force),
            ("weights.actuator_force", self.actuator_force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(f, format!("must be finite and >= 0, got {v}")));
            }
            if v > Self::MAX {
                return Err(invalid(
                    f,
                    format!(
                        "{v:e} is above the plausible range (at most {:e}; only the ratios of \
                         the weights matter: scale them all down)",
                        Self::MAX
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl Default for CostWeights {
    fn default() -> Self {
        Self::paper()
    }
}
