//! Excitations: one unit white noise each, through its filter (intensity conventions in the
//! crate docs), and what it acts on.

use crate::error::{invalid, Result};
use crate::file::ExcitationFile;
use crate::model::{unit, Lin, Mechanics, Var};
use nalgebra::{dmatrix, DMatrix};
use std::f64::consts::PI;

/// A filter `ẋ = A x + B w`, signals `y = C x + D w` (`D` one column).
#[derive(Debug, Clone)]
pub(crate) struct Filter {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

/// What an excitation drives.
#[derive(Debug, Clone)]
pub(crate) enum Action {
    /// A generalized force `force · y`.
    Force(Lin),
    /// Ground acceleration along a unit direction.
    Ground([f64; 3]),
    /// A base's displacement; signals `[r, ṙ]` and, for a band-limited velocity, `r̈`.
    Base { base: usize },
}

/// One resolved excitation.
#[derive(Debug, Clone)]
pub(crate) struct Excitation {
    pub name: String,
    pub field: String,
    pub filter: Filter,
    pub action: Action,
}

/// Default leak corner of an integrated white base velocity, Hz.
pub(crate) const BASE_CUTOFF_HZ: f64 = 0.01;

fn positive(field: String, v: Option<f64>) -> Result<f64> {
    match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(invalid(
            field,
            format!("must be positive and finite, got {x}"),
        )),
        None => Err(invalid(field, "is required")),
    }
}

fn gain_filter(g: f64) -> Filter {
    Filter {
        a: DMatrix::zeros(0, 0),
        b: DMatrix::zeros(0, 1),
        c: DMatrix::zeros(1, 0),
        d: DMatrix::from_element(1, 1, g),
    }
}

/// The force-type spectra (`white`, `low_pass`, `tone`, `kanai_tajimi`).
fn force_filter(e: &ExcitationFile, f: &str, allow_kt: bool) -> Result<Filter> {
    let spectrum = e.spectrum.as_deref().unwrap_or("white");
    let intensity = |e: &ExcitationFile| positive(format!("{f}.intensity"), e.intensity);
    match spectrum {
        "white" => Ok(gain_filter(intensity(e)?.sqrt())),
        "low_pass" => {
            let w = 2.0 * PI * positive(format!("{f}.cutoff_hz"), e.cutoff_hz)?;
            let g = intensity(e)?.sqrt();
            Ok(Filter {
                a: dmatrix![-w],
                b: dmatrix![w * g],
                c: dmatrix![1.0],
                d: dmatrix![0.0],
            })
        }
        "tone" | "kanai_tajimi" if spectrum == "tone" || allow_kt => {
            let w = 2.0 * PI * positive(format!("{f}.frequency_hz"), e.frequency_hz)?;
            let z = positive(format!("{f}.damping_ratio"), e.damping_ratio)?;
            let q = if spectrum == "tone" {
                match (e.rms, e.intensity) {
                    (Some(_), Some(_)) => {
                        return Err(invalid(f, "give `rms` or `intensity`, not both"));
                    }
                    (Some(_), None) => {
                        let r = positive(format!("{f}.rms"), e.rms)?;
                        r * r / (z * w)
                    }
                    _ => intensity(e)?,
                }
            } else {
                intensity(e)?
            };
            // z1' = ω z2, z2' = −ω z1 − 2ζω z2 + ω √q w: z2 = ω s/(s² + 2ζω s + ω²) √q w.
            let g = q.sqrt();
            let c = if spectrum == "tone" {
                dmatrix![0.0, 2.0 * z]
            } else {
                dmatrix![1.0, 2.0 * z]
            };
            Ok(Filter {
                a: dmatrix![0.0, w; -w, -2.0 * z * w],
                b: dmatrix![0.0; w * g],
                c,
                d: dmatrix![0.0],
            })
        }
        other => Err(invalid(
            format!("{f}.spectrum"),
            format!(
                "unknown spectrum `{other}` (valid: white, low_pass, tone{})",
                if allow_kt { ", kanai_tajimi" } else { "" }
            ),
        )),
    }
}

fn base_filter(e: &ExcitationFile, f: &str) -> Result<Filter> {
    let q = positive(format!("{f}.intensity"), e.intensity)?;
    let a = 2.0
        * PI
        * positive(
            format!("{f}.cutoff_hz"),
            e.cutoff_hz.or(Some(BASE_CUTOFF_HZ)),
        )?;
    let g = q.sqrt();
    match e.spectrum.as_deref().unwrap_or("white_velocity") {
        "white_velocity" => Ok(Filter {
            a: dmatrix![-a],
            b: dmatrix![g],
            c: dmatrix![1.0; -a],
            d: dmatrix![0.0; g],
        }),
        "band_limited_velocity" => {
            let wb = 2.0 * PI * positive(format!("{f}.frequency_hz"), e.frequency_hz)?;
            // r' = v − a r, v' = −ωb v + ωb √q w.
            Ok(Filter {
                a: dmatrix![-a, 1.0; 0.0, -wb],
                b: dmatrix![0.0; wb * g],
                c: dmatrix![1.0, 0.0; -a, 1.0; a * a, -a - wb],
                d: dmatrix![0.0; 0.0; wb * g],
            })
        }
        other => Err(invalid(
            format!("{f}.spectrum"),
            format!("unknown spectrum `{other}` (valid: white_velocity, band_limited_velocity)"),
        )),
    }
}

/// Resolves excitation `i`.
pub(crate) fn resolve(mech: &Mechanics, i: usize, e: &ExcitationFile) -> Result<Excitation> {
    let f = format!("excitations[{i}]");
    let direction = |e: &ExcitationFile| match e.direction {
        Some(d) => unit(&format!("{f}.direction"), d),
        None => Err(invalid(format!("{f}.direction"), "is required")),
    };
    let (filter, action) = match e.kind.as_str() {
        "force" => {
            let p = e
                .point
                .as_deref()
                .ok_or_else(|| invalid(format!("{f}.point"), "is required"))?;
            let t = mech.terminal(&format!("{f}.point"), p)?;
            if t.disp
                .iter()
                .any(|l| l.iter().any(|(v, _)| !matches!(v, Var::Q(_))))
            {
                return Err(invalid(
                    format!("{f}.point"),
                    "a force acts on a body's point",
                ));
            }
            let d = direction(e)?;
            (force_filter(e, &f, false)?, Action::Force(t.along(&d)))
        }
        "torque" => {
            let p = e
                .point
                .as_deref()
                .ok_or_else(|| invalid(format!("{f}.point"), "is required (a body)"))?;
            let bi = mech.body_index(&format!("{f}.point"), p)?;
            let b = &mech.bodies[bi];
            let d = direction(e)?;
            let lin: Lin = b
                .kinds
                .iter()
                .enumerate()
                .filter(|&(_, &k)| k >= 3 && b.direction.is_none() && d[k - 3] != 0.0)
                .map(|(j, &k)| (Var::Q(b.first + j), d[k - 3]))
                .collect();
            (force_filter(e, &f, false)?, Action::Force(lin))
        }
        "ground_acceleration" => {
            let d = direction(e)?;
            (force_filter(e, &f, true)?, Action::Ground(d))
        }
        "base_displacement" => {
            let name = e
                .base
                .as_deref()
                .ok_or_else(|| invalid(format!("{f}.base"), "is required"))?;
            let base = mech
                .bases
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| crate::error::NetworkError::UnknownName {
                    field: format!("{f}.base"),
                    kind: "base",
                    name: name.to_string(),
                    hint: String::new(),
                })?;
            (base_filter(e, &f)?, Action::Base { base })
        }
        other => {
            return Err(invalid(
                format!("{f}.kind"),
                format!(
                    "unknown kind `{other}` (valid: force, torque, ground_acceleration, \
                     base_displacement)"
                ),
            ))
        }
    };
    let unused = match e.kind.as_str() {
        "base_displacement" => e.point.is_some() || e.direction.is_some() || e.rms.is_some(),
        _ => e.base.is_some(),
    };
    if unused {
        return Err(invalid(
            &f,
            format!("a field does not apply to kind `{}`", e.kind),
        ));
    }
    Ok(Excitation {
        name: e.name.clone(),
        field: f,
        filter,
        action,
    })
}
