//! Time-domain runs of the closed loop over a random road generated from the same spectrum
//! (eq. 12: each track's unit white noise through the road filter), and the sample RMS of
//! every physical output beside the H2 (Lyapunov) prediction.
//!
//! Method: the closed loop `ẋ = A_c x + B_c w` (eq. 16) is discretized exactly for white noise
//! (`lti_core::discrete`, Van Loan): `x_{k+1} = A_d x_k + L_q ξ_k`, `ξ_k ~ N(0, I)` from a
//! seeded ChaCha8 generator with the Box-Muller transform ([`Normal`]). The samples are then
//! exactly those of the continuous process for any step. The initial state is drawn from the
//! stationary distribution `N(0, P)` (`P` the controllability Gramian, eq. 20), so there is no
//! warm-up and every sample counts. The study's first operating point is simulated.
//!
//! Statistical error: the mean square of each output is split into `B = 20` batches
//! ([`BATCHES`]); the standard error of the overall mean square is `sd(batch means)/√B` and
//! the relative error of the RMS is half its relative error. Written as `√(τ_eff / T)`, this
//! defines the effective correlation time `τ_eff` ([`batch_error`]).
//!
//! Memory: the run streams its samples to the caller's sink and keeps only running sums, so
//! its memory does not grow with the number of steps.

use crate::config::Loaded;
use crate::error::{Context, Result};
use crate::observer::{Labelled, Observer};
use crate::study::Study;
use lti_core::discrete::{discretize, psd_factor};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vehicle_models::VehiclePlant;

/// Most time steps of a run (`duration / dt`).
pub const MAX_STEPS: usize = 200_000_000;

/// Batches for the batch-means standard error.
pub const BATCHES: usize = 20;

/// The relative standard error of the RMS and `τ_eff` (module docs) of a run of `duration`
/// seconds whose overall mean square is `ms` and whose batch mean squares are `means`:
/// `se(ms) = sd(means)/√B`, relative RMS error `se(ms) / (2 ms)`, `τ_eff = rel² T`.
pub fn batch_error(means: &[f64], ms: f64, duration: f64) -> (f64, f64) {
    let nb = means.len() as f64;
    let mbar = means.iter().sum::<f64>() / nb;
    let var = means.iter().map(|m| (m - mbar).powi(2)).sum::<f64>() / (nb - 1.0).max(1.0);
    let se_ms = (var / nb).sqrt();
    let rel = if ms > 0.0 { 0.5 * se_ms / ms } else { 0.0 };
    (rel, rel * rel * duration)
}

/// Standard normal samples by the Box-Muller transform (pairs).
pub struct Normal {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normal {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }
    /// One `N(0, 1)` sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // (0, 1]
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

/// Duration, step and seed of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSpec {
    /// Duration, s.
    pub duration: f64,
    /// Sample time, s.
    pub dt: f64,
    /// Random seed.
    pub seed: u64,
}

impl SimSpec {
    /// The config's `[simulate]` with overrides; errors on a duration that is not > 0, a step
    /// not in `(0, duration]` or more than [`MAX_STEPS`] steps.
    pub fn from_config(
        loaded: &Loaded,
        duration: Option<f64>,
        dt: Option<f64>,
        seed: Option<u64>,
    ) -> Result<SimSpec> {
        let sec = &loaded.config.simulate;
        let spec = SimSpec {
            duration: duration.unwrap_or(sec.duration),
            dt: dt.unwrap_or(sec.dt),
            seed: seed.unwrap_or(sec.seed),
        };
        spec.check(&loaded.source)?;
        Ok(spec)
    }

    /// The checks of [`SimSpec::from_config`] (`src` names the config in errors).
    pub fn check(&self, src: &str) -> Result<()> {
        let (duration, dt) = (self.duration, self.dt);
        if !(duration.is_finite() && duration > 0.0) {
            bail!("{src}: duration must be > 0 s, got {duration}");
        }
        if !(dt.is_finite() && dt > 0.0 && dt <= duration) {
            bail!("{src}: `simulate.dt` must be > 0 and <= the duration, got {dt}");
        }
        if self.steps() > MAX_STEPS {
            bail!(
                "{src}: {} steps (duration/dt) is too many; use a larger dt",
                self.steps()
            );
        }
        Ok(())
    }

    /// The number of steps, `duration / dt` rounded.
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }
}

/// `θ` of a design by name: `nominal` or `start` (the start point), `optimal` (optimized
/// first, reporting to `obs`) or a `[[designs]]` name.
pub fn design_theta(
    study: &Study,
    loaded: &Loaded,
    name: &str,
    obs: &mut dyn Observer,
) -> Result<Vec<f64>> {
    let src = &loaded.source;
    match name {
        "nominal" | "start" => Ok(study.theta0.clone()),
        "optimal" => {
            let d = study.optimize(
                "optimal",
                &study.theta0,
                &mut Labelled {
                    inner: obs,
                    what: "optimizing the optimal design",
                },
            )?;
            Ok(d.outcome
                .map(|o| o.theta)
                .unwrap_or_else(|| study.theta0.clone()))
        }
        other => {
            let (i, ds) = loaded
                .config
                .designs
                .iter()
                .enumerate()
                .find(|(_, d)| d.name == other)
                .ok_or_else(|| {
                    invalid!(
                        "{src}: --design `{other}`: not `nominal`, `optimal` or a [[designs]] name"
                    )
                })?;
            match &ds.gain {
                Some(rows) => study.theta_from_gain_rows(rows),
                None => study.theta_from_named(&study.theta0, &ds.values),
            }
            .with_context(|| format!("{src}: designs[{i}] ({other})"))
        }
    }
}

/// One physical output's statistics over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputStats {
    /// Sample RMS.
    pub rms: f64,
    /// The H2 (Lyapunov) prediction of the RMS.
    pub predicted_rms: f64,
    /// Relative standard error of the sample RMS (batch means).
    pub relative_error: f64,
    /// Effective correlation time, s.
    pub tau_eff: f64,
}

/// What a run measured: the sample RMS of every physical output beside its prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// Samples (`steps + 1`, the initial state included).
    pub samples: usize,
    /// Per physical output (the plant's `physical` order).
    pub outputs: Vec<OutputStats>,
    /// The road states (index into the state, name with `_` for spaces): the road
    /// displacements a caller may record.
    pub road_states: Vec<(usize, String)>,
    /// Whether the caller's cancellation stopped the run (the statistics are then over the
    /// samples done).
    pub interrupted: bool,
}

/// The road states of `plant` (index into the state, name with `_` for spaces): the road
/// displacements a caller may record beside the outputs.
pub fn road_states(plant: &VehiclePlant) -> Vec<(usize, String)> {
    plant
        .state_names
        .iter()
        .enumerate()
        .filter(|(_, s)| s.starts_with("road "))
        .map(|(i, s)| (i, s.replace(' ', "_")))
        .collect()
}

/// One sample of a run, streamed to the caller.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Step index (0 for the initial state).
    pub k: usize,
    /// Time, s.
    pub t: f64,
    /// The closed loop's state.
    pub x: &'a [f64],
    /// The physical outputs.
    pub y: &'a [f64],
}

/// How often a long run checks the caller's cancellation.
const CANCEL_EVERY: usize = 1 << 14;

/// Simulates the closed loop of `plant` under `f` (module docs), streaming every sample to
/// `sink`; `interrupt` (the study's cancellation) is checked every few thousand steps.
pub fn run(
    plant: &VehiclePlant,
    f: &DMatrix<f64>,
    spec: &SimSpec,
    interrupt: Option<&structured_h2::Interrupt>,
    sink: &mut dyn FnMut(Sample<'_>),
) -> Result<Simulation> {
    let (dt, duration) = (spec.dt, spec.duration);
    let steps = spec.steps();
    let prediction = vehicle_models::report(plant, f)?;
    let all: Vec<usize> = (0..plant.physical.len()).collect();
    let cl = plant.physical_closed_loop(f, &all)?;
    let cpc = cl.c();
    if let Some(i) = (0..cl.d().nrows()).find(|&i| cl.d().row(i).iter().any(|&v| v != 0.0)) {
        bail!(
            "physical output `{}` has a direct feedthrough from the road noise (infinite \
             variance: e.g. the force of an inerter on a vehicle with tyre damping); cannot \
             simulate",
            plant.physical[i].name
        );
    }
    let n = cl.n_states();
    let disc = discretize(cl.a(), cl.b(), dt).context("discretizing the closed loop")?;
    let p = vehicle_models::closed_loop_gramian(plant, f).context("stationary covariance")?;
    let lp = psd_factor(&((&p + p.transpose()) * 0.5)).context("stationary covariance")?;
    let road_states = road_states(plant);
    let np = plant.physical.len();
    let mut rng = Normal::new(spec.seed);
    let mut xi = vec![0.0; n];
    xi.iter_mut().for_each(|v| *v = rng.sample());
    let mut x: Vec<f64> = (&lp * DMatrix::from_column_slice(n, 1, &xi))
        .iter()
        .copied()
        .collect();
    let mut xn = vec![0.0; n];
    let mut y = vec![0.0; np];
    let batch_len = (steps + 1).div_ceil(BATCHES);
    let mut sumsq = vec![0.0; np];
    let mut batch = vec![vec![0.0; np]; BATCHES];
    let mut batch_n = [0usize; BATCHES];
    let mut samples = 0usize;
    let mut interrupted = false;
    for k in 0..=steps {
        if k % CANCEL_EVERY == 0 && interrupt.is_some_and(structured_h2::Interrupt::is_triggered) {
            interrupted = true;
            break;
        }
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for j in 0..n {
                s += cpc[(i, j)] * x[j];
            }
            *yi = s;
            sumsq[i] += s * s;
        }
        let b = (k / batch_len).min(BATCHES - 1);
        for i in 0..np {
            batch[b][i] += y[i] * y[i];
        }
        batch_n[b] += 1;
        samples += 1;
        sink(Sample {
            k,
            t: k as f64 * dt,
            x: &x,
            y: &y,
        });
        if k == steps {
            break;
        }
        xi.iter_mut().for_each(|v| *v = rng.sample());
        disc.step(&x, &xi, &mut xn);
        std::mem::swap(&mut x, &mut xn);
    }
    let run_time = if interrupted {
        samples as f64 * dt
    } else {
        duration
    };
    let outputs = (0..np)
        .map(|i| {
            let ms = sumsq[i] / samples.max(1) as f64;
            let means: Vec<f64> = (0..BATCHES)
                .filter(|&b| batch_n[b] > 0)
                .map(|b| batch[b][i] / batch_n[b] as f64)
                .collect();
            let (relative_error, tau_eff) = batch_error(&means, ms, run_time);
            OutputStats {
                rms: ms.sqrt(),
                predicted_rms: prediction.outputs[i].rms,
                relative_error,
                tau_eff,
            }
        })
        .collect();
    Ok(Simulation {
        samples,
        outputs,
        road_states,
        interrupted,
    })
}
