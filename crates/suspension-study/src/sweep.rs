//! Speed sweeps: Figures 4-7 of the paper (section 4.1), the optimal design, the nominal
//! design and a design fixed at one speed's optimum, across vehicle speeds.
//!
//! For each speed `V` the plant is rebuilt at `V` (road filter eq. 12 and wheelbase delay
//! change with `V`; the roughness stays the config's), the structure is optimized warm-started
//! from the previous speed's optimum (falling back to the config's start when the warm start
//! does not stabilize the loop), and the nominal design (the config's start point) and the
//! fixed design (optimum at `fixed_at`, computed first) are evaluated there.
//!
//! Parallelism: the speed list is split into as many contiguous chunks as threads; each chunk
//! runs sequentially with warm starts inside it, its first speed starting from the fixed
//! design. Plants are built per speed and dropped once the speed's row is computed. The
//! result therefore depends on the number of threads only through where the chunks start.
//!
//! Cancellation ([`Study::set_interrupt`]) ends the optimizations in progress and starts no
//! further speed; an error after some speeds keeps the finished ones: both come back as a
//! [`Sweep`] with its finished rows ([`Sweep::complete`] says whether every speed is there).

use crate::config::{self, short, Loaded};
use crate::document::num_or_null;
use crate::error::{Context, Result, StudyError};
use crate::observer::{Labelled, Notice, Observer};
use crate::study::{ConstraintReport, Design, Study};
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use std::sync::Mutex;
use std::time::Instant;

/// What to sweep: the speeds, the fixed design's speed and the threads.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
    /// Speed whose optimum is the fixed design, m/s.
    pub fixed_at: f64,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

impl SweepSpec {
    /// The config's `[sweep]` with overrides (`speeds` as `start:stop:step` or a list).
    pub fn from_config(
        loaded: &Loaded,
        speeds: Option<&str>,
        fixed_at: Option<f64>,
        threads: Option<usize>,
    ) -> Result<SweepSpec> {
        let src = &loaded.source;
        let speeds = config::parse_speeds(speeds.unwrap_or(&loaded.config.sweep.speeds))
            .with_context(|| src.to_string())?;
        let fixed_at = fixed_at.unwrap_or(loaded.config.sweep.fixed_at);
        if !(fixed_at.is_finite() && fixed_at > 0.0) {
            bail!("{src}: `sweep.fixed_at` must be a speed > 0 m/s, got {fixed_at}");
        }
        if threads == Some(0) {
            bail!("--threads 0: need at least one worker thread");
        }
        Ok(SweepSpec {
            speeds,
            fixed_at,
            threads,
        })
    }
}

/// One design's numbers at one speed.
#[derive(Debug, Clone)]
pub struct Perf {
    /// Report row values (same order as [`Meta::keys`]; `h2_norm` first; `+∞` where the
    /// closed loop is not stable).
    pub rows: Vec<f64>,
    /// Why the H2 norm is not finite (`None` when it is).
    pub reason: Option<String>,
}

impl Perf {
    /// The numbers of a design evaluated on a study with the rows of `meta`.
    pub fn of(d: &Design, meta: &Meta) -> Perf {
        let rows = meta
            .sources
            .iter()
            .map(|(k, key)| match k {
                // The study's objective: √(Σ w_k J_k).
                None => d.cost.sqrt(),
                Some(k) => d.reports[*k].row(key).unwrap_or(f64::NAN),
            })
            .collect();
        let reason = d
            .stability
            .iter()
            .zip(&d.reports)
            .enumerate()
            .find_map(|(k, (st, r))| {
                let why = crate::document::h2_reason(st, r.h2_norm)?;
                Some(match meta.points.len() {
                    1 => why,
                    _ => format!("{}: {why}", meta.points[k]),
                })
            });
        Perf { rows, reason }
    }
}

/// The labels of a study's operating points (their names, else `point<k>`).
pub fn point_labels(p: &Study) -> Vec<String> {
    p.points
        .iter()
        .enumerate()
        .map(|(k, pt)| pt.name.clone().unwrap_or_else(|| format!("point{k}")))
        .collect()
}

/// One speed's results.
#[derive(Debug, Clone)]
pub struct Row {
    /// Speed, m/s.
    pub speed: f64,
    /// The optimal design's physical parameters.
    pub optimal_values: Vec<f64>,
    /// Optimizer iterations.
    pub iterations: usize,
    /// Optimizer cost evaluations.
    pub evaluations: usize,
    /// The termination's name.
    pub termination: String,
    /// The optimizer met its gradient tolerance (`Termination::is_converged`; the outer
    /// loop's verdict under `[[constraints]]`).
    pub converged: bool,
    /// The `[[constraints]]` at the optimal design (every point), empty without them.
    pub constraints: Vec<ConstraintReport>,
    /// The optimal design's numbers.
    pub optimal: Perf,
    /// The nominal design's (the config's start).
    pub nominal: Perf,
    /// The fixed design's.
    pub fixed: Perf,
    /// The optimal design itself.
    pub design: Design,
}

/// Names and units shared by all rows.
#[derive(Debug, Clone)]
pub struct Meta {
    /// Parameter names.
    pub names: Vec<String>,
    /// Parameter units.
    pub units: Vec<String>,
    /// Operating point labels ([`point_labels`]).
    pub points: Vec<String>,
    /// Row keys: a point's report keys as they are for one point; for a study of several
    /// points `h2_norm` (of the objective, `√(Σ w_k J_k)`) and then `key@point` per point.
    pub keys: Vec<String>,
    /// Where each key's value comes from: `None` for the objective, else (point, report key).
    pub sources: Vec<(Option<usize>, String)>,
    /// Row labels.
    pub labels: Vec<String>,
    /// Row units.
    pub row_units: Vec<String>,
}

/// The three designs of a sweep.
pub const DESIGNS: [&str; 3] = ["optimal", "nominal", "fixed"];

fn perf(problem: &Study, name: &str, theta: &[f64], meta: &Meta) -> Result<Perf> {
    let d = problem.evaluate(name, theta)?;
    Ok(Perf::of(&d, meta))
}

impl Meta {
    /// The names of a study's rows from a design evaluated on it (see [`Meta::keys`]).
    pub fn new(problem: &Study, d: &Design) -> Meta {
        let points = point_labels(problem);
        let (mut keys, mut sources, mut labels, mut row_units) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        if d.reports.len() == 1 {
            for r in &d.reports[0].rows {
                keys.push(r.key.clone());
                sources.push((Some(0), r.key.clone()));
                labels.push(r.label.clone());
                row_units.push(r.unit.to_string());
            }
        } else {
            keys.push("h2_norm".to_string());
            sources.push((None, "h2_norm".to_string()));
            labels.push("H2 norm of the study, sqrt(sum_k w_k J_k)".to_string());
            row_units.push("-".to_string());
            for (k, rep) in d.reports.iter().enumerate() {
                for r in &rep.rows {
                    keys.push(format!("{}@{}", r.key, points[k]));
                    sources.push((Some(k), r.key.clone()));
                    labels.push(format!("{} ({})", r.label, points[k]));
                    row_units.push(r.unit.to_string());
                }
            }
        }
        Meta {
            names: problem.names.clone(),
            units: problem.units.clone(),
            points,
            keys,
            sources,
            labels,
            row_units,
        }
    }
}

/// A finished (or cut short) sweep.
#[derive(Debug)]
pub struct Sweep {
    /// Row names and units.
    pub meta: Meta,
    /// The finished speeds, by increasing speed.
    pub rows: Vec<Row>,
    /// The speeds asked for.
    pub speeds: Vec<f64>,
    /// The fixed design's speed, m/s.
    pub fixed_at: f64,
    /// The fixed design (the optimum at `fixed_at` from the config's start).
    pub fixed: Design,
    /// The study swept (its first point's speed is the config's).
    pub template: Study,
    /// Worker threads used.
    pub threads: usize,
    /// Wall time, s.
    pub elapsed: f64,
    /// The error that ended the sweep after some speeds (their rows are kept).
    pub error: Option<StudyError>,
    /// Whether the caller's cancellation ended it.
    pub interrupted: bool,
}

impl Sweep {
    /// Every speed finished, no error, not interrupted.
    pub fn complete(&self) -> bool {
        self.error.is_none() && !self.interrupted && self.rows.len() == self.speeds.len()
    }
}

/// The study to sweep over speed (module docs): a multi-point study is swept as a whole when
/// its points share one speed (load cases: every point at each speed, with its vehicle,
/// roughness, weight and the `[[constraints]]`). Points that differ in speed only (no load
/// case, one roughness) are a design for several speeds: each swept speed is optimized alone.
/// Points differing in speed and in anything else cannot be swept over speed.
pub fn template(mut study: Study, observer: &mut dyn Observer) -> Result<Study> {
    let src = study.source.clone();
    let p0 = &study.points[0];
    let same_speed = study.points.iter().all(|p| p.speed() == p0.speed());
    let speed_only = study
        .points
        .iter()
        .all(|p| p.vehicle.is_none() && p.gr() == p0.gr());
    if !same_speed && speed_only {
        observer.notice(&Notice::note(format!(
            "{src}: the {} operating points of [road.points] differ only in speed: each \
             swept speed is optimized alone (one point, weight 1)",
            study.points.len()
        )));
        study.points.truncate(1);
        study.points[0].weight = 1.0;
        study.points[0].name = None;
    } else if let Some(p) = study.points.iter().find(|p| p.speed() != p0.speed()) {
        bail!(
            "{src}: the operating points of `[[road.points]]` differ in speed ({} and {} m/s) \
             and in load case or roughness: a sweep over speed would put every point at each \
             swept speed and merge them; give the load cases one speed, or sweep each speed's \
             config alone",
            short(p0.speed()),
            short(p.speed())
        );
    }
    if study.points.len() > 1 {
        observer.notice(&Notice::note(format!(
            "{src}: sweeping the whole study at each speed: {} operating points ({}){}",
            study.points.len(),
            point_labels(&study).join(", "),
            if study.constraints.is_empty() {
                String::new()
            } else {
                format!(
                    ", {} constraint(s) held at every point",
                    study.constraints.len()
                )
            }
        )));
    }
    Ok(study)
}

/// An observer shared by the worker threads.
struct Shared<'a, 'b>(&'a Mutex<&'b mut (dyn Observer + Send)>);

impl Observer for Shared<'_, '_> {
    fn stage(&mut self, what: &str) {
        if let Ok(mut o) = self.0.lock() {
            o.stage(what)
        }
    }
    fn iteration(&mut self, what: &str, info: &structured_h2::IterationInfo) {
        if let Ok(mut o) = self.0.lock() {
            o.iteration(what, info)
        }
    }
    fn step(&mut self) {
        if let Ok(mut o) = self.0.lock() {
            o.step()
        }
    }
    fn notice(&mut self, notice: &Notice) {
        if let Ok(mut o) = self.0.lock() {
            o.notice(notice)
        }
    }
}

/// Runs the sweep of `study` (see [`template`], applied here) over `spec` (module docs).
/// `Err` when nothing could be computed (the fixed design failed); an error after some
/// speeds comes back in [`Sweep::error`] with the finished rows.
pub fn run(study: Study, spec: &SweepSpec, observer: &mut (dyn Observer + Send)) -> Result<Sweep> {
    let template = self::template(study, observer)?;
    let src = template.source.clone();
    let speeds = &spec.speeds;
    let fixed_at = spec.fixed_at;
    let at = |speed: f64| -> Result<Study> {
        template
            .at_speed(speed)
            .with_context(|| format!("{src}: at {speed} m/s"))
    };
    let t0 = Instant::now();
    // The fixed design: the optimum at `fixed_at`, from the config's start point.
    let what = format!("fixed design at {fixed_at} m/s");
    observer.stage(&format!("{what}: building the plant, evaluating the start"));
    let pf = at(fixed_at)?;
    let fixed = pf
        .optimize(
            "fixed",
            &template.theta0,
            &mut Labelled {
                inner: observer,
                what: &what,
            },
        )
        .with_context(|| format!("optimizing at the fixed-design speed {fixed_at} m/s"))?;
    let theta_fixed = fixed
        .outcome
        .as_ref()
        .map(|o| o.theta.clone())
        .unwrap_or_else(|| template.theta0.clone());
    let meta = Meta::new(&pf, &fixed);
    drop(pf);

    let threads = spec
        .threads
        .unwrap_or_else(rayon::current_num_threads)
        .clamp(1, speeds.len().max(1));
    let chunk_len = speeds.len().div_ceil(threads).max(1);
    let chunks: Vec<&[f64]> = speeds.chunks(chunk_len).collect();

    let rows: Mutex<Vec<Row>> = Mutex::new(Vec::with_capacity(speeds.len()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| invalid!("starting the worker threads: {e}"))?;
    let shared = Mutex::new(observer);
    let result: Result<()> = pool.install(|| {
        chunks.par_iter().try_for_each(|chunk| -> Result<()> {
            let mut obs = Shared(&shared);
            let mut warm = theta_fixed.clone();
            for &speed in chunk.iter() {
                if template.is_interrupted() {
                    return Ok(());
                }
                let p = at(speed)?;
                let what = format!("at {speed} m/s");
                let mut labelled = Labelled {
                    inner: &mut obs,
                    what: &what,
                };
                let d = if speed == fixed_at {
                    // The optimum at this speed from the config's start is the fixed design
                    // (`suspension optimize` of the config at this speed).
                    fixed.clone()
                } else {
                    // Warm start; fall back to the config's start point if it is not
                    // stabilizing.
                    match p.optimize("optimal", &warm, &mut labelled) {
                        Ok(d) => d,
                        Err(_) => p
                            .optimize("optimal", &template.theta0, &mut labelled)
                            .with_context(|| format!("optimizing at {speed} m/s"))?,
                    }
                };
                let o = d
                    .outcome
                    .as_ref()
                    .ok_or_else(|| invalid!("no optimizer outcome"))?;
                if o.termination == structured_h2::Termination::Interrupted {
                    // Cut short by the caller: not a finished speed.
                    return Ok(());
                }
                warm = o.theta.clone();
                let row = Row {
                    speed,
                    optimal_values: d.values.clone(),
                    iterations: o.iterations,
                    evaluations: o.evaluations,
                    termination: d.termination(),
                    converged: d.converged(),
                    constraints: d.constraints.clone(),
                    optimal: Perf::of(&d, &meta),
                    nominal: perf(&p, "nominal", &template.theta0, &meta)
                        .with_context(|| format!("nominal design at {speed} m/s"))?,
                    fixed: perf(&p, "fixed", &theta_fixed, &meta)
                        .with_context(|| format!("fixed design at {speed} m/s"))?,
                    design: d,
                };
                rows.lock()
                    .map_err(|_| invalid!("a sweep worker panicked"))?
                    .push(row);
                obs.step();
            }
            Ok(())
        })
    });
    let elapsed = t0.elapsed().as_secs_f64();
    let mut rows = rows
        .into_inner()
        .map_err(|_| invalid!("a sweep worker panicked"))?;
    rows.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    let interrupted = template.is_interrupted();
    Ok(Sweep {
        meta,
        rows,
        speeds: speeds.clone(),
        fixed_at,
        fixed,
        template,
        threads,
        elapsed,
        error: result.err(),
        interrupted,
    })
}

/// The JSON document of a sweep (`sweep.json`): per finished speed the optimal design
/// (parameters, iterations, evaluations, termination, constraints) and the three designs'
/// rows; the row keys, units, the nominal and fixed designs, and whether it is complete.
pub fn document(sweep: &Sweep) -> Value {
    let (meta, rows, fixed_at, template) =
        (&sweep.meta, &sweep.rows, sweep.fixed_at, &sweep.template);
    let (fixed_values, threads, elapsed) = (&sweep.fixed.values, sweep.threads, sweep.elapsed);
    let complete = sweep.complete();
    let named = |vals: &[f64]| crate::document::named(&meta.names, vals);
    let keyed = |vals: &[f64]| -> Value {
        let mut m = Map::new();
        for (k, v) in meta.keys.iter().zip(vals) {
            m.insert(k.clone(), num_or_null(*v));
        }
        Value::Object(m)
    };
    // A design's block: `h2_norm` (`null` with `h2_norm_reason` when not finite) and `rows`.
    let perf_json = |p: &Perf| -> Value {
        let mut v = json!({ "h2_norm": num_or_null(p.rows[0]), "rows": keyed(&p.rows) });
        if let Some(w) = &p.reason {
            v["h2_norm_reason"] = json!(w);
        }
        v
    };
    let points: Vec<Value> = rows
        .iter()
        .map(|r| {
            let mut optimal = perf_json(&r.optimal);
            optimal["parameters"] = named(&r.optimal_values);
            optimal["iterations"] = json!(r.iterations);
            optimal["evaluations"] = json!(r.evaluations);
            optimal["termination"] = json!(r.termination);
            optimal["converged"] = json!(r.converged);
            if !r.constraints.is_empty() {
                optimal["constraints"] = r
                    .constraints
                    .iter()
                    .map(|c| {
                        json!({
                            "output": c.output,
                            "point": meta.points.get(c.point),
                            "unit": c.unit,
                            "value": num_or_null(c.value),
                            "limit": num_or_null(c.limit),
                            "active": c.active,
                            "multiplier": num_or_null(c.multiplier),
                        })
                    })
                    .collect();
            }
            json!({
                "speed": r.speed,
                "optimal": optimal,
                "nominal": perf_json(&r.nominal),
                "fixed": perf_json(&r.fixed),
            })
        })
        .collect();
    let units = crate::document::units(&meta.names, &meta.units);
    let row_meta: Vec<Value> = meta
        .keys
        .iter()
        .zip(&meta.labels)
        .zip(&meta.row_units)
        .map(|((k, l), u)| json!({"key": k, "label": l, "unit": u}))
        .collect();
    let doc = json!({
        "complete": complete,
        "speeds": rows.iter().map(|r| r.speed).collect::<Vec<_>>(),
        "gr": template.points[0].gr(),
        "operating_points": template
            .points
            .iter()
            .zip(&meta.points)
            .map(|(p, l)| json!({ "name": l, "gr": p.gr(), "weight": p.weight }))
            .collect::<Vec<_>>(),
        "parameter_units": units,
        "rows": row_meta,
        "nominal": { "parameters": named(&template.structure.as_dyn().physical_values(&template.theta0)) },
        "fixed": { "speed": fixed_at, "parameters": named(fixed_values) },
        "points": points,
        "converged": rows.iter().filter(|r| r.converged).count(),
        "not_converged": rows.iter().filter(|r| !r.converged).map(|r| r.speed).collect::<Vec<_>>(),
        "threads": threads,
        "elapsed_s": elapsed,
    });
    doc
}
