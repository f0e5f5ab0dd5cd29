//! The checks that need the assembled plant: excitations acting on nothing, outputs of
//! nothing, and at the start design a singular mass matrix, free rigid-body modes and
//! white-noise feedthrough.

use crate::assembly::Assembly;
use crate::elements::Loop;
use crate::error::{NetworkError, Result};
use crate::excite::{Action, Excitation};
use crate::model::{Mechanics, Var};
use crate::outputs::OutSpec;
use crate::plant::NetworkPlant;
use nalgebra::DMatrix;
use structured_h2::GainStructure;

/// Relative size below which a singular value counts as zero.
const SINGULAR: f64 = 1e-10;

/// Every excitation moves something.
pub(crate) fn inert_excitations(
    asm: &Assembly,
    mech: &Mechanics,
    lp: &Loop,
    excs: &[Excitation],
) -> Result<()> {
    for (k, e) in excs.iter().enumerate() {
        let reason = match &e.action {
            Action::Force(lin) => lin
                .iter()
                .all(|&(_, c)| c == 0.0)
                .then(|| "no DOF moves along its direction at its point".to_string()),
            Action::Ground(_) => (asm.tw.column(k).iter().all(|&v| v == 0.0)
                && asm
                    .tx
                    .columns(asm.exc_offset[k], e.filter.a.nrows())
                    .iter()
                    .all(|&v| v == 0.0))
            .then(|| "no DOF moves along its direction".to_string()),
            Action::Base { base, .. } => {
                let used = |l: &crate::model::Lin| l.iter().any(|(v, _)| *v == Var::Base(*base));
                (!lp.meas.iter().any(|m| used(&m.lin))
                    && !lp.first_order.iter().any(|f| used(&f.partner)))
                .then(|| format!("no element touches base `{}`", mech.bases[*base].0))
            }
        };
        if let Some(reason) = reason {
            return Err(NetworkError::InertExcitation {
                field: e.field.clone(),
                name: e.name.clone(),
                reason,
            });
        }
    }
    Ok(())
}

/// Every output depends on something.
pub(crate) fn empty_outputs(np: &NetworkPlant, dpw: &DMatrix<f64>, outs: &[OutSpec]) -> Result<()> {
    for (i, o) in outs.iter().enumerate() {
        let zero = np.cp.row(i).iter().all(|&v| v == 0.0)
            && np.dp.row(i).iter().all(|&v| v == 0.0)
            && dpw.row(i).iter().all(|&v| v == 0.0);
        if zero {
            return Err(NetworkError::EmptyOutput {
                field: o.field.clone(),
                name: o.name.clone(),
                reason: "it measures no DOF and no element force (a direction no DOF moves \
                         in, or a body no element touches)"
                    .into(),
            });
        }
    }
    Ok(())
}

/// Smallest singular value relative to the largest, and its right singular vector.
fn null_direction(m: &DMatrix<f64>) -> Option<(f64, Vec<f64>)> {
    if m.nrows() == 0 || !m.iter().all(|v| v.is_finite()) {
        // A non-finite matrix has no meaningful null direction (nalgebra's SVD panics on NaN).
        return None;
    }
    let svd = m.clone().svd(false, true);
    let vt = svd.v_t.as_ref()?;
    let s = &svd.singular_values;
    let (imin, smin) =
        s.iter().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (i, &v)| {
                if v < acc.1 {
                    (i, v)
                } else {
                    acc
                }
            },
        );
    let smax = s.iter().cloned().fold(0.0, f64::max);
    let rel = if smax > 0.0 { smin / smax } else { 0.0 };
    Some((rel, vt.row(imin).iter().cloned().collect()))
}

/// Row and column equilibration (powers of two) of a square matrix.
fn equilibrate(m: &mut DMatrix<f64>) -> Vec<f64> {
    for mut r in m.row_iter_mut() {
        let s = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if s > 0.0 {
            r /= 2f64.powi(s.log2().round() as i32);
        }
    }
    let mut cols = vec![1.0; m.ncols()];
    for (j, mut c) in m.column_iter_mut().enumerate() {
        let s = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if s > 0.0 {
            cols[j] = 2f64.powi(s.log2().round() as i32);
            c /= cols[j];
        }
    }
    cols
}

/// Checks at the start design: the mass matrix, free modes, white-noise feedthrough.
pub(crate) fn at_start(
    np: &NetworkPlant,
    dpw: &DMatrix<f64>,
    asm: &Assembly,
    mech: &Mechanics,
    lp: &Loop,
    kept_q: &[usize],
) -> Result<()> {
    let f = np.structure.gain(&np.theta0)?;
    let p = &np.plant;
    let nu = p.n_controls();
    // Coefficients near the f64 range (1e308 N/m, or a ratio k/c of extreme values) overflow
    // the gains: no check below would mean anything.
    if let Some(k) = f.iter().position(|v| !v.is_finite()) {
        let (r, c) = (k % f.nrows(), k / f.nrows());
        return Err(NetworkError::InvalidField {
            field: "coefficients".into(),
            reason: format!(
                "the start design's gain from measurement `{}` to channel `{}` is not finite (a \
                 coefficient or a ratio of coefficients beyond the f64 range): rescale the \
                 start values",
                np.measurement_names.get(c).map_or("?", |s| s.as_str()),
                np.control_names.get(r).map_or("?", |s| s.as_str())
            ),
        });
    }
    // Well-posedness: I − F D22 nonsingular ⟺ the true mass matrix is.
    let mut m = DMatrix::identity(nu, nu) - &f * &p.d22;
    let cols = equilibrate(&mut m);
    if let Some((rel, v)) = null_direction(&m) {
        if rel < SINGULAR {
            let k = argmax(&v.iter().zip(&cols).map(|(a, c)| a / c).collect::<Vec<_>>());
            return Err(NetworkError::SingularMassMatrix {
                detail: format!(
                    " (the null direction is largest on channel `{}`)",
                    lp.channels[k].name
                ),
            });
        }
    }
    let phi = (DMatrix::identity(nu, nu) - &f * &p.d22)
        .lu()
        .solve(&f)
        .ok_or_else(|| NetworkError::SingularMassMatrix {
            detail: String::new(),
        })?;
    // Free modes: the static map [q; s] ↦ (forces, ṡ) of the closed loop at rest.
    let (nq, ns) = (asm.nq, asm.ns);
    let ac = &p.a + &p.b2 * &phi * &p.c2;
    // Generalized forces at rest, M0 · (q̈ rows), then the rows and columns of the DOFs with a
    // position state.
    let forces = mech.dofs.mass_matrix() * ac.rows(nq, nq);
    let nk = kept_q.len();
    let n = nk + ns;
    let idx: Vec<usize> = kept_q.iter().copied().chain(2 * nq..2 * nq + ns).collect();
    let mut s = DMatrix::from_fn(n, n, |i, j| {
        if i < nk {
            forces[(kept_q[i], idx[j])]
        } else {
            ac[(2 * nq + i - nk, idx[j])]
        }
    });
    let cols = equilibrate(&mut s);
    if let Some((rel, v)) = null_direction(&s) {
        if rel < SINGULAR {
            let x: Vec<f64> = v.iter().zip(&cols).map(|(a, c)| a / c).collect();
            let k = argmax(&x);
            let dof = if k < nk {
                mech.dofs.names[kept_q[k]].clone()
            } else {
                format!("internal node {}", lp.first_order[k - nk].name)
            };
            return Err(NetworkError::FreeMode { dof });
        }
    }
    // White-noise feedthrough of the physical outputs: Dp Φ D21 + Dpw.
    let through = &np.dp * &phi * &p.d21;
    for i in 0..np.cp.nrows() {
        for k in 0..p.n_disturbances() {
            let (a, b) = (dpw[(i, k)], through[(i, k)]);
            let total = a + b;
            if total.abs() > 1e-9 * (a.abs() + b.abs()) && total != 0.0 {
                return Err(NetworkError::WhiteNoiseFeedthrough {
                    name: np.outputs[i].name.clone(),
                    reason: format!(
                        "excitation `{}` reaches it directly (an acceleration under a white \
                         force, or a force through a damper or inerter from a white base \
                         velocity); band-limit the excitation or weight the output",
                        np.disturbance_names[k]
                    ),
                });
            }
        }
    }
    Ok(())
}

fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(
            (0, -1.0),
            |acc, (i, &x)| if x.abs() > acc.1 { (i, x.abs()) } else { acc },
        )
        .0
}
