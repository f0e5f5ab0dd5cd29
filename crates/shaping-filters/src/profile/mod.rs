//! Measured road profiles: reading, detrending, Welch PSD and two-track coherence, ISO 8608
//! classification, and spectral synthesis of profiles from a known spectrum.
//!
//! # File format (CSV)
//!
//! Plain text, one sample per line, fields separated by commas (blanks around fields
//! ignored). Lines that are empty or start with `#` are comments. The first non-comment line
//! may be a header (it is one if its first field is not a number), e.g.
//! `distance_m,left_m,right_m`; header names become the track names (default `left`,
//! `right`, or `track` for one track). Every data line has the same number of fields, 2 or 3:
//!
//! | column | content | unit |
//! | --- | --- | --- |
//! | 1 | distance along the road, strictly increasing, uniformly spaced (within 1 % of the mean step) | m |
//! | 2 | elevation of the first (left) track | m |
//! | 3 | elevation of the second (right) track, optional | m |
//!
//! At least 64 samples are needed. A UTF-8 byte-order mark before the first line is ignored.
//! Each bad row is reported as [`FilterError::ProfileRow`] with the file, the line (1-based)
//! and the column (1-based): `road.csv:17: column 2: `abc` is not a number`.
//!
//! # Range checks
//!
//! A road profile is metres of elevation over metres of distance, so an elevation beyond
//! ±[`MAX_ELEVATION`] (1 km: a file in micrometres, or a wrong column) and a slope
//! `|Δz/Δx|` between neighbouring samples beyond [`MAX_SLOPE`] (10, a wall of 84°; a step
//! of 0.5 m over a 5 cm spacing) are errors naming the row and column. Finite values that
//! pass these checks but look like recording faults are warnings, returned as data in
//! [`Profile::warnings`] ([`ProfileWarning`]) for the caller to print:
//! - an isolated spike: a sample whose jumps from both neighbours (opposite signs) exceed
//!   [`SPIKE_SIGMAS`] (20) robust standard deviations `1.4826 · MAD` of the track's
//!   sample-to-sample differences;
//! - a dead track: a track of a two-track profile that is constant (e.g. all zero: a sensor
//!   that recorded nothing). [`Profile::analyze`] refuses such a profile, since the dead
//!   track's zero PSD would be averaged into the class.
//!
//! # Analysis
//!
//! - [`Profile::detrended`]: removes the least-squares line of each track (the survey's
//!   grade and offset).
//! - [`Profile::welch`]: Welch's averaged modified periodogram (Welch 1967, IEEE Trans. Audio
//!   Electroacoust. 15): segments of `2^k` samples, 50 % overlap, Hann window, each segment's
//!   mean removed, real FFT ([`realfft`]). The PSD is ISO 8608's one-sided `Gd(n)` in m³ at
//!   `n_k = k/(L_seg)` cycle/m, scaled so that `Σ Gd(n_k) Δn` is the variance; the two-track
//!   cross-spectrum gives the coherence `γ(n) = Re S_LR / √(S_LL S_RR)` (the real coherence the
//!   [`TwoTrackRoad::Correlated`](crate::TwoTrackRoad::Correlated) model is built from) and the
//!   magnitude-squared coherence `|S_LR|² / (S_LL S_RR)`.
//! - [`Psd::classify`]: ISO 8608 fit `Gd(n) = Gd(n0)(n/n0)^(−w)`: the PSD is averaged in
//!   third-octave bands (ISO 8608's smoothing) over `0.011-2.83` cycle/m (the standard's range,
//!   cut to the bins the record resolves: from 2 bins above zero to half the Nyquist
//!   frequency), and `ln Gd` is fitted by least squares against `ln(n/n0)`, one point per band;
//!   standard errors from the regression residuals. The class is [`iso_class_of`]`(Gd(n0))`.
//! - [`fit_coherence_cutoff`]: the `Ωc` of `γ = 1/(1 + (n/Ωc)²)` that best fits the estimated
//!   coherence (least squares over the bins with `n ≤ 2.83` cycle/m).
//!
//! # Synthesis
//!
//! [`synthesize`] draws a Gaussian, periodic profile of `N = 2^k` samples with the PSD `Gd(n)`
//! (and, for two tracks, the coherence `γ(n)`): independent normal Fourier coefficients of
//! variance `Gd(n_k) Δn` per bin (the spectral representation, Shinozuka & Deodatis 1991,
//! Appl. Mech. Rev. 44, with random amplitudes), a common and a difference part of PSDs
//! `Gd(1 ± γ)/2`, inverse real FFT. The random numbers come from the caller (`uniform`,
//! values in `[0, 1)`, e.g. a seeded `rand_chacha` generator), so runs are reproducible.
//!
//! # Layout
//!
//! One job per file: `checks` (range limits, warnings, error helpers), `record` (the
//! [`Profile`] type and its validation), `csv` (reading and writing the file format),
//! `spectra` (Welch PSD, coherence, ISO 8608 classification) and `synth` (spectral synthesis).
//! Every public item is re-exported here.

mod checks;
mod csv;
mod record;
mod spectra;
mod synth;
#[cfg(test)]
mod tests;

pub use checks::{ProfileWarning, MAX_ELEVATION, MAX_SLOPE, MIN_SAMPLES, SPIKE_SIGMAS};
pub use record::{detrend_linear, Profile};
pub use spectra::{fit_coherence_cutoff, Classification, ProfileAnalysis, Psd, ISO_BAND};
pub use synth::synthesize;
