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

use std::f64::consts::PI;
use std::path::Path;

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use crate::error::{FilterError, Result};
use crate::road::RoadClass;
use crate::spectrum::{iso_class_of, RoadSpectrum, N0};

/// ISO 8608's range of spatial frequencies, cycle/m.
pub const ISO_BAND: (f64, f64) = (0.011, 2.83);

/// Fewest samples a profile may have.
pub const MIN_SAMPLES: usize = 64;

/// Largest elevation magnitude accepted, m (module docs, "Range checks").
pub const MAX_ELEVATION: f64 = 1e3;

/// Largest slope `|Δz/Δx|` accepted between neighbouring samples (module docs).
pub const MAX_SLOPE: f64 = 10.0;

/// A sample whose jumps from both neighbours exceed this many robust standard deviations of
/// the sample-to-sample differences is reported as an isolated spike (module docs).
pub const SPIKE_SIGMAS: f64 = 20.0;

/// Something suspicious in a profile that is not an error (module docs, "Range checks").
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileWarning {
    /// An isolated spike.
    Spike {
        /// Track name.
        track: String,
        /// Line of the file (1-based), `None` for a profile not read from a file.
        line: Option<usize>,
        /// Sample index (0-based).
        sample: usize,
        /// Distance of the sample, m.
        distance: f64,
        /// Its elevation, m.
        elevation: f64,
        /// The smaller of its two jumps, in robust standard deviations of the differences.
        sigmas: f64,
    },
    /// A constant track of a two-track profile (e.g. all zero).
    DeadTrack {
        /// Track name.
        track: String,
        /// Its one value, m.
        value: f64,
    },
}

impl std::fmt::Display for ProfileWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProfileWarning::Spike {
                track,
                line,
                sample,
                distance,
                elevation,
                sigmas,
            } => {
                match line {
                    Some(l) => write!(f, "line {l}")?,
                    None => write!(f, "sample {sample}")?,
                }
                write!(
                    f,
                    " (x = {distance} m), track `{track}`: elevation {elevation} m is an isolated \
                     spike, {sigmas:.0} robust standard deviations of the sample-to-sample \
                     differences from both neighbours (a recording fault? it drives the \
                     suspension like a kerb)"
                )
            }
            ProfileWarning::DeadTrack { track, value } => write!(
                f,
                "track `{track}` is constant ({value} m at every sample): a dead sensor? It \
                 feeds a flat road to its wheels"
            ),
        }
    }
}

/// Median of `v` (sorted in place; `v` not empty).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The warnings of a profile's tracks (module docs); `lines[k]` is the file line of sample `k`.
fn find_warnings(p: &Profile, lines: Option<&[usize]>) -> Vec<ProfileWarning> {
    let mut out = Vec::new();
    for (name, z) in p.names.iter().zip(&p.tracks) {
        let (lo, hi) = z
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if p.tracks.len() == 2 && lo == hi {
            out.push(ProfileWarning::DeadTrack {
                track: name.clone(),
                value: lo,
            });
            continue;
        }
        let d: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
        let mut tmp = d.clone();
        let med = median(&mut tmp);
        let mut dev: Vec<f64> = d.iter().map(|v| (v - med).abs()).collect();
        let sigma = 1.4826 * median(&mut dev);
        if sigma.is_nan() || sigma <= 0.0 {
            continue;
        }
        for k in 1..z.len() - 1 {
            let (up, down) = ((d[k - 1] - med) / sigma, (d[k] - med) / sigma);
            if up.signum() != down.signum() && up.abs().min(down.abs()) > SPIKE_SIGMAS {
                out.push(ProfileWarning::Spike {
                    track: name.clone(),
                    line: lines.map(|l| l[k]),
                    sample: k,
                    distance: p.x0 + k as f64 * p.dx,
                    elevation: z[k],
                    sigmas: up.abs().min(down.abs()),
                });
            }
        }
    }
    out
}

/// A road profile: uniformly spaced samples of one or two tracks' elevation.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Where it came from (file name, or `"profile"`), used in error messages.
    pub source: String,
    /// Sample spacing, m.
    pub dx: f64,
    /// Distance of the first sample, m.
    pub x0: f64,
    /// Track names (`left`, `right`, or the header's).
    pub names: Vec<String>,
    /// Elevations per track, m, all of the same length.
    pub tracks: Vec<Vec<f64>>,
    /// Suspicious but accepted content (isolated spikes, a dead track), for the caller to
    /// report (module docs, "Range checks"); empty for a clean profile.
    pub warnings: Vec<ProfileWarning>,
}

fn row_err(file: &str, line: usize, column: usize, reason: impl Into<String>) -> FilterError {
    FilterError::ProfileRow {
        file: file.into(),
        line,
        column,
        reason: reason.into(),
    }
}

fn prof_err(file: &str, reason: impl Into<String>) -> FilterError {
    FilterError::Profile {
        file: file.into(),
        reason: reason.into(),
    }
}

impl Profile {
    /// A profile from samples (`dx` > 0 m, one or two tracks of equal length ≥
    /// [`MIN_SAMPLES`], finite values within the range checks of the module docs); its
    /// [`Profile::warnings`] are filled in.
    pub fn new(dx: f64, tracks: Vec<Vec<f64>>) -> Result<Self> {
        let names = default_names(tracks.len());
        let mut p = Profile {
            source: "profile".into(),
            dx,
            x0: 0.0,
            names,
            tracks,
            warnings: Vec::new(),
        };
        p.validate()?;
        p.warnings = find_warnings(&p, None);
        Ok(p)
    }

    fn validate(&self) -> Result<()> {
        let f = &self.source;
        if !(self.dx.is_finite() && self.dx > 0.0) {
            return Err(prof_err(
                f,
                format!("sample spacing {} must be finite and > 0", self.dx),
            ));
        }
        if self.tracks.is_empty() || self.tracks.len() > 2 {
            return Err(prof_err(
                f,
                format!("{} tracks; give one or two", self.tracks.len()),
            ));
        }
        let n = self.tracks[0].len();
        if self.tracks.iter().any(|t| t.len() != n) {
            return Err(prof_err(f, "tracks of different lengths"));
        }
        if n < MIN_SAMPLES {
            return Err(prof_err(
                f,
                format!("{n} samples; at least {MIN_SAMPLES} are needed"),
            ));
        }
        if self.tracks.iter().flatten().any(|v| !v.is_finite()) {
            return Err(prof_err(f, "an elevation is not finite"));
        }
        for (name, z) in self.names.iter().zip(&self.tracks) {
            if let Some(k) = z.iter().position(|v| v.abs() > MAX_ELEVATION) {
                return Err(prof_err(
                    f,
                    format!("track `{name}`, sample {k}: {}", elevation_reason(z[k])),
                ));
            }
            if let Some(k) = (1..n).find(|&k| ((z[k] - z[k - 1]) / self.dx).abs() > MAX_SLOPE) {
                return Err(prof_err(
                    f,
                    format!(
                        "track `{name}`, sample {k}: {}",
                        slope_reason(z[k] - z[k - 1], self.dx)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Reads a profile file (format in the [module docs](self)).
    pub fn read_csv(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| prof_err(&name, format!("cannot read the profile: {e}")))?;
        Self::parse_csv(&text, &name)
    }

    /// Parses profile text; `file` names it in errors.
    pub fn parse_csv(text: &str, file: &str) -> Result<Self> {
        // A byte-order mark (Excel's "CSV UTF-8") would make the first field of a header-less
        // file unparsable and the first sample a header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines: Vec<usize> = Vec::new();
        let mut names: Option<Vec<String>> = None;
        let mut cols: Option<usize> = None;
        let mut x: Vec<f64> = Vec::new();
        let mut tracks: Vec<Vec<f64>> = Vec::new();
        let mut seen_data_or_header = false;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let t = raw.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = t.split(',').map(str::trim).collect();
            if !seen_data_or_header {
                seen_data_or_header = true;
                if fields[0].parse::<f64>().is_err() {
                    if !(2..=3).contains(&fields.len()) {
                        return Err(row_err(
                            file,
                            line,
                            fields.len().min(4),
                            format!(
                                "header has {} fields; expected distance and one or two tracks",
                                fields.len()
                            ),
                        ));
                    }
                    names = Some(fields[1..].iter().map(|s| s.to_string()).collect());
                    cols = Some(fields.len());
                    continue;
                }
            }
            let ncol = *cols.get_or_insert(fields.len());
            if !(2..=3).contains(&ncol) {
                return Err(row_err(
                    file,
                    line,
                    ncol.min(4),
                    format!("{ncol} fields; expected distance and one or two track elevations"),
                ));
            }
            if fields.len() != ncol {
                return Err(row_err(
                    file,
                    line,
                    fields.len().min(ncol) + 1,
                    format!("{} fields where the file has {ncol}", fields.len()),
                ));
            }
            if tracks.is_empty() {
                tracks = vec![Vec::new(); ncol - 1];
            }
            let mut vals = [0.0; 3];
            for (c, f) in fields.iter().enumerate() {
                let v: f64 = f
                    .parse()
                    .map_err(|_| row_err(file, line, c + 1, format!("`{f}` is not a number")))?;
                if !v.is_finite() {
                    return Err(row_err(file, line, c + 1, format!("`{f}` is not finite")));
                }
                if c > 0 && v.abs() > MAX_ELEVATION {
                    return Err(row_err(file, line, c + 1, elevation_reason(v)));
                }
                vals[c] = v;
            }
            if let Some(&prev) = x.last() {
                if vals[0] <= prev {
                    return Err(row_err(
                        file,
                        line,
                        1,
                        format!(
                            "distance {} is not greater than the previous one, {prev}",
                            vals[0]
                        ),
                    ));
                }
            }
            for (t, track) in tracks.iter().enumerate() {
                if let (Some(&x0), Some(&z0)) = (x.last(), track.last()) {
                    let dz = vals[t + 1] - z0;
                    if (dz / (vals[0] - x0)).abs() > MAX_SLOPE {
                        return Err(row_err(file, line, t + 2, slope_reason(dz, vals[0] - x0)));
                    }
                }
            }
            x.push(vals[0]);
            lines.push(line);
            for (t, track) in tracks.iter_mut().enumerate() {
                track.push(vals[t + 1]);
            }
        }
        if x.len() < MIN_SAMPLES {
            return Err(prof_err(
                file,
                format!("{} samples; at least {MIN_SAMPLES} are needed", x.len()),
            ));
        }
        let dx = (x[x.len() - 1] - x[0]) / (x.len() - 1) as f64;
        // Uniform spacing: report the first step off by more than 1 %; the line is found again
        // by counting data lines.
        if let Some(k) = (1..x.len()).find(|&k| ((x[k] - x[k - 1]) / dx - 1.0).abs() > 0.01) {
            let line = data_line(text, k);
            return Err(row_err(
                file,
                line,
                1,
                format!(
                    "step {} m differs from the mean spacing {dx} m by more than 1 % (resample the profile uniformly)",
                    x[k] - x[k - 1]
                ),
            ));
        }
        let n_tracks = tracks.len();
        let mut p = Profile {
            source: file.into(),
            dx,
            x0: x[0],
            names: names.unwrap_or_else(|| default_names(n_tracks)),
            tracks,
            warnings: Vec::new(),
        };
        p.validate()?;
        p.warnings = find_warnings(&p, Some(&lines));
        Ok(p)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.tracks[0].len()
    }

    /// Whether there are no samples (never, for a valid profile).
    pub fn is_empty(&self) -> bool {
        self.tracks[0].is_empty()
    }

    /// Length of the record, m (`len · dx`).
    pub fn length(&self) -> f64 {
        self.len() as f64 * self.dx
    }

    /// The profile as CSV text in the format [`Profile::parse_csv`] reads, with a header.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("distance_m");
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for i in 0..self.len() {
            s.push_str(&format!("{:.4}", self.x0 + i as f64 * self.dx));
            for t in &self.tracks {
                s.push_str(&format!(",{:.6e}", t[i]));
            }
            s.push('\n');
        }
        s
    }

    /// The profile with each track's least-squares line removed.
    pub fn detrended(&self) -> Profile {
        let mut p = self.clone();
        for t in &mut p.tracks {
            detrend_linear(t);
        }
        p
    }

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

fn elevation_reason(v: f64) -> String {
    format!(
        "elevation {v} m is beyond ±{MAX_ELEVATION} m (profiles are in metres; a file in mm or \
         µm, or a wrong column?)"
    )
}

fn slope_reason(dz: f64, dx: f64) -> String {
    format!(
        "the elevation changes by {dz} m over {dx} m from the previous sample, a slope beyond \
         {MAX_SLOPE} (not a road surface; a recording fault or a unit mix-up?)"
    )
}

/// Line number (1-based) of the `k`-th data line (0-based) of `text`.
fn data_line(text: &str, k: usize) -> usize {
    let mut count = 0;
    let mut header_checked = false;
    for (i, raw) in text.lines().enumerate() {
        let t = raw.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if !header_checked {
            header_checked = true;
            if t.split(',')
                .next()
                .unwrap_or("")
                .trim()
                .parse::<f64>()
                .is_err()
            {
                continue;
            }
        }
        if count == k {
            return i + 1;
        }
        count += 1;
    }
    0
}

fn default_names(n: usize) -> Vec<String> {
    match n {
        1 => vec!["track".into()],
        _ => vec!["left".into(), "right".into()],
    }
}

/// Removes the least-squares line `a + b i` from `v`.
pub fn detrend_linear(v: &mut [f64]) {
    let n = v.len() as f64;
    if v.len() < 2 {
        return;
    }
    let mx = (n - 1.0) / 2.0;
    let my = v.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in v.iter().enumerate() {
        let dx = i as f64 - mx;
        sxy += dx * (y - my);
        sxx += dx * dx;
    }
    let b = sxy / sxx;
    for (i, y) in v.iter_mut().enumerate() {
        *y -= my + b * (i as f64 - mx);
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

/// Draws a profile of `samples` (a power of two ≥ [`MIN_SAMPLES`]) at spacing `dx` (m) with
/// the PSD `spectrum` (regularized with `cutoff`, cycle/m) and, if `coherence` is given, two
/// tracks with that coherence `γ(n) ∈ [−1, 1]` (module docs). `uniform` returns uniform
/// numbers in `[0, 1)`.
pub fn synthesize(
    spectrum: &RoadSpectrum,
    cutoff: f64,
    samples: usize,
    dx: f64,
    coherence: Option<&dyn Fn(f64) -> f64>,
    uniform: &mut dyn FnMut() -> f64,
) -> Result<Profile> {
    spectrum.validate()?;
    if !samples.is_power_of_two() || samples < MIN_SAMPLES {
        return Err(prof_err(
            "synthesis",
            format!("{samples} samples: use a power of two ≥ {MIN_SAMPLES}"),
        ));
    }
    if !(dx.is_finite() && dx > 0.0) {
        return Err(prof_err(
            "synthesis",
            format!("spacing {dx} must be finite and > 0"),
        ));
    }
    let dn = 1.0 / (samples as f64 * dx);
    let nb = samples / 2 + 1;
    let mut normal = || {
        // Box–Muller.
        let u1 = (1.0 - uniform()).max(f64::MIN_POSITIVE);
        let u2 = uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    };
    let mut planner = RealFftPlanner::<f64>::new();
    let ifft = planner.plan_fft_inverse(samples);
    let mut draw = |weight: &dyn Fn(f64) -> f64| -> Result<Vec<f64>> {
        let mut spec = ifft.make_input_vec();
        for (k, c) in spec.iter_mut().enumerate().take(nb - 1).skip(1) {
            let n = k as f64 * dn;
            let var = spectrum.gd(n, cutoff) * dn * weight(n);
            let sd = var.max(0.0).sqrt();
            // x_j = 2 Re(X_k e^{iθ}) = a cos θ + b sin θ with X_k = (a − i b)/2.
            *c = Complex::new(0.5 * sd * normal(), -0.5 * sd * normal());
        }
        let mut out = ifft.make_output_vec();
        ifft.process(&mut spec, &mut out)
            .map_err(|e| prof_err("synthesis", format!("FFT failed: {e}")))?;
        Ok(out)
    };
    let tracks = match coherence {
        None => vec![draw(&|_| 1.0)?],
        Some(g) => {
            let c = draw(&|n| (1.0 + g(n).clamp(-1.0, 1.0)) / 2.0)?;
            let d = draw(&|n| (1.0 - g(n).clamp(-1.0, 1.0)) / 2.0)?;
            vec![
                c.iter().zip(&d).map(|(a, b)| a + b).collect(),
                c.iter().zip(&d).map(|(a, b)| a - b).collect(),
            ]
        }
    };
    Profile::new(dx, tracks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rng(seed: u64) -> impl FnMut() -> f64 {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        move || r.random::<f64>()
    }

    fn csv(rows: usize, f: impl Fn(usize) -> String) -> String {
        let mut s = String::from("# a survey\ndistance_m,left_m,right_m\n");
        for i in 0..rows {
            s.push_str(&f(i));
            s.push('\n');
        }
        s
    }

    #[test]
    fn csv_reads_header_comments_and_two_tracks() {
        let text = csv(100, |i| {
            format!("{}, {}, {}", i as f64 * 0.1, 1e-3 * i as f64, -1e-3)
        });
        let p = Profile::parse_csv(&text, "r.csv").unwrap();
        assert_eq!(p.len(), 100);
        assert!((p.dx - 0.1).abs() < 1e-12);
        assert_eq!(p.names, vec!["left_m", "right_m"]);
        assert_eq!(p.tracks[1][5], -1e-3);
        let one: String = (0..80)
            .map(|i| format!("{},{}\n", i as f64 * 0.25, 0.0))
            .collect();
        let p = Profile::parse_csv(&one, "one.csv").unwrap();
        assert_eq!((p.tracks.len(), p.names[0].as_str()), (1, "track"));
        // Round trip through the writer.
        let q = Profile::parse_csv(&p.to_csv(), "w").unwrap();
        assert_eq!(q.len(), p.len());
    }

    #[test]
    fn each_bad_row_names_file_line_and_column() {
        let base = |i: usize| format!("{},0.001,0.002", i as f64 * 0.1);
        let err = |text: String| Profile::parse_csv(&text, "r.csv").unwrap_err();
        // Data line i is file line i + 3 (comment, header).
        let e = err(csv(
            100,
            |i| if i == 10 { "1.0,abc,0".into() } else { base(i) },
        ));
        assert_eq!(
            e,
            FilterError::ProfileRow {
                file: "r.csv".into(),
                line: 13,
                column: 2,
                reason: "`abc` is not a number".into()
            }
        );
        assert_eq!(e.to_string(), "r.csv:13: column 2: `abc` is not a number");
        let e = err(csv(
            100,
            |i| if i == 4 { "0.4,0.0".into() } else { base(i) },
        ));
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 7,
                    column: 3,
                    ..
                }
            ),
            "{e}"
        );
        let e = err(csv(
            100,
            |i| if i == 7 { "0.5,0,0".into() } else { base(i) },
        ));
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 10,
                    column: 1,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("not greater"), "{e}");
        let e = err(csv(
            100,
            |i| if i == 20 { "2.05,0,0".into() } else { base(i) },
        ));
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 23,
                    column: 1,
                    ..
                }
            ),
            "{e}"
        );
        let e = err(csv(
            100,
            |i| if i == 3 { "0.3,inf,0".into() } else { base(i) },
        ));
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 6,
                    column: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = err(csv(10, base));
        assert!(e.to_string().contains("at least 64"), "{e}");
        let e = err(csv(100, |i| format!("{},0,0,0", i)));
        assert!(matches!(e, FilterError::ProfileRow { line: 3, .. }), "{e}");
        let e = Profile::read_csv(Path::new("/nonexistent/road.csv")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/nonexistent/road.csv: cannot read"),
            "{e}"
        );
    }

    #[test]
    fn detrend_removes_a_line() {
        let mut v: Vec<f64> = (0..50).map(|i| 3.0 + 0.2 * i as f64).collect();
        detrend_linear(&mut v);
        assert!(v.iter().all(|x| x.abs() < 1e-12));
    }

    #[test]
    fn welch_of_white_noise_is_flat_at_twice_the_variance_times_dx() {
        let mut u = rng(1);
        let dx = 0.05;
        let sigma = 2e-3;
        let n = 1 << 15;
        let track: Vec<f64> = (0..n).map(|_| sigma * (u() - 0.5) * 12f64.sqrt()).collect();
        let p = Profile::new(dx, vec![track]).unwrap();
        let psd = p.welch(Some(1024)).unwrap();
        let mean = psd.gd[0][1..512].iter().sum::<f64>() / 511.0;
        // One-sided density of white noise: 2 σ² dx; the mean over 511 bins of 63 segments has
        // a relative standard error well below 1 %.
        assert!(
            (mean / (2.0 * sigma * sigma * dx) - 1.0).abs() < 0.03,
            "{mean}"
        );
        assert!(p.welch(Some(1000)).is_err());
        assert!(p.welch(Some(1 << 16)).is_err());
    }

    #[test]
    fn synthesized_profiles_recover_class_waviness_and_variance() {
        for (w, seed) in [(2.0, 11), (2.5, 12), (3.0, 13), (1.8, 14)] {
            let truth = RoadSpectrum::iso(256e-6, w).unwrap(); // class C
            let p = synthesize(&truth, 0.001, 1 << 16, 0.05, None, &mut rng(seed)).unwrap();
            let c = p.analyze().unwrap().classification;
            assert_eq!(c.class, RoadClass::C, "w = {w}: {c:?}");
            assert!(
                (c.waviness - w).abs() < 4.0 * c.waviness_stderr + 0.02,
                "w = {w}: {} ± {}",
                c.waviness,
                c.waviness_stderr
            );
            assert!(
                (c.gd_n0 / 256e-6).ln().abs() < 4.0 * c.ln_gd_n0_stderr + 0.03,
                "w = {w}: {} ± {}",
                c.gd_n0,
                c.ln_gd_n0_stderr
            );
            assert!(c.waviness_stderr < 0.05, "{}", c.waviness_stderr);
        }
    }

    #[test]
    fn synthesized_two_tracks_recover_the_coherence() {
        let truth = RoadSpectrum::iso(64e-6, 2.0).unwrap();
        let oc = 0.2;
        let gamma = move |n: f64| 1.0 / (1.0 + (n / oc) * (n / oc));
        let p = synthesize(&truth, 0.001, 1 << 16, 0.05, Some(&gamma), &mut rng(5)).unwrap();
        let a = p.analyze().unwrap();
        let coh = a.psd.coherence().unwrap();
        let k = a.psd.segments as f64;
        // Averages over 16 bins: standard error ≈ (1 − γ²)/√(16 K) per average (Bendat &
        // Piersol's for the coherence estimate), allow 4 of them plus the leakage of the window.
        for start in (4..400).step_by(16) {
            let bins = start..start + 16;
            let est = bins.clone().map(|b| coh[b]).sum::<f64>() / 16.0;
            let tru = bins.clone().map(|b| gamma(a.psd.n[b])).sum::<f64>() / 16.0;
            let se = (1.0 - tru * tru) / (16.0 * k).sqrt();
            assert!(
                (est - tru).abs() < 4.0 * se + 0.01,
                "n = {}: {est} vs {tru}",
                a.psd.n[start]
            );
        }
        // The fitted Ωc over 10 records (3.3 km each, 15 segments): measured spread 2.4 %
        // (one record of 11 is 13 % off), mean 2.6 % low (window leakage); each within 15 %,
        // the mean within 5 %.
        let mut fits = vec![a.coherence_cutoff.unwrap()];
        for seed in 20..30 {
            let p = synthesize(&truth, 0.001, 1 << 16, 0.05, Some(&gamma), &mut rng(seed)).unwrap();
            fits.push(p.analyze().unwrap().coherence_cutoff.unwrap());
        }
        assert!(fits.iter().all(|f| (f / oc - 1.0).abs() < 0.15), "{fits:?}");
        let mean = fits.iter().sum::<f64>() / fits.len() as f64;
        assert!((mean / oc - 1.0).abs() < 0.05, "{fits:?}");
        // Each track keeps the class.
        assert_eq!(a.classification.class, RoadClass::B);
        // Independent tracks: the coherence scatters about 0.
        let q = synthesize(&truth, 0.001, 1 << 15, 0.05, Some(&|_| 0.0), &mut rng(6)).unwrap();
        let c = q.analyze().unwrap().psd.coherence().unwrap();
        let mean = c[2..1000].iter().sum::<f64>() / 998.0;
        assert!(mean.abs() < 0.03, "{mean}");
    }

    #[test]
    fn synthesized_variance_is_the_spectrum_variance() {
        let truth = RoadSpectrum::iso(256e-6, 2.5).unwrap();
        let n = 1 << 14;
        let dx = 0.1;
        // Variance of the periodic record over many seeds against Σ Gd(n_k) Δn.
        let dn = 1.0 / (n as f64 * dx);
        let expect: f64 = (1..n / 2)
            .map(|k| truth.gd(k as f64 * dn, 0.005) * dn)
            .sum();
        let runs = 40;
        let mut mean = 0.0;
        for seed in 0..runs {
            let p = synthesize(&truth, 0.005, n, dx, None, &mut rng(100 + seed)).unwrap();
            let t = &p.tracks[0];
            mean += t.iter().map(|v| v * v).sum::<f64>() / n as f64 / runs as f64;
        }
        // The low bins dominate; 40 runs give a few % standard error.
        assert!((mean / expect - 1.0).abs() < 0.15, "{mean} vs {expect}");
    }

    /// A rough, seeded one- or two-track road (mm-scale noise) as CSV rows at 0.1 m.
    fn noisy(rows: usize, seed: u64, edit: impl Fn(usize, f64) -> String) -> String {
        let mut u = rng(seed);
        let mut s = String::from("distance_m,left_m,right_m\n");
        for i in 0..rows {
            let (l, r) = (1e-3 * (u() - 0.5), 1e-3 * (u() - 0.5));
            s.push_str(&edit(i, l));
            if !s.ends_with('\n') {
                s.push_str(&format!(",{r}\n"));
            }
        }
        s
    }

    /// Issue 22 item 14: a byte-order mark before a header-less file made the first sample a
    /// "header" (its first field `\u{feff}0` is no number): 99 samples from 100 rows.
    #[test]
    fn a_byte_order_mark_does_not_eat_the_first_row() {
        let rows: String = (0..100)
            .map(|i| format!("{},{}\n", i as f64 * 0.1, 1e-3 * ((i * 7) % 5) as f64))
            .collect();
        let p = Profile::parse_csv(&format!("\u{feff}{rows}"), "bom.csv").unwrap();
        assert_eq!(p.len(), 100);
        assert_eq!(p.x0, 0.0);
        assert_eq!(p.names, vec!["track"]);
        // With a header too, the header is still the header.
        let p = Profile::parse_csv(&format!("\u{feff}x,z\n{rows}"), "bom.csv").unwrap();
        assert_eq!((p.len(), p.names[0].as_str()), (100, "z"));
    }

    /// Issue 22 item 7: elevations near 1e300 m were accepted (inf/NaN tables with exit 0);
    /// beyond ±MAX_ELEVATION they are an error naming the line and column.
    #[test]
    fn non_physical_elevations_are_rejected_with_the_row() {
        let text = noisy(100, 1, |i, l| {
            if i == 20 {
                format!("{},1e300", i as f64 * 0.1)
            } else {
                format!("{},{l}", i as f64 * 0.1)
            }
        });
        let e = Profile::parse_csv(&text, "big.csv").unwrap_err();
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 22,
                    column: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("beyond ±1000 m"), "{e}");
        // A 1e6 m spike (kilometres of suspension travel before the fix).
        let text = noisy(100, 2, |i, l| {
            format!("{},{}", i as f64 * 0.1, if i == 50 { 1e6 } else { l })
        });
        let e = Profile::parse_csv(&text, "spike.csv").unwrap_err();
        assert!(matches!(e, FilterError::ProfileRow { line: 52, .. }), "{e}");
        // Profile::new applies the same bound.
        let mut t = vec![0.0; 100];
        t[3] = -2e3;
        assert!(Profile::new(0.1, vec![t]).is_err());
    }

    /// Issue 22 item 7: a slope |Δz/Δx| beyond MAX_SLOPE (here 2 m over 0.1 m) names the row
    /// and the track's column; a steep but physical grade passes.
    #[test]
    fn non_physical_slopes_are_rejected_with_the_row() {
        let text = noisy(100, 3, |i, l| {
            let r = if i >= 30 { 2.0 } else { 0.0 };
            format!("{},{l},{r}\n", i as f64 * 0.1)
        });
        let e = Profile::parse_csv(&text, "step.csv").unwrap_err();
        assert!(
            matches!(
                e,
                FilterError::ProfileRow {
                    line: 32,
                    column: 3,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("slope beyond 10"), "{e}");
        // A 30 % grade is a road.
        let text = noisy(100, 3, |i, l| {
            format!("{},{}", i as f64 * 0.1, 0.03 * i as f64 + l)
        });
        let p = Profile::parse_csv(&text, "grade.csv").unwrap();
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    }

    /// Issue 22 item 7: an isolated spike within the bounds (0.4 m on a mm-rough road) is a
    /// warning as data, with its line, track and size; a clean record has none.
    #[test]
    fn isolated_spikes_are_warnings_with_their_line() {
        let text = noisy(200, 4, |i, l| {
            format!("{},{}", i as f64 * 0.1, if i == 77 { 0.4 } else { l })
        });
        let p = Profile::parse_csv(&text, "s.csv").unwrap();
        assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
        match &p.warnings[0] {
            ProfileWarning::Spike {
                track,
                line,
                sample,
                elevation,
                sigmas,
                ..
            } => {
                assert_eq!((track.as_str(), *line, *sample), ("left_m", Some(79), 77));
                assert_eq!(*elevation, 0.4);
                assert!(*sigmas > SPIKE_SIGMAS, "{sigmas}");
            }
            w => panic!("unexpected {w:?}"),
        }
        assert!(p.warnings[0].to_string().starts_with("line 79 "));
        let clean = Profile::parse_csv(
            &noisy(200, 4, |i, l| format!("{},{l}", i as f64 * 0.1)),
            "c.csv",
        )
        .unwrap();
        assert!(clean.warnings.is_empty(), "{:?}", clean.warnings);
    }

    /// Issue 22 item 14: a dead (all-zero) track of a two-track profile was averaged into the
    /// analysis, halving the class's Gd; now a warning naming the track, and `analyze`
    /// refuses it.
    #[test]
    fn a_dead_track_is_named_and_not_averaged_in() {
        let text = noisy(512, 5, |i, l| format!("{},{l},0\n", i as f64 * 0.1));
        let p = Profile::parse_csv(&text, "dead.csv").unwrap();
        assert_eq!(
            p.warnings,
            vec![ProfileWarning::DeadTrack {
                track: "right_m".into(),
                value: 0.0
            }]
        );
        let e = p.analyze().unwrap_err().to_string();
        assert!(e.contains("track `right_m` is constant"), "{e}");
        // The live track alone analyses.
        let one = Profile::new(p.dx, vec![p.tracks[0].clone()]).unwrap();
        assert!(one.warnings.is_empty());
        assert!(one.analyze().is_ok());
    }
}
