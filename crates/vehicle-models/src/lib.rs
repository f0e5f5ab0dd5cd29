//! # vehicle-models
//!
//! Linear vehicle models (section 2.1 of Zuo & Nayfeh 2003) and the assembly of the
//! generalized plant of eq. (14) (section 2.4): vehicle + road shaping filters + Padé wheelbase
//! delays + ISO 2631 weighting + cost weights → `(A, B1, B2, C1, D12, C2)`, plus the metadata
//! (state, input and output names, unweighted physical outputs, static wheel loads) needed to
//! report RMS values in physical units as in Table 3.
//!
//! ## Scope
//! - [`VehicleDescription`]: a plain-data (TOML/JSON) rigid body on suspension corners with
//!   optional seats and comfort points ([`comfort`]: any body point, vertical or lateral, its
//!   own filter and weight), and the general builder of `M, C, K, Bu, Bp, Bv` (eq. 1). Presets
//!   ([`preset`], [`PRESET_NAMES`]): quarter car (with and without seat), pitch- and roll-plane
//!   half cars, 7- and 8-DOF full cars (the latter exactly Table 2), three-axle half and full.
//! - [`VehicleModel`]: the trait plant assembly and the passive structure take; implement it to
//!   add a model the description cannot express.
//! - [`build_plant`]: the generalized plant ([`VehiclePlant`]); [`passive_structure`]: the
//!   decentralized gain with left/right ties per axle (eqs. 7-8); [`report()`]: H2 norm and the
//!   Table 3 rows of a gain; [`road_input_plant`]: the same vehicle with the road displacement
//!   and velocity under each contact as inputs (time runs on a measured profile).
//!
//! ## Conventions (`docs/model.md`)
//! - Body frame at the sprung mass's centre of mass, `x` forward, `y` left, `z` up; body point
//!   `(x, y)` moves by `zb + y φ − x θ`.
//! - `q = [heave, roll?, pitch?, wheels…, seats…]`, mechanical state `[q; q̇]`.
//! - Deflection `d = z_wheel − z_body_corner`; suspension force `u = k d + c ḋ` pushes the body
//!   up and the wheel down; `y = [d_1, ḋ_1, d_2, ḋ_2, …]` (eq. 37), so a passive suspension is
//!   `F = blockdiag([k_i c_i])` with positive entries (eq. 7). A corner with an inerter
//!   ([`Corner::inerter`]) adds `d̈_i` after them, and its inertance is the gain on it.
//! - Road ([`RoadSpec`], defined in shaping-filters and re-exported here): by default each track
//!   its own unit white noise through `√(2π Gr V)/(s + 2π V Ω0)` (eq. 12; `model` selects
//!   another [`TwoTrackRoad`]); rear axles see the front delayed by `(x_front − x)/V` through a
//!   `[N/N]` Padé, one per track per rear axle. Tyre damping: road states in `x` and `q̇0` from
//!   the road dynamics (see [`plant`]).
//! - Cost (eq. 38): ISO-filtered absolute seat acceleration, heave velocity, roll rate, pitch
//!   rate, deflections, dynamic tyre forces `kt (q0 − z_wheel)` in N; paper weights by default.
//! - Static wheel loads with `g = 9.8` (lever rule + unsprung weight) normalize contact forces.
//!
//! ## Adding a model
//! Write a description file (no Rust code):
//! ```toml
//! name = "my-quarter-car"
//! [body]
//! mass = 300.0
//! [[corners]]
//! name = "w"
//! x = 0.0
//! y = 0.0
//! unsprung_mass = 35.0
//! tyre_stiffness = 200000.0
//! spring = 20000.0
//! damper = 1500.0
//! ```
//! and load it with [`VehicleDescription::from_toml_str`]; or implement [`VehicleModel`]
//! returning a [`LinearVehicle`] (its matrices, channels, contacts and comfort points):
//! ```
//! use vehicle_models::{build_plant, presets, LinearVehicle, PlantSpec, VehicleModel};
//! /// The Table 2 car with stiffer tyres: a model a description cannot express, here a
//! /// modification of a built one (any M, C, K, Bu, Bp, Bv and metadata may be supplied).
//! struct StiffTyres(f64);
//! impl VehicleModel for StiffTyres {
//!     fn name(&self) -> String { "stiff-tyres".into() }
//!     fn linear_model(&self) -> vehicle_models::Result<LinearVehicle> {
//!         let mut v = presets::full_car_8dof().build()?;
//!         for c in v.contacts.clone() {
//!             let w = c.wheel_dof;
//!             let extra = (self.0 - 1.0) * c.tyre_stiffness;
//!             v.k[(w, w)] += extra;
//!         }
//!         for (j, c) in v.contacts.iter_mut().enumerate() {
//!             c.tyre_stiffness *= self.0;
//!             v.bp[(c.wheel_dof, j)] = c.tyre_stiffness;
//!         }
//!         Ok(v)
//!     }
//! }
//! let plant = build_plant(&StiffTyres(1.2), &PlantSpec::default())?;
//! assert_eq!(plant.plant.n_states(), 28);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Example: the paper's plant
//! ```
//! use vehicle_models::{build_plant, preset, PlantSpec};
//! let car = preset("full-car-8dof")?; // Table 2
//! let plant = build_plant(&car, &PlantSpec::default())?; // V = 30 m/s, class B, Padé 4
//! assert_eq!(plant.plant.n_states(), 28); // 16 mechanical + 2 road + 8 Padé + 2 ISO
//! assert_eq!(plant.plant.n_measurements(), 8);
//! assert_eq!(plant.plant.n_costs(), 12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod comfort;
pub mod damping_ratio;
pub mod description;
pub mod error;
mod fields;
pub mod hardware;
pub mod limits;
pub mod model;
mod parts;
pub mod plant;
pub mod presets;
pub mod report;
pub mod road_input;
pub mod structure;
mod weights;

pub use comfort::{BodyComfortPoint, ComfortDirection, ComfortKind};
pub use damping_ratio::SharedDampingRatio;
pub use description::{ranges, Body, Corner, Seat, VehicleDescription};
pub use error::{Result, VehicleError};
pub use hardware::{
    add_anti_roll_bar, axle_of_label, axle_pair, bar_track, roll_stiffness, tie_linear, LinearTie,
};
pub use limits::{rms_constraint, sag_bounds, spring_loads, OutputLimit};
pub use model::{
    ComfortPoint, LinearVehicle, RoadContact, SuspensionChannel, Track, VehicleModel, GRAVITY,
};
pub use plant::{
    build_plant, ComfortFilter, CostWeights, OutputKind, PhysicalOutput, PlantSpec, RoadClass,
    RoadSpec, TwoTrackRoad, VehiclePlant,
};
pub use presets::{preset, preset_list, PRESET_NAMES};
pub use report::{
    closed_loop_gramian, closed_loop_h2, closed_loop_stability, format_sig, infinite_report,
    report, report_at, OutputRms, Report, ReportRow,
};
pub use road_input::{road_input_plant, RoadInputPlant, RoadLoop};
pub use structure::{
    axle_label, hook_structure, passive_structure, passive_structure_default, HookDampers,
    PassiveStructure, Symmetry, HOOK_START_FRACTION,
};

// The README example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
