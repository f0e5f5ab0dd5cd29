//! Frequency responses: Figure 8 of the paper (section 4.2), the magnitude of the closed-loop
//! frequency response from each road track's white noise to the physical outputs (by default
//! the comfort-weighted seat accelerations and the roll rate), for several designs, at the
//! study's first operating point.
//!
//! The closed loop `u = F y` is eq. (16); the physical output rows are `Cp + Dp F C2` (with
//! feedthrough `Dp F D21` from the road noise, zero for the built-in models). The inputs are
//! the unit-intensity white noises `w` of the tracks (eq. 12), so a magnitude reads "output
//! units per unit white noise"; the PSD of the output is its square.
//!
//! Cost: each design's closed loop is built once and prepared once by
//! [`lti_core::FrequencyResponse`] (one Hessenberg reduction), then each frequency is one
//! `O(n²)` Hessenberg solve per design. A [`Budget`] (deadline and the study's cancellation)
//! is checked between frequencies, so a run cut short has the same frequencies for every
//! design.

use crate::config::{Loaded, StartSection, StructureKind, StructureSection};
use crate::error::{Context, Result};
use crate::observer::{Labelled, Notice, Observer};
use crate::study::{Structure, Study};
use lti_core::FrequencyResponse;
use nalgebra::DMatrix;
use std::time::{Duration, Instant};
use vehicle_models::{OutputKind, VehiclePlant};

/// Frequencies a response may be asked for, Hz: far beyond the 0.1-400 Hz of vehicle
/// dynamics and the ISO 2631 weightings.
pub const FREQUENCY_RANGE: (f64, f64) = (1e-4, 1e5);

/// Largest number of frequencies of a logarithmic grid ([`log_grid`]).
pub const MAX_POINTS: usize = 100_000;

/// A run's budget: an optional deadline (with the study's cancellation, what stops it).
#[derive(Debug, Clone, Copy, Default)]
pub struct Budget {
    deadline: Option<Instant>,
}

impl Budget {
    /// A budget of `time_limit` from now (`None`: unlimited); errors on a limit that is not a
    /// finite number of seconds > 0.
    pub fn new(time_limit: Option<f64>) -> Result<Budget> {
        let deadline = match time_limit {
            None => None,
            Some(t) => Some(
                Duration::try_from_secs_f64(t)
                    .ok()
                    .filter(|d| !d.is_zero())
                    .and_then(|d| Instant::now().checked_add(d))
                    .ok_or_else(|| {
                        invalid!("--time-limit {t}: need a finite number of seconds > 0")
                    })?,
            ),
        };
        Ok(Budget { deadline })
    }

    /// What stops the run now (`interrupted`, `time limit`), if anything.
    pub fn stop(&self, study: &Study) -> Option<&'static str> {
        if study.is_interrupted() {
            Some("interrupted")
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some("time limit")
        } else {
            None
        }
    }

    /// What is left of the budget (`None`: unlimited), at least 1 ms.
    pub fn left(&self) -> Option<Duration> {
        self.deadline.map(|d| {
            d.saturating_duration_since(Instant::now())
                .max(Duration::from_millis(1))
        })
    }
}

/// Where a compared design comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignRole {
    /// The config's `designs[i]`.
    Config(usize),
    /// The start point.
    Nominal,
    /// The optimum of the config's structure.
    Optimal,
    /// The optimal active static output feedback, started from the passive optimum.
    OptimalActive,
}

/// A named gain to compare.
#[derive(Debug, Clone)]
pub struct NamedGain {
    /// Legend label.
    pub name: String,
    /// `F`.
    pub gain: DMatrix<f64>,
    /// Where it comes from.
    pub role: DesignRole,
}

/// The designs to compare: the config's `[[designs]]`, or by default `nominal` (the start
/// point), `optimal` (the config's structure optimized at its operating point(s)) and, when
/// `with_active`, the structure is passive/linear and the vehicle has at least two channels,
/// `optimal active` (full static output feedback started from the passive optimum). The
/// optimizations get what is left of `budget`.
pub fn designs(
    loaded: &Loaded,
    problem: &Study,
    with_active: bool,
    budget: &Budget,
    obs: &mut dyn Observer,
) -> Result<Vec<NamedGain>> {
    let limited = |p: &Study| -> Study {
        let mut p = p.clone();
        if let Some(left) = budget.left() {
            p.settings.time_limit = Some(p.settings.time_limit.map_or(left, |t| t.min(left)));
        }
        p
    };
    let mut out = Vec::new();
    if !loaded.config.designs.is_empty() {
        for (i, (name, theta)) in problem.designs(loaded)?.into_iter().enumerate() {
            let gain = problem.structure.as_dyn().gain(&theta)?;
            out.push(NamedGain {
                name,
                gain,
                role: DesignRole::Config(i),
            });
        }
        return Ok(out);
    }
    let nominal = problem.structure.as_dyn().gain(&problem.theta0)?;
    out.push(NamedGain {
        name: "nominal".into(),
        gain: nominal,
        role: DesignRole::Nominal,
    });
    let opt = limited(problem).optimize(
        "optimal",
        &problem.theta0,
        &mut Labelled {
            inner: obs,
            what: "optimizing the optimal design",
        },
    )?;
    note_unconverged("optimal", &opt, obs);
    let passive = !matches!(problem.structure, Structure::Full(_));
    // The skyhook kinds are linear structures too, but not passive hardware.
    let hooks = loaded.config.structure.kind.uses_absolute_velocities();
    let label = if passive && !hooks {
        "optimal passive"
    } else {
        "optimal"
    };
    let opt_gain = opt.gain.clone();
    out.push(NamedGain {
        name: label.into(),
        gain: opt.gain,
        role: DesignRole::Optimal,
    });
    if with_active && passive && problem.points[0].plant.plant.n_controls() >= 2 {
        let mut l2 = loaded.clone();
        l2.config.structure = StructureSection {
            kind: StructureKind::ActiveSof,
            ..Default::default()
        };
        // The active design measures `[d, ḋ]` (and `d̈`) only: a skyhook optimum starts it
        // from its passive part (the absolute velocity columns come last).
        let ny = problem.points[0].plant.vehicle.n_measurements();
        let start = opt_gain.columns(0, ny.min(opt_gain.ncols()));
        l2.config.start = StartSection {
            gain: Some(
                start
                    .row_iter()
                    .map(|r| r.iter().copied().collect())
                    .collect(),
            ),
            ..Default::default()
        };
        let mut p2 = Study::from_config(&l2)?;
        p2.settings
            .interrupt
            .clone_from(&problem.settings.interrupt);
        let p2 = limited(&p2);
        let act = p2
            .optimize(
                "optimal active",
                &p2.theta0,
                &mut Labelled {
                    inner: obs,
                    what: "optimizing the optimal active design",
                },
            )
            .context("optimizing the active static output feedback")?;
        note_unconverged("optimal active", &act, obs);
        // On the problem's plant: zero on the absolute velocities of a skyhook kind.
        let full = problem.points[0].plant.plant.n_measurements();
        let mut gain = DMatrix::zeros(act.gain.nrows(), full.max(act.gain.ncols()));
        gain.columns_mut(0, act.gain.ncols()).copy_from(&act.gain);
        out.push(NamedGain {
            name: "optimal active".into(),
            gain,
            role: DesignRole::OptimalActive,
        });
    }
    Ok(out)
}

/// Says when a default design's optimization stopped early (time limit, cancellation,
/// another limit): its best point is what is compared.
fn note_unconverged(name: &str, d: &crate::study::Design, obs: &mut dyn Observer) {
    if let Some(o) = &d.outcome {
        if !o.termination.is_converged() {
            obs.notice(&Notice::note(format!(
                "the optimization of design `{name}` ended {:?}; its best point is plotted",
                o.termination
            )));
        }
    }
}

/// The outputs of Figure 8: every comfort point's weighted acceleration and the roll rate
/// (if present).
pub fn figure8_outputs(plant: &VehiclePlant) -> Vec<usize> {
    plant
        .physical
        .iter()
        .enumerate()
        .filter(|(_, o)| {
            matches!(
                o.kind,
                OutputKind::ComfortAcceleration(_) | OutputKind::RollRate
            )
        })
        .map(|(i, _)| i)
        .collect()
}

/// `points` frequencies from `fmin` to `fmax` Hz, logarithmically spaced; errors unless
/// `0 < fmin < fmax` lie in [`FREQUENCY_RANGE`] and `2 ≤ points ≤ MAX_POINTS`.
pub fn log_grid(fmin: f64, fmax: f64, points: usize) -> Result<Vec<f64>> {
    if !(fmin.is_finite() && fmin > 0.0 && fmax.is_finite() && fmax > fmin) {
        bail!(
            "--wmin/--wmax: need 0 < wmin < wmax (Hz), got {} and {}",
            crate::config::short(fmin),
            crate::config::short(fmax)
        );
    }
    let (lo, hi) = FREQUENCY_RANGE;
    if fmin < lo || fmax > hi {
        bail!(
            "--wmin/--wmax: the frequencies must lie in {lo:e}..{hi:e} Hz (vehicle dynamics and \
             ISO 2631 weighting live in 0.1-400 Hz), got {} and {} Hz",
            crate::config::short(fmin),
            crate::config::short(fmax)
        );
    }
    if !(2..=MAX_POINTS).contains(&points) {
        bail!("--points: need 2..={MAX_POINTS}, got {points}");
    }
    Ok(lti_core::logspace(fmin.log10(), fmax.log10(), points))
}

/// The magnitudes of a frequency response.
#[derive(Debug, Clone)]
pub struct Response {
    /// The frequencies done, Hz (a prefix of those asked for when stopped).
    pub frequencies: Vec<f64>,
    /// The physical outputs (indices into the plant's `physical`).
    pub outputs: Vec<usize>,
    /// `magnitude[design][output][input][frequency]`, |H| per unit white noise.
    pub magnitude: Vec<Vec<Vec<Vec<f64>>>>,
    /// What stopped the run before the last frequency (`interrupted`, `time limit`).
    pub stopped: Option<&'static str>,
}

/// The response of every design in `designs` from the road noises to `outputs` at
/// `frequencies` (Hz), on the study's first operating point; each design must stabilize the
/// loop. The budget is checked before each frequency, and each finished frequency is a
/// [`Observer::step`].
pub fn response(
    study: &Study,
    designs: &[NamedGain],
    outputs: &[usize],
    frequencies: &[f64],
    budget: &Budget,
    obs: &mut dyn Observer,
) -> Result<Response> {
    let point = &study.points[0];
    let plant = &point.plant;
    if let Some(&k) = outputs.iter().find(|&&k| k >= plant.physical.len()) {
        bail!(
            "output index {k} is out of range: the plant has {} physical outputs",
            plant.physical.len()
        );
    }
    if let Some(f) = frequencies.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        bail!("frequency {f} Hz: every frequency must be finite and > 0");
    }
    let nin = plant.disturbance_names.len();
    obs.stage("preparing the closed loops");
    let mut prepared = Vec::with_capacity(designs.len());
    for d in designs {
        let stability = vehicle_models::closed_loop_stability(plant, &d.gain)?;
        if !stability.is_stable() {
            bail!(
                "design `{}` does not stabilize the closed loop at {} m/s (spectral abscissa {:.3e})",
                d.name,
                point.speed(),
                stability.abscissa
            );
        }
        let sys = plant.physical_closed_loop(&d.gain, outputs)?;
        prepared
            .push(FrequencyResponse::new(&sys).map_err(|e| invalid!("design `{}`: {e}", d.name))?);
    }
    let mut mags: Vec<Vec<Vec<Vec<f64>>>> =
        vec![vec![vec![Vec::with_capacity(frequencies.len()); nin]; outputs.len()]; designs.len()];
    obs.stage(&format!("frequencies ({} designs)", designs.len()));
    let mut stopped = None;
    let mut done = 0;
    for &hz in frequencies {
        if let Some(why) = budget.stop(study) {
            stopped = Some(why);
            break;
        }
        let w = 2.0 * std::f64::consts::PI * hz;
        for ((d, fr), m) in designs.iter().zip(&prepared).zip(&mut mags) {
            let h = fr
                .at(w)
                .map_err(|e| invalid!("design `{}` at {} Hz: {e}", d.name, hz))?;
            for (o, mo) in m.iter_mut().enumerate() {
                for (i, mi) in mo.iter_mut().enumerate() {
                    mi.push(h[(o, i)].norm());
                }
            }
        }
        done += 1;
        obs.step();
    }
    Ok(Response {
        frequencies: frequencies[..done].to_vec(),
        outputs: outputs.to_vec(),
        magnitude: mags,
        stopped,
    })
}
