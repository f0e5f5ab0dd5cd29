//! [`RoadSpec`]: the road a plant is built for (class or `Gr`, cutoff, speed, Padé order, track
//! model), with every default named here once, and [`RoadTable`], its serialized form (the
//! `[road]` table of a configuration file).

use crate::delay::MAX_PADE_ORDER;
use crate::error::{FilterError, Result};
use crate::road::{gr_of, RoadClass, Roughness};
use crate::spectrum::{fit_filter, FitOptions, FittedFilter, RoadSpectrum};
use crate::two_track::{RoadExcitation, TrackLayout, TwoTrackRoad};
use lti_core::StateSpace;

/// Road and speed (section 2.2): roughness `Gr` (eq. 9, from a class of Table 1 or given),
/// spatial cutoff `Ω0` (eqs. 10-12), speed `V`, Padé order of the wheelbase delays and the
/// track model. Default: the paper's section 4 road ([`RoadSpec::paper`]).
///
/// With the `serde` feature it deserializes from a [`RoadTable`] without points, e.g.
/// `{ class = "B", speed = 30.0 }` or `{ gr = 16e-7 }` (every field optional; exactly one of
/// `class` and `gr` or neither for the default class; validated) and serializes with `gr`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "RoadTable", into = "RoadTable")
)]
pub struct RoadSpec {
    /// Road roughness coefficient `Gr`, m²/(cycle/m) (Table 1: class B = 16e-7).
    pub gr: f64,
    /// Cut-off spatial frequency `Ω0`, cycle/m ([`RoadSpec::DEFAULT_CUTOFF`]).
    pub cutoff: f64,
    /// Vehicle speed `V`, m/s (> 0; [`RoadSpec::DEFAULT_SPEED`]).
    pub speed: f64,
    /// Order `N` of the `[N/N]` Padé approximant of the wheelbase delay
    /// ([`RoadSpec::DEFAULT_PADE_ORDER`]).
    pub pade_order: usize,
    /// How the tracks are generated (default [`TwoTrackRoad::Independent`], the paper's).
    pub model: TwoTrackRoad,
    /// A general spectrum for every track instead of eq. (9)'s `Gr/(Ω0² + Ω²)` (then `gr` is
    /// not used; `cutoff` regularizes the spectrum, [`crate::spectrum`]): the tracks are shaped
    /// by the filter [`fit_filter`] fits with [`RoadSpec::fit`]. `None` (the default): the
    /// paper's first-order filter (eq. 12).
    pub spectrum: Option<RoadSpectrum>,
    /// Order and band of the fitted filter (used with `spectrum` only).
    pub fit: FitOptions,
}

impl RoadSpec {
    /// The paper's road class, B (`Gr = 16e-7`).
    pub const DEFAULT_CLASS: RoadClass = RoadClass::B;
    /// The paper's spatial cutoff `Ω0`, 0.005 cycle/m.
    pub const DEFAULT_CUTOFF: f64 = Roughness::DEFAULT_CUTOFF;
    /// The paper's speed, 30 m/s.
    pub const DEFAULT_SPEED: f64 = 30.0;
    /// The paper's Padé order, 4.
    pub const DEFAULT_PADE_ORDER: usize = 4;

    /// The paper's section 4 road: class B, `Ω0 = 0.005`, `V = 30 m/s`, Padé 4, independent
    /// tracks.
    pub fn paper() -> Self {
        Self {
            gr: Self::DEFAULT_CLASS.gr(),
            cutoff: Self::DEFAULT_CUTOFF,
            speed: Self::DEFAULT_SPEED,
            pade_order: Self::DEFAULT_PADE_ORDER,
            model: TwoTrackRoad::Independent,
            spectrum: None,
            fit: FitOptions::default(),
        }
    }

    /// A road of ISO class `class` (Table 1) at `speed`, other fields the defaults.
    pub fn from_class(class: RoadClass, speed: f64) -> Self {
        Self {
            gr: class.gr(),
            speed,
            ..Self::paper()
        }
    }

    /// Slowest speed accepted, m/s (0.36 km/h): below it the road filter's pole `2π Ω0 V` and
    /// the Padé delays' poles approach 0 and the loop is marginal by the stability rule.
    pub const MIN_SPEED: f64 = 0.1;
    /// Fastest speed accepted, m/s (720 km/h, beyond any road vehicle; the ISO 8608 road model
    /// is meant for road speeds), so that a typo such as `1e5` is not optimized silently.
    pub const MAX_SPEED: f64 = 200.0;
    /// Range of `Gr` accepted, m²/(cycle/m): 1e-12 (400 000 times smoother than class A) to 1
    /// (150 times rougher than class H).
    pub const GR_RANGE: (f64, f64) = (1e-12, 1.0);
    /// Range of the spatial cutoff `Ω0` accepted, cycle/m (usual values 0.001-0.02).
    pub const CUTOFF_RANGE: (f64, f64) = (1e-5, 1.0);

    /// Checks that `Gr`, `Ω0` and `V` are finite and in their plausible ranges
    /// ([`RoadSpec::GR_RANGE`], [`RoadSpec::CUTOFF_RANGE`], [`RoadSpec::MIN_SPEED`] to
    /// [`RoadSpec::MAX_SPEED`]), `1 ≤ N ≤ MAX_PADE_ORDER` and the model's parameters; errors are
    /// [`FilterError::InvalidRoad`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v, (lo, hi), unit) in [
            ("gr", self.gr, Self::GR_RANGE, "m^2/(cycle/m)"),
            ("cutoff", self.cutoff, Self::CUTOFF_RANGE, "cycle/m"),
            (
                "speed",
                self.speed,
                (Self::MIN_SPEED, Self::MAX_SPEED),
                "m/s",
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(FilterError::InvalidRoad {
                    field,
                    reason: format!("must be finite and > 0, got {}", short(v)),
                });
            }
            if !(lo..=hi).contains(&v) {
                return Err(FilterError::InvalidRoad {
                    field,
                    reason: format!(
                        "{} {unit} is outside the plausible range {} to {} {unit}",
                        short(v),
                        short(lo),
                        short(hi)
                    ),
                });
            }
        }
        if self.pade_order == 0 || self.pade_order > MAX_PADE_ORDER {
            return Err(FilterError::InvalidRoad {
                field: "pade_order",
                reason: format!(
                    "must be between 1 and {MAX_PADE_ORDER}, got {} (the paper uses {})",
                    self.pade_order,
                    Self::DEFAULT_PADE_ORDER
                ),
            });
        }
        self.model
            .validate()
            .map_err(|e| FilterError::InvalidRoad {
                field: "model",
                reason: e.to_string(),
            })?;
        if let Some(sp) = &self.spectrum {
            sp.validate().map_err(|e| FilterError::InvalidRoad {
                field: "spectrum",
                reason: e.to_string(),
            })?;
            self.fit.validate().map_err(|e| FilterError::InvalidRoad {
                field: "fit",
                reason: e.to_string(),
            })?;
        }
        Ok(())
    }

    /// The same road at another operating point: speed `speed` and, if given, the class or
    /// `Gr` of that point (not both; not for a road with a `spectrum`, whose roughness is the
    /// spectrum's); validated.
    pub fn at(&self, speed: f64, class: Option<RoadClass>, gr: Option<f64>) -> Result<Self> {
        if self.spectrum.is_some() && (class.is_some() || gr.is_some()) {
            return Err(FilterError::InvalidRoad {
                field: "gr",
                reason: "a road given by a spectrum or a profile takes no `class` or `gr`".into(),
            });
        }
        let gr = gr_of(class, gr)
            .map_err(|reason| FilterError::InvalidRoad {
                field: "gr",
                reason,
            })?
            .unwrap_or(self.gr);
        let spec = Self {
            gr,
            speed,
            ..self.clone()
        };
        spec.validate()?;
        Ok(spec)
    }

    /// The roughness (`Gr`, `Ω0`) of this road.
    pub fn roughness(&self) -> Result<Roughness> {
        Roughness::new(self.gr, self.cutoff)
    }

    /// The fitted shaping filter of this road's `spectrum` at its speed, `None` for the
    /// paper's road (no spectrum); validated.
    pub fn fitted_filter(&self) -> Result<Option<FittedFilter>> {
        self.validate()?;
        match &self.spectrum {
            None => Ok(None),
            Some(sp) => Ok(Some(fit_filter(sp, self.cutoff, self.speed, &self.fit)?)),
        }
    }

    /// One track's shaping filter at this road's speed (unit white noise to displacement, m):
    /// eq. (12) without a spectrum, else [`RoadSpec::fitted_filter`]'s; validated.
    pub fn track_filter(&self) -> Result<StateSpace> {
        match self.fitted_filter()? {
            Some(f) => Ok(f.system),
            None => self.roughness()?.filter(self.speed),
        }
    }

    /// The road under every axle of `tracks` ([`TwoTrackRoad::excitation_with_filter`] with
    /// this road's [`track_filter`](RoadSpec::track_filter), speed, Padé order and model),
    /// after [`RoadSpec::validate`]. Without a spectrum this is
    /// [`TwoTrackRoad::excitation`] with the road's roughness, as in the paper.
    pub fn excitation(&self, tracks: &[TrackLayout]) -> Result<RoadExcitation> {
        self.validate()?;
        if self.spectrum.is_none() {
            return self
                .model
                .excitation(&self.roughness()?, self.speed, tracks, self.pade_order);
        }
        self.model.excitation_with_filter(
            &self.track_filter()?,
            self.speed,
            tracks,
            self.pade_order,
        )
    }
}

/// An input number as the user would write it, without 300 digits for `1e300` or `1e-300`.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl Default for RoadSpec {
    fn default() -> Self {
        Self::paper()
    }
}

/// The serialized form of a [`RoadSpec`] (the `[road]` table of a configuration), with a list
/// of operating points of a type `P` the front end chooses (a `RoadSpec` alone takes none:
/// `P =` [`NoPoint`]).
///
/// Every field is optional; the defaults are [`RoadSpec`]'s constants. `class` is parsed by
/// [`RoadClass`]'s `FromStr` (any case); an unknown name is reported as
/// ``invalid `road.class`: unknown road class `Z` (use A, …, H)``. [`RoadTable::spec`] resolves
/// class or `Gr` (not both) and validates.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct RoadTable<P = NoPoint> {
    /// ISO 8608 class `"A"`..`"H"` (Table 1); default [`RoadSpec::DEFAULT_CLASS`] unless `gr`
    /// is given.
    #[cfg_attr(
        feature = "serde",
        serde(
            default,
            skip_serializing_if = "Option::is_none",
            deserialize_with = "class_field"
        )
    )]
    pub class: Option<RoadClass>,
    /// Roughness coefficient `Gr`, m²/(cycle/m), instead of a class.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub gr: Option<f64>,
    /// Spatial cutoff `Ω0`, cycle/m.
    #[cfg_attr(feature = "serde", serde(default = "default_cutoff"))]
    pub cutoff: f64,
    /// Speed `V`, m/s.
    #[cfg_attr(feature = "serde", serde(default = "default_speed"))]
    pub speed: f64,
    /// Padé order of the wheelbase delays.
    #[cfg_attr(feature = "serde", serde(default = "default_pade_order"))]
    pub pade_order: usize,
    /// The track model (`"independent"` or `{ correlated = { coherence_cutoff = … } }`).
    /// Not given: independent, except for a two-track `profile`, whose fitted coherence
    /// cutoff ([`crate::ProfileAnalysis::coherence_cutoff`]) makes it correlated.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub model: Option<TwoTrackRoad>,
    /// A general spectrum instead of `class`/`gr` (see [`RoadSpec::spectrum`]): `{ gd_n0 =
    /// 256e-6, waviness = 2.5 }`, `{ class = "c", waviness = 2.5 }` (ISO 8608 class means),
    /// a two-slope `{ gd_n0 = …, waviness = 2.0, waviness_high = 1.5 }` or a table `{ n = […],
    /// gd = […] }` (cycle/m, m³).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub spectrum: Option<RoadSpectrum>,
    /// A measured profile (CSV, [`crate::profile`]) to design for: its ISO 8608 fit
    /// (`Gd(n0)`, `w`, [`Profile::analyze`](crate::Profile::analyze)) becomes the spectrum.
    /// A relative path is taken from the folder given to [`RoadTable::spec_in`].
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub profile: Option<std::path::PathBuf>,
    /// Order and band of the fitted filter, `{ order = 6, band_hz = [0.5, 80.0] }` (with
    /// `spectrum` or `profile`).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "is_default_fit")
    )]
    pub fit: FitOptions,
    /// Operating points (`[[road.points]]`), for front ends that optimize over several.
    #[cfg_attr(
        feature = "serde",
        serde(default = "Vec::new", skip_serializing_if = "Vec::is_empty")
    )]
    pub points: Vec<P>,
}

/// The operating-point type of a plain [`RoadSpec`]: none can be given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum NoPoint {}

impl<P> Default for RoadTable<P> {
    fn default() -> Self {
        Self {
            class: None,
            gr: None,
            cutoff: RoadSpec::DEFAULT_CUTOFF,
            speed: RoadSpec::DEFAULT_SPEED,
            pade_order: RoadSpec::DEFAULT_PADE_ORDER,
            model: None,
            spectrum: None,
            profile: None,
            fit: FitOptions::default(),
            points: Vec::new(),
        }
    }
}

#[cfg(feature = "serde")]
fn is_default_fit(f: &FitOptions) -> bool {
    *f == FitOptions::default()
}

impl<P> RoadTable<P> {
    /// The road this table describes (class or `Gr`, not both; neither: the default class;
    /// or a `spectrum`, or a `profile` read relative to the current folder), validated
    /// ([`RoadSpec::validate`]).
    pub fn spec(&self) -> Result<RoadSpec> {
        self.spec_in(std::path::Path::new(""))
    }

    /// [`RoadTable::spec`] with a relative `profile` path taken from the folder `dir` (e.g.
    /// the configuration file's). Errors name `road.profile` (with the file, line and column
    /// of a bad row) or `road.spectrum`.
    pub fn spec_in(&self, dir: &std::path::Path) -> Result<RoadSpec> {
        let given = |field| FilterError::InvalidRoad {
            field,
            reason: "give one of `class`/`gr`, `spectrum` and `profile`".into(),
        };
        let has_gr = self.class.is_some() || self.gr.is_some();
        let mut fitted_model = None;
        let spectrum =
            match (&self.spectrum, &self.profile) {
                (Some(_), Some(_)) => return Err(given("profile")),
                (Some(_), None) if has_gr => return Err(given("spectrum")),
                (None, Some(_)) if has_gr => return Err(given("profile")),
                (Some(s), None) => Some(s.clone()),
                (None, Some(p)) => {
                    let path = dir.join(p);
                    let analysis = crate::Profile::read_csv(&path)
                        .and_then(|prof| prof.analyze())
                        .map_err(|e| FilterError::InvalidRoad {
                            field: "profile",
                            reason: e.to_string(),
                        })?;
                    if self.model.is_none() {
                        fitted_model =
                            analysis.coherence_cutoff.map(|c| TwoTrackRoad::Correlated {
                                coherence_cutoff: c,
                            });
                    }
                    Some(analysis.classification.spectrum().map_err(|e| {
                        FilterError::InvalidRoad {
                            field: "profile",
                            reason: format!("{}: fitted {e}", path.display()),
                        }
                    })?)
                }
                (None, None) => None,
            };
        let mut spec = self.paper_spec()?;
        if let Some(m) = fitted_model {
            spec.model = m;
        }
        spec.spectrum = spectrum;
        spec.fit = self.fit;
        spec.validate()?;
        Ok(spec)
    }

    fn paper_spec(&self) -> Result<RoadSpec> {
        let gr = gr_of(self.class, self.gr)
            .map_err(|reason| FilterError::InvalidRoad {
                field: "gr",
                reason,
            })?
            .unwrap_or(RoadSpec::DEFAULT_CLASS.gr());
        let spec = RoadSpec {
            gr,
            cutoff: self.cutoff,
            speed: self.speed,
            pade_order: self.pade_order,
            model: self.model.unwrap_or_default(),
            spectrum: None,
            fit: FitOptions::default(),
        };
        Ok(spec)
    }
}

impl From<RoadSpec> for RoadTable {
    fn from(s: RoadSpec) -> Self {
        Self {
            class: None,
            gr: s.spectrum.is_none().then_some(s.gr),
            cutoff: s.cutoff,
            speed: s.speed,
            pade_order: s.pade_order,
            model: (!s.model.is_independent()).then_some(s.model),
            spectrum: s.spectrum,
            profile: None,
            fit: s.fit,
            points: Vec::new(),
        }
    }
}

impl TryFrom<RoadTable> for RoadSpec {
    type Error = FilterError;
    fn try_from(t: RoadTable) -> Result<Self> {
        t.spec()
    }
}

#[cfg(feature = "serde")]
fn default_cutoff() -> f64 {
    RoadSpec::DEFAULT_CUTOFF
}
#[cfg(feature = "serde")]
fn default_speed() -> f64 {
    RoadSpec::DEFAULT_SPEED
}
#[cfg(feature = "serde")]
fn default_pade_order() -> usize {
    RoadSpec::DEFAULT_PADE_ORDER
}

/// `class` of a road table: the [`RoadClass`] parser, its error naming `road.class`.
#[cfg(feature = "serde")]
fn class_field<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<RoadClass>, D::Error> {
    use serde::de::Error;
    let name = <String as serde::Deserialize>::deserialize(d)?;
    name.parse().map(Some).map_err(|e: FilterError| {
        D::Error::custom(FilterError::InvalidRoad {
            field: "class",
            reason: e.to_string(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_paper_road() {
        let s = RoadSpec::default();
        assert_eq!(s.gr, 16e-7);
        assert_eq!((s.cutoff, s.speed, s.pade_order), (0.005, 30.0, 4));
        assert!(s.model.is_independent());
        assert_eq!(RoadTable::<NoPoint>::default().spec().unwrap(), s);
        assert_eq!(RoadSpec::from_class(RoadClass::D, 12.0).gr, 256e-7);
    }

    #[test]
    fn validation_names_the_field() {
        let field = |s: RoadSpec| match s.validate() {
            Err(FilterError::InvalidRoad { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let p = RoadSpec::paper;
        assert_eq!(field(RoadSpec { gr: -1.0, ..p() }), "gr");
        assert_eq!(
            field(RoadSpec {
                cutoff: f64::NAN,
                ..p()
            }),
            "cutoff"
        );
        assert_eq!(field(RoadSpec { speed: 0.0, ..p() }), "speed");
        assert_eq!(
            field(RoadSpec {
                pade_order: 0,
                ..p()
            }),
            "pade_order"
        );
        assert_eq!(
            field(RoadSpec {
                pade_order: 21,
                ..p()
            }),
            "pade_order"
        );
        let bad_model = RoadSpec {
            model: TwoTrackRoad::Correlated {
                coherence_cutoff: -1.0,
            },
            ..p()
        };
        assert_eq!(field(bad_model), "model");
        let e = RoadSpec { speed: 0.0, ..p() }.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid `road.speed`: must be finite and > 0, got 0"
        );
        assert!(p().at(20.0, Some(RoadClass::A), Some(1e-6)).is_err());
        let at = p().at(20.0, Some(RoadClass::C), None).unwrap();
        assert_eq!((at.speed, at.gr), (20.0, 64e-7));
        assert_eq!(p().at(20.0, None, None).unwrap().gr, 16e-7);
    }

    #[test]
    fn class_names_parse_in_any_case_and_list_a_to_h() {
        assert_eq!("b".parse::<RoadClass>().unwrap(), RoadClass::B);
        assert_eq!(" H ".parse::<RoadClass>().unwrap(), RoadClass::H);
        for c in RoadClass::ALL {
            assert_eq!(c.name().parse::<RoadClass>().unwrap(), c);
            assert_eq!(c.to_string(), c.name());
        }
        let e = "Z".parse::<RoadClass>().unwrap_err().to_string();
        assert_eq!(e, "unknown road class `Z` (use A, B, C, D, E, F, G or H)");
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_reads_class_or_gr_with_defaults() {
        let s: RoadSpec = serde_json::from_str(r#"{"class":"B"}"#).unwrap();
        assert_eq!(s, RoadSpec::paper());
        let s: RoadSpec = serde_json::from_str(r#"{}"#).unwrap();
        assert_eq!(s, RoadSpec::paper());
        let s: RoadSpec = serde_json::from_str(r#"{"gr":1e-6,"speed":12.0}"#).unwrap();
        assert_eq!((s.gr, s.speed), (1e-6, 12.0));
        let e = serde_json::from_str::<RoadSpec>(r#"{"class":"Z"}"#).unwrap_err();
        assert!(e
            .to_string()
            .contains("invalid `road.class`: unknown road class `Z`"));
        let e = serde_json::from_str::<RoadSpec>(r#"{"class":"b","gr":1e-6}"#).unwrap_err();
        assert!(e.to_string().contains("not both"), "{e}");
        let e = serde_json::from_str::<RoadSpec>(r#"{"speed":-1.0}"#).unwrap_err();
        assert!(e.to_string().contains("road.speed"), "{e}");
        assert!(serde_json::from_str::<RoadSpec>(r#"{"points":[{}]}"#).is_err());
        assert!(serde_json::from_str::<RoadSpec>(r#"{"speeed":1.0}"#).is_err());
        let corr = RoadSpec {
            model: TwoTrackRoad::Correlated {
                coherence_cutoff: 0.2,
            },
            ..RoadSpec::from_class(RoadClass::C, 20.0)
        };
        let text = serde_json::to_string(&corr).unwrap();
        assert_eq!(serde_json::from_str::<RoadSpec>(&text).unwrap(), corr);
        let text = serde_json::to_string(&RoadSpec::paper()).unwrap();
        assert!(!text.contains("model"), "{text}");
    }

    fn car_tracks() -> Vec<TrackLayout> {
        ["left", "right"]
            .iter()
            .map(|n| TrackLayout::from_positions(*n, (0, 1.2), &[(1, -1.436)]).unwrap())
            .collect()
    }

    #[test]
    fn a_spectrum_road_is_shaped_by_its_fitted_filter_on_every_track() {
        use crate::testutil::eval;
        use lti_core::Complex64;
        let spec = RoadSpec {
            spectrum: Some(RoadSpectrum::iso(256e-6, 2.5).unwrap()),
            ..RoadSpec::paper()
        };
        let fitted = spec.fitted_filter().unwrap().unwrap();
        let n = fitted.system.n_states();
        for model in [
            TwoTrackRoad::Independent,
            TwoTrackRoad::Correlated {
                coherence_cutoff: 0.2,
            },
        ] {
            let ex = RoadSpec {
                model,
                ..spec.clone()
            }
            .excitation(&car_tracks())
            .unwrap();
            let extra = if model.is_independent() { 0 } else { 2 };
            assert_eq!(ex.system.n_states(), 2 * n + extra + 2 * 4);
            assert_eq!(ex.state_names.len(), ex.system.n_states());
            for w in [0.3, 2.0, 10.0, 60.0] {
                let s = Complex64::new(0.0, w);
                let h = eval(&ex.system, s);
                let g2 = eval(&fitted.system, s)[(0, 0)].norm_sqr();
                // Each lead axle: the fitted PSD; cross-spectrum: coherence · PSD.
                let (l, r) = (
                    ex.output_index(0, 0).unwrap(),
                    ex.output_index(1, 0).unwrap(),
                );
                let sll: f64 = (0..h.ncols()).map(|k| h[(l, k)].norm_sqr()).sum();
                let slr: Complex64 = (0..h.ncols()).map(|k| h[(l, k)] * h[(r, k)].conj()).sum();
                assert!((sll / g2 - 1.0).abs() < 1e-9, "{model:?} at {w}");
                let gamma = model.coherence(w / (2.0 * std::f64::consts::PI * 30.0));
                assert!((slr.re / g2 - gamma).abs() < 1e-9 && slr.im.abs() / g2 < 1e-9);
            }
        }
        // The paper's road keeps eq. (12)'s filter and its excitation exactly.
        let paper = RoadSpec::paper();
        assert!(paper.fitted_filter().unwrap().is_none());
        let direct = TwoTrackRoad::Independent
            .excitation(&paper.roughness().unwrap(), 30.0, &car_tracks(), 4)
            .unwrap();
        assert_eq!(paper.excitation(&car_tracks()).unwrap(), direct);
        // A w = 2 spectrum with Gd(n0) = Gr/(π n0²) builds the paper's excitation (to rounding).
        let w2 = RoadSpec {
            spectrum: Some(RoadSpectrum::iso(16e-7 / (std::f64::consts::PI * 0.01), 2.0).unwrap()),
            ..RoadSpec::paper()
        };
        let e2 = w2.excitation(&car_tracks()).unwrap();
        assert_eq!(e2.state_names, direct.state_names);
        assert!((e2.system.a() - direct.system.a()).abs().max() < 1e-12);
        assert!((e2.system.b() - direct.system.b()).abs().max() < 1e-15);
    }

    #[test]
    fn spectrum_road_errors_name_the_field() {
        let bad = RoadSpec {
            spectrum: Some(RoadSpectrum::Iso {
                gd_n0: 1e-4,
                waviness: 5.0,
            }),
            ..RoadSpec::paper()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("invalid `road.spectrum`"));
        let bad_fit = RoadSpec {
            spectrum: Some(RoadSpectrum::iso(1e-4, 2.5).unwrap()),
            fit: FitOptions {
                order: 0,
                ..FitOptions::default()
            },
            ..RoadSpec::paper()
        };
        assert!(bad_fit
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("invalid `road.fit`"));
        let sp = RoadSpec {
            spectrum: Some(RoadSpectrum::iso(1e-4, 2.5).unwrap()),
            ..RoadSpec::paper()
        };
        assert!(sp.at(20.0, Some(RoadClass::C), None).is_err());
        assert_eq!(sp.at(20.0, None, None).unwrap().speed, 20.0);
        let t = RoadTable::<NoPoint> {
            spectrum: sp.spectrum.clone(),
            class: Some(RoadClass::B),
            ..RoadTable::default()
        };
        assert!(t.spec().unwrap_err().to_string().contains("road.spectrum"));
        let t = RoadTable::<NoPoint> {
            spectrum: sp.spectrum.clone(),
            profile: Some("x.csv".into()),
            ..RoadTable::default()
        };
        assert!(t.spec().unwrap_err().to_string().contains("road.profile"));
    }

    #[test]
    fn a_profile_table_designs_for_the_profiles_iso_fit() {
        use rand::{Rng, SeedableRng};
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut u = move || r.random::<f64>();
        let truth = RoadSpectrum::iso(256e-6, 2.5).unwrap();
        let p = crate::synthesize(&truth, 0.001, 1 << 15, 0.1, None, &mut u).unwrap();
        let dir = std::env::temp_dir().join(format!("sf-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("road.csv"), p.to_csv()).unwrap();
        let t = RoadTable::<NoPoint> {
            profile: Some("road.csv".into()),
            speed: 20.0,
            ..RoadTable::default()
        };
        let spec = t.spec_in(&dir).unwrap();
        let read = crate::Profile::read_csv(&dir.join("road.csv")).unwrap();
        let c = read.analyze().unwrap().classification;
        assert_eq!(
            spec.spectrum,
            Some(RoadSpectrum::iso(c.gd_n0, c.waviness).unwrap())
        );
        assert!((c.waviness - 2.5).abs() < 0.1, "{c:?}");
        assert_eq!(spec.speed, 20.0);
        // One track: no coherence, independent tracks.
        assert!(spec.model.is_independent());
        // Two tracks and no `model`: correlated with the fitted cutoff; an explicit model stays.
        let g = |n: f64| 1.0 / (1.0 + (n / 0.15) * (n / 0.15));
        let p2 = crate::synthesize(&truth, 0.001, 1 << 15, 0.1, Some(&g), &mut u).unwrap();
        std::fs::write(dir.join("road2.csv"), p2.to_csv()).unwrap();
        let fitted = crate::Profile::read_csv(&dir.join("road2.csv"))
            .unwrap()
            .analyze()
            .unwrap()
            .coherence_cutoff
            .unwrap();
        assert!((fitted / 0.15 - 1.0).abs() < 0.15, "{fitted}");
        let t2 = RoadTable::<NoPoint> {
            profile: Some("road2.csv".into()),
            ..RoadTable::default()
        };
        assert_eq!(
            t2.spec_in(&dir).unwrap().model,
            TwoTrackRoad::Correlated {
                coherence_cutoff: fitted
            }
        );
        let t3 = RoadTable::<NoPoint> {
            model: Some(TwoTrackRoad::Independent),
            ..t2
        };
        assert!(t3.spec_in(&dir).unwrap().model.is_independent());
        // A bad row surfaces with file, line and column under `road.profile`.
        std::fs::write(dir.join("bad.csv"), "0,0\n0.1,x\n").unwrap();
        let t = RoadTable::<NoPoint> {
            profile: Some("bad.csv".into()),
            ..RoadTable::default()
        };
        let e = t.spec_in(&dir).unwrap_err().to_string();
        assert!(
            e.starts_with("invalid `road.profile`: ")
                && e.ends_with("bad.csv:2: column 2: `x` is not a number"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(feature = "serde")]
    #[test]
    fn serde_reads_spectra() {
        let s: RoadSpec = serde_json::from_str(
            r#"{"spectrum":{"gd_n0":2.56e-4,"waviness":2.5},"fit":{"order":4}}"#,
        )
        .unwrap();
        assert_eq!(s.spectrum, Some(RoadSpectrum::iso(2.56e-4, 2.5).unwrap()));
        assert_eq!(s.fit.order, 4);
        assert_eq!(s.fit.band_hz, FitOptions::DEFAULT_BAND_HZ);
        let s: RoadSpec = serde_json::from_str(r#"{"spectrum":{"class":"c"}}"#).unwrap();
        assert_eq!(s.spectrum, Some(RoadSpectrum::iso(256e-6, 2.0).unwrap()));
        let s: RoadSpec = serde_json::from_str(
            r#"{"spectrum":{"gd_n0":1e-4,"waviness":2.0,"waviness_high":1.5}}"#,
        )
        .unwrap();
        assert_eq!(
            s.spectrum,
            Some(RoadSpectrum::two_slope(1e-4, 2.0, 1.5).unwrap())
        );
        let s: RoadSpec =
            serde_json::from_str(r#"{"spectrum":{"n":[0.01,1.0],"gd":[1e-2,1e-6]}}"#).unwrap();
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<RoadSpec>(&text).unwrap(), s);
        for bad in [
            r#"{"spectrum":{"gd_n0":1e-4,"waviness":7}}"#,
            r#"{"spectrum":{"class":"c","gd_n0":1e-4}}"#,
            r#"{"spectrum":{"n":[0.1,1.0]}}"#,
            r#"{"spectrum":{"gd_n0":1e-4,"wavines":2}}"#,
            r#"{"spectrum":{"gd_n0":1e-4},"class":"b"}"#,
        ] {
            assert!(serde_json::from_str::<RoadSpec>(bad).is_err(), "{bad}");
        }
    }
}
