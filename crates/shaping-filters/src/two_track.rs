//! The road under every wheel of a vehicle (section 2.2 of the paper): one shaping filter per
//! wheel track (eqs. 9-12) under the track's lead axle, and a Padé wheelbase delay
//! ([`pade_delay`]) for each further axle on the track. [`TwoTrackRoad`] is the seam: each
//! variant says how the tracks' lead displacements are generated from white noise, and
//! everything after that (delays, contact rows, names) is shared.
//!
//! # State order and arithmetic
//!
//! For tracks `t = 0, 1, …` (as given, e.g. left then right), each with a lead axle and further
//! axles `a` at distances `L_{t,a}` behind it, [`TwoTrackRoad::excitation`] returns
//! `x_road = [model states; Padé states per track per further axle (track-major, in the
//! track's axle order)]`. With `c_t` the row of the model's output matrix giving track `t`'s
//! lead displacement (for [`TwoTrackRoad::Independent`], `c_t = cf · e_t`, `cf` the road
//! filter's output gain, eq. 12), the Padé filter `(A_p, B_p, C_p, D_p)` of the delay
//! `T = L_{t,a}/V` has input `c_t · x_road`, and the output rows are `c_t` for the lead axle and
//! `C_p` (on the Padé states) `+ D_p · c_t` for the others. The result is strictly proper.

use lti_core::StateSpace;
use nalgebra::DMatrix;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

use crate::delay::pade_delay;
use crate::error::{positive, FilterError, Result};
use crate::road::Roughness;

/// One wheel track of a vehicle: its name, its lead (frontmost) axle and the axles behind it,
/// each at a distance (m) behind the lead axle. Tracks of one vehicle may differ (a truck's
/// trailer axles, a model with an axle on one side only).
///
/// Always valid: every distance finite and `> 0`, axle labels distinct; the further axles are
/// kept in ascending label order (the order of their Padé states and outputs).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackLayout {
    name: String,
    lead_axle: usize,
    behind: Vec<(usize, f64)>,
}

impl TrackLayout {
    /// A track called `name` (used in state, input and output names, e.g. `"left"`) whose lead
    /// axle is labelled `lead_axle`, with further axles `(label, distance behind the lead axle
    /// in m)`.
    pub fn from_offsets(
        name: impl Into<String>,
        lead_axle: usize,
        behind: &[(usize, f64)],
    ) -> Result<Self> {
        let mut axles = behind.to_vec();
        for (index, &(label, l)) in behind.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(FilterError::InvalidListEntry {
                    what: "axle_offsets",
                    index,
                    value: l,
                    reason: "distance behind the track's lead axle must be finite and > 0",
                });
            }
            if label == lead_axle || behind[..index].iter().any(|&(b, _)| b == label) {
                return Err(FilterError::InvalidListEntry {
                    what: "axle_offsets",
                    index,
                    value: label as f64,
                    reason: "axle labels on a track must be distinct",
                });
            }
        }
        axles.sort_by_key(|&(label, _)| label);
        Ok(Self {
            name: name.into(),
            lead_axle,
            behind: axles,
        })
    }

    /// A track from longitudinal positions (m, `x` forward): the lead axle `(label, x0)` and
    /// further axles `(label, x)`, each at the distance `x0 − x` behind it. An axle not behind
    /// the lead one is [`FilterError::AxleNotBehind`].
    pub fn from_positions(
        name: impl Into<String>,
        lead: (usize, f64),
        behind: &[(usize, f64)],
    ) -> Result<Self> {
        let name = name.into();
        let (lead_axle, x0) = lead;
        let mut offsets = Vec::with_capacity(behind.len());
        for &(axle, x) in behind {
            let l = x0 - x;
            if !(l.is_finite() && l > 0.0) {
                return Err(FilterError::AxleNotBehind {
                    track: name,
                    axle,
                    x,
                    lead_axle,
                    lead_x: x0,
                });
            }
            offsets.push((axle, l));
        }
        Self::from_offsets(name, lead_axle, &offsets)
    }

    /// The track's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Label of the lead axle.
    pub fn lead_axle(&self) -> usize {
        self.lead_axle
    }
    /// The further axles, `(label, distance behind the lead axle in m)`, ascending labels.
    pub fn behind(&self) -> &[(usize, f64)] {
        &self.behind
    }
    /// Number of axles on the track, the lead one included.
    pub fn n_axles(&self) -> usize {
        1 + self.behind.len()
    }
}

/// The road under every axle of every track, as built by [`TwoTrackRoad::excitation`].
#[derive(Debug, Clone, PartialEq)]
pub struct RoadExcitation {
    /// From the road white noises (unit intensity) to the displacement (m) under each axle:
    /// outputs track-major, each track's lead axle first, then its further axles in
    /// [`TrackLayout::behind`] order; states as in the module docs; `D = 0`.
    pub system: StateSpace,
    /// One name per input, e.g. `"road left"`, `"road right"` (independent tracks) or
    /// `"road common"`, `"road difference"` (correlated tracks).
    pub input_names: Vec<String>,
    /// One name per state: the model's (`"road left"`, …), then `"pade <track> axle<a> <k>"`.
    pub state_names: Vec<String>,
    /// One name per output, `"road <track> axle<a>"`.
    pub output_names: Vec<String>,
    /// Per track: first output row, lead axle label, further axle labels.
    rows: Vec<(usize, usize, Vec<usize>)>,
}

impl RoadExcitation {
    /// The output row of axle `axle` on track `track` (index into the tracks given), if that
    /// track carries that axle.
    pub fn output_index(&self, track: usize, axle: usize) -> Option<usize> {
        let (first, lead, behind) = self.rows.get(track)?;
        if axle == *lead {
            return Some(*first);
        }
        behind
            .iter()
            .position(|&b| b == axle)
            .map(|k| first + 1 + k)
    }
}

/// Model of the tracks of a vehicle: how their lead-axle displacements are generated from unit
/// white noise. Every variant keeps each track's PSD the paper's (eqs. 9-11); they differ in
/// the coherence between tracks. A new variant is added here only: [`TwoTrackRoad::excitation`]
/// (and so `RoadSpec::excitation` and every plant built from a `RoadSpec`) picks it up.
///
/// With the `serde` feature: `"independent"` or `{ correlated = { coherence_cutoff = 0.2 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase", deny_unknown_fields)
)]
#[non_exhaustive]
pub enum TwoTrackRoad {
    /// Tracks uncorrelated, each driven by its own unit white noise through the road filter
    /// `√(2π Gr V)/(s + 2π V Ω0)` (eq. 12): the paper's choice (section 2.2). Inputs
    /// `"road <track>"`, one state per track.
    #[default]
    Independent,
    /// Two tracks with the rational coherence
    /// `γ(Ω) = S_LR(Ω)/√(S_L(Ω) S_R(Ω)) = 1/(1 + (Ω/Ωc)²)` (`Ω` in cycle/m): fully coherent at
    /// long wavelengths, independent at short ones, half coherent at `Ω = Ωc`. It is a
    /// first-order stand-in for the parallel-track coherences of the literature, which depend on
    /// `Ω B` for a track width `B`: the isotropic-road coherence (Dodds & Robson 1973, "The
    /// description of road surface roughness", J. Sound Vib. 31; Kamash & Robson 1978, J. Sound
    /// Vib. 57) and parametric fits such as `exp(−a Ω B)`; choose `Ωc ≈ 1/(a B)` to match such a
    /// fit where it drops to 1/2 (`Ωc = ln 2/(a B)`).
    ///
    /// Realization: a common and a difference part, `z_L = z_c + z_d`, `z_R = z_c − z_d`, with
    /// `z_c = G F_c w_c`, `z_d = G F_d w_d` (`G` of eq. 12, `w_c`, `w_d` unit white noises) and
    /// the first-order, power-complementary pair `F_c(s) = (s + √2 a)/(√2 (s + a))`,
    /// `F_d(s) = s/(√2 (s + a))`, `a = 2π V Ωc`: `|F_c|² + |F_d|² = 1`, so each track keeps the
    /// PSD of eq. (11), and `|F_c|² − |F_d|² = a²/(a² + ω²) = γ`. Inputs
    /// `["road common", "road difference"]`, states `[coherence common, road common, coherence
    /// difference, road difference]`. With a single track this is [`TwoTrackRoad::Independent`];
    /// more than two tracks are an error.
    Correlated {
        /// The spatial frequency `Ωc` (cycle/m, finite and `> 0`) where the coherence is 1/2.
        coherence_cutoff: f64,
    },
}

impl TwoTrackRoad {
    /// Whether this is [`TwoTrackRoad::Independent`] (the default).
    pub fn is_independent(&self) -> bool {
        matches!(self, TwoTrackRoad::Independent)
    }

    /// Checks the model's parameters (a correlated road's `coherence_cutoff` finite, `> 0`).
    pub fn validate(&self) -> Result<()> {
        match *self {
            TwoTrackRoad::Independent => Ok(()),
            TwoTrackRoad::Correlated { coherence_cutoff } => {
                positive("coherence_cutoff", coherence_cutoff)
            }
        }
    }

    /// The coherence `γ(Ω)` between two tracks at spatial frequency `Ω` (cycle/m) that the
    /// model is built to have: 0 for independent tracks, `1/(1 + (Ω/Ωc)²)` for correlated ones.
    pub fn coherence(&self, omega_spatial: f64) -> f64 {
        match *self {
            TwoTrackRoad::Independent => 0.0,
            TwoTrackRoad::Correlated { coherence_cutoff } => {
                let r = omega_spatial / coherence_cutoff;
                1.0 / (1.0 + r * r)
            }
        }
    }

    /// The road under every axle of `tracks` at speed `V` (m/s): inputs the model's white
    /// noises, outputs per track (lead axle, then the further axles), states and arithmetic as
    /// in the [module docs](self). Each further axle sees its track's lead displacement through
    /// the `[N/N]` Padé approximation (`N = pade_order`, see [`pade_delay`]) of the delay
    /// `L/V`. Errors: no track, `speed` not finite and `> 0`, a bad Padé order, or the model's
    /// own (see each variant).
    pub fn excitation(
        &self,
        roughness: &Roughness,
        speed: f64,
        tracks: &[TrackLayout],
        pade_order: usize,
    ) -> Result<RoadExcitation> {
        positive("speed", speed)?;
        self.excitation_with_filter(&roughness.filter(speed)?, speed, tracks, pade_order)
    }

    /// [`TwoTrackRoad::excitation`] with any track shaping filter `filter` (SISO, strictly
    /// proper: unit white noise to one track's displacement, e.g. a
    /// [`fit_filter`](crate::fit_filter) result) in place of eq. (12)'s: each track keeps the
    /// PSD `|filter(jω)|²` and the model's coherence. With the first-order filter of eq. (12)
    /// this is exactly [`TwoTrackRoad::excitation`]. A filter of `n > 1` states numbers its
    /// states `"road <track> <k>"` (`"road common <k>"`, …).
    pub fn excitation_with_filter(
        &self,
        filter: &StateSpace,
        speed: f64,
        tracks: &[TrackLayout],
        pade_order: usize,
    ) -> Result<RoadExcitation> {
        if tracks.is_empty() {
            return Err(FilterError::InvalidParameter {
                what: "tracks",
                value: 0.0,
                reason: "a road needs at least one track",
            });
        }
        if filter.n_inputs() != 1
            || filter.n_outputs() != 1
            || filter.n_states() == 0
            || filter.d()[(0, 0)] != 0.0
        {
            return Err(FilterError::InvalidParameter {
                what: "filter",
                value: filter.n_states() as f64,
                reason: "the track filter must be SISO and strictly proper with at least one state",
            });
        }
        self.validate()?;
        positive("speed", speed)?;
        let sources = match *self {
            TwoTrackRoad::Independent => independent(filter, tracks)?,
            TwoTrackRoad::Correlated { coherence_cutoff } => {
                if tracks.len() == 1 {
                    independent(filter, tracks)?
                } else {
                    correlated(filter, speed, tracks, coherence_cutoff)?
                }
            }
        };
        with_delays(sources, tracks, speed, pade_order)
    }
}

/// A model's lead-axle displacements: `ẋ = A x + B w`, `z_lead = C x` (one row per track).
struct LeadRoad {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    input_names: Vec<String>,
    state_names: Vec<String>,
}

/// State names of a filter called `base`: `base` for one state, `base k` for more.
fn filter_state_names(base: &str, n: usize) -> Vec<String> {
    if n == 1 {
        vec![base.to_string()]
    } else {
        (0..n).map(|k| format!("{base} {k}")).collect()
    }
}

/// Independent tracks: the track filter (eq. 12 or a fitted one) once per track.
fn independent(filt: &StateSpace, tracks: &[TrackLayout]) -> Result<LeadRoad> {
    let nf = filt.n_states();
    let nt = tracks.len();
    let mut a = DMatrix::zeros(nt * nf, nt * nf);
    let mut b = DMatrix::zeros(nt * nf, nt);
    let mut c = DMatrix::zeros(nt, nt * nf);
    for t in 0..nt {
        a.view_mut((t * nf, t * nf), (nf, nf)).copy_from(filt.a());
        b.view_mut((t * nf, t), (nf, 1)).copy_from(filt.b());
        c.view_mut((t, t * nf), (1, nf)).copy_from(filt.c());
    }
    let names: Vec<String> = tracks.iter().map(|t| format!("road {}", t.name)).collect();
    let state_names = names
        .iter()
        .flat_map(|n| filter_state_names(n, nf))
        .collect();
    Ok(LeadRoad {
        a,
        b,
        c,
        input_names: names,
        state_names,
    })
}

/// Two correlated tracks (see [`TwoTrackRoad::Correlated`]): per part (common, difference)
/// the coherence filter `F` in series with the track filter `G`.
fn correlated(
    filt: &StateSpace,
    speed: f64,
    tracks: &[TrackLayout],
    coherence_cutoff: f64,
) -> Result<LeadRoad> {
    if tracks.len() != 2 {
        return Err(FilterError::InvalidParameter {
            what: "tracks",
            value: tracks.len() as f64,
            reason: "the correlated two-track road takes one or two tracks",
        });
    }
    let nf = filt.n_states();
    let wc = 2.0 * PI * speed * coherence_cutoff;
    // F = D + C/(s + a): common C = a (1 − 1/√2), difference C = −a/√2, both D = 1/√2.
    let parts = [wc * (1.0 - FRAC_1_SQRT_2), -wc * FRAC_1_SQRT_2];
    let np = 1 + nf;
    let mut a = DMatrix::zeros(2 * np, 2 * np);
    let mut b = DMatrix::zeros(2 * np, 2);
    let mut c = DMatrix::zeros(2, 2 * np);
    for (p, &cp) in parts.iter().enumerate() {
        let f = StateSpace::new(
            nalgebra::dmatrix![-wc],
            nalgebra::dmatrix![1.0],
            nalgebra::dmatrix![cp],
            nalgebra::dmatrix![FRAC_1_SQRT_2],
        )?;
        // States [x_F; x_G], output G's.
        let part = crate::interconnect::series(&f, filt)?;
        let o = p * np;
        a.view_mut((o, o), (np, np)).copy_from(part.a());
        b.view_mut((o, p), (np, 1)).copy_from(part.b());
        let sign = if p == 0 { 1.0 } else { -1.0 };
        for k in 0..np {
            c[(0, o + k)] = part.c()[(0, k)];
            c[(1, o + k)] = sign * part.c()[(0, k)];
        }
    }
    let mut state_names = vec!["coherence common".to_string()];
    state_names.extend(filter_state_names("road common", nf));
    state_names.push("coherence difference".into());
    state_names.extend(filter_state_names("road difference", nf));
    Ok(LeadRoad {
        a,
        b,
        c,
        input_names: vec!["road common".into(), "road difference".into()],
        state_names,
    })
}

/// Appends the Padé delays of every further axle and forms the output rows (module docs).
fn with_delays(
    lead: LeadRoad,
    tracks: &[TrackLayout],
    speed: f64,
    pade_order: usize,
) -> Result<RoadExcitation> {
    positive("speed", speed)?;
    let nf = lead.a.nrows();
    let nw = lead.b.ncols();
    struct Delay {
        track: usize,
        start: usize,
        sys: StateSpace,
    }
    let mut delays: Vec<Delay> = Vec::new();
    let mut state_names = lead.state_names;
    let mut nr = nf;
    for (ti, t) in tracks.iter().enumerate() {
        for (index, &(axle, l)) in t.behind.iter().enumerate() {
            let delay = l / speed;
            if !(delay.is_finite() && delay > 0.0) {
                return Err(FilterError::InvalidListEntry {
                    what: "axle delays",
                    index,
                    value: delay,
                    reason: "delay = distance / speed must be finite and > 0",
                });
            }
            let sys = pade_delay(pade_order, delay)?;
            for k in 0..sys.n_states() {
                state_names.push(format!("pade {} axle{axle} {k}", t.name));
            }
            delays.push(Delay {
                track: ti,
                start: nr,
                sys,
            });
            nr += pade_order;
        }
    }
    let mut a = DMatrix::zeros(nr, nr);
    let mut b = DMatrix::zeros(nr, nw);
    a.view_mut((0, 0), (nf, nf)).copy_from(&lead.a);
    b.view_mut((0, 0), (nf, nw)).copy_from(&lead.b);
    for d in &delays {
        let n = d.sys.n_states();
        a.view_mut((d.start, d.start), (n, n)).copy_from(d.sys.a());
        for i in 0..n {
            // Padé input = the track's lead displacement c_t · x.
            for k in 0..nf {
                let ck = lead.c[(d.track, k)];
                if ck != 0.0 {
                    a[(d.start + i, k)] += d.sys.b()[(i, 0)] * ck;
                }
            }
        }
    }
    let n_out: usize = tracks.iter().map(TrackLayout::n_axles).sum();
    let mut c = DMatrix::zeros(n_out, nr);
    let mut output_names = Vec::with_capacity(n_out);
    let mut rows = Vec::with_capacity(tracks.len());
    let mut row = 0;
    let mut next = delays.iter();
    for (ti, t) in tracks.iter().enumerate() {
        rows.push((
            row,
            t.lead_axle,
            t.behind.iter().map(|&(axle, _)| axle).collect(),
        ));
        for k in 0..nf {
            c[(row, k)] = lead.c[(ti, k)];
        }
        output_names.push(format!("road {} axle{}", t.name, t.lead_axle));
        row += 1;
        for &(axle, _) in &t.behind {
            let Some(d) = next.next() else {
                unreachable!("one delay per further axle")
            };
            let n = d.sys.n_states();
            for i in 0..n {
                c[(row, d.start + i)] = d.sys.c()[(0, i)];
            }
            for k in 0..nf {
                let ck = lead.c[(ti, k)];
                if ck != 0.0 {
                    c[(row, k)] += d.sys.d()[(0, 0)] * ck;
                }
            }
            output_names.push(format!("road {} axle{axle}", t.name));
            row += 1;
        }
    }
    Ok(RoadExcitation {
        system: StateSpace::strictly_proper(a, b, c)?,
        input_names: lead.input_names,
        state_names,
        output_names,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{track_excitation, RoadClass};
    use crate::testutil::eval;
    use lti_core::{h2_norm, Complex64};

    fn car(name: &str) -> TrackLayout {
        TrackLayout::from_positions(name, (0, 1.2), &[(1, -1.436)]).unwrap()
    }

    #[test]
    fn layout_from_positions_keeps_distances_and_sorts_axles() {
        let t = TrackLayout::from_positions("left", (0, 3.0), &[(2, -2.5), (1, 0.5)]).unwrap();
        assert_eq!(t.behind(), &[(1, 2.5), (2, 5.5)]);
        assert_eq!((t.name(), t.lead_axle(), t.n_axles()), ("left", 0, 3));
        assert!(matches!(
            TrackLayout::from_positions("left", (0, 1.0), &[(1, 1.5)]),
            Err(FilterError::AxleNotBehind { axle: 1, .. })
        ));
        assert!(TrackLayout::from_offsets("t", 0, &[(1, 1.0), (1, 2.0)]).is_err());
        assert!(TrackLayout::from_offsets("t", 0, &[(0, 1.0)]).is_err());
        assert!(TrackLayout::from_offsets("t", 0, &[(1, f64::NAN)]).is_err());
    }

    #[test]
    fn independent_tracks_are_one_track_each_and_named() {
        let r = Roughness::from_class(RoadClass::B);
        let ex = TwoTrackRoad::Independent
            .excitation(&r, 25.0, &[car("left"), car("right")], 4)
            .unwrap();
        let sys = &ex.system;
        assert_eq!(
            (sys.n_states(), sys.n_inputs(), sys.n_outputs()),
            (10, 2, 4)
        );
        assert_eq!(ex.input_names, ["road left", "road right"]);
        assert_eq!(
            &ex.state_names[..3],
            ["road left", "road right", "pade left axle1 0"]
        );
        assert_eq!(ex.state_names[6], "pade right axle1 0");
        assert_eq!(ex.output_names[3], "road right axle1");
        assert_eq!(ex.output_index(1, 1), Some(3));
        assert_eq!(ex.output_index(0, 0), Some(0));
        assert_eq!(ex.output_index(0, 2), None);
        assert_eq!(ex.output_index(2, 0), None);
        let one = track_excitation(&r, 25.0, &[2.636], 4).unwrap();
        let s = Complex64::new(0.0, 3.0);
        let h = eval(sys, s);
        let h1 = eval(&one, s);
        // Left rows from w_left only, right rows from w_right only, each the one-track road.
        for axle in 0..2 {
            assert!((h[(axle, 0)] - h1[(axle, 0)]).norm() < 1e-14);
            assert!((h[(2 + axle, 1)] - h1[(axle, 0)]).norm() < 1e-14);
            assert!(h[(axle, 1)].norm() == 0.0 && h[(2 + axle, 0)].norm() == 0.0);
        }
    }

    #[test]
    fn tracks_may_carry_different_axles() {
        // A truck whose right track has a tag axle the left one lacks.
        let r = Roughness::from_class(RoadClass::C);
        let left = TrackLayout::from_offsets("left", 0, &[(1, 3.9)]).unwrap();
        let right = TrackLayout::from_offsets("right", 0, &[(1, 3.9), (2, 5.2)]).unwrap();
        let ex = TwoTrackRoad::Independent
            .excitation(&r, 20.0, &[left, right], 2)
            .unwrap();
        assert_eq!(ex.system.n_states(), 2 + 3 * 2);
        assert_eq!(ex.output_index(1, 2), Some(4));
        let v = r.variance();
        for row in 0..5 {
            let one = StateSpace::strictly_proper(
                ex.system.a().clone(),
                ex.system.b().clone(),
                ex.system.c().rows(row, 1).into_owned(),
            )
            .unwrap();
            let h2 = h2_norm(&one).unwrap();
            assert!((h2 * h2 / v - 1.0).abs() < 1e-8, "row {row}");
        }
    }

    /// Cross-spectral matrix `H(jω) H(jω)ᴴ` of the outputs.
    fn spectra(sys: &StateSpace, w: f64) -> DMatrix<Complex64> {
        let h = eval(sys, Complex64::new(0.0, w));
        &h * h.adjoint()
    }

    #[test]
    fn correlated_tracks_have_the_coherence_they_were_built_from() {
        let r = Roughness::from_class(RoadClass::B);
        let (v, oc) = (27.0, 0.15);
        let model = TwoTrackRoad::Correlated {
            coherence_cutoff: oc,
        };
        let ex = model
            .excitation(&r, v, &[car("left"), car("right")], 6)
            .unwrap();
        assert_eq!(ex.input_names, ["road common", "road difference"]);
        assert_eq!(ex.system.n_states(), 4 + 2 * 6);
        let (fl, rl, fr) = (0, 1, 2);
        // Spatial frequencies around Ωc, from long to short wavelengths.
        for omega in [0.002, 0.03, 0.15, 0.4, 1.0, 3.0] {
            let w = 2.0 * PI * v * omega;
            let s = spectra(&ex.system, w);
            let psd = r.temporal_psd(v, w).unwrap();
            // Each track's PSD is eq. (11), front and (all-pass delayed) rear.
            for k in [fl, rl, fr] {
                assert!((s[(k, k)].re / psd - 1.0).abs() < 1e-10, "Ω = {omega}");
            }
            // The front cross-spectrum is real and γ(Ω) times the PSD.
            let gamma = s[(fl, fr)].re / (s[(fl, fl)].re * s[(fr, fr)].re).sqrt();
            let built = 1.0 / (1.0 + (omega / oc).powi(2));
            assert!(
                (gamma - built).abs() < 1e-10,
                "Ω = {omega}: {gamma} vs {built}"
            );
            assert!((gamma - model.coherence(omega)).abs() < 1e-10);
            assert!(s[(fl, fr)].im.abs() < 1e-10 * psd);
            // Rear left against front right: the same coherence in magnitude.
            let mag = s[(rl, fr)].norm() / psd;
            assert!((mag - built).abs() < 1e-8, "Ω = {omega}");
        }
        // Variance of every output is the road's (eq. 9-11).
        for row in 0..4 {
            let one = StateSpace::strictly_proper(
                ex.system.a().clone(),
                ex.system.b().clone(),
                ex.system.c().rows(row, 1).into_owned(),
            )
            .unwrap();
            let h2 = h2_norm(&one).unwrap();
            assert!((h2 * h2 / r.variance() - 1.0).abs() < 1e-8, "row {row}");
        }
    }

    #[test]
    fn correlated_single_track_is_independent_and_bad_input_is_rejected() {
        let r = Roughness::from_class(RoadClass::B);
        let model = TwoTrackRoad::Correlated {
            coherence_cutoff: 0.2,
        };
        let single = model.excitation(&r, 30.0, &[car("left")], 4).unwrap();
        let indep = TwoTrackRoad::Independent
            .excitation(&r, 30.0, &[car("left")], 4)
            .unwrap();
        assert_eq!(single, indep);
        assert!(model
            .excitation(&r, 30.0, &[car("a"), car("b"), car("c")], 4)
            .is_err());
        for bad in [0.0, -1.0, f64::NAN] {
            let m = TwoTrackRoad::Correlated {
                coherence_cutoff: bad,
            };
            assert!(m.excitation(&r, 30.0, &[car("left")], 4).is_err());
        }
        assert!(TwoTrackRoad::Independent
            .excitation(&r, 30.0, &[], 4)
            .is_err());
        assert!(TwoTrackRoad::Independent
            .excitation(&r, 0.0, &[car("left")], 4)
            .is_err());
        assert_eq!(TwoTrackRoad::Independent.coherence(0.0), 0.0);
    }

    #[cfg(feature = "serde")]
    #[test]
    fn model_names_in_serde() {
        let m: TwoTrackRoad = serde_json::from_str(r#""independent""#).unwrap();
        assert_eq!(m, TwoTrackRoad::Independent);
        let m: TwoTrackRoad =
            serde_json::from_str(r#"{"correlated":{"coherence_cutoff":0.2}}"#).unwrap();
        assert_eq!(
            m,
            TwoTrackRoad::Correlated {
                coherence_cutoff: 0.2
            }
        );
        assert!(serde_json::from_str::<TwoTrackRoad>(r#"{"correlated":{"cutoff":0.2}}"#).is_err());
    }
}
