//! The configuration file (TOML): vehicle, road, cost, gain structure, start, optimizer.
//!
//! Parsing is strict: unknown fields are rejected, every number is validated, and errors name
//! the file, the field and (where the TOML parser knows it) the line.

use crate::error::{Context, Result, StudyError};
use crate::observer::Notice;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use vehicle_models::{ComfortFilter, CostWeights, RoadClass, RoadSpec, VehicleDescription};

mod studies;
pub use studies::{BoundsSection, ConstraintSection, FrontSection, NoiseSection};

/// The whole configuration file.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The vehicle: `preset = "name"` with overrides, `file = "car.toml"`, or a full
    /// description (`name`, `[vehicle.body]`, `[[vehicle.corners]]`, `[[vehicle.seats]]`).
    #[serde(default)]
    pub vehicle: Option<toml::Table>,
    /// Road and speed(s).
    #[serde(default)]
    pub road: RoadSection,
    /// Cost outputs and weights.
    #[serde(default)]
    pub cost: CostSection,
    /// Gain structure.
    #[serde(default)]
    pub structure: StructureSection,
    /// Start point.
    #[serde(default)]
    pub start: StartSection,
    /// Optimizer settings and stopping rule: the library's own [`structured_h2::Settings`]
    /// (`stop = "tight" | "paper"`, tolerances, limits, `time_limit` in seconds; see its
    /// serde form).
    #[serde(default)]
    pub optimizer: structured_h2::Settings,
    /// Named designs (parameter values) for `evaluate`, `freqresp`, `simulate`.
    #[serde(default)]
    pub designs: Vec<DesignSection>,
    /// Sweep options.
    #[serde(default)]
    pub sweep: SweepSection,
    /// Simulation options.
    #[serde(default)]
    pub simulate: SimulateSection,
    /// `[[constraints]]`: hard limits on the RMS of named physical outputs, held at every
    /// operating point (`optimize` then runs the augmented Lagrangian of
    /// `structured_h2::constrained`).
    #[serde(default)]
    pub constraints: Vec<ConstraintSection>,
    /// `[front]`: the trade-off front of `suspension front` ([`crate::front`]).
    #[serde(default)]
    pub front: FrontSection,
    /// `[bounds]`: the control-effort weight, measurement noise and effort front of
    /// `suspension bounds` ([`crate::bounds`]).
    #[serde(default)]
    pub bounds: BoundsSection,
}

/// `structure.max_sag`: one maximum static deflection for every axle, or one per axle (front
/// first), m.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum MaxSag {
    /// The same for every axle.
    All(f64),
    /// One per axle, front first.
    PerAxle(Vec<f64>),
}

/// `[road]`: a [`shaping_filters::RoadTable`], the serialized form of the library's
/// [`vehicle_models::RoadSpec`] (`class` `"A"`..`"H"` or `gr`, `cutoff`, `speed`, `pade_order`,
/// `model`; every default one of `RoadSpec::DEFAULT_*`), with `[[road.points]]`: several
/// operating points optimized together (multi-model objective); when present, they replace
/// `speed` and, where a point gives one, the class or `gr`.
pub type RoadSection = shaping_filters::RoadTable<OperatingPoint>;

/// `[[road.points]]`: one operating point of a multi-model design.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Speed, m/s.
    pub speed: f64,
    /// Road class (default: the section's).
    pub class: Option<RoadClass>,
    /// Roughness coefficient (default: the section's); not together with `class`.
    pub gr: Option<f64>,
    /// Weight `w_k` of this point in `Σ w_k J_k` (default 1).
    #[serde(default = "one")]
    pub weight: f64,
    /// Name shown in tables and JSON (e.g. `"gross"`), for load cases.
    pub name: Option<String>,
    /// A load case: overrides of the vehicle description at this point (`[road.points.vehicle]`,
    /// e.g. `body.mass`, `body.pitch_inertia`, `seats = [{ mass = 95.0 }]`), merged over the
    /// config's vehicle: tables merge, an array of tables merges element by element when it has
    /// as many elements as the vehicle's (seats, corners), other values replace.
    pub vehicle: Option<toml::Table>,
}

fn one() -> f64 {
    1.0
}

/// `[cost]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CostSection {
    /// `"paper"` (eq. 13, default), `"wk"` (ISO 2631-1 Wk) or `"wd"`.
    #[serde(default)]
    pub comfort_filter: ComfortFilter,
    /// Weights `e1..e12` (eq. 38); default the paper's.
    #[serde(default)]
    pub weights: CostWeights,
}

/// Gain structure kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum StructureKind {
    /// Passive, left/right tied per axle (eqs. 7-8): `kf, cf, kr, cr` for a car.
    #[default]
    Passive,
    /// Passive, one spring and damper per wheel (eq. 7).
    PassivePerWheel,
    /// Active, full static output feedback (section 4.2).
    ActiveSof,
    /// An explicit linear pattern (`[[structure.parameters]]`).
    Linear,
    /// Skyhook: the passive `k<axle>, c<axle>` (left = right per axle) plus a skyhook damper
    /// `csky<axle>` ≥ 0 per axle, `u_i = … − csky·vbody_i` on the absolute velocity of the
    /// corner's body point (the plant gets [`vehicle_models::PlantSpec::absolute_velocities`]):
    /// `kf, cf, cskyf, kr, cr, cskyr` for a car.
    Skyhook,
    /// Groundhook: the passive `k<axle>, c<axle>` plus a groundhook damper `cgnd<axle>` ≥ 0
    /// per axle, `u_i = … + cgnd·vwheel_i` (a damper from the wheel to the ground).
    Groundhook,
    /// Hybrid: skyhook and groundhook together, `k<axle>, c<axle>, csky<axle>, cgnd<axle>`.
    Hybrid,
}

impl StructureKind {
    /// Whether the kind feeds back absolute velocities (`skyhook`, `groundhook`, `hybrid`):
    /// its plants are built with [`vehicle_models::PlantSpec::absolute_velocities`].
    pub fn uses_absolute_velocities(self) -> bool {
        matches!(
            self,
            StructureKind::Skyhook | StructureKind::Groundhook | StructureKind::Hybrid
        )
    }
}

/// Parameter transforms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TransformKind {
    /// `g(θ) = θ`.
    Free,
    /// `g(θ) = θ²` (nonnegative).
    Square,
    /// Held at its start value.
    Fixed,
}

/// `[structure]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StructureSection {
    /// Kind (default `passive`).
    #[serde(default)]
    pub kind: StructureKind,
    /// Transform of every parameter (default: `square` for passive kinds, `free` otherwise).
    pub transform: Option<TransformKind>,
    /// Interval bounds `[lo, hi]` per parameter name (eq. 36); such parameters use the sine map.
    /// `hi = inf` gives a one-sided bound `≥ lo` (the map `lo + θ²`).
    /// Exactly two numbers each (a third is an error, not ignored).
    #[serde(default, deserialize_with = "bounds_field")]
    pub bounds: BTreeMap<String, [f64; 2]>,
    /// Maximum static deflection (sag) of the springs under the static load, m: each spring
    /// stiffness gets the lower bound `k ≥ W_s / s_max` (`W_s` the static load the corner's
    /// spring carries). Passive structures only.
    pub max_sag: Option<MaxSag>,
    /// Names of parameters held fixed at their start values.
    #[serde(default)]
    pub fixed: Vec<String>,
    /// For `kind = "linear"`: the parameters and the gain entries they drive.
    #[serde(default)]
    pub parameters: Vec<LinearParameter>,
    /// Anti-roll bars as parameters `karb_<axle>` (N/m of left-right deflection difference;
    /// passive kinds only): a list of axle labels (`["f", "r"]`, nominal 0) or a table of axle
    /// label to nominal stiffness (`{ f = 20000.0 }`).
    pub anti_roll_bars: Option<AntiRollBars>,
    /// Co-design every seat's spring and damper (`kp_<seat>`, `cp_<seat>`) with the suspension
    /// (passive kinds only; a seat's own `designed = true` does it for that seat).
    #[serde(default)]
    pub design_seats: bool,
    /// `[[structure.ties]]`: linear ties `parameter = ratio · to` (passive kinds only), applied
    /// in order after the bars and seats are added.
    #[serde(default)]
    pub ties: Vec<TieSection>,
    /// "Front and rear share one damping ratio": every damper `c<label>` follows its spring,
    /// `c_a = 2 ζ √(k_a m_a)`, with one free parameter `zeta` (passive kinds only; applied after
    /// the bars, seats and ties; [`vehicle_models::SharedDampingRatio`]).
    #[serde(default)]
    pub tie_damping_ratio: bool,
}

/// `structure.anti_roll_bars`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum AntiRollBars {
    /// Axle labels (`"f"`, `"r"`, `"m"`, `"1"`, …), each bar's nominal stiffness 0.
    Axles(Vec<String>),
    /// Axle label to nominal bar stiffness, N/m.
    Nominal(BTreeMap<String, f64>),
}

/// `[[structure.ties]]`: `parameter = ratio · to` (e.g. `cr = 0.8 cf`): `parameter` is no
/// longer optimized, its gain entries follow `to`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TieSection {
    /// The parameter tied away (e.g. `"cr"`).
    pub parameter: String,
    /// The parameter it follows (e.g. `"cf"`).
    pub to: String,
    /// The ratio (default 1: the two share one value).
    #[serde(default = "one")]
    pub ratio: f64,
}

/// `[[structure.parameters]]` of a linear structure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearParameter {
    /// Name.
    pub name: String,
    /// `[row, col, coefficient]` entries of `F` (0-based; `F` is `n_controls x n_measurements`);
    /// exactly three numbers each.
    #[serde(deserialize_with = "entries_field")]
    pub entries: Vec<(usize, usize, f64)>,
    /// Start value (physical).
    pub start: f64,
    /// Transform (default: the section's, else `free`).
    pub transform: Option<TransformKind>,
}

/// `[start]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct StartSection {
    /// Start values by parameter name (the rest start at the vehicle's nominal values).
    #[serde(default)]
    pub values: BTreeMap<String, f64>,
    /// Start gain for `active-sof` (rows of `F`); default: the nominal passive gain.
    pub gain: Option<Vec<Vec<f64>>>,
    /// If the start does not stabilize the loop, search for one that does (minimizing the
    /// spectral abscissa) instead of failing. Default (`None`): `optimizer.find_stabilizing_start`
    /// when that key is given, else on ([`StartSection::FIND_STABILIZING_DEFAULT`]); the
    /// optimizer reports on standard error when it searched. `false` refuses such a start.
    #[serde(default)]
    pub find_stabilizing: Option<bool>,
}

impl StartSection {
    /// The CLI's default for `start.find_stabilizing`: search a stabilizing start when the
    /// given one does not stabilize the loop (a start that does is used as it is, so the
    /// paper's runs are unchanged).
    pub const FIND_STABILIZING_DEFAULT: bool = true;
}

/// `[[designs]]`: a named set of parameter values to evaluate.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSection {
    /// Name shown in tables and legends.
    pub name: String,
    /// Parameter values by name (missing: nominal).
    #[serde(default)]
    pub values: BTreeMap<String, f64>,
    /// A full gain (rows of `F`) instead of parameter values.
    pub gain: Option<Vec<Vec<f64>>>,
}

/// `[sweep]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSection {
    /// Speeds `"start:stop:step"` (m/s), overridden by `--speeds`. Default `"5:40:1"`.
    /// Validated when the file is read ([`parse_speeds_in`]), so an error names the file, the
    /// line and `[sweep] speeds`.
    #[serde(default = "default_speeds", deserialize_with = "speeds_field")]
    pub speeds: String,
    /// Speed whose optimum is the fixed design compared across speeds (default
    /// `RoadSpec::DEFAULT_SPEED`, 30).
    #[serde(default = "default_speed")]
    pub fixed_at: f64,
}

fn default_speed() -> f64 {
    RoadSpec::DEFAULT_SPEED
}

/// `[sweep] speeds`, checked with [`parse_speeds_in`] as the file is read.
fn speeds_field<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<String, D::Error> {
    use serde::de::Error;
    let s = String::deserialize(d)?;
    parse_speeds_in(&s, "[sweep] speeds").map_err(|e| D::Error::custom(e.chain_message()))?;
    Ok(s)
}

/// `entries = [[row, col, coefficient], ...]`: exactly three numbers each, `row` and `col`
/// nonnegative integers (a tuple would ignore a fourth number).
fn entries_field<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Vec<(usize, usize, f64)>, D::Error> {
    use serde::de::Error;
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    v.into_iter()
        .enumerate()
        .map(|(k, e)| match e[..] {
            [r, c, coef]
                if r >= 0.0
                    && c >= 0.0
                    && r.fract() == 0.0
                    && c.fract() == 0.0
                    && r < 1e9
                    && c < 1e9 =>
            {
                Ok((r as usize, c as usize, coef))
            }
            [r, c, _] => Err(D::Error::custom(format!(
                "entries[{k}] = [{}, {}, ..]: row and column must be integers >= 0",
                short(r),
                short(c)
            ))),
            _ => Err(D::Error::custom(format!(
                "entries[{k}] has {} numbers: give exactly three, [row, col, coefficient]",
                e.len()
            ))),
        })
        .collect()
}

/// `[structure.bounds]`: exactly `[lo, hi]` per name (a fixed-size array would ignore a
/// third number).
fn bounds_field<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<BTreeMap<String, [f64; 2]>, D::Error> {
    use serde::de::Error;
    let m = BTreeMap::<String, Vec<f64>>::deserialize(d)?;
    m.into_iter()
        .map(|(k, v)| match v[..] {
            [lo, hi] => Ok((k, [lo, hi])),
            _ => Err(D::Error::custom(format!(
                "`structure.bounds.{}` has {} numbers: give exactly two, [lo, hi]",
                clip(&k),
                v.len()
            ))),
        })
        .collect()
}

fn default_speeds() -> String {
    "5:40:1".into()
}

impl Default for SweepSection {
    fn default() -> Self {
        Self {
            speeds: default_speeds(),
            fixed_at: default_speed(),
        }
    }
}

/// `[simulate]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateSection {
    /// Duration, s (default 60; `--duration` overrides).
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Sample time, s (default 1e-3).
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Random seed (default 1).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Rattle space per axle, m (one value for every axle or one per axle), for `simulate
    /// --profile` (`--rattle-space` overrides).
    #[serde(default)]
    pub rattle_space: Option<Vec<f64>>,
}

fn default_duration() -> f64 {
    60.0
}
fn default_dt() -> f64 {
    1e-3
}
fn default_seed() -> u64 {
    1
}

impl Default for SimulateSection {
    fn default() -> Self {
        Self {
            duration: default_duration(),
            dt: default_dt(),
            seed: default_seed(),
            rattle_space: None,
        }
    }
}

/// A loaded configuration with the folder it came from (for relative `vehicle.file` paths).
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The parsed configuration.
    pub config: Config,
    /// Where it came from (`<built-in>` for the paper's problem).
    pub source: String,
    /// Folder for relative paths.
    pub dir: PathBuf,
    /// The config file, when it was loaded from one ([`load`]).
    pub path: Option<PathBuf>,
    /// Warnings about the config found while parsing it (the study adds its own,
    /// [`crate::Study::notices`]).
    pub notices: Vec<Notice>,
}

impl Loaded {
    /// Every file a study of this config reads: the config itself, `vehicle.file`,
    /// `road.profile` and the load cases' `vehicle.file` (a front end refuses to write its
    /// results over one of them).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = self.path.iter().cloned().collect();
        let file_of = |t: &toml::Table| {
            t.get("file")
                .and_then(|f| f.as_str())
                .map(|f| self.dir.join(f))
        };
        if let Some(f) = self.config.vehicle.as_ref().and_then(file_of) {
            files.push(f);
        }
        if let Some(p) = &self.config.road.profile {
            files.push(self.dir.join(p));
        }
        for point in &self.config.road.points {
            if let Some(f) = point.vehicle.as_ref().and_then(file_of) {
                files.push(f);
            }
        }
        files
    }
}

/// The name of a configuration read from standard input (`-` as the config path), in
/// messages.
pub const STDIN_SOURCE: &str = "<stdin>";

/// Whether a path argument means standard input (`-`).
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads a text input file; `what` names it in errors (`config file`, `plant file`).
pub fn read_file(path: &Path, what: &str) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {what} {}", path.display()))
}

/// Reads and parses a configuration file (relative paths in it, such as `vehicle.file` or
/// `road.profile`, are taken from its folder). [`Loaded::input_files`] lists every file the
/// study reads.
pub fn load(path: &Path) -> Result<Loaded> {
    let text = read_file(path, "config file")?;
    let mut loaded = parse_in(&text, &path.display().to_string(), path.parent())?;
    loaded.path = Some(path.to_path_buf());
    Ok(loaded)
}

/// Parses a configuration from text (`source` names it in errors; relative paths are taken
/// from `dir`, the current folder when `None`).
pub fn parse_in(text: &str, source: &str, dir: Option<&Path>) -> Result<Loaded> {
    let mut config: Config = toml::from_str(text)
        .map_err(|e| invalid!("{source}: {}", clip_message(e.to_string().trim_end())))?;
    let mut notices = Vec::new();
    check_find_stabilizing(&mut config, text, source, &mut notices)?;
    Ok(Loaded {
        config,
        source: source.into(),
        dir: dir.map_or_else(|| PathBuf::from("."), Path::to_path_buf),
        path: None,
        notices,
    })
}

/// Parses a configuration from text (`source` names it in errors; relative paths are taken
/// from the current folder).
pub fn parse(text: &str, source: &str) -> Result<Loaded> {
    parse_in(text, source, None)
}

/// `start.find_stabilizing` and `optimizer.find_stabilizing_start` (the library's key) say the
/// same thing: both given and different is an error; `optimizer.find_stabilizing_start` alone
/// is kept in `start.find_stabilizing`.
fn check_find_stabilizing(
    config: &mut Config,
    text: &str,
    source: &str,
    notices: &mut Vec<Notice>,
) -> Result<()> {
    let table = text.parse::<toml::Table>().ok();
    let optimizer = table.as_ref().and_then(|t| t.get("optimizer"));
    // Legal but suspicious: under the paper's rule the looser
    // `|dJ/dθ_i| < paper_gradient_tolerance` test stops first, so a tighter
    // `gradient_tolerance` rarely has an effect.
    if let Some(o) = optimizer {
        if o.get("stop").and_then(|v| v.as_str()) == Some("paper")
            && o.get("gradient_tolerance").is_some()
        {
            notices.push(Notice::warning(format!(
                "{source}: `optimizer.gradient_tolerance` with `stop = \"paper\"`: the \
                 paper's rule (every |dJ/dθ| < `paper_gradient_tolerance`, 1e-4) usually stops \
                 first, so it has little effect; set `paper_gradient_tolerance`, or use \
                 `stop = \"tight\"`"
            )));
        }
    }
    let given = optimizer.and_then(|o| o.get("find_stabilizing_start")?.as_bool());
    match (config.start.find_stabilizing, given) {
        (Some(a), Some(b)) if a != b => bail!(
            "{source}: `start.find_stabilizing = {a}` contradicts \
             `optimizer.find_stabilizing_start = {b}`: give one of them"
        ),
        (None, Some(b)) => {
            config.start.find_stabilizing = Some(b);
            Ok(())
        }
        _ => Ok(()),
    }
}

impl Config {
    /// Whether the driver searches a stabilizing start when the given one does not stabilize
    /// the loop: `start.find_stabilizing` (or `optimizer.find_stabilizing_start`, copied into
    /// it when the file is read), else [`StartSection::FIND_STABILIZING_DEFAULT`].
    pub fn find_stabilizing(&self) -> bool {
        self.start
            .find_stabilizing
            .unwrap_or(StartSection::FIND_STABILIZING_DEFAULT)
    }
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(bv) if bv.is_table() && v.is_table() => merge(bv, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

impl Loaded {
    /// The vehicle description: a preset with overrides merged in, a description file, or an
    /// inline description. Default: the paper's Table 2 car.
    pub fn vehicle(&self) -> Result<VehicleDescription> {
        let src = &self.source;
        let Some(table) = &self.config.vehicle else {
            return Ok(vehicle_models::preset("full-car-8dof")?);
        };
        let mut table = table.clone();
        let preset = table.remove("preset");
        let file = table.remove("file");
        let mut base: toml::Value = match (preset, file) {
            (Some(_), Some(_)) => bail!("{src}: `vehicle.preset` and `vehicle.file` are exclusive"),
            (Some(p), None) => {
                let name = p
                    .as_str()
                    .ok_or_else(|| invalid!("{src}: `vehicle.preset` must be a string"))?;
                let d = vehicle_models::preset(name)
                    .with_context(|| format!("{src}: vehicle.preset"))?;
                toml::Value::try_from(&d).context("serializing preset")?
            }
            (None, Some(f)) => {
                let rel = f
                    .as_str()
                    .ok_or_else(|| invalid!("{src}: `vehicle.file` must be a string"))?;
                let path = self.dir.join(rel);
                let text = std::fs::read_to_string(&path).with_context(|| {
                    format!("{src}: vehicle.file: cannot read {}", path.display())
                })?;
                let d = if path.extension().is_some_and(|e| e == "json") {
                    VehicleDescription::from_json_str(&text)
                } else {
                    VehicleDescription::from_toml_str(&text)
                }
                .map_err(|e| invalid!("{}: {}", path.display(), clip_message(&e.to_string())))?;
                toml::Value::try_from(&d).context("serializing vehicle")?
            }
            (None, None) => toml::Value::Table(toml::Table::new()),
        };
        merge(&mut base, toml::Value::Table(table));
        let d: VehicleDescription = base.try_into().map_err(|e: toml::de::Error| {
            let m = clip_message(e.to_string().trim_end());
            if m.contains("missing field `name`") {
                // `[vehicle.body]` etc. without `preset` or `file` is an inline description.
                invalid!(
                    "{src}: in [vehicle]: {m} (a [vehicle] without `preset` or `file` is a full \
                     description; to change a preset, add e.g. `preset = \"full-car-8dof\"`)"
                )
            } else {
                invalid!("{src}: in [vehicle]: {m}")
            }
        })?;
        d.validate().map_err(|e| match e {
            vehicle_models::VehicleError::InvalidField { field, reason } => {
                invalid!(
                    "{src}: invalid `vehicle.{field}`: {}",
                    clip_message(&reason)
                )
            }
            e => StudyError::from(e).within(format!("{src}: [vehicle]")),
        })?;
        Ok(d)
    }
}

/// [`merge`], but arrays of tables of equal length merge element by element.
fn merge_elementwise(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(bv) => merge_elementwise(bv, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (toml::Value::Array(b), toml::Value::Array(o))
            if b.len() == o.len() && o.iter().all(toml::Value::is_table) =>
        {
            for (bv, ov) in b.iter_mut().zip(o) {
                merge_elementwise(bv, ov);
            }
        }
        (b, o) => *b = o,
    }
}

impl Loaded {
    /// A load case: `base` with the overrides `over` of `field` (`road.points[i].vehicle`)
    /// merged in (see [`OperatingPoint::vehicle`]), validated. Errors name the file and field.
    pub fn vehicle_variant(
        &self,
        base: &VehicleDescription,
        over: &toml::Table,
        field: &str,
    ) -> Result<VehicleDescription> {
        let src = &self.source;
        let mut v = toml::Value::try_from(base).context("serializing vehicle")?;
        merge_elementwise(&mut v, toml::Value::Table(over.clone()));
        let d: VehicleDescription = v.try_into().map_err(|e: toml::de::Error| {
            invalid!("{src}: in [{field}]: {}", e.to_string().trim_end())
        })?;
        d.validate().map_err(|e| match e {
            vehicle_models::VehicleError::InvalidField { field: f, reason } => {
                invalid!("{src}: invalid `{field}.{f}`: {reason}")
            }
            e => StudyError::from(e).within(format!("{src}: [{field}]")),
        })?;
        Ok(d)
    }
}

/// Largest number of speeds [`parse_speeds`] accepts.
pub const MAX_SPEEDS: usize = 100_000;

/// A number as the user would write it (`30`, `12.5`, `1e-300`), never 300 digits.
pub fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A computed number for a message: 4 significant digits, plain for `1e-3 <= |v| < 1e6`
/// (`-2192.61` → `-2193`, `0.2287`), else scientific (`-2.287e-9`); never binary noise such as
/// `-2192.6099999999997`.
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

/// Longest piece of the user's input echoed in a message (`clip`).
pub const MAX_ECHO: usize = 60;

/// `text` cut to [`MAX_ECHO`] characters, with how much was left out.
pub fn clip(text: &str) -> String {
    let n = text.chars().count();
    // Already clipped (a message clipped twice keeps its first count).
    let clipped = text.ends_with(" characters)") && text.contains("… (");
    if n <= MAX_ECHO || clipped {
        text.to_string()
    } else {
        let head: String = text.chars().take(MAX_ECHO).collect();
        format!("{head}… ({n} characters)")
    }
}

/// `msg` with every span between backticks cut to [`MAX_ECHO`] characters (the quoted input
/// of an error message), the rest unchanged.
pub fn clip_quoted(msg: &str) -> String {
    msg.split('`')
        .enumerate()
        .map(|(i, p)| if i % 2 == 1 { clip(p) } else { p.to_string() })
        .collect::<Vec<_>>()
        .join("`")
}

/// A parser's message with every echoed piece of input cut to [`MAX_ECHO`] characters: the
/// spans between backticks and every line (TOML errors quote the offending line, underline it
/// and name the key: a 1 MB key made a 3 MB message).
pub fn clip_message(msg: &str) -> String {
    msg.lines()
        .map(|line| {
            let line = clip_quoted(line);
            if line.chars().count() > 4 * MAX_ECHO {
                clip(&line)
            } else {
                line
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Parses `"start:stop:step"` (inclusive of `stop` up to rounding) or a comma list, as given
/// on the command line (messages name `--speeds`); see [`parse_speeds_in`].
pub fn parse_speeds(s: &str) -> Result<Vec<f64>> {
    parse_speeds_in(s, "--speeds")
}

/// Parses `"start:stop:step"` (inclusive of `stop` up to rounding) or a comma list; `origin`
/// names where the text came from in errors (`--speeds`, or `[sweep] speeds` in FILE).
///
/// Every speed must lie in `RoadSpec::MIN_SPEED..=RoadSpec::MAX_SPEED` (0.1-200 m/s); a list
/// must not repeat a speed (each speed is one row of the tables and one point of the plots);
/// at most [`MAX_SPEEDS`].
pub fn parse_speeds_in(s: &str, origin: &str) -> Result<Vec<f64>> {
    let bad = |why: &str| {
        invalid!(
            "{origin} `{}`: {why} (use start:stop:step, e.g. 5:40:1, or a list 10,20,30)",
            clip(s)
        )
    };
    let number = |p: &str| {
        p.trim()
            .parse::<f64>()
            .map_err(|_| bad(&format!("`{}` is not a number", clip(p.trim()))))
    };
    if s.trim().is_empty() {
        return Err(bad("empty sweep"));
    }
    let (lo, hi) = (RoadSpec::MIN_SPEED, RoadSpec::MAX_SPEED);
    let speeds: Vec<f64> = if s.contains(':') {
        let parts: Vec<f64> = s.split(':').map(number).collect::<Result<_>>()?;
        let [a, b, h] = parts[..] else {
            return Err(bad("need three numbers"));
        };
        if !(h.is_finite() && h > 0.0) {
            return Err(bad(&format!(
                "step must be > 0 and finite, got {}",
                short(h)
            )));
        }
        for (what, v) in [("start", a), ("stop", b)] {
            if !v.is_finite() {
                return Err(bad(&format!("{what} must be finite, got {v}")));
            }
        }
        if b < a {
            return Err(bad(&format!(
                "need start <= stop, got start {} > stop {}",
                short(a),
                short(b)
            )));
        }
        // Count in floating point first: `(b - a) / h` may be huge or infinite.
        let count = ((b - a) / h + 1e-9).floor() + 1.0;
        if count.is_nan() || count > MAX_SPEEDS as f64 {
            return Err(bad("more than 100000 speeds"));
        }
        let n = count as usize;
        (0..n).map(|i| a + i as f64 * h).collect()
    } else {
        s.split(',').map(number).collect::<Result<_>>()?
    };
    if speeds.is_empty() {
        return Err(bad("empty sweep"));
    }
    if speeds.len() > MAX_SPEEDS {
        return Err(bad("more than 100000 speeds"));
    }
    if let Some(v) = speeds.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(bad(&format!("speed {} must be > 0", short(*v))));
    }
    if let Some(v) = speeds.iter().find(|v| !(lo..=hi).contains(*v)) {
        return Err(bad(&format!(
            "speed {} m/s is outside the plausible range {lo} to {hi} m/s",
            short(*v)
        )));
    }
    // Repeated speeds (sorted, so 100 000 speeds stay fast; a step below the rounding of
    // the start also repeats them).
    let mut order: Vec<usize> = (0..speeds.len()).collect();
    order.sort_by(|&i, &j| speeds[i].total_cmp(&speeds[j]).then(i.cmp(&j)));
    if let Some(w) = order.windows(2).find(|w| speeds[w[0]] == speeds[w[1]]) {
        return Err(bad(&format!(
            "speed {} appears twice (entries {} and {}): each speed is one row of the results",
            short(speeds[w[0]]),
            w[0] + 1,
            w[1] + 1
        )));
    }
    Ok(speeds)
}
