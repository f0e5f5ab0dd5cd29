//! The profile file format (see the [module docs](crate::profile), "File format"): reading
//! with per-row errors.

use std::path::Path;

use super::checks::{
    elevation_reason, find_warnings, prof_err, row_err, slope_reason, MAX_ELEVATION, MAX_SLOPE,
    MIN_SAMPLES,
};
use super::record::{default_names, Profile};
use crate::error::Result;

impl Profile {
    /// Reads a profile file (format in the [module docs](crate::profile)).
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
        p.warnings = find_warnings(&p.names, &p.tracks, p.x0, p.dx, Some(&lines));
        Ok(p)
    }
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
