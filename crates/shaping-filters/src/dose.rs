//! Time-domain comfort and exceedance metrics of sampled signals (ISO 2631-1:1997).
//!
//! A signal is `N` samples `a_k = a(k Δt)`, `k = 0 … N−1`, standing for the duration
//! `T = N Δt` (each sample holds for one step, the rectangle rule). For a signal sampled
//! densely compared with its bandwidth the sums below equal the integrals to the rule's
//! error; for a sinusoid sampled over whole periods with more than four samples per period
//! they are exact (the discrete sums of `sin²` and `sin⁴` over a period are `N/2` and `3N/8`).
//!
//! - [`rms`]: `(Σ a_k² / N)^{1/2}`, ISO 2631-1 6.2.1 eq. (1) on the weighted acceleration.
//! - [`vibration_dose_value`]: the fourth-power dose `VDV = (Σ a_k⁴ Δt)^{1/4}` in
//!   `m/s^1.75` (ISO 2631-1 6.3.2 eq. (5)), which weighs peaks more than the RMS.
//! - [`crest_factor`]: `max |a_k| / rms` (ISO 2631-1 6.2.1: the basic RMS method applies
//!   up to a crest factor of 9); `√2` for a sinusoid, about 3-4 for a long Gaussian record.
//! - [`exceedance_fraction`]: the fraction of samples strictly above a threshold (e.g. a
//!   tyre's lift-off, `−F_dyn > F_static`).
//!
//! For a stationary Gaussian signal of RMS `σ`, `E[a⁴] = 3σ⁴`, so the dose grows as
//! `VDV ≈ 3^{1/4} σ T^{1/4}` (ISO 2631-1's estimated dose `eVDV = 1.4 σ T^{1/4}` uses
//! 1.4 for the ratio).

use crate::error::{FilterError, Result};

fn check(samples: &[f64]) -> Result<()> {
    if samples.is_empty() {
        return Err(FilterError::InvalidParameter {
            what: "samples",
            value: 0.0,
            reason: "a signal needs at least one sample",
        });
    }
    if let Some(&v) = samples.iter().find(|v| !v.is_finite()) {
        return Err(FilterError::InvalidParameter {
            what: "samples",
            value: v,
            reason: "every sample must be finite",
        });
    }
    Ok(())
}

/// Root mean square `(Σ a_k² / N)^{1/2}` of `samples` (same unit as the samples).
/// Errors: no samples, or a sample not finite.
pub fn rms(samples: &[f64]) -> Result<f64> {
    check(samples)?;
    let ms = samples.iter().map(|v| v * v).sum::<f64>() / samples.len() as f64;
    Ok(ms.sqrt())
}

/// Largest `|a_k|` of `samples`. Errors: no samples, or a sample not finite.
pub fn peak(samples: &[f64]) -> Result<f64> {
    check(samples)?;
    Ok(samples.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

/// ISO 2631-1 (6.3.2, eq. 5) vibration dose value `VDV = (Σ a_k⁴ Δt)^{1/4}` of a weighted
/// acceleration sampled every `dt` seconds: m/s^1.75 for samples in m/s². The fourth powers
/// are summed scaled by the peak (no overflow for any finite input).
/// Errors: no samples, a sample not finite, `dt` not finite and > 0.
pub fn vibration_dose_value(samples: &[f64], dt: f64) -> Result<f64> {
    check(samples)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(FilterError::InvalidParameter {
            what: "dt",
            value: dt,
            reason: "the sample time must be finite and > 0",
        });
    }
    let p = peak(samples)?;
    if p == 0.0 {
        return Ok(0.0);
    }
    let s: f64 = samples.iter().map(|v| (v / p).powi(4)).sum();
    Ok(p * (s * dt).powf(0.25))
}

/// Crest factor `max |a_k| / rms` of `samples` (dimensionless); `None` for a signal that is
/// identically zero (no RMS to divide by). Errors: no samples, or a sample not finite.
pub fn crest_factor(samples: &[f64]) -> Result<Option<f64>> {
    let r = rms(samples)?;
    let p = peak(samples)?;
    Ok(if r > 0.0 { Some(p / r) } else { None })
}

/// Fraction of `samples` strictly greater than `threshold`, in `[0, 1]`.
/// Errors: no samples, a sample or the threshold not finite.
pub fn exceedance_fraction(samples: &[f64], threshold: f64) -> Result<f64> {
    check(samples)?;
    if !threshold.is_finite() {
        return Err(FilterError::InvalidParameter {
            what: "threshold",
            value: threshold,
            reason: "must be finite",
        });
    }
    let n = samples.iter().filter(|&&v| v > threshold).count();
    Ok(n as f64 / samples.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// `periods` whole periods of `amp sin(2π f t + phase)` at `per_period` samples each.
    fn sine(amp: f64, per_period: usize, periods: usize, phase: f64) -> Vec<f64> {
        (0..per_period * periods)
            .map(|k| amp * (2.0 * PI * k as f64 / per_period as f64 + phase).sin())
            .collect()
    }

    #[test]
    fn sinusoid_rms_vdv_and_crest_factor_match_closed_forms() {
        // f = 2 Hz sampled at 1 kHz: 500 samples per period, 30 periods, T = 15 s.
        let (amp, f, dt) = (0.7, 2.0f64, 1e-3f64);
        let per = (1.0 / (f * dt)).round() as usize;
        let a = sine(amp, per, 30, 0.3);
        let t = a.len() as f64 * dt;
        assert!((rms(&a).unwrap() - amp / 2f64.sqrt()).abs() < 1e-12);
        // ∫ A⁴ sin⁴ = 3 A⁴ T / 8, exact for the discrete sum over whole periods.
        let vdv = vibration_dose_value(&a, dt).unwrap();
        assert!(
            (vdv - amp * (3.0 * t / 8.0).powf(0.25)).abs() < 1e-12,
            "{vdv}"
        );
        // The peak of the samples is within cos(π/per)… of A: 500 samples, phase 0.3 rad.
        let cf = crest_factor(&a).unwrap().unwrap();
        assert!((cf - 2f64.sqrt()).abs() < 2f64.sqrt() * (1.0 - (PI / per as f64).cos()) + 1e-12);
        // With a sample exactly on the crest the factor is √2 to rounding.
        let b = sine(amp, 8, 10, 0.0);
        assert!((crest_factor(&b).unwrap().unwrap() - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn vdv_scales_with_the_fourth_root_of_duration_and_linearly_with_amplitude() {
        let a = sine(1.0, 40, 10, 0.0);
        let mut a4 = a.clone();
        for _ in 0..15 {
            a4.extend_from_slice(&a);
        }
        let v1 = vibration_dose_value(&a, 0.01).unwrap();
        let v16 = vibration_dose_value(&a4, 0.01).unwrap();
        assert!((v16 / v1 - 2.0).abs() < 1e-12);
        let scaled: Vec<f64> = a.iter().map(|v| 3.0 * v).collect();
        assert!((vibration_dose_value(&scaled, 0.01).unwrap() / v1 - 3.0).abs() < 1e-12);
        // A constant signal: VDV = |c| T^{1/4}; no overflow near f64::MAX.
        let c = vec![1e300; 16];
        assert!((vibration_dose_value(&c, 1.0).unwrap() / (1e300 * 2.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gaussian_vdv_follows_three_to_the_quarter_sigma_t_quarter() {
        use rand::{Rng, SeedableRng};
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let n = 200_000;
        let a: Vec<f64> = (0..n)
            .map(|_| {
                let u1: f64 = 1.0 - r.random::<f64>();
                let u2: f64 = r.random::<f64>();
                (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
            })
            .collect();
        // Sample fourth moment of N(0,1): 3 with s.d. √(96/n) ≈ 0.022; the quarter power
        // divides the relative error by 4: ≈ 0.2 %; allow 5 s.d.
        let vdv = vibration_dose_value(&a, 1.0).unwrap();
        let pred = 3f64.powf(0.25) * (n as f64).powf(0.25);
        assert!(
            (vdv / pred - 1.0).abs() < 5.0 * (96.0 / n as f64).sqrt() / 12.0,
            "{vdv} {pred}"
        );
        // Crest factor of a long Gaussian record: between 3 and 6.
        let cf = crest_factor(&a).unwrap().unwrap();
        assert!(cf > 3.0 && cf < 6.0, "{cf}");
    }

    #[test]
    fn exceedance_fraction_counts_strictly_above() {
        let a = sine(1.0, 360, 1, 0.0);
        // sin θ > 1/2 on (30°, 150°): 119 of 360 samples (30° and 150° themselves excluded
        // up to rounding, so allow one sample either way).
        let f = exceedance_fraction(&a, 0.5).unwrap();
        assert!((f - 120.0 / 360.0).abs() <= 1.0 / 360.0 + 1e-12, "{f}");
        assert_eq!(
            exceedance_fraction(&[1.0, 2.0, 3.0], 2.0).unwrap(),
            1.0 / 3.0
        );
        assert_eq!(exceedance_fraction(&[1.0, 2.0], 5.0).unwrap(), 0.0);
    }

    #[test]
    fn bad_input_is_an_error_naming_the_argument() {
        assert!(rms(&[]).is_err());
        let e = vibration_dose_value(&[1.0, f64::NAN], 1.0).unwrap_err();
        assert!(e.to_string().contains("samples"), "{e}");
        let e = vibration_dose_value(&[1.0], 0.0).unwrap_err();
        assert!(e.to_string().contains("dt"), "{e}");
        assert!(exceedance_fraction(&[1.0], f64::INFINITY).is_err());
        assert_eq!(crest_factor(&[0.0, 0.0]).unwrap(), None);
        assert_eq!(vibration_dose_value(&[0.0, 0.0], 1.0).unwrap(), 0.0);
    }
}
