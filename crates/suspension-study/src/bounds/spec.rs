//! The settings of a bounds run: `[bounds]` resolved under the caller's overrides.

use crate::config::{BoundsSection, Loaded};
use crate::error::Result;
use vehicle_models::VehiclePlant;

/// The effort weight `ρ` (1/N) when neither `[bounds] effort_weight` nor
/// `cost.weights.actuator_force` gives one: the RMS force of the paper's passive optimum
/// (about 260 N per corner) then adds 0.6 % to its `J`.
pub const DEFAULT_EFFORT_WEIGHT: f64 = 1e-3;

/// The effort weights of the default front (1/N, largest first).
pub const DEFAULT_FRONT: [f64; 7] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4];

/// Largest number of points of an effort front.
pub const MAX_FRONT_POINTS: usize = 100;

/// Intensities of the white measurement noise of the full-order design (SI, unit·√s): each
/// measurement `y_i` becomes `y_i + θ_i n_i` with `n_i` unit white noise.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeasurementNoise {
    /// On each suspension deflection `d` (m·√s). Default `1e-5`.
    pub deflection: f64,
    /// On each deflection rate `ḋ` (m/s·√s). Default `1e-4`.
    pub rate: f64,
    /// On each deflection acceleration `d̈` (inerter channels; m/s²·√s). Default `1e-3`.
    pub acceleration: f64,
    /// On each absolute velocity (skyhook measurements; m/s·√s). Default `1e-4`.
    pub velocity: f64,
    /// White force noise on each channel's actuator (N·√s), driving the states through
    /// `B2` (and the measurements through `D22`) but not counted in the cost's direct
    /// feedthrough. Default `1`. The filter Riccati equation needs every mode on the imaginary
    /// axis excited by some noise, and the road alone does not excite a body that floats on no
    /// suspension (the open loop of a vehicle plant: its rigid-body modes at `λ = 0`).
    pub actuator: f64,
}

impl Default for MeasurementNoise {
    fn default() -> Self {
        Self {
            deflection: 1e-5,
            rate: 1e-4,
            acceleration: 1e-3,
            velocity: 1e-4,
            actuator: 1.0,
        }
    }
}

impl MeasurementNoise {
    /// The intensity on the measurement named `name` (the plant's measurement names:
    /// `d <c>`, `ddot <c>`, `dddot <c>`, `vbody <c>`, `vwheel <c>`).
    pub fn intensity(&self, name: &str) -> Result<f64> {
        let kind = name.split_whitespace().next().unwrap_or("");
        Ok(match kind {
            "d" => self.deflection,
            "ddot" => self.rate,
            "dddot" => self.acceleration,
            "vbody" | "vwheel" => self.velocity,
            _ => bail!(
                "measurement `{name}` has no noise intensity in `[bounds.noise]` (known kinds: \
                 d, ddot, dddot, vbody, vwheel)"
            ),
        })
    }

    /// The intensities of the plant's measurements, in order.
    pub fn intensities(&self, plant: &VehiclePlant) -> Result<Vec<f64>> {
        plant
            .measurement_names
            .iter()
            .map(|n| self.intensity(n))
            .collect()
    }
}

/// Command-line or caller overrides of `[bounds]` (each `None` keeps the config's).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BoundsOverrides {
    /// `ρ` (1/N).
    pub effort_weight: Option<f64>,
    /// The front's effort weights (`[]`: no front).
    pub front: Option<Vec<f64>>,
    /// Include the skyhook rung.
    pub skyhook: Option<bool>,
}

/// The resolved settings of a bounds run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoundsSpec {
    /// `ρ` (1/N), positive.
    pub effort_weight: f64,
    /// Where `ρ` came from (`bounds.effort_weight`, `cost.weights.actuator_force`, `default`,
    /// `--effort-weight`).
    pub effort_weight_source: String,
    /// The front's effort weights, largest first.
    pub front: Vec<f64>,
    /// The measurement noise of the full-order design.
    pub noise: MeasurementNoise,
    /// Whether the ladder has the skyhook rung.
    pub skyhook: bool,
}

fn positive(what: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!(
            "{what} = {v}: the full-state and full-order H2 bounds need a positive control-effort \
             weight (1/N on each channel's force), so that D12 has full column rank; ρ = 0 is \
             allowed for the structured designs alone (`suspension optimize`)"
        );
    }
    if v > vehicle_models::CostWeights::MAX {
        bail!(
            "{what} = {v:e} is above the plausible range (at most {:e})",
            vehicle_models::CostWeights::MAX
        );
    }
    Ok(v)
}

impl BoundsSpec {
    /// Resolves `[bounds]` of `loaded` under `overrides` (module docs for the defaults).
    /// Errors: a non-positive or non-finite effort weight (saying why it must be positive), a
    /// front weight likewise (naming its index), more than [`MAX_FRONT_POINTS`] front points,
    /// a noise intensity not finite and positive.
    pub fn from_config(loaded: &Loaded, overrides: &BoundsOverrides) -> Result<Self> {
        let b: &BoundsSection = &loaded.config.bounds;
        let source = &loaded.source;
        let from_cost = loaded.config.cost.weights.actuator_force;
        let (effort_weight, effort_weight_source) = match (overrides.effort_weight, b.effort_weight)
        {
            (Some(r), _) => (positive("--effort-weight", r)?, "--effort-weight"),
            (None, Some(r)) => (
                positive(&format!("{source}: bounds.effort_weight"), r)?,
                "bounds.effort_weight",
            ),
            (None, None) if from_cost > 0.0 => (from_cost, "cost.weights.actuator_force"),
            (None, None) => (DEFAULT_EFFORT_WEIGHT, "default"),
        };
        let mut front = match (&overrides.front, &b.front) {
            (Some(f), _) | (None, Some(f)) => f.clone(),
            (None, None) => DEFAULT_FRONT.to_vec(),
        };
        if front.len() > MAX_FRONT_POINTS {
            bail!(
                "{source}: bounds.front has {} effort weights, at most {MAX_FRONT_POINTS}",
                front.len()
            );
        }
        for (i, &r) in front.iter().enumerate() {
            positive(&format!("{source}: bounds.front[{i}]"), r)?;
        }
        front.sort_by(|a, b| b.total_cmp(a));
        front.dedup();
        let d = MeasurementNoise::default();
        let n = &b.noise;
        let noise = MeasurementNoise {
            deflection: n.deflection.unwrap_or(d.deflection),
            rate: n.rate.unwrap_or(d.rate),
            acceleration: n.acceleration.unwrap_or(d.acceleration),
            velocity: n.velocity.unwrap_or(d.velocity),
            actuator: n.actuator.unwrap_or(d.actuator),
        };
        for (k, v) in [
            ("deflection", noise.deflection),
            ("rate", noise.rate),
            ("acceleration", noise.acceleration),
            ("velocity", noise.velocity),
            ("actuator", noise.actuator),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!(
                    "{source}: bounds.noise.{k} = {v}: must be finite and positive (the \
                     full-order design needs noise on every measurement, D21 of full row rank)"
                );
            }
        }
        Ok(Self {
            effort_weight,
            effort_weight_source: effort_weight_source.into(),
            front,
            noise,
            skyhook: overrides.skyhook.or(b.skyhook).unwrap_or(true),
        })
    }
}
