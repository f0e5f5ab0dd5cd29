//! The partitioned generalized plant of eq. (14) and its static-feedback closed loop (eq. 16).

use crate::check;
use crate::error::Result;
use crate::statespace::StateSpace;
use nalgebra::DMatrix;

/// A generalized plant
///
/// ```text
/// ẋ = A x  + B1 w  + B2 u
/// z = C1 x + D11 w + D12 u
/// y = C2 x + D21 w + D22 u
/// ```
///
/// with disturbance `w` (size `nw`), control `u` (size `nu`), cost output `z` (size `nz`) and
/// measurement `y` (size `ny`). Fields are public for reading; build with
/// [`GeneralizedPlant::new`], which checks every dimension and finiteness.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedPlant {
    /// `n x n`.
    pub a: DMatrix<f64>,
    /// `n x nw`.
    pub b1: DMatrix<f64>,
    /// `n x nu`.
    pub b2: DMatrix<f64>,
    /// `nz x n`.
    pub c1: DMatrix<f64>,
    /// `nz x nw`.
    pub d11: DMatrix<f64>,
    /// `nz x nu`.
    pub d12: DMatrix<f64>,
    /// `ny x n`.
    pub c2: DMatrix<f64>,
    /// `ny x nw`.
    pub d21: DMatrix<f64>,
    /// `ny x nu`.
    pub d22: DMatrix<f64>,
}

impl GeneralizedPlant {
    /// Builds and validates a plant with all nine blocks.
    pub fn new(
        a: DMatrix<f64>,
        b1: DMatrix<f64>,
        b2: DMatrix<f64>,
        c1: DMatrix<f64>,
        d11: DMatrix<f64>,
        d12: DMatrix<f64>,
        c2: DMatrix<f64>,
        d21: DMatrix<f64>,
        d22: DMatrix<f64>,
    ) -> Result<Self> {
        let n = check::square("A", &a)?;
        let (nw, nu, nz, ny) = (b1.ncols(), b2.ncols(), c1.nrows(), c2.nrows());
        check::shape("B1", &b1, n, nw)?;
        check::shape("B2", &b2, n, nu)?;
        check::shape("C1", &c1, nz, n)?;
        check::shape("D11", &d11, nz, nw)?;
        check::shape("D12", &d12, nz, nu)?;
        check::shape("C2", &c2, ny, n)?;
        check::shape("D21", &d21, ny, nw)?;
        check::shape("D22", &d22, ny, nu)?;
        for (name, m) in [
            ("A", &a),
            ("B1", &b1),
            ("B2", &b2),
            ("C1", &c1),
            ("D11", &d11),
            ("D12", &d12),
            ("C2", &c2),
            ("D21", &d21),
            ("D22", &d22),
        ] {
            check::finite(name, m)?;
        }
        Ok(Self {
            a,
            b1,
            b2,
            c1,
            d11,
            d12,
            c2,
            d21,
            d22,
        })
    }

    /// The plant of eq. (14): `D11 = 0`, `D21 = 0`, `D22 = 0`.
    pub fn from_eq14(
        a: DMatrix<f64>,
        b1: DMatrix<f64>,
        b2: DMatrix<f64>,
        c1: DMatrix<f64>,
        d12: DMatrix<f64>,
        c2: DMatrix<f64>,
    ) -> Result<Self> {
        let (nw, nu, nz, ny) = (b1.ncols(), b2.ncols(), c1.nrows(), c2.nrows());
        Self::new(
            a,
            b1,
            b2,
            c1,
            DMatrix::zeros(nz, nw),
            d12,
            c2,
            DMatrix::zeros(ny, nw),
            DMatrix::zeros(ny, nu),
        )
    }

    /// Splits a state-space system with inputs `[w; u]` (`nw + nu`) and outputs `[z; y]`
    /// (`nz + ny`) into the nine blocks of a generalized plant.
    ///
    /// Errors with [`crate::LtiError::DimensionMismatch`] when `nw + nu` is not the number of
    /// inputs of `sys` or `nz + ny` not its number of outputs.
    pub fn from_state_space_partition(
        sys: &StateSpace,
        nw: usize,
        nu: usize,
        nz: usize,
        ny: usize,
    ) -> Result<Self> {
        let (m, p) = (sys.n_inputs(), sys.n_outputs());
        if nw + nu != m {
            return Err(crate::LtiError::DimensionMismatch {
                what: "GeneralizedPlant partition: inputs nw + nu of sys",
                expected: format!("{nw} + {nu} = {}", nw + nu),
                got: m.to_string(),
            });
        }
        if nz + ny != p {
            return Err(crate::LtiError::DimensionMismatch {
                what: "GeneralizedPlant partition: outputs nz + ny of sys",
                expected: format!("{nz} + {ny} = {}", nz + ny),
                got: p.to_string(),
            });
        }
        let (b, c, d) = (sys.b(), sys.c(), sys.d());
        Ok(Self {
            a: sys.a().clone(),
            b1: b.columns(0, nw).into_owned(),
            b2: b.columns(nw, nu).into_owned(),
            c1: c.rows(0, nz).into_owned(),
            d11: d.view((0, 0), (nz, nw)).into_owned(),
            d12: d.view((0, nw), (nz, nu)).into_owned(),
            c2: c.rows(nz, ny).into_owned(),
            d21: d.view((nz, 0), (ny, nw)).into_owned(),
            d22: d.view((nz, nw), (ny, nu)).into_owned(),
        })
    }

    /// The whole plant as one state-space system with inputs `[w; u]` and outputs `[z; y]`
    /// (the inverse of [`GeneralizedPlant::from_state_space_partition`]).
    pub fn to_state_space(&self) -> Result<StateSpace> {
        let (n, nw, nu, nz, ny) = (
            self.n_states(),
            self.n_disturbances(),
            self.n_controls(),
            self.n_costs(),
            self.n_measurements(),
        );
        let mut b = DMatrix::zeros(n, nw + nu);
        b.columns_mut(0, nw).copy_from(&self.b1);
        b.columns_mut(nw, nu).copy_from(&self.b2);
        let mut c = DMatrix::zeros(nz + ny, n);
        c.rows_mut(0, nz).copy_from(&self.c1);
        c.rows_mut(nz, ny).copy_from(&self.c2);
        let mut d = DMatrix::zeros(nz + ny, nw + nu);
        d.view_mut((0, 0), (nz, nw)).copy_from(&self.d11);
        d.view_mut((0, nw), (nz, nu)).copy_from(&self.d12);
        d.view_mut((nz, 0), (ny, nw)).copy_from(&self.d21);
        d.view_mut((nz, nw), (ny, nu)).copy_from(&self.d22);
        StateSpace::new(self.a.clone(), b, c, d)
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of disturbance inputs `w`.
    pub fn n_disturbances(&self) -> usize {
        self.b1.ncols()
    }
    /// Number of control inputs `u`.
    pub fn n_controls(&self) -> usize {
        self.b2.ncols()
    }
    /// Number of cost outputs `z`.
    pub fn n_costs(&self) -> usize {
        self.c1.nrows()
    }
    /// Number of measurements `y`.
    pub fn n_measurements(&self) -> usize {
        self.c2.nrows()
    }

    /// `true` when `D22` is zero (the loop `u = F y` needs no algebraic solve).
    pub fn d22_is_zero(&self) -> bool {
        self.d22.iter().all(|&v| v == 0.0)
    }

    /// The gain the loop `u = F y` applies to `C2 x + D21 w`: `F` itself when `D22 = 0`, else
    /// `Φ = (I − F D22)⁻¹ F` (solving `u = F (C2 x + D21 w + D22 u)` for `u`). Errors when
    /// `F` has the wrong shape or is not finite, and when the loop is ill posed (`I − F D22`
    /// singular or so badly conditioned that `Φ` is not finite).
    pub fn effective_gain(&self, f: &DMatrix<f64>) -> Result<DMatrix<f64>> {
        check::shape("F", f, self.n_controls(), self.n_measurements())?;
        check::finite("F", f)?;
        if self.d22_is_zero() {
            return Ok(f.clone());
        }
        let nu = self.n_controls();
        let m = DMatrix::<f64>::identity(nu, nu) - f * &self.d22;
        m.lu()
            .solve(f)
            .filter(|phi| phi.iter().all(|v| v.is_finite()))
            .ok_or_else(|| crate::LtiError::InvalidArgument {
                what: "F",
                reason: "the loop u = F (C2 x + D21 w + D22 u) is ill posed: I - F D22 is singular"
                    .into(),
            })
    }

    /// Closes the loop `u = F y` (eq. 16):
    /// `(A + B2 F C2, B1 + B2 F D21, C1 + D12 F C2, D11 + D12 F D21)`.
    ///
    /// With `D22 ≠ 0` the loop is well posed when `I − F D22` is invertible; `F` is then replaced
    /// by `(I − F D22)⁻¹ F` ([`GeneralizedPlant::effective_gain`]), and an error is returned when
    /// it is singular.
    pub fn close_static(&self, f: &DMatrix<f64>) -> Result<StateSpace> {
        let fe = self.effective_gain(f)?;
        let b2f = &self.b2 * &fe;
        let d12f = &self.d12 * &fe;
        StateSpace::new(
            &self.a + &b2f * &self.c2,
            &self.b1 + &b2f * &self.d21,
            &self.c1 + &d12f * &self.c2,
            &self.d11 + &d12f * &self.d21,
        )
    }
}
