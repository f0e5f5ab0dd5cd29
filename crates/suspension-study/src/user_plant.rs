//! A user's own generalized plant and gain structure from JSON documents (e.g. exported from
//! MATLAB or Python), evaluated or optimized by the library driver
//! ([`structured_h2::optimize`]: the same start check or search, zero-start lift and stall
//! restarts as a vehicle study).

use crate::error::{Context, Result};
use crate::observer::{Notice, Observer};
use crate::study::matrix_from_rows;
use nalgebra::DMatrix;
use serde::Deserialize;
use serde_json::{json, Map, Value};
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

/// Parses and validates a plant JSON document (see [`PlantFile`]); `source` names it in errors.
///
/// Every matrix is checked for ragged rows and its shape against the dimensions implied by `A`
/// (`n`), `B1` (`nw`), `B2` (`nu`), `C1` (`nz`) and `C2` (`ny`); JSON has no NaN/∞ literals, and
/// numbers outside the `f64` range are rejected by the parser. Errors name `source` and the
/// matrix.
pub fn parse_plant(text: &str, source: &str) -> Result<(lti_core::GeneralizedPlant, PlantFile)> {
    let file = source.to_string();
    let pf: PlantFile = serde_json::from_str(text)
        .map_err(|e| invalid!("{file}: {}", crate::config::clip_message(&e.to_string())))?;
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
    // would be any start.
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

/// Largest plant accepted from JSON (dense O(n³) factorizations per evaluation).
pub const MAX_PLANT_STATES: usize = 2000;

/// The gain structure of a user plant: any [`GainStructure`] (a structure file, the full
/// gain, or the full gain restricted to `D12 F D21` fixed).
#[derive(Clone)]
pub struct UserStructure {
    structure: std::sync::Arc<dyn GainStructure>,
    restricted: bool,
}

impl std::fmt::Debug for UserStructure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UserStructure")
            .field("n_params", &self.structure.n_params())
            .field("shape", &self.structure.shape())
            .field("restricted", &self.restricted)
            .finish()
    }
}

impl UserStructure {
    fn new(s: impl GainStructure + 'static, restricted: bool) -> Self {
        UserStructure {
            structure: std::sync::Arc::new(s),
            restricted,
        }
    }
    /// As the trait object the optimizer takes.
    pub fn as_dyn(&self) -> &dyn GainStructure {
        &*self.structure
    }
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
        .map_err(|e| invalid!("{file}: {}", crate::config::clip_message(&e.to_string())))?;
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
            // Tables and JSON maps are keyed by name.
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

/// The gain structure of a user plant: every entry free (`full`, from the plant's
/// `start_gain`) or a structure document ([`parse_structure`]).
#[derive(Debug, Clone, Copy)]
pub enum StructureChoice<'a> {
    /// Every entry of `F` free, started from the plant file's `start_gain`.
    Full,
    /// A structure document: its text and its name in messages.
    File {
        /// The JSON text.
        text: &'a str,
        /// Its name (path) in messages.
        source: &'a str,
    },
}

/// The structure and the start `θ` for a plant (`plant_file` names the plant in messages);
/// a full gain on a plant with `D12 ≠ 0` and `D21 ≠ 0` is searched in the subspace where
/// `D12 F D21` stays as at the start, which `notices` says.
pub fn structure_for(
    choice: StructureChoice<'_>,
    plant: &lti_core::GeneralizedPlant,
    pf: &PlantFile,
    plant_file: &str,
    notices: &mut Vec<Notice>,
) -> Result<(UserStructure, Vec<f64>)> {
    let (nu, ny) = (plant.n_controls(), plant.n_measurements());
    let StructureChoice::File { text, source } = choice else {
        let s = FullStaticOutputFeedback::new(nu, ny);
        let rows = pf.start_gain.as_ref().ok_or_else(|| {
            invalid!(
                "{plant_file}: `--structure full` needs a `start_gain` ({nu}x{ny}) in the plant file"
            )
        })?;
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
            notices.push(Notice::note(format!(
                "{plant_file} has D12 != 0 and D21 != 0: the full gain is searched in the \
                 {k}-dimensional subspace (of {}) where D12 F D21 stays as in `start_gain` \
                 (parameters N[0..{k}] are coordinates in it; the table lists the gain F)",
                nu * ny
            )));
            let theta = vec![0.0; k];
            return Ok((UserStructure::new(r, true), theta));
        }
        let theta = s
            .theta_from_gain(&f0)
            .with_context(|| plant_file.to_string())?;
        return Ok((UserStructure::new(s, false), theta));
    };
    let (s, theta) = parse_structure(text, source, plant)?;
    Ok((UserStructure::new(s, false), theta))
}

/// A user plant evaluated, or optimized, at one design.
#[derive(Debug, Clone)]
pub struct UserPlantRun {
    /// The plant's name in messages (its path).
    pub source: String,
    /// The plant.
    pub plant: lti_core::GeneralizedPlant,
    /// The structure.
    pub structure: UserStructure,
    /// Parameter names.
    pub names: Vec<String>,
    /// Cost output names (`cost_names`, else `z[i]`).
    pub cost_names: Vec<String>,
    /// The start `θ`.
    pub theta0: Vec<f64>,
    /// The optimizer's outcome (`None` when only evaluated).
    pub outcome: Option<structured_h2::Outcome>,
    /// The spectral abscissa of the start when a stabilizing start was searched.
    pub start_abscissa: Option<f64>,
    /// The design's report (values, H2 norm, RMS per cost output, conditioning).
    pub report: structured_h2::H2Report,
    /// The closed loop's stability at the design.
    pub stability: structured_h2::Stability,
    /// `(∂J/∂p, ∂J/∂θ)` at the design, `None` where the cost is infinite.
    pub gradients: Option<(Vec<f64>, Vec<f64>)>,
}

impl UserPlantRun {
    /// Whether the structure is the full gain restricted to `D12 F D21` fixed.
    pub fn restricted(&self) -> bool {
        self.structure.restricted
    }
}

/// Evaluates (`evaluate_only`) or optimizes the plant with the library driver. With
/// `settings.interrupt` triggered the run ends at the best point so far, reported with
/// termination `Interrupted`.
pub fn run(
    (plant, pf): (lti_core::GeneralizedPlant, PlantFile),
    plant_file: &str,
    (structure, theta0): (UserStructure, Vec<f64>),
    evaluate_only: bool,
    settings: &Settings,
    observer: &mut dyn Observer,
) -> Result<UserPlantRun> {
    let s = structure.as_dyn();
    let mut ev = Evaluator::new(&plant, s).with_context(|| plant_file.to_string())?;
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
        let run = structured_h2::optimize_with_observer(
            &mut ev,
            &theta0,
            settings,
            &mut crate::observer::iterations(observer, ""),
        );
        let start = ev.stability(&theta0).ok();
        Some(crate::study::driver_result(
            run,
            plant_file,
            start.as_ref(),
            plant.n_states(),
            crate::study::Remedy::UserPlant,
        )?)
    };
    // What the start search did, as a note and in the document.
    let start_abscissa = match outcome.as_ref().and_then(|o| o.start_search.as_ref()) {
        Some(found) => {
            let before = ev.stability(&theta0).map(|st| st.abscissa).ok();
            observer.notice(&Notice::note(format!(
                "{plant_file}: the start{} does not stabilize the closed loop; searched a \
                 stabilizing start in {} evaluations (spectral abscissa {} 1/s) and optimized \
                 from it (--no-find-stabilizing refuses such a start instead)",
                before.map_or(String::new(), |a| format!(
                    " (spectral abscissa {} 1/s)",
                    crate::config::num(a)
                )),
                found.evaluations,
                crate::config::num(found.abscissa)
            )));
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
            observer.notice(&Notice::note(format!(
                "{plant_file}: no step was possible from the start: with D12 != 0 and \
                 D21 != 0, a parameter that changes D12 F D21 gives the loop a direct \
                 feedthrough (infinite H2 norm); drive only gain entries with D12 E D21 = 0, \
                 or use `--structure full`, which searches that subspace"
            )));
        }
    }
    let theta = outcome.as_ref().map_or(theta0.clone(), |o| o.theta.clone());
    let report = ev.report(&theta)?;
    let names: Vec<String> = (0..s.n_params()).map(|i| s.param_name(i)).collect();
    let cost_names: Vec<String> = match &pf.cost_names {
        Some(n) if n.len() == plant.n_costs() => n.clone(),
        Some(n) => bail!(
            "{plant_file}: `cost_names` has {} names for {} cost outputs",
            n.len(),
            plant.n_costs()
        ),
        None => (0..plant.n_costs()).map(|i| format!("z[{i}]")).collect(),
    };
    let stability = ev.stability(&theta)?;
    // ∂J/∂p (physical) and ∂J/∂θ, from one ∂J/∂F; none where the cost is infinite.
    let gradients = ev.gain_gradient(&theta)?.map(|djdf| {
        let mut gp = vec![0.0; s.n_params()];
        let mut gt = vec![0.0; s.n_params()];
        s.physical_gradient(&theta, &djdf, &mut gp);
        s.pullback(&theta, &djdf, &mut gt);
        (gp, gt)
    });
    drop(ev);
    Ok(UserPlantRun {
        source: plant_file.to_string(),
        plant,
        structure,
        names,
        cost_names,
        theta0,
        outcome,
        start_abscissa,
        report,
        stability,
        gradients,
    })
}

/// The JSON document of a user-plant run (`suspension plant --json`).
pub fn document(run: &UserPlantRun) -> Value {
    use crate::document::{conditioning_json, h2_reason, num_or_null, termination_name};
    let rep = &run.report;
    let names = &run.names;
    let why = h2_reason(&run.stability, rep.h2_norm);
    let named = |vals: &[f64]| crate::document::named(names, vals);
    let rms: Map<String, Value> = run
        .cost_names
        .iter()
        .zip(&rep.output_rms)
        .map(|(n, v)| (n.clone(), num_or_null(*v)))
        .collect();
    let stability = &run.stability;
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
    match &run.gradients {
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
    doc["conditioning"] = conditioning_json(&rep.conditioning);
    if run.restricted() {
        let rows: Vec<Vec<Value>> = rep
            .gain
            .row_iter()
            .map(|r| r.iter().map(|&v| num_or_null(v)).collect())
            .collect();
        doc["gain"] = json!(rows);
        doc["feedthrough_free_subspace"] = json!(run.structure.as_dyn().n_params());
    }
    if let Some(o) = &run.outcome {
        doc["iterations"] = json!(o.iterations);
        doc["evaluations"] = json!(o.evaluations);
        doc["termination"] = json!(termination_name(&o.termination));
        doc["converged"] = json!(o.termination.is_converged());
        doc["restarts"] = json!(o.restarts);
        doc["lifts"] = json!(o.lifts);
        if let Some(st) = &o.stationarity {
            doc["optimality"] = crate::document::optimality_json(names, st);
        }
        doc["start_searched"] = json!(o.start_search.is_some());
        if let Some(found) = &o.start_search {
            let start: Map<String, Value> = names
                .iter()
                .zip(run.structure.as_dyn().physical_values(&found.theta))
                .map(|(n, v)| (n.clone(), num_or_null(v)))
                .collect();
            doc["start_search"] = json!({
                "start_abscissa": run.start_abscissa.map(num_or_null),
                "evaluations": found.evaluations,
                "abscissa": num_or_null(found.abscissa),
                "start": start,
            });
        }
    }
    doc
}
