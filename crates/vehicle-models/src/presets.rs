//! Built-in vehicles. Each is a constructor returning a [`VehicleDescription`] (serializable,
//! so `suspension example-config` can print it) and is reachable by name through [`preset`].
//!
//! Parameters of the car presets derive from Table 2 of the paper (the 8-DOF full car,
//! reference 17 there); the three-axle presets use typical values of a 12 t three-axle bus
//! or rigid truck, documented in each constructor.

use crate::description::{Body, Corner, Seat, VehicleDescription};
use crate::error::{Result, VehicleError};
use crate::model::Track;

/// Table 2 of the paper, per wheel and per body (SI units).
pub mod table2 {
    /// Sprung mass `mb`, kg.
    pub const BODY_MASS: f64 = 1375.9;
    /// Roll inertia `Ix`, kg m².
    pub const ROLL_INERTIA: f64 = 484.4;
    /// Pitch inertia `Iy`, kg m².
    pub const PITCH_INERTIA: f64 = 2344.4;
    /// Unsprung mass per wheel (front and rear), kg.
    pub const UNSPRUNG_MASS: f64 = 40.0;
    /// Tyre stiffness per wheel (front and rear), N/m.
    pub const TYRE_STIFFNESS: f64 = 182087.0;
    /// Nominal front suspension stiffness `kf` per wheel, N/m.
    pub const KF: f64 = 20984.8;
    /// Nominal rear suspension stiffness `kr` per wheel, N/m.
    pub const KR: f64 = 19121.7;
    /// Nominal front suspension damping `cf` per wheel, N s/m.
    pub const CF: f64 = 1306.0;
    /// Nominal rear suspension damping `cr` per wheel, N s/m.
    pub const CR: f64 = 1470.0;
    /// Seat mass `mp`, kg.
    pub const SEAT_MASS: f64 = 60.0;
    /// Seat stiffness `kp`, N/m.
    pub const SEAT_STIFFNESS: f64 = 10507.1;
    /// Seat damping `cp`, N s/m.
    pub const SEAT_DAMPING: f64 = 875.6;
    /// Half track (front and rear), m.
    pub const HALF_TRACK: f64 = 0.72;
    /// Centre of mass to front axle `lf`, m.
    pub const LF: f64 = 1.125;
    /// Centre of mass to rear axle `lr`, m.
    pub const LR: f64 = 1.511;
    /// Seat longitudinal offset (ahead of the centre of mass), m — `lp1` of Table 2.
    pub const SEAT_X: f64 = 0.24;
    /// Seat lateral offset (left of the centre of mass), m — `lp2` of Table 2.
    pub const SEAT_Y: f64 = 0.34;
}

/// Names of the built-in presets, in listing order.
pub const PRESET_NAMES: &[&str] = &[
    "quarter-car",
    "quarter-car-seat",
    "half-car-pitch",
    "half-car-roll",
    "full-car-7dof",
    "full-car-8dof",
    "three-axle-half",
    "three-axle-full",
];

/// `(name, one-line summary)` of every preset.
pub fn preset_list() -> Vec<(&'static str, &'static str)> {
    vec![
        ("quarter-car", "2-DOF quarter car (body + wheel), a quarter of the Table 2 car, front corner"),
        ("quarter-car-seat", "3-DOF quarter car with the Table 2 seat"),
        ("half-car-pitch", "4-DOF pitch-plane half car (heave, pitch, front and rear wheel; rear delayed), half of Table 2"),
        ("half-car-roll", "4-DOF roll-plane half car (heave, roll, left and right wheel; two tracks), front half of Table 2"),
        ("full-car-7dof", "7-DOF full car (heave, roll, pitch, four wheels): Table 2 without the seat"),
        ("full-car-8dof", "8-DOF full car with seat: exactly Table 2 of the paper (wheel order FL, FR, RL, RR)"),
        ("three-axle-half", "6-DOF pitch-plane three-axle bus/truck (heave, pitch, three wheels, driver seat; two delays)"),
        ("three-axle-full", "10-DOF three-axle bus/truck (heave, roll, pitch, six wheels, driver seat)"),
    ]
}

/// The preset called `name` (see [`PRESET_NAMES`]); an unknown name is an error listing the
/// valid ones. `"paper"` is an alias of `"full-car-8dof"`.
pub fn preset(name: &str) -> Result<VehicleDescription> {
    Ok(match name {
        "quarter-car" => quarter_car(),
        "quarter-car-seat" => quarter_car_with_seat(),
        "half-car-pitch" => half_car_pitch(),
        "half-car-roll" => half_car_roll(),
        "full-car-7dof" => full_car_7dof(),
        "full-car-8dof" | "paper" => full_car_8dof(),
        "three-axle-half" => three_axle_half(),
        "three-axle-full" => three_axle_full(),
        _ => {
            return Err(VehicleError::UnknownPreset {
                name: name.to_string(),
                valid: PRESET_NAMES.join(", "),
            })
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn corner(name: &str, x: f64, y: f64, mw: f64, kt: f64, k: f64, c: f64, track: Track) -> Corner {
    Corner {
        name: name.into(),
        x,
        y,
        unsprung_mass: mw,
        tyre_stiffness: kt,
        tyre_damping: 0.0,
        spring: k,
        damper: c,
        inerter: None,
        track: Some(track),
        axle: None,
    }
}

fn table2_seat() -> Seat {
    use table2::*;
    Seat {
        name: "driver".into(),
        mass: SEAT_MASS,
        stiffness: SEAT_STIFFNESS,
        damping: SEAT_DAMPING,
        x: SEAT_X,
        y: SEAT_Y,
        designed: false,
    }
}

/// 2-DOF quarter car: body mass `mb/4 = 343.975 kg` of Table 2 on one front corner
/// (`mw = 40 kg`, `kt = 182087 N/m`, `k = kf = 20984.8 N/m`, `c = cf = 1306 N s/m`).
pub fn quarter_car() -> VehicleDescription {
    use table2::*;
    VehicleDescription {
        name: "quarter-car".into(),
        notes: "Quarter of the Table 2 body (mb/4) on the front corner parameters of Zuo & Nayfeh (2003), Table 2.".into(),
        body: Body {
            mass: BODY_MASS / 4.0,
            roll_inertia: None,
            pitch_inertia: None,
        },
        corners: vec![corner("w", 0.0, 0.0, UNSPRUNG_MASS, TYRE_STIFFNESS, KF, CF, Track::Left)],
        seats: vec![],
        comfort_points: vec![],
    }
}

/// [`quarter_car`] with the Table 2 seat (`mp = 60 kg`, `kp = 10507.1 N/m`, `cp = 875.6 N s/m`)
/// on the body.
pub fn quarter_car_with_seat() -> VehicleDescription {
    let mut d = quarter_car();
    d.name = "quarter-car-seat".into();
    d.notes =
        "Quarter of the Table 2 body (mb/4) on the front corner, with the Table 2 seat.".into();
    let mut s = table2_seat();
    s.x = 0.0;
    s.y = 0.0;
    d.seats.push(s);
    d
}

/// 4-DOF pitch-plane half car: half of Table 2 (`mb/2 = 687.95 kg`, `Iy/2 = 1172.2 kg m²`),
/// front corner `"f"` at `x = lf = 1.125 m` (`kf`, `cf`), rear `"r"` at `x = −lr = −1.511 m`
/// (`kr`, `cr`), both on the left track (the rear sees the front's road delayed by
/// `(lf + lr)/V`), `mw = 40 kg`, `kt = 182087 N/m`.
pub fn half_car_pitch() -> VehicleDescription {
    use table2::*;
    VehicleDescription {
        name: "half-car-pitch".into(),
        notes: "Pitch-plane half of the Table 2 car of Zuo & Nayfeh (2003).".into(),
        body: Body {
            mass: BODY_MASS / 2.0,
            roll_inertia: None,
            pitch_inertia: Some(PITCH_INERTIA / 2.0),
        },
        corners: vec![
            corner(
                "f",
                LF,
                0.0,
                UNSPRUNG_MASS,
                TYRE_STIFFNESS,
                KF,
                CF,
                Track::Left,
            ),
            corner(
                "r",
                -LR,
                0.0,
                UNSPRUNG_MASS,
                TYRE_STIFFNESS,
                KR,
                CR,
                Track::Left,
            ),
        ],
        seats: vec![],
        comfort_points: vec![],
    }
}

/// 4-DOF roll-plane half car: front half of Table 2 (`mb/2 = 687.95 kg`,
/// `Ix/2 = 242.2 kg m²`), corners `"l"`/`"r"` at `y = ±0.72 m` on the left/right tracks
/// (`kf`, `cf`, `mw = 40 kg`, `kt = 182087 N/m`); no delay.
pub fn half_car_roll() -> VehicleDescription {
    use table2::*;
    VehicleDescription {
        name: "half-car-roll".into(),
        notes:
            "Roll-plane half of the Table 2 car of Zuo & Nayfeh (2003), front corner parameters."
                .into(),
        body: Body {
            mass: BODY_MASS / 2.0,
            roll_inertia: Some(ROLL_INERTIA / 2.0),
            pitch_inertia: None,
        },
        corners: vec![
            corner(
                "l",
                0.0,
                HALF_TRACK,
                UNSPRUNG_MASS,
                TYRE_STIFFNESS,
                KF,
                CF,
                Track::Left,
            ),
            corner(
                "r",
                0.0,
                -HALF_TRACK,
                UNSPRUNG_MASS,
                TYRE_STIFFNESS,
                KF,
                CF,
                Track::Right,
            ),
        ],
        seats: vec![],
        comfort_points: vec![],
    }
}

/// 7-DOF full car: Table 2 without the seat (heave, roll, pitch, wheels FL, FR, RL, RR).
pub fn full_car_7dof() -> VehicleDescription {
    let mut d = full_car_8dof();
    d.name = "full-car-7dof".into();
    d.notes = "Table 2 car of Zuo & Nayfeh (2003) without the seat.".into();
    d.seats.clear();
    d
}

/// 8-DOF full car, exactly Table 2 of the paper: `mb = 1375.9 kg`, `Ix = 484.4`,
/// `Iy = 2344.4 kg m²`, `mw = 40 kg`, `kt = 182087 N/m`, `kf = 20984.8`, `kr = 19121.7 N/m`,
/// `cf = 1306`, `cr = 1470 N s/m`, half track 0.72 m, `lf = 1.125`, `lr = 1.511 m`; seat
/// `mp = 60 kg`, `kp = 10507.1 N/m`, `cp = 875.6 N s/m` at 0.24 m ahead of the centre of mass
/// and 0.34 m to the left (`docs/model.md`). Wheel order FL, FR, RL, RR.
pub fn full_car_8dof() -> VehicleDescription {
    use table2::*;
    let w = |name: &str, x: f64, y: f64, k: f64, c: f64, t: Track| {
        corner(name, x, y, UNSPRUNG_MASS, TYRE_STIFFNESS, k, c, t)
    };
    VehicleDescription {
        name: "full-car-8dof".into(),
        notes: "Table 2 of Zuo & Nayfeh (2003); seat 0.24 m ahead of and 0.34 m beside the centre of mass.".into(),
        body: Body {
            mass: BODY_MASS,
            roll_inertia: Some(ROLL_INERTIA),
            pitch_inertia: Some(PITCH_INERTIA),
        },
        corners: vec![
            w("fl", LF, HALF_TRACK, KF, CF, Track::Left),
            w("fr", LF, -HALF_TRACK, KF, CF, Track::Right),
            w("rl", -LR, HALF_TRACK, KR, CR, Track::Left),
            w("rr", -LR, -HALF_TRACK, KR, CR, Track::Right),
        ],
        seats: vec![table2_seat()],
        comfort_points: vec![],
    }
}

/// Parameters of the three-axle presets (a 12 t three-axle bus or rigid truck), per side.
pub mod three_axle {
    /// Sprung mass, kg.
    pub const BODY_MASS: f64 = 12000.0;
    /// Roll inertia, kg m².
    pub const ROLL_INERTIA: f64 = 1.2e4;
    /// Pitch inertia, kg m².
    pub const PITCH_INERTIA: f64 = 1.5e5;
    /// Front / middle / rear axle positions, m (ahead of the centre of mass positive).
    pub const AXLE_X: [f64; 3] = [3.0, -1.6, -2.9];
    /// Half track, m.
    pub const HALF_TRACK: f64 = 1.0;
    /// Unsprung mass per side, front / middle / rear, kg.
    pub const UNSPRUNG_MASS: [f64; 3] = [500.0, 700.0, 700.0];
    /// Tyre stiffness per side (single front tyre, twin rear tyres), N/m.
    pub const TYRE_STIFFNESS: [f64; 3] = [1.0e6, 2.0e6, 2.0e6];
    /// Nominal suspension stiffness per side, N/m (body heave ≈ 1.4 Hz).
    pub const SPRING: [f64; 3] = [2.0e5, 2.0e5, 2.0e5];
    /// Nominal suspension damping per side, N s/m.
    pub const DAMPER: [f64; 3] = [1.2e4, 1.4e4, 1.4e4];
    /// Driver seat: mass (seat + occupant) kg, stiffness N/m (≈ 2 Hz), damping N s/m (ζ ≈ 0.3).
    pub const SEAT: (f64, f64, f64) = (80.0, 12633.0, 603.0);
    /// Driver seat position `(x, y)`, m: ahead of the front axle, left of the centre line.
    pub const SEAT_POS: (f64, f64) = (3.8, 0.6);
}

fn three_axle_seat(y: f64) -> Seat {
    use three_axle::*;
    Seat {
        name: "driver".into(),
        mass: SEAT.0,
        stiffness: SEAT.1,
        damping: SEAT.2,
        x: SEAT_POS.0,
        y,
        designed: false,
    }
}

/// Pitch-plane three-axle vehicle (half of [`three_axle_full`]): body mass 6000 kg, pitch
/// inertia 75000 kg m², corners `"f"`, `"m"`, `"r"` at `x = 3.0, −1.6, −2.9 m` on the left
/// track (two delays), per-side parameters of [`three_axle`], driver seat at `x = 3.8 m`.
pub fn three_axle_half() -> VehicleDescription {
    use three_axle::*;
    let names = ["f", "m", "r"];
    VehicleDescription {
        name: "three-axle-half".into(),
        notes: "Pitch-plane half of a 12 t three-axle bus/truck with typical parameters (see vehicle_models::presets::three_axle).".into(),
        body: Body {
            mass: BODY_MASS / 2.0,
            roll_inertia: None,
            pitch_inertia: Some(PITCH_INERTIA / 2.0),
        },
        corners: (0..3)
            .map(|a| {
                corner(
                    names[a],
                    AXLE_X[a],
                    0.0,
                    UNSPRUNG_MASS[a],
                    TYRE_STIFFNESS[a],
                    SPRING[a],
                    DAMPER[a],
                    Track::Left,
                )
            })
            .collect(),
        seats: vec![three_axle_seat(0.0)],
        comfort_points: vec![],
    }
}

/// Full three-axle vehicle: body 12000 kg, `Ix = 1.2e4`, `Iy = 1.5e5 kg m²`, six corners
/// `fl, fr, ml, mr, rl, rr` at `x = 3.0, −1.6, −2.9 m`, `y = ±1.0 m`, per-side parameters of
/// [`three_axle`], driver seat at `(3.8, 0.6) m`; two Padé delays per track.
pub fn three_axle_full() -> VehicleDescription {
    use three_axle::*;
    let names = [["fl", "fr"], ["ml", "mr"], ["rl", "rr"]];
    let mut corners = Vec::new();
    for a in 0..3 {
        for (s, (y, t)) in [(HALF_TRACK, Track::Left), (-HALF_TRACK, Track::Right)]
            .into_iter()
            .enumerate()
        {
            corners.push(corner(
                names[a][s],
                AXLE_X[a],
                y,
                UNSPRUNG_MASS[a],
                TYRE_STIFFNESS[a],
                SPRING[a],
                DAMPER[a],
                t,
            ));
        }
    }
    VehicleDescription {
        name: "three-axle-full".into(),
        notes: "12 t three-axle bus/truck with typical parameters (see vehicle_models::presets::three_axle).".into(),
        body: Body {
            mass: BODY_MASS,
            roll_inertia: Some(ROLL_INERTIA),
            pitch_inertia: Some(PITCH_INERTIA),
        },
        corners,
        seats: vec![three_axle_seat(SEAT_POS.1)],
        comfort_points: vec![],
    }
}
