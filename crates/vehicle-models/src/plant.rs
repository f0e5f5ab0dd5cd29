//! Assembly of the generalized plant of eq. (14) (section 2.4): vehicle (eqs. 1-5) + road
//! shaping filters (eq. 12) + Padé wheelbase delays + ISO 2631 filter (eq. 13) + weights
//! (eq. 38).
//!
//! # State ordering
//! `x = [q (nq); q̇ (nq); road states; comfort-filter states per comfort point]`, the road states
//! those of [`shaping_filters::TwoTrackRoad::excitation`]: for the paper's independent tracks,
//! road filter per track (left, right), then Padé states per track per rear axle (track-major,
//! axle ascending).
//!
//! # Tyre damping (eqs. 2-3)
//! Instead of the state shift `q̇ − M⁻¹Bv q0` of eq. (2), the road states are part of `x` and
//! the road velocity is taken from the road dynamics: `q0 = Cr xr`, `q̇0 = Cr Ar xr + Cr Br w`
//! (the road displacement is strictly proper in `w`, so this is exact). The mechanical state is
//! then the true `[q; q̇]`; with tyre damping `B1` has entries in the `q̇` rows (the wheels'
//! accelerations see white noise) but `D11 = D21 = 0` still hold, and every output keeps its
//! physical meaning. Without tyre damping (`Bv = 0`) it is eq. (3) exactly.
//!
//! # Road (section 2.2)
//! Built by shaping-filters' road API from the [`RoadSpec`] (its `model` chooses the track
//! model): one [`shaping_filters::TrackLayout`] per track present (left first), whose lead axle
//! is the track's frontmost; with the paper's [`TwoTrackRoad::Independent`] each track is
//! driven by its own unit white noise `w` through `G(s) = √(2π Gr V)/(s + 2π V Ω0)` (eq. 12),
//! the road under the lead axle. Each further axle on the track sees it delayed by
//! `(x_front − x_axle)/V` through its own `[N/N]` Padé approximant (one per track per rear
//! axle), realized by [`shaping_filters::pade_delay`] (balanced; a companion-form realization
//! is too ill-conditioned at `T ≈ 0.09 s`: the H2 norm of the paper's plant moved in the 4th
//! digit at `N = 4`). Each contact's row of `q0 = Cr xr` is the excitation's output row of its
//! track and axle.

use crate::error::{invalid, Result, VehicleError};
use crate::model::{LinearVehicle, Track, VehicleModel};
pub use crate::weights::CostWeights;
use lti_core::{GeneralizedPlant, StateSpace};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
pub use shaping_filters::{ComfortFilter, RoadClass, RoadSpec, TwoTrackRoad};
use shaping_filters::{FilterError, TrackLayout};

/// Everything besides the vehicle that defines the plant: road, comfort filter
/// (`"paper"`, eq. 13, the default; `"wk"`, the full ISO 2631-1 Wk; `"wd"`), weights.
/// Default: the paper's section 4 problem.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Road and speed.
    #[serde(default)]
    pub road: RoadSpec,
    /// Comfort filter of every comfort point that does not name its own
    /// ([`crate::ComfortPoint::filter`]).
    #[serde(default)]
    pub comfort_filter: ComfortFilter,
    /// Cost weights.
    #[serde(default)]
    pub weights: CostWeights,
    /// Append the absolute vertical velocities to the measurements `y`, after every other
    /// measurement: per channel with a contact, `vbody <c>` (the body attachment point's,
    /// m/s) then `vwheel <c>` (the wheel's), what a skyhook or groundhook damper feeds back
    /// ([`VehiclePlant::absolute_velocity_measurements`]). Default `false` (the paper's
    /// measurements, eq. 37); not written when `false`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub absolute_velocities: bool,
}

/// What a physical output measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// Comfort-weighted acceleration of comfort point `i` (absolute vertical, or lateral from
    /// roll; see [`crate::comfort`]), m/s².
    ComfortAcceleration(usize),
    /// Body heave velocity, m/s.
    HeaveVelocity,
    /// Body roll rate, rad/s.
    RollRate,
    /// Body pitch rate, rad/s.
    PitchRate,
    /// Suspension deflection of channel `i`, m.
    Deflection(usize),
    /// Dynamic tyre force of contact `i`, N.
    TyreForce(usize),
    /// The force `u_i` of channel `i` (its actuator force; for a passive channel the
    /// spring–damper(–inerter) force), N: `Cp` row 0, `Dp` row the unit vector `e_i`.
    ActuatorForce(usize),
}

/// One unweighted physical output `z_p = Cp x + Dp u`.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalOutput {
    /// Name, e.g. `"seat_acceleration[driver]"`, `"comfort[driver_floor]"`,
    /// `"heave_velocity"`, `"deflection[fl]"`, `"tyre_force[rr]"`, `"actuator_force[fl]"`.
    pub name: String,
    /// What it measures.
    pub kind: OutputKind,
    /// SI unit (`"m/s^2"`, `"m/s"`, `"rad/s"`, `"m"`, `"N"`).
    pub unit: &'static str,
    /// The weight it carries in `z` (0: not in `z`).
    pub weight: f64,
}

/// A generalized plant with the metadata needed to interpret it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehiclePlant {
    /// `(A, B1, B2, C1, D12, C2)` of eq. (14), with `D11 = D21 = D22 = 0` for the paper filter
    /// and a vehicle without inerters. The `d̈` measurements of inerters depend on the forces
    /// `u` through the mass matrix (`D22 ≠ 0`) and, with tyre damping, on `w` (`D21 ≠ 0`).
    pub plant: GeneralizedPlant,
    /// The vehicle model it was built from.
    pub vehicle: LinearVehicle,
    /// The road, filter and weights it was built with.
    pub spec: PlantSpec,
    /// One name per state (ordering in the module docs).
    pub state_names: Vec<String>,
    /// One name per disturbance `w` (`"road left"`, `"road right"`).
    pub disturbance_names: Vec<String>,
    /// One name per control `u` (the channel names).
    pub control_names: Vec<String>,
    /// One name per measurement: `[d <c>, ddot <c>]` per channel (eq. 37), then `dddot <c>`
    /// per channel with an inerter, then with [`PlantSpec::absolute_velocities`]
    /// `[vbody <c>, vwheel <c>]` per channel with a contact.
    pub measurement_names: Vec<String>,
    /// One name per cost output `z` (the physical output names with nonzero weight, eq. 38 order).
    pub cost_names: Vec<String>,
    /// Physical outputs, rows of `cp`/`dp`.
    pub physical: Vec<PhysicalOutput>,
    /// `Cp` (`np x n`), unweighted physical outputs.
    pub cp: DMatrix<f64>,
    /// `Dp` (`np x nu`).
    pub dp: DMatrix<f64>,
}

impl VehiclePlant {
    /// The passive gain structure of this plant's vehicle ([`crate::passive_structure`] with
    /// the nonnegative [`structured_h2::Transform::Square`]).
    pub fn passive_structure(&self, symmetry: crate::Symmetry) -> Result<crate::PassiveStructure> {
        crate::passive_structure_default(&self.vehicle, symmetry)
    }
    /// The indices in `y` of the absolute velocity measurements `(vbody <c>, vwheel <c>)` of
    /// channel `i` ([`PlantSpec::absolute_velocities`]); `None` for a plant built without them,
    /// a channel without a contact (a designed seat) or `i` out of range.
    pub fn absolute_velocity_measurements(&self, i: usize) -> Option<(usize, usize)> {
        let name = &self.vehicle.channels.get(i)?.name;
        let find = |what: &str| {
            let m = format!("{what} {name}");
            self.measurement_names.iter().position(|n| *n == m)
        };
        Some((find("vbody")?, find("vwheel")?))
    }
    /// Index of the physical output named `name`.
    pub fn physical_index(&self, name: &str) -> Option<usize> {
        self.physical.iter().position(|p| p.name == name)
    }

    /// The effective gain `Φ = (I − F D22)⁻¹ F` of the loop `u = F y`,
    /// `y = C2 x + D21 w + D22 u` (so that `u = Φ (C2 x + D21 w)`): `F` itself when `D22 = 0`
    /// (a vehicle without inerters).
    ///
    /// Errors: `f` not `nu x ny` (a [`VehicleError::InvalidField`] `gain`), not finite, or
    /// `I − F D22` singular (the loop is ill posed: an inerter gain cancelling the mass it acts
    /// on; both [`lti_core::GeneralizedPlant::effective_gain`]'s errors).
    pub fn effective_gain(&self, f: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        let g = &self.plant;
        let (nu, ny) = (g.n_controls(), g.n_measurements());
        if f.shape() != (nu, ny) {
            return Err(invalid(
                "gain",
                format!("is {}x{}, expected {nu}x{ny}", f.nrows(), f.ncols()),
            ));
        }
        Ok(g.effective_gain(f)?)
    }

    /// The closed loop `u = F y` from the road noise `w` to the physical outputs `outputs`
    /// (indices into [`VehiclePlant::physical`], rows of `cp`/`dp`, in the order given), with
    /// the effective gain `Φ` ([`VehiclePlant::effective_gain`]; `Φ = F` without inerters):
    ///
    /// ```text
    /// (A + B2 Φ C2,  B1 + B2 Φ D21,  (Cp + Dp Φ C2)[outputs, :],  (Dp Φ D21)[outputs, :])
    /// ```
    ///
    /// Its H2 norm per output is that output's RMS under unit white road noise (what
    /// [`crate::report()`] gives); it is the system behind frequency responses and simulations
    /// of the physical outputs. The loop is not checked for stability.
    ///
    /// Errors: `f` not `nu x ny` (`nu` controls by the plant's measurements) or not finite,
    /// an ill-posed loop ([`VehiclePlant::effective_gain`]), an index not below the number of
    /// physical outputs, and [`VehicleError::InconsistentModel`] for a plant whose `cp`/`dp` do
    /// not fit its state, controls and outputs.
    pub fn physical_closed_loop(&self, f: &DMatrix<f64>, outputs: &[usize]) -> Result<StateSpace> {
        let g = &self.plant;
        let (nu, ny, n) = (g.n_controls(), g.n_measurements(), g.n_states());
        if f.shape() != (nu, ny) {
            return Err(invalid(
                "gain",
                format!("is {}x{}, expected {nu}x{ny}", f.nrows(), f.ncols()),
            ));
        }
        let np = self.physical.len();
        let inconsistent = |reason: String| VehicleError::InconsistentModel {
            model: self.vehicle.name.clone(),
            reason,
        };
        if self.cp.shape() != (np, n) || self.dp.shape() != (np, nu) {
            return Err(inconsistent(format!(
                "Cp is {}x{} and Dp {}x{}, expected {np}x{n} and {np}x{nu} ({np} physical \
                 outputs, {n} states, {nu} controls)",
                self.cp.nrows(),
                self.cp.ncols(),
                self.dp.nrows(),
                self.dp.ncols()
            )));
        }
        if let Some((k, &i)) = outputs.iter().enumerate().find(|&(_, &i)| i >= np) {
            return Err(invalid(
                format!("outputs[{k}]"),
                format!("is {i}, but the plant has {np} physical outputs"),
            ));
        }
        let cl = g.close_static(f)?;
        let phi = self.effective_gain(f)?;
        let cpc = &self.cp + &self.dp * &phi * &g.c2;
        let dpc = &self.dp * &phi * &g.d21;
        let c = DMatrix::from_fn(outputs.len(), cpc.ncols(), |i, j| cpc[(outputs[i], j)]);
        let d = DMatrix::from_fn(outputs.len(), dpc.ncols(), |i, j| dpc[(outputs[i], j)]);
        let (a, b, _, _) = cl.into_parts();
        Ok(StateSpace::new(a, b, c, d)?)
    }
}

struct RoadModel {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// `q0 = c xr`, one row per contact.
    c: DMatrix<f64>,
    state_names: Vec<String>,
    input_names: Vec<String>,
}

/// A road field error as the plant's (`road.<field>`).
fn road_error(e: FilterError) -> VehicleError {
    match e {
        FilterError::InvalidRoad { field, reason } => invalid(format!("road.{field}"), reason),
        e => VehicleError::Filter(e),
    }
}

/// The road states of `v` under `road`: one [`TrackLayout`] per track present (left first),
/// its lead axle the track's lowest axle index, each further axle at `x_lead − x` behind it
/// (`x` the frontmost contact of the axle on the track), built by
/// [`RoadSpec::excitation`]; `c` picks the output row of each contact's track and axle.
fn road_model(v: &LinearVehicle, road: &RoadSpec) -> Result<RoadModel> {
    let mut tracks: Vec<Track> = v.contacts.iter().map(|c| c.track).collect();
    tracks.sort();
    tracks.dedup();
    let x_of = |t: Track, a: usize| {
        v.contacts
            .iter()
            .filter(|c| c.track == t && c.axle == a)
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut layouts = Vec::with_capacity(tracks.len());
    for &t in &tracks {
        let on = v.contacts.iter().filter(|c| c.track == t);
        let a0 = on.clone().map(|c| c.axle).min().unwrap_or(0);
        let mut axles: Vec<usize> = on.map(|c| c.axle).filter(|&a| a != a0).collect();
        axles.sort();
        axles.dedup();
        let behind: Vec<(usize, f64)> = axles.iter().map(|&a| (a, x_of(t, a))).collect();
        let layout =
            TrackLayout::from_positions(t.as_str(), (a0, x_of(t, a0)), &behind).map_err(|e| {
                VehicleError::InconsistentModel {
                    model: v.name.clone(),
                    reason: e.to_string(),
                }
            })?;
        layouts.push(layout);
    }
    let ex = road.excitation(&layouts).map_err(road_error)?;
    let rows = ex.system.c();
    let mut c = DMatrix::zeros(v.contacts.len(), rows.ncols());
    for (j, ct) in v.contacts.iter().enumerate() {
        let ti = tracks.iter().position(|&t| t == ct.track).unwrap_or(0);
        if let Some(r) = ex.output_index(ti, ct.axle) {
            c.row_mut(j).copy_from(&rows.row(r));
        }
    }
    Ok(RoadModel {
        a: ex.system.a().clone(),
        b: ex.system.b().clone(),
        c,
        state_names: ex.state_names,
        input_names: ex.input_names,
    })
}

/// The physical outputs of a plant being assembled: their metadata and their rows of `Cp`, `Dp`
/// and `D11` (`nu` controls, `nw` disturbances).
struct OutputRows {
    nu: usize,
    nw: usize,
    physical: Vec<PhysicalOutput>,
    cp: Vec<DVector<f64>>,
    dp: Vec<DVector<f64>>,
    d11: Vec<DVector<f64>>,
}

impl OutputRows {
    /// Adds an output `row · x` without feedthrough from `u` or `w`.
    fn simple(
        &mut self,
        name: String,
        kind: OutputKind,
        unit: &'static str,
        weight: f64,
        row: DVector<f64>,
    ) {
        self.cp.push(row);
        self.dp.push(DVector::zeros(self.nu));
        self.d11.push(DVector::zeros(self.nw));
        self.physical.push(PhysicalOutput {
            name,
            kind,
            unit,
            weight,
        });
    }
}

/// Row `i` of the `n x n` identity.
fn unit_row(n: usize, i: usize) -> DVector<f64> {
    let mut r = DVector::zeros(n);
    r[i] = 1.0;
    r
}

/// The body rate outputs (heave velocity, roll and pitch rates, those of `v`'s DOFs), from the
/// velocity states at `o_v`.
fn rate_outputs(v: &LinearVehicle, w: &CostWeights, n: usize, o_v: usize, out: &mut OutputRows) {
    if let Some(h) = v.heave_dof {
        out.simple(
            "heave_velocity".into(),
            OutputKind::HeaveVelocity,
            "m/s",
            w.heave_velocity,
            unit_row(n, o_v + h),
        );
    }
    if let Some(r) = v.roll_dof {
        out.simple(
            "roll_rate".into(),
            OutputKind::RollRate,
            "rad/s",
            w.roll_rate,
            unit_row(n, o_v + r),
        );
    }
    if let Some(p) = v.pitch_dof {
        out.simple(
            "pitch_rate".into(),
            OutputKind::PitchRate,
            "rad/s",
            w.pitch_rate,
            unit_row(n, o_v + p),
        );
    }
}

/// The deflection output of every channel, and the measurements `[d_i, ḋ_i]` (eq. 37): `C2`
/// and the measurement names.
fn deflection_outputs(
    v: &LinearVehicle,
    w: &CostWeights,
    n: usize,
    o_v: usize,
    out: &mut OutputRows,
) -> (DMatrix<f64>, Vec<String>) {
    let (nq, nu) = (v.n_dof(), v.n_channels());
    let mut c2 = DMatrix::zeros(2 * nu, n);
    let mut measurement_names = Vec::new();
    for (i, ch) in v.channels.iter().enumerate() {
        let mut row = DVector::zeros(n);
        for j in 0..nq {
            row[j] = v.deflection[(i, j)];
            c2[(2 * i, j)] = v.deflection[(i, j)];
            c2[(2 * i + 1, o_v + j)] = v.deflection[(i, j)];
        }
        measurement_names.push(format!("d {}", ch.name));
        measurement_names.push(format!("ddot {}", ch.name));
        // A designed seat's travel is a physical output (for constraints and reports) but not
        // part of the cost: the deflection weight is the suspension's.
        let (name, weight) = match ch.contact {
            Some(_) => (format!("deflection[{}]", ch.name), w.deflection),
            None => (format!("seat_deflection[{}]", ch.name), 0.0),
        };
        out.simple(name, OutputKind::Deflection(i), "m", weight, row);
    }
    (c2, measurement_names)
}

/// The measurements `d̈_i = Cd_i q̈` of the channels with an inerter (after every channel's
/// `[d_i, ḋ_i]`), from the accelerations `q̈ = acc_x x_base + acc_u u + acc_w w`: their rows of
/// `C2` (over the `n` states), `D21` and `D22`, and their names.
fn acceleration_measurements(
    v: &LinearVehicle,
    acc: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
    n: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<String>) {
    let (acc_x, acc_u, acc_w) = acc;
    let chans = v.inerter_channels();
    let mut c2 = DMatrix::zeros(chans.len(), n);
    let mut d21 = DMatrix::zeros(chans.len(), acc_w.ncols());
    let mut d22 = DMatrix::zeros(chans.len(), acc_u.ncols());
    let mut names = Vec::with_capacity(chans.len());
    for (r, &i) in chans.iter().enumerate() {
        let cd = v.deflection.row(i);
        c2.view_mut((r, 0), (1, acc_x.ncols()))
            .copy_from(&(cd * acc_x));
        d21.row_mut(r).copy_from(&(cd * acc_w));
        d22.row_mut(r).copy_from(&(cd * acc_u));
        names.push(format!("dddot {}", v.channels[i].name));
    }
    (c2, d21, d22, names)
}

/// The dynamic tyre force output of every contact, `kt (q0 − z_wheel)` with `q0` from the road
/// states at `o_r`.
fn tyre_outputs(
    v: &LinearVehicle,
    road: &RoadModel,
    w: &CostWeights,
    n: usize,
    o_r: usize,
    out: &mut OutputRows,
) {
    let nr = road.a.nrows();
    for (j, ct) in v.contacts.iter().enumerate() {
        let mut row = DVector::zeros(n);
        for k in 0..nr {
            row[o_r + k] = ct.tyre_stiffness * road.c[(j, k)];
        }
        row[ct.wheel_dof] -= ct.tyre_stiffness;
        out.simple(
            format!("tyre_force[{}]", ct.name),
            OutputKind::TyreForce(j),
            "N",
            w.tyre_force,
            row,
        );
    }
}

/// The force output `actuator_force[<channel>]` of every channel: `u_i` itself (`Cp` row 0,
/// `Dp` row `e_i`), weight `ρ` ([`CostWeights::actuator_force`]).
fn actuator_outputs(v: &LinearVehicle, w: &CostWeights, n: usize, out: &mut OutputRows) {
    for (i, ch) in v.channels.iter().enumerate() {
        out.cp.push(DVector::zeros(n));
        out.dp.push(unit_row(out.nu, i));
        out.d11.push(DVector::zeros(out.nw));
        out.physical.push(PhysicalOutput {
            name: format!("actuator_force[{}]", ch.name),
            kind: OutputKind::ActuatorForce(i),
            unit: "N",
            weight: w.actuator_force,
        });
    }
}

/// The absolute velocity measurements ([`PlantSpec::absolute_velocities`]) over the `n`
/// states, velocities at `o_v`: per channel with a contact, the body attachment point's
/// `ż_wheel − ḋ` (with `d = z_wheel − z_body_point`, [`LinearVehicle::deflection`]) and the
/// wheel's `ż_wheel`; their `C2` rows and names.
fn absolute_velocity_measurements(
    v: &LinearVehicle,
    n: usize,
    o_v: usize,
) -> (DMatrix<f64>, Vec<String>) {
    let nq = v.n_dof();
    let chans: Vec<(usize, usize)> = v
        .channels
        .iter()
        .enumerate()
        .filter_map(|(i, ch)| Some((i, v.contacts.get(ch.contact?)?.wheel_dof)))
        .collect();
    let mut c2 = DMatrix::zeros(2 * chans.len(), n);
    let mut names = Vec::with_capacity(2 * chans.len());
    for (r, &(i, wheel)) in chans.iter().enumerate() {
        for j in 0..nq {
            c2[(2 * r, o_v + j)] = -v.deflection[(i, j)];
        }
        c2[(2 * r, o_v + wheel)] += 1.0;
        c2[(2 * r + 1, o_v + wheel)] = 1.0;
        names.push(format!("vbody {}", v.channels[i].name));
        names.push(format!("vwheel {}", v.channels[i].name));
    }
    (c2, names)
}

/// Builds the generalized plant of eq. (14) for `model` under `spec`.
///
/// `z` (eq. 38, rows with nonzero weight, in this order): ISO-weighted seat acceleration per
/// comfort point (`e1`), heave velocity (`e2`), roll rate (`e3`), pitch rate (`e4`),
/// deflection per channel (`e5…`), dynamic tyre force per contact in N (`e9…`), force `u_i`
/// per channel in N (`ρ`, [`CostWeights::actuator_force`]; `D12` rows `ρ e_iᵀ`).
/// `y` (eq. 37): `[d_i, ḋ_i]` per channel, then `d̈_i` per channel with an inerter (the
/// inerter is the gain `b_i` on it, `D22 ≠ 0`), then with [`PlantSpec::absolute_velocities`]
/// the absolute velocities `[vbody_i, vwheel_i]` per channel with a contact. The physical
/// outputs are the same rows unweighted; the forces `actuator_force[<channel>]` are always
/// among them. (A force sees the road noise directly when `D21 ≠ 0`, an inerter on a vehicle
/// with tyre damping: its RMS, and the cost with `ρ > 0`, are then infinite.)
///
/// The comfort points are the seats (`seat_acceleration[<seat>]`) and the body points of the
/// description's `[[comfort_points]]` (`comfort[<name>]`, [`crate::comfort`]), each through
/// its own filter (default `spec.comfort_filter`) with weight `e1` times its factor; a model
/// with neither uses the body's centre of mass (`seat_acceleration[body]`). The acceleration is algebraic in `(x, u, w)` (from eq. 1); it drives the comfort
/// filter, whose output (strictly proper for the paper filter) keeps `D12 = 0`.
pub fn build_plant(model: &dyn VehicleModel, spec: &PlantSpec) -> Result<VehiclePlant> {
    spec.road.validate().map_err(road_error)?;
    spec.weights.validate()?;
    let v = model.linear_model()?;
    v.validate()?;
    let nq = v.n_dof();
    let nm = 2 * nq;
    let nu = v.n_channels();
    let road = road_model(&v, &spec.road)?;
    let nr = road.a.nrows();
    let nw = road.b.ncols();
    let minv =
        v.m.clone()
            .cholesky()
            .ok_or_else(|| VehicleError::InconsistentModel {
                model: v.name.clone(),
                reason: "M is not symmetric positive definite".into(),
            })?
            .inverse();
    // One comfort filter per comfort point (its own, or the spec's), states in point order.
    let filters: Vec<lti_core::StateSpace> = v
        .comfort_points
        .iter()
        .map(|p| p.filter.unwrap_or(spec.comfort_filter).state_space())
        .collect();
    let nh: usize = filters.iter().map(|f| f.n_states()).sum();
    let n = nm + nr + nh;
    let (o_v, o_r, o_h) = (nq, nm, nm + nr);

    // Accelerations q̈ = acc_x x_base + acc_u u + acc_w w, x_base = [q; q̇; xr].
    let mut acc_x = DMatrix::zeros(nq, nm + nr);
    acc_x.view_mut((0, 0), (nq, nq)).copy_from(&(-&minv * &v.k));
    acc_x
        .view_mut((0, nq), (nq, nq))
        .copy_from(&(-&minv * &v.c));
    let road_force = &v.bp * &road.c + &v.bv * &road.c * &road.a;
    acc_x
        .view_mut((0, nm), (nq, nr))
        .copy_from(&(&minv * road_force));
    let acc_u = &minv * &v.bu;
    let acc_w = &minv * &v.bv * &road.c * &road.b;

    let mut a = DMatrix::zeros(n, n);
    let mut b1 = DMatrix::zeros(n, nw);
    let mut b2 = DMatrix::zeros(n, nu);
    for i in 0..nq {
        a[(i, o_v + i)] = 1.0;
    }
    a.view_mut((o_v, 0), (nq, nm + nr)).copy_from(&acc_x);
    b1.view_mut((o_v, 0), (nq, nw)).copy_from(&acc_w);
    b2.view_mut((o_v, 0), (nq, nu)).copy_from(&acc_u);
    a.view_mut((o_r, o_r), (nr, nr)).copy_from(&road.a);
    b1.view_mut((o_r, 0), (nr, nw)).copy_from(&road.b);

    let mut state_names: Vec<String> = v.dof_names.iter().map(|d| format!("q {d}")).collect();
    state_names.extend(v.dof_names.iter().map(|d| format!("qdot {d}")));
    state_names.extend(road.state_names.iter().cloned());

    // Physical outputs.
    let mut out = OutputRows {
        nu,
        nw,
        physical: Vec::new(),
        cp: Vec::new(),
        dp: Vec::new(),
        d11: Vec::new(),
    };
    let w = &spec.weights;
    let mut o = o_h;
    for (pi, (p, filt)) in v.comfort_points.iter().zip(&filters).enumerate() {
        let rx = p.row.transpose() * &acc_x; // 1 x (nm+nr)
        let ru = p.row.transpose() * &acc_u;
        let rw = p.row.transpose() * &acc_w;
        let nh1 = filt.n_states();
        a.view_mut((o, o), (nh1, nh1)).copy_from(filt.a());
        let fb = filt.b().column(0).clone_owned();
        a.view_mut((o, 0), (nh1, nm + nr)).copy_from(&(&fb * &rx));
        b2.view_mut((o, 0), (nh1, nu)).copy_from(&(&fb * &ru));
        b1.view_mut((o, 0), (nh1, nw)).copy_from(&(&fb * &rw));
        let fd = filt.d()[(0, 0)];
        let mut row = DVector::zeros(n);
        for j in 0..nm + nr {
            row[j] = fd * rx[(0, j)];
        }
        for k in 0..nh1 {
            row[o + k] = filt.c()[(0, k)];
            state_names.push(format!("comfort {} {k}", p.name));
        }
        out.cp.push(row);
        out.dp.push((fd * ru).transpose());
        out.d11.push((fd * rw).transpose());
        out.physical.push(PhysicalOutput {
            name: p.output_name(),
            kind: OutputKind::ComfortAcceleration(pi),
            unit: "m/s^2",
            weight: w.seat_acceleration * p.weight,
        });
        o += nh1;
    }
    rate_outputs(&v, w, n, o_v, &mut out);
    let (c2, mut measurement_names) = deflection_outputs(&v, w, n, o_v, &mut out);
    let (c2_acc, d21_acc, d22_acc, acc_names) =
        acceleration_measurements(&v, (&acc_x, &acc_u, &acc_w), n);
    measurement_names.extend(acc_names);
    let (c2_abs, abs_names) = if spec.absolute_velocities {
        absolute_velocity_measurements(&v, n, o_v)
    } else {
        (DMatrix::zeros(0, n), Vec::new())
    };
    measurement_names.extend(abs_names);
    let ny = c2.nrows() + c2_acc.nrows() + c2_abs.nrows();
    // `top` over `bottom`, padded with zero rows to `ny`.
    let stack = |top: DMatrix<f64>, bottom: &DMatrix<f64>| {
        let rows = top.nrows();
        let mut m = top.resize_vertically(ny, 0.0);
        m.view_mut((rows, 0), (bottom.nrows(), bottom.ncols()))
            .copy_from(bottom);
        m
    };
    let mut c2 = stack(c2, &c2_acc);
    c2.view_mut((ny - c2_abs.nrows(), 0), (c2_abs.nrows(), n))
        .copy_from(&c2_abs);
    let d21 = stack(DMatrix::zeros(2 * nu, nw), &d21_acc);
    let d22 = stack(DMatrix::zeros(2 * nu, nu), &d22_acc);
    tyre_outputs(&v, &road, w, n, o_r, &mut out);
    actuator_outputs(&v, w, n, &mut out);
    let OutputRows {
        physical,
        cp: cp_rows,
        dp: dp_rows,
        d11: d11_rows,
        ..
    } = out;
    let np = physical.len();
    let cp = DMatrix::from_fn(np, n, |i, j| cp_rows[i][j]);
    let dp = DMatrix::from_fn(np, nu, |i, j| dp_rows[i][j]);
    let sel: Vec<usize> = (0..np).filter(|&i| physical[i].weight > 0.0).collect();
    let c1 = DMatrix::from_fn(sel.len(), n, |i, j| {
        physical[sel[i]].weight * cp[(sel[i], j)]
    });
    let d12 = DMatrix::from_fn(sel.len(), nu, |i, j| {
        physical[sel[i]].weight * dp[(sel[i], j)]
    });
    let d11 = DMatrix::from_fn(sel.len(), nw, |i, j| {
        physical[sel[i]].weight * d11_rows[sel[i]][j]
    });
    let cost_names = sel.iter().map(|&i| physical[i].name.clone()).collect();
    let plant = GeneralizedPlant::new(a, b1, b2, c1, d11, d12, c2, d21, d22)?;
    Ok(VehiclePlant {
        plant,
        disturbance_names: road.input_names,
        control_names: v.channels.iter().map(|c| c.name.clone()).collect(),
        measurement_names,
        cost_names,
        physical,
        cp,
        dp,
        state_names,
        vehicle: v,
        spec: spec.clone(),
    })
}
