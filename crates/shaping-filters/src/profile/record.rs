//! The [`Profile`] type: uniformly spaced samples of one or two tracks, its validation, size and
//! detrending.

use super::checks::{
    elevation_reason, find_warnings, prof_err, slope_reason, ProfileWarning, MAX_ELEVATION,
    MAX_SLOPE, MIN_SAMPLES,
};
use crate::error::Result;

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
        p.warnings = find_warnings(&p.names, &p.tracks, p.x0, p.dx, None);
        Ok(p)
    }

    pub(super) fn validate(&self) -> Result<()> {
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
}

pub(super) fn default_names(n: usize) -> Vec<String> {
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
