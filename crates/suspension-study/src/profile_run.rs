//! Time-domain runs on a road profile: the closed loop driven by a measured (or synthetic)
//! road profile at the design speed, and the time-domain comfort and safety metrics of the
//! run.
//!
//! # Road under each contact
//! The profile (the CSV format of `shaping_filters::profile`, linear trend removed per track
//! as in `road analyze`) is the road's elevation `h(s)` against distance `s`, linearly
//! interpolated between rows. The frontmost contact of the vehicle is at
//! `s_front(t) = s_first + ℓ + V t`, `ℓ` the distance from the frontmost to the rearmost
//! contact (so that every contact is on the profile at `t = 0`), `V` the design speed (the
//! first operating point's); contact `j` at `x_j` in the body frame is at `s_front − (x_max −
//! x_j)`: the rear axles see the front's road delayed by exactly `wheelbase / V`, no Padé.
//! Left contacts read the profile's first track, right ones its second; a one-track profile
//! drives both sides with the same elevation (no roll input).
//!
//! # Discretization
//! The closed loop of `vehicle_models::road_input_plant` (`ẋ = A_c x + B_q0 q0 + B_q̇0 q̇0`)
//! is stepped at `dt` with `q0` the piecewise-linear interpolant of its samples `q0(k dt)`
//! and `q̇0` its slope on each step (first-order hold): with the block exponential
//! `exp([[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ0, Γ1], …]`,
//! `x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k)`, exact for that input (no truncation
//! error in time). The only approximation is the road itself: the interpolant through the
//! grid samples differs from the interpolant of the profile rows only on the steps that hold
//! a profile row, by at most a quarter of the profile's second difference there (and not at
//! all when `V dt` divides the row spacing and the grid hits the rows); above the profile's
//! Nyquist wavenumber `1/(2 dx)` the road has no content at all.
//!
//! # Start and warm-up
//! The state starts at the static equilibrium on the first road samples (`A_c x0 + B_q0
//! q0(0) = 0`); the first `T_w = ln(10⁴)/|α|` seconds (`α` the closed loop's spectral
//! abscissa: a transient decays by 10⁴) are simulated and discarded (the caller may override it).
//! The metrics use the samples after it; the duration (default: as much as the profile holds)
//! must fit in the profile, else the error names the file, its last row and the length needed.
//!
//! # Metrics (shaping_filters::dose)
//! RMS of every physical output beside the H2 prediction of the configured road (with the
//! batch-means error of `simulate`); per comfort point the ISO 2631-1 vibration dose value
//! `VDV = (∫ a_w⁴ dt)^{1/4}` (m/s^1.75) and crest factor (peak / RMS); per suspension channel
//! the largest `|travel|` against the axle's rattle space (the caller's or
//! `simulate.rattle_space`, margin = rattle space − max |travel|); per tyre the fraction of
//! the time its dynamic load unloads it completely (`−F_dyn > F_static`, lift-off).

use crate::config::Loaded;
use crate::document::num_or_null;
use crate::error::{Context, Result};
use crate::simulate::BATCHES;
use lti_core::discrete::expm;
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};
use shaping_filters::dose;
use shaping_filters::Profile;
use std::path::Path;
use vehicle_models::{
    report, road_input_plant, LinearVehicle, OutputKind, PhysicalOutput, RoadLoop, Track,
};

/// Most time steps of a profile run (memory: every output is kept for the metrics).
pub const MAX_STEPS: usize = 20_000_000;
/// Decay factor of a transient over the default warm-up.
const WARMUP_DECAY: f64 = 1e4;

/// The first-order-hold discretization of `ẋ = A x + B u` at step `dt` (module docs):
/// `(Φ, Γ0, Γ1)` with `x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k)`.
pub fn first_order_hold(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut big = DMatrix::zeros(n + 2 * m, n + 2 * m);
    big.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    big.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    for i in 0..m {
        big[(n + i, n + m + i)] = 1.0;
    }
    let e = expm(&big).context("discretizing the closed loop (first-order hold)")?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
        e.view((0, n + m), (n, m)).into_owned(),
    ))
}

/// Mean square, relative standard error of the RMS and `τ_eff` (as `simulate`): batch means
/// over [`BATCHES`] batches.
fn batch_stats(v: &[f64], duration: f64) -> (f64, f64, f64) {
    let n = v.len();
    let len = n.div_ceil(BATCHES).max(1);
    let means: Vec<f64> = v
        .chunks(len)
        .map(|c| c.iter().map(|x| x * x).sum::<f64>() / c.len() as f64)
        .collect();
    let ms = v.iter().map(|x| x * x).sum::<f64>() / n as f64;
    let (rel, tau) = crate::simulate::batch_error(&means, ms, duration);
    (ms, rel, tau)
}

/// Line (1-based) of the last data row of a profile file, for messages.
fn last_data_line(path: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(path).ok()?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with('#')
        })
        .map(|(i, _)| i + 1)
        .last()
}

/// The rattle space (m) of each axle, from `--rattle-space` or `simulate.rattle_space` (one
/// value for every axle, or one per axle).
fn rattle_spaces(
    given: Option<&Vec<f64>>,
    loaded: &Loaded,
    n_axles: usize,
) -> Result<Option<Vec<f64>>> {
    let src = &loaded.source;
    let (what, v) = match (given, &loaded.config.simulate.rattle_space) {
        (Some(v), _) => ("--rattle-space".to_string(), v.clone()),
        (None, Some(v)) => (format!("{src}: `simulate.rattle_space`"), v.clone()),
        (None, None) => return Ok(None),
    };
    if v.len() != 1 && v.len() != n_axles {
        bail!(
            "{what}: {} values; give one (every axle) or one per axle ({n_axles})",
            v.len()
        );
    }
    if let Some((i, x)) = v
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x > 0.0))
    {
        bail!("{what}[{i}] = {x}: a rattle space must be finite and > 0 m");
    }
    Ok(Some(if v.len() == 1 { vec![v[0]; n_axles] } else { v }))
}

/// The caller's choices for a profile run (`None`: the config's, or the default).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProfileOptions {
    /// Sample time, s (default `simulate.dt`).
    pub dt: Option<f64>,
    /// Duration after the warm-up, s (default: as much as the profile holds).
    pub duration: Option<f64>,
    /// Warm-up, s (default: a transient decays by 1e4).
    pub warmup: Option<f64>,
    /// Rattle space per axle, m (one value or one per axle; default
    /// `simulate.rattle_space`).
    pub rattle_space: Option<Vec<f64>>,
}

/// A comfort point's metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Comfort {
    /// Comfort output name.
    pub name: String,
    /// RMS, m/s².
    pub rms: f64,
    /// Vibration dose value, m/s^1.75.
    pub vdv: f64,
    /// Crest factor (peak / RMS), `None` for a zero signal.
    pub crest: Option<f64>,
    /// Peak, m/s².
    pub peak: f64,
}

/// A suspension channel's travel against its rattle space.
#[derive(Debug, Clone, PartialEq)]
pub struct Travel {
    /// Channel name.
    pub name: String,
    /// Axle index.
    pub axle: usize,
    /// Largest |travel|, m.
    pub max: f64,
    /// The axle's rattle space, m.
    pub rattle: Option<f64>,
}

/// A tyre's lift-off statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Tyre {
    /// Contact name.
    pub name: String,
    /// Static load, N.
    pub static_load: f64,
    /// Fraction of the time the tyre is unloaded completely.
    pub lift_off: f64,
    /// Smallest dynamic load over static load.
    pub min_ratio: f64,
}

/// A finished profile run: every sample after the warm-up and the metrics.
#[derive(Debug, Clone)]
pub struct ProfileRun {
    /// The design's name.
    pub design: String,
    /// Speed, m/s.
    pub speed: f64,
    /// The profile file, for messages.
    pub file: String,
    /// Profile rows.
    pub rows: usize,
    /// The profile (detrended).
    pub profile: Profile,
    /// Sample time, s.
    pub dt: f64,
    /// Warm-up, s.
    pub warmup: f64,
    /// Duration after the warm-up, s.
    pub duration: f64,
    /// Samples after the warm-up.
    pub samples: usize,
    /// Steps of the warm-up.
    pub warmup_steps: usize,
    /// Distance from the frontmost to the rearmost contact, m.
    pub span: f64,
    /// Contact names.
    pub contact_names: Vec<String>,
    /// The physical outputs.
    pub outputs: Vec<PhysicalOutput>,
    /// `output[i][k]`: output `i` at sample `k` after the warm-up.
    pub output: Vec<Vec<f64>>,
    /// `road[j][k]`: the road under contact `j`.
    pub road: Vec<Vec<f64>>,
    /// Per output: sample RMS, H2 RMS of the configured road, relative standard error,
    /// `τ_eff`.
    pub rms: Vec<(f64, f64, f64, f64)>,
    /// Per comfort point.
    pub comfort: Vec<Comfort>,
    /// Per suspension channel.
    pub travel: Vec<Travel>,
    /// Per tyre.
    pub tyres: Vec<Tyre>,
    /// The rattle spaces per axle, if given.
    pub rattle: Option<Vec<f64>>,
    /// Static load of each contact, N.
    pub static_loads: Vec<f64>,
    /// The configured road model of the H2 prediction.
    pub road_model: shaping_filters::TwoTrackRoad,
}

/// Runs the closed loop of `problem`'s first point under the gain `f` of design `name` over
/// `prof` (read from `path`), as the module docs say.
pub fn run(
    loaded: &Loaded,
    problem: &crate::Study,
    name: &str,
    f: &DMatrix<f64>,
    (prof, path): (Profile, &Path),
    opts: &ProfileOptions,
) -> Result<ProfileRun> {
    let file = path.display().to_string();
    let prof = prof.detrended();
    let sec = &loaded.config.simulate;
    let dt = opts.dt.unwrap_or(sec.dt);
    if !(dt.is_finite() && dt > 0.0) {
        bail!("{}: `simulate.dt` must be > 0, got {dt}", loaded.source);
    }
    let point = &problem.points[0];
    let plant = &point.plant;
    let speed = point.speed();
    check_step_keeps_rows(loaded, &prof, &file, speed, dt)?;
    let v = &plant.vehicle;
    let prediction =
        report(plant, f).map_err(|e| invalid!("design `{name}` at {speed} m/s: {e}"))?;
    let ri = road_input_plant(plant)?;
    let lp = ri.close(f)?;
    let n = ri.n_states();
    let nc = ri.n_contacts();
    let np = ri.physical.len();
    let rattle = rattle_spaces(opts.rattle_space.as_ref(), loaded, v.n_axles())?;
    let warmup = warmup_of(&lp, name, opts)?;

    // Geometry and the length check.
    let x_max = v
        .contacts
        .iter()
        .map(|c| c.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let x_min = v.contacts.iter().map(|c| c.x).fold(f64::INFINITY, f64::min);
    let span = x_max - x_min;
    let rows = prof.len();
    let (k_w, k_total) = run_steps(&prof, (path, &file), opts, speed, dt, warmup, span)?;
    let samples = k_total - k_w + 1;
    let duration = (k_total - k_w) as f64 * dt;

    // Road under each contact at step k.
    let track_of: Vec<usize> = v
        .contacts
        .iter()
        .map(|c| match c.track {
            Track::Right if prof.tracks.len() > 1 => 1,
            _ => 0,
        })
        .collect();
    let lag: Vec<f64> = v.contacts.iter().map(|c| x_max - c.x).collect();
    let road_at = |k: usize, j: usize| {
        let s = span + speed * k as f64 * dt - lag[j];
        let u = (s / prof.dx).max(0.0);
        let i = (u.floor() as usize).min(rows - 2);
        let fr = (u - i as f64).min(1.0);
        let h = &prof.tracks[track_of[j]];
        h[i] + fr * (h[i + 1] - h[i])
    };
    let (out, road) = step_closed_loop(&lp, (n, nc, np), dt, (k_w, k_total), &road_at)?;
    if out.iter().flatten().any(|y| !y.is_finite()) {
        bail!("design `{name}`: the simulated outputs are not finite");
    }

    // Metrics.
    let mut rms_rows = Vec::new();
    for i in 0..np {
        let (ms, rel, tau) = batch_stats(&out[i], duration);
        rms_rows.push((ms.sqrt(), prediction.outputs[i].rms, rel, tau));
    }
    let (comfort, travel, tyres) = metrics(&ri.physical, v, &out, dt, rattle.as_ref())?;

    let static_loads: Vec<f64> = v.contacts.iter().map(|c| c.static_load).collect();
    Ok(ProfileRun {
        design: name.to_string(),
        speed,
        file,
        rows,
        profile: prof,
        dt,
        warmup,
        duration,
        samples,
        warmup_steps: k_w,
        span,
        contact_names: ri.contact_names.clone(),
        outputs: ri.physical.clone(),
        output: out,
        road,
        rms: rms_rows,
        comfort,
        travel,
        tyres,
        rattle,
        static_loads,
        road_model: plant.spec.road.model,
    })
}

/// Refuses a step `dt` that covers more road at `speed` than the profile's spacing.
fn check_step_keeps_rows(
    loaded: &Loaded,
    prof: &Profile,
    file: &str,
    speed: f64,
    dt: f64,
) -> Result<()> {
    // A step covering more road than the profile's spacing skips rows: their content would be
    // lost (aliased) in the grid's interpolant.
    if speed * dt > prof.dx * (1.0 + 1e-9) {
        bail!(
            "{}: dt = {dt} s (`--dt` or `simulate.dt`) covers {} m of road at {speed} m/s, \
             more than the profile's spacing dx = {} m of {file}: the run would skip profile \
             rows; use dt <= dx / V = {} s",
            loaded.source,
            vehicle_models::format_sig(speed * dt, 6),
            vehicle_models::format_sig(prof.dx, 6),
            vehicle_models::format_sig(prof.dx / speed, 6)
        );
    }
    Ok(())
}

/// The warm-up, s: the caller's, or the time a transient of the slowest closed-loop mode
/// takes to decay by [`WARMUP_DECAY`].
fn warmup_of(lp: &RoadLoop, name: &str, opts: &ProfileOptions) -> Result<f64> {
    // Warm-up from the slowest closed-loop mode.
    let alpha =
        lp.a.complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
    if alpha.is_nan() || alpha >= 0.0 {
        bail!("design `{name}`: the closed loop without the road filters is not stable (abscissa {alpha:e} 1/s)");
    }
    Ok(match opts.warmup {
        Some(w) if w.is_finite() && w >= 0.0 => w,
        Some(w) => bail!("--warmup must be finite and >= 0 s, got {w}"),
        None => WARMUP_DECAY.ln() / -alpha,
    })
}

/// The steps of the warm-up and of the whole run `(k_w, k_total)`, checked against the length
/// of the profile (contact span `span`, m) and [`MAX_STEPS`].
fn run_steps(
    prof: &Profile,
    (path, file): (&Path, &str),
    opts: &ProfileOptions,
    speed: f64,
    dt: f64,
    warmup: f64,
    span: f64,
) -> Result<(usize, usize)> {
    let rows = prof.len();
    let have = (rows - 1) as f64 * prof.dx;
    let available = (have - span) / speed; // seconds of travel with every contact on the road
    let k_w = (warmup / dt).round() as usize;
    let needed = |t: f64| span + speed * t;
    let too_short = |t: f64| {
        invalid!(
            "{file}: profile too short for the run: {:.1} m of road needed (contact span {span:.3} m + (warm-up {warmup:.2} s + duration {:.2} s) x {speed} m/s), the profile covers {have:.1} m ({rows} rows, the last at line {})",
            needed(t),
            t - warmup,
            last_data_line(path).map_or_else(|| "?".into(), |l| l.to_string())
        )
    };
    let k_total = match opts.duration {
        Some(d) => {
            if !(d.is_finite() && d > 0.0) {
                bail!("--duration must be > 0 s, got {d}");
            }
            let k = k_w + (d / dt).round() as usize;
            if k as f64 * dt > available * (1.0 + 1e-12) {
                return Err(too_short(k as f64 * dt));
            }
            k
        }
        None => {
            let k = (available / dt).floor() as usize;
            if k < k_w + BATCHES * 2 {
                return Err(too_short((k_w + BATCHES * 2) as f64 * dt));
            }
            k
        }
    };
    if k_total > MAX_STEPS {
        bail!("{k_total} steps (warm-up + duration over dt) is too many (at most {MAX_STEPS}); use a larger dt");
    }
    if k_total < k_w + BATCHES * 2 {
        return Err(too_short((k_w + BATCHES * 2) as f64 * dt));
    }
    Ok((k_w, k_total))
}

/// `(output[i][k], road[j][k])`: every output and the road under each contact per sample.
type Histories = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// Every output and the road under each contact after the warm-up: the closed loop `lp`
/// (`n` states, `nc` contacts, `np` outputs) stepped by the first-order hold from the static
/// equilibrium on the first road samples, over steps `0..=k_total` (kept from `k_w`).
fn step_closed_loop(
    lp: &RoadLoop,
    (n, nc, np): (usize, usize, usize),
    dt: f64,
    (k_w, k_total): (usize, usize),
    road_at: &dyn Fn(usize, usize) -> f64,
) -> Result<Histories> {
    let samples = k_total - k_w + 1;
    // Discretization and the start.
    let (phi, g0, g1) = first_order_hold(&lp.a, &lp.b, dt)?;
    let bq = lp.b.columns(0, nc).into_owned();
    let u0 = DVector::from_fn(nc, |j, _| road_at(0, j));
    let x0 =
        lp.a.clone()
            .lu()
            .solve(&(-(&bq * &u0)))
            .unwrap_or_else(|| DVector::zeros(n));
    let mut x: Vec<f64> = x0.iter().copied().collect();
    let mut xn = vec![0.0; n];
    let mut u = vec![0.0; 2 * nc];
    let mut un = vec![0.0; 2 * nc];
    let fill = |k: usize, u: &mut [f64]| {
        for j in 0..nc {
            let q = road_at(k, j);
            let q1 = road_at(k + 1, j);
            u[j] = q;
            u[nc + j] = (q1 - q) / dt;
        }
    };
    fill(0, &mut u);
    let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(samples); np];
    let mut road: Vec<Vec<f64>> = vec![Vec::with_capacity(samples); nc];
    for k in 0..=k_total {
        if k >= k_w {
            for (i, o) in out.iter_mut().enumerate() {
                let mut s = 0.0;
                for jj in 0..n {
                    s += lp.c[(i, jj)] * x[jj];
                }
                for jj in 0..2 * nc {
                    s += lp.d[(i, jj)] * u[jj];
                }
                o.push(s);
            }
            for (j, r) in road.iter_mut().enumerate() {
                r.push(u[j]);
            }
        }
        if k == k_total {
            break;
        }
        fill(k + 1, &mut un);
        for i in 0..n {
            let mut s = 0.0;
            for jj in 0..n {
                s += phi[(i, jj)] * x[jj];
            }
            for jj in 0..2 * nc {
                s += g0[(i, jj)] * u[jj];
            }
            // q0 is piecewise linear (first-order hold), q̇0 constant on the step.
            for jj in 0..nc {
                s += g1[(i, jj)] * (un[jj] - u[jj]);
            }
            xn[i] = s;
        }
        std::mem::swap(&mut x, &mut xn);
        std::mem::swap(&mut u, &mut un);
    }
    Ok((out, road))
}

/// The metrics of a run: per comfort point, per suspension channel, per tyre.
type Metrics = (Vec<Comfort>, Vec<Travel>, Vec<Tyre>);

/// The comfort (RMS, VDV, crest factor, peak), travel and tyre lift-off metrics of the
/// outputs `out` (sampled at `dt`) of the physical outputs `physical` of vehicle `v`.
fn metrics(
    physical: &[PhysicalOutput],
    v: &LinearVehicle,
    out: &[Vec<f64>],
    dt: f64,
    rattle: Option<&Vec<f64>>,
) -> Result<Metrics> {
    let (mut comfort, mut travel, mut tyres) = (Vec::new(), Vec::new(), Vec::new());
    for (i, o) in physical.iter().enumerate() {
        let y = &out[i];
        match o.kind {
            OutputKind::ComfortAcceleration(_) => comfort.push(Comfort {
                name: o.name.clone(),
                rms: dose::rms(y)?,
                vdv: dose::vibration_dose_value(y, dt)?,
                crest: dose::crest_factor(y)?,
                peak: dose::peak(y)?,
            }),
            OutputKind::Deflection(c) => {
                let axle = v.channels[c].axle;
                travel.push(Travel {
                    name: v.channels[c].name.clone(),
                    axle,
                    max: dose::peak(y)?,
                    rattle: rattle.map(|r| r[axle]),
                })
            }
            OutputKind::TyreForce(j) => {
                let st = v.contacts[j].static_load;
                let unload: Vec<f64> = y.iter().map(|f| -f).collect();
                tyres.push(Tyre {
                    name: v.contacts[j].name.clone(),
                    static_load: st,
                    lift_off: dose::exceedance_fraction(&unload, st)?,
                    min_ratio: y.iter().fold(f64::INFINITY, |m, f| m.min(*f)) / st,
                })
            }
            _ => {}
        }
    }
    Ok((comfort, travel, tyres))
}

/// The JSON document of a profile run (`suspension simulate --profile --json`).
pub fn document(r: &ProfileRun) -> Value {
    let (name, speed, file, rows, prof, dt, warmup, duration, samples) = (
        &r.design, r.speed, &r.file, r.rows, &r.profile, r.dt, r.warmup, r.duration, r.samples,
    );
    let (ri, rms_rows, comfort, travel, tyres) =
        (&r.outputs, &r.rms, &r.comfort, &r.travel, &r.tyres);
    let model = r.road_model;
    json!({
        "design": name,
        "speed": speed,
        "profile": {
            "file": file,
            "rows": rows,
            "dx": prof.dx,
            "tracks": prof.tracks.len(),
            "same_elevation_both_sides": prof.tracks.len() == 1,
        },
        "dt": dt,
        "warmup": warmup,
        "duration": duration,
        "samples": samples,
        "discretization": "first-order hold: exact for the piecewise-linear road through the samples",
        "prediction_road_model": if model.is_independent() { "independent" } else { "correlated" },
        "outputs": ri.iter().zip(rms_rows.iter()).map(|(o, &(rms, h2, rel, tau))| json!({
            "name": o.name, "unit": o.unit, "rms": num_or_null(rms), "h2_rms": num_or_null(h2),
            "ratio": num_or_null(rms / h2), "rel_stderr": num_or_null(rel), "tau_eff": num_or_null(tau),
        })).collect::<Vec<Value>>(),
        "comfort": comfort.iter().map(|c| json!({
            "name": c.name, "rms": num_or_null(c.rms), "vdv": num_or_null(c.vdv),
            "crest_factor": c.crest.map_or(Value::Null, num_or_null), "peak": num_or_null(c.peak),
        })).collect::<Vec<Value>>(),
        "travel": travel.iter().map(|t| json!({
            "name": t.name, "axle": t.axle, "max_abs": num_or_null(t.max),
            "rattle_space": t.rattle.map_or(Value::Null, num_or_null),
            "margin": t.rattle.map_or(Value::Null, |r| num_or_null(r - t.max)),
        })).collect::<Vec<Value>>(),
        "tyres": tyres.iter().map(|t| json!({
            "name": t.name, "static_load": num_or_null(t.static_load),
            "lift_off_fraction": num_or_null(t.lift_off),
            "min_dynamic_over_static": num_or_null(t.min_ratio),
        })).collect::<Vec<Value>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_hold_is_exact_for_a_ramp() {
        // ẋ = −a x + b u, u(t) = t, x(0) = 0: x(t) = (b/a)(t − (1 − e^{−at})/a).
        let (a, b, dt) = (3.0, 2.0, 0.1);
        let (phi, g0, g1) = first_order_hold(
            &DMatrix::from_element(1, 1, -a),
            &DMatrix::from_element(1, 1, b),
            dt,
        )
        .unwrap();
        let mut x = 0.0;
        for k in 0..50 {
            let (uk, uk1) = (k as f64 * dt, (k + 1) as f64 * dt);
            x = phi[(0, 0)] * x + g0[(0, 0)] * uk + g1[(0, 0)] * (uk1 - uk);
        }
        let t = 50.0 * dt;
        let exact = b / a * (t - (1.0 - (-a * t).exp()) / a);
        assert!((x - exact).abs() < 1e-12 * exact.abs(), "{x} vs {exact}");
        // A zero-order hold (Γ1 dropped) is off by O(dt): the test would see it.
        assert!(g1[(0, 0)].abs() > 1e-3);
    }

    #[test]
    fn batch_stats_of_a_constant_signal_have_no_error() {
        let (ms, rel, tau) = batch_stats(&[2.0; 400], 4.0);
        assert_eq!((ms, rel, tau), (4.0, 0.0, 0.0));
    }
}
