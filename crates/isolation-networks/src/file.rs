//! The serialized form of a network study: what a TOML file says, field by field, before any
//! check (see the [crate docs](crate) for the meaning of every field). Unknown fields are
//! rejected everywhere.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A whole network file: the `[network]` table marks it as a network study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkFile {
    /// The `[network]` table (name and description).
    pub network: NetworkHeader,
    /// `[bodies.<name>]`: point masses and rigid bodies.
    #[serde(default)]
    pub bodies: BTreeMap<String, BodyFile>,
    /// `[points]`: named attachment points `{ body = "...", at = [x, y, z] }`.
    #[serde(default)]
    pub points: BTreeMap<String, PointFile>,
    /// `[bases.<name>]`: moving supports driven by a base-displacement excitation.
    #[serde(default)]
    pub bases: BTreeMap<String, BaseFile>,
    /// `[[elements]]`: two-terminal passive networks.
    #[serde(default)]
    pub elements: Vec<ElementFile>,
    /// `[[mounts]]`: three-axis mounts (three elements along local axes).
    #[serde(default)]
    pub mounts: Vec<MountFile>,
    /// `[[actuators]]`: force channels with structured static feedback.
    #[serde(default)]
    pub actuators: Vec<ActuatorFile>,
    /// `[[excitations]]`: independent unit white noises through filters.
    #[serde(default)]
    pub excitations: Vec<ExcitationFile>,
    /// `[[outputs]]`: the weighted outputs whose variances make the cost.
    #[serde(default)]
    pub outputs: Vec<OutputFile>,
    /// Sections of the study that runs the network (`[optimizer]`, `[[constraints]]`,
    /// `[[designs]]`, read by the design-study library): kept as TOML values, not read here.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimizer: Option<toml::Value>,
    /// See [`NetworkFile::optimizer`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constraints: Option<toml::Value>,
    /// See [`NetworkFile::optimizer`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub designs: Option<toml::Value>,
    /// See [`NetworkFile::optimizer`] (`[reference]`: published values to print beside an
    /// optimum).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<toml::Value>,
}

/// The `[network]` table.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkHeader {
    /// A short name.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
}

/// A body: a point mass (`direction` given: one DOF along it) or a rigid body (`inertia` or
/// `principal` given: the DOFs listed in `dofs`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFile {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Point mass: the unit direction of its one DOF (normalized; nonzero).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// Point mass: its position, m (default the origin).
    #[serde(default)]
    pub position: Option<[f64; 3]>,
    /// Rigid body: the 3x3 inertia tensor about the centre of gravity, kg m² (rows).
    #[serde(default)]
    pub inertia: Option<[[f64; 3]; 3]>,
    /// Rigid body: principal moments of inertia, kg m² (with `axes`).
    #[serde(default)]
    pub principal: Option<[f64; 3]>,
    /// Rigid body: the principal axes (rows, orthonormal; default the global axes).
    #[serde(default)]
    pub axes: Option<[[f64; 3]; 3]>,
    /// Rigid body: the centre of gravity, m (default the origin).
    #[serde(default)]
    pub cg: Option<[f64; 3]>,
    /// Rigid body: its DOFs, a subset of `x, y, z, roll, pitch, yaw` (default all six).
    #[serde(default)]
    pub dofs: Option<Vec<String>>,
}

/// A named point on a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointFile {
    /// The body the point is attached to.
    pub body: String,
    /// Its position, m (default the body's centre of gravity or position).
    #[serde(default)]
    pub at: Option<[f64; 3]>,
}

/// A moving support point: its displacement along `direction` is set by one
/// `base_displacement` excitation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseFile {
    /// Unit direction of the base's motion.
    pub direction: [f64; 3],
}

/// A coefficient: a fixed number or a design variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Coefficient {
    /// A fixed value in SI units.
    Fixed(f64),
    /// A designed value.
    Design(DesignVariable),
}

impl Default for Coefficient {
    /// A fixed zero.
    fn default() -> Self {
        Coefficient::Fixed(0.0)
    }
}

/// A design variable `{ start, min, max, tie }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignVariable {
    /// Start value of the optimization.
    pub start: f64,
    /// Lower bound (elements: default 0; actuator gains: default unbounded).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound (default unbounded; with `min`: the interval map of eq. 36).
    #[serde(default)]
    pub max: Option<f64>,
    /// Parameter name shared by every coefficient with the same tie (symmetric mounts).
    #[serde(default)]
    pub tie: Option<String>,
}

/// A two-terminal element between `from` and `to` along `direction`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementFile {
    /// Name (unique among elements and mounts' elements).
    pub name: String,
    /// First terminal: a point, a body (its cg), `"ground"` or a base.
    pub from: String,
    /// Second terminal.
    pub to: String,
    /// Unit axis `e`; default the direction of `from` (or `to`) when it is a point mass.
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// The network written in one line, e.g. `"k | series(c, b)"` (symbols named in
    /// `coefficients`); without it, the parallel combination of `spring`, `damper`, `inerter`.
    #[serde(default)]
    pub law: Option<String>,
    /// The coefficients of the symbols of `law`.
    #[serde(default)]
    pub coefficients: BTreeMap<String, Coefficient>,
    /// Spring stiffness, N/m (without `law`).
    #[serde(default)]
    pub spring: Option<Coefficient>,
    /// Damping coefficient, N s/m (without `law`).
    #[serde(default)]
    pub damper: Option<Coefficient>,
    /// Inertance, kg (without `law`).
    #[serde(default)]
    pub inerter: Option<Coefficient>,
}

/// A three-axis mount: three spring–damper elements along the local axes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountFile {
    /// Name; its elements are `<name>.u`, `<name>.v`, `<name>.w`.
    pub name: String,
    /// First terminal.
    pub from: String,
    /// Second terminal.
    pub to: String,
    /// Local axes as rows (orthonormal); default the global axes.
    #[serde(default)]
    pub axes: Option<[[f64; 3]; 3]>,
    /// Local frame by Euler angles `[roll, pitch, yaw]`, rad (`R = Rz(yaw) Ry(pitch) Rx(roll)`,
    /// local axes are the columns of `R`); exclusive with `axes`.
    #[serde(default)]
    pub euler: Option<[f64; 3]>,
    /// Stiffness per local axis, N/m.
    pub stiffness: [Coefficient; 3],
    /// Damping per local axis, N s/m (default none).
    #[serde(default)]
    pub damping: Option<[Coefficient; 3]>,
}

/// An actuator: a force channel between two terminals along `direction`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFile {
    /// Name.
    pub name: String,
    /// First terminal.
    pub from: String,
    /// Second terminal.
    pub to: String,
    /// Unit axis of the force.
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// The terms of its static feedback law.
    pub feedback: Vec<FeedbackFile>,
}

/// One term `gain · measurement` of an actuator's force.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeedbackFile {
    /// `"velocity"` (of `point` along `direction`), `"deflection"` or `"deflection_rate"` (of
    /// `element`).
    pub measure: String,
    /// The point (velocity).
    #[serde(default)]
    pub point: Option<String>,
    /// The direction (velocity).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// The element (deflection, deflection rate).
    #[serde(default)]
    pub element: Option<String>,
    /// The gain: N s/m for a velocity, N/m for a deflection, N s/m for a rate.
    pub gain: Coefficient,
}

/// An excitation: one unit white noise through a filter.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationFile {
    /// Name.
    pub name: String,
    /// `"force"`, `"torque"`, `"ground_acceleration"` or `"base_displacement"`.
    pub kind: String,
    /// Force: the point; torque: the body.
    #[serde(default)]
    pub point: Option<String>,
    /// Base displacement: the base.
    #[serde(default)]
    pub base: Option<String>,
    /// Force, torque, ground acceleration: the unit direction.
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// `"white"` (default), `"low_pass"`, `"tone"`, `"kanai_tajimi"`; base displacement:
    /// `"white_velocity"` (default) or `"band_limited_velocity"`.
    #[serde(default)]
    pub spectrum: Option<String>,
    /// Intensity `q` of the white noise driving the filter (see the crate docs).
    #[serde(default)]
    pub intensity: Option<f64>,
    /// Tone: RMS value of the force (instead of `intensity`).
    #[serde(default)]
    pub rms: Option<f64>,
    /// Low-pass corner, Hz; base displacement: the integrator's leak corner, Hz.
    #[serde(default)]
    pub cutoff_hz: Option<f64>,
    /// Tone and Kanai–Tajimi: the centre frequency, Hz; band-limited base velocity: its corner.
    #[serde(default)]
    pub frequency_hz: Option<f64>,
    /// Tone and Kanai–Tajimi: the damping ratio of the filter.
    #[serde(default)]
    pub damping_ratio: Option<f64>,
}

/// A weighted output.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    /// Name (unique).
    pub name: String,
    /// `"displacement"`, `"velocity"`, `"acceleration"` (of `point` along `direction`),
    /// `"deflection"`, `"element_force"` (of `element`), `"transmitted_force"` (to `body`).
    pub kind: String,
    /// The point.
    #[serde(default)]
    pub point: Option<String>,
    /// The direction (point outputs, transmitted force).
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// The element (deflection, element force).
    #[serde(default)]
    pub element: Option<String>,
    /// The body a force is transmitted to (`"ground"` or a body name).
    #[serde(default)]
    pub body: Option<String>,
    /// Acceleration: `"wk"` or `"wd"` (ISO 2631-1), default none.
    #[serde(default)]
    pub weighting: Option<String>,
    /// Weight on the variance in the cost (`J = Σ weight · σ²`), default 1.
    #[serde(default)]
    pub weight: Option<f64>,
}
