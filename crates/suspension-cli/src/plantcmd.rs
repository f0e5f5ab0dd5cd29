//! `suspension plant PLANT.json --structure STRUCTURE.json|full`: the generic structured H2
//! optimizer on a user's own generalized plant (e.g. exported from MATLAB or Python).

use crate::problem::matrix_from_rows;
use anyhow::{anyhow, bail, Context, Result};
use nalgebra::DMatrix;
use serde::Deserialize;
use serde_json::{json, Map, Value};
use std::fmt::Write;
use std::path::Path;
use structured_h2::{
    Evaluator, FullStaticOutputFeedback, GainStructure, LinearStructure, Settings, Transform,
};

/// A generalized plant as JSON: matrices as arrays of rows; `D11`, `D21`, `D22` zero when absent.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantFile {
    /// `n x n`.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `n x nw`.
    #[serde(rename = "B1")]
    pub b1: Vec<Vec<f64>>,
    /// `n x nu`.
    #[serde(rename = "B2")]
    pub b2: Vec<Vec<f64>>,
    /// `nz x n`.
    #[serde(rename = "C1")]
    pub c1: Vec<Vec<f64>>,
    /// `nz x nu`.
    #[serde(rename = "D12")]
    pub d12: Vec<Vec<f64>>,
    /// `ny x n`.
    #[serde(rename = "C2")]
    pub c2: Vec<Vec<f64>>,
    /// `nz x nw` (optional).
    #[serde(rename = "D11", default)]
    pub d11: Option<Vec<Vec<f64>>>,
    /// `ny x nw` (optional).
    #[serde(rename = "D21", default)]
    pub d21: Option<Vec<Vec<f64>>>,
    /// `ny x nu` (optional).
    #[serde(rename = "D22", default)]
    pub d22: Option<Vec<Vec<f64>>>,
    /// Start gain `F0` (`nu x ny`), needed with `--structure full`.
    #[serde(default)]
    pub start_gain: Option<Vec<Vec<f64>>>,
    /// Optional names of the cost outputs `z`.
    #[serde(default)]
    pub cost_names: Option<Vec<String>>,
}

/// A linear gain structure as JSON.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureFile {
    /// Constant part `F0` (default zero).
    #[serde(default)]
    pub offset: Option<Vec<Vec<f64>>>,
    /// The parameters.
    pub parameters: Vec<StructureParameter>,
}

/// One parameter of a [`StructureFile`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureParameter {
    /// Name.
    pub name: String,
    /// `[row, col, coefficient]` entries of `F`.
    pub entries: Vec<(usize, usize, f64)>,
    /// Start value (physical).
    pub start: f64,
    /// `"free"` (default), `"square"` (nonnegative) or `"fixed"`.
    #[serde(default)]
    pub transform: Option<String>,
    /// Interval `[lo, hi]` (eq. 36); overrides `transform`.
    #[serde(default)]
    pub bounds: Option<[f64; 2]>,
}

fn mat(file: &str, what: &str, rows: &[Vec<f64>], nr: usize, nc: usize) -> Result<DMatrix<f64>> {
    if rows.is_empty() && (nr == 0 || nc == 0) {
        return Ok(DMatrix::zeros(nr, nc));
    }
    let m = matrix_from_rows(what, rows).with_context(|| file.to_string())?;
    if let Some(k) = m.iter().position(|v| v.abs() > MAX_PLANT_ENTRY) {
        let (i, j) = (k % m.nrows(), k / m.nrows());
        bail!(
            "{file}: `{what}` entry ({i}, {j}) = {} is above {MAX_PLANT_ENTRY:e} in magnitude: \
             rescale the plant's states, inputs or outputs (the H2 cost and its gradient would \
             overflow)",
            crate::config::short(m[(i, j)])
        );
    }
    if m.shape() != (nr, nc) {
        bail!(
            "{file}: `{what}` is {}x{}, expected {nr}x{nc}",
            m.nrows(),
            m.ncols()
        );
    }
    Ok(m)
}

fn load_plant(path: &Path) -> Result<(lti_core::GeneralizedPlant, PlantFile)> {
    let (file, what) = if crate::config::is_stdin(path) {
        (crate::config::STDIN_SOURCE.to_string(), "plant")
    } else {
        (path.display().to_string(), "plant file")
    };
    let text = crate::config::read_input(path, what)?;
    parse_plant(&text, &file)
}

/// Parses and validates a plant JSON document (see [`PlantFile`]); `source` names it in errors.
///
/// Every matrix is checked for ragged rows and its shape against the dimensions implied by `A`
/// (`n`), `B1` (`nw`), `B2` (`nu`), `C1` (`nz`) and `C2` (`ny`); JSON has no NaN/∞ literals, and
/// numbers outside the `f64` range are rejected by the parser. Errors name `source` and the
/// matrix.
pub fn parse_plant(text: &str, source: &str) -> Result<(lti_core::GeneralizedPlant, PlantFile)> {
    let file = source.to_string();
    let pf: PlantFile = serde_json::from_str(text)
        .map_err(|e| anyhow!("{file}: {}", crate::config::clip_message(&e.to_string())))?;
    let n = pf.a.len();
    let nw = pf.b1.first().map_or(0, Vec::len);
    let nu = pf.b2.first().map_or(0, Vec::len);
    let nz = pf.c1.len();
    let ny = pf.c2.len();
    if n == 0 {
        bail!("{file}: `A` is empty: the plant needs at least one state");
    }
    if n > MAX_PLANT_STATES {
        bail!("{file}: `A` has {n} rows: at most {MAX_PLANT_STATES} states are supported");
    }
    let a = mat(&file, "A", &pf.a, n, n)?;
    let b1 = mat(&file, "B1", &pf.b1, n, nw)?;
    let b2 = mat(&file, "B2", &pf.b2, n, nu)?;
    let c1 = mat(&file, "C1", &pf.c1, nz, n)?;
    let d12 = mat(&file, "D12", &pf.d12, nz, nu)?;
    let c2 = mat(&file, "C2", &pf.c2, ny, n)?;
    let zero = |r, c| DMatrix::zeros(r, c);
    let d11 = match &pf.d11 {
        Some(m) => mat(&file, "D11", m, nz, nw)?,
        None => zero(nz, nw),
    };
    let d21 = match &pf.d21 {
        Some(m) => mat(&file, "D21", m, ny, nw)?,
        None => zero(ny, nw),
    };
    let d22 = match &pf.d22 {
        Some(m) => mat(&file, "D22", m, ny, nu)?,
        None => zero(ny, nu),
    };
    // No disturbance reaching the state or the cost: J = 0 for every gain, and an "optimum"
    // would be any start (issue 22, item 14).
    if b1.iter().all(|&v| v == 0.0) && d11.iter().all(|&v| v == 0.0) {
        bail!(
            "{file}: `B1` (and `D11`) are zero: no disturbance reaches the cost, so J = 0 for \
             every gain and there is nothing to optimize; give the disturbance inputs in `B1`"
        );
    }
    if c1.iter().all(|&v| v == 0.0)
        && d12.iter().all(|&v| v == 0.0)
        && d11.iter().all(|&v| v == 0.0)
    {
        bail!(
            "{file}: `C1` and `D12` are zero: the cost outputs see neither the state nor the \
             controls, so J = 0 for every gain; give the cost outputs in `C1` or `D12`"
        );
    }
    let plant = lti_core::GeneralizedPlant::new(a, b1, b2, c1, d11, d12, c2, d21, d22)
        .with_context(|| file.to_string())?;
    if let Some(names) = &pf.cost_names {
        if names.len() != nz {
            bail!(
                "{file}: `cost_names` has {} names for {nz} cost outputs (rows of `C1`)",
                names.len()
            );
        }
        // The JSON keys its per-output values by these names: a repeated name would hide a
        // value, as a repeated parameter name would.
        for (i, n) in names.iter().enumerate() {
            if let Some(first) = names[..i].iter().position(|m| m == n) {
                bail!(
                    "{file}: `cost_names` entry {i} `{}` repeats entry {first}: names must be \
                     unique (each names one cost output in the JSON)",
                    crate::config::clip(n)
                );
            }
        }
    }
    Ok((plant, pf))
}

/// Largest magnitude of a plant JSON entry (and of `start_gain`, `offset`). `B1 = 1e100`
/// overflowed the gradient and `A = 1e200` left nothing but marginal loops; a plant this far
/// from unit scale should be rescaled.
pub const MAX_PLANT_ENTRY: f64 = 1e30;

/// The `conditioning` block of the JSON documents ([`structured_h2::Conditioning`]):
/// `balanced` and `balancing_span` (the evaluator's state scaling, decided once per plant),
/// `imbalance` (how much balancing reduces the plant's pattern `|A| + |B2| 1 |C2|`),
/// `closed_loop_imbalance`, `lyapunov_condition`, `relative_error_estimate` (at the reported
/// point; `null` when infinite) and `reliable` (estimate ≤ `Conditioning::RELIABLE_ESTIMATE` = 1e-4).
pub fn conditioning_json(c: &structured_h2::Conditioning) -> Value {
    let num = crate::report::num_or_null;
    json!({
        "balanced": c.scaling.applied,
        "balancing_span": num(c.scaling.span),
        "imbalance": num(c.scaling.imbalance),
        "closed_loop_imbalance": num(c.closed_loop_imbalance),
        "lyapunov_condition": num(c.lyapunov_condition),
        "relative_error_estimate": num(c.relative_error_estimate),
        "reliable": c.is_reliable(),
    })
}

/// Largest plant accepted from JSON (dense O(n³) factorizations per evaluation).
pub const MAX_PLANT_STATES: usize = 2000;

enum Built {
    Linear(LinearStructure),
    Full(FullStaticOutputFeedback),
    /// `--structure full` on a plant with `D12 ≠ 0` and `D21 ≠ 0`: the full gains with
    /// `D12 F D21` unchanged ([`FullStaticOutputFeedback::without_feedthrough`]).
    Restricted(LinearStructure),
}

impl Built {
    fn as_dyn(&self) -> &dyn GainStructure {
        match self {
            Built::Linear(s) => s,
            Built::Full(s) => s,
            Built::Restricted(s) => s,
        }
    }
}

fn load_structure(
    spec: &str,
    plant: &lti_core::GeneralizedPlant,
    pf: &PlantFile,
    plant_file: &str,
) -> Result<(Built, Vec<f64>)> {
    let (nu, ny) = (plant.n_controls(), plant.n_measurements());
    if spec == "full" {
        let s = FullStaticOutputFeedback::new(nu, ny);
        let rows = pf
            .start_gain
            .as_ref()
            .ok_or_else(|| anyhow!("{plant_file}: `--structure full` needs a `start_gain` ({nu}x{ny}) in the plant file"))?;
        let f0 = mat(plant_file, "start_gain", rows, nu, ny)?;
        let nonzero = |m: &DMatrix<f64>| m.iter().any(|&v| v != 0.0);
        if nonzero(&plant.d12) && nonzero(&plant.d21) {
            // Every change of F outside D12 ΔF D21 = 0 gives the loop a direct feedthrough
            // (J = +∞): search in that subspace only, and say so.
            let r = s
                .without_feedthrough(&plant.d12, &plant.d21, &f0)
                .with_context(|| {
                    format!("{plant_file}: `--structure full` with D12 != 0 and D21 != 0")
                })?;
            let k = r.n_params();
            eprintln!(
                "note: {plant_file} has D12 != 0 and D21 != 0: the full gain is searched in the \
                 {k}-dimensional subspace (of {}) where D12 F D21 stays as in `start_gain` \
                 (parameters N[0..{k}] are coordinates in it; the table lists the gain F)",
                nu * ny
            );
            let theta = vec![0.0; k];
            return Ok((Built::Restricted(r), theta));
        }
        let theta = s
            .theta_from_gain(&f0)
            .with_context(|| plant_file.to_string())?;
        return Ok((Built::Full(s), theta));
    }
    let path = Path::new(spec);
    let (file, what) = if crate::config::is_stdin(path) {
        (crate::config::STDIN_SOURCE.to_string(), "structure")
    } else {
        (path.display().to_string(), "structure file")
    };
    let text = crate::config::read_input(path, what)?;
    let (s, theta) = parse_structure(&text, &file, plant)?;
    Ok((Built::Linear(s), theta))
}

/// Parses and validates a structure JSON document (see [`StructureFile`]) for `plant`;
/// returns the linear structure and the start `θ`. `source` names the document in errors,
/// which also name the parameter (`parameters[i] (name)`) and the field.
pub fn parse_structure(
    text: &str,
    source: &str,
    plant: &lti_core::GeneralizedPlant,
) -> Result<(LinearStructure, Vec<f64>)> {
    let (nu, ny) = (plant.n_controls(), plant.n_measurements());
    let file = source.to_string();
    let sf: StructureFile = serde_json::from_str(text)
        .map_err(|e| anyhow!("{file}: {}", crate::config::clip_message(&e.to_string())))?;
    if sf.parameters.is_empty() {
        bail!("{file}: `parameters` is empty: the structure needs at least one parameter");
    }
    let mut s = LinearStructure::new(nu, ny);
    if let Some(rows) = &sf.offset {
        s = s
            .with_offset(mat(&file, "offset", rows, nu, ny)?)
            .with_context(|| file.to_string())?;
    }
    let mut values = Vec::new();
    for (i, p) in sf.parameters.iter().enumerate() {
        if p.name.trim().is_empty() {
            // Tables and JSON maps are keyed by name (issue 22, item 14).
            bail!("{source}: `parameters[{i}].name` is empty: every parameter needs a name");
        }
        let field = format!("parameters[{i}] ({})", p.name);
        let mut t = match p.transform.as_deref() {
            None | Some("free") => Transform::Free,
            Some("square") => Transform::Square,
            Some("fixed") => Transform::Fixed,
            Some(o) => {
                bail!("{file}: {field}.transform = `{o}`: use \"free\", \"square\" or \"fixed\"")
            }
        };
        if let Some([lo, hi]) = p.bounds {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                bail!("{file}: {field}.bounds = [{lo}, {hi}]: need finite lo < hi");
            }
            t = Transform::Interval { lo, hi, alpha: 1.0 };
        }
        if !p.start.is_finite() {
            bail!("{file}: {field}.start is not finite");
        }
        if p.entries.is_empty() {
            bail!("{file}: {field}.entries is empty: the parameter drives no entry of F");
        }
        for &(r, c, coef) in &p.entries {
            if r >= nu || c >= ny {
                bail!("{file}: {field}.entries: ({r}, {c}) is outside the {nu}x{ny} gain (rows = controls, columns = measurements)");
            }
            if !coef.is_finite() {
                bail!("{file}: {field}.entries: coefficient {coef} at ({r}, {c}) is not finite");
            }
        }
        s.add(p.name.clone(), t, p.entries.clone())
            .with_context(|| format!("{file}: {field}"))?;
        values.push(p.start);
    }
    let theta = s
        .theta_from_values(&values)
        .with_context(|| format!("{file}: start values"))?;
    Ok((s, theta))
}

/// Runs the subcommand with the library driver ([`structured_h2::optimize`]: the same start
/// check or search, zero-start lift and stall restarts as `suspension optimize`); returns the
/// text table and the JSON document.
pub fn run(
    plant_path: &Path,
    structure: &str,
    evaluate_only: bool,
    settings: &Settings,
) -> Result<(String, Value)> {
    run_with_observer(plant_path, structure, evaluate_only, settings, &mut |_| {})
}

/// [`run`], calling `observer` at every accepted iterate (progress). With
/// `settings.interrupt` triggered the run ends at the best point so far, reported with
/// termination `Interrupted`.
pub fn run_with_observer(
    plant_path: &Path,
    structure: &str,
    evaluate_only: bool,
    settings: &Settings,
    observer: &mut dyn FnMut(&structured_h2::IterationInfo),
) -> Result<(String, Value)> {
    if crate::config::is_stdin(plant_path) && structure == "-" {
        bail!(
            "the plant and the structure cannot both be read from standard input (`-`): give one \
             of them as a file"
        );
    }
    let plant_file = if crate::config::is_stdin(plant_path) {
        crate::config::STDIN_SOURCE.to_string()
    } else {
        plant_path.display().to_string()
    };
    let (plant, pf) = load_plant(plant_path)?;
    let (built, theta0) = load_structure(structure, &plant, &pf, &plant_file)?;
    let s = built.as_dyn();
    let mut ev = Evaluator::new(&plant, s).with_context(|| plant_file.clone())?;
    // D11 + D12 F D21 beyond round-off (relative to the sizes of its terms, the evaluator's
    // rule): a genuine feedthrough makes the H2 norm infinite.
    if ev.has_feedthrough(&theta0)? {
        bail!(
            "{plant_file}: the closed loop at the start has a direct feedthrough D11 + D12 F D21 != 0 from w to z: its H2 norm is infinite \
             (make the plant strictly proper from w to z, e.g. D11 = 0 and D12 F D21 = 0)"
        );
    }
    let outcome = if evaluate_only {
        None
    } else {
        match structured_h2::optimize_with_observer(&mut ev, &theta0, settings, observer) {
            Err(structured_h2::H2Error::NotStabilizing { abscissa }) => {
                let why = match ev.stability(&theta0) {
                    Ok(st) => crate::problem::not_stabilizing_message(&st, plant.n_states()),
                    Err(_) => format!(
                        "the start does not stabilize the closed loop (spectral abscissa {})",
                        crate::config::num(abscissa)
                    ),
                };
                bail!(
                    "{plant_file}: {why}; change the start, or drop --no-find-stabilizing to \
                     search a stabilizing start"
                )
            }
            Err(structured_h2::H2Error::InfiniteStartCost) => bail!(
                "{plant_file}: the cost is infinite at the start although the closed loop is \
                 stable: the H2 norm overflows f64 (rescale B1, C1 or D12)"
            ),
            Err(e @ structured_h2::H2Error::NoStabilizingStart { .. }) => {
                let why = match ev.stability(&theta0) {
                    Ok(st) => crate::problem::not_stabilizing_message(&st, plant.n_states()),
                    Err(_) => "the start does not stabilize the closed loop".into(),
                };
                return Err(anyhow::Error::new(e).context(format!(
                    "{plant_file}: {why}; searching a stabilizing start failed (change the start)"
                )));
            }
            other => Some(other.with_context(|| plant_file.clone())?),
        }
    };
    // What the start search did, on standard error and in the JSON below.
    let start_abscissa = match outcome.as_ref().and_then(|o| o.start_search.as_ref()) {
        Some(found) => {
            let before = ev.stability(&theta0).map(|st| st.abscissa).ok();
            eprintln!(
                "note: {plant_file}: the start{} does not stabilize the closed loop; searched a \
                 stabilizing start in {} evaluations (spectral abscissa {} 1/s) and optimized \
                 from it (--no-find-stabilizing refuses such a start instead)",
                before.map_or(String::new(), |a| format!(
                    " (spectral abscissa {} 1/s)",
                    crate::config::num(a)
                )),
                found.evaluations,
                crate::config::num(found.abscissa)
            );
            before
        }
        None => None,
    };
    if let Some(o) = &outcome {
        let nonzero = |m: &DMatrix<f64>| m.iter().any(|&v| v != 0.0);
        if o.iterations == 0
            && o.termination == structured_h2::Termination::LineSearchFailed
            && nonzero(&plant.d12)
            && nonzero(&plant.d21)
        {
            // A structure file whose every direction changes D12 F D21 cannot move: say why.
            eprintln!(
                "note: {plant_file}: no step was possible from the start: with D12 != 0 and \
                 D21 != 0, a parameter that changes D12 F D21 gives the loop a direct \
                 feedthrough (infinite H2 norm); drive only gain entries with D12 E D21 = 0, \
                 or use `--structure full`, which searches that subspace"
            );
        }
    }
    let theta = outcome.as_ref().map_or(theta0.clone(), |o| o.theta.clone());
    let rep = ev.report(&theta)?;
    let names: Vec<String> = (0..s.n_params()).map(|i| s.param_name(i)).collect();
    let znames: Vec<String> = match &pf.cost_names {
        Some(n) if n.len() == plant.n_costs() => n.clone(),
        Some(n) => bail!(
            "{plant_file}: `cost_names` has {} names for {} cost outputs",
            n.len(),
            plant.n_costs()
        ),
        None => (0..plant.n_costs()).map(|i| format!("z[{i}]")).collect(),
    };
    use crate::report::{
        fmt_num, h2_reason, not_converged_note, num_or_null, termination_name, Align, Table,
    };
    let stability = ev.stability(&theta)?;
    let why = h2_reason(&stability, rep.h2_norm);
    // ∂J/∂p (physical) and ∂J/∂θ, from one ∂J/∂F; none where the cost is infinite.
    let grads = ev.gain_gradient(&theta)?.map(|djdf| {
        let mut gp = vec![0.0; s.n_params()];
        let mut gt = vec![0.0; s.n_params()];
        s.physical_gradient(&theta, &djdf, &mut gp);
        s.pullback(&theta, &djdf, &mut gt);
        (gp, gt)
    });
    let mut t = String::new();
    let _ = writeln!(
        t,
        "Plant {plant_file}: {} states, {} disturbances, {} controls, {} costs, {} measurements",
        plant.n_states(),
        plant.n_disturbances(),
        plant.n_controls(),
        plant.n_costs(),
        plant.n_measurements()
    );
    if let Some(o) = &outcome {
        let _ = writeln!(
            t,
            "Optimizer: {} after {} iterations, {} evaluations, {} restarts{}",
            termination_name(&o.termination),
            o.iterations,
            o.evaluations,
            o.restarts,
            if o.start_search.is_some() {
                " (stabilizing start searched)"
            } else {
                ""
            }
        );
        if let Some(note) = not_converged_note(&o.termination) {
            let _ = writeln!(t, "{note}");
        }
        if let Some(st) = &o.stationarity {
            let _ = writeln!(t, "{}", crate::report::optimality_line(st));
        }
    }
    let start_vals = s.physical_values(&theta0);
    let _ = writeln!(t);
    let mut pt = Table::new(&[
        ("parameter", Align::Left, 14),
        ("start", Align::Right, 14),
        ("value", Align::Right, 14),
        ("dJ/dp", Align::Right, 11),
    ]);
    for (i, n) in names.iter().enumerate() {
        pt.row(vec![
            n.clone(),
            fmt_num(start_vals[i]),
            fmt_num(rep.values[i]),
            grads
                .as_ref()
                .map_or("-".to_string(), |g| format!("{:.3e}", g.0[i])),
        ]);
    }
    t.push_str(&pt.render());
    let restricted = matches!(built, Built::Restricted(_));
    if restricted {
        let _ = writeln!(
            t,
            "\nD12 != 0 and D21 != 0: searched in the {}-dimensional subspace of the {}x{} gains \
             with D12 F D21 as at the start; gain F:",
            s.n_params(),
            rep.gain.nrows(),
            rep.gain.ncols()
        );
        for row in rep.gain.row_iter() {
            let cells: Vec<String> = row.iter().map(|v| format!("{v:>14.6e}")).collect();
            let _ = writeln!(t, "  {}", cells.join(" "));
        }
    }
    let c = &rep.conditioning;
    if !c.is_reliable() {
        let _ = writeln!(
            t,
            "\nwarning: accuracy not guaranteed: estimated relative error of J {:.1e} \
             (closed-loop imbalance {:.1e}, Lyapunov condition {:.1e}); rescale the plant's states",
            c.relative_error_estimate, c.closed_loop_imbalance, c.lyapunov_condition
        );
    }
    let _ = writeln!(
        t,
        "\nH2 norm: {}   (J = {:.6e}, spectral abscissa {:.4e})",
        if rep.h2_norm.is_finite() {
            format!("{:.6}", rep.h2_norm)
        } else {
            "inf".into()
        },
        rep.cost,
        rep.abscissa
    );
    if let Some(w) = &why {
        let _ = writeln!(t, "H2 norm not finite: {w}");
    }
    let mut ot = Table::new(&[("output", Align::Left, 14), ("RMS", Align::Right, 14)]);
    for (n, r) in znames.iter().zip(&rep.output_rms) {
        ot.row(vec![n.clone(), format!("{r:.6e}")]);
    }
    t.push_str(&ot.render());
    let named = |vals: &[f64]| -> Value {
        Value::Object(
            names
                .iter()
                .zip(vals)
                .map(|(n, v)| (n.clone(), num_or_null(*v)))
                .collect::<Map<String, Value>>(),
        )
    };
    let rms: Map<String, Value> = znames
        .iter()
        .zip(&rep.output_rms)
        .map(|(n, v)| (n.clone(), num_or_null(*v)))
        .collect();
    let mut doc = json!({
        "h2_norm": num_or_null(rep.h2_norm),
        "objective": {
            "definition": "J = ||H_zw||_2^2 (eq. 23)",
            "cost": num_or_null(rep.cost),
            "sqrt_cost": num_or_null(rep.cost.sqrt()),
        },
        "parameters": named(&rep.values),
        "rms": rms,
        "abscissa": num_or_null(rep.abscissa),
        "stability": {
            "abscissa": num_or_null(stability.abscissa),
            "margin": num_or_null(stability.margin),
            "stable": stability.is_stable(),
        },
    });
    if let Some(w) = &why {
        doc["h2_norm_reason"] = json!(w);
        doc["objective"]["reason"] = json!(w);
    }
    match &grads {
        Some((gp, gt)) => {
            doc["gradient"] = named(gp);
            doc["gradient_theta"] = named(gt);
        }
        None => {
            doc["gradient"] = Value::Null;
            doc["gradient_theta"] = Value::Null;
            doc["gradient_reason"] = json!(why
                .clone()
                .unwrap_or_else(|| "the cost is not finite".into()));
        }
    }
    doc["conditioning"] = conditioning_json(c);
    if restricted {
        let rows: Vec<Vec<Value>> = rep
            .gain
            .row_iter()
            .map(|r| r.iter().map(|&v| num_or_null(v)).collect())
            .collect();
        doc["gain"] = json!(rows);
        doc["feedthrough_free_subspace"] = json!(s.n_params());
    }
    if let Some(o) = &outcome {
        doc["iterations"] = json!(o.iterations);
        doc["evaluations"] = json!(o.evaluations);
        doc["termination"] = json!(termination_name(&o.termination));
        doc["converged"] = json!(o.termination.is_converged());
        doc["restarts"] = json!(o.restarts);
        doc["lifts"] = json!(o.lifts);
        if let Some(st) = &o.stationarity {
            doc["optimality"] = crate::report::optimality_json(&names, st);
        }
        doc["start_searched"] = json!(o.start_search.is_some());
        if let Some(found) = &o.start_search {
            let start: Map<String, Value> = names
                .iter()
                .zip(s.physical_values(&found.theta))
                .map(|(n, v)| (n.clone(), crate::report::num_or_null(v)))
                .collect();
            doc["start_search"] = json!({
                "start_abscissa": start_abscissa.map(crate::report::num_or_null),
                "evaluations": found.evaluations,
                "abscissa": crate::report::num_or_null(found.abscissa),
                "start": start,
            });
        }
    }
    Ok((t, doc))
}
