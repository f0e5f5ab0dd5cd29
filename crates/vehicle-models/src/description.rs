//! [`VehicleDescription`]: a plain-data (TOML/JSON) description of a rigid-body vehicle on
//! sprung corners, and the general builder of its matrices (eq. 1).

use crate::comfort::{self, BodyComfortPoint};
use crate::error::{invalid, Result, VehicleError};
pub use crate::fields::ranges;
use crate::fields::{
    damping, distinct, finite, inertance, inertia, mass, nonnegative, num, positive, stiffness,
};
use crate::model::{
    ComfortDirection, ComfortKind, ComfortPoint, LinearVehicle, RoadContact, SuspensionChannel,
    Track, VehicleModel, GRAVITY,
};
pub use crate::parts::{Body, Corner, Seat};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// A rigid sprung body on suspension corners, with optional seats and comfort points.
///
/// Coordinates: body frame at the sprung mass's centre of mass, `x` forward, `y` left, `z` up.
/// A body point at `(x, y)` moves vertically by `zb + y φ − x θ`.
///
/// Which body DOFs exist follows from the inertias given: heave always, roll when
/// `body.roll_inertia` is given, pitch when `body.pitch_inertia` is given. Roll is required
/// when the corners do not all share one `y`, pitch when they do not all share one `x`; an
/// inertia given for a motion the corners cannot restrain is an error. Without a roll DOF the
/// `y` coordinates enter nothing (likewise `x` without pitch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleDescription {
    /// Model name.
    pub name: String,
    /// Free text describing the model and the provenance of its parameters.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub notes: String,
    /// The sprung body.
    pub body: Body,
    /// Suspension corners (one wheel each), in the order of `u`, `y` and the contact outputs.
    pub corners: Vec<Corner>,
    /// Seats (a mass on a spring and damper to a body point).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub seats: Vec<Seat>,
    /// Comfort points on the body without a seat model (`[[comfort_points]]`, see
    /// [`crate::comfort`]): measured after the seats, each with its own filter and weight.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub comfort_points: Vec<BodyComfortPoint>,
}

impl VehicleDescription {
    /// Parses a TOML description (unknown fields are rejected).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| VehicleError::Parse {
            format: "TOML",
            message: e.to_string(),
        })
    }
    /// Parses a JSON description (unknown fields are rejected).
    pub fn from_json_str(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| VehicleError::Parse {
            format: "JSON",
            message: e.to_string(),
        })
    }
    /// Reads a description file: JSON when the extension is `.json`, TOML otherwise. Errors
    /// name the file.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        let format = if json { "JSON" } else { "TOML" };
        let text = std::fs::read_to_string(path).map_err(|e| VehicleError::Parse {
            format,
            message: format!("cannot read `{}`: {e}", path.display()),
        })?;
        let parsed = if json {
            Self::from_json_str(&text)
        } else {
            Self::from_toml_str(&text)
        };
        parsed.map_err(|e| match e {
            VehicleError::Parse { format, message } => VehicleError::Parse {
                format,
                message: format!("`{}`: {message}", path.display()),
            },
            other => other,
        })
    }
    /// Serializes to TOML.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| VehicleError::Parse {
            format: "TOML",
            message: e.to_string(),
        })
    }
    /// Serializes to pretty JSON.
    pub fn to_json_string(&self) -> Result<String> {
        serde_json::to_string_pretty(self).map_err(|e| VehicleError::Parse {
            format: "JSON",
            message: e.to_string(),
        })
    }

    fn corner_field(&self, i: usize, field: &str) -> String {
        format!("corners[{i}] ({}).{field}", self.corners[i].name)
    }

    /// The track of corner `i` (given, or from the sign of `y`).
    pub fn corner_track(&self, i: usize) -> Track {
        let c = &self.corners[i];
        c.track.unwrap_or(if c.y >= 0.0 {
            Track::Left
        } else {
            Track::Right
        })
    }

    /// Axle index of every corner (given, or from the distinct `x`, front first), validated.
    pub fn corner_axles(&self) -> Result<Vec<usize>> {
        let n = self.corners.len();
        let given = self.corners.iter().filter(|c| c.axle.is_some()).count();
        let axles: Vec<usize> = if given == 0 {
            let mut xs = distinct(self.corners.iter().map(|c| c.x));
            xs.sort_by(|a, b| b.total_cmp(a));
            self.corners
                .iter()
                .map(|c| {
                    xs.iter()
                        .position(|&x| (x - c.x).abs() <= 1e-9 * (1.0 + x.abs()))
                        .unwrap_or(0)
                })
                .collect()
        } else if given == n {
            self.corners.iter().map(|c| c.axle.unwrap_or(0)).collect()
        } else {
            // Name the corner that has `axle` (where the user wrote it) and one that lacks it.
            let i = self
                .corners
                .iter()
                .position(|c| c.axle.is_some())
                .unwrap_or(0);
            let j = self
                .corners
                .iter()
                .position(|c| c.axle.is_none())
                .unwrap_or(0);
            return Err(invalid(
                self.corner_field(i, "axle"),
                format!(
                    "given here but not for corners[{j}] ({}) ({given} of {n} corners have one): \
                     give `axle` for every corner or for none",
                    self.corners[j].name
                ),
            ));
        };
        let na = axles.iter().max().map_or(0, |m| m + 1);
        let mut axle_x: Vec<Option<f64>> = vec![None; na];
        for (i, &a) in axles.iter().enumerate() {
            let x = self.corners[i].x;
            match axle_x[a] {
                None => axle_x[a] = Some(x),
                Some(x0) if (x0 - x).abs() > 1e-9 * (1.0 + x0.abs()) => {
                    return Err(invalid(
                        self.corner_field(i, "x"),
                        format!("corners of axle {a} must share one x: {x} vs {x0}"),
                    ))
                }
                _ => {}
            }
        }
        for a in 0..na {
            let Some(x) = axle_x[a] else {
                return Err(invalid(
                    "corners[].axle",
                    format!("axle indices must be contiguous from 0; axle {a} has no corner"),
                ));
            };
            if a > 0 {
                let prev = axle_x[a - 1].unwrap_or(f64::INFINITY);
                if x >= prev {
                    let i = axles.iter().position(|&b| b == a).unwrap_or(0);
                    return Err(invalid(
                        self.corner_field(i, "x"),
                        format!(
                            "axle {a} (x = {x}) must lie behind axle {} (x = {prev}): x decreases with the axle index",
                            a - 1
                        ),
                    ));
                }
            }
        }
        Ok(axles)
    }

    /// The field checks of each corner (`validate`): names, positions, masses, tyre,
    /// spring, damper and inerter.
    fn validate_corners(&self) -> Result<()> {
        for (i, c) in self.corners.iter().enumerate() {
            if c.name.trim().is_empty() {
                return Err(invalid(format!("corners[{i}].name"), "must not be empty"));
            }
            if self.corners[..i].iter().any(|d| d.name == c.name) {
                return Err(invalid(
                    self.corner_field(i, "name"),
                    format!("duplicate corner name `{}`", c.name),
                ));
            }
            finite(self.corner_field(i, "x"), c.x)?;
            finite(self.corner_field(i, "y"), c.y)?;
            mass(self.corner_field(i, "unsprung_mass"), c.unsprung_mass)?;
            if !(c.tyre_stiffness.is_finite() && c.tyre_stiffness > 0.0) {
                return Err(invalid(
                    self.corner_field(i, "tyre_stiffness"),
                    format!(
                        "every corner needs a tyre: must be finite and > 0, got {}",
                        num(c.tyre_stiffness)
                    ),
                ));
            }
            stiffness(self.corner_field(i, "tyre_stiffness"), c.tyre_stiffness)?;
            nonnegative(self.corner_field(i, "tyre_damping"), c.tyre_damping)?;
            damping(self.corner_field(i, "tyre_damping"), c.tyre_damping)?;
            nonnegative(self.corner_field(i, "spring"), c.spring)?;
            stiffness(self.corner_field(i, "spring"), c.spring)?;
            nonnegative(self.corner_field(i, "damper"), c.damper)?;
            damping(self.corner_field(i, "damper"), c.damper)?;
            if let Some(b) = c.inerter {
                nonnegative(self.corner_field(i, "inerter"), b)?;
                inertance(self.corner_field(i, "inerter"), b)?;
            }
            let same = |d: &Corner| {
                (d.x - c.x).abs() <= 1e-9 * (1.0 + c.x.abs())
                    && (d.y - c.y).abs() <= 1e-9 * (1.0 + c.y.abs())
            };
            if let Some(j) = self.corners[..i].iter().position(same) {
                // Two wheels on one spot would share one road point and one deflection.
                return Err(invalid(
                    self.corner_field(i, "x"),
                    format!(
                        "corner at (x, y) = ({}, {}) m, the same position as corners[{j}] ({}): \
                         every corner needs its own position",
                        num(c.x),
                        num(c.y),
                        self.corners[j].name
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The field checks of each seat (`validate`): names, mass, spring, damper, position.
    fn validate_seats(&self) -> Result<()> {
        for (i, s) in self.seats.iter().enumerate() {
            let f = |name: &str| format!("seats[{i}] ({}).{name}", s.name);
            if s.name.trim().is_empty() {
                return Err(invalid(format!("seats[{i}].name"), "must not be empty"));
            }
            if let Some(j) = self.seats[..i].iter().position(|d| d.name == s.name) {
                // Comfort outputs and report rows are keyed by the seat's name.
                return Err(invalid(
                    format!("seats[{i}].name"),
                    format!("duplicate seat name `{}` (also seats[{j}])", s.name),
                ));
            }
            if s.designed {
                if let Some(j) = self.corners.iter().position(|c| c.name == s.name) {
                    // Channel, measurement and output names are keyed by name.
                    return Err(invalid(
                        format!("seats[{i}].name"),
                        format!(
                            "a designed seat needs a name of its own: `{}` is also corners[{j}]",
                            s.name
                        ),
                    ));
                }
            }
            mass(f("mass"), s.mass)?;
            positive(f("stiffness"), s.stiffness)?;
            stiffness(f("stiffness"), s.stiffness)?;
            nonnegative(f("damping"), s.damping)?;
            damping(f("damping"), s.damping)?;
            finite(f("x"), s.x)?;
            finite(f("y"), s.y)?;
        }
        Ok(())
    }

    /// Validates every field; errors name the field (e.g. `corners[1] (fr).tyre_stiffness`).
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        mass("body.mass".into(), self.body.mass)?;
        if let Some(i) = self.body.roll_inertia {
            inertia("body.roll_inertia".into(), i)?;
        }
        if let Some(i) = self.body.pitch_inertia {
            inertia("body.pitch_inertia".into(), i)?;
        }
        if self.corners.is_empty() {
            return Err(invalid("corners", "at least one corner is required"));
        }
        self.validate_corners()?;
        self.validate_seats()?;
        let ys = distinct(self.corners.iter().map(|c| c.y));
        let xs = distinct(self.corners.iter().map(|c| c.x));
        let positions: Vec<(f64, f64)> = self.corners.iter().map(|c| (c.x, c.y)).collect();
        comfort::validate_points(
            &self.comfort_points,
            &self.seats,
            &positions,
            self.body.roll_inertia.is_some(),
            self.body.pitch_inertia.is_some(),
        )?;
        match (self.body.roll_inertia.is_some(), ys.len() > 1) {
            (false, true) => {
                return Err(invalid(
                    "body.roll_inertia",
                    "missing: the corners lie at different y, so the body needs a roll DOF",
                ))
            }
            (true, false) => {
                return Err(invalid(
                    "body.roll_inertia",
                    "given, but all corners share one y: roll would be unrestrained (remove it)",
                ))
            }
            _ => {}
        }
        match (self.body.pitch_inertia.is_some(), xs.len() > 1) {
            (false, true) => {
                return Err(invalid(
                    "body.pitch_inertia",
                    "missing: the corners lie at different x, so the body needs a pitch DOF",
                ))
            }
            (true, false) => {
                return Err(invalid(
                    "body.pitch_inertia",
                    "given, but all corners share one x: pitch would be unrestrained (remove it)",
                ))
            }
            _ => {}
        }
        // Every wheel must carry a positive static load (a seat far outside the axles would
        // lift one off the ground).
        let axles = self.corner_axles()?;
        self.static_loads_with(&axles)?;
        // After the static loads: a seat that lifts a wheel is blamed with that wheel.
        for (i, s) in self.seats.iter().enumerate() {
            let f = |name: &str| format!("seats[{i}] ({}).{name}", s.name);
            // A seat sits on the body: within the corners' extent along the axes the body
            // turns about, plus a margin (a cab-over seat ahead of the front axle), never
            // 30 m to the side.
            let ext = |v: &mut dyn Iterator<Item = f64>| {
                v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                })
            };
            if self.body.pitch_inertia.is_some() {
                let xs = ext(&mut self.corners.iter().map(|c| c.x));
                comfort::near_vehicle_for(f("x"), s.x, xs, "x", "a seat")?;
            }
            if self.body.roll_inertia.is_some() {
                let ys = ext(&mut self.corners.iter().map(|c| c.y));
                comfort::near_vehicle_for(f("y"), s.y, ys, "y", "a seat")?;
            }
        }
        Ok(())
    }

    /// Legal but almost surely mistaken inputs, as messages naming the field (the CLI prints
    /// them on standard error): a seat heavier than the body it sits on, a corner's unsprung mass
    /// heavier than the body.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, s) in self.seats.iter().enumerate() {
            if s.mass > self.body.mass {
                out.push(format!(
                    "`seats[{i}] ({}).mass` = {} kg is heavier than the body (`body.mass` = {} kg): \
                     a seat's mass is the seat plus its occupant, normally 50-150 kg",
                    s.name,
                    num(s.mass),
                    num(self.body.mass)
                ));
            }
        }
        for (i, c) in self.corners.iter().enumerate() {
            if c.unsprung_mass > self.body.mass {
                out.push(format!(
                    "`{}` = {} kg is heavier than the body (`body.mass` = {} kg)",
                    self.corner_field(i, "unsprung_mass"),
                    num(c.unsprung_mass),
                    num(self.body.mass)
                ));
            }
        }
        out
    }

    /// Appends the description's `[[comfort_points]]` to `comfort_points` (in `build`):
    /// `body_point(x, y)` is the row over `q` of a body point's vertical displacement, `roll_dof`
    /// the roll DOF, `nq` the number of DOFs.
    fn push_body_comfort_points(
        &self,
        body_point: &dyn Fn(f64, f64) -> DVector<f64>,
        roll_dof: Option<usize>,
        nq: usize,
        comfort_points: &mut Vec<ComfortPoint>,
    ) {
        for p in &self.comfort_points {
            let (row, filter) = match p.direction {
                ComfortDirection::Vertical => (body_point(p.x, p.y), p.filter),
                ComfortDirection::Lateral => {
                    // y displacement −z φ of a point z above the roll axis (validated: roll
                    // exists and z is given).
                    let mut t = DVector::zeros(nq);
                    if let Some(r) = roll_dof {
                        t[r] = -p.z.unwrap_or(0.0);
                    }
                    (t, Some(p.effective_filter(Default::default())))
                }
            };
            comfort_points.push(ComfortPoint {
                name: p.name.clone(),
                row,
                kind: ComfortKind::BodyPoint,
                direction: p.direction,
                filter,
                weight: p.weight,
            });
        }
    }

    /// The road contacts (one per corner, wheel DOFs from `nb`) and the suspension channels
    /// (the corners', then the `designed` seats') of `build`, with the corners' `axles` and
    /// static `loads`.
    fn contacts_and_channels(
        &self,
        axles: &[usize],
        loads: &[f64],
        nb: usize,
        designed: &[usize],
    ) -> (Vec<RoadContact>, Vec<SuspensionChannel>) {
        let contacts: Vec<RoadContact> = self
            .corners
            .iter()
            .enumerate()
            .map(|(i, cor)| RoadContact {
                name: cor.name.clone(),
                track: self.corner_track(i),
                axle: axles[i],
                x: cor.x,
                wheel_dof: nb + i,
                tyre_stiffness: cor.tyre_stiffness,
                static_load: loads[i],
            })
            .collect();
        let channels: Vec<SuspensionChannel> = self
            .corners
            .iter()
            .enumerate()
            .map(|(i, cor)| SuspensionChannel {
                name: cor.name.clone(),
                contact: Some(i),
                track: self.corner_track(i),
                axle: axles[i],
                nominal_stiffness: cor.spring,
                nominal_damping: cor.damper,
                nominal_inertance: cor.inerter,
            })
            .chain(designed.iter().map(|&i| {
                let s = &self.seats[i];
                SuspensionChannel {
                    name: s.name.clone(),
                    contact: None,
                    track: if s.y >= 0.0 {
                        Track::Left
                    } else {
                        Track::Right
                    },
                    axle: 0,
                    nominal_stiffness: s.stiffness,
                    nominal_damping: s.damping,
                    nominal_inertance: None,
                }
            }))
            .collect();
        (contacts, channels)
    }

    /// Builds the second-order model (eq. 1). Generalized coordinates
    /// `q = [heave, roll?, pitch?, wheel per corner…, seat per seat…]`; designed springs and
    /// dampers are absent from `C`, `K` (their forces are `u`); tyre damping enters `C` and `Bv`.
    pub fn build(&self) -> Result<LinearVehicle> {
        self.validate()?;
        let axles = self.corner_axles()?;
        let has_roll = self.body.roll_inertia.is_some();
        let has_pitch = self.body.pitch_inertia.is_some();
        let mut dof_names = vec!["heave".to_string()];
        let roll_dof = has_roll.then(|| {
            dof_names.push("roll".into());
            dof_names.len() - 1
        });
        let pitch_dof = has_pitch.then(|| {
            dof_names.push("pitch".into());
            dof_names.len() - 1
        });
        let nb = dof_names.len();
        let nc = self.corners.len();
        let ns = self.seats.len();
        for c in &self.corners {
            dof_names.push(format!("wheel {}", c.name));
        }
        for s in &self.seats {
            dof_names.push(format!("seat {}", s.name));
        }
        let nq = nb + nc + ns;
        // Row over q of the vertical displacement of body point (x, y): zb + y φ − x θ.
        let body_point = |x: f64, y: f64| {
            let mut t = DVector::zeros(nq);
            t[0] = 1.0;
            if let Some(r) = roll_dof {
                t[r] = y;
            }
            if let Some(p) = pitch_dof {
                t[p] = -x;
            }
            t
        };
        let mut m = DMatrix::zeros(nq, nq);
        let mut c = DMatrix::zeros(nq, nq);
        let mut k = DMatrix::zeros(nq, nq);
        let mut bu = DMatrix::zeros(nq, nc);
        let mut bp = DMatrix::zeros(nq, nc);
        let mut bv = DMatrix::zeros(nq, nc);
        let mut cd = DMatrix::zeros(nc, nq);
        m[(0, 0)] = self.body.mass;
        if let (Some(r), Some(i)) = (roll_dof, self.body.roll_inertia) {
            m[(r, r)] = i;
        }
        if let (Some(p), Some(i)) = (pitch_dof, self.body.pitch_inertia) {
            m[(p, p)] = i;
        }
        for (i, cor) in self.corners.iter().enumerate() {
            let w = nb + i;
            m[(w, w)] = cor.unsprung_mass;
            // Tyre: force on the wheel kt (q0 − zw) + ct (q̇0 − żw).
            k[(w, w)] += cor.tyre_stiffness;
            c[(w, w)] += cor.tyre_damping;
            bp[(w, i)] = cor.tyre_stiffness;
            bv[(w, i)] = cor.tyre_damping;
            // Deflection d = zw − (body point); u pushes the body up and the wheel down.
            let mut row = -body_point(cor.x, cor.y);
            row[w] += 1.0;
            for j in 0..nq {
                cd[(i, j)] = row[j];
                bu[(j, i)] = -row[j];
            }
        }
        let mut comfort_points = Vec::new();
        // Designed seats: further channels after the corners' (a Bu column, a deflection row).
        let designed: Vec<usize> = (0..ns).filter(|&i| self.seats[i].designed).collect();
        if !designed.is_empty() {
            bu = bu.resize_horizontally(nc + designed.len(), 0.0);
            cd = cd.resize_vertically(nc + designed.len(), 0.0);
        }
        for (i, s) in self.seats.iter().enumerate() {
            let p = nb + nc + i;
            m[(p, p)] = s.mass;
            // Relative seat displacement r = zp − body point; K += kp v vᵀ, C += cp v vᵀ.
            let mut v = -body_point(s.x, s.y);
            v[p] += 1.0;
            if let Some(j) = designed.iter().position(|&d| d == i) {
                // u = kp r + cp ṙ pushes the seat down and the body up: Bu = −Cdᵀ.
                for q in 0..nq {
                    cd[(nc + j, q)] = v[q];
                    bu[(q, nc + j)] = -v[q];
                }
            } else {
                k += s.stiffness * &v * v.transpose();
                c += s.damping * &v * v.transpose();
            }
            let mut row = DVector::zeros(nq);
            row[p] = 1.0;
            comfort_points.push(ComfortPoint::seat(s.name.clone(), row));
        }
        self.push_body_comfort_points(&body_point, roll_dof, nq, &mut comfort_points);
        if comfort_points.is_empty() {
            let mut row = DVector::zeros(nq);
            row[0] = 1.0;
            comfort_points.push(ComfortPoint {
                kind: ComfortKind::CentreOfMass,
                ..ComfortPoint::seat("body", row)
            });
        }
        let loads = self.static_loads_with(&axles)?;
        let (contacts, channels) = self.contacts_and_channels(&axles, &loads, nb, &designed);
        let model = LinearVehicle {
            name: self.name.clone(),
            dof_names,
            m,
            c,
            k,
            bu,
            bp,
            bv,
            deflection: cd,
            channels,
            contacts,
            heave_dof: Some(0),
            roll_dof,
            pitch_dof,
            comfort_points,
        };
        model.validate()?;
        // The nominal suspension must restrain every DOF (K + Cdᵀ diag(k) Cd positive definite).
        let (kn, _) = model.with_nominal_suspension();
        if kn.cholesky().is_none() {
            return Err(invalid(
                "corners[].spring",
                "with the nominal springs the stiffness matrix is singular: the corners do not restrain every body DOF (a spring of 0 at too many corners?)",
            ));
        }
        Ok(model)
    }

    /// Static wheel loads (N) per corner, `g = 9.8`: the weights of the body (at `x = 0`) and of
    /// each seat (at its `x`) are shared among the axles by the lever rule (two axles); with
    /// three or more axles (statically indeterminate) by the equilibrium of a rigid beam on the
    /// axles' nominal spring-in-series-with-tyre stiffnesses; with one axle entirely. Each axle's
    /// share is split equally among its corners; the unsprung weight is added.
    /// Table 2: 4451.9 N front, 3368.0 N rear per wheel.
    pub fn static_loads(&self) -> Result<Vec<f64>> {
        self.validate()?;
        let axles = self.corner_axles()?;
        self.static_loads_with(&axles)
    }

    fn static_loads_with(&self, axles: &[usize]) -> Result<Vec<f64>> {
        let na = axles.iter().max().map_or(0, |m| m + 1);
        let mut ax = vec![0.0; na];
        let mut kax = vec![0.0; na];
        let mut ncor = vec![0usize; na];
        for (i, &a) in axles.iter().enumerate() {
            let c = &self.corners[i];
            ax[a] = c.x;
            ncor[a] += 1;
            kax[a] += if c.spring > 0.0 {
                c.spring * c.tyre_stiffness / (c.spring + c.tyre_stiffness)
            } else {
                0.0
            };
        }
        if kax.iter().any(|&k| k <= 0.0) {
            kax.iter_mut().for_each(|k| *k = 1.0);
        }
        // Axle shares of a unit weight at longitudinal position xw.
        let shares = |xw: f64| -> Vec<f64> {
            match na {
                1 => vec![1.0],
                2 => {
                    let l = ax[0] - ax[1];
                    vec![(xw - ax[1]) / l, (ax[0] - xw) / l]
                }
                _ => {
                    // F_a = k_a (h − x_a t); Σ F_a = 1, Σ F_a x_a = xw.
                    let s0: f64 = kax.iter().sum();
                    let s1: f64 = kax.iter().zip(&ax).map(|(k, x)| k * x).sum();
                    let s2: f64 = kax.iter().zip(&ax).map(|(k, x)| k * x * x).sum();
                    let det = s0 * s2 - s1 * s1;
                    // [s0 −s1; s1 −s2] [h; t] = [1; xw]
                    let h = (-s2 + s1 * xw) / (-det);
                    let t = (s0 * xw - s1) / (-det);
                    kax.iter().zip(&ax).map(|(k, x)| k * (h - x * t)).collect()
                }
            }
        };
        // Per corner: the unsprung weight, the body's share and each seat's share.
        let per_corner = |w: f64, xw: f64| -> Vec<f64> {
            let sh = shares(xw);
            axles.iter().map(|&a| w * sh[a] / ncor[a] as f64).collect()
        };
        let body = per_corner(self.body.mass * GRAVITY, 0.0);
        let seats: Vec<Vec<f64>> = self
            .seats
            .iter()
            .map(|s| per_corner(s.mass * GRAVITY, if na > 1 { s.x } else { 0.0 }))
            .collect();
        let loads: Vec<f64> = (0..axles.len())
            .map(|i| {
                self.corners[i].unsprung_mass * GRAVITY
                    + body[i]
                    + seats.iter().map(|s| s[i]).sum::<f64>()
            })
            .collect();
        let (front, rear) = (ax[0], ax[na - 1]);
        for (i, &l) in loads.iter().enumerate() {
            if l.is_finite() && l > 0.0 {
                continue;
            }
            let corner = &self.corners[i].name;
            // Blame what lifts the wheel: the seat pulling hardest on it, else the body.
            let worst = seats
                .iter()
                .enumerate()
                .min_by(|a, b| a.1[i].total_cmp(&b.1[i]))
                .filter(|(_, s)| {
                    s[i] < 0.0 && body[i] + self.corners[i].unsprung_mass * GRAVITY > 0.0
                });
            return Err(match worst {
                Some((k, _)) => {
                    let s = &self.seats[k];
                    invalid(
                        format!("seats[{k}] ({}).x", s.name),
                        format!(
                            "the seat at x = {} m lies outside the axles (x from {} to {} m) and its \
                             {} kg lift corner {corner} off the ground: static wheel load {} N",
                            num(s.x),
                            num(rear),
                            num(front),
                            num(s.mass),
                            num(l)
                        ),
                    )
                }
                None => invalid(
                    self.corner_field(i, "x"),
                    format!(
                        "static wheel load {} N is not positive: the body's centre of mass (x = 0) \
                         lies outside the axles (x from {} to {} m); corner x is measured from the \
                         centre of mass",
                        num(l),
                        num(rear),
                        num(front)
                    ),
                ),
            });
        }
        Ok(loads)
    }
}

impl VehicleModel for VehicleDescription {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn linear_model(&self) -> Result<LinearVehicle> {
        self.build()
    }
}
