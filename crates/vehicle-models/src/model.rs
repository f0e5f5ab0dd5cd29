//! The vehicle-model seam: the [`VehicleModel`] trait and the second-order model
//! [`LinearVehicle`] it produces (eq. 1).

use crate::error::{Result, VehicleError};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use shaping_filters::ComfortFilter;

/// Direction of the acceleration a comfort point measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ComfortDirection {
    /// Absolute vertical acceleration of the body point `(x, y)`.
    #[default]
    Vertical,
    /// Lateral acceleration induced by roll at height `z` above the roll axis, `−z φ̈`.
    Lateral,
}

impl ComfortDirection {
    /// `"vertical"` or `"lateral"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ComfortDirection::Vertical => "vertical",
            ComfortDirection::Lateral => "lateral",
        }
    }
}

/// What a [`crate::ComfortPoint`] of a [`crate::LinearVehicle`] is; it decides the name of the
/// plant's output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ComfortKind {
    /// A seat mass (output `seat_acceleration[<seat>]`).
    #[default]
    Seat,
    /// The body's centre of mass of a model without seats or comfort points (output
    /// `seat_acceleration[body]`).
    CentreOfMass,
    /// A body point of the description's `[[comfort_points]]` (output `comfort[<name>]`).
    BodyPoint,
}

/// Gravity used for static wheel loads (the paper's normalization, `docs/model.md`):
/// `g = 9.8 m/s²` (with 9.81 the Table 3 percentages shift by 0.1 %).
pub const GRAVITY: f64 = 9.8;

/// A road track. Each track is excited by its own unit white noise (left and right
/// uncorrelated, section 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Track {
    /// Left wheel track (`y > 0`).
    Left,
    /// Right wheel track (`y < 0`).
    Right,
}

impl Track {
    /// `"left"` or `"right"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Track::Left => "left",
            Track::Right => "right",
        }
    }
}

/// One ground contact (a tyre): column `j` of `Bp`/`Bv` is driven by the road displacement
/// `q0_j` under this contact.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadContact {
    /// Name (the corner's name, e.g. `"fl"`).
    pub name: String,
    /// The road track under the tyre.
    pub track: Track,
    /// Axle index, 0 = front. Contacts of axle `a` on a track see the displacement of the
    /// track's frontmost axle delayed by `(x_front − x)/V`.
    pub axle: usize,
    /// Longitudinal body coordinate of the contact, m (x forward).
    pub x: f64,
    /// Index in `q` of the unsprung mass standing on this tyre.
    pub wheel_dof: usize,
    /// Tyre stiffness `kt`, N/m: the dynamic tyre force is `kt (q0 − z_wheel)`.
    pub tyre_stiffness: f64,
    /// Static wheel load, N (body and seat lever-rule shares + unsprung weight, `g = 9.8`),
    /// used to normalize the contact force (Table 3).
    pub static_load: f64,
}

/// One suspension channel: a designed element (spring + damper, or actuator) whose force is
/// the control `u_i` (column `i` of `Bu`). Its measurements are `y_{2i} = d_i`, `y_{2i+1} =
/// ḋ_i` (eq. 37), and for a channel with an inerter also `d̈_i`, after every channel's
/// `[d, ḋ]` ([`LinearVehicle::acceleration_measurement`]). A corner's channel stands on a tyre (`contact` is `Some`); a designed seat's
/// channel (a seat spring and damper co-designed with the suspension) has no contact.
#[derive(Debug, Clone, PartialEq)]
pub struct SuspensionChannel {
    /// Name (the corner's name, e.g. `"fl"`).
    pub name: String,
    /// Index of the ground contact of the same corner in [`LinearVehicle::contacts`]; `None`
    /// for a channel that is not a corner (a designed seat: its deflection is the seat's
    /// travel relative to the body, and it carries no wheel load).
    pub contact: Option<usize>,
    /// Track of the corner (of a seat: from the sign of its `y`).
    pub track: Track,
    /// Axle index (0 = front). For a channel without contact 0, and not an axle: passive
    /// structures, axle averages and sag limits group only the corners' channels.
    pub axle: usize,
    /// Nominal passive stiffness, N/m.
    pub nominal_stiffness: f64,
    /// Nominal passive damping, N s/m.
    pub nominal_damping: f64,
    /// Nominal inertance of the channel's inerter, kg: `Some` when the channel has one (its
    /// force is then `k d + c ḋ + b d̈` and it measures `d̈`), `None` without.
    pub nominal_inertance: Option<f64>,
}

/// A point whose acceleration `a = row · q̈` is a comfort output: a seat, a body point of the
/// description's `[[comfort_points]]` (vertical, or lateral from roll), or the body's centre of
/// mass when the model has neither (see [`crate::comfort`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ComfortPoint {
    /// Name (the seat's or the comfort point's name, or `"body"`).
    pub name: String,
    /// Row over the generalized coordinates `q`.
    pub row: DVector<f64>,
    /// Seat, body point or centre of mass: decides the output name
    /// ([`ComfortPoint::output_name`]).
    pub kind: ComfortKind,
    /// What the row measures: vertical, or lateral from roll (for labels).
    pub direction: ComfortDirection,
    /// Comfort filter of this point; `None`: the plant's [`crate::PlantSpec::comfort_filter`].
    pub filter: Option<ComfortFilter>,
    /// Factor on `e1` (`weights.seat_acceleration`, eq. 38): the point's weight in `z` is
    /// `e1 · weight` (finite, `≥ 0`; 1 for seats).
    pub weight: f64,
}

impl ComfortPoint {
    /// A seat-kind point (output `seat_acceleration[<name>]`) with the plant's filter and
    /// weight factor 1: what a seat of a description is.
    pub fn seat(name: impl Into<String>, row: DVector<f64>) -> Self {
        Self {
            name: name.into(),
            row,
            kind: ComfortKind::Seat,
            direction: ComfortDirection::Vertical,
            filter: None,
            weight: 1.0,
        }
    }

    /// The name of the plant's physical output for this point: `seat_acceleration[<name>]`
    /// for seats and the centre of mass, `comfort[<name>]` for body points.
    pub fn output_name(&self) -> String {
        match self.kind {
            ComfortKind::Seat | ComfortKind::CentreOfMass => {
                format!("seat_acceleration[{}]", self.name)
            }
            ComfortKind::BodyPoint => format!("comfort[{}]", self.name),
        }
    }
}

/// The linear second-order vehicle model of eq. (1),
/// `M q̈ + C q̇ + K q = Bu u + Bp q0 + Bv q̇0`,
/// with the designed springs and dampers removed from `C`, `K` (their forces are `u`), and the
/// metadata plant assembly needs.
///
/// Invariants checked by [`LinearVehicle::validate`]: `M` is `nq x nq` symmetric positive
/// definite, `C`, `K` are `nq x nq`, `Bu` and `deflection`ᵀ are `nq x nu`, `Bp`, `Bv` are
/// `nq x ncontacts`, every index is in range and every entry finite.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearVehicle {
    /// Model name (for reports and errors).
    pub name: String,
    /// Names of the generalized coordinates `q` (e.g. `"heave"`, `"roll"`, `"pitch"`,
    /// `"wheel fl"`, `"seat driver"`).
    pub dof_names: Vec<String>,
    /// Mass matrix `M` (`nq x nq`).
    pub m: DMatrix<f64>,
    /// Damping matrix `C` without the designed dampers.
    pub c: DMatrix<f64>,
    /// Stiffness matrix `K` without the designed springs.
    pub k: DMatrix<f64>,
    /// Control input matrix `Bu` (`nq x nu`).
    pub bu: DMatrix<f64>,
    /// Road displacement input matrix `Bp` (`nq x ncontacts`).
    pub bp: DMatrix<f64>,
    /// Road velocity input matrix `Bv` (`nq x ncontacts`; nonzero only with tyre damping).
    pub bv: DMatrix<f64>,
    /// Deflection map `Cd` (`nu x nq`): `d = Cd q`, `ḋ = Cd q̇`.
    pub deflection: DMatrix<f64>,
    /// Suspension channels, one per column of `Bu`.
    pub channels: Vec<SuspensionChannel>,
    /// Ground contacts, one per column of `Bp`.
    pub contacts: Vec<RoadContact>,
    /// Index in `q` of the body heave `zb` (m), if any.
    pub heave_dof: Option<usize>,
    /// Index in `q` of the body roll `φ` (rad), if any.
    pub roll_dof: Option<usize>,
    /// Index in `q` of the body pitch `θ` (rad), if any.
    pub pitch_dof: Option<usize>,
    /// Comfort points (seats, then body points; or the body centre of mass).
    pub comfort_points: Vec<ComfortPoint>,
}

impl LinearVehicle {
    /// Number of generalized coordinates `nq`.
    pub fn n_dof(&self) -> usize {
        self.m.nrows()
    }
    /// Number of suspension channels `nu`.
    pub fn n_channels(&self) -> usize {
        self.channels.len()
    }
    /// The channels with an inerter, in channel order (the order of their `d̈` measurements).
    pub fn inerter_channels(&self) -> Vec<usize> {
        (0..self.channels.len())
            .filter(|&i| self.channels[i].nominal_inertance.is_some())
            .collect()
    }
    /// Number of measurements `ny`: `[d_i, ḋ_i]` per channel (eq. 37), then `d̈_i` per channel
    /// with an inerter.
    pub fn n_measurements(&self) -> usize {
        2 * self.n_channels() + self.inerter_channels().len()
    }
    /// Index in `y` of the deflection acceleration `d̈_i` of channel `i`: `2nu + ` its rank
    /// among the channels with an inerter; `None` for a channel without one (or out of range).
    pub fn acceleration_measurement(&self, i: usize) -> Option<usize> {
        self.channels.get(i)?.nominal_inertance?;
        let rank = self.channels[..i]
            .iter()
            .filter(|c| c.nominal_inertance.is_some())
            .count();
        Some(2 * self.n_channels() + rank)
    }
    /// The mass matrix with the nominal inerters added, `M + Cdᵀ diag(b) Cd` (the inerter force
    /// `b d̈` enters as `Bu u = −Cdᵀ u`); `M` itself without inerters.
    pub fn with_nominal_inerters(&self) -> DMatrix<f64> {
        let nu = self.n_channels();
        let bd = DMatrix::from_diagonal(&DVector::from_fn(nu, |i, _| {
            self.channels[i].nominal_inertance.unwrap_or(0.0)
        }));
        &self.m - &self.bu * bd * &self.deflection
    }
    /// Number of axles (1 + the largest axle index).
    pub fn n_axles(&self) -> usize {
        self.channels
            .iter()
            .map(|c| c.axle + 1)
            .chain(self.contacts.iter().map(|c| c.axle + 1))
            .max()
            .unwrap_or(0)
    }

    /// Stiffness and damping matrices with the nominal passive suspension added back:
    /// `K + Cdᵀ diag(k) Cd`, `C + Cdᵀ diag(c) Cd` (the force `u = k d + c ḋ` enters as
    /// `Bu u = −Cdᵀ u`).
    pub fn with_nominal_suspension(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let nu = self.n_channels();
        let kd = DMatrix::from_diagonal(&DVector::from_fn(nu, |i, _| {
            self.channels[i].nominal_stiffness
        }));
        let cd = DMatrix::from_diagonal(&DVector::from_fn(nu, |i, _| {
            self.channels[i].nominal_damping
        }));
        let k = &self.k - &self.bu * kd * &self.deflection;
        let c = &self.c - &self.bu * cd * &self.deflection;
        (k, c)
    }

    /// The nominal passive gain `F` (`nu x ny`, block diagonal as in eq. 7 in its first `2nu`
    /// columns): row `i` has `k_i` at column `2i`, `c_i` at column `2i+1` and, for a channel
    /// with an inerter, `b_i` at its [`LinearVehicle::acceleration_measurement`].
    pub fn nominal_gain(&self) -> DMatrix<f64> {
        let nu = self.n_channels();
        let mut f = DMatrix::zeros(nu, self.n_measurements());
        for (i, ch) in self.channels.iter().enumerate() {
            f[(i, 2 * i)] = ch.nominal_stiffness;
            f[(i, 2 * i + 1)] = ch.nominal_damping;
            if let (Some(j), Some(b)) = (self.acceleration_measurement(i), ch.nominal_inertance) {
                f[(i, j)] = b;
            }
        }
        f
    }

    /// Undamped natural frequencies (Hz, ascending) of the model with the nominal suspension:
    /// square roots of the eigenvalues of `M^{-1/2} K M^{-1/2}` over 2π (`M` with the nominal
    /// inerters, [`LinearVehicle::with_nominal_inerters`]).
    pub fn natural_frequencies_hz(&self) -> Result<Vec<f64>> {
        let (k, _) = self.with_nominal_suspension();
        let l = self
            .with_nominal_inerters()
            .cholesky()
            .ok_or_else(|| self.inconsistent("M is not symmetric positive definite"))?;
        let linv = l
            .l()
            .try_inverse()
            .ok_or_else(|| self.inconsistent("M is singular"))?;
        let s = &linv * k * linv.transpose();
        let s = (&s + s.transpose()) * 0.5;
        let mut f: Vec<f64> = s
            .symmetric_eigenvalues()
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        f.sort_by(|a, b| a.total_cmp(b));
        Ok(f)
    }

    fn inconsistent(&self, reason: impl Into<String>) -> VehicleError {
        VehicleError::InconsistentModel {
            model: self.name.clone(),
            reason: reason.into(),
        }
    }

    /// Checks dimensions, indices, finiteness and that `M` is symmetric positive definite.
    pub fn validate(&self) -> Result<()> {
        let nq = self.m.nrows();
        let nu = self.channels.len();
        let nc = self.contacts.len();
        let shapes: [(&str, &DMatrix<f64>, usize, usize); 7] = [
            ("M", &self.m, nq, nq),
            ("C", &self.c, nq, nq),
            ("K", &self.k, nq, nq),
            ("Bu", &self.bu, nq, nu),
            ("Bp", &self.bp, nq, nc),
            ("Bv", &self.bv, nq, nc),
            ("deflection", &self.deflection, nu, nq),
        ];
        for (name, mat, r, c) in shapes {
            if mat.shape() != (r, c) {
                return Err(self.inconsistent(format!(
                    "{name} is {}x{}, expected {r}x{c}",
                    mat.nrows(),
                    mat.ncols()
                )));
            }
            if mat.iter().any(|v| !v.is_finite()) {
                return Err(self.inconsistent(format!("{name} has a non-finite entry")));
            }
        }
        if nq == 0 || nu == 0 || nc == 0 {
            return Err(self.inconsistent(
                "a model needs at least one coordinate, one suspension channel and one contact",
            ));
        }
        if self.dof_names.len() != nq {
            return Err(self.inconsistent(format!(
                "{} DOF names for {nq} coordinates",
                self.dof_names.len()
            )));
        }
        let asym = (&self.m - self.m.transpose()).amax();
        if asym > 1e-12 * self.m.amax() || self.m.clone().cholesky().is_none() {
            return Err(self.inconsistent("M is not symmetric positive definite"));
        }
        for ch in &self.channels {
            if let Some(b) = ch
                .nominal_inertance
                .filter(|b| !(b.is_finite() && *b >= 0.0))
            {
                return Err(self.inconsistent(format!(
                    "channel `{}` has inertance {b} (must be finite and >= 0)",
                    ch.name
                )));
            }
            if let Some(ct) = ch.contact.filter(|&ct| ct >= nc) {
                return Err(self.inconsistent(format!(
                    "channel `{}` refers to contact {ct} of {nc}",
                    ch.name
                )));
            }
        }
        for ct in &self.contacts {
            if ct.wheel_dof >= nq {
                return Err(self.inconsistent(format!(
                    "contact `{}` refers to coordinate {} of {nq}",
                    ct.name, ct.wheel_dof
                )));
            }
            if !(ct.static_load.is_finite() && ct.static_load > 0.0) {
                return Err(self.inconsistent(format!(
                    "contact `{}` has static load {} (must be > 0)",
                    ct.name, ct.static_load
                )));
            }
        }
        for (name, dof) in [
            ("heave", self.heave_dof),
            ("roll", self.roll_dof),
            ("pitch", self.pitch_dof),
        ] {
            if dof.is_some_and(|d| d >= nq) {
                return Err(self.inconsistent(format!("{name} DOF index out of range")));
            }
        }
        for p in &self.comfort_points {
            if !(p.weight.is_finite() && p.weight >= 0.0) {
                return Err(self.inconsistent(format!(
                    "comfort point `{}` has weight {} (must be finite and >= 0)",
                    p.name, p.weight
                )));
            }
            if self
                .comfort_points
                .iter()
                .filter(|q| q.name == p.name)
                .count()
                > 1
            {
                return Err(self.inconsistent(format!("two comfort points are named `{}`", p.name)));
            }
            if p.row.len() != nq {
                return Err(self.inconsistent(format!(
                    "comfort point `{}` has a row of length {}, expected {nq}",
                    p.name,
                    p.row.len()
                )));
            }
        }
        Ok(())
    }
}

/// A vehicle model that plant assembly ([`crate::build_plant`]) and the passive gain structure
/// ([`crate::passive_structure`]) can use. Implement it to add a model that a
/// [`crate::VehicleDescription`] cannot express (flexible body, extra DOFs, …); the returned
/// [`LinearVehicle`] is validated by its users.
pub trait VehicleModel {
    /// A short name for reports.
    fn name(&self) -> String;
    /// The second-order model of eq. (1) with its channels, contacts and outputs.
    fn linear_model(&self) -> Result<LinearVehicle>;
}

impl VehicleModel for LinearVehicle {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn linear_model(&self) -> Result<LinearVehicle> {
        Ok(self.clone())
    }
}
