//! Spectra of measured profiles (see the [module docs](crate::profile), "Analysis"): Welch PSD
//! and two-track coherence, ISO 8608 classification, the coherence cutoff fit.

use std::f64::consts::PI;

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use super::checks::{prof_err, ProfileWarning};
use super::record::Profile;
use crate::error::Result;
use crate::road::RoadClass;
use crate::spectrum::{iso_class_of, RoadSpectrum, N0};

/// ISO 8608's range of spatial frequencies, cycle/m.
pub const ISO_BAND: (f64, f64) = (0.011, 2.83);

impl Profile {
    /// Welch PSD of each track and, for two tracks, their cross-spectrum (module docs).
    /// `segment` is the segment length in samples (a power of two ≥ 16 and ≤ the record;
    /// `None`: the largest power of two giving at least 8 segments with 50 % overlap, at least
    /// 64 samples). The profile is used as given (call [`Profile::detrended`] first).
    pub fn welch(&self, segment: Option<usize>) -> Result<Psd> {
        let n = self.len();
        let seg = segment.unwrap_or_else(|| {
            // Largest power of two with at least 8 half-overlapping segments: s ≤ 2n/9.
            let mut s = 16usize;
            while 2 * s <= 2 * n / 9 {
                s *= 2;
            }
            s
        });
        if !seg.is_power_of_two() || seg < 16 || seg > n {
            return Err(prof_err(
                &self.source,
                format!("Welch segment {seg} must be a power of two between 16 and {n} samples"),
            ));
        }
        let hop = seg / 2;
        let n_seg = (n - seg) / hop + 1;
        let window: Vec<f64> = (0..seg)
            .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / seg as f64).cos())
            .collect();
        let u: f64 = window.iter().map(|w| w * w).sum();
        let mut planner = RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(seg);
        let nb = seg / 2 + 1;
        let nt = self.tracks.len();
        let mut auto = vec![vec![0.0; nb]; nt];
        let mut cross = vec![Complex::new(0.0, 0.0); nb];
        let mut input = fft.make_input_vec();
        let mut spec = vec![fft.make_output_vec(); nt];
        for k in 0..n_seg {
            let start = k * hop;
            for (t, track) in self.tracks.iter().enumerate() {
                let part = &track[start..start + seg];
                let mean = part.iter().sum::<f64>() / seg as f64;
                for (i, v) in part.iter().enumerate() {
                    input[i] = (v - mean) * window[i];
                }
                fft.process(&mut input, &mut spec[t])
                    .map_err(|e| prof_err(&self.source, format!("FFT failed: {e}")))?;
                for (b, c) in spec[t].iter().enumerate() {
                    auto[t][b] += c.norm_sqr();
                }
            }
            if nt == 2 {
                for b in 0..nb {
                    cross[b] += spec[0][b] * spec[1][b].conj();
                }
            }
        }
        // One-sided density: 2 |X|² dx / (U · segments), DC and Nyquist once.
        let scale = |b: usize| {
            let one = if b == 0 || b == nb - 1 { 1.0 } else { 2.0 };
            one * self.dx / (u * n_seg as f64)
        };
        let dn = 1.0 / (seg as f64 * self.dx);
        let n_freq: Vec<f64> = (0..nb).map(|b| b as f64 * dn).collect();
        let gd: Vec<Vec<f64>> = auto
            .iter()
            .map(|a| a.iter().enumerate().map(|(b, v)| v * scale(b)).collect())
            .collect();
        let cross = if nt == 2 {
            Some(
                cross
                    .iter()
                    .enumerate()
                    .map(|(b, c)| c * scale(b))
                    .collect(),
            )
        } else {
            None
        };
        Ok(Psd {
            n: n_freq,
            gd,
            cross,
            segments: n_seg,
            segment: seg,
            dx: self.dx,
            source: self.source.clone(),
        })
    }

    /// Detrend, Welch PSD (default segment), ISO classification and, for two tracks, the
    /// coherence and its fitted cutoff: the whole analysis of `suspension road analyze`.
    ///
    /// Errors: besides those of [`Profile::welch`] and [`Psd::classify`], a two-track profile
    /// with a constant (dead) track, whose zero PSD would halve the averaged class.
    pub fn analyze(&self) -> Result<ProfileAnalysis> {
        if let Some(ProfileWarning::DeadTrack { track, value }) = self
            .warnings
            .iter()
            .find(|w| matches!(w, ProfileWarning::DeadTrack { .. }))
        {
            return Err(prof_err(
                &self.source,
                format!(
                    "track `{track}` is constant ({value} m at every sample), a dead sensor? \
                     Averaged into the two-track analysis it would halve the PSD; remove its \
                     column to analyse the other track alone"
                ),
            ));
        }
        let psd = self.detrended().welch(None)?;
        let class = psd.classify()?;
        let coherence_cutoff = if self.tracks.len() == 2 {
            fit_coherence_cutoff(&psd.n, &psd.coherence().unwrap_or_default())
        } else {
            None
        };
        Ok(ProfileAnalysis {
            psd,
            classification: class,
            coherence_cutoff,
        })
    }
}

/// Welch estimate of a profile's spectra (see [`Profile::welch`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies `n_k = k Δn`, cycle/m, from 0 to the Nyquist frequency `1/(2 dx)`.
    pub n: Vec<f64>,
    /// One-sided `Gd(n_k)` per track, m³.
    pub gd: Vec<Vec<f64>>,
    /// One-sided cross-spectrum `S_LR(n_k)` of two tracks, m³.
    pub cross: Option<Vec<Complex<f64>>>,
    /// Number of segments averaged.
    pub segments: usize,
    /// Segment length, samples.
    pub segment: usize,
    /// Sample spacing, m.
    pub dx: f64,
    /// The profile's source, for errors.
    pub source: String,
}

/// ISO 8608 classification of a PSD (see [`Psd::classify`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Classification {
    /// The class of `gd_n0` ([`iso_class_of`]).
    pub class: RoadClass,
    /// Fitted `Gd(n0)`, m³, at `n0 = 0.1 cycle/m` (tracks averaged: the fit is to the mean
    /// of the tracks' PSDs).
    pub gd_n0: f64,
    /// Fitted waviness `w`.
    pub waviness: f64,
    /// Standard error of `ln Gd(n0)` (so `Gd(n0)` is known to a factor `e^{±se}`).
    pub ln_gd_n0_stderr: f64,
    /// Standard error of `w`.
    pub waviness_stderr: f64,
    /// The band used, cycle/m.
    pub band: (f64, f64),
    /// Third-octave band centres (cycle/m) and their mean `Gd`, the points fitted.
    pub bands: Vec<(f64, f64)>,
}

impl Classification {
    /// The ISO spectrum `Gd(n0)(n/n0)^(−w)` with the fitted values.
    pub fn spectrum(&self) -> Result<RoadSpectrum> {
        RoadSpectrum::iso(self.gd_n0, self.waviness)
    }
}

impl Psd {
    /// The mean of the tracks' PSDs.
    pub fn mean_gd(&self) -> Vec<f64> {
        let nt = self.gd.len() as f64;
        (0..self.n.len())
            .map(|b| self.gd.iter().map(|g| g[b]).sum::<f64>() / nt)
            .collect()
    }

    /// The real coherence `Re S_LR / √(S_LL S_RR)` per bin (`None` for one track; 0 where a
    /// PSD is 0).
    pub fn coherence(&self) -> Option<Vec<f64>> {
        let cross = self.cross.as_ref()?;
        Some(
            cross
                .iter()
                .enumerate()
                .map(|(b, c)| {
                    let d = (self.gd[0][b] * self.gd[1][b]).sqrt();
                    if d > 0.0 {
                        c.re / d
                    } else {
                        0.0
                    }
                })
                .collect(),
        )
    }

    /// The magnitude-squared coherence `|S_LR|² / (S_LL S_RR)` per bin (`None` for one track).
    pub fn msc(&self) -> Option<Vec<f64>> {
        let cross = self.cross.as_ref()?;
        Some(
            cross
                .iter()
                .enumerate()
                .map(|(b, c)| {
                    let d = self.gd[0][b] * self.gd[1][b];
                    if d > 0.0 {
                        c.norm_sqr() / d
                    } else {
                        0.0
                    }
                })
                .collect(),
        )
    }

    /// ISO 8608 classification (module docs): fit over the third-octave bands of
    /// [`ISO_BAND`] that the record resolves. Errors if fewer than 3 bands are available.
    pub fn classify(&self) -> Result<Classification> {
        let dn = self.n[1];
        let lo = ISO_BAND.0.max(2.0 * dn);
        let hi = ISO_BAND.1.min(0.5 * self.n[self.n.len() - 1]);
        let g = self.mean_gd();
        let mut bands = Vec::new();
        // Third-octave centres 1000^(k/30)·n0 (base-ten series), edges ×2^(∓1/6).
        let ratio = 10f64.powf(0.1);
        let edge = 2f64.powf(1.0 / 6.0);
        let k0 = ((lo / N0).ln() / ratio.ln()).floor() as i32 - 1;
        let k1 = ((hi / N0).ln() / ratio.ln()).ceil() as i32 + 1;
        for k in k0..=k1 {
            let c = N0 * ratio.powi(k);
            let (a, b) = (c / edge, c * edge);
            if a < lo || b > hi {
                continue;
            }
            let vals: Vec<f64> = self
                .n
                .iter()
                .zip(&g)
                .filter(|(&n, _)| n >= a && n < b)
                .map(|(_, &v)| v)
                .collect();
            if vals.is_empty() {
                continue;
            }
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            if mean > 0.0 {
                bands.push((c, mean));
            }
        }
        if bands.len() < 3 {
            return Err(prof_err(
                &self.source,
                format!(
                    "only {} third-octave bands between {lo:.4} and {hi:.4} cycle/m: the profile is too short or too coarse to classify (ISO 8608 uses {}-{} cycle/m)",
                    bands.len(),
                    ISO_BAND.0,
                    ISO_BAND.1
                ),
            ));
        }
        let pts: Vec<(f64, f64)> = bands
            .iter()
            .map(|&(c, v)| ((c / N0).ln(), v.ln()))
            .collect();
        let m = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / m;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / m;
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let slope = sxy / sxx;
        let icept = my - slope * mx;
        let ss: f64 = pts
            .iter()
            .map(|p| (p.1 - icept - slope * p.0).powi(2))
            .sum();
        let s2 = ss / (m - 2.0).max(1.0);
        let gd_n0 = icept.exp();
        Ok(Classification {
            class: iso_class_of(gd_n0).unwrap_or(RoadClass::H),
            gd_n0,
            waviness: -slope,
            ln_gd_n0_stderr: (s2 * (1.0 / m + mx * mx / sxx)).sqrt(),
            waviness_stderr: (s2 / sxx).sqrt(),
            band: (lo, hi),
            bands,
        })
    }
}

/// The `Ωc` (cycle/m) of `γ(n) = 1/(1 + (n/Ωc)²)` that best fits `coherence` at `n`: least
/// squares over the coherence averaged in third-octave bands (one point per band, as for the
/// classification, so that the many noisy high-frequency bins do not dominate) between the
/// second bin and 2.83 cycle/m; golden-section search in `ln Ωc` over 1e-4-1e2 cycle/m.
/// `None` if no band has a bin.
pub fn fit_coherence_cutoff(n: &[f64], coherence: &[f64]) -> Option<f64> {
    let lo = n.get(2).copied()?;
    let ratio = 10f64.powf(0.1);
    let edge = 2f64.powf(1.0 / 6.0);
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut k = ((lo / N0).ln() / ratio.ln()).floor() as i32;
    loop {
        let c = N0 * ratio.powi(k);
        k += 1;
        if c / edge > ISO_BAND.1 {
            break;
        }
        let vals: Vec<f64> = n
            .iter()
            .zip(coherence)
            .filter(|(&f, _)| f >= lo && f >= c / edge && f < c * edge)
            .map(|(_, &g)| g)
            .collect();
        if !vals.is_empty() {
            pts.push((c, vals.iter().sum::<f64>() / vals.len() as f64));
        }
    }
    if pts.is_empty() {
        return None;
    }
    let cost = |lc: f64| {
        let c = lc.exp();
        pts.iter()
            .map(|&(f, g)| {
                let r = f / c;
                (g - 1.0 / (1.0 + r * r)).powi(2)
            })
            .sum::<f64>()
    };
    // Coarse scan then golden section around the best point.
    let (a0, b0) = (1e-4f64.ln(), 1e2f64.ln());
    let steps = 200;
    let h = (b0 - a0) / steps as f64;
    let best = (0..=steps)
        .map(|i| a0 + h * i as f64)
        .min_by(|x, y| cost(*x).total_cmp(&cost(*y)))?;
    let (mut a, mut b) = (best - h, best + h);
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if cost(c) < cost(d) {
            b = d;
        } else {
            a = c;
        }
    }
    Some(((a + b) / 2.0).exp())
}

/// The result of [`Profile::analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileAnalysis {
    /// Welch PSD (and cross-spectrum) of the detrended profile.
    pub psd: Psd,
    /// ISO 8608 class, `Gd(n0)` and `w`.
    pub classification: Classification,
    /// Fitted coherence cutoff `Ωc` (two tracks).
    pub coherence_cutoff: Option<f64>,
}
