//! Roads: the analysis of a measured profile (ISO 8608 class, fitted `Gd(n0)` and waviness,
//! two-track coherence, the shaping filter fitted at a design speed; all computed by
//! `shaping_filters`) and the comparison of a config optimized with correlated left and right
//! tracks (`TwoTrackRoad::Correlated`) and with the paper's independent tracks.
//!
//! The comparison reports the optimal parameters, H2 norm, the RMS of every physical output
//! and the variances of the road's heave input `(q0_L + q0_R)/2` and roll input
//! `(q0_L − q0_R)/2` under the front axle (m², from the road model's controllability
//! Gramian), at the first operating point. The correlated model's coherence cutoff is, in this
//! order: the config's own `road.model` if correlated, the caller's cutoff, or the cutoff
//! fitted to a two-track `road.profile` (`shaping_filters::profile::fit_coherence_cutoff`);
//! [`Comparison::cutoff_from`] says which.

use crate::config::Loaded;
use crate::error::{Context, Result};
use crate::observer::{Notice, Observer, Silent};
use crate::study::{Design, Study};
use lti_core::{controllability_gramian, StateSpace};
use nalgebra::DMatrix;
use serde_json::{json, Value};
use shaping_filters::profile::Classification;
use shaping_filters::{
    fit_filter, FitOptions, FittedFilter, Profile, ProfileAnalysis, RoadSpec, TwoTrackRoad,
};
use std::path::Path;
use vehicle_models::{road_input_plant, Track, VehiclePlant};

/// Most profile warnings given one by one; the rest are counted in one more.
pub const MAX_WARNINGS: usize = 10;

/// A profile's warnings (isolated spikes, a dead track) as notices, `FILE: …`.
pub fn profile_notices(p: &Profile) -> Vec<Notice> {
    let mut v: Vec<Notice> = p
        .warnings
        .iter()
        .take(MAX_WARNINGS)
        .map(|w| Notice::warning(format!("{}: {w}", p.source)))
        .collect();
    if p.warnings.len() > MAX_WARNINGS {
        v.push(Notice::warning(format!(
            "{}: {} more warnings like these",
            p.source,
            p.warnings.len() - MAX_WARNINGS
        )));
    }
    v
}

/// Reads a profile CSV (`shaping_filters::profile`), its warnings to `obs`.
pub fn load_profile(path: &Path, obs: &mut dyn Observer) -> Result<Profile> {
    let profile = Profile::read_csv(path)?;
    for n in profile_notices(&profile) {
        obs.notice(&n);
    }
    Ok(profile)
}

/// How a profile is analysed: the design speed, filter order and spatial cutoff of the
/// fitted filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisSpec {
    /// Design speed of the fitted filter, m/s.
    pub speed: f64,
    /// Order of the fitted filter.
    pub order: usize,
    /// Spatial cutoff Ω0 regularizing the fitted spectrum at long wavelengths, cycle/m.
    pub cutoff: f64,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        AnalysisSpec {
            speed: RoadSpec::DEFAULT_SPEED,
            order: FitOptions::DEFAULT_ORDER,
            cutoff: RoadSpec::DEFAULT_CUTOFF,
        }
    }
}

/// The analysis of one profile with its fitted filter.
pub struct Analysis {
    /// The profile read.
    pub profile: Profile,
    /// PSD, class and coherence.
    pub analysis: ProfileAnalysis,
    /// The filter fitted to the ISO fit at the design speed.
    pub filter: FittedFilter,
    /// How it was analysed.
    pub spec: AnalysisSpec,
}

/// Analyses `profile` (its source names it in errors).
pub fn analyze(profile: Profile, spec: AnalysisSpec) -> Result<Analysis> {
    let analysis = profile.analyze()?;
    let (lo, hi) = analysis.classification.band;
    if !(spec.cutoff.is_finite() && spec.cutoff > 0.0 && spec.cutoff < hi) {
        bail!(
            "--cutoff {}: the spatial cutoff Ω0 must be > 0 and below the top of the band the \
             profile was analysed over ({} to {} cycle/m); the fitted spectrum is flat below \
             Ω0, so a cutoff above the band would replace the measured spectrum entirely \
             (default {} cycle/m)",
            spec.cutoff,
            vehicle_models::format_sig(lo, 4),
            vehicle_models::format_sig(hi, 4),
            RoadSpec::DEFAULT_CUTOFF
        );
    }
    let spectrum = analysis
        .classification
        .spectrum()
        .with_context(|| format!("{}: the fitted spectrum", profile.source))?;
    let options = FitOptions {
        order: spec.order,
        ..FitOptions::default()
    };
    let filter = fit_filter(&spectrum, spec.cutoff, spec.speed, &options)?;
    Ok(Analysis {
        profile,
        analysis,
        filter,
        spec,
    })
}

/// The JSON document of an analysis (`file` names the profile).
pub fn analysis_document(file: &str, a: &Analysis) -> Value {
    let c: &Classification = &a.analysis.classification;
    let p = &a.profile;
    let f = &a.filter;
    let mut doc = json!({
        "file": file,
        "samples": p.len(),
        "dx_m": p.dx,
        "length_m": p.length(),
        "tracks": p.names,
        "class": c.class.name(),
        "gd_n0": c.gd_n0,
        "n0": shaping_filters::spectrum::N0,
        "waviness": c.waviness,
        "waviness_stderr": c.waviness_stderr,
        "ln_gd_n0_stderr": c.ln_gd_n0_stderr,
        "fit_band_cycle_per_m": [c.band.0, c.band.1],
        "welch": {"segment": a.analysis.psd.segment, "segments": a.analysis.psd.segments, "window": "hann", "overlap": 0.5},
        "filter": {
            "speed": a.spec.speed,
            "cutoff": a.spec.cutoff,
            "order": f.system.n_states(),
            "band_hz": FitOptions::DEFAULT_BAND_HZ,
            "max_db_error": f.max_db_error,
            "rms_db_error": f.rms_db_error,
            "variance_m2": f.variance,
            "target_variance_m2": f.target_variance,
            "variance_error": f.variance_error,
            "poles_rad_s": f.poles,
            "zeros_rad_s": f.zeros,
            "gain": f.gain,
        },
    });
    if let Some(coh) = a.analysis.psd.coherence() {
        let bands = third_octave(&a.analysis.psd.n, &coh);
        doc["coherence"] = json!({
            "cutoff_cycle_per_m": a.analysis.coherence_cutoff,
            "model": "1/(1 + (n/cutoff)^2)",
            "bands_cycle_per_m": bands.iter().map(|b| b.0).collect::<Vec<_>>(),
            "values": bands.iter().map(|b| b.1).collect::<Vec<_>>(),
        });
    }
    doc
}

/// Mean of `v` in third-octave bands of `n` (centres `0.1 · 10^(k/10)`), from the second bin.
pub fn third_octave(n: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let Some(&lo) = n.get(2) else { return out };
    let hi = n[n.len() - 1];
    let edge = 2f64.powf(1.0 / 6.0);
    let mut k = (10.0 * (lo / 0.1).log10()).floor() as i32;
    loop {
        let c = 0.1 * 10f64.powf(k as f64 / 10.0);
        k += 1;
        if c / edge > hi {
            break;
        }
        let vals: Vec<f64> = n
            .iter()
            .zip(v)
            .filter(|(&f, _)| f >= lo && f >= c / edge && f < c * edge)
            .map(|(_, &x)| x)
            .collect();
        if !vals.is_empty() {
            out.push((c, vals.iter().sum::<f64>() / vals.len() as f64));
        }
    }
    out
}

/// Variances (m²) of the heave input `(q0_L + q0_R)/2` and roll input `(q0_L − q0_R)/2` under
/// the front axle of `plant`'s road model; `None` without a left and a right front contact.
pub fn road_input_variances(plant: &VehiclePlant) -> Result<Option<(f64, f64)>> {
    let v = &plant.vehicle;
    let front = |t: Track| v.contacts.iter().position(|c| c.axle == 0 && c.track == t);
    let (Some(l), Some(r)) = (front(Track::Left), front(Track::Right)) else {
        return Ok(None);
    };
    let ri = road_input_plant(plant)?;
    let n = plant.plant.n_states();
    let road: Vec<usize> = (0..n).filter(|i| !ri.plant_states.contains(i)).collect();
    let nw = plant.plant.b1.ncols();
    let ar = DMatrix::from_fn(road.len(), road.len(), |i, j| {
        plant.plant.a[(road[i], road[j])]
    });
    let br = DMatrix::from_fn(road.len(), nw, |i, j| plant.plant.b1[(road[i], j)]);
    // q0_j = Cr_j xr, read from the tyre-force rows kt_j (q0_j − z_wheel).
    let cr = |j: usize| -> Result<DMatrix<f64>> {
        let name = format!("tyre_force[{}]", v.contacts[j].name);
        let row = plant
            .physical_index(&name)
            .ok_or_else(|| invalid!("no output {name}"))?;
        let kt = v.contacts[j].tyre_stiffness;
        Ok(DMatrix::from_fn(1, road.len(), |_, k| {
            plant.cp[(row, road[k])] / kt
        }))
    };
    let (cl, crr) = (cr(l)?, cr(r)?);
    let c = DMatrix::from_rows(&[
        ((&cl + &crr) * 0.5).row(0).clone_owned(),
        ((&cl - &crr) * 0.5).row(0).clone_owned(),
    ]);
    let sys = StateSpace::strictly_proper(ar, br, c.clone())?;
    let p = controllability_gramian(&sys)?;
    let cov = &c * p * c.transpose();
    Ok(Some((cov[(0, 0)], cov[(1, 1)])))
}

/// The correlated model to compare with, and where its cutoff came from.
fn correlated_model(
    cutoff: Option<f64>,
    loaded: &Loaded,
    obs: &mut dyn Observer,
) -> Result<(f64, String)> {
    if let Some(TwoTrackRoad::Correlated { coherence_cutoff }) = loaded.config.road.model {
        return Ok((coherence_cutoff, "road.model".into()));
    }
    if let Some(c) = cutoff {
        if !(c.is_finite() && c > 0.0) {
            bail!("--coherence-cutoff must be finite and > 0 cycle/m, got {c}");
        }
        return Ok((c, "--coherence-cutoff".into()));
    }
    if let Some(p) = &loaded.config.road.profile {
        let path = loaded.dir.join(p);
        let prof = load_profile(&path, obs)?;
        if prof.tracks.len() == 2 {
            let a = prof.analyze()?;
            if let Some(c) = a.coherence_cutoff {
                return Ok((c, format!("fitted to {}", path.display())));
            }
        }
        bail!(
            "{}: `road.profile` has one track (no coherence to fit): give --coherence-cutoff",
            loaded.source
        );
    }
    bail!(
        "{}: the road is not correlated: give --coherence-cutoff, a correlated `road.model` or a two-track `road.profile`",
        loaded.source
    )
}

/// A vehicle whose wheels all run on one track sees the same road under both models: an
/// error (nothing to compare) instead of two identical columns.
fn one_track_check(loaded: &Loaded) -> Result<()> {
    let problem = Study::from_config(loaded)?;
    let v = &problem.points[0].plant.vehicle;
    let mut tracks: Vec<Track> = v.contacts.iter().map(|c| c.track).collect();
    tracks.sort();
    tracks.dedup();
    if let [one] = tracks[..] {
        bail!(
            "{}: every wheel of the vehicle runs on the {} track, so correlated and independent \
             tracks give the same road: nothing to compare (road compare needs left and right \
             wheels, e.g. preset = \"full-car-8dof\")",
            loaded.source,
            one.as_str()
        );
    }
    Ok(())
}

/// One road model's optimum.
pub struct Side {
    /// The model (`correlated, Ωc = …`, `independent`).
    pub label: String,
    /// The optimal design.
    pub design: Design,
    /// Heave and roll input variances under the front axle, m² ([`road_input_variances`]).
    pub inputs: Option<(f64, f64)>,
}

fn optimize_with(
    loaded: &Loaded,
    model: TwoTrackRoad,
    label: String,
    interrupt: Option<&structured_h2::Interrupt>,
) -> Result<Side> {
    let mut l = loaded.clone();
    l.config.road.model = Some(model);
    let mut problem = Study::from_config(&l)?;
    if let Some(i) = interrupt {
        problem.set_interrupt(i.clone());
    }
    let design = problem
        .optimize("optimal", &problem.theta0, &mut Silent)
        .with_context(|| format!("optimizing with {label}"))?;
    let inputs = road_input_variances(&problem.points[0].plant)?;
    Ok(Side {
        label,
        design,
        inputs,
    })
}

/// The config optimized under both road models.
pub struct Comparison {
    /// The correlated model's coherence cutoff, cycle/m.
    pub cutoff: f64,
    /// Where the cutoff comes from (`road.model`, `--coherence-cutoff`, `fitted to FILE`).
    pub cutoff_from: String,
    /// Correlated, then independent.
    pub sides: [Side; 2],
}

/// Optimizes `loaded` with correlated tracks (cutoff: module docs; `cutoff` is the caller's)
/// and with independent tracks; `interrupt` stops both optimizations.
pub fn compare(
    loaded: &Loaded,
    cutoff: Option<f64>,
    interrupt: Option<&structured_h2::Interrupt>,
    obs: &mut dyn Observer,
) -> Result<Comparison> {
    one_track_check(loaded)?;
    let (cutoff, origin) = correlated_model(cutoff, loaded, obs)?;
    let sides = [
        optimize_with(
            loaded,
            TwoTrackRoad::Correlated {
                coherence_cutoff: cutoff,
            },
            format!("correlated, Ωc = {}", vehicle_models::format_sig(cutoff, 4)),
            interrupt,
        )?,
        optimize_with(
            loaded,
            TwoTrackRoad::Independent,
            "independent".into(),
            interrupt,
        )?,
    ];
    Ok(Comparison {
        cutoff,
        cutoff_from: origin,
        sides,
    })
}

impl Side {
    /// The rows compared: parameters, H2 norm, RMS of every output, the input variances;
    /// `(name, unit, value)`.
    pub fn rows(&self) -> Vec<(String, String, f64)> {
        let d = &self.design;
        let mut v: Vec<(String, String, f64)> = d
            .names
            .iter()
            .zip(&d.units)
            .zip(&d.values)
            .map(|((n, u), &x)| (n.clone(), u.clone(), x))
            .collect();
        v.push(("H2 norm".into(), "".into(), d.reports[0].h2_norm));
        for o in &d.reports[0].outputs {
            v.push((format!("RMS {}", o.name), o.unit.to_string(), o.rms));
        }
        if let Some((h, r)) = self.inputs {
            v.push(("heave input variance".into(), "m^2".into(), h));
            v.push(("roll input variance".into(), "m^2".into(), r));
        }
        v
    }
}

/// The JSON document of a comparison (`suspension road compare --json`).
pub fn comparison_document(c: &Comparison) -> Value {
    use crate::document::num_or_null;
    json!({
        "coherence_cutoff": c.cutoff,
        "coherence_cutoff_from": c.cutoff_from,
        "models": c.sides.iter().map(|s| json!({
            "model": s.label,
            "converged": s.design.outcome.as_ref().map(|o| o.termination.is_converged()),
            "values": s.design.names.iter().zip(&s.design.values)
                .map(|(n, &x)| (n.clone(), num_or_null(x))).collect::<serde_json::Map<String, Value>>(),
            "h2_norm": num_or_null(s.design.reports[0].h2_norm),
            "rms": s.design.reports[0].outputs.iter()
                .map(|o| (o.name.clone(), num_or_null(o.rms))).collect::<serde_json::Map<String, Value>>(),
            "heave_input_variance": s.inputs.map_or(Value::Null, |(h, _)| num_or_null(h)),
            "roll_input_variance": s.inputs.map_or(Value::Null, |(_, r)| num_or_null(r)),
        })).collect::<Vec<Value>>(),
    })
}
