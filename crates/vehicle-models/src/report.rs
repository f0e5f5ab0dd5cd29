//! RMS report of a closed loop in physical units (the rows of Table 3).
//!
//! Every number here is aggregation over [`structured_h2::Evaluator::report`] and
//! [`structured_h2::Evaluator::output_rms`]: the same closed loop → Schur → Lyapunov route and
//! the same stability rule ([`structured_h2::stability`]) as the optimizer, so a design the
//! optimizer treats as unstable (`J = +∞`) is [`VehicleError::Unstable`] here, and a design it
//! accepts gets the cost it optimized.

use crate::comfort::ComfortKind;
use crate::error::{Result, VehicleError};
use crate::plant::ComfortFilter;
use crate::plant::{OutputKind, VehiclePlant};
use crate::structure::axle_label;
use nalgebra::DMatrix;
use serde::Serialize;
use structured_h2::{Evaluator, FullStaticOutputFeedback, Stability};

/// RMS of one physical output (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputRms {
    /// Physical output name (see [`crate::PhysicalOutput::name`]).
    pub name: String,
    /// SI unit.
    pub unit: &'static str,
    /// RMS value (unit white-noise road inputs), SI.
    pub rms: f64,
}

/// One row of a Table-3-style report, in display units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReportRow {
    /// Stable key: `h2_norm`, `seat_acceleration` (or `seat_acceleration[<seat>]` with several
    /// seats), `comfort[<name>]` per body comfort point, `travel_<axle>`, `contact_force_<axle>`, `heave`, `pitch`, `roll`,
    /// with axle names `front`, `rear` (two axles), `front`, `middle`, `rear` (three),
    /// `axle1…` (more); with one axle just `travel` / `contact_force`.
    pub key: String,
    /// Human-readable label.
    pub label: String,
    /// Display unit (`"-"`, `"m/s^2"`, `"mm"`, `"%"`, `"cm/s"`, `"1e-2 rad/s"`).
    pub unit: &'static str,
    /// Value in the display unit.
    pub value: f64,
}

/// H2 norm, RMS of every physical output, and the Table 3 rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The cost `J = ‖H_zw‖₂²` (eq. 23), as the optimizer sees it.
    pub cost: f64,
    /// Closed-loop H2 norm `√J` (eq. 19).
    pub h2_norm: f64,
    /// RMS of every physical output, SI.
    pub outputs: Vec<OutputRms>,
    /// Table-3 rows: travel averaged over an axle's corners, contact force as the mean over the
    /// axle's corners of RMS force / static load in %, heave in cm/s, rates in 1e-2 rad/s.
    pub rows: Vec<ReportRow>,
    /// How far the numbers can be trusted ([`structured_h2::Conditioning`]: the evaluator's
    /// state scaling, a Lyapunov condition estimate and the relative error estimate of `J`);
    /// `None` only for [`infinite_report`].
    #[serde(skip)]
    pub conditioning: Option<structured_h2::Conditioning>,
}

impl Report {
    /// The row with key `key`.
    pub fn row(&self, key: &str) -> Option<f64> {
        self.rows.iter().find(|r| r.key == key).map(|r| r.value)
    }
    /// RMS (SI) of the physical output `name`.
    pub fn rms(&self, name: &str) -> Option<f64> {
        self.outputs.iter().find(|o| o.name == name).map(|o| o.rms)
    }
}

fn axle_name(a: usize, n: usize) -> String {
    match axle_label(a, n).as_str() {
        "" => String::new(),
        "f" => "_front".into(),
        "m" => "_middle".into(),
        "r" => "_rear".into(),
        s => format!("_axle{s}"),
    }
}

/// Evaluates the gain `f` (`nu x 2nu`) on `plant`: H2 norm (infinite when the closed loop has a
/// direct feedthrough), RMS of every physical output and the Table 3 rows. A loop that is not
/// stable by the workspace's rule is [`VehicleError::Unstable`].
pub fn report(plant: &VehiclePlant, f: &DMatrix<f64>) -> Result<Report> {
    let s = full_structure(plant);
    let (mut ev, theta) = gain_evaluator(plant, &s, f)?;
    report_at(plant, &mut ev, &theta)
}

/// The report of `plant` at the parameters `theta` of the evaluator's gain structure (`ev` must
/// have been built on `plant.plant`): what [`report`] does for a gain, without forming `F`
/// twice. Errors: [`VehicleError::Unstable`], a plant/evaluator mismatch
/// ([`VehicleError::Structure`] from the dimension checks), bad `theta`.
pub fn report_at(plant: &VehiclePlant, ev: &mut Evaluator<'_>, theta: &[f64]) -> Result<Report> {
    let r = ev.report(theta)?;
    if !r.stable {
        return Err(VehicleError::Unstable {
            abscissa: r.abscissa,
        });
    }
    let rms = ev.output_rms(theta, &plant.cp, &plant.dp)?;
    let outputs: Vec<OutputRms> = plant
        .physical
        .iter()
        .zip(rms)
        .map(|(o, rms)| OutputRms {
            name: o.name.clone(),
            unit: o.unit,
            rms,
        })
        .collect();
    let mut rep = aggregate(plant, r.cost, outputs);
    rep.conditioning = Some(r.conditioning);
    Ok(rep)
}

/// The report of a design whose closed loop is not stable (or whose cost is infinite): every
/// value `+∞`, with the same keys, labels and units as a stable report of `plant`, so that
/// tables and JSON documents can show the rows as "not finite" next to the designs that are
/// (never NaN: sums and ratios of `+∞` and positive loads stay `+∞`).
pub fn infinite_report(plant: &VehiclePlant) -> Report {
    let outputs = plant
        .physical
        .iter()
        .map(|o| OutputRms {
            name: o.name.clone(),
            unit: o.unit,
            rms: f64::INFINITY,
        })
        .collect();
    aggregate(plant, f64::INFINITY, outputs)
}

/// `v` with at most `digits` significant digits (at least 1), for messages and tables:
/// `-2192.6099999999997` becomes `-2192.61` with 6, `0.000312345` becomes `3.12345e-4`; plain
/// decimals for magnitudes in `[1e-4, 10^digits)`, scientific notation outside, trailing
/// zeros dropped; `inf`, `-inf` and `NaN` as Rust prints them.
pub fn format_sig(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    // Round to `digits` significant digits first, so that the exponent is that of the result
    // (9.9999996 with 6 digits is 10, not 9.99999...).
    let sci = format!("{:.*e}", digits - 1, v);
    let (mantissa, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let trim = |t: &str| -> String {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t.to_string()
        }
    };
    if exp < -4 || exp >= digits as i32 {
        return format!("{}e{exp}", trim(mantissa));
    }
    let decimals = (digits as i32 - 1 - exp).max(0) as usize;
    trim(&format!("{v:.decimals$}"))
}

/// The Table 3 rows from the cost and the physical outputs' RMS values.
fn aggregate(plant: &VehiclePlant, cost: f64, outputs: Vec<OutputRms>) -> Report {
    let h2 = cost.sqrt();
    let v = &plant.vehicle;
    let mut rows = vec![ReportRow {
        key: "h2_norm".into(),
        label: "Total H2 norm".into(),
        unit: "-",
        value: h2,
    }];
    // Seats (and the implicit centre of mass) keep their keys whatever body points are added.
    let ncp = v
        .comfort_points
        .iter()
        .filter(|p| p.kind != ComfortKind::BodyPoint)
        .count();
    for (i, o) in plant.physical.iter().enumerate() {
        if let OutputKind::ComfortAcceleration(pi) = o.kind {
            let p = &v.comfort_points[pi];
            let name = &p.name;
            let (key, label) = if p.kind == ComfortKind::BodyPoint {
                let filter = match p.filter.unwrap_or(plant.spec.comfort_filter) {
                    ComfortFilter::Paper => "eq. 13",
                    ComfortFilter::Wk => "Wk",
                    ComfortFilter::Wd => "Wd",
                };
                let dir = p.direction.as_str();
                (
                    p.output_name(),
                    format!("RMS weighted {dir} acceleration ({name}, {filter})"),
                )
            } else if ncp == 1 {
                (
                    "seat_acceleration".into(),
                    format!("RMS ISO-weighted acceleration ({name})"),
                )
            } else {
                (
                    format!("seat_acceleration[{name}]"),
                    format!("RMS ISO-weighted acceleration ({name})"),
                )
            };
            rows.push(ReportRow {
                key,
                label,
                unit: "m/s^2",
                value: outputs[i].rms,
            });
        }
    }
    let na = v.n_axles();
    for a in 0..na {
        let mut sum = 0.0;
        let mut cnt = 0.0;
        for (i, o) in plant.physical.iter().enumerate() {
            if let OutputKind::Deflection(ch) = o.kind {
                if v.channels[ch].axle == a && v.channels[ch].contact.is_some() {
                    sum += outputs[i].rms;
                    cnt += 1.0;
                }
            }
        }
        if cnt > 0.0 {
            rows.push(ReportRow {
                key: format!("travel{}", axle_name(a, na)),
                label: format!(
                    "RMS suspension travel{}",
                    axle_name(a, na).replace('_', " ")
                ),
                unit: "mm",
                value: 1e3 * sum / cnt,
            });
        }
    }
    for a in 0..na {
        let mut sum = 0.0;
        let mut cnt = 0.0;
        for (i, o) in plant.physical.iter().enumerate() {
            if let OutputKind::TyreForce(c) = o.kind {
                if v.contacts[c].axle == a {
                    sum += outputs[i].rms / v.contacts[c].static_load;
                    cnt += 1.0;
                }
            }
        }
        if cnt > 0.0 {
            rows.push(ReportRow {
                key: format!("contact_force{}", axle_name(a, na)),
                label: format!(
                    "RMS normalized dynamic contact force{}",
                    axle_name(a, na).replace('_', " ")
                ),
                unit: "%",
                value: 100.0 * sum / cnt,
            });
        }
    }
    for (i, o) in plant.physical.iter().enumerate() {
        let (key, label, unit, scale) = match o.kind {
            OutputKind::HeaveVelocity => ("heave", "RMS heave velocity", "cm/s", 100.0),
            OutputKind::PitchRate => ("pitch", "RMS pitch rate", "1e-2 rad/s", 100.0),
            OutputKind::RollRate => ("roll", "RMS roll rate", "1e-2 rad/s", 100.0),
            _ => continue,
        };
        rows.push(ReportRow {
            key: key.into(),
            label: label.into(),
            unit,
            value: scale * outputs[i].rms,
        });
    }
    // Table 3 order: heave, pitch, roll.
    let order = |k: &str| match k {
        "heave" => 0,
        "pitch" => 1,
        "roll" => 2,
        _ => -1,
    };
    rows.sort_by_key(|r| order(&r.key));
    Report {
        cost,
        h2_norm: h2,
        outputs,
        rows,
        conditioning: None,
    }
}

/// An evaluator for the gain `f` on `plant` (every entry of `F` a parameter) and its `θ`.
fn gain_evaluator<'a>(
    plant: &'a VehiclePlant,
    s: &'a FullStaticOutputFeedback,
    f: &DMatrix<f64>,
) -> Result<(Evaluator<'a>, Vec<f64>)> {
    let theta = s.theta_from_gain(f)?;
    Ok((Evaluator::new(&plant.plant, s)?, theta))
}

fn full_structure(plant: &VehiclePlant) -> FullStaticOutputFeedback {
    FullStaticOutputFeedback::new(plant.plant.n_controls(), plant.plant.n_measurements())
}

/// Stability of the closed loop `u = F y` by the workspace's one rule
/// ([`structured_h2::stability`]): what the optimizer, the reports, frequency responses and
/// simulations all use.
pub fn closed_loop_stability(plant: &VehiclePlant, f: &DMatrix<f64>) -> Result<Stability> {
    let s = full_structure(plant);
    let (mut ev, theta) = gain_evaluator(plant, &s, f)?;
    Ok(ev.stability(&theta)?)
}

/// The controllability Gramian `L` of the closed loop `u = F y` (eq. 27; the stationary state
/// covariance under unit white road noise), from the optimizer's evaluator. A loop that is not
/// stable by the workspace's rule is [`VehicleError::Unstable`].
pub fn closed_loop_gramian(plant: &VehiclePlant, f: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let s = full_structure(plant);
    let (mut ev, theta) = gain_evaluator(plant, &s, f)?;
    let stability = ev.stability(&theta)?;
    if !stability.is_stable() {
        return Err(VehicleError::Unstable {
            abscissa: stability.abscissa,
        });
    }
    ev.controllability_gramian(&theta)?
        .ok_or(VehicleError::Unstable {
            abscissa: stability.abscissa,
        })
}

/// Closed-loop H2 norm `√J` of `plant` with gain `f`; `+∞` when the loop is not stable by the
/// workspace's rule or has a direct feedthrough (the optimizer's cost, through its evaluator).
pub fn closed_loop_h2(plant: &VehiclePlant, f: &DMatrix<f64>) -> Result<f64> {
    let s = full_structure(plant);
    let (mut ev, theta) = gain_evaluator(plant, &s, f)?;
    Ok(ev.cost(&theta)?.sqrt())
}

#[cfg(test)]
mod tests {
    use super::format_sig;

    #[test]
    fn format_sig_bounds_the_digits() {
        assert_eq!(format_sig(-2192.6099999999997, 6), "-2192.61");
        assert_eq!(format_sig(0.0003, 4), "0.0003");
        assert_eq!(format_sig(0.000312345678, 4), "0.0003123");
        assert_eq!(format_sig(3.12345e-7, 3), "3.12e-7");
        assert_eq!(format_sig(9.9999996, 6), "10");
        assert_eq!(format_sig(17367.4962, 6), "17367.5");
        assert_eq!(format_sig(1e300, 6), "1e300");
        assert_eq!(format_sig(-1.5e-300, 6), "-1.5e-300");
        assert_eq!(format_sig(123456789.0, 6), "1.23457e8");
        assert_eq!(format_sig(0.0, 6), "0");
        assert_eq!(format_sig(f64::INFINITY, 6), "inf");
        assert_eq!(format_sig(0.1 + 0.2, 6), "0.3");
        // Never more than `digits` significant digits, whatever the magnitude.
        for e in -320..=308 {
            let v = std::f64::consts::PI * 10f64.powi(e);
            let t = format_sig(v, 5);
            let digits = t
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(char::is_ascii_digit)
                .collect::<String>();
            let significant = digits.trim_start_matches('0');
            assert!(significant.len() <= 5, "{v:e} -> {t}");
            let back: f64 = t.parse().unwrap();
            if v.is_normal() {
                assert!(((back - v) / v).abs() < 1e-4, "{v:e} -> {t}");
            }
        }
    }
}
