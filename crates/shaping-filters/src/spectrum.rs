//! General road spectra (ISO 8608 with any waviness, two-slope, a user table) and a stable,
//! minimum-phase rational shaping filter fitted to them at a design speed.
//!
//! # Spectra
//!
//! A [`RoadSpectrum`] is the ISO 8608 **one-sided** displacement PSD `Gd(n)` in m³ (m² per
//! cycle/m), `n` in cycle/m, `σ² = ∫_0^∞ Gd(n) dn`:
//!
//! - [`RoadSpectrum::Iso`]: `Gd(n) = Gd(n0) (n/n0)^(−w)`, `n0 = 0.1 cycle/m` ([`N0`]), any
//!   waviness `1 < w < 4` (ISO 8608's classes use `w = 2`; measured roads lie in 1.5-3.5);
//! - [`RoadSpectrum::TwoSlope`]: the ISO 8608 / Dodds–Robson split at `n0`, `w1` below it and
//!   `w2` above it;
//! - [`RoadSpectrum::Table`]: a user table `(n_i, Gd_i)`, interpolated linearly in log-log,
//!   constant below the first point and continued with the last segment's slope above the last.
//!
//! A pure power law has infinite variance at `n → 0`; the parametric spectra are evaluated at
//! `√(n² + Ω0²)` instead of `n`, with the road's spatial cutoff `Ω0` ([`RoadSpec::cutoff`],
//! 0.005 cycle/m by default), which for `w = 2` is exactly the paper's eq. (9) with cutoff:
//! `Gd(n) = Gd(n0) n0² / (n² + Ω0²)`. In the crate's convention (two-sided, `1/2π`-normalized,
//! see [`crate::road`]) this is the paper's `S(Ω) = Gr/(Ω0² + Ω²)` with `Gr = π Gd(n0) n0²`,
//! and the temporal PSD at speed `V` is `S(ω) = Gd(ω / 2πV) / (2V)`.
//!
//! The ISO classes ([`RoadSpectrum::iso_class`], [`iso_class_of`]) use ISO 8608's geometric
//! mean `Gd(n0)` of each class, 16e-6 m³ for A, times 4 per class (B = 64e-6, …, H =
//! 262144e-6), and its class limits (a class spans a factor 2 either side of its mean). These
//! are **not** the paper's Table 1 coefficients `Gr` ([`RoadClass::gr`]): the paper's class B
//! `Gr = 16e-7` corresponds to `Gd(n0) = Gr/(π n0²) = 50.9e-6 m³`, inside ISO class B
//! (32e-6-128e-6) but not its mean. [`crate::Roughness::from_class`] keeps the paper's values.
//!
//! # Fitted filter
//!
//! [`fit_filter`] returns a strictly proper SISO filter
//! `G(s) = g · 1/(s + p_1) · Π_{k=1}^{N−1} (s + z_k)/(s + p_{k+1})` of order `N`, with every
//! `p_k > 0` and `z_k > 0`: stable and minimum phase **by construction**, because the fit
//! works on `θ = ln p, ln z` (poles and zeros are `−e^θ`). The method is a **log-frequency
//! least-squares fit of the magnitude squared**: minimize `Σ_i (ln |G(jω_i)|² − ln S(ω_i))²`
//! over log-spaced `ω_i` by Levenberg–Marquardt (analytic Jacobian), started from an
//! interlaced pole-zero staircase, the recursive distribution used for `1/f^α` slopes
//! (Keshner 1982, "1/f noise", Proc. IEEE 70; Oustaloup et al. 2000, "Frequency-band complex
//! noninteger differentiator", IEEE TCAS-I 47): one pole at the temporal cutoff `2πVΩ0`, then
//! `N − 1` pole-zero pairs, log-uniform over the band, whose spacing sets the mean slope. The
//! staircase alone leaves a ripple; the least-squares step removes most of it and also fits
//! two-slope and tabulated spectra, whose slope varies. Cascade of first-order sections is
//! also the realization (one state per section), which stays well scaled for any `N`.
//!
//! The fit runs over the band that matters at the design speed, [`FitOptions::band_hz`]
//! (temporal, default 0.5-80 Hz, the ISO 2631 band of the comfort weighting), **extended down
//! to a tenth of the temporal cutoff** `V Ω0` so that the displacement variance (set by the
//! spectrum's flat low-frequency part) is matched too. The result reports the maximum error
//! in dB over the band ([`FittedFilter::max_db_error`], on a grid 10 times denser than the
//! fit's) and the relative variance error against the numerical integral of the target
//! ([`FittedFilter::variance_error`]).
//!
//! **Exactness for `w = 2`.** For [`RoadSpectrum::Iso`] with `w = 2` the target is the
//! paper's first-order spectrum, and [`fit_filter`] returns eq. (12)'s filter
//! ([`road_filter`] with `Gr = π Gd(n0) n0²`) whatever the order asked.

use lti_core::{h2_norm_squared, StateSpace};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

use crate::error::{positive, FilterError, Result};
use crate::interconnect::cascade;
use crate::road::{road_filter, RoadClass};

/// The ISO 8608 reference spatial frequency `n0 = 0.1` cycle/m.
pub const N0: f64 = 0.1;

/// Range of waviness `w` accepted for parametric spectra (exclusive): above 1 the variance is
/// finite, below 4 a filter with as many zeros as poles minus one can follow the slope.
pub const WAVINESS_RANGE: (f64, f64) = (1.0, 4.0);

/// A road displacement spectrum `Gd(n)` (ISO 8608, one-sided, m³; see the [module
/// docs](self)).
///
/// With the `serde` feature: `{ gd_n0 = 256e-6, waviness = 2.5 }`, `{ class = "c" }` (ISO
/// class mean, `waviness` default 2), two slopes `{ gd_n0 = …, waviness = 2.0, waviness_high
/// = 1.5 }` (`waviness` below `n0`, `waviness_high` above), or `{ n = […], gd = […] }`;
/// validated on deserialization.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "SpectrumRepr", into = "SpectrumRepr")
)]
pub enum RoadSpectrum {
    /// `Gd(n) = gd_n0 (n/n0)^(−waviness)`.
    Iso {
        /// `Gd(n0)`, m³, at `n0 = 0.1 cycle/m`.
        gd_n0: f64,
        /// Waviness `w` (ISO 8608: 2 for the classes).
        waviness: f64,
    },
    /// `Gd(n0) (n/n0)^(−w1)` for `n ≤ n0`, `Gd(n0) (n/n0)^(−w2)` above.
    TwoSlope {
        /// `Gd(n0)`, m³.
        gd_n0: f64,
        /// Waviness below `n0` (long wavelengths).
        w1: f64,
        /// Waviness above `n0` (short wavelengths).
        w2: f64,
    },
    /// Tabulated `(n_i, Gd_i)`: `n` strictly increasing, every value finite and `> 0`, at
    /// least two points, the last segment falling faster than `1/n` (finite variance).
    Table {
        /// Spatial frequencies, cycle/m.
        n: Vec<f64>,
        /// `Gd(n_i)`, m³.
        gd: Vec<f64>,
    },
}

fn spectrum_err(reason: String) -> FilterError {
    FilterError::InvalidSpectrum { reason }
}

fn check_waviness(what: &str, w: f64) -> Result<()> {
    if !(w.is_finite() && w > WAVINESS_RANGE.0 && w < WAVINESS_RANGE.1) {
        return Err(spectrum_err(format!(
            "`{what}` = {w} must lie strictly between {} and {}",
            WAVINESS_RANGE.0, WAVINESS_RANGE.1
        )));
    }
    Ok(())
}

impl RoadSpectrum {
    /// The single-slope ISO 8608 spectrum, validated.
    pub fn iso(gd_n0: f64, waviness: f64) -> Result<Self> {
        let s = RoadSpectrum::Iso { gd_n0, waviness };
        s.validate()?;
        Ok(s)
    }

    /// ISO 8608 class `class` (its geometric-mean `Gd(n0)`, [`iso_gd_n0`]) with waviness
    /// `waviness` (2 in the standard), validated.
    pub fn iso_class(class: RoadClass, waviness: f64) -> Result<Self> {
        Self::iso(iso_gd_n0(class), waviness)
    }

    /// The two-slope spectrum, validated.
    pub fn two_slope(gd_n0: f64, w1: f64, w2: f64) -> Result<Self> {
        let s = RoadSpectrum::TwoSlope { gd_n0, w1, w2 };
        s.validate()?;
        Ok(s)
    }

    /// A tabulated spectrum, validated.
    pub fn table(n: Vec<f64>, gd: Vec<f64>) -> Result<Self> {
        let s = RoadSpectrum::Table { n, gd };
        s.validate()?;
        Ok(s)
    }

    /// Checks the parameters (errors name the field).
    pub fn validate(&self) -> Result<()> {
        let pos = |what: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(spectrum_err(format!(
                    "`{what}` = {v} must be finite and > 0"
                )))
            }
        };
        match self {
            RoadSpectrum::Iso { gd_n0, waviness } => {
                pos("gd_n0", *gd_n0)?;
                check_waviness("waviness", *waviness)
            }
            RoadSpectrum::TwoSlope { gd_n0, w1, w2 } => {
                pos("gd_n0", *gd_n0)?;
                check_waviness("w1", *w1)?;
                check_waviness("w2", *w2)
            }
            RoadSpectrum::Table { n, gd } => {
                if n.len() != gd.len() {
                    return Err(spectrum_err(format!(
                        "table has {} frequencies but {} values",
                        n.len(),
                        gd.len()
                    )));
                }
                if n.len() < 2 {
                    return Err(spectrum_err("table needs at least two points".into()));
                }
                for (i, (&ni, &gi)) in n.iter().zip(gd).enumerate() {
                    pos(&format!("n[{i}]"), ni)?;
                    pos(&format!("gd[{i}]"), gi)?;
                    if i > 0 && ni <= n[i - 1] {
                        return Err(spectrum_err(format!(
                            "`n[{i}]` = {ni} must be greater than `n[{}]` = {}",
                            i - 1,
                            n[i - 1]
                        )));
                    }
                }
                let w = self.high_slope();
                if w <= 1.0 {
                    return Err(spectrum_err(format!(
                        "the table's last segment falls as n^(-{w:.3}); it must fall faster than 1/n for a finite variance"
                    )));
                }
                Ok(())
            }
        }
    }

    /// The asymptotic waviness at high `n` (`w`, `w2`, or the table's last segment's).
    fn high_slope(&self) -> f64 {
        match self {
            RoadSpectrum::Iso { waviness, .. } => *waviness,
            RoadSpectrum::TwoSlope { w2, .. } => *w2,
            RoadSpectrum::Table { n, gd } => {
                let k = n.len() - 1;
                -(gd[k] / gd[k - 1]).ln() / (n[k] / n[k - 1]).ln()
            }
        }
    }

    /// `Gd(n)`, m³, at `n ≥ 0` cycle/m, the parametric spectra regularized with the spatial
    /// cutoff `cutoff` (`Ω0`, cycle/m; module docs).
    pub fn gd(&self, n: f64, cutoff: f64) -> f64 {
        match self {
            RoadSpectrum::Iso { gd_n0, waviness } => {
                let ne = (n * n + cutoff * cutoff).sqrt();
                gd_n0 * (ne / N0).powf(-waviness)
            }
            RoadSpectrum::TwoSlope { gd_n0, w1, w2 } => {
                let ne = (n * n + cutoff * cutoff).sqrt();
                let w = if ne <= N0 { *w1 } else { *w2 };
                gd_n0 * (ne / N0).powf(-w)
            }
            RoadSpectrum::Table { n: ns, gd } => {
                if n <= ns[0] {
                    return gd[0];
                }
                let k = match ns.iter().position(|&x| x >= n) {
                    Some(k) => k,
                    None => ns.len() - 1,
                };
                let (n1, n2, g1, g2) = (ns[k - 1], ns[k], gd[k - 1], gd[k]);
                let slope = (g2 / g1).ln() / (n2 / n1).ln();
                g1 * (n / n1).powf(slope)
            }
        }
    }

    /// Temporal PSD `S(ω) = Gd(ω / 2πV) / (2V)`, m²/(rad/s), in the crate's two-sided,
    /// `1/2π`-normalized convention (so that a filter `G` reproduces it as `|G(jω)|²`).
    pub fn temporal_psd(&self, speed: f64, omega: f64, cutoff: f64) -> f64 {
        self.gd(omega.abs() / (2.0 * PI * speed), cutoff) / (2.0 * speed)
    }

    /// Displacement variance `∫_0^∞ Gd(n) dn`, m², by composite Simpson in `ln n` (8000
    /// intervals from `1e-5 · min(Ω0, n_first)` to `1e4 · max(n0, n_last)`) with the tails in
    /// closed form (constant below, power law above).
    pub fn variance(&self, cutoff: f64) -> f64 {
        let (lo_ref, hi_ref) = match self {
            RoadSpectrum::Table { n, .. } => (n[0].min(cutoff), n[n.len() - 1].max(N0)),
            _ => (cutoff, N0),
        };
        let (a, b) = ((lo_ref * 1e-5).ln(), (hi_ref * 1e4).ln());
        let m = 8000;
        let h = (b - a) / m as f64;
        let f = |u: f64| {
            let n = u.exp();
            self.gd(n, cutoff) * n
        };
        let mut s = f(a) + f(b);
        for i in 1..m {
            let u = a + h * i as f64;
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(u);
        }
        let body = s * h / 3.0;
        let (nl, nh) = (a.exp(), b.exp());
        let low = self.gd(nl, cutoff) * nl;
        let high = self.gd(nh, cutoff) * nh / (self.high_slope() - 1.0);
        body + low + high
    }
}

/// Serialized form of [`RoadSpectrum`].
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SpectrumRepr {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    class: Option<RoadClass>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gd_n0: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    waviness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    waviness_high: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    n: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    gd: Option<Vec<f64>>,
}

#[cfg(feature = "serde")]
impl TryFrom<SpectrumRepr> for RoadSpectrum {
    type Error = FilterError;
    fn try_from(r: SpectrumRepr) -> Result<Self> {
        let parametric = r.class.is_some()
            || r.gd_n0.is_some()
            || r.waviness.is_some()
            || r.waviness_high.is_some();
        match (r.n, r.gd) {
            (Some(n), Some(gd)) if !parametric => return RoadSpectrum::table(n, gd),
            (None, None) => {}
            _ => {
                return Err(spectrum_err(
                    "a table needs both `n` and `gd` and nothing else".into(),
                ))
            }
        }
        let gd_n0 = match (r.class, r.gd_n0) {
            (Some(c), None) => iso_gd_n0(c),
            (None, Some(g)) => g,
            (Some(_), Some(_)) => {
                return Err(spectrum_err(
                    "give either `class` or `gd_n0`, not both".into(),
                ))
            }
            (None, None) => {
                return Err(spectrum_err(
                    "give `gd_n0` (m³ at n0 = 0.1 cycle/m) or `class`, or a table `n`, `gd`".into(),
                ))
            }
        };
        let w = r.waviness.unwrap_or(2.0);
        match r.waviness_high {
            None => RoadSpectrum::iso(gd_n0, w),
            Some(w2) => RoadSpectrum::two_slope(gd_n0, w, w2),
        }
    }
}

#[cfg(feature = "serde")]
impl From<RoadSpectrum> for SpectrumRepr {
    fn from(s: RoadSpectrum) -> Self {
        let none = SpectrumRepr {
            class: None,
            gd_n0: None,
            waviness: None,
            waviness_high: None,
            n: None,
            gd: None,
        };
        match s {
            RoadSpectrum::Iso { gd_n0, waviness } => SpectrumRepr {
                gd_n0: Some(gd_n0),
                waviness: Some(waviness),
                ..none
            },
            RoadSpectrum::TwoSlope { gd_n0, w1, w2 } => SpectrumRepr {
                gd_n0: Some(gd_n0),
                waviness: Some(w1),
                waviness_high: Some(w2),
                ..none
            },
            RoadSpectrum::Table { n, gd } => SpectrumRepr {
                n: Some(n),
                gd: Some(gd),
                ..none
            },
        }
    }
}

/// ISO 8608's geometric-mean `Gd(n0)` of class `class`, m³: `16e-6 · 4^k` (A = 0, …, H = 7).
pub fn iso_gd_n0(class: RoadClass) -> f64 {
    let k = RoadClass::ALL.iter().position(|&c| c == class).unwrap_or(0);
    16e-6 * 4f64.powi(k as i32)
}

/// The ISO 8608 class whose range contains `gd_n0` (m³): A below 32e-6, then each class up to
/// twice its mean (B: 32e-6-128e-6, …), H from 131072e-6 up. `None` if `gd_n0` is not finite
/// and `> 0`.
pub fn iso_class_of(gd_n0: f64) -> Option<RoadClass> {
    if !(gd_n0.is_finite() && gd_n0 > 0.0) {
        return None;
    }
    RoadClass::ALL
        .iter()
        .copied()
        .find(|&c| gd_n0 < 2.0 * iso_gd_n0(c))
        .or(Some(RoadClass::H))
}

/// Options of [`fit_filter`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields, default)
)]
pub struct FitOptions {
    /// Filter order `N` (number of states), 1 to [`FitOptions::MAX_ORDER`].
    pub order: usize,
    /// Temporal band `[low, high]` in Hz over which the error is reported (the fit also covers
    /// down to a tenth of the temporal cutoff `V Ω0`, module docs).
    pub band_hz: [f64; 2],
}

impl FitOptions {
    /// Largest order accepted.
    pub const MAX_ORDER: usize = 16;
    /// Default order, 6: about 0.015 dB over 0.5-80 Hz for `w` in 1.5-3.5 at 30 m/s (order 4:
    /// 0.2 dB, order 8: 0.001 dB; docs/user-guide.md lists the measured errors).
    pub const DEFAULT_ORDER: usize = 6;
    /// Default band, 0.5-80 Hz.
    pub const DEFAULT_BAND_HZ: [f64; 2] = [0.5, 80.0];

    /// Checks the order and the band.
    pub fn validate(&self) -> Result<()> {
        if self.order == 0 || self.order > Self::MAX_ORDER {
            return Err(spectrum_err(format!(
                "`fit.order` = {} must be between 1 and {}",
                self.order,
                Self::MAX_ORDER
            )));
        }
        let [lo, hi] = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(spectrum_err(format!(
                "`fit.band_hz` = [{lo}, {hi}] must be finite with 0 < low < high"
            )));
        }
        Ok(())
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            order: Self::DEFAULT_ORDER,
            band_hz: Self::DEFAULT_BAND_HZ,
        }
    }
}

/// A shaping filter fitted by [`fit_filter`], with its fit error.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedFilter {
    /// The filter from unit white noise to the road displacement (m): SISO, strictly proper,
    /// stable and minimum phase, a cascade of first-order sections (one state each).
    pub system: StateSpace,
    /// Pole magnitudes `p_k` (rad/s, poles at `−p_k`), the first one the low-frequency corner.
    pub poles: Vec<f64>,
    /// Zero magnitudes `z_k` (rad/s, zeros at `−z_k`), one fewer than the poles.
    pub zeros: Vec<f64>,
    /// Gain `g`.
    pub gain: f64,
    /// Maximum `|10 log10(|G(jω)|² / S(ω))|`, dB, over the band.
    pub max_db_error: f64,
    /// RMS of the same error, dB, over the band.
    pub rms_db_error: f64,
    /// The filter's output variance `‖G‖₂²`, m² (Lyapunov equation).
    pub variance: f64,
    /// The target's variance `∫ Gd dn`, m² ([`RoadSpectrum::variance`]).
    pub target_variance: f64,
    /// `variance / target_variance − 1`.
    pub variance_error: f64,
    /// Whether the filter is the exact closed form (`w = 2`, eq. 12).
    pub exact: bool,
}

fn log_grid(lo: f64, hi: f64, k: usize) -> Vec<f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..k)
        .map(|i| (a + (b - a) * i as f64 / (k - 1) as f64).exp())
        .collect()
}

/// `ln |G(jω)|²` of the pole-zero form.
fn log_mag2(theta: &[f64], n_poles: usize, omega: f64) -> f64 {
    let w2 = omega * omega;
    let mut v = theta[theta.len() - 1]; // ln g²
    for (k, &t) in theta[..theta.len() - 1].iter().enumerate() {
        let q = (2.0 * t).exp();
        if k < n_poles {
            v -= (w2 + q).ln();
        } else {
            v += (w2 + q).ln();
        }
    }
    v
}

/// Fits a stable, minimum-phase shaping filter of order `options.order` to `spectrum` at speed
/// `speed` (m/s) with the spatial cutoff `cutoff` (cycle/m), see the [module docs](self).
/// Errors: invalid spectrum, options, speed or cutoff.
pub fn fit_filter(
    spectrum: &RoadSpectrum,
    cutoff: f64,
    speed: f64,
    options: &FitOptions,
) -> Result<FittedFilter> {
    spectrum.validate()?;
    options.validate()?;
    positive("cutoff", cutoff)?;
    positive("speed", speed)?;
    let [lo, hi] = options.band_hz;
    let w0 = 2.0 * PI * speed * cutoff;
    let target = |omega: f64| spectrum.temporal_psd(speed, omega, cutoff);
    let fit_lo = (2.0 * PI * lo).min(w0 / 10.0);
    let fit_hi = 2.0 * PI * hi;

    let (system, poles, zeros, gain, exact) = match *spectrum {
        RoadSpectrum::Iso {
            gd_n0,
            waviness: 2.0,
        } => {
            let gr = PI * gd_n0 * N0 * N0;
            let sys = road_filter(gr, cutoff, speed)?;
            let g = sys.b()[(0, 0)];
            (sys, vec![w0], vec![], g, true)
        }
        _ => {
            let n = options.order;
            let decades = (fit_hi / fit_lo).log10();
            let k = ((60.0 * decades) as usize).max(200);
            let grid = log_grid(fit_lo, fit_hi, k);
            let ln_s: Vec<f64> = grid.iter().map(|&w| target(w).ln()).collect();
            let theta = fit_pole_zero(n, w0, &grid, &ln_s);
            let poles: Vec<f64> = theta[..n].iter().map(|t| t.exp()).collect();
            let zeros: Vec<f64> = theta[n..2 * n - 1].iter().map(|t| t.exp()).collect();
            let g = (0.5 * theta[2 * n - 1]).exp();
            let sys = realize(g, &poles, &zeros)?;
            (sys, poles, zeros, g, false)
        }
    };

    // Error over the band on a grid 10 times denser than the fit's, from the realization.
    let band = log_grid(2.0 * PI * lo, 2.0 * PI * hi, 2000);
    let resp = lti_core::freqresp(&system, &band)?;
    let errs: Vec<f64> = band
        .iter()
        .zip(&resp)
        .map(|(&w, h)| 10.0 * (h[(0, 0)].norm_sqr() / target(w)).log10())
        .collect();
    let max_db_error = errs.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let rms_db_error = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    let variance = h2_norm_squared(&system)?;
    let target_variance = spectrum.variance(cutoff);
    Ok(FittedFilter {
        system,
        poles,
        zeros,
        gain,
        max_db_error,
        rms_db_error,
        variance,
        target_variance,
        variance_error: variance / target_variance - 1.0,
        exact,
    })
}

/// The cascade `g/(s + p_1) · Π (s + z_k)/(s + p_{k+1})`.
fn realize(g: f64, poles: &[f64], zeros: &[f64]) -> Result<StateSpace> {
    use nalgebra::dmatrix;
    let mut sections = vec![StateSpace::strictly_proper(
        dmatrix![-poles[0]],
        dmatrix![g],
        dmatrix![1.0],
    )?];
    for (z, p) in zeros.iter().zip(&poles[1..]) {
        // (s + z)/(s + p) = 1 + (z − p)/(s + p).
        sections.push(StateSpace::new(
            dmatrix![-p],
            dmatrix![1.0],
            dmatrix![z - p],
            dmatrix![1.0],
        )?);
    }
    cascade(&sections)
}

/// Staircase start and Levenberg–Marquardt refinement; returns `θ = [ln p (n); ln z (n−1);
/// ln g²]`.
fn fit_pole_zero(n: usize, w0: f64, grid: &[f64], ln_s: &[f64]) -> Vec<f64> {
    // Mean waviness above 3 ω0 (regression of ln S on ln ω).
    let pts: Vec<(f64, f64)> = grid
        .iter()
        .zip(ln_s)
        .filter(|(&w, _)| w > 3.0 * w0)
        .map(|(&w, &s)| (w.ln(), s))
        .collect();
    let wbar = if pts.len() >= 2 {
        let m = pts.len() as f64;
        let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mx, my) = (sx / m, sy / m);
        let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |a, p| {
            (a.0 + (p.0 - mx) * (p.1 - my), a.1 + (p.0 - mx) * (p.0 - mx))
        });
        (-sxy / sxx).clamp(0.2, 3.8)
    } else {
        2.0
    };
    let mut poles = vec![w0];
    let mut zeros = Vec::new();
    if n > 1 {
        let start = (1.5 * w0).max(grid[0]);
        let end = grid[grid.len() - 1] * 1.5;
        let m = n - 1;
        let r = (end / start).powf(1.0 / m as f64);
        for k in 0..m {
            let c = start * r.powi(k as i32);
            if wbar >= 2.0 {
                poles.push(c);
                zeros.push(c * r.powf((wbar - 2.0) / 2.0));
            } else {
                zeros.push(c);
                poles.push(c * r.powf(1.0 - wbar / 2.0));
            }
        }
    }
    let mut theta: Vec<f64> = poles.iter().chain(&zeros).map(|v| v.ln()).collect();
    // Gain from the mean residual (linear in ln g²).
    theta.push(0.0);
    let mean_res = grid
        .iter()
        .zip(ln_s)
        .map(|(&w, &s)| s - log_mag2(&theta, n, w))
        .sum::<f64>()
        / grid.len() as f64;
    let last = theta.len() - 1;
    theta[last] = mean_res;

    let np = theta.len();
    let cost = |th: &[f64]| -> f64 {
        grid.iter()
            .zip(ln_s)
            .map(|(&w, &s)| {
                let r = log_mag2(th, n, w) - s;
                r * r
            })
            .sum()
    };
    let mut c = cost(&theta);
    let mut lambda = 1e-3;
    for _ in 0..300 {
        let mut jtj = DMatrix::<f64>::zeros(np, np);
        let mut jtr = DVector::<f64>::zeros(np);
        let mut row = vec![0.0; np];
        for (&w, &s) in grid.iter().zip(ln_s) {
            let w2 = w * w;
            let r = log_mag2(&theta, n, w) - s;
            for (k, &t) in theta[..np - 1].iter().enumerate() {
                let q = (2.0 * t).exp();
                let d = 2.0 * q / (w2 + q);
                row[k] = if k < n { -d } else { d };
            }
            row[np - 1] = 1.0;
            for i in 0..np {
                jtr[i] += row[i] * r;
                for j in 0..np {
                    jtj[(i, j)] += row[i] * row[j];
                }
            }
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut m = jtj.clone();
            for i in 0..np {
                m[(i, i)] += lambda * (jtj[(i, i)] + 1e-9);
            }
            let Some(step) = m.cholesky().map(|ch| ch.solve(&(-&jtr))) else {
                lambda *= 10.0;
                continue;
            };
            // Keep poles and zeros inside a wide band around the fit range (bounded search).
            let (tmin, tmax) = ((grid[0] * 1e-3).ln(), (grid[grid.len() - 1] * 1e3).ln());
            let trial: Vec<f64> = theta
                .iter()
                .zip(step.iter())
                .enumerate()
                .map(|(i, (t, d))| {
                    let v = t + d;
                    if i < np - 1 {
                        v.clamp(tmin, tmax)
                    } else {
                        v
                    }
                })
                .collect();
            let ct = cost(&trial);
            if ct.is_finite() && ct < c {
                let rel = (c - ct) / c.max(1e-300);
                theta = trial;
                c = ct;
                lambda = (lambda / 3.0).max(1e-12);
                improved = rel > 1e-12;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    theta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_classes_and_limits() {
        assert_eq!(iso_gd_n0(RoadClass::A), 16e-6);
        assert!((iso_gd_n0(RoadClass::H) / 262144e-6 - 1.0).abs() < 1e-12);
        for c in RoadClass::ALL {
            assert_eq!(iso_class_of(iso_gd_n0(c)), Some(c));
            assert_eq!(iso_class_of(iso_gd_n0(c) * 1.99), Some(c));
        }
        assert_eq!(iso_class_of(1e-9), Some(RoadClass::A));
        assert_eq!(iso_class_of(31.9e-6), Some(RoadClass::A));
        assert_eq!(iso_class_of(32.1e-6), Some(RoadClass::B));
        assert_eq!(iso_class_of(1.0), Some(RoadClass::H));
        assert_eq!(iso_class_of(0.0), None);
        assert_eq!(iso_class_of(f64::NAN), None);
    }

    #[test]
    fn bad_spectra_are_rejected_naming_the_field() {
        let msg = |r: Result<RoadSpectrum>| r.unwrap_err().to_string();
        assert!(msg(RoadSpectrum::iso(-1.0, 2.0)).contains("gd_n0"));
        assert!(msg(RoadSpectrum::iso(1e-4, 0.9)).contains("waviness"));
        assert!(msg(RoadSpectrum::iso(1e-4, f64::NAN)).contains("waviness"));
        assert!(msg(RoadSpectrum::two_slope(1e-4, 2.0, 4.5)).contains("w2"));
        assert!(msg(RoadSpectrum::table(vec![0.1], vec![1e-4])).contains("two points"));
        assert!(msg(RoadSpectrum::table(vec![0.1, 0.1], vec![1e-4, 1e-5])).contains("n[1]"));
        assert!(msg(RoadSpectrum::table(vec![0.1, 1.0], vec![1e-4, 0.0])).contains("gd[1]"));
        assert!(msg(RoadSpectrum::table(vec![0.1, 1.0], vec![1e-4, 5e-5])).contains("1/n"));
        assert!(msg(RoadSpectrum::table(vec![0.1, 1.0], vec![1e-4])).contains("values"));
    }

    #[test]
    fn w2_with_cutoff_is_the_paper_spectrum() {
        // Gd(n0) n0² π = Gr: the paper's class B.
        let gd_n0 = 16e-7 / (PI * N0 * N0);
        let s = RoadSpectrum::iso(gd_n0, 2.0).unwrap();
        let rough = crate::Roughness::new(16e-7, 0.005).unwrap();
        for omega in [0.01, 0.5, 3.0, 60.0, 500.0] {
            let a = s.temporal_psd(30.0, omega, 0.005);
            let b = rough.temporal_psd(30.0, omega).unwrap();
            assert!((a / b - 1.0).abs() < 1e-12);
        }
        assert!((s.variance(0.005) / rough.variance() - 1.0).abs() < 1e-8);
    }

    #[test]
    fn table_interpolates_in_log_log() {
        let t = RoadSpectrum::table(vec![0.01, 0.1, 1.0], vec![1e-2, 1e-4, 1e-7]).unwrap();
        assert_eq!(t.gd(0.001, 0.005), 1e-2);
        assert!((t.gd(0.1, 0.005) / 1e-4 - 1.0).abs() < 1e-12);
        assert!((t.gd(0.0316227766, 0.005) / 1e-3 - 1.0).abs() < 1e-6);
        assert!((t.gd(10.0, 0.005) / 1e-10 - 1.0).abs() < 1e-9); // slope 3 continued
    }

    fn fit(s: &RoadSpectrum, order: usize) -> FittedFilter {
        let o = FitOptions {
            order,
            ..FitOptions::default()
        };
        fit_filter(s, 0.005, 30.0, &o).unwrap()
    }

    #[test]
    fn w2_fit_is_the_papers_filter_unchanged() {
        let gr = 16e-7;
        let s = RoadSpectrum::iso(gr / (PI * N0 * N0), 2.0).unwrap();
        for order in [1, 4, 8] {
            let f = fit(&s, order);
            assert!(f.exact);
            let paper = road_filter(gr, 0.005, 30.0).unwrap();
            assert!((f.system.a() - paper.a()).abs().max() < 1e-15);
            assert!((f.system.b()[(0, 0)] / paper.b()[(0, 0)] - 1.0).abs() < 1e-14);
            assert_eq!(f.system.c(), paper.c());
            assert!(f.max_db_error < 1e-9, "{}", f.max_db_error);
            assert!(f.variance_error.abs() < 1e-7, "{}", f.variance_error);
        }
    }

    /// The fitted filter's PSD, from the realization (dense complex solve, not the pole-zero
    /// form the fit used), lies within the reported bound at frequencies off the report's grid.
    fn check_within_reported_bound(s: &RoadSpectrum, f: &FittedFilter) {
        let [lo, hi] = FitOptions::default().band_hz;
        for i in 0..=333 {
            let hz = lo * (hi / lo).powf((i as f64 + 0.37) / 334.0);
            let w = 2.0 * PI * hz;
            let g = crate::testutil::eval(&f.system, lti_core::Complex64::new(0.0, w))[(0, 0)];
            let db = 10.0 * (g.norm_sqr() / s.temporal_psd(30.0, w, 0.005)).log10();
            assert!(
                db.abs() <= f.max_db_error + 0.02,
                "{hz} Hz: {db} dB vs {}",
                f.max_db_error
            );
        }
    }

    #[test]
    fn fitted_filters_are_stable_minimum_phase_and_within_their_bound() {
        for s in [
            RoadSpectrum::iso(256e-6, 1.5).unwrap(),
            RoadSpectrum::iso(256e-6, 2.5).unwrap(),
            RoadSpectrum::iso(64e-6, 3.5).unwrap(),
            RoadSpectrum::two_slope(64e-6, 2.0, 1.5).unwrap(),
            RoadSpectrum::table(vec![0.01, 0.1, 1.0, 10.0], vec![3e-2, 1e-4, 1e-6, 1e-9]).unwrap(),
        ] {
            let f = fit(&s, 8);
            assert!(!f.exact);
            assert_eq!(f.system.n_states(), 8);
            assert!(f
                .poles
                .iter()
                .chain(&f.zeros)
                .all(|&v| v > 0.0 && v.is_finite()));
            let eig = f.system.a().clone().complex_eigenvalues();
            assert!(eig.iter().all(|e| e.re < 0.0));
            assert!(f.max_db_error < 0.5, "{s:?}: {} dB", f.max_db_error);
            check_within_reported_bound(&s, &f);
        }
    }

    #[test]
    fn error_falls_with_the_order() {
        for w in [1.5, 2.5, 3.5] {
            let s = RoadSpectrum::iso(256e-6, w).unwrap();
            let errs: Vec<f64> = [1, 2, 3, 4, 6, 8, 12]
                .iter()
                .map(|&o| fit(&s, o).max_db_error)
                .collect();
            for k in 1..errs.len() {
                assert!(errs[k] <= errs[k - 1] * 1.05 + 1e-6, "w = {w}: {errs:?}");
            }
            assert!(errs[6] < errs[0] / 20.0, "w = {w}: {errs:?}");
            assert!(errs[6] < 0.1, "w = {w}: {errs:?}");
        }
    }

    #[test]
    fn variance_matches_the_integral_of_the_target() {
        // w = 3: ∫_0^∞ Gd(n0) n0³ (n² + Ω0²)^(−3/2) dn = Gd(n0) n0³ / Ω0² (closed form).
        let (gd, oc) = (256e-6, 0.005);
        let s = RoadSpectrum::iso(gd, 3.0).unwrap();
        let closed = gd * N0.powi(3) / (oc * oc);
        assert!((s.variance(oc) / closed - 1.0).abs() < 1e-6);
        let f = fit(&s, 8);
        assert!((f.target_variance / closed - 1.0).abs() < 1e-6);
        assert!((f.variance / closed - 1.0 - f.variance_error).abs() < 1e-5);
        assert!(f.variance_error.abs() < 0.02, "{}", f.variance_error);
        // w = 4 would be π/(4 Ω0³) n0⁴ Gd; check the quadrature on w = 2 (π/(2 Ω0)) too.
        let s2 = RoadSpectrum::iso(gd, 2.0).unwrap();
        assert!((s2.variance(oc) / (gd * N0 * N0 * PI / (2.0 * oc)) - 1.0).abs() < 1e-6);
        for w in [1.5, 2.5, 3.5] {
            let f = fit(&RoadSpectrum::iso(gd, w).unwrap(), 8);
            assert!(
                f.variance_error.abs() < 0.05,
                "w = {w}: {}",
                f.variance_error
            );
        }
    }
}
