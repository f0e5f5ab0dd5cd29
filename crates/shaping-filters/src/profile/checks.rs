//! Range checks and warnings of road profiles (see the [module docs](crate::profile), "Range
//! checks"): the limits, the suspicious-but-accepted content ([`ProfileWarning`]) and the
//! error constructors shared by the reader and the analysis.

use crate::error::FilterError;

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
pub(super) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The warnings of a profile's tracks `tracks` named `names`, sampled at `x0 + k dx` (module
/// docs); `lines[k]` is the file line of sample `k`.
pub(super) fn find_warnings(
    names: &[String],
    tracks: &[Vec<f64>],
    x0: f64,
    dx: f64,
    lines: Option<&[usize]>,
) -> Vec<ProfileWarning> {
    let mut out = Vec::new();
    for (name, z) in names.iter().zip(tracks) {
        let (lo, hi) = z
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if tracks.len() == 2 && lo == hi {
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
                    distance: x0 + k as f64 * dx,
                    elevation: z[k],
                    sigmas: up.abs().min(down.abs()),
                });
            }
        }
    }
    out
}

pub(super) fn row_err(
    file: &str,
    line: usize,
    column: usize,
    reason: impl Into<String>,
) -> FilterError {
    FilterError::ProfileRow {
        file: file.into(),
        line,
        column,
        reason: reason.into(),
    }
}

pub(super) fn prof_err(file: &str, reason: impl Into<String>) -> FilterError {
    FilterError::Profile {
        file: file.into(),
        reason: reason.into(),
    }
}

pub(super) fn elevation_reason(v: f64) -> String {
    format!(
        "elevation {v} m is beyond ±{MAX_ELEVATION} m (profiles are in metres; a file in mm or \
         µm, or a wrong column?)"
    )
}

pub(super) fn slope_reason(dz: f64, dx: f64) -> String {
    format!(
        "the elevation changes by {dz} m over {dx} m from the previous sample, a slope beyond \
         {MAX_SLOPE} (not a road surface; a recording fault or a unit mix-up?)"
    )
}
