//! The result of a network: plain data around the generalized plant.

use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use structured_h2::MonomialStructure;

/// One weighted output of a network study.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputInfo {
    /// The output's name (from the file).
    pub name: String,
    /// Its SI unit (`m`, `m/s`, `m/s^2`, `N`).
    pub unit: String,
    /// Its weight on the variance: `J = Σ weight · σ²` (the cost row is `√weight · z_p`).
    pub weight: f64,
}

/// The generalized plant of a network and everything a front end needs to name and report it.
///
/// The loop is `u = F y` with `F = F(θ)` from [`NetworkPlant::structure`]; the plant has
/// `D22 ≠ 0` when the network contains inerters (their measurements `δ̈` depend on the forces),
/// and the loop is then `u = Φ y`, `Φ = (I − F D22)⁻¹ F`.
#[derive(Debug, Clone)]
pub struct NetworkPlant {
    /// The nine blocks (`x = [q; q̇; s; filter states]`, see [`NetworkPlant::state_names`]).
    pub plant: GeneralizedPlant,
    /// `θ ↦ F(θ)`: one parameter per design variable (tied ones shared), fixed coefficients
    /// and the fictitious-mass corrections in the offset.
    pub structure: MonomialStructure,
    /// The start design `θ0` (from the `start` values).
    pub theta0: Vec<f64>,
    /// Parameter names (the tie name, or `<element>.<symbol>`).
    pub param_names: Vec<String>,
    /// Parameter units (`N/m`, `N s/m`, `kg`, or an actuator gain's unit).
    pub param_units: Vec<String>,
    /// One name per state.
    pub state_names: Vec<String>,
    /// One name per disturbance (the excitations' names).
    pub disturbance_names: Vec<String>,
    /// One name per control channel `u` (element channels, node channels, actuators).
    pub control_names: Vec<String>,
    /// One name per measurement `y`.
    pub measurement_names: Vec<String>,
    /// One name per cost row (the outputs' names).
    pub cost_names: Vec<String>,
    /// The outputs, in cost-row order.
    pub outputs: Vec<OutputInfo>,
    /// Unweighted physical outputs `z_p = Cp x + Dp u` (one row per output).
    pub cp: DMatrix<f64>,
    /// See [`NetworkPlant::cp`].
    pub dp: DMatrix<f64>,
}
