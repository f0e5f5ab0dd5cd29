//! Assembly of the generalized plant of eq. (14) (section 2.4): vehicle (eqs. 1-5) + road
//! shaping filters (eq. 12) + Padé wheelbase delays + ISO 2631 filter (eq. 13) + weights
//! (eq. 38).
//!
//! # State ordering
//! `x = [q (nq); q̇ (nq); road filter per track (left, right); Padé states per track per rear
//! axle (track-major, axle ascending); comfort-filter states per comfort point]`.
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
//! Each track present is driven by its own unit white noise `w` (left first), through
//! `G(s) = √(2π Gr V)/(s + 2π V Ω0)`; this is the road under the track's frontmost axle. Each
//! further axle on the track sees it delayed by `(x_front − x_axle)/V` through its own `[N/N]`
//! Padé approximant (one per track per rear axle), realized by [`shaping_filters::pade_delay`]
//! (balanced; a companion-form realization is too ill-conditioned at `T ≈ 0.09 s`: the H2 norm
//! of the paper's plant moved in the 4th digit at `N = 4`).

use crate::error::{invalid, Result, VehicleError};
use crate::model::{LinearVehicle, Track, VehicleModel};
use lti_core::{GeneralizedPlant, StateSpace};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
pub use shaping_filters::{ComfortFilter, RoadClass};

/// Road and speed (section 2.2).
///
/// Deserializes from `{ gr = 16e-7, speed = 30.0 }` or `{ class = "b", speed = 30.0 }`
/// (exactly one of `gr` and `class`, Table 1 classes `"a"` … `"h"`), with optional `cutoff`
/// (default 0.005) and `pade_order` (default 4); it serializes with `gr`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RoadSpecRepr", into = "RoadSpecRepr")]
pub struct RoadSpec {
    /// Road roughness coefficient `Gr`, m²/(cycle/m) (Table 1: class B = 16e-7).
    pub gr: f64,
    /// Cut-off spatial frequency `Ω0`, cycle/m (default 0.005).
    pub cutoff: f64,
    /// Vehicle speed `V`, m/s (> 0).
    pub speed: f64,
    /// Order `N` of the `[N/N]` Padé approximant of the wheelbase delay (default 4).
    pub pade_order: usize,
}

/// Serialized form of [`RoadSpec`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RoadSpecRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    class: Option<RoadClass>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gr: Option<f64>,
    #[serde(default = "default_cutoff")]
    cutoff: f64,
    speed: f64,
    #[serde(default = "default_pade")]
    pade_order: usize,
}

impl TryFrom<RoadSpecRepr> for RoadSpec {
    type Error = String;
    fn try_from(r: RoadSpecRepr) -> std::result::Result<Self, String> {
        let gr = match (r.class, r.gr) {
            (Some(c), None) => c.gr(),
            (None, Some(g)) => g,
            (Some(_), Some(_)) => return Err("road: give either `class` or `gr`, not both".into()),
            (None, None) => return Err("road: missing `class` or `gr`".into()),
        };
        let spec = RoadSpec {
            gr,
            cutoff: r.cutoff,
            speed: r.speed,
            pade_order: r.pade_order,
        };
        spec.validate().map_err(|e| e.to_string())?;
        Ok(spec)
    }
}

impl From<RoadSpec> for RoadSpecRepr {
    fn from(s: RoadSpec) -> Self {
        RoadSpecRepr {
            class: None,
            gr: Some(s.gr),
            cutoff: s.cutoff,
            speed: s.speed,
            pade_order: s.pade_order,
        }
    }
}

fn default_cutoff() -> f64 {
    0.005
}
fn default_pade() -> usize {
    4
}

impl RoadSpec {
    /// The paper's section 4 road: class B (`Gr = 16e-7`), `Ω0 = 0.005`, `V = 30 m/s`, Padé 4.
    pub fn paper() -> Self {
        Self {
            gr: 16e-7,
            cutoff: 0.005,
            speed: 30.0,
            pade_order: 4,
        }
    }
    /// A road of ISO class `class` (Table 1) at `speed`, `Ω0 = 0.005`, Padé 4.
    pub fn from_class(class: RoadClass, speed: f64) -> Self {
        Self {
            gr: class.gr(),
            speed,
            ..Self::paper()
        }
    }
    /// Checks that `Gr`, `Ω0` and `V` are finite and positive and `N ≥ 1`.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("road.gr", self.gr),
            ("road.cutoff", self.cutoff),
            ("road.speed", self.speed),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(f, format!("must be finite and > 0, got {v}")));
            }
        }
        if self.pade_order == 0 || self.pade_order > shaping_filters::MAX_PADE_ORDER {
            return Err(invalid(
                "road.pade_order",
                format!(
                    "must be between 1 and {}, got {}",
                    shaping_filters::MAX_PADE_ORDER,
                    self.pade_order
                ),
            ));
        }
        Ok(())
    }
}

impl Default for RoadSpec {
    fn default() -> Self {
        Self::paper()
    }
}

/// Weights `e_i` of the cost outputs (eq. 38). A weight of 0 leaves the output out of `z`
/// (it stays among the physical outputs for reporting). Default: the paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CostWeights {
    /// `e1`, on the ISO-weighted absolute seat acceleration (m/s²), each comfort point. Paper: 1.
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
}

impl CostWeights {
    /// The paper's weights (section 4): 1, 8.3, 8.3, 120, 120, 8.3e-3.
    pub fn paper() -> Self {
        Self {
            seat_acceleration: 1.0,
            heave_velocity: 8.3,
            roll_rate: 8.3,
            pitch_rate: 120.0,
            deflection: 120.0,
            tyre_force: 8.3e-3,
        }
    }
    /// Checks every weight is finite and ≥ 0.
    pub fn validate(&self) -> Result<()> {
        for (f, v) in [
            ("weights.seat_acceleration", self.seat_acceleration),
            ("weights.heave_velocity", self.heave_velocity),
            ("weights.roll_rate", self.roll_rate),
            ("weights.pitch_rate", self.pitch_rate),
            ("weights.deflection", self.deflection),
            ("weights.tyre_force", self.tyre_force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(f, format!("must be finite and >= 0, got {v}")));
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

/// Everything besides the vehicle that defines the plant: road, comfort filter
/// (`"paper"`, eq. 13, the default; `"wk"`, the full ISO 2631-1 Wk; `"wd"`), weights.
/// Default: the paper's section 4 problem.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Road and speed.
    #[serde(default)]
    pub road: RoadSpec,
    /// Comfort filter.
    #[serde(default)]
    pub comfort_filter: ComfortFilter,
    /// Cost weights.
    #[serde(default)]
    pub weights: CostWeights,
}

/// What a physical output measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// Comfort-weighted absolute vertical acceleration of comfort point `i`, m/s².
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
}

/// One unweighted physical output `z_p = Cp x + Dp u`.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalOutput {
    /// Name, e.g. `"seat_acceleration[driver]"`, `"heave_velocity"`, `"deflection[fl]"`,
    /// `"tyre_force[rr]"`.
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
    /// `(A, B1, B2, C1, D12, C2)` of eq. (14), with `D11 = D21 = D22 = 0` for the paper filter.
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
    /// One name per measurement: `[d <c>, ddot <c>]` per channel (eq. 37).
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
    /// Index of the physical output named `name`.
    pub fn physical_index(&self, name: &str) -> Option<usize> {
        self.physical.iter().position(|p| p.name == name)
    }
}

struct RoadModel {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// `q0 = c xr`, one row per contact.
    c: DMatrix<f64>,
    names: Vec<String>,
    tracks: Vec<Track>,
}

fn road_model(v: &LinearVehicle, road: &RoadSpec) -> Result<RoadModel> {
    let mut tracks: Vec<Track> = v.contacts.iter().map(|c| c.track).collect();
    tracks.sort();
    tracks.dedup();
    let filt = shaping_filters::road_filter(road.gr, road.cutoff, road.speed)?;
    let (af, bf, cf) = (filt.a()[(0, 0)], filt.b()[(0, 0)], filt.c()[(0, 0)]);
    // Per track: lead axle and x; further axles with their x.
    struct Delay {
        track: usize,
        axle: usize,
        start: usize,
        sys: StateSpace,
    }
    let mut delays: Vec<Delay> = Vec::new();
    let mut names: Vec<String> = tracks
        .iter()
        .map(|t| format!("road {}", t.as_str()))
        .collect();
    let mut nr = tracks.len();
    let mut lead = Vec::new();
    for (ti, &t) in tracks.iter().enumerate() {
        let on: Vec<_> = v.contacts.iter().filter(|c| c.track == t).collect();
        let a0 = on.iter().map(|c| c.axle).min().unwrap_or(0);
        let x0 = on
            .iter()
            .filter(|c| c.axle == a0)
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max);
        lead.push(a0);
        let mut axles: Vec<usize> = on.iter().map(|c| c.axle).filter(|&a| a != a0).collect();
        axles.sort();
        axles.dedup();
        for a in axles {
            let xa = on
                .iter()
                .filter(|c| c.axle == a)
                .map(|c| c.x)
                .fold(f64::NEG_INFINITY, f64::max);
            let delay = (x0 - xa) / road.speed;
            if !(delay.is_finite() && delay > 0.0) {
                return Err(VehicleError::InconsistentModel {
                    model: v.name.clone(),
                    reason: format!(
                        "axle {a} on the {} track (x = {xa}) is not behind axle {a0} (x = {x0})",
                        t.as_str()
                    ),
                });
            }
            let sys = shaping_filters::pade_delay(road.pade_order, delay)?;
            for k in 0..sys.n_states() {
                names.push(format!("pade {} axle{a} {k}", t.as_str()));
            }
            delays.push(Delay {
                track: ti,
                axle: a,
                start: nr,
                sys,
            });
            nr += road.pade_order;
        }
    }
    let nw = tracks.len();
    let mut a = DMatrix::zeros(nr, nr);
    let mut b = DMatrix::zeros(nr, nw);
    for ti in 0..nw {
        a[(ti, ti)] = af;
        b[(ti, ti)] = bf;
    }
    for d in &delays {
        let n = d.sys.n_states();
        a.view_mut((d.start, d.start), (n, n)).copy_from(d.sys.a());
        for i in 0..n {
            // Padé input = front road displacement cf · x_track.
            a[(d.start + i, d.track)] += d.sys.b()[(i, 0)] * cf;
        }
    }
    let mut c = DMatrix::zeros(v.contacts.len(), nr);
    for (j, ct) in v.contacts.iter().enumerate() {
        let ti = tracks.iter().position(|&t| t == ct.track).unwrap_or(0);
        if ct.axle == lead[ti] {
            c[(j, ti)] = cf;
        } else if let Some(d) = delays.iter().find(|d| d.track == ti && d.axle == ct.axle) {
            let n = d.sys.n_states();
            for i in 0..n {
                c[(j, d.start + i)] = d.sys.c()[(0, i)];
            }
            c[(j, ti)] += d.sys.d()[(0, 0)] * cf;
        }
    }
    Ok(RoadModel {
        a,
        b,
        c,
        names,
        tracks,
    })
}

/// Builds the generalized plant of eq. (14) for `model` under `spec`.
///
/// `z` (eq. 38, rows with nonzero weight, in this order): ISO-weighted seat acceleration per
/// comfort point (`e1`), heave velocity (`e2`), roll rate (`e3`), pitch rate (`e4`),
/// deflection per channel (`e5…`), dynamic tyre force per contact in N (`e9…`).
/// `y` (eq. 37): `[d_i, ḋ_i]` per channel. The physical outputs are the same rows unweighted.
///
/// The comfort points are the seats; a model without seats uses the body's centre of mass
/// (`seat_acceleration[body]`). The seat acceleration is algebraic in `(x, u, w)` (from eq. 1); it drives the comfort
/// filter, whose output (strictly proper for the paper filter) keeps `D12 = 0`.
pub fn build_plant(model: &dyn VehicleModel, spec: &PlantSpec) -> Result<VehiclePlant> {
    spec.road.validate()?;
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
    let filt = spec.comfort_filter.state_space();
    let nh1 = filt.n_states();
    let np_c = v.comfort_points.len();
    let nh = nh1 * np_c;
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
    state_names.extend(road.names.iter().cloned());

    // Physical outputs.
    let mut physical = Vec::new();
    let mut cp_rows: Vec<DVector<f64>> = Vec::new();
    let mut dp_rows: Vec<DVector<f64>> = Vec::new();
    let mut d11_rows: Vec<DVector<f64>> = Vec::new();
    let w = &spec.weights;
    for (pi, p) in v.comfort_points.iter().enumerate() {
        let rx = p.row.transpose() * &acc_x; // 1 x (nm+nr)
        let ru = p.row.transpose() * &acc_u;
        let rw = p.row.transpose() * &acc_w;
        let o = o_h + pi * nh1;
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
        cp_rows.push(row);
        dp_rows.push((fd * ru).transpose());
        d11_rows.push((fd * rw).transpose());
        physical.push(PhysicalOutput {
            name: format!("seat_acceleration[{}]", p.name),
            kind: OutputKind::ComfortAcceleration(pi),
            unit: "m/s^2",
            weight: w.seat_acceleration,
        });
    }
    let mut simple = |name: String, kind, unit, weight, row: DVector<f64>| {
        cp_rows.push(row);
        dp_rows.push(DVector::zeros(nu));
        d11_rows.push(DVector::zeros(nw));
        physical.push(PhysicalOutput {
            name,
            kind,
            unit,
            weight,
        });
    };
    let unit_row = |i: usize| {
        let mut r = DVector::zeros(n);
        r[i] = 1.0;
        r
    };
    if let Some(h) = v.heave_dof {
        simple(
            "heave_velocity".into(),
            OutputKind::HeaveVelocity,
            "m/s",
            w.heave_velocity,
            unit_row(o_v + h),
        );
    }
    if let Some(r) = v.roll_dof {
        simple(
            "roll_rate".into(),
            OutputKind::RollRate,
            "rad/s",
            w.roll_rate,
            unit_row(o_v + r),
        );
    }
    if let Some(p) = v.pitch_dof {
        simple(
            "pitch_rate".into(),
            OutputKind::PitchRate,
            "rad/s",
            w.pitch_rate,
            unit_row(o_v + p),
        );
    }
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
        simple(
            format!("deflection[{}]", ch.name),
            OutputKind::Deflection(i),
            "m",
            w.deflection,
            row,
        );
    }
    for (j, ct) in v.contacts.iter().enumerate() {
        let mut row = DVector::zeros(n);
        for k in 0..nr {
            row[o_r + k] = ct.tyre_stiffness * road.c[(j, k)];
        }
        row[ct.wheel_dof] -= ct.tyre_stiffness;
        simple(
            format!("tyre_force[{}]", ct.name),
            OutputKind::TyreForce(j),
            "N",
            w.tyre_force,
            row,
        );
    }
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
    let plant = GeneralizedPlant::new(
        a,
        b1,
        b2,
        c1,
        d11,
        d12,
        c2,
        DMatrix::zeros(2 * nu, nw),
        DMatrix::zeros(2 * nu, nu),
    )?;
    Ok(VehiclePlant {
        plant,
        disturbance_names: road
            .tracks
            .iter()
            .map(|t| format!("road {}", t.as_str()))
            .collect(),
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
