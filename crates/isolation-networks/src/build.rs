//! Assembly of the generalized plant: `x = [q; q̇; s; excitation filter states; weighting
//! filter states]`, inertia in the open loop, every element a channel of `u = F y`.

use crate::assembly::Assembly;
use crate::elements::{Loop, MeasKind};
use crate::error::{invalid, NetworkError, Result};
use crate::excite::Excitation;
use crate::file::NetworkFile;
use crate::model::{Mechanics, Params};
use crate::outputs::{OutKind, OutSpec};
use crate::plant::{NetworkPlant, OutputInfo};
use lti_core::GeneralizedPlant;
use nalgebra::DMatrix;
use structured_h2::MonomialStructure;

/// Builds the plant of a file.
pub(crate) fn build(file: &NetworkFile) -> Result<NetworkPlant> {
    let mut mech = Mechanics::new(file)?;
    let mut params = Params::default();
    let mut lp = Loop::default();
    crate::wiring::add_elements(file, &mut mech, &mut params, &mut lp)?;
    crate::wiring::add_actuators(file, &mech, &mut params, &mut lp)?;
    let excs: Vec<Excitation> = file
        .excitations
        .iter()
        .enumerate()
        .map(|(i, e)| crate::excite::resolve(&mech, i, e))
        .collect::<Result<_>>()?;
    let outs: Vec<OutSpec> = file
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| crate::outputs::resolve(&mech, &lp, i, o))
        .collect::<Result<_>>()?;
    if outs.is_empty() {
        return Err(invalid(
            "outputs",
            "a network study needs at least one output",
        ));
    }
    if excs.is_empty() {
        return Err(invalid(
            "excitations",
            "a network study needs at least one excitation",
        ));
    }
    crate::wiring::unique_names(file)?;
    let n_out_states = outs.iter().map(OutSpec::filter_states).sum();
    let asm = Assembly::new(&mech, &lp, &excs, n_out_states)?;
    let (a, b1, b2) = state_equations(&asm, &mech, &lp, &excs, &outs)?;
    let (c2, d21, d22) = measurements(&asm, &lp, &excs)?;
    let (cp, dp, dpw) = output_rows(&asm, &excs, &outs)?;
    let scale = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        outs.len(),
        outs.iter().map(|o| o.weight.sqrt()),
    ));
    let plant = GeneralizedPlant::new(
        a,
        b1,
        b2,
        &scale * &cp,
        &scale * &dpw,
        &scale * &dp,
        c2,
        d21,
        d22,
    )?;
    let mut structure = MonomialStructure::new(asm.nu, lp.meas.len());
    for p in &params.defs {
        structure.add_parameter(p.name.clone(), p.transform)?;
    }
    for g in &lp.gains {
        structure.add_term(g.row, g.col, g.coeff, &g.factors)?;
    }
    let starts: Vec<f64> = params.defs.iter().map(|p| p.start).collect();
    let theta0 = structure.theta_from_values(&starts)?;
    let np = NetworkPlant {
        state_names: state_names(&asm, &mech, &lp, &excs, &outs),
        disturbance_names: excs.iter().map(|e| e.name.clone()).collect(),
        control_names: lp.channels.iter().map(|c| c.name.clone()).collect(),
        measurement_names: lp.meas.iter().map(|m| m.name.clone()).collect(),
        cost_names: outs.iter().map(|o| o.name.clone()).collect(),
        outputs: outs
            .iter()
            .map(|o| OutputInfo {
                name: o.name.clone(),
                unit: o.unit.to_string(),
                weight: o.weight,
            })
            .collect(),
        param_names: params.defs.iter().map(|p| p.name.clone()).collect(),
        param_units: params.defs.iter().map(|p| p.unit.clone()).collect(),
        plant,
        structure,
        theta0,
        cp,
        dp,
    };
    // An inertial internal node touched by no spring has a velocity but no displacement that
    // anything depends on: its position state is an uncontrollable integrator, dropped.
    let unused: Vec<usize> = (0..asm.nq)
        .filter(|&i| {
            mech.dofs.internal[i]
                && [&np.plant.a, &np.plant.c1, &np.plant.c2, &np.cp]
                    .iter()
                    .all(|m| m.column(i).iter().all(|&v| v == 0.0))
        })
        .collect();
    let kept: Vec<usize> = (0..asm.nq).filter(|i| !unused.contains(i)).collect();
    crate::checks::inert_excitations(&asm, &mech, &lp, &excs)?;
    crate::checks::empty_outputs(&np, &dpw, &outs)?;
    crate::checks::at_start(&np, &dpw, &asm, &mech, &lp, &kept)?;
    remove_states(np, &unused)
}

/// The plant without the states `drop`.
fn remove_states(mut np: NetworkPlant, drop: &[usize]) -> Result<NetworkPlant> {
    if drop.is_empty() {
        return Ok(np);
    }
    let p = np.plant;
    np.plant = GeneralizedPlant::new(
        p.a.remove_rows_at(drop).remove_columns_at(drop),
        p.b1.remove_rows_at(drop),
        p.b2.remove_rows_at(drop),
        p.c1.remove_columns_at(drop),
        p.d11,
        p.d12,
        p.c2.remove_columns_at(drop),
        p.d21,
        p.d22,
    )?;
    np.cp = np.cp.remove_columns_at(drop);
    for &i in drop.iter().rev() {
        np.state_names.remove(i);
    }
    Ok(np)
}

type Blocks3 = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

fn state_equations(
    asm: &Assembly,
    mech: &Mechanics,
    lp: &Loop,
    excs: &[Excitation],
    outs: &[OutSpec],
) -> Result<Blocks3> {
    let (nq, nx, nw, nu) = (asm.nq, asm.nx, asm.nw, asm.nu);
    let mut a = DMatrix::zeros(nx, nx);
    let mut b1 = DMatrix::zeros(nx, nw);
    let mut b2 = DMatrix::zeros(nx, nu);
    for i in 0..nq {
        a[(i, nq + i)] = 1.0;
    }
    let acc_x = &asm.minv * &asm.gx - &asm.tx;
    let acc_w = &asm.minv * &asm.gw - &asm.tw;
    a.view_mut((nq, 0), (nq, nx)).copy_from(&acc_x);
    b1.view_mut((nq, 0), (nq, nw)).copy_from(&acc_w);
    b2.view_mut((nq, 0), (nq, nu))
        .copy_from(&(&asm.minv * &asm.bq));
    for (s, fo) in lp.first_order.iter().enumerate() {
        let r = asm.row(excs, &fo.partner, 1, false)?;
        a.row_mut(2 * nq + s).copy_from(&r.x);
        b1.row_mut(2 * nq + s).copy_from(&r.w);
    }
    for (c, ch) in lp.channels.iter().enumerate() {
        if let Some(s) = ch.s_row {
            b2[(2 * nq + s, c)] += 1.0;
        }
    }
    for (k, e) in excs.iter().enumerate() {
        let (o, nf) = (asm.exc_offset[k], e.filter.a.nrows());
        a.view_mut((o, o), (nf, nf)).copy_from(&e.filter.a);
        b1.view_mut((o, k), (nf, 1)).copy_from(&e.filter.b);
    }
    let mut o = asm.exc_offset.last().map_or(2 * nq + asm.ns, |&l| {
        l + excs.last().map_or(0, |e| e.filter.a.nrows())
    });
    for spec in outs {
        if let OutKind::Point {
            lin,
            weighting: Some(wf),
            ..
        } = &spec.kind
        {
            let r = asm.row(excs, lin, 2, true)?;
            let n = wf.n_states();
            a.view_mut((o, o), (n, n)).copy_from(wf.a());
            let bf = wf.b();
            let rows_x = bf * &r.x;
            let rows_w = bf * &r.w;
            let rows_u = bf * &r.u;
            let mut blk = a.view_mut((o, 0), (n, nx));
            blk += &rows_x;
            b1.view_mut((o, 0), (n, nw)).copy_from(&rows_w);
            b2.view_mut((o, 0), (n, nu)).copy_from(&rows_u);
            o += n;
        }
    }
    let _ = mech;
    Ok((a, b1, b2))
}

fn measurements(asm: &Assembly, lp: &Loop, excs: &[Excitation]) -> Result<Blocks3> {
    let ny = lp.meas.len();
    let mut c2 = DMatrix::zeros(ny, asm.nx);
    let mut d21 = DMatrix::zeros(ny, asm.nw);
    let mut d22 = DMatrix::zeros(ny, asm.nu);
    for (j, m) in lp.meas.iter().enumerate() {
        let (order, absolute) = match m.kind {
            MeasKind::Disp => (0, false),
            MeasKind::Vel => (1, false),
            MeasKind::Acc { absolute } => (2, absolute),
        };
        let r = asm.row(excs, &m.lin, order, absolute)?;
        c2.row_mut(j).copy_from(&r.x);
        d21.row_mut(j).copy_from(&r.w);
        d22.row_mut(j).copy_from(&r.u);
    }
    Ok((c2, d21, d22))
}

fn output_rows(asm: &Assembly, excs: &[Excitation], outs: &[OutSpec]) -> Result<Blocks3> {
    let nz = outs.len();
    let mut cp = DMatrix::zeros(nz, asm.nx);
    let mut dp = DMatrix::zeros(nz, asm.nu);
    let mut dpw = DMatrix::zeros(nz, asm.nw);
    let mut o = asm.nx - outs.iter().map(OutSpec::filter_states).sum::<usize>();
    for (i, spec) in outs.iter().enumerate() {
        match &spec.kind {
            OutKind::Point {
                weighting: Some(wf),
                ..
            } => {
                let n = wf.n_states();
                cp.view_mut((i, o), (1, n)).copy_from(wf.c());
                o += n;
            }
            OutKind::Point { lin, order, .. } => {
                let r = asm.row(excs, lin, *order, true)?;
                cp.row_mut(i).copy_from(&r.x);
                dp.row_mut(i).copy_from(&r.u);
                dpw.row_mut(i).copy_from(&r.w);
            }
            OutKind::Forces(terms) => {
                for &(c, s) in terms {
                    dp[(i, c)] += s;
                }
            }
        }
    }
    if o != asm.nx {
        return Err(NetworkError::InvalidField {
            field: "outputs".into(),
            reason: "weighting filter states do not add up".into(),
        });
    }
    Ok((cp, dp, dpw))
}

fn state_names(
    asm: &Assembly,
    mech: &Mechanics,
    lp: &Loop,
    excs: &[Excitation],
    outs: &[OutSpec],
) -> Vec<String> {
    let mut v: Vec<String> = mech.dofs.names.clone();
    v.extend(mech.dofs.names.iter().map(|n| format!("{n}.rate")));
    v.extend(lp.first_order.iter().map(|f| f.name.clone()));
    for e in excs {
        v.extend((0..e.filter.a.nrows()).map(|j| format!("{}.filter{j}", e.name)));
    }
    for o in outs {
        v.extend((0..o.filter_states()).map(|j| format!("{}.weighting{j}", o.name)));
    }
    debug_assert_eq!(v.len(), asm.nx);
    v
}
