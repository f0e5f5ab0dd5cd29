//! Road roughness (eqs. 9-12 of the paper): ISO road classes, the displacement PSD with a
//! spatial cutoff, and its first-order shaping filter driven by unit white noise.
//!
//! # Convention
//!
//! - `w(t)` is unit-intensity white noise, `E[w(t) w(t−τ)] = δ(τ)`.
//! - The temporal PSD `S(ω) = 2π Gr V / (ω0² + ω²)` (eq. 11, `ω` in rad/s, `ω0 = 2π V Ω0`) is
//!   the **two-sided density in ω normalized with 1/2π**: it is the Fourier transform of the
//!   autocorrelation, `S(ω) = ∫ R(τ) e^{−jωτ} dτ`, and `σ² = (1/2π) ∫_{−∞}^{∞} S(ω) dω`. With
//!   this convention the output of `G(s)` driven by `w` has `S(ω) = |G(jω)|²`, and the squared
//!   H2 norm of `G` is the displacement variance.
//! - The spatial PSD `S(Ω) = Gr / (Ω0² + Ω²)` (eq. 9 with the cutoff; `Ω` in cycle/m, `Gr` in
//!   m²/(cycle/m)) is obtained from `S(ω)` by the paper's change of variable
//!   `S(ω) dω = S(Ω) dΩ`, `ω = 2π V Ω`. It is therefore normalized like `S(ω)`:
//!   `σ² = (1/2π) ∫_{−∞}^{∞} S(Ω) dΩ`.
//!
//! **Caution when importing a measured PSD.** Read as a *one-sided* density in cycle/m
//! (`σ² = ∫_0^∞ S(Ω) dΩ`, the ISO 8608 reading), `Gr/(Ω0² + Ω²)` would have variance
//! `π Gr / (2 Ω0)`, π times the variance of the paper's filter. The paper's numbers (and this
//! crate) use the convention above; a genuinely one-sided spatial PSD `Gd/(Ω0² + Ω²)` is
//! reproduced by this filter with `Gr = π Gd`.
//!
//! # Variance (derivation)
//!
//! `(1/2π) ∫_{−∞}^{∞} 2π Gr V / (ω0² + ω²) dω = Gr V · π/ω0 = π Gr V / ω0`, and with
//! `ω0 = 2π V Ω0` this is `Gr / (2 Ω0)`, independent of the speed. The shaping filter
//! `G(s) = √(2π Gr V)/(s + ω0)` (eq. 12) has `‖G‖₂² = g²/(2 ω0) = 2π Gr V/(2 · 2π V Ω0)`, the
//! same. For class B (`Gr = 16e-7`, `Ω0 = 0.005`): `σ² = 1.6e-4 m²`, RMS 12.6 mm.

use lti_core::StateSpace;
use nalgebra::dmatrix;
use std::f64::consts::PI;

use crate::error::{positive, FilterError, Result};

/// Road classes of the paper's Table 1 (after ISO 8608), from A (very good) to H.
///
/// Names are parsed in one place, [`RoadClass::from_str`](#impl-FromStr-for-RoadClass): `"B"`
/// or `"b"`; any other name is [`FilterError::UnknownRoadClass`], whose message lists A-H. With
/// the `serde` feature they serialize as lowercase names (`"a"`, …, `"h"`) and deserialize
/// through that parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase", try_from = "String")
)]
pub enum RoadClass {
    /// Very good, `Gr = 4e-7`.
    A,
    /// Good, `Gr = 16e-7` (the paper's road).
    B,
    /// `Gr = 64e-7`.
    C,
    /// `Gr = 256e-7`.
    D,
    /// `Gr = 1024e-7`.
    E,
    /// `Gr = 4096e-7`.
    F,
    /// `Gr = 16384e-7`.
    G,
    /// `Gr = 65536e-7`. The paper's table prints no value for H; this one continues the
    /// factor-4 progression of A-G (as in ISO 8608, where each class is 4 times the previous).
    H,
}

impl RoadClass {
    /// All classes, A to H.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// Roughness coefficient `Gr` in m²/(cycle/m) (Table 1): `4 · 4^k · 1e-7` for the k-th
    /// class (A = 0). H is an extrapolation, see [`RoadClass::H`].
    pub const fn gr(self) -> f64 {
        match self {
            RoadClass::A => 4e-7,
            RoadClass::B => 16e-7,
            RoadClass::C => 64e-7,
            RoadClass::D => 256e-7,
            RoadClass::E => 1024e-7,
            RoadClass::F => 4096e-7,
            RoadClass::G => 16384e-7,
            RoadClass::H => 65536e-7,
        }
    }
}

/// A road's roughness: coefficient `Gr` (from a class or user-given) and spatial cutoff `Ω0`.
///
/// Always valid: `Gr` and `Ω0` finite and `> 0`. `Ω0` outside the paper's range
/// [`Roughness::CUTOFF_RANGE`] is accepted (see [`Roughness::cutoff_in_paper_range`]).
///
/// With the `serde` feature it (de)serializes as `{ class = "b" }` or `{ gr = 1.6e-6 }`, with an
/// optional `cutoff` (default 0.005); exactly one of `class` and `gr` must be given, and the
/// values are validated on deserialization.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "RoughnessRepr", into = "RoughnessRepr")
)]
pub struct Roughness {
    class: Option<RoadClass>,
    gr: f64,
    cutoff: f64,
}

impl Roughness {
    /// The paper's spatial cutoff, 0.005 cycle/m.
    pub const DEFAULT_CUTOFF: f64 = 0.005;
    /// The range of cutoffs the paper calls usual, 0.001-0.02 cycle/m.
    pub const CUTOFF_RANGE: (f64, f64) = (0.001, 0.02);

    /// A road of class `class` with the default cutoff.
    pub fn from_class(class: RoadClass) -> Self {
        Self {
            class: Some(class),
            gr: class.gr(),
            cutoff: Self::DEFAULT_CUTOFF,
        }
    }

    /// A road with a user-given `gr` (m²/(cycle/m)) and `cutoff` Ω0 (cycle/m). Both must be
    /// finite and `> 0`.
    pub fn new(gr: f64, cutoff: f64) -> Result<Self> {
        positive("Gr", gr)?;
        positive("cutoff", cutoff)?;
        Ok(Self {
            class: None,
            gr,
            cutoff,
        })
    }

    /// The same road with another cutoff Ω0 (finite, `> 0`).
    pub fn with_cutoff(self, cutoff: f64) -> Result<Self> {
        positive("cutoff", cutoff)?;
        Ok(Self { cutoff, ..self })
    }

    /// The class this roughness was built from, if any.
    pub fn class(&self) -> Option<RoadClass> {
        self.class
    }
    /// Roughness coefficient `Gr`, m²/(cycle/m).
    pub fn gr(&self) -> f64 {
        self.gr
    }
    /// Spatial cutoff `Ω0`, cycle/m.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }
    /// Whether `Ω0` lies in the paper's range 0.001-0.02 cycle/m.
    pub fn cutoff_in_paper_range(&self) -> bool {
        (Self::CUTOFF_RANGE.0..=Self::CUTOFF_RANGE.1).contains(&self.cutoff)
    }

    /// Spatial PSD `S(Ω) = Gr / (Ω0² + Ω²)`, m²/(cycle/m), `Ω` in cycle/m (eq. 9 with the
    /// cutoff), in the module's convention (`σ² = (1/2π)∫_{−∞}^{∞} S(Ω) dΩ`).
    pub fn spatial_psd(&self, omega_spatial: f64) -> f64 {
        self.gr / (self.cutoff * self.cutoff + omega_spatial * omega_spatial)
    }

    /// Temporal cutoff `ω0 = 2π V Ω0`, rad/s, at speed `V` (m/s, finite and `> 0`).
    pub fn temporal_cutoff(&self, speed: f64) -> Result<f64> {
        positive("speed", speed)?;
        Ok(2.0 * PI * speed * self.cutoff)
    }

    /// Temporal PSD `S(ω) = 2π Gr V / (ω0² + ω²)` (eq. 11), m²/(rad/s), at speed `V` and
    /// angular frequency `ω` (rad/s), two-sided with `σ² = (1/2π)∫_{−∞}^{∞} S(ω) dω`.
    pub fn temporal_psd(&self, speed: f64, omega: f64) -> Result<f64> {
        let w0 = self.temporal_cutoff(speed)?;
        Ok(2.0 * PI * self.gr * speed / (w0 * w0 + omega * omega))
    }

    /// Displacement variance `Gr / (2 Ω0)`, m² (independent of the speed; see module docs).
    pub fn variance(&self) -> f64 {
        self.gr / (2.0 * self.cutoff)
    }

    /// RMS displacement `√(Gr / (2 Ω0))`, m.
    pub fn rms(&self) -> f64 {
        self.variance().sqrt()
    }

    /// The shaping filter `G(s) = √(2π Gr V)/(s + ω0)` at speed `V` (eq. 12); see
    /// [`road_filter`].
    pub fn filter(&self, speed: f64) -> Result<StateSpace> {
        road_filter(self.gr, self.cutoff, speed)
    }
}

impl std::str::FromStr for RoadClass {
    type Err = FilterError;
    /// `"A"`..`"H"`, any case, surrounding blanks ignored.
    fn from_str(s: &str) -> Result<Self> {
        let t = s.trim();
        RoadClass::ALL
            .iter()
            .copied()
            .find(|c| c.name().eq_ignore_ascii_case(t))
            .ok_or_else(|| FilterError::UnknownRoadClass { name: s.into() })
    }
}

impl TryFrom<String> for RoadClass {
    type Error = FilterError;
    fn try_from(s: String) -> Result<Self> {
        s.parse()
    }
}

impl RoadClass {
    /// The class's letter, `"A"`..`"H"`.
    pub const fn name(self) -> &'static str {
        match self {
            RoadClass::A => "A",
            RoadClass::B => "B",
            RoadClass::C => "C",
            RoadClass::D => "D",
            RoadClass::E => "E",
            RoadClass::F => "F",
            RoadClass::G => "G",
            RoadClass::H => "H",
        }
    }
}

impl std::fmt::Display for RoadClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `Gr` from "a class or a coefficient" (the one rule for both, used by [`Roughness`]'s and
/// [`crate::RoadSpec`]'s serialized forms): the class's `Gr`, the coefficient, `None` if neither
/// is given, an error naming both if both are.
pub(crate) fn gr_of(class: Option<RoadClass>, gr: Option<f64>) -> Result<Option<f64>, String> {
    match (class, gr) {
        (Some(c), None) => Ok(Some(c.gr())),
        (None, g) => Ok(g),
        (Some(_), Some(_)) => Err("give either `class` or `gr`, not both".into()),
    }
}

impl From<RoadClass> for Roughness {
    fn from(class: RoadClass) -> Self {
        Self::from_class(class)
    }
}

/// Serialized form of [`Roughness`].
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RoughnessRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    class: Option<RoadClass>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gr: Option<f64>,
    #[serde(default = "default_cutoff")]
    cutoff: f64,
}

#[cfg(feature = "serde")]
fn default_cutoff() -> f64 {
    Roughness::DEFAULT_CUTOFF
}

#[cfg(feature = "serde")]
impl TryFrom<RoughnessRepr> for Roughness {
    type Error = String;
    fn try_from(r: RoughnessRepr) -> std::result::Result<Self, String> {
        let gr = gr_of(r.class, r.gr)
            .map_err(|e| format!("roughness: {e}"))?
            .ok_or("roughness: one of `class` or `gr` is required")?;
        let rough = Roughness::new(gr, r.cutoff).map_err(|e| e.to_string())?;
        Ok(Roughness {
            class: r.class,
            ..rough
        })
    }
}

#[cfg(feature = "serde")]
impl From<Roughness> for RoughnessRepr {
    fn from(r: Roughness) -> Self {
        match r.class {
            Some(class) => Self {
                class: Some(class),
                gr: None,
                cutoff: r.cutoff,
            },
            None => Self {
                class: None,
                gr: Some(r.gr),
                cutoff: r.cutoff,
            },
        }
    }
}

/// Road shaping filter `G(s) = √(2π Gr V)/(s + ω0)`, `ω0 = 2π V Ω0` (eq. 12), driven by unit
/// white noise; one state, output = road displacement (m). `gr` in m²/(cycle/m), `cutoff` Ω0
/// in cycle/m, `speed` V in m/s; all finite and `> 0`.
pub fn road_filter(gr: f64, cutoff: f64, speed: f64) -> Result<StateSpace> {
    positive("Gr", gr)?;
    positive("cutoff", cutoff)?;
    positive("speed", speed)?;
    let w0 = 2.0 * PI * speed * cutoff;
    let g = (2.0 * PI * gr * speed).sqrt();
    Ok(StateSpace::strictly_proper(
        dmatrix![-w0],
        dmatrix![g],
        dmatrix![1.0],
    )?)
}

/// Delays `T_i = L_i / V` (s) of the axles at distances `L_i` (m) behind the front axle.
/// `speed` must be finite and `> 0`, every offset finite and `> 0`.
pub fn axle_delays(axle_offsets: &[f64], speed: f64) -> Result<Vec<f64>> {
    positive("speed", speed)?;
    axle_offsets
        .iter()
        .enumerate()
        .map(|(index, &l)| {
            if l.is_finite() && l > 0.0 {
                Ok(l / speed)
            } else {
                Err(FilterError::InvalidListEntry {
                    what: "axle_offsets",
                    index,
                    value: l,
                    reason: "distance behind the front axle must be finite and > 0",
                })
            }
        })
        .collect()
}

/// Excitation of one track (one wheel path) of a multi-axle vehicle, from one unit white
/// noise to the road displacement under each axle: the one-track case of
/// [`TwoTrackRoad::excitation`](crate::TwoTrackRoad::excitation).
///
/// `axle_offsets[i]` is the distance (m) of the (i+2)-th axle behind the front axle (empty for
/// a single axle; `[lf + lr]` for a two-axle car). The result has 1 input, `1 + len` outputs
/// `[z_front; z_axle2; …]`, and `1 + len · pade_order` states `[x_road; x_pade_2; …]`: the road
/// filter state (eq. 12) is shared, and each axle behind the first sees the front displacement
/// through its own `[N/N]` Padé approximation of the delay `L_i / V` (see [`pade_delay`](crate::pade_delay)). It is
/// strictly proper (`D = 0`).
pub fn track_excitation(
    roughness: &Roughness,
    speed: f64,
    axle_offsets: &[f64],
    pade_order: usize,
) -> Result<StateSpace> {
    let axles: Vec<(usize, f64)> = axle_offsets
        .iter()
        .enumerate()
        .map(|(i, &l)| (i + 1, l))
        .collect();
    let track = crate::TrackLayout::from_offsets("track", 0, &axles)?;
    let ex = crate::TwoTrackRoad::Independent.excitation(
        roughness,
        speed,
        std::slice::from_ref(&track),
        pade_order,
    )?;
    Ok(ex.system)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::delay::pade_delay;
    use crate::testutil::eval;
    use lti_core::{h2_norm, Complex64};

    #[test]
    fn class_coefficients_follow_table_1() {
        let table = [4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0];
        for (c, g) in RoadClass::ALL.iter().zip(table) {
            assert!((c.gr() - g * 1e-7).abs() <= 1e-22);
        }
        for w in RoadClass::ALL.windows(2) {
            assert!((w[1].gr() / w[0].gr() - 4.0).abs() < 1e-12);
        }
    }

    #[test]
    fn class_b_rms_is_12_6_mm() {
        let r = Roughness::from_class(RoadClass::B);
        assert!((r.variance() - 1.6e-4).abs() < 1e-16);
        assert!((r.rms() - 0.012_649).abs() < 1e-6);
    }

    #[test]
    fn h2_norm_squared_equals_psd_variance_for_all_speeds() {
        for class in [RoadClass::A, RoadClass::B, RoadClass::D] {
            for cutoff in [0.001, 0.005, 0.02] {
                let r = Roughness::from_class(class).with_cutoff(cutoff).unwrap();
                // Closed form from the PSD: π Gr V / ω0.
                for v in [1.0, 5.0, 30.0, 40.0, 100.0] {
                    let w0 = r.temporal_cutoff(v).unwrap();
                    let closed = PI * r.gr() * v / w0;
                    let g = r.filter(v).unwrap();
                    let h2 = h2_norm(&g).unwrap();
                    assert!((h2 * h2 / closed - 1.0).abs() < 1e-12, "V = {v}");
                    assert!(
                        (closed / r.variance() - 1.0).abs() < 1e-12,
                        "independent of V"
                    );
                }
            }
        }
    }

    #[test]
    fn psd_integral_by_quadrature_matches_variance() {
        // (1/2π)∫ S(ω) dω by the substitution ω = ω0 tan θ and the midpoint rule: independent
        // of both the closed form and the filter.
        let r = Roughness::from_class(RoadClass::B);
        let v = 30.0;
        let w0 = r.temporal_cutoff(v).unwrap();
        let n = 20_000;
        let h = PI / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            let th = -PI / 2.0 + (i as f64 + 0.5) * h;
            let w = w0 * th.tan();
            sum += r.temporal_psd(v, w).unwrap() * w0 / th.cos().powi(2) * h;
        }
        assert!((sum / (2.0 * PI) / r.variance() - 1.0).abs() < 1e-9);
        // Spatial form: same normalization, ∫ over Ω in cycle/m.
        let mut sum = 0.0;
        let c = r.cutoff();
        for i in 0..n {
            let th = -PI / 2.0 + (i as f64 + 0.5) * h;
            sum += r.spatial_psd(c * th.tan()) * c / th.cos().powi(2) * h;
        }
        assert!((sum / (2.0 * PI) / r.variance() - 1.0).abs() < 1e-9);
    }

    #[test]
    fn filter_magnitude_squared_is_temporal_psd() {
        let r = Roughness::new(3.3e-6, 0.01).unwrap();
        let v = 17.0;
        let g = r.filter(v).unwrap();
        for w in [0.0, 0.1, 1.0, 10.0, 100.0] {
            let h = eval(&g, Complex64::new(0.0, w))[(0, 0)];
            let s = r.temporal_psd(v, w).unwrap();
            assert!((h.norm_sqr() / s - 1.0).abs() < 1e-12);
            // S(ω) dω = S(Ω) dΩ with ω = 2π V Ω.
            let sp = r.spatial_psd(w / (2.0 * PI * v));
            assert!((s * 2.0 * PI * v / sp - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn one_sided_spatial_reading_differs_by_pi() {
        // Filter output as a one-sided PSD in Hz, S₁(f) = 2|G(j2πf)|², then in cycle/m,
        // S₁(Ω) = V S₁(VΩ): equals Gr/(π(Ω0² + Ω²)) — the module's "Gr = π Gd" caveat.
        let r = Roughness::from_class(RoadClass::C)
            .with_cutoff(0.01)
            .unwrap();
        let v = 12.0;
        let g = r.filter(v).unwrap();
        for n in [0.0, 0.003, 0.05, 1.0] {
            let h = eval(&g, Complex64::new(0.0, 2.0 * PI * v * n))[(0, 0)];
            let one_sided = v * 2.0 * h.norm_sqr();
            let expect = r.gr() / (PI * (r.cutoff().powi(2) + n * n));
            assert!((one_sided / expect - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                road_filter(1e-6, 0.005, bad),
                Err(FilterError::InvalidParameter { what: "speed", .. })
            ));
            assert!(matches!(
                Roughness::new(bad, 0.005),
                Err(FilterError::InvalidParameter { what: "Gr", .. })
            ));
            assert!(matches!(
                Roughness::new(1e-6, bad),
                Err(FilterError::InvalidParameter { what: "cutoff", .. })
            ));
        }
        let r = Roughness::new(1e-6, 0.05).unwrap();
        assert!(!r.cutoff_in_paper_range());
        assert!(Roughness::from_class(RoadClass::C).cutoff_in_paper_range());
        assert!(matches!(
            axle_delays(&[2.6, -1.0], 10.0),
            Err(FilterError::InvalidListEntry { index: 1, .. })
        ));
    }

    #[test]
    fn axle_delays_are_distance_over_speed() {
        let t = axle_delays(&[2.636, 4.1], 20.0).unwrap();
        assert!((t[0] - 0.1318).abs() < 1e-15 && (t[1] - 0.205).abs() < 1e-15);
    }

    #[test]
    fn track_excitation_matches_road_times_pade() {
        let r = Roughness::from_class(RoadClass::B);
        let (v, offs, n) = (30.0, [2.636, 3.9], 4);
        let sys = track_excitation(&r, v, &offs, n).unwrap();
        assert_eq!((sys.n_states(), sys.n_inputs(), sys.n_outputs()), (9, 1, 3));
        assert!(sys.d().iter().all(|&x| x == 0.0));
        let g = r.filter(v).unwrap();
        let p1 = pade_delay(n, offs[0] / v).unwrap();
        let p2 = pade_delay(n, offs[1] / v).unwrap();
        for w in [0.05, 1.0, 8.0, 40.0] {
            let s = Complex64::new(0.0, w);
            let h = eval(&sys, s);
            let gs = eval(&g, s)[(0, 0)];
            assert!((h[(0, 0)] - gs).norm() < 1e-12 * gs.norm());
            assert!((h[(1, 0)] - gs * eval(&p1, s)[(0, 0)]).norm() < 1e-10 * gs.norm());
            assert!((h[(2, 0)] - gs * eval(&p2, s)[(0, 0)]).norm() < 1e-10 * gs.norm());
        }
        // Every output has the road's variance (the Padé filters are all-pass).
        let var = r.variance();
        for row in 0..3 {
            let one = StateSpace::strictly_proper(
                sys.a().clone(),
                sys.b().clone(),
                sys.c().rows(row, 1).into_owned(),
            )
            .unwrap();
            let h2 = h2_norm(&one).unwrap();
            assert!((h2 * h2 / var - 1.0).abs() < 1e-8, "row {row}");
        }
        // Single axle: just the road filter.
        let single = track_excitation(&r, v, &[], 4).unwrap();
        assert_eq!((single.n_states(), single.n_outputs()), (1, 1));
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_names_are_lowercase_and_validated() {
        let r: Roughness = serde_json::from_str(r#"{"class":"b"}"#).unwrap();
        assert_eq!(r, Roughness::from_class(RoadClass::B));
        let r: Roughness = serde_json::from_str(r#"{"gr":1e-6,"cutoff":0.01}"#).unwrap();
        assert_eq!(r, Roughness::new(1e-6, 0.01).unwrap());
        assert!(serde_json::from_str::<Roughness>(r#"{"gr":-1e-6}"#).is_err());
        assert!(serde_json::from_str::<Roughness>(r#"{"class":"b","gr":1e-6}"#).is_err());
        assert!(serde_json::from_str::<Roughness>(r#"{}"#).is_err());
        assert_eq!(serde_json::to_string(&RoadClass::H).unwrap(), r#""h""#);
        // Class names parse in any case (one parser, `RoadClass::from_str`).
        let r: Roughness = serde_json::from_str(r#"{"class":"B"}"#).unwrap();
        assert_eq!(r, Roughness::from_class(RoadClass::B));
        let e = serde_json::from_str::<Roughness>(r#"{"class":"z"}"#).unwrap_err();
        assert!(
            e.to_string().contains("unknown road class `z` (use A"),
            "{e}"
        );
        let back: Roughness = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
    }

    mod props {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(crate::testutil::proptest_cases(48)))]

            #[test]
            fn h2_squared_is_gr_over_two_cutoff(
                lg in -8.0f64..-3.0, lc in -3.0f64..-1.3, v in 0.5f64..60.0
            ) {
                let r = Roughness::new(10f64.powf(lg), 10f64.powf(lc)).unwrap();
                let h2 = h2_norm(&r.filter(v).unwrap()).unwrap();
                prop_assert!((h2 * h2 / (r.gr() / (2.0 * r.cutoff())) - 1.0).abs() < 1e-10);
            }
        }
    }
}
