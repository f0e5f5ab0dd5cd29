//! Writes `examples/measured_road.csv`, the example "measured-like" road profile of the user
//! guide: two tracks, 1024 m at 0.25 m spacing (4096 samples, ~160 kB), drawn by spectral
//! synthesis (seed 2026) from ISO 8608 `Gd(n0) = 200e-6 m³` (class C), waviness `w = 2.4`,
//! cutoff 0.005 cycle/m, left/right coherence `1/(1 + (n/0.15)²)`; then a 0.5 % grade and
//! 0.1 mm of white measurement noise are added, as a survey would have them.
//!
//! ```sh
//! cargo run -p shaping-filters --example measured_road -- examples/measured_road.csv
//! ```
use rand::{Rng, SeedableRng};
use shaping_filters::{synthesize, RoadSpectrum};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "examples/measured_road.csv".into());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
    let mut uniform = || rng.random::<f64>();
    let spectrum = RoadSpectrum::iso(200e-6, 2.4)?;
    let gamma = |n: f64| 1.0 / (1.0 + (n / 0.15) * (n / 0.15));
    let mut p = synthesize(&spectrum, 0.005, 4096, 0.25, Some(&gamma), &mut uniform)?;
    let mut noise = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for track in &mut p.tracks {
        for (i, z) in track.iter_mut().enumerate() {
            let e: f64 = (noise.random::<f64>() - 0.5) * 12f64.sqrt() * 1e-4;
            *z += 0.005 * i as f64 * 0.25 + e;
        }
    }
    p.names = vec!["left_m".into(), "right_m".into()];
    let mut text = String::from(
        "# Example measured-like road profile (synthetic): see crates/shaping-filters/examples/measured_road.rs\n\
         # ISO 8608 Gd(n0) = 200e-6 m^3, w = 2.4, coherence 1/(1 + (n/0.15)^2), 0.5 % grade, 0.1 mm noise\n",
    );
    text.push_str(&p.to_csv());
    std::fs::write(&out, text)?;
    println!("wrote {out}: {} samples, {} m", p.len(), p.length());
    Ok(())
}
