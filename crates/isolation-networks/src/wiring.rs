//! From the file's elements, mounts and actuators to channels: terminals, axes, laws and
//! coefficients resolved, errors naming the field.

use crate::elements::{Loop, MeasKind};
use crate::error::{invalid, NetworkError, Result};
use crate::file::{Coefficient, ElementFile, NetworkFile};
use crate::law::{expand, parse_law, symbols, Branch, Kind, Law};
use crate::model::{lin_add, unit, Coef, Mechanics, Params, Terminal};
use nalgebra::Matrix3;
use std::collections::{BTreeMap, BTreeSet};

/// Every element, mount and actuator name is unique, and so is every output and excitation.
pub(crate) fn unique_names(file: &NetworkFile) -> Result<()> {
    let mut seen = BTreeSet::new();
    let names = file
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| (format!("elements[{i}].name"), e.name.clone()))
        .chain(
            file.mounts
                .iter()
                .enumerate()
                .map(|(i, m)| (format!("mounts[{i}].name"), m.name.clone())),
        )
        .chain(
            file.actuators
                .iter()
                .enumerate()
                .map(|(i, a)| (format!("actuators[{i}].name"), a.name.clone())),
        );
    for (field, n) in names {
        if n.is_empty() || !seen.insert(n.clone()) {
            return Err(invalid(field, format!("name `{n}` is empty or used twice")));
        }
    }
    for (what, list) in [
        (
            "outputs",
            file.outputs
                .iter()
                .map(|o| o.name.clone())
                .collect::<Vec<_>>(),
        ),
        (
            "excitations",
            file.excitations.iter().map(|e| e.name.clone()).collect(),
        ),
    ] {
        let mut seen = BTreeSet::new();
        for (i, n) in list.iter().enumerate() {
            if n.is_empty() || !seen.insert(n.clone()) {
                return Err(invalid(
                    format!("{what}[{i}].name"),
                    format!("name `{n}` is empty or used twice"),
                ));
            }
        }
    }
    Ok(())
}

fn terminals(mech: &Mechanics, field: &str, from: &str, to: &str) -> Result<(Terminal, Terminal)> {
    if from == to {
        return Err(NetworkError::SelfConnection {
            field: field.to_string(),
            point: from.to_string(),
        });
    }
    let a = mech.terminal(&format!("{field}.from"), from)?;
    let b = mech.terminal(&format!("{field}.to"), to)?;
    Ok((a, b))
}

fn axis_of(field: &str, given: Option<[f64; 3]>, a: &Terminal, b: &Terminal) -> Result<[f64; 3]> {
    match given {
        Some(d) => unit(&format!("{field}.direction"), d),
        None => a
            .point_mass_direction
            .or(b.point_mass_direction)
            .ok_or_else(|| {
                invalid(
                    format!("{field}.direction"),
                    "is required (neither terminal is on a point mass)",
                )
            }),
    }
}

/// The law and the coefficient fields of an element.
/// `(symbol, field, coefficient)` of an element.
type Coefs = Vec<(String, String, Coefficient)>;

fn law_of(field: &str, e: &ElementFile) -> Result<(Law, Coefs)> {
    let shorthand = [
        ("k", "spring", &e.spring),
        ("c", "damper", &e.damper),
        ("b", "inerter", &e.inerter),
    ];
    match &e.law {
        Some(text) => {
            if let Some((_, f, _)) = shorthand.iter().find(|(_, _, c)| c.is_some()) {
                return Err(invalid(
                    format!("{field}.{f}"),
                    "with a `law`, give every coefficient in `coefficients`",
                ));
            }
            let law = parse_law(text).map_err(|m| invalid(format!("{field}.law"), m))?;
            let mut syms = Vec::new();
            symbols(&law, &mut syms);
            let mut seen = BTreeSet::new();
            let mut out = Vec::new();
            for s in syms {
                if !seen.insert(s.clone()) {
                    return Err(invalid(
                        format!("{field}.law"),
                        format!("symbol `{s}` appears twice; use a `tie` to share a value"),
                    ));
                }
                let c = e.coefficients.get(&s).ok_or_else(|| {
                    invalid(
                        format!("{field}.coefficients.{s}"),
                        "is missing (used by `law`)",
                    )
                })?;
                out.push((s.clone(), format!("{field}.coefficients.{s}"), c.clone()));
            }
            if let Some(extra) = e.coefficients.keys().find(|k| !seen.contains(*k)) {
                return Err(invalid(
                    format!("{field}.coefficients.{extra}"),
                    "is not a symbol of `law`",
                ));
            }
            Ok((law, out))
        }
        None => {
            if let Some(k) = e.coefficients.keys().next() {
                return Err(invalid(
                    format!("{field}.coefficients.{k}"),
                    "needs a `law`",
                ));
            }
            let mut parts = Vec::new();
            let mut out = Vec::new();
            for (s, f, c) in shorthand {
                if let Some(c) = c {
                    parts.push(Law::Symbol(s.to_string()));
                    out.push((s.to_string(), format!("{field}.{f}"), c.clone()));
                }
            }
            if parts.is_empty() {
                return Err(invalid(
                    field,
                    "an element needs a `law` or at least one of `spring`, `damper`, `inerter`",
                ));
            }
            let law = if parts.len() == 1 {
                parts.remove(0)
            } else {
                Law::Parallel(parts)
            };
            Ok((law, out))
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn add_one(
    mech: &mut Mechanics,
    params: &mut Params,
    lp: &mut Loop,
    field: &str,
    name: &str,
    ends: (&str, &str),
    direction: Option<[f64; 3]>,
    law: &Law,
    coefs: &Coefs,
    param_prefix: &str,
) -> Result<()> {
    let (a, b) = terminals(mech, field, ends.0, ends.1)?;
    let axis = axis_of(field, direction, &a, &b)?;
    let mut resolved = BTreeMap::new();
    for (s, f, c) in coefs {
        let kind = Kind::of_symbol(s).unwrap_or(Kind::Spring);
        let p = params.resolve(c, f, &format!("{param_prefix}.{s}"), kind.unit(), false)?;
        resolved.insert(s.clone(), p);
    }
    let (branches, n): (Vec<Branch>, usize) = expand(law);
    lp.add_element(
        mech,
        params,
        field,
        name,
        (&a, &b),
        axis,
        (&branches, n),
        &resolved,
    )
}

/// Elements and mounts.
pub(crate) fn add_elements(
    file: &NetworkFile,
    mech: &mut Mechanics,
    params: &mut Params,
    lp: &mut Loop,
) -> Result<()> {
    for (i, e) in file.elements.iter().enumerate() {
        let field = format!("elements[{i}]");
        let (law, coefs) = law_of(&field, e)?;
        add_one(
            mech,
            params,
            lp,
            &field,
            &e.name,
            (&e.from, &e.to),
            e.direction,
            &law,
            &coefs,
            &e.name,
        )?;
    }
    for (i, m) in file.mounts.iter().enumerate() {
        let field = format!("mounts[{i}]");
        let axes = mount_axes(&field, m.axes, m.euler)?;
        for (j, tag) in ["u", "v", "w"].iter().enumerate() {
            let mut coefs = vec![(
                format!("k_{tag}"),
                format!("{field}.stiffness[{j}]"),
                m.stiffness[j].clone(),
            )];
            let mut law = Law::Symbol(format!("k_{tag}"));
            if let Some(d) = &m.damping {
                coefs.push((
                    format!("c_{tag}"),
                    format!("{field}.damping[{j}]"),
                    d[j].clone(),
                ));
                law = Law::Parallel(vec![law, Law::Symbol(format!("c_{tag}"))]);
            }
            add_one(
                mech,
                params,
                lp,
                &field,
                &format!("{}.{tag}", m.name),
                (&m.from, &m.to),
                Some(axes[j]),
                &law,
                &coefs,
                &m.name,
            )?;
        }
    }
    Ok(())
}

fn mount_axes(
    field: &str,
    axes: Option<[[f64; 3]; 3]>,
    euler: Option<[f64; 3]>,
) -> Result<[[f64; 3]; 3]> {
    match (axes, euler) {
        (Some(_), Some(_)) => Err(invalid(field, "give `axes` or `euler`, not both")),
        (Some(rows), None) => {
            let r = Matrix3::from_fn(|i, j| rows[i][j]);
            if !(r * r.transpose() - Matrix3::identity())
                .iter()
                .all(|v| v.abs() < 1e-6)
            {
                return Err(invalid(format!("{field}.axes"), "must be orthonormal rows"));
            }
            Ok(rows)
        }
        (None, Some([roll, pitch, yaw])) => {
            if ![roll, pitch, yaw].iter().all(|v| v.is_finite()) {
                return Err(invalid(format!("{field}.euler"), "must be finite"));
            }
            let r = nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw);
            let m = r.matrix();
            Ok([0, 1, 2].map(|j| [m[(0, j)], m[(1, j)], m[(2, j)]]))
        }
        (None, None) => Ok([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    }
}

/// Actuators: a channel each, gains on measurements of points and elements.
pub(crate) fn add_actuators(
    file: &NetworkFile,
    mech: &Mechanics,
    params: &mut Params,
    lp: &mut Loop,
) -> Result<()> {
    for (i, act) in file.actuators.iter().enumerate() {
        let field = format!("actuators[{i}]");
        let (a, b) = terminals(mech, &field, &act.from, &act.to)?;
        let axis = axis_of(&field, act.direction, &a, &b)?;
        let row = lp.add_actuator(&act.name, &a, &b, axis);
        if act.feedback.is_empty() {
            return Err(invalid(
                format!("{field}.feedback"),
                "needs at least one term",
            ));
        }
        for (j, fb) in act.feedback.iter().enumerate() {
            let ff = format!("{field}.feedback[{j}]");
            let (kind, lin, unit_name, label) = match fb.measure.as_str() {
                "velocity" => {
                    let p = fb
                        .point
                        .as_deref()
                        .ok_or_else(|| invalid(format!("{ff}.point"), "is required"))?;
                    let t = mech.terminal(&format!("{ff}.point"), p)?;
                    let d = match fb.direction {
                        Some(d) => unit(&format!("{ff}.direction"), d)?,
                        None => axis,
                    };
                    (MeasKind::Vel, t.along(&d), "N s/m", format!("{p}.velocity"))
                }
                "deflection" | "deflection_rate" => {
                    let en = fb
                        .element
                        .as_deref()
                        .ok_or_else(|| invalid(format!("{ff}.element"), "is required"))?;
                    let el = lp.elements.iter().find(|e| e.name == en).ok_or_else(|| {
                        NetworkError::UnknownName {
                            field: format!("{ff}.element"),
                            kind: "element",
                            name: en.to_string(),
                            hint: String::new(),
                        }
                    })?;
                    let lin = lin_add(&el.deflection, &Vec::new(), 0.0);
                    if fb.measure == "deflection" {
                        (MeasKind::Disp, lin, "N/m", format!("{en}.deflection"))
                    } else {
                        (MeasKind::Vel, lin, "N s/m", format!("{en}.rate"))
                    }
                }
                other => {
                    return Err(invalid(
                        format!("{ff}.measure"),
                        format!(
                        "unknown measure `{other}` (valid: velocity, deflection, deflection_rate)"
                    ),
                    ))
                }
            };
            if lin.is_empty() {
                return Err(invalid(&ff, "the measurement is identically zero"));
            }
            let gain = params.resolve(
                &fb.gain,
                &format!("{ff}.gain"),
                &format!("{}.g{j}", act.name),
                unit_name,
                true,
            )?;
            let _: Coef = gain;
            lp.add_feedback(row, format!("{}.{label}", act.name), kind, lin, gain);
        }
    }
    Ok(())
}
