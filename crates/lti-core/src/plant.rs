//! The partitioned generalized plant of eq. (14), its static-feedback closed loop (eq. 16),
//! the closed loop with a dynamic controller, and the plant transformations the H2 synthesis
//! of [`crate::synthesis`] and a structured design of a dynamic controller use.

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
        let p = Self {
            a,
            b1,
            b2,
            c1,
            d11,
            d12,
            c2,
            d21,
            d22,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks what [`GeneralizedPlant::new`] checks: every block's shape against `A`, `B1`,
    /// `B2`, `C1` and `C2`, and that every entry is finite. The fields are public, so a plant
    /// edited in place can be checked again before use; the synthesis functions call this.
    pub fn validate(&self) -> Result<()> {
        let n = check::square("A", &self.a)?;
        let (nw, nu, nz, ny) = (
            self.b1.ncols(),
            self.b2.ncols(),
            self.c1.nrows(),
            self.c2.nrows(),
        );
        check::shape("B1", &self.b1, n, nw)?;
        check::shape("B2", &self.b2, n, nu)?;
        check::shape("C1", &self.c1, nz, n)?;
        check::shape("D11", &self.d11, nz, nw)?;
        check::shape("D12", &self.d12, nz, nu)?;
        check::shape("C2", &self.c2, ny, n)?;
        check::shape("D21", &self.d21, ny, nw)?;
        check::shape("D22", &self.d22, ny, nu)?;
        for (name, m) in [
            ("A", &self.a),
            ("B1", &self.b1),
            ("B2", &self.b2),
            ("C1", &self.c1),
            ("D11", &self.d11),
            ("D12", &self.d12),
            ("C2", &self.c2),
            ("D21", &self.d21),
            ("D22", &self.d22),
        ] {
            check::finite(name, m)?;
        }
        Ok(())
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

    /// Closes the loop `u = K(s) y` with a dynamic controller
    /// `K = (Ak, Bk, Ck, Dk)`: `ẋk = Ak xk + Bk y`, `u = Ck xk + Dk y` (positive feedback, as in
    /// [`GeneralizedPlant::close_static`]), and returns the closed loop from `w` to `z` with
    /// states `[x; xk]`.
    ///
    /// The loop equation `u = Ck xk + Dk (C2 x + D21 w + D22 u)` is solved through
    /// `Φ = (I − Dk D22)⁻¹ Dk` ([`GeneralizedPlant::effective_gain`]) and
    /// `Ψ = (I − Dk D22)⁻¹ Ck`, so `u = Φ (C2 x + D21 w) + Ψ xk`,
    /// `y = C2 x + D21 w + D22 u`, and
    ///
    /// ```text
    /// A_cl = [A + B2 Φ C2,  B2 Ψ;  Bk (C2 + D22 Φ C2),  Ak + Bk D22 Ψ]
    /// B_cl = [B1 + B2 Φ D21;  Bk (D21 + D22 Φ D21)]
    /// C_cl = [C1 + D12 Φ C2,  D12 Ψ]
    /// D_cl = D11 + D12 Φ D21
    /// ```
    ///
    /// (Zhou, Doyle & Glover, "Robust and Optimal Control", 1996, ch. 10, the linear
    /// fractional transformation `F_l(G, K)`). A controller with no states is the static gain
    /// `Dk`, and the result is then [`GeneralizedPlant::close_static`]`(Dk)`, operation for
    /// operation.
    ///
    /// Errors: the plant's own checks ([`GeneralizedPlant::validate`]);
    /// [`crate::LtiError::DimensionMismatch`] when `K` does not have `n_measurements` inputs
    /// and `n_controls` outputs; [`crate::LtiError::InvalidArgument`] when the loop is ill
    /// posed (`I − Dk D22` singular).
    pub fn close_dynamic(&self, k: &StateSpace) -> Result<StateSpace> {
        self.validate()?;
        let (n, nu, ny) = (self.n_states(), self.n_controls(), self.n_measurements());
        let nk = k.n_states();
        if k.n_inputs() != ny || k.n_outputs() != nu {
            return Err(crate::LtiError::DimensionMismatch {
                what: "K: (inputs, outputs) of the controller = (n_measurements, n_controls)",
                expected: format!("({ny}, {nu})"),
                got: format!("({}, {})", k.n_inputs(), k.n_outputs()),
            });
        }
        let phi = self.effective_gain(k.d())?;
        let psi = if self.d22_is_zero() || nk == 0 {
            k.c().clone()
        } else {
            let m = DMatrix::<f64>::identity(nu, nu) - k.d() * &self.d22;
            m.lu()
                .solve(k.c())
                .filter(|x| check::all_finite(x.as_slice()))
                .ok_or_else(|| crate::LtiError::InvalidArgument {
                    what: "K",
                    reason: "the loop u = Ck xk + Dk (C2 x + D21 w + D22 u) is ill posed: \
                             I - Dk D22 is singular"
                        .into(),
                })?
        };
        let b2f = &self.b2 * &phi;
        let d12f = &self.d12 * &phi;
        // Closed-loop measurement y = yx x + yk xk + yw w.
        let (yx, yk, yw) = if self.d22_is_zero() {
            (self.c2.clone(), DMatrix::zeros(ny, nk), self.d21.clone())
        } else {
            let d22phi = &self.d22 * &phi;
            (
                &self.c2 + &d22phi * &self.c2,
                &self.d22 * &psi,
                &self.d21 + &d22phi * &self.d21,
            )
        };
        let mut a = DMatrix::zeros(n + nk, n + nk);
        a.view_mut((0, 0), (n, n))
            .copy_from(&(&self.a + &b2f * &self.c2));
        a.view_mut((0, n), (n, nk)).copy_from(&(&self.b2 * &psi));
        a.view_mut((n, 0), (nk, n)).copy_from(&(k.b() * &yx));
        a.view_mut((n, n), (nk, nk))
            .copy_from(&(k.a() + k.b() * &yk));
        let mut b = DMatrix::zeros(n + nk, self.n_disturbances());
        b.rows_mut(0, n).copy_from(&(&self.b1 + &b2f * &self.d21));
        b.rows_mut(n, nk).copy_from(&(k.b() * &yw));
        let mut c = DMatrix::zeros(self.n_costs(), n + nk);
        c.columns_mut(0, n)
            .copy_from(&(&self.c1 + &d12f * &self.c2));
        c.columns_mut(n, nk).copy_from(&(&self.d12 * &psi));
        StateSpace::new(a, b, c, &self.d11 + &d12f * &self.d21)
    }

    /// Appends one measurement-noise disturbance per measurement:
    /// `B1 → [B1 0]`, `D11 → [D11 0]`, `D21 → [D21 diag(θ)]` (`θ = intensities`), so
    /// measurement `i` carries `θᵢ vᵢ` with `vᵢ` a unit-intensity white noise (spectral
    /// density `θᵢ²`). With every `θᵢ > 0` the augmented `D21` has full row rank, the
    /// condition the output-feedback H2 synthesis ([`crate::synthesis::h2_output_feedback`])
    /// needs; `θᵢ = 0` leaves measurement `i` noise free.
    ///
    /// Errors: the plant's own checks; [`crate::LtiError::DimensionMismatch`] when the length
    /// is not `n_measurements`; [`crate::LtiError::InvalidArgument`] naming the index of an
    /// entry that is negative or not finite.
    pub fn with_measurement_noise(&self, intensities: &[f64]) -> Result<GeneralizedPlant> {
        self.validate()?;
        let (n, nw, nz, ny) = (
            self.n_states(),
            self.n_disturbances(),
            self.n_costs(),
            self.n_measurements(),
        );
        if intensities.len() != ny {
            return Err(crate::LtiError::DimensionMismatch {
                what: "measurement-noise intensities (one per measurement)",
                expected: ny.to_string(),
                got: intensities.len().to_string(),
            });
        }
        if let Some((i, &t)) = intensities
            .iter()
            .enumerate()
            .find(|(_, t)| !t.is_finite() || **t < 0.0)
        {
            return Err(crate::LtiError::InvalidArgument {
                what: "intensities",
                reason: format!(
                    "entry {i} (measurement {i}) is {t}; a noise intensity must be finite and \
                     >= 0"
                ),
            });
        }
        let mut b1 = DMatrix::zeros(n, nw + ny);
        b1.columns_mut(0, nw).copy_from(&self.b1);
        let mut d11 = DMatrix::zeros(nz, nw + ny);
        d11.columns_mut(0, nw).copy_from(&self.d11);
        let mut d21 = DMatrix::zeros(ny, nw + ny);
        d21.columns_mut(0, nw).copy_from(&self.d21);
        for (i, &t) in intensities.iter().enumerate() {
            d21[(i, nw + i)] = t;
        }
        Ok(GeneralizedPlant {
            b1,
            d11,
            d21,
            ..self.clone()
        })
    }

    /// Appends one white force-noise disturbance per control, of intensity `intensity`, that
    /// drives the plant as the control does but is not part of the cost's direct feedthrough:
    /// `B1 → [B1  σ B2]`, `D21 → [D21  σ D22]`, `D11 → [D11  0]` (`σ = intensity`). It excites
    /// every mode the controls reach, which the filter Riccati equation of the output-feedback
    /// synthesis needs on the imaginary axis (e.g. a body that floats in the open loop).
    ///
    /// Errors: the plant's own checks; [`crate::LtiError::InvalidArgument`] when `intensity`
    /// is negative or not finite.
    pub fn with_actuator_noise(&self, intensity: f64) -> Result<GeneralizedPlant> {
        self.validate()?;
        if !intensity.is_finite() || intensity < 0.0 {
            return Err(crate::LtiError::InvalidArgument {
                what: "intensity",
                reason: format!(
                    "is {intensity}; an actuator-noise intensity must be finite and >= 0"
                ),
            });
        }
        let (nw, nu) = (self.n_disturbances(), self.n_controls());
        let mut b1 = self.b1.clone().resize_horizontally(nw + nu, 0.0);
        b1.columns_mut(nw, nu).copy_from(&(&self.b2 * intensity));
        let d11 = self.d11.clone().resize_horizontally(nw + nu, 0.0);
        let mut d21 = self.d21.clone().resize_horizontally(nw + nu, 0.0);
        d21.columns_mut(nw, nu).copy_from(&(&self.d22 * intensity));
        Ok(GeneralizedPlant {
            b1,
            d11,
            d21,
            ..self.clone()
        })
    }

    /// The plant on which a dynamic controller of order `nk` is a static gain (the standard
    /// augmentation, e.g. Zhou, Doyle & Glover 1996, ch. 10; Zuo & Nayfeh 2003 use it for
    /// dynamic structured controllers): states `[x; xk]`, controls `[u; v]` with `ẋk = v`,
    /// measurements `[y; xk]`,
    ///
    /// ```text
    /// A' = [A 0; 0 0]      B1' = [B1; 0]    B2' = [B2 0; 0 I]
    /// C1' = [C1 0]         D11' = D11       D12' = [D12 0]
    /// C2' = [C2 0; 0 I]    D21' = [D21; 0]  D22' = [D22 0; 0 0]
    /// ```
    ///
    /// The static gain [`GeneralizedPlant::dynamic_as_static_gain`]`(K)` on this plant gives
    /// the same closed loop as [`GeneralizedPlant::close_dynamic`]`(K)` on `self`. `nk = 0`
    /// returns a copy. Each block is extended from its own shape, so this never panics (an
    /// inconsistent plant stays inconsistent and fails its next check).
    pub fn with_controller_states(&self, nk: usize) -> GeneralizedPlant {
        GeneralizedPlant {
            a: block_diag(&self.a, &DMatrix::zeros(nk, nk)),
            b1: below(&self.b1, nk),
            b2: block_diag(&self.b2, &DMatrix::identity(nk, nk)),
            c1: beside(&self.c1, nk),
            d11: self.d11.clone(),
            d12: beside(&self.d12, nk),
            c2: block_diag(&self.c2, &DMatrix::identity(nk, nk)),
            d21: below(&self.d21, nk),
            d22: block_diag(&self.d22, &DMatrix::zeros(nk, nk)),
        }
    }

    /// The static gain `[Dk Ck; Bk Ak]` (`(nu + nk) x (ny + nk)`) that the controller
    /// `K = (Ak, Bk, Ck, Dk)` is on [`GeneralizedPlant::with_controller_states`]`(nk)`:
    /// `[u; ẋk] = [Dk Ck; Bk Ak] [y; xk]`.
    pub fn dynamic_as_static_gain(k: &StateSpace) -> DMatrix<f64> {
        let (nk, ny, nu) = (k.n_states(), k.n_inputs(), k.n_outputs());
        let mut g = DMatrix::zeros(nu + nk, ny + nk);
        g.view_mut((0, 0), (nu, ny)).copy_from(k.d());
        g.view_mut((0, ny), (nu, nk)).copy_from(k.c());
        g.view_mut((nu, 0), (nk, ny)).copy_from(k.b());
        g.view_mut((nu, ny), (nk, nk)).copy_from(k.a());
        g
    }

    /// The same plant with the whole state measured: `C2 = I`, `D21 = 0`, `D22 = 0`. A
    /// full-state gain `u = F x` ([`crate::synthesis::h2_state_feedback`]) is then a static
    /// output feedback, evaluated with [`GeneralizedPlant::close_static`].
    pub fn with_full_state_measurement(&self) -> GeneralizedPlant {
        let n = self.a.nrows();
        GeneralizedPlant {
            c2: DMatrix::identity(n, n),
            d21: DMatrix::zeros(n, self.b1.ncols()),
            d22: DMatrix::zeros(n, self.b2.ncols()),
            ..self.clone()
        }
    }
}

/// `[M 0; 0 N]`.
fn block_diag(m: &DMatrix<f64>, n: &DMatrix<f64>) -> DMatrix<f64> {
    let (r1, c1) = m.shape();
    let (r2, c2) = n.shape();
    let mut out = DMatrix::zeros(r1 + r2, c1 + c2);
    out.view_mut((0, 0), (r1, c1)).copy_from(m);
    out.view_mut((r1, c1), (r2, c2)).copy_from(n);
    out
}

/// `[M; 0]` with `rows` zero rows appended.
fn below(m: &DMatrix<f64>, rows: usize) -> DMatrix<f64> {
    block_diag(m, &DMatrix::zeros(rows, 0))
}

/// `[M 0]` with `cols` zero columns appended.
fn beside(m: &DMatrix<f64>, cols: usize) -> DMatrix<f64> {
    block_diag(m, &DMatrix::zeros(0, cols))
}
