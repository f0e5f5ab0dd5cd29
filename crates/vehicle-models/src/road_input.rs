//! The vehicle with the road displacement under each contact as its input, for time runs on a
//! given road (a measured profile) instead of the road's shaping filters.
//!
//! [`build_plant`](crate::build_plant) appends the road filter states `xr` to the state and
//! drives the vehicle through `q0 = Cr xr`, `q̇0 = Cr Ar xr + Cr Br w`. Here the road states are
//! left out and `q0`, `q̇0` (one entry per contact, m and m/s) are inputs:
//!
//! ```text
//! ẋ = A x + B2 u + B_q0 q0 + B_q̇0 q̇0,     x = [q; q̇; comfort-filter states]
//! z_p = Cp x + Dp u + D_q0 q0 + D_q̇0 q̇0,  y = C2 x + D22 u + E_q0 q0 + E_q̇0 q̇0
//! ```
//!
//! (`D22`, `E_q0`, `E_q̇0` are nonzero only in the `d̈` rows of inerters:
//! `E_q0 = Cd M⁻¹ Bp`, `E_q̇0 = Cd M⁻¹ Bv` in those rows.)
//!
//! `A`, `B2`, `C2`, `Cp`, `Dp` are the plant's own rows and columns without the road states.
//! The road columns come from `G` (`n x nq`), the map from generalized forces `f` (eq. 1's
//! right-hand side) into the state derivative: `M⁻¹` in the `q̇` rows, `b_h (c_p · M⁻¹)` in the
//! comfort-filter rows of comfort point `p` (its filter `(A_h, b_h, c_h, d_h)` is driven by the
//! point's acceleration `c_p · q̈`), and `H` (`np x nq`), the same map into the outputs
//! (`d_h c_p · M⁻¹` in the comfort rows). Then `B_q0 = G Bp`, `B_q̇0 = G Bv`,
//! `D_q̇0 = H Bv`, and `D_q0 = H Bp` plus `kt_j` in tyre force row `j`
//! (`F_j = kt_j (q0_j − z_wheel)`). The composition with the plant's road model gives back the
//! plant's matrices exactly (tested in the crate's `tests/it/road_input.rs`, so the two
//! assemblies cannot drift apart).

use crate::error::{Result, VehicleError};
use crate::plant::{OutputKind, PhysicalOutput, VehiclePlant};
use nalgebra::DMatrix;

/// The vehicle of a [`VehiclePlant`] with the road under each contact as input (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RoadInputPlant {
    /// `A` (`n x n`), `x = [q; q̇; comfort-filter states]`.
    pub a: DMatrix<f64>,
    /// `B2` (`n x nu`), the suspension forces.
    pub b2: DMatrix<f64>,
    /// `B_q0` (`n x nc`), the road displacement under each contact (m).
    pub b_q0: DMatrix<f64>,
    /// `B_q̇0` (`n x nc`), the road velocity under each contact (m/s; nonzero with tyre damping).
    pub b_qd0: DMatrix<f64>,
    /// `C2` (`ny x n`), the measurements `[d_i, ḋ_i]` (eq. 37), then `d̈_i` per inerter.
    pub c2: DMatrix<f64>,
    /// `D22` (`ny x nu`): the forces in the `d̈` rows (zero without inerters).
    pub d22: DMatrix<f64>,
    /// `E_q0` (`ny x nc`): the road displacement in the `d̈` rows (zero without inerters).
    pub e_q0: DMatrix<f64>,
    /// `E_q̇0` (`ny x nc`): the road velocity in the `d̈` rows (zero without inerters or tyre
    /// damping).
    pub e_qd0: DMatrix<f64>,
    /// `Cp` (`np x n`), the physical outputs (rows of [`VehiclePlant::physical`]).
    pub cp: DMatrix<f64>,
    /// `Dp` (`np x nu`).
    pub dp: DMatrix<f64>,
    /// `D_q0` (`np x nc`): the tyre stiffnesses in the tyre-force rows (and comfort rows for a
    /// comfort filter with feedthrough).
    pub d_q0: DMatrix<f64>,
    /// `D_q̇0` (`np x nc`).
    pub d_qd0: DMatrix<f64>,
    /// One name per state (the plant's names without the road states).
    pub state_names: Vec<String>,
    /// The contact names, one per column of `B_q0`.
    pub contact_names: Vec<String>,
    /// Indices of the plant's states kept here, in order (the plant's road states are the others).
    pub plant_states: Vec<usize>,
    /// The physical outputs (the plant's).
    pub physical: Vec<PhysicalOutput>,
}

/// A closed loop `ẋ = A_c x + B_c [q0; q̇0]`, `z_p = C_c x + D_c [q0; q̇0]` of a
/// [`RoadInputPlant`] under a static gain `u = F y`.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadLoop {
    /// `A + B2 Φ C2`, `Φ = (I − F D22)⁻¹ F` (`Φ = F` without inerters).
    pub a: DMatrix<f64>,
    /// `[B_q0 + B2 Φ E_q0, B_q̇0 + B2 Φ E_q̇0]` (`n x 2nc`).
    pub b: DMatrix<f64>,
    /// `Cp + Dp Φ C2`.
    pub c: DMatrix<f64>,
    /// `[D_q0 + Dp Φ E_q0, D_q̇0 + Dp Φ E_q̇0]` (`np x 2nc`).
    pub d: DMatrix<f64>,
}

impl RoadInputPlant {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of contacts (road inputs `q0`; as many `q̇0`).
    pub fn n_contacts(&self) -> usize {
        self.b_q0.ncols()
    }
    /// The closed loop under `u = F y` (`f`: `nu x ny`). Errors: `f` of the wrong shape, not
    /// finite, or making the loop ill posed (`I − F D22` singular).
    pub fn close(&self, f: &DMatrix<f64>) -> Result<RoadLoop> {
        let (nu, ny) = (self.b2.ncols(), self.c2.nrows());
        if f.shape() != (nu, ny) {
            return Err(VehicleError::InvalidField {
                field: "gain".into(),
                reason: format!("is {}x{}, expected {nu}x{ny}", f.nrows(), f.ncols()),
            });
        }
        if f.iter().any(|v| !v.is_finite()) {
            return Err(VehicleError::InvalidField {
                field: "gain".into(),
                reason: "has a non-finite entry".into(),
            });
        }
        let nc = self.n_contacts();
        let n = self.n_states();
        let np = self.cp.nrows();
        let mut b = DMatrix::zeros(n, 2 * nc);
        b.columns_mut(0, nc).copy_from(&self.b_q0);
        b.columns_mut(nc, nc).copy_from(&self.b_qd0);
        let mut d = DMatrix::zeros(np, 2 * nc);
        d.columns_mut(0, nc).copy_from(&self.d_q0);
        d.columns_mut(nc, nc).copy_from(&self.d_qd0);
        let phi = if self.d22.iter().all(|&v| v == 0.0) {
            f.clone()
        } else {
            let m = DMatrix::<f64>::identity(nu, nu) - f * &self.d22;
            let phi = m
                .lu()
                .solve(f)
                .filter(|phi| phi.iter().all(|v| v.is_finite()))
                .ok_or_else(|| VehicleError::InvalidField {
                    field: "gain".into(),
                    reason: "makes the loop ill posed: I - F D22 is singular".into(),
                })?;
            let mut e = DMatrix::zeros(ny, 2 * nc);
            e.columns_mut(0, nc).copy_from(&self.e_q0);
            e.columns_mut(nc, nc).copy_from(&self.e_qd0);
            let pe = &phi * e;
            b += &self.b2 * &pe;
            d += &self.dp * &pe;
            phi
        };
        let fc = &phi * &self.c2;
        Ok(RoadLoop {
            a: &self.a + &self.b2 * &fc,
            b,
            c: &self.cp + &self.dp * &fc,
            d,
        })
    }
}

/// The [`RoadInputPlant`] of `plant` (module docs). Errors: a plant whose state layout is not
/// `[q; q̇; road; comfort filters]` with each comfort point's own filter (or the spec's; not built by
/// [`build_plant`](crate::build_plant)), or a mass matrix that is not positive definite.
pub fn road_input_plant(plant: &VehiclePlant) -> Result<RoadInputPlant> {
    let v = &plant.vehicle;
    let inconsistent = |reason: String| VehicleError::InconsistentModel {
        model: v.name.clone(),
        reason,
    };
    let nq = v.n_dof();
    let nm = 2 * nq;
    // One filter per comfort point, its own or the spec's, states in point order (as
    // `build_plant` lays them out).
    let filters: Vec<lti_core::StateSpace> = v
        .comfort_points
        .iter()
        .map(|p| p.filter.unwrap_or(plant.spec.comfort_filter).state_space())
        .collect();
    let nh: usize = filters.iter().map(|f| f.n_states()).sum();
    let n_full = plant.plant.n_states();
    if n_full < nm + nh {
        return Err(inconsistent(format!(
            "the plant has {n_full} states, fewer than 2nq + comfort states = {}",
            nm + nh
        )));
    }
    let nr = n_full - nm - nh;
    let keep: Vec<usize> = (0..nm).chain(nm + nr..n_full).collect();
    let n = keep.len();
    let minv =
        v.m.clone()
            .cholesky()
            .ok_or_else(|| inconsistent("M is not symmetric positive definite".into()))?
            .inverse();
    // G: generalized forces → state derivative; H: → physical outputs.
    let mut g = DMatrix::zeros(n, nq);
    g.view_mut((nq, 0), (nq, nq)).copy_from(&minv);
    let np = plant.physical.len();
    let mut h = DMatrix::zeros(np, nq);
    let mut o = nm;
    for (pi, (p, filt)) in v.comfort_points.iter().zip(&filters).enumerate() {
        let fd = filt.d()[(0, 0)];
        let fb = filt.b().column(0).clone_owned();
        let nh1 = filt.n_states();
        let acc = p.row.transpose() * &minv; // 1 x nq
        g.view_mut((o, 0), (nh1, nq)).copy_from(&(&fb * &acc));
        o += nh1;
        let row = plant
            .physical
            .iter()
            .position(|o| o.kind == OutputKind::ComfortAcceleration(pi))
            .ok_or_else(|| inconsistent(format!("no comfort output for point {}", p.name)))?;
        h.row_mut(row).copy_from(&(&acc * fd));
    }
    // The d̈ rows of the inerters: Cd_i M⁻¹ (Bp q0 + Bv q̇0); D22 as in the plant.
    let ny = plant.plant.n_measurements();
    let mut e = DMatrix::zeros(ny, nq);
    for (r, &i) in v.inerter_channels().iter().enumerate() {
        let row = 2 * v.n_channels() + r;
        if row < ny {
            e.row_mut(row).copy_from(&(v.deflection.row(i) * &minv));
        }
    }
    let mut d_q0 = &h * &v.bp;
    for (i, o) in plant.physical.iter().enumerate() {
        if let OutputKind::TyreForce(j) = o.kind {
            let ct = v
                .contacts
                .get(j)
                .ok_or_else(|| inconsistent(format!("tyre output {i} names contact {j}")))?;
            d_q0[(i, j)] += ct.tyre_stiffness;
        }
    }
    let pick_rows = |m: &DMatrix<f64>| DMatrix::from_fn(n, m.ncols(), |i, j| m[(keep[i], j)]);
    let pick_cols = |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), n, |i, j| m[(i, keep[j])]);
    let a_full = &plant.plant.a;
    Ok(RoadInputPlant {
        a: DMatrix::from_fn(n, n, |i, j| a_full[(keep[i], keep[j])]),
        b2: pick_rows(&plant.plant.b2),
        b_q0: &g * &v.bp,
        b_qd0: &g * &v.bv,
        c2: pick_cols(&plant.plant.c2),
        d22: plant.plant.d22.clone(),
        e_q0: &e * &v.bp,
        e_qd0: &e * &v.bv,
        cp: pick_cols(&plant.cp),
        dp: plant.dp.clone(),
        d_q0,
        d_qd0: &h * &v.bv,
        state_names: keep.iter().map(|&i| plant.state_names[i].clone()).collect(),
        contact_names: v.contacts.iter().map(|c| c.name.clone()).collect(),
        plant_states: keep,
        physical: plant.physical.clone(),
    })
}
