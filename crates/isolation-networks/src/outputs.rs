//! Outputs: what each `[[outputs]]` entry measures, resolved against the network.

use crate::elements::Loop;
use crate::error::{invalid, NetworkError, Result};
use crate::file::OutputFile;
use crate::model::{unit, Lin, Mechanics, Sink};
use lti_core::StateSpace;

/// What an output is.
#[derive(Debug, Clone)]
pub(crate) enum OutKind {
    /// Displacement (`order` 0), velocity (1) or absolute acceleration (2) of a functional,
    /// the acceleration optionally through a weighting filter.
    Point {
        lin: Lin,
        order: u8,
        weighting: Option<StateSpace>,
    },
    /// A linear combination of the controls (tensions).
    Forces(Vec<(usize, f64)>),
}

/// One resolved output.
#[derive(Debug, Clone)]
pub(crate) struct OutSpec {
    pub name: String,
    pub field: String,
    pub unit: &'static str,
    pub weight: f64,
    pub kind: OutKind,
}

impl OutSpec {
    /// Number of weighting-filter states.
    pub fn filter_states(&self) -> usize {
        match &self.kind {
            OutKind::Point {
                weighting: Some(w), ..
            } => w.n_states(),
            _ => 0,
        }
    }
}

fn need(field: String, v: &Option<String>) -> Result<&str> {
    v.as_deref().ok_or_else(|| invalid(field, "is required"))
}

fn element<'a>(
    lp: &'a Loop,
    field: String,
    name: &str,
) -> Result<&'a crate::elements::ElementInfo> {
    lp.elements
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| NetworkError::UnknownName {
            field,
            kind: "element",
            name: name.to_string(),
            hint: format!(
                " (known: {})",
                lp.elements
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })
}

/// Resolves output `i`.
pub(crate) fn resolve(mech: &Mechanics, lp: &Loop, i: usize, o: &OutputFile) -> Result<OutSpec> {
    let f = format!("outputs[{i}]");
    let weight = o.weight.unwrap_or(1.0);
    if !(weight.is_finite() && weight >= 0.0) {
        return Err(invalid(
            format!("{f}.weight"),
            format!("must be finite and >= 0, got {weight}"),
        ));
    }
    let dir = |o: &OutputFile| match o.direction {
        Some(d) => unit(&format!("{f}.direction"), d),
        None => Err(invalid(format!("{f}.direction"), "is required")),
    };
    if o.weighting.is_some() && o.kind != "acceleration" {
        return Err(invalid(
            format!("{f}.weighting"),
            "applies to accelerations only",
        ));
    }
    let (unit_name, kind) = match o.kind.as_str() {
        "displacement" | "velocity" | "acceleration" => {
            let p = need(format!("{f}.point"), &o.point)?;
            let t = mech.terminal(&format!("{f}.point"), p)?;
            let lin = t.along(&dir(o)?);
            let order = match o.kind.as_str() {
                "displacement" => 0,
                "velocity" => 1,
                _ => 2,
            };
            let weighting = match o.weighting.as_deref() {
                None => None,
                Some("wk") => Some(shaping_filters::iso2631_wk()),
                Some("wd") => Some(shaping_filters::iso2631_wd()),
                Some(other) => {
                    return Err(invalid(
                        format!("{f}.weighting"),
                        format!("unknown weighting `{other}` (valid: wk, wd)"),
                    ))
                }
            };
            let unit = ["m", "m/s", "m/s^2"][order as usize];
            (
                unit,
                OutKind::Point {
                    lin,
                    order,
                    weighting,
                },
            )
        }
        "deflection" => {
            let e = element(
                lp,
                format!("{f}.element"),
                need(format!("{f}.element"), &o.element)?,
            )?;
            (
                "m",
                OutKind::Point {
                    lin: e.deflection.clone(),
                    order: 0,
                    weighting: None,
                },
            )
        }
        "element_force" => {
            let e = element(
                lp,
                format!("{f}.element"),
                need(format!("{f}.element"), &o.element)?,
            )?;
            ("N", OutKind::Forces(e.tension.clone()))
        }
        "transmitted_force" => {
            let b = need(format!("{f}.body"), &o.body)?;
            let sink = if b == "ground" {
                Sink::Ground
            } else if let Some(k) = mech.bases.iter().position(|(n, _)| n == b) {
                Sink::Base(k)
            } else {
                Sink::Body(mech.body_index(&format!("{f}.body"), b)?)
            };
            let d = dir(o)?;
            let mut terms = Vec::new();
            for (ci, c) in lp.channels.iter().enumerate() {
                let s: f64 = c
                    .reactions
                    .iter()
                    .filter(|(k, _)| *k == sink)
                    .map(|(_, v)| v[0] * d[0] + v[1] * d[1] + v[2] * d[2])
                    .sum();
                if s != 0.0 {
                    terms.push((ci, s));
                }
            }
            ("N", OutKind::Forces(terms))
        }
        other => {
            return Err(invalid(
                format!("{f}.kind"),
                format!(
                    "unknown kind `{other}` (valid: displacement, velocity, acceleration, \
                     deflection, element_force, transmitted_force)"
                ),
            ))
        }
    };
    Ok(OutSpec {
        name: o.name.clone(),
        field: f,
        unit: unit_name,
        weight,
        kind,
    })
}
