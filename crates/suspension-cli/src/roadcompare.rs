//! `suspension road compare CONFIG`: the configuration optimized with correlated left and
//! right tracks (`TwoTrackRoad::Correlated`) and with the paper's independent tracks, side by
//! side: optimal parameters, H2 norm, the RMS of every physical output and the variances of
//! the road's heave input `(q0_L + q0_R)/2` and roll input `(q0_L − q0_R)/2` under the front
//! axle (m², from the road model's controllability Gramian), at the first operating point.
//!
//! The correlated model's coherence cutoff is, in this order: the configuration's own
//! `road.model` if correlated, `--coherence-cutoff`, or the cutoff fitted to a two-track
//! `road.profile` (`shaping_filters::profile::fit_coherence_cutoff`); the output names which.

use crate::config::{self, Loaded};
use crate::output::{print, write_atomic};
use crate::problem::{Design, Problem};
use crate::report::{num_or_null, Align, Table};
use crate::roadcmd::CompareArgs;
use anyhow::{anyhow, bail, Context, Result};
use lti_core::{controllability_gramian, StateSpace};
use nalgebra::DMatrix;
use serde_json::{json, Value};
use shaping_filters::{Profile, TwoTrackRoad};
use std::fmt::Write as _;
use std::path::Path;
use vehicle_models::{road_input_plant, Track, VehiclePlant};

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
            .ok_or_else(|| anyhow!("no output {name}"))?;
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
fn correlated_model(args: &CompareArgs, loaded: &Loaded) -> Result<(f64, String)> {
    if let Some(TwoTrackRoad::Correlated { coherence_cutoff }) = loaded.config.road.model {
        return Ok((coherence_cutoff, "road.model".into()));
    }
    if let Some(c) = args.coherence_cutoff {
        if !(c.is_finite() && c > 0.0) {
            bail!("--coherence-cutoff must be finite and > 0 cycle/m, got {c}");
        }
        return Ok((c, "--coherence-cutoff".into()));
    }
    if let Some(p) = &loaded.config.road.profile {
        let path = loaded.dir.join(p);
        let prof = Profile::read_csv(&path)?;
        crate::roadcmd::print_profile_warnings(&prof);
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
    let problem = Problem::from_config(loaded)?;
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

struct Side {
    label: String,
    design: Design,
    inputs: Option<(f64, f64)>,
}

fn optimize_with(loaded: &Loaded, model: TwoTrackRoad, label: String) -> Result<Side> {
    let mut l = loaded.clone();
    l.config.road.model = Some(model);
    let problem = Problem::from_config(&l)?;
    let design = problem
        .optimize("optimal", &problem.theta0, &mut |_| {})
        .with_context(|| format!("optimizing with {label}"))?;
    let inputs = road_input_variances(&problem.points[0].plant)?;
    Ok(Side {
        label,
        design,
        inputs,
    })
}

/// Runs `suspension road compare`.
pub fn run(args: &CompareArgs) -> Result<()> {
    let loaded = config::load(&args.config)?;
    one_track_check(&loaded)?;
    let (cutoff, origin) = correlated_model(args, &loaded)?;
    let sides = [
        optimize_with(
            &loaded,
            TwoTrackRoad::Correlated {
                coherence_cutoff: cutoff,
            },
            format!("correlated, Ωc = {}", vehicle_models::format_sig(cutoff, 4)),
        )?,
        optimize_with(&loaded, TwoTrackRoad::Independent, "independent".into())?,
    ];
    let [corr, indep] = &sides;
    let rows_of = |s: &Side| -> Vec<(String, String, f64)> {
        let d = &s.design;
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
        if let Some((h, r)) = s.inputs {
            v.push(("heave input variance".into(), "m^2".into(), h));
            v.push(("roll input variance".into(), "m^2".into(), r));
        }
        v
    };
    let (rc, ri) = (rows_of(corr), rows_of(indep));
    let doc = json!({
        "coherence_cutoff": cutoff,
        "coherence_cutoff_from": origin,
        "models": sides.iter().map(|s| json!({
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
    });
    let to_stdout = args.json.as_deref() == Some(Path::new("-"));
    if let Some(j) = &args.json {
        write_atomic(j, (serde_json::to_string_pretty(&doc)? + "\n").as_bytes())?;
    }
    if to_stdout {
        return Ok(());
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "Optimal designs of {} with correlated tracks (coherence 1/(1 + (n/{})^2), Ωc from {origin}) and independent tracks",
        loaded.source,
        vehicle_models::format_sig(cutoff, 4)
    );
    let mut t = Table::new(&[
        ("", Align::Left, 28),
        ("unit", Align::Right, 6),
        (&corr.label, Align::Right, 22),
        ("independent", Align::Right, 13),
        ("ratio", Align::Right, 8),
    ]);
    for ((name, unit, a), (_, _, b)) in rc.iter().zip(&ri) {
        t.row(vec![
            name.clone(),
            unit.clone(),
            format!("{a:.6e}"),
            format!("{b:.6e}"),
            format!("{:.4}", a / b),
        ]);
    }
    text.push_str(&t.render());
    for s in &sides {
        if let Some(o) = &s.design.outcome {
            if !o.termination.is_converged() {
                let _ = writeln!(
                    text,
                    "note: the optimization with {} did not converge",
                    s.label
                );
            }
        }
    }
    print(&text)
}
