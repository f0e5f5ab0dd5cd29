//! The sections of the studies beside optimization: `[front]`, `[[constraints]]` and
//! `[bounds]`.

use serde::Deserialize;

/// `[bounds]`: the settings of the active-limits ladder ([`crate::bounds`]); every field
/// optional, the defaults are [`crate::bounds`]'s.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BoundsSection {
    /// The control-effort weight `ρ` (1/N) on every channel's force, for every rung of the
    /// ladder. Default: `cost.weights.actuator_force` when it is positive, else
    /// [`crate::bounds::DEFAULT_EFFORT_WEIGHT`]. Must be positive: the full-state and
    /// full-order bounds need `D12` of full column rank.
    pub effort_weight: Option<f64>,
    /// The effort weights of the control-effort front (each positive; `[]`: no front).
    /// Default [`crate::bounds::DEFAULT_FRONT`].
    pub front: Option<Vec<f64>>,
    /// White measurement noise of the full-order output-feedback design, per kind of
    /// measurement (SI intensities, unit·√s).
    #[serde(default)]
    pub noise: NoiseSection,
    /// Whether the ladder includes the skyhook rung (default true for vehicles whose every
    /// channel stands on a tyre).
    pub skyhook: Option<bool>,
}

/// `[bounds.noise]`: intensities of the white noise on each measurement of the full-order
/// design (`y_i + θ_i n_i`, `n_i` unit white noise), so that `D21` has full row rank. Each
/// finite and positive; defaults [`crate::bounds::MeasurementNoise::default`].
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct NoiseSection {
    /// On each suspension deflection `d` (m·√s).
    pub deflection: Option<f64>,
    /// On each deflection rate `ḋ` (m/s·√s).
    pub rate: Option<f64>,
    /// On each deflection acceleration `d̈` of a channel with an inerter (m/s²·√s).
    pub acceleration: Option<f64>,
    /// On each absolute velocity (body or wheel, skyhook measurements; m/s·√s).
    pub velocity: Option<f64>,
    /// White force noise on each channel's actuator (N·√s), so that every mode is excited
    /// ([`crate::bounds::MeasurementNoise::actuator`]).
    pub actuator: Option<f64>,
}

/// `[front]`: goals and grid of `suspension front` (every field optional; the defaults and
/// checks are [`crate::front::FrontSpec::from_config`]'s, the flags override them).
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FrontSection {
    /// Goal 1, minimized: `"cost"` (the whole `J`, default) or one physical output.
    pub x: Option<String>,
    /// Goal 1 as a ratio to the static load (tyre forces; default: true for a tyre force).
    pub x_ratio: Option<bool>,
    /// Goal 2, bounded by `ε`: physical outputs, `name[*]` for every corner or seat (the
    /// largest of them; default `"tyre_force[*]"`).
    pub y: Option<String>,
    /// Goal 2 as a ratio to the static load (default: true for tyre forces).
    pub ratio: Option<bool>,
    /// Number of points of the front (default 15).
    pub points: Option<usize>,
    /// `[lo, hi]`: the `ε` grid, in goal 2's units (default: between the goals' optima).
    pub range: Option<Vec<f64>>,
}

/// `[[constraints]]`: `RMS(output) ≤ max` (SI) or, for a tyre force, `≤ max_ratio` times the
/// contact's static load; exactly one of the two.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSection {
    /// A physical output of the plant: `deflection[fl]`, `tyre_force[rr]`,
    /// `seat_acceleration[driver]`, `heave_velocity`, `roll_rate`, `pitch_rate`, ….
    pub output: String,
    /// Limit on the RMS in the output's SI unit (m, N, m/s², m/s, rad/s).
    pub max: Option<f64>,
    /// Limit on the RMS as a fraction of the static wheel load (tyre forces only).
    pub max_ratio: Option<f64>,
}
