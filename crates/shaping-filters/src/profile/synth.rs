//! Spectral synthesis of road profiles (see the [module docs](crate::profile), "Synthesis").

use std::f64::consts::PI;

use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use super::checks::{prof_err, MIN_SAMPLES};
use super::record::Profile;
use crate::error::Result;
use crate::spectrum::RoadSpectrum;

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
