//! The layout of the generalized plant and its open-loop pieces (`M0⁻¹`, the excitations'
//! and channels' generalized forces), from which the assembly ([`crate::build`]) computes every
//! row and the checks ([`crate::checks`]) read what they test.

use crate::elements::Loop;
use crate::error::{invalid, Result};
use crate::excite::{Action, Excitation};
use crate::model::{Lin, Mechanics, Var};
use nalgebra::DMatrix;

/// Rows of one functional: state part, disturbance part, control part.
pub(crate) struct Row {
    pub x: DMatrix<f64>,
    pub w: DMatrix<f64>,
    pub u: DMatrix<f64>,
}

/// The layout and the open-loop pieces every row is computed from.
pub(crate) struct Assembly {
    pub nq: usize,
    pub ns: usize,
    pub nx: usize,
    pub nw: usize,
    pub nu: usize,
    /// Offset of each excitation's filter states.
    pub exc_offset: Vec<usize>,
    /// `M0⁻¹`.
    pub minv: DMatrix<f64>,
    /// Generalized forces of the excitations (state and noise parts), `nq x nx`, `nq x nw`.
    pub gx: DMatrix<f64>,
    pub gw: DMatrix<f64>,
    /// `T a_g` per DOF (the relative coordinates' inertial forcing is `−M0 T a_g`).
    pub tx: DMatrix<f64>,
    pub tw: DMatrix<f64>,
    /// Generalized forces of the channels, `nq x nu`.
    pub bq: DMatrix<f64>,
    /// Per base: the excitation driving it.
    pub base_exc: Vec<Option<usize>>,
}

impl Assembly {
    pub(crate) fn new(
        mech: &Mechanics,
        lp: &Loop,
        excs: &[Excitation],
        n_out_states: usize,
    ) -> Result<Self> {
        let nq = mech.dofs.len();
        let ns = lp.first_order.len();
        let mut exc_offset = Vec::new();
        let mut off = 2 * nq + ns;
        for e in excs {
            exc_offset.push(off);
            off += e.filter.a.nrows();
        }
        let nx = off + n_out_states;
        let nw = excs.len();
        let nu = lp.channels.len();
        let m0 = mech.dofs.mass_matrix();
        let minv = m0
            .clone()
            .cholesky()
            .map(|c| c.inverse())
            .ok_or_else(|| invalid("bodies", "the mass matrix is not positive definite"))?;
        let mut gx = DMatrix::zeros(nq, nx);
        let mut gw = DMatrix::zeros(nq, nw);
        let mut tx = DMatrix::zeros(nq, nx);
        let mut tw = DMatrix::zeros(nq, nw);
        let mut base_exc = vec![None; mech.bases.len()];
        for (k, e) in excs.iter().enumerate() {
            let nf = e.filter.a.nrows();
            let o = exc_offset[k];
            match &e.action {
                Action::Force(lin) => {
                    for &(v, c) in lin {
                        if let Var::Q(i) = v {
                            for j in 0..nf {
                                gx[(i, o + j)] += c * e.filter.c[(0, j)];
                            }
                            gw[(i, k)] += c * e.filter.d[(0, 0)];
                        }
                    }
                }
                Action::Ground(d) => {
                    for i in 0..nq {
                        let t = mech.dofs.translation[i];
                        let ti = t[0] * d[0] + t[1] * d[1] + t[2] * d[2];
                        for j in 0..nf {
                            tx[(i, o + j)] += ti * e.filter.c[(0, j)];
                        }
                        tw[(i, k)] += ti * e.filter.d[(0, 0)];
                    }
                }
                Action::Base { base, .. } => {
                    if base_exc[*base].is_some() {
                        return Err(invalid(
                            format!("{}.base", e.field),
                            "the base is already driven by another excitation",
                        ));
                    }
                    base_exc[*base] = Some(k);
                }
            }
        }
        let mut bq = DMatrix::zeros(nq, nu);
        for (r, c) in lp.channels.iter().enumerate() {
            for &(v, a) in &c.force {
                if let Var::Q(i) = v {
                    bq[(i, r)] += a;
                }
            }
        }
        Ok(Self {
            nq,
            ns,
            nx,
            nw,
            nu,
            exc_offset,
            minv,
            gx,
            gw,
            tx,
            tw,
            bq,
            base_exc,
        })
    }

    fn zero_row(&self) -> Row {
        Row {
            x: DMatrix::zeros(1, self.nx),
            w: DMatrix::zeros(1, self.nw),
            u: DMatrix::zeros(1, self.nu),
        }
    }

    /// Adds `c ×` signal `sig` (0 = r, 1 = ṙ, 2 = r̈) of base `b` to `row`.
    fn base_signal(
        &self,
        excs: &[Excitation],
        b: usize,
        sig: usize,
        c: f64,
        row: &mut Row,
    ) -> Result<()> {
        let Some(k) = self.base_exc[b] else {
            return Ok(()); // a base no excitation drives stays at rest
        };
        let f = &excs[k].filter;
        if sig >= f.c.nrows() {
            return Err(invalid(
                format!("{}.spectrum", excs[k].field),
                "an inerter or acceleration needs the base acceleration, which a white base \
                 velocity does not have: use spectrum = \"band_limited_velocity\"",
            ));
        }
        for j in 0..f.a.nrows() {
            row.x[(0, self.exc_offset[k] + j)] += c * f.c[(sig, j)];
        }
        row.w[(0, k)] += c * f.d[(sig, 0)];
        Ok(())
    }

    /// The `order`-th derivative of a functional (accelerations relative to the ground frame
    /// unless `absolute`).
    pub fn row(&self, excs: &[Excitation], lin: &Lin, order: u8, absolute: bool) -> Result<Row> {
        let mut row = self.zero_row();
        let mut g = DMatrix::zeros(1, self.nq);
        for &(v, c) in lin {
            match (v, order) {
                (Var::Q(i), 0) => row.x[(0, i)] += c,
                (Var::Q(i), 1) => row.x[(0, self.nq + i)] += c,
                (Var::Q(i), _) => g[(0, i)] += c,
                (Var::S(i), 0) => row.x[(0, 2 * self.nq + i)] += c,
                (Var::S(_), _) => {
                    return Err(invalid(
                        "elements",
                        "the rate of a first-order internal node is not a measurable signal",
                    ))
                }
                (Var::Base(b), o) => self.base_signal(excs, b, o as usize, c, &mut row)?,
            }
        }
        if order >= 2 && g.iter().any(|&v| v != 0.0) {
            let gm = &g * &self.minv;
            row.x += &gm * &self.gx;
            row.w += &gm * &self.gw;
            row.u += &gm * &self.bq;
            if !absolute {
                row.x -= &g * &self.tx;
                row.w -= &g * &self.tw;
            }
        }
        Ok(row)
    }
}
