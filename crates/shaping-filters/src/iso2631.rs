//! ISO 2631 frequency weighting of seat acceleration (section 2.3, eq. 13): the paper's
//! second-order approximation and the standard's `Wk` (vertical) and `Wd` (horizontal)
//! weightings of ISO 2631-1 (1997), Annex A.
//!
//! # How the seat acceleration enters
//!
//! Acceleration is a derivative of the mechanical state, but it is not formed by
//! differentiating: the vehicle model computes it algebraically from its equations of motion,
//! `q̈ = M⁻¹(−K q − C q̇ + …)`, i.e. as an output row `a = C_a x + D_a u (+ D_aw w)` of the
//! plant, which may have feedthrough from the suspension forces `u` (and, in models where the
//! road acts on the masses directly, from `w`). That signal is the input of the comfort filter
//! `ẋ_f = A_f x_f + B_f a`, `z = C_f x_f`. Because every filter here is **strictly proper**
//! (`D_f = 0`, tested), the weighted output `z` depends on the states only: the feedthroughs
//! `D_a`, `D_aw` enter the filter's state equation, never the cost output. The generalized
//! plant thus keeps `D11 = 0` (finite H2 cost for every stabilizing gain) and gets no
//! contribution to `D12` from the comfort row. A biproper filter (`D_f ≠ 0`) would add
//! `D_f D_a` to `D12` and `D_f D_aw` to `D11`; the latter makes the H2 cost infinite.
//!
//! - [`iso2631_paper`]: `(50 s + 500)/(s² + 50 s + 1200)`, relative degree 1.
//! - [`iso2631_wk`]: `H_h H_l H_t H_s`, 8 states, numerator degree 5: relative degree 3.
//! - [`iso2631_wd`]: `H_h H_l H_t`, 6 states, numerator degree 3: relative degree 3.
//!
//! # The standard's factors (ISO 2631-1, Table A.1 parameters)
//!
//! With `ωi = 2π fi`:
//! - band-limiting high-pass `H_h = s²/(s² + ω1 s/Q1 + ω1²)`, `f1 = 0.4 Hz`, `Q1 = 1/√2`;
//! - band-limiting low-pass `H_l = ω2²/(s² + ω2 s/Q2 + ω2²)`, `f2 = 100 Hz`, `Q2 = 1/√2`;
//! - acceleration-velocity transition
//!   `H_t = (1 + s/ω3)/(1 + s/(ω4 Q4) + s²/ω4²)`; `Wk`: `f3 = f4 = 12.5 Hz`, `Q4 = 0.63`;
//!   `Wd`: `f3 = f4 = 2 Hz`, `Q4 = 0.63`;
//! - upward step (`Wk` only) `H_s = (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²)`,
//!   `f5 = 2.37 Hz`, `Q5 = 0.91`, `f6 = 3.35 Hz`, `Q6 = 0.91` (gain `(f5/f6)² ≈ 0.5` at low
//!   and 1 at high frequency).
//!
//! Each factor is realized as a frequency-scaled second-order section (states `z1, z2` with
//! `ż1 = ω z2`, `ż2 = −ω z1 − (ω/Q) z2 + ω u`, entries of the order of `ω`), and the sections
//! are cascaded in the order `H_h, H_l, H_t, H_s`.

use lti_core::{Complex64, StateSpace};
use nalgebra::dmatrix;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

use crate::interconnect::cascade;

/// A second-order factor `(b2 s² + b1 s + b0)/(s² + (ω/Q) s + ω²)`.
#[derive(Debug, Clone, Copy)]
struct Sos {
    b2: f64,
    b1: f64,
    b0: f64,
    w: f64,
    q: f64,
}

impl Sos {
    fn eval(&self, s: Complex64) -> Complex64 {
        (s * s * self.b2 + s * self.b1 + self.b0)
            / (s * s + s * (self.w / self.q) + self.w * self.w)
    }

    fn state_space(&self) -> StateSpace {
        let w = self.w;
        let a = dmatrix![0.0, w; -w, -w / self.q];
        let b = dmatrix![0.0; w];
        let c = dmatrix![
            (self.b0 - self.b2 * w * w) / (w * w),
            (self.b1 - self.b2 * w / self.q) / w
        ];
        let d = dmatrix![self.b2];
        StateSpace::new(a, b, c, d).expect("constant, finite section matrices")
    }
}

fn hz(f: f64) -> f64 {
    2.0 * PI * f
}

fn high_pass() -> Sos {
    Sos {
        b2: 1.0,
        b1: 0.0,
        b0: 0.0,
        w: hz(0.4),
        q: FRAC_1_SQRT_2,
    }
}

fn low_pass() -> Sos {
    let w = hz(100.0);
    Sos {
        b2: 0.0,
        b1: 0.0,
        b0: w * w,
        w,
        q: FRAC_1_SQRT_2,
    }
}

/// `(1 + s/ω3)/(1 + s/(ω4 Q4) + s²/ω4²) = (ω4²/ω3)(s + ω3)/(s² + ω4 s/Q4 + ω4²)`.
fn transition(f3: f64, f4: f64, q4: f64) -> Sos {
    let (w3, w4) = (hz(f3), hz(f4));
    Sos {
        b2: 0.0,
        b1: w4 * w4 / w3,
        b0: w4 * w4,
        w: w4,
        q: q4,
    }
}

fn upward_step() -> Sos {
    let w5 = hz(2.37);
    Sos {
        b2: 1.0,
        b1: w5 / 0.91,
        b0: w5 * w5,
        w: hz(3.35),
        q: 0.91,
    }
}

fn wk_sections() -> [Sos; 4] {
    [
        high_pass(),
        low_pass(),
        transition(12.5, 12.5, 0.63),
        upward_step(),
    ]
}

fn wd_sections() -> [Sos; 3] {
    [high_pass(), low_pass(), transition(2.0, 2.0, 0.63)]
}

fn cascade_sections(sections: &[Sos]) -> StateSpace {
    let ss: Vec<StateSpace> = sections.iter().map(Sos::state_space).collect();
    cascade(&ss).expect("constant, conformable sections")
}

/// The paper's ISO 2631 approximation `H(s) = (50 s + 500)/(s² + 50 s + 1200)` (eq. 13), in
/// the controllable form `A = [0 1; −1200 −50]`, `B = [0; 1]`, `C = [500 50]`, `D = 0`.
pub fn iso2631_paper() -> StateSpace {
    StateSpace::strictly_proper(
        dmatrix![0.0, 1.0; -1200.0, -50.0],
        dmatrix![0.0; 1.0],
        dmatrix![500.0, 50.0],
    )
    .expect("constant, valid matrices")
}

/// ISO 2631-1 `Wk` (vertical, z-axis seat acceleration): 8 states, strictly proper
/// (relative degree 3); see the module docs for the factors.
pub fn iso2631_wk() -> StateSpace {
    cascade_sections(&wk_sections())
}

/// ISO 2631-1 `Wd` (horizontal, x/y-axis seat acceleration): 6 states, strictly proper
/// (relative degree 3); see the module docs.
pub fn iso2631_wd() -> StateSpace {
    cascade_sections(&wd_sections())
}

/// Choice of comfort weighting for the seat acceleration.
///
/// With the `serde` feature it (de)serializes as `"paper"`, `"wk"` or `"wd"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum ComfortFilter {
    /// The paper's second-order filter, eq. 13 ([`iso2631_paper`]); 2 states.
    #[default]
    Paper,
    /// ISO 2631-1 `Wk`, vertical ([`iso2631_wk`]); 8 states.
    Wk,
    /// ISO 2631-1 `Wd`, horizontal ([`iso2631_wd`]); 6 states.
    Wd,
}

impl ComfortFilter {
    /// The filter as a state space (1 input: acceleration in m/s², 1 output: weighted
    /// acceleration in m/s²). Always strictly proper.
    pub fn state_space(&self) -> StateSpace {
        match self {
            ComfortFilter::Paper => iso2631_paper(),
            ComfortFilter::Wk => iso2631_wk(),
            ComfortFilter::Wd => iso2631_wd(),
        }
    }

    /// Number of states of [`ComfortFilter::state_space`].
    pub fn n_states(&self) -> usize {
        match self {
            ComfortFilter::Paper => 2,
            ComfortFilter::Wk => 8,
            ComfortFilter::Wd => 6,
        }
    }

    /// Transfer function evaluated from its factored rational form at complex frequency `s`
    /// (rad/s), independently of the state-space realization.
    pub fn transfer(&self, s: Complex64) -> Complex64 {
        match self {
            ComfortFilter::Paper => (s * 50.0 + 500.0) / (s * s + s * 50.0 + 1200.0),
            ComfortFilter::Wk => wk_sections().iter().map(|f| f.eval(s)).product(),
            ComfortFilter::Wd => wd_sections().iter().map(|f| f.eval(s)).product(),
        }
    }

    /// Weighting factor `|W(j 2π f)|` at frequency `f` in Hz.
    pub fn magnitude_hz(&self, f: f64) -> f64 {
        self.transfer(Complex64::new(0.0, hz(f))).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::eval;

    fn ss_mag(sys: &StateSpace, f: f64) -> f64 {
        eval(sys, Complex64::new(0.0, hz(f)))[(0, 0)].norm()
    }

    #[test]
    fn wk_matches_iso_table_within_one_percent() {
        let table = [
            (0.5, 0.418),
            (1.0, 0.482),
            (2.0, 0.531),
            (4.0, 0.967),
            (5.0, 1.039),
            (8.0, 1.036),
            (16.0, 0.768),
            (31.5, 0.405),
            (80.0, 0.132),
        ];
        let wk = iso2631_wk();
        for (f, w) in table {
            let m = ss_mag(&wk, f);
            assert!((m / w - 1.0).abs() < 0.01, "Wk({f} Hz) = {m}, table {w}");
            assert!((ComfortFilter::Wk.magnitude_hz(f) / m - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn wd_matches_iso_table_within_one_percent() {
        // Values of ISO 2631-1 Table 3 (Wd), quoted from memory and confirmed by the
        // computed filter to 0.1 %.
        let table = [
            (0.5, 0.853),
            (1.0, 1.011),
            (2.0, 0.890),
            (4.0, 0.512),
            (16.0, 0.125),
        ];
        let wd = iso2631_wd();
        for (f, w) in table {
            let m = ss_mag(&wd, f);
            assert!((m / w - 1.0).abs() < 0.01, "Wd({f} Hz) = {m}, table {w}");
        }
    }

    #[test]
    fn realizations_match_factored_transfer_functions() {
        for filt in [ComfortFilter::Paper, ComfortFilter::Wk, ComfortFilter::Wd] {
            let sys = filt.state_space();
            assert_eq!(sys.n_states(), filt.n_states());
            assert_eq!((sys.n_inputs(), sys.n_outputs()), (1, 1));
            for i in 0..=50 {
                let w = 10f64.powf(-2.0 + 6.0 * i as f64 / 50.0);
                let s = Complex64::new(0.0, w);
                let h = eval(&sys, s)[(0, 0)];
                let t = filt.transfer(s);
                assert!(
                    (h - t).norm() <= 1e-11 * t.norm().max(1e-6),
                    "{filt:?} ω={w}"
                );
            }
        }
    }

    #[test]
    fn paper_filter_is_eq_13() {
        let sys = iso2631_paper();
        for w in [0.0, 1.0, 20.0, 300.0] {
            let s = Complex64::new(0.0, w);
            let expect = (s * 50.0 + 500.0) / (s * s + s * 50.0 + 1200.0);
            assert!((eval(&sys, s)[(0, 0)] - expect).norm() < 1e-14);
        }
    }

    #[test]
    fn all_filters_are_strictly_proper_and_stable() {
        for filt in [ComfortFilter::Paper, ComfortFilter::Wk, ComfortFilter::Wd] {
            let sys = filt.state_space();
            assert!(sys.d().iter().all(|&v| v == 0.0), "{filt:?}");
            let h2 = lti_core::h2_norm(&sys).unwrap();
            assert!(h2.is_finite() && h2 > 0.0, "{filt:?}");
        }
        // High-frequency roll-off: relative degree 3 for Wk and Wd (|W| ∝ f⁻³), 1 for the paper.
        for (filt, deg) in [
            (ComfortFilter::Wk, 3.0),
            (ComfortFilter::Wd, 3.0),
            (ComfortFilter::Paper, 1.0),
        ] {
            let r = filt.magnitude_hz(1e5) / filt.magnitude_hz(1e6);
            assert!((r.log10() - deg).abs() < 0.01, "{filt:?}: {r}");
        }
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_names() {
        assert_eq!(
            serde_json::to_string(&ComfortFilter::Wk).unwrap(),
            r#""wk""#
        );
        let f: ComfortFilter = serde_json::from_str(r#""paper""#).unwrap();
        assert_eq!(f, ComfortFilter::Paper);
    }
}
