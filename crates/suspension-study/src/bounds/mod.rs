//! The active limits beside the structured designs: on one plant and one cost, the ladder
//! passive optimum → skyhook → structured active (static output feedback) → full-order H2
//! output feedback → full-state H2, and the control-effort front.
//!
//! # The cost
//! Every rung is measured by the same `J = ‖T_zw‖₂²` (eq. 23): the config's weighted outputs
//! (eq. 38) plus the control-effort outputs `ρ · u_i` of every channel
//! (`cost.weights.actuator_force = ρ`, 1/N), so that `D12` has full column rank, which the
//! two synthesis bounds need. `ρ` comes from `[bounds] effort_weight`, else from
//! `cost.weights.actuator_force` when it is positive, else [`DEFAULT_EFFORT_WEIGHT`]; it must
//! be positive. Each rung also reports its performance without the effort,
//! `√(J − ρ² Σ σ_ui²)`, and the RMS force of every channel (for a passive design the
//! spring–damper force, the `u` of eq. 14).
//!
//! # The rungs
//! 1. **Passive**: the config's passive structure (`passive` for `active-sof`), optimized.
//! 2. **Skyhook** (vehicles whose channels all stand on a tyre): the passive spring and damper
//!    plus a damper to the sky on the body's absolute velocity at each corner, left = right,
//!    started at the passive optimum.
//! 3. **Structured active**: the full static output feedback `u = F y` on the deflections and
//!    their rates (section 4.2), started at the passive optimum.
//! 4. **Full-order output feedback**: the H2-optimal observer-based controller of order `n` on
//!    the same measurements ([`lti_core::synthesis::h2_output_feedback`], the `h2syn`
//!    equivalent), designed with white measurement noise of intensity `θ_i` on every
//!    measurement (`[bounds.noise]`, so `D21` has full row rank) and evaluated on the
//!    noise-free plant by the ordinary evaluation path: the controller is the static gain
//!    `[[Dk, Ck], [Bk, Ak]]` of the plant augmented with its states
//!    ([`with_controller_states`]). Its cost with the noise, `J*_θ`, is reported beside it.
//! 5. **Full-state H2**: `u = K x` on every state, road and filter states included
//!    ([`lti_core::synthesis::h2_state_feedback`]; the LQR of the generalized plant), evaluated
//!    as a static output feedback on the plant that measures its state ([`full_state_plant`]).
//!
//! # What must hold
//! The measurements `y = C2 x` carry no noise (`D21 = 0`), so every output-feedback
//! controller is a full-information one and the full-state optimum is a lower bound of every
//! rung: `J_full-state ≤ J_rung`. The passive structure is a special static output feedback
//! and a special skyhook, and both are started at the passive optimum, so `J_structured ≤
//! J_passive` and `J_skyhook ≤ J_passive`. The full-order design minimizes the noisy cost, so
//! `J_full-order ≤ J*_θ`; as `θ → 0` it tends to the infimum over all output-feedback
//! controllers, below the structured design (checked, not assumed: [`Ladder::orderings`]).
//! The report states how much of the passive-to-full-state gap the structured design closes,
//! `(J_passive − J_structured) / (J_passive − J_full-state)` ([`Ladder::gap_closed`]).
//!
//! # The effort front
//! For each `ρ` of `[bounds] front` (largest first), the structured design (started at the
//! ladder's structured optimum or at the previous point's, whichever costs less at this `ρ`;
//! stability does not depend on `ρ`) and the full-state bound: performance `√(J − ρ² Σσ_u²)` against the RMS force over the channels
//! `√(Σ σ_ui² / m)`.

mod document;
mod spec;

pub use document::{front_table, ladder_table, to_json};
pub use spec::{
    BoundsOverrides, BoundsSpec, MeasurementNoise, DEFAULT_EFFORT_WEIGHT, DEFAULT_FRONT,
    MAX_FRONT_POINTS,
};

use crate::config::{Loaded, StructureKind};
use crate::error::{Context, Result};
use crate::observer::{Notice, Observer};
use crate::study::{Design, Study};
use lti_core::synthesis::{h2_output_feedback, h2_state_feedback};
use lti_core::{GeneralizedPlant, StateSpace};
use nalgebra::DMatrix;
use structured_h2::Interrupt;
use vehicle_models::{report, OutputKind, Report, VehiclePlant};

/// Which rung.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RungKind {
    /// The optimal passive suspension.
    Passive,
    /// Passive spring and damper plus skyhook dampers.
    Skyhook,
    /// The structured (static output feedback) active design.
    Structured,
    /// The full-order H2 output feedback.
    FullOrder,
    /// Full-state H2.
    FullState,
}

impl RungKind {
    /// The key in documents and tables (`passive`, `skyhook`, `structured`, `full_order`,
    /// `full_state`).
    pub fn key(self) -> &'static str {
        match self {
            RungKind::Passive => "passive",
            RungKind::Skyhook => "skyhook",
            RungKind::Structured => "structured",
            RungKind::FullOrder => "full_order",
            RungKind::FullState => "full_state",
        }
    }
    /// A label for tables.
    pub fn label(self) -> &'static str {
        match self {
            RungKind::Passive => "passive optimum",
            RungKind::Skyhook => "skyhook (passive + sky dampers)",
            RungKind::Structured => "structured active (static output feedback)",
            RungKind::FullOrder => "full-order H2 output feedback",
            RungKind::FullState => "full-state H2 (LQR)",
        }
    }
}

/// One rung of the ladder, evaluated on the noise-free plant with the effort weight.
#[derive(Debug, Clone)]
pub struct Rung {
    /// Which rung.
    pub kind: RungKind,
    /// The report: `J` (with the effort), the H2 norm, every physical output's RMS, the
    /// Table 3 rows.
    pub report: Report,
    /// `ρ² Σ σ_ui²`, the effort's part of `J`.
    pub effort_cost: f64,
    /// `√(J − ρ² Σ σ_ui²)`: the H2 norm of the config's own weighted outputs.
    pub performance_h2: f64,
    /// RMS force of every channel, N.
    pub force_rms: Vec<f64>,
    /// The gain evaluated: `F` (`m x p`) of the static designs, `K` (`m x n`) of the
    /// full-state one, `[[Dk, Ck], [Bk, Ak]]` of the full-order controller.
    pub gain: DMatrix<f64>,
    /// The optimized design (passive, skyhook and structured rungs).
    pub design: Option<Design>,
    /// The controller `y → u` (full-order rung).
    pub controller: Option<StateSpace>,
    /// The synthesis' own optimal cost: `trace(B1ᵀ X B1)` of the full-state rung (equal to
    /// `report.cost`), the cost with the measurement noise `J*_θ` of the full-order one.
    pub synthesis_cost: Option<f64>,
    /// Relative residuals of the Riccati equations of the synthesis rungs.
    pub riccati_residuals: Vec<f64>,
    /// Whether the optimization converged (always true for the synthesis rungs).
    pub converged: bool,
    /// The optimizer's termination, `Riccati` for the synthesis rungs.
    pub termination: String,
}

/// An ordering between two rungs' costs that the ladder must satisfy.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Ordering {
    /// `J_a ≤ J_b` as text, e.g. `full_state <= structured`.
    pub statement: String,
    /// `J_a`.
    pub lhs: f64,
    /// `J_b`.
    pub rhs: f64,
    /// Whether `J_a ≤ J_b (1 + 1e-9)`.
    pub holds: bool,
}

/// The ladder of one plant.
#[derive(Debug, Clone)]
pub struct Ladder {
    /// The settings it ran with.
    pub spec: BoundsSpec,
    /// Speed, m/s.
    pub speed: f64,
    /// The channel names (columns of the force lists).
    pub channels: Vec<String>,
    /// The rungs, passive first, full-state last.
    pub rungs: Vec<Rung>,
    /// The orderings checked (module docs).
    pub orderings: Vec<Ordering>,
    /// `(J_passive − J_structured) / (J_passive − J_full-state)`: the share of the gap between
    /// the passive optimum and the full-state bound that the structured design closes.
    pub gap_closed: f64,
}

impl Ladder {
    /// The rung of kind `kind`.
    pub fn rung(&self, kind: RungKind) -> Option<&Rung> {
        self.rungs.iter().find(|r| r.kind == kind)
    }
}

/// The vehicle plant that measures its whole state (`C2 = I`, `D21 = D22 = 0`): a state
/// feedback `u = K x` is a static output feedback on it, so the ordinary evaluation path
/// (reports, RMS, stability) applies to it.
pub fn full_state_plant(vp: &VehiclePlant) -> VehiclePlant {
    let mut out = vp.clone();
    out.plant = vp.plant.with_full_state_measurement();
    out.measurement_names = vp.state_names.clone();
    out
}

/// The vehicle plant augmented with `nk` controller states: a dynamic controller
/// `(Ak, Bk, Ck, Dk)` of order `nk` is the static gain `[[Dk, Ck], [Bk, Ak]]` on it
/// ([`GeneralizedPlant::with_controller_states`]); the physical outputs do not see the
/// controller states.
pub fn with_controller_states(vp: &VehiclePlant, nk: usize) -> VehiclePlant {
    let mut out = vp.clone();
    out.plant = vp.plant.with_controller_states(nk);
    let n = vp.plant.n_states();
    let nu = vp.plant.n_controls();
    out.cp = vp.cp.clone().resize_horizontally(n + nk, 0.0);
    out.dp = vp.dp.clone().resize_horizontally(nu + nk, 0.0);
    out.state_names
        .extend((0..nk).map(|i| format!("controller {i}")));
    out.control_names
        .extend((0..nk).map(|i| format!("controller rate {i}")));
    out.measurement_names
        .extend((0..nk).map(|i| format!("controller {i}")));
    out
}

/// The RMS force of every channel in a report (the `actuator_force[<c>]` outputs).
fn forces(vp: &VehiclePlant, r: &Report) -> Result<Vec<f64>> {
    vp.physical
        .iter()
        .zip(&r.outputs)
        .filter(|(p, _)| matches!(p.kind, OutputKind::ActuatorForce(_)))
        .map(|(_, o)| Ok(o.rms))
        .collect()
}

/// A rung from its report on `vp` (the noise-free plant with the effort weight).
fn rung_of(kind: RungKind, vp: &VehiclePlant, report: Report, gain: DMatrix<f64>) -> Result<Rung> {
    let rho = vp.spec.weights.actuator_force;
    let force_rms = forces(vp, &report)?;
    let effort_cost = rho * rho * force_rms.iter().map(|f| f * f).sum::<f64>();
    let performance_h2 = (report.cost - effort_cost).max(0.0).sqrt();
    Ok(Rung {
        kind,
        report,
        effort_cost,
        performance_h2,
        force_rms,
        gain,
        design: None,
        controller: None,
        synthesis_cost: None,
        riccati_residuals: Vec::new(),
        converged: true,
        termination: "Riccati".into(),
    })
}

/// `loaded` with the effort weight `rho`, the structure `kind` and no `[[constraints]]` (the
/// bounds are unconstrained; so are the rungs they are compared with).
fn variant(loaded: &Loaded, rho: f64, kind: Option<StructureKind>) -> Loaded {
    let mut l = loaded.clone();
    l.config.cost.weights.actuator_force = rho;
    l.config.constraints.clear();
    // The ladder evaluates its own designs; `[[designs]]` name parameters of one structure.
    l.config.designs.clear();
    if let Some(k) = kind {
        l.config.structure.kind = k;
        if k == StructureKind::ActiveSof {
            // The passive-only structure options do not apply to the full gain.
            l.config.structure.bounds.clear();
            l.config.structure.max_sag = None;
            l.config.structure.fixed.clear();
            l.config.structure.ties.clear();
            l.config.structure.tie_damping_ratio = false;
            l.config.start.values.clear();
        }
    }
    l
}

fn gain_rows(f: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..f.nrows())
        .map(|i| f.row(i).iter().copied().collect())
        .collect()
}

/// The study of `l` with the caller's cancellation.
fn open(l: &Loaded, interrupt: Option<&Interrupt>) -> Result<Study> {
    let mut s = Study::from_config(l)?;
    if let Some(i) = interrupt {
        s.set_interrupt(i.clone());
    }
    Ok(s)
}

/// The structured (full static output feedback) problem at `rho`, started at `start`.
fn structured_study(
    loaded: &Loaded,
    rho: f64,
    start: &DMatrix<f64>,
    interrupt: Option<&Interrupt>,
) -> Result<Study> {
    let mut l = variant(loaded, rho, Some(StructureKind::ActiveSof));
    l.config.start.gain = Some(gain_rows(start));
    open(&l, interrupt)
}

/// The one plant of a study (the bounds are for one operating point).
fn one_point(study: &Study) -> Result<&VehiclePlant> {
    match study.points.as_slice() {
        [p] => Ok(&p.plant),
        ps => bail!(
            "{}: the bounds are computed on one operating point, the config has {} \
             (`road.points`); give one speed",
            study.source,
            ps.len()
        ),
    }
}

/// The full-state H2 rung of `vp` (the plant with the effort weight).
pub fn full_state_rung(vp: &VehiclePlant) -> Result<Rung> {
    let sf = h2_state_feedback(&vp.plant).context("the full-state H2 bound")?;
    let fs = full_state_plant(vp);
    let rep = report(&fs, &sf.gain).context("the full-state H2 design evaluated")?;
    let mut r = rung_of(RungKind::FullState, vp, rep, sf.gain)?;
    r.synthesis_cost = Some(sf.cost);
    r.riccati_residuals = vec![sf.residual];
    Ok(r)
}

/// The plant of the full-order design: `p` with white noise of intensity `theta[i]` on
/// measurement `i` and `actuator` on every control (the columns
/// `[0, actuator · B2]` of `B1`, `[theta, actuator · D22]` of `D21`, zeros in `D11`).
pub fn noisy_plant(p: &GeneralizedPlant, theta: &[f64], actuator: f64) -> Result<GeneralizedPlant> {
    let noisy = p
        .with_measurement_noise(theta)
        .and_then(|m| m.with_actuator_noise(actuator))
        .context("the plant with measurement and actuator noise")?;
    Ok(noisy)
}

/// The full-order H2 output-feedback rung of `vp` (the plant with the effort weight, without
/// noise), designed with the measurement noise `noise`.
pub fn full_order_rung(vp: &VehiclePlant, noise: &MeasurementNoise) -> Result<Rung> {
    let noisy = noisy_plant(&vp.plant, &noise.intensities(vp)?, noise.actuator)?;
    let of = h2_output_feedback(&noisy).context("the full-order H2 output feedback")?;
    let k = &of.controller;
    let aug = with_controller_states(vp, k.n_states());
    let gain = GeneralizedPlant::dynamic_as_static_gain(k);
    let rep = report(&aug, &gain).context("the full-order controller evaluated")?;
    let mut r = rung_of(RungKind::FullOrder, &aug, rep, gain)?;
    r.synthesis_cost = Some(of.cost);
    r.riccati_residuals = vec![of.residuals.0, of.residuals.1];
    r.controller = Some(of.controller);
    Ok(r)
}

fn design_rung(kind: RungKind, study: &Study, d: Design) -> Result<Rung> {
    let vp = one_point(study)?;
    let rep = d.reports[0].clone();
    let mut r = rung_of(kind, vp, rep, d.gain.clone())?;
    r.converged = d.converged();
    r.termination = d.termination();
    r.design = Some(d);
    Ok(r)
}

fn check(statement: &str, lhs: f64, rhs: f64) -> Ordering {
    Ordering {
        statement: statement.into(),
        lhs,
        rhs,
        holds: lhs <= rhs * (1.0 + 1e-9),
    }
}

/// Whether every channel of the study's vehicle stands on a tyre (skyhook needs a body corner
/// above a wheel).
fn corners_only(vp: &VehiclePlant) -> bool {
    vp.vehicle.channels.iter().all(|c| c.contact.is_some())
}

/// The ladder of `loaded` (module docs) under `spec`; progress and notes to `observer`,
/// `interrupt` the caller's cancellation (it ends the optimization in progress at its best
/// point and then the run, with [`crate::StudyError::Cancelled`]).
///
/// Errors: a config with several operating points, the synthesis conditions
/// ([`lti_core::LtiError::SynthesisCondition`], with the condition that failed), an
/// optimization that fails, a cancellation.
pub fn ladder(
    loaded: &Loaded,
    spec: &BoundsSpec,
    interrupt: Option<&Interrupt>,
    observer: &mut dyn Observer,
) -> Result<Ladder> {
    let rho = spec.effort_weight;
    let passive_kind = match loaded.config.structure.kind {
        StructureKind::ActiveSof => StructureKind::Passive,
        k => k,
    };
    if !loaded.config.constraints.is_empty() {
        observer.notice(&Notice::warning(format!(
            "{}: the bounds are unconstrained: `[[constraints]]` are left out of every rung",
            loaded.source
        )));
    }
    let passive_study = open(&variant(loaded, rho, Some(passive_kind)), interrupt)?;
    let vp = one_point(&passive_study)?.clone();
    let passive = passive_study.optimize("passive optimum", &passive_study.theta0, observer)?;
    let passive_gain = passive.gain.clone();
    let mut rungs = vec![design_rung(RungKind::Passive, &passive_study, passive)?];
    if passive_study.is_interrupted() {
        return Err(crate::StudyError::Cancelled);
    }

    if spec.skyhook && corners_only(&vp) {
        let sky = open(
            &variant(loaded, rho, Some(StructureKind::Skyhook)),
            interrupt,
        )?;
        let named: std::collections::BTreeMap<String, f64> = rungs[0]
            .design
            .as_ref()
            .map(|d| {
                d.names
                    .iter()
                    .zip(&d.values)
                    .filter(|(n, _)| sky.names.contains(n))
                    .map(|(n, v)| (n.clone(), *v))
                    .collect()
            })
            .unwrap_or_default();
        let start = sky.theta_from_named(&sky.theta0, &named)?;
        let d = sky.optimize("skyhook", &start, observer)?;
        rungs.push(design_rung(RungKind::Skyhook, &sky, d)?);
        if sky.is_interrupted() {
            return Err(crate::StudyError::Cancelled);
        }
    } else if spec.skyhook {
        observer.notice(&Notice::note(format!(
            "{}: no skyhook rung: the vehicle has channels that stand on no tyre (a designed seat)",
            loaded.source
        )));
    }

    let sof = structured_study(loaded, rho, &passive_gain, interrupt)?;
    let d = sof.optimize("structured active", &sof.theta0, observer)?;
    rungs.push(design_rung(RungKind::Structured, &sof, d)?);
    if sof.is_interrupted() {
        return Err(crate::StudyError::Cancelled);
    }

    rungs.push(full_order_rung(&vp, &spec.noise)?);
    rungs.push(full_state_rung(&vp)?);

    let cost = |k: RungKind| rungs.iter().find(|r| r.kind == k).map(|r| r.report.cost);
    let (jp, js, jfo, jfs) = (
        cost(RungKind::Passive).unwrap_or(f64::NAN),
        cost(RungKind::Structured).unwrap_or(f64::NAN),
        cost(RungKind::FullOrder).unwrap_or(f64::NAN),
        cost(RungKind::FullState).unwrap_or(f64::NAN),
    );
    let mut orderings = Vec::new();
    for r in &rungs {
        if r.kind != RungKind::FullState {
            orderings.push(check(
                &format!("full_state <= {}", r.kind.key()),
                jfs,
                r.report.cost,
            ));
        }
    }
    orderings.push(check("structured <= passive", js, jp));
    if let Some(jsky) = cost(RungKind::Skyhook) {
        orderings.push(check("skyhook <= passive", jsky, jp));
    }
    if let Some(jt) = rungs
        .iter()
        .find(|r| r.kind == RungKind::FullOrder)
        .and_then(|r| r.synthesis_cost)
    {
        orderings.push(check("full_order <= full_order_with_noise", jfo, jt));
    }
    orderings.push(check("full_order <= structured", jfo, js));
    for o in orderings.iter().filter(|o| !o.holds) {
        observer.notice(&Notice::warning(format!(
            "{}: the ladder's ordering `{}` does not hold: {} > {}{}",
            loaded.source,
            o.statement,
            o.lhs,
            o.rhs,
            if o.statement.starts_with("full_order <= structured") {
                " (lower `[bounds.noise]`: the full-order design is for noisy measurements)"
            } else {
                ""
            }
        )));
    }
    let gap_closed = if jp > jfs {
        (jp - js) / (jp - jfs)
    } else {
        0.0
    };
    Ok(Ladder {
        spec: spec.clone(),
        speed: vp.spec.road.speed,
        channels: vp.control_names.clone(),
        rungs,
        orderings,
        gap_closed,
    })
}

/// One effort weight of the front: the structured design and the full-state bound.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrontPoint {
    /// `ρ` (1/N).
    pub effort_weight: f64,
    /// The structured design's `J` (with the effort).
    pub structured_cost: f64,
    /// Its `√(J − ρ² Σσ_u²)`.
    pub structured_h2: f64,
    /// Its RMS force over the channels `√(Σ σ_ui² / m)`, N.
    pub structured_force_rms: f64,
    /// Whether its optimization converged.
    pub structured_converged: bool,
    /// Its optimizer's termination.
    pub structured_termination: String,
    /// The full-state bound's `J`.
    pub full_state_cost: f64,
    /// Its `√(J − ρ² Σσ_u²)`.
    pub full_state_h2: f64,
    /// Its RMS force over the channels, N.
    pub full_state_force_rms: f64,
}

fn mean_force(f: &[f64]) -> f64 {
    if f.is_empty() {
        return 0.0;
    }
    (f.iter().map(|x| x * x).sum::<f64>() / f.len() as f64).sqrt()
}

/// The control-effort front of `loaded` over `spec.front` (largest `ρ` first), the
/// structured design started at `start` or at the previous point's optimum, whichever has the
/// lower cost at the point's `ρ`. A cancellation returns the points finished so far.
pub fn effort_front(
    loaded: &Loaded,
    spec: &BoundsSpec,
    start: &DMatrix<f64>,
    interrupt: Option<&Interrupt>,
    observer: &mut dyn Observer,
) -> Result<Vec<FrontPoint>> {
    let mut out = Vec::with_capacity(spec.front.len());
    let mut previous: Option<DMatrix<f64>> = None;
    for &rho in &spec.front {
        let at = || format!("the effort front at ρ = {rho:e}");
        // The start: the previous point's optimum or the given gain, whichever is lower at
        // this ρ (a point that ended on the stability boundary is a poor start for the next).
        let mut sof = structured_study(loaded, rho, start, interrupt)?;
        if let Some(prev) = &previous {
            let from_prev = structured_study(loaded, rho, prev, interrupt)?;
            let j_prev = from_prev.evaluate("start", &from_prev.theta0)?.cost;
            let j_start = sof.evaluate("start", &sof.theta0)?.cost;
            if j_prev < j_start {
                sof = from_prev;
            }
        }
        if sof.is_interrupted() {
            break;
        }
        let d = sof
            .optimize(&format!("structured at ρ = {rho:e}"), &sof.theta0, observer)
            .with_context(at)?;
        let vp = one_point(&sof)?;
        let s = rung_of(
            RungKind::Structured,
            vp,
            d.reports[0].clone(),
            d.gain.clone(),
        )?;
        let fs = full_state_rung(vp).with_context(at)?;
        out.push(FrontPoint {
            effort_weight: rho,
            structured_cost: s.report.cost,
            structured_h2: s.performance_h2,
            structured_force_rms: mean_force(&s.force_rms),
            structured_converged: d.converged(),
            structured_termination: d.termination(),
            full_state_cost: fs.report.cost,
            full_state_h2: fs.performance_h2,
            full_state_force_rms: mean_force(&fs.force_rms),
        });
        previous = Some(d.gain);
        if sof.is_interrupted() {
            break;
        }
    }
    Ok(out)
}

/// A bounds run: the ladder and the effort front.
#[derive(Debug, Clone)]
pub struct BoundsRun {
    /// The ladder.
    pub ladder: Ladder,
    /// The effort front (empty when `[bounds] front = []`).
    pub front: Vec<FrontPoint>,
}

/// The ladder and the effort front of `loaded` (module docs; `interrupt` as in [`ladder`], a
/// cancellation during the front keeps the ladder and the points finished).
pub fn run(
    loaded: &Loaded,
    overrides: &BoundsOverrides,
    interrupt: Option<&Interrupt>,
    observer: &mut dyn Observer,
) -> Result<BoundsRun> {
    let spec = BoundsSpec::from_config(loaded, overrides)?;
    let ladder = ladder(loaded, &spec, interrupt, observer)?;
    let start = ladder
        .rung(RungKind::Structured)
        .map(|r| r.gain.clone())
        .context("the ladder has no structured rung")?;
    let front = effort_front(loaded, &spec, &start, interrupt, observer)?;
    Ok(BoundsRun { ladder, front })
}
