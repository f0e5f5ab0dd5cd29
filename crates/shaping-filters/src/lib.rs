//! # shaping-filters
//!
//! Disturbance and weighting models of section 2 of Zuo & Nayfeh (2003), each realized as an
//! [`lti_core::StateSpace`] so that a vehicle model can assemble the generalized plant by
//! interconnection:
//!
//! - [`road`]: ISO road classes ([`RoadClass`], Table 1, names parsed by its `FromStr`), the
//!   roughness PSD with a spatial cutoff ([`Roughness`], eqs. 9-11) and its shaping filter
//!   [`road_filter`] (eq. 12); one track's multi-axle excitation ([`track_excitation`]).
//! - [`two_track`]: the road under every axle of every track of a vehicle, the API plant
//!   assembly uses: [`TrackLayout`] (a track's lead axle and the distances of its further axles
//!   behind it; tracks may differ), and the seam [`TwoTrackRoad`], whose
//!   [`excitation`](TwoTrackRoad::excitation) returns one [`RoadExcitation`] (state space from
//!   the road white noises to the displacement under each axle, with input, state and output
//!   names). Variants: [`TwoTrackRoad::Independent`] (the paper's, one noise and one filter per
//!   track) and [`TwoTrackRoad::Correlated`] (a coherence `γ(Ω)` between the tracks, each
//!   track's PSD unchanged). A new road model is a new variant here and nothing else;
//!   [`excitation_with_filter`](TwoTrackRoad::excitation_with_filter) takes any track filter
//!   (a fitted one) in place of eq. (12)'s.
//! - [`spectrum`]: general road spectra ([`RoadSpectrum`]: ISO 8608 `Gd(n0)(n/n0)^(−w)` with
//!   any waviness, the ISO classes by `Gd(n0)`, two slopes split at `n0`, a user table) and
//!   [`fit_filter`], a stable minimum-phase rational shaping filter of chosen order fitted to
//!   one at a design speed (log-frequency least squares on `|G|²` from a pole-zero staircase),
//!   with its error reported ([`FittedFilter`]); exactly eq. (12) for `w = 2`.
//! - [`profile`]: measured road profiles ([`Profile`]: CSV reader with per-row errors,
//!   detrending, Welch PSD and two-track coherence on a real FFT, ISO 8608 classification,
//!   coherence-cutoff fit) and [`synthesize`] (seeded spectral synthesis from a spectrum and
//!   a coherence).
//! - [`spec`]: [`RoadSpec`] (class or `Gr`, cutoff, speed, Padé order, track model, optional
//!   spectrum and fit options), the one
//!   place of the road defaults (`RoadSpec::DEFAULT_*`), and [`RoadTable`], its serialized form
//!   (the `[road]` table of a configuration; (de)serialization with the `serde` feature).
//! - [`delay`]: the `[N/N]` Padé approximation of the wheelbase delay, [`pade_delay`], in a
//!   balanced realization that stays well scaled up to N = 20.
//! - [`dose`]: time-domain metrics of sampled signals: RMS, the ISO 2631-1 vibration dose
//!   value (fourth power), crest factor, exceedance fraction (tyre lift-off).
//! - [`iso2631`]: comfort weighting of the seat acceleration: the paper's eq. 13
//!   ([`iso2631_paper`]) and the standard's `Wk`/`Wd` ([`ComfortFilter`]).
//!
//! # Conventions
//!
//! SI units; speed `V` in m/s, spatial frequency `Ω` in cycle/m, temporal frequency `ω` in
//! rad/s. Disturbances are unit-intensity white noise, `E[w(t) w(t−τ)] = δ(τ)`. PSDs are the
//! two-sided, `1/2π`-normalized densities, `σ² = (1/2π)∫_{−∞}^{∞} S(ω) dω`, so that a filter's
//! squared H2 norm is the variance of its output (details and the caveat for one-sided ISO 8608
//! data in [`road`]). The road displacement variance is `Gr/(2 Ω0)` at every speed.
//!
//! Every filter is strictly proper except the Padé delay (`D = (−1)^N`), which is always
//! used behind the strictly proper road filter ([`track_excitation`] has `D = 0`).
//!
//! # Example
//!
//! Class B road at 30 m/s: RMS displacement 12.6 mm under the front and the rear wheel.
//!
//! ```
//! use shaping_filters::{track_excitation, RoadClass, Roughness};
//! use lti_core::{h2_norm, StateSpace};
//!
//! let road = Roughness::from_class(RoadClass::B); // Gr = 16e-7, Ω0 = 0.005 cycle/m
//! let front = road.filter(30.0)?;
//! let rms = h2_norm(&front)?; // ‖G‖₂ = √(Gr / (2 Ω0))
//! assert!((rms - 0.01265).abs() < 1e-5);
//!
//! // Front and rear (wheelbase 2.636 m, [4/4] Padé delay): one input, two outputs, 5 states.
//! let track = track_excitation(&road, 30.0, &[2.636], 4)?;
//! assert_eq!((track.n_states(), track.n_outputs()), (5, 2));
//! let rear = StateSpace::strictly_proper(
//!     track.a().clone(),
//!     track.b().clone(),
//!     track.c().rows(1, 1).into_owned(),
//! )?;
//! assert!((h2_norm(&rear)? - rms).abs() < 1e-8); // the delay is all-pass
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod delay;
pub mod dose;
pub mod error;
mod interconnect;
pub mod iso2631;
pub mod profile;
pub mod road;
pub mod spec;
pub mod spectrum;
#[cfg(test)]
mod testutil;
pub mod two_track;

pub use delay::{pade_coefficients, pade_delay, MAX_PADE_ORDER};
pub use error::{FilterError, Result};
pub use iso2631::{iso2631_paper, iso2631_wd, iso2631_wk, ComfortFilter};
pub use profile::{synthesize, Profile, ProfileAnalysis, ProfileWarning};
pub use road::{axle_delays, road_filter, track_excitation, RoadClass, Roughness};
pub use spec::{NoPoint, RoadSpec, RoadTable};
pub use spectrum::{fit_filter, iso_class_of, iso_gd_n0, FitOptions, FittedFilter, RoadSpectrum};
pub use two_track::{RoadExcitation, TrackLayout, TwoTrackRoad};

// The README example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
