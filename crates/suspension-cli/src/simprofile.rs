//! `suspension simulate --profile ROAD.csv`: the closed loop driven by a measured (or
//! synthetic) road profile at the design speed, and the time-domain comfort and safety
//! metrics of the run.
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
//! abscissa: a transient decays by 10⁴) are simulated and discarded (`--warmup` overrides).
//! The metrics use the samples after it; `--duration` (default: as much as the profile holds)
//! must fit in the profile, else the error names the file, its last row and the length needed.
//!
//! # Metrics (shaping_filters::dose)
//! RMS of every physical output beside the H2 prediction of the configured road (with the
//! batch-means error of `simulate`); per comfort point the ISO 2631-1 vibration dose value
//! `VDV = (∫ a_w⁴ dt)^{1/4}` (m/s^1.75) and crest factor (peak / RMS); per suspension channel
//! the largest `|travel|` against the axle's rattle space (`--rattle-space` or
//! `simulate.rattle_space`, margin = rattle space − max |travel|); per tyre the fraction of
//! the time its dynamic load unloads it completely (`−F_dyn > F_static`, lift-off).

use crate::config::Loaded;
use crate::output::{register_input, write_atomic, Csv};
use crate::plot::{Figure, LineKind, Panel, Series};
use crate::problem::Problem;
use crate::report::{num_or_null, Align, Table};
use crate::simulate::{sampling_note, Args};
use anyhow::{anyhow, bail, Context, Result};
use lti_core::discrete::expm;
use nalgebra::{DMatrix, DVector};
use serde_json::{json, Value};
use shaping_filters::dose;
use shaping_filters::Profile;
use std::fmt::Write as _;
use std::path::Path;
use vehicle_models::{report, road_input_plant, OutputKind, Track};

use crate::simulate::{BATCHES, MAX_ROWS, PLOT_POINTS, PLOT_SECONDS};
/// Most time steps of a profile run (memory: every output is kept for the metrics).
const MAX_STEPS: usize = 20_000_000;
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
fn rattle_spaces(args: &Args, loaded: &Loaded, n_axles: usize) -> Result<Option<Vec<f64>>> {
    let src = &loaded.source;
    let (what, v) = match (&args.rattle_space, &loaded.config.simulate.rattle_space) {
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

/// Runs `suspension simulate --profile FILE` for design `name` with gain `f`.
pub fn run(
    args: &Args,
    loaded: &Loaded,
    problem: &Problem,
    name: &str,
    f: &DMatrix<f64>,
) -> Result<()> {
    let path = args
        .profile
        .as_deref()
        .ok_or_else(|| anyhow!("no --profile"))?;
    register_input(path);
    let file = path.display().to_string();
    let prof = Profile::read_csv(path)?;
    crate::roadcmd::print_profile_warnings(&prof);
    let prof = prof.detrended();
    let sec = &loaded.config.simulate;
    let dt = args.dt.unwrap_or(sec.dt);
    if !(dt.is_finite() && dt > 0.0) {
        bail!("{}: `simulate.dt` must be > 0, got {dt}", loaded.source);
    }
    let point = &problem.points[0];
    let plant = &point.plant;
    let speed = point.speed;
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
    let v = &plant.vehicle;
    let prediction =
        report(plant, f).map_err(|e| anyhow!("design `{name}` at {speed} m/s: {e}"))?;
    let ri = road_input_plant(plant)?;
    let lp = ri.close(f)?;
    let n = ri.n_states();
    let nc = ri.n_contacts();
    let np = ri.physical.len();
    let rattle = rattle_spaces(args, loaded, v.n_axles())?;

    // Warm-up from the slowest closed-loop mode.
    let alpha =
        lp.a.complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
    if alpha.is_nan() || alpha >= 0.0 {
        bail!("design `{name}`: the closed loop without the road filters is not stable (abscissa {alpha:e} 1/s)");
    }
    let warmup = match args.warmup {
        Some(w) if w.is_finite() && w >= 0.0 => w,
        Some(w) => bail!("--warmup must be finite and >= 0 s, got {w}"),
        None => WARMUP_DECAY.ln() / -alpha,
    };

    // Geometry and the length check.
    let x_max = v
        .contacts
        .iter()
        .map(|c| c.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let x_min = v.contacts.iter().map(|c| c.x).fold(f64::INFINITY, f64::min);
    let span = x_max - x_min;
    let rows = prof.len();
    let have = (rows - 1) as f64 * prof.dx;
    let available = (have - span) / speed; // seconds of travel with every contact on the road
    let k_w = (warmup / dt).round() as usize;
    let needed = |t: f64| span + speed * t;
    let too_short = |t: f64| {
        anyhow!(
            "{file}: profile too short for the run: {:.1} m of road needed (contact span {span:.3} m + (warm-up {warmup:.2} s + duration {:.2} s) x {speed} m/s), the profile covers {have:.1} m ({rows} rows, the last at line {})",
            needed(t),
            t - warmup,
            last_data_line(path).map_or_else(|| "?".into(), |l| l.to_string())
        )
    };
    let k_total = match args.duration {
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
    if out.iter().flatten().any(|y| !y.is_finite()) {
        bail!("design `{name}`: the simulated outputs are not finite");
    }

    // Metrics.
    let mut rms_rows = Vec::new();
    for i in 0..np {
        let (ms, rel, tau) = batch_stats(&out[i], duration);
        rms_rows.push((ms.sqrt(), prediction.outputs[i].rms, rel, tau));
    }
    struct Comfort {
        name: String,
        rms: f64,
        vdv: f64,
        crest: Option<f64>,
        peak: f64,
    }
    struct Travel {
        name: String,
        axle: usize,
        max: f64,
        rattle: Option<f64>,
    }
    struct Tyre {
        name: String,
        static_load: f64,
        lift_off: f64,
        min_ratio: f64,
    }
    let (mut comfort, mut travel, mut tyres) = (Vec::new(), Vec::new(), Vec::new());
    for (i, o) in ri.physical.iter().enumerate() {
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
                    rattle: rattle.as_ref().map(|r| r[axle]),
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

    // Files.
    crate::outdir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let stride = samples.div_ceil(MAX_ROWS).max(1);
    let mut header = vec!["time [s]".to_string(), "distance_front [m]".to_string()];
    header.extend(ri.contact_names.iter().map(|c| format!("road[{c}] [m]")));
    header.extend(
        ri.physical
            .iter()
            .map(|o| format!("{} [{}]", o.name, o.unit)),
    );
    let mut csv = Csv::new(&header)?;
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    let mut written = 0usize;
    for k in (0..samples).step_by(stride) {
        let t = k as f64 * dt;
        let s = prof.x0 + span + speed * (k + k_w) as f64 * dt;
        fields.clear();
        fields.push(format!("{t:.6}"));
        fields.push(format!("{s:.4}"));
        fields.extend(road.iter().map(|r| format!("{:.6e}", r[k])));
        fields.extend(out.iter().map(|o| format!("{:.6e}", o[k])));
        csv.row(&fields)?;
        written += 1;
    }
    write_atomic(&args.out.join("simulate.csv"), &csv.into_bytes()?)?;
    let plot_n = ((PLOT_SECONDS.min(duration) / dt).round() as usize + 1).min(samples);
    let pstride = plot_n.div_ceil(PLOT_POINTS).max(1);
    let series = |label: String, vals: &dyn Fn(usize) -> f64, kind| Series {
        label,
        points: (0..plot_n)
            .step_by(pstride)
            .map(|k| (k as f64 * dt, vals(k)))
            .collect(),
        kind,
    };
    let panel = |title: String, y_label: &str, series: Vec<Series>| Panel {
        title,
        x_label: "time [s]".into(),
        y_label: y_label.into(),
        log_x: false,
        log_y: false,
        series,
    };
    let pick = |want: fn(&OutputKind) -> bool| -> Vec<usize> {
        (0..np).filter(|&i| want(&ri.physical[i].kind)).collect()
    };
    let mut panels = vec![panel(
        format!("Road under each contact ({speed} m/s, {file})"),
        "road displacement [m]",
        (0..nc)
            .map(|j| {
                series(
                    format!("road[{}]", ri.contact_names[j]),
                    &|k| road[j][k],
                    LineKind::Solid,
                )
            })
            .collect(),
    )];
    let acc = pick(|k| matches!(k, OutputKind::ComfortAcceleration(_)));
    panels.push(panel(
        format!("Comfort-weighted seat acceleration (design {name})"),
        "acceleration [m/s^2]",
        acc.iter()
            .map(|&i| series(ri.physical[i].name.clone(), &|k| out[i][k], LineKind::Solid))
            .collect(),
    ));
    let defl = pick(|k| matches!(k, OutputKind::Deflection(_)));
    let mut travel_series: Vec<Series> = defl
        .iter()
        .map(|&i| series(ri.physical[i].name.clone(), &|k| out[i][k], LineKind::Solid))
        .collect();
    if let Some(r) = &rattle {
        let mut seen: Vec<f64> = Vec::new();
        for &x in r {
            if !seen.contains(&x) {
                seen.push(x);
                travel_series.push(series(
                    format!("+rattle space {x} m"),
                    &|_| x,
                    LineKind::Dashed,
                ));
                travel_series.push(series(
                    format!("-rattle space {x} m"),
                    &|_| -x,
                    LineKind::Dashed,
                ));
            }
        }
    }
    panels.push(panel(
        format!("Suspension travel (design {name})"),
        "deflection [m]",
        travel_series,
    ));
    let tyre_idx = pick(|k| matches!(k, OutputKind::TyreForce(_)));
    let mut tyre_series: Vec<Series> = tyre_idx
        .iter()
        .map(|&i| {
            let st = match ri.physical[i].kind {
                OutputKind::TyreForce(j) => v.contacts[j].static_load,
                _ => 1.0,
            };
            series(
                format!("{} / static load", ri.physical[i].name),
                &|k| out[i][k] / st,
                LineKind::Solid,
            )
        })
        .collect();
    tyre_series.push(series("lift-off (-1)".into(), &|_| -1.0, LineKind::Dashed));
    panels.push(panel(
        "Dynamic tyre load over static load".into(),
        "F_dyn / F_static [-]",
        tyre_series,
    ));
    let fig = Figure { cols: 1, panels };
    fig.write_svg(&args.out.join("simulate.svg"))?;
    fig.write_png(&args.out.join("simulate.png"))?;

    // JSON.
    let model = plant.spec.road.model;
    let doc = json!({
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
        "outputs": ri.physical.iter().zip(&rms_rows).map(|(o, &(rms, h2, rel, tau))| json!({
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
    });
    let to_stdout = args.json.as_deref() == Some(Path::new("-"));
    if let Some(j) = &args.json {
        write_atomic(j, (serde_json::to_string_pretty(&doc)? + "\n").as_bytes())?;
    }
    if to_stdout {
        return Ok(());
    }

    // Tables.
    let mut text = String::new();
    let _ = writeln!(
        text,
        "Simulation of design `{name}` on {file} at V = {speed} m/s: T = {duration:.3} s after a {:.3} s warm-up, dt = {dt} s, {samples} samples; {} track{}{}; first-order hold",
        warmup,
        prof.tracks.len(),
        if prof.tracks.len() == 1 { "" } else { "s" },
        if prof.tracks.len() == 1 { " (both sides the same)" } else { "" },
    );
    let _ = writeln!(
        text,
        "H2 RMS: the configured road ({} tracks)",
        if model.is_independent() {
            "independent"
        } else {
            "correlated"
        }
    );
    let mut t = Table::new(&[
        ("output", Align::Left, 28),
        ("unit", Align::Right, 6),
        ("sample RMS", Align::Right, 13),
        ("H2 RMS", Align::Right, 13),
        ("ratio", Align::Right, 8),
        ("rel. s.e.", Align::Right, 10),
        ("tau_eff s", Align::Right, 9),
    ]);
    for (o, &(rms, h2, rel, tau)) in ri.physical.iter().zip(&rms_rows) {
        t.row(vec![
            o.name.clone(),
            o.unit.to_string(),
            format!("{rms:.5e}"),
            format!("{h2:.5e}"),
            format!("{:.4}", rms / h2),
            format!("{:.2}%", 100.0 * rel),
            format!("{tau:.3}"),
        ]);
    }
    text.push_str(&t.render());
    let mut t = Table::new(&[
        ("comfort point", Align::Left, 28),
        ("RMS m/s^2", Align::Right, 11),
        ("VDV m/s^1.75", Align::Right, 13),
        ("crest", Align::Right, 7),
        ("peak m/s^2", Align::Right, 11),
    ]);
    for c in &comfort {
        t.row(vec![
            c.name.clone(),
            format!("{:.4}", c.rms),
            format!("{:.4}", c.vdv),
            c.crest.map_or_else(|| "-".into(), |x| format!("{x:.2}")),
            format!("{:.4}", c.peak),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
    let mut t = Table::new(&[
        ("suspension", Align::Left, 12),
        ("axle", Align::Right, 5),
        ("max |travel| m", Align::Right, 15),
        ("rattle space m", Align::Right, 15),
        ("margin m", Align::Right, 10),
    ]);
    for tr in &travel {
        t.row(vec![
            tr.name.clone(),
            tr.axle.to_string(),
            format!("{:.5}", tr.max),
            tr.rattle.map_or_else(|| "-".into(), |r| format!("{r}")),
            tr.rattle
                .map_or_else(|| "-".into(), |r| format!("{:.5}", r - tr.max)),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
    let mut t = Table::new(&[
        ("tyre", Align::Left, 12),
        ("static load N", Align::Right, 14),
        ("lift-off", Align::Right, 9),
        ("min F_dyn/F_static", Align::Right, 19),
    ]);
    for ty in &tyres {
        t.row(vec![
            ty.name.clone(),
            format!("{:.1}", ty.static_load),
            format!("{:.3}%", 100.0 * ty.lift_off),
            format!("{:.4}", ty.min_ratio),
        ]);
    }
    text.push('\n');
    text.push_str(&t.render());
    crate::output::print(&text)?;
    eprintln!(
        "simulate: {written} rows ({}) written to {}",
        sampling_note(stride, samples),
        args.out.display()
    );
    Ok(())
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
