//! Assembling a [`Study`] from a config: the vehicle, its operating points and plants, the
//! gain structure with its bounds and ties, the start, the settings and the constraints.

use crate::config::{Loaded, MaxSag, RoadSection, StructureKind, TransformKind};
use crate::error::{Context, Result, StudyError};
use crate::observer::Notice;
use crate::study::{
    check_plausible, matrix_from_rows, plant_at, ConstraintSpec, Point, Structure, Study,
    MAX_POINT_WEIGHT,
};
use shaping_filters::RoadSpec;
use structured_h2::{
    FullStaticOutputFeedback, GainStructure, LinearStructure, Parameter, Settings, Transform,
};
use vehicle_models::{
    hook_structure, passive_structure, rms_constraint, sag_bounds, HookDampers, OutputLimit,
    PassiveStructure, PlantSpec, Symmetry, VehicleDescription, VehiclePlant,
};

impl Study {
    /// Builds the problem a configuration describes.
    pub fn from_config(loaded: &Loaded) -> Result<Study> {
        let src = loaded.source.clone();
        let cfg = &loaded.config;
        let (vehicle, mut notices) = checked_vehicle(loaded)?;
        let base = road_base(loaded, &mut notices)?;
        let spec = PlantSpec {
            road: base.clone(),
            comfort_filter: cfg.cost.comfort_filter,
            weights: cfg.cost.weights.clone(),
            absolute_velocities: cfg.structure.kind.uses_absolute_velocities(),
        };
        let (pts, variants) = operating_points(loaded, &vehicle, &base)?;
        let points = points_with_plants(loaded, &vehicle, &spec, &pts, variants)?;
        let (structure, names, units, theta0, scales, bound_sources) =
            build_structure(loaded, &vehicle, &points).with_context(|| src.clone())?;
        let constraints = constraints(loaded, &points)?;
        check_cost_not_zero(&src, &points, &vehicle)?;
        let mut settings = settings(loaded).with_context(|| src.clone())?;
        if let Some(sc) = scales {
            settings.scaling = structured_h2::Scaling::Custom(sc);
        }
        settings.find_stabilizing_start = cfg.find_stabilizing();
        let problem = Study {
            source: src,
            vehicle,
            spec,
            points,
            structure,
            names,
            units,
            theta0,
            settings,
            constraints,
            bound_sources,
            notices,
        };
        // `[[designs]]` are checked by every study of the config, not only by those that
        // evaluate them.
        problem.designs(loaded)?;
        Ok(problem)
    }
}

/// The config's vehicle (with the designs' seats), checked with the design names and the cost
/// weights; its warnings as notices.
fn checked_vehicle(loaded: &Loaded) -> Result<(VehicleDescription, Vec<Notice>)> {
    let src = loaded.source.clone();
    let cfg = &loaded.config;
    let mut vehicle = loaded.vehicle()?;
    crate::hardware::apply_design_seats(&cfg.structure, &mut vehicle)
        .with_context(|| src.clone())?;
    for (i, d) in cfg.designs.iter().enumerate() {
        if let Some(j) = cfg.designs[..i].iter().position(|e| e.name == d.name) {
            // Tables, legends and the JSON list would show two designs under one name.
            bail!(
                "{src}: `designs[{i}].name` = `{}` repeats designs[{j}]: design names must be unique",
                d.name
            );
        }
    }
    let notices: Vec<Notice> = vehicle
        .warnings()
        .into_iter()
        .map(|w| Notice::warning(format!("{src}: vehicle: {w}")))
        .collect();
    cfg.cost.weights.validate().map_err(|e| match e {
        vehicle_models::VehicleError::InvalidField { field, reason } => {
            invalid!("{src}: invalid `cost.{field}`: {reason}")
        }
        e => StudyError::from(e).within(src.clone()),
    })?;
    Ok((vehicle, notices))
}

/// The config's road (`road.fit` checked), with a note for a two-track profile designed for
/// correlated tracks.
fn road_base(loaded: &Loaded, notices: &mut Vec<Notice>) -> Result<RoadSpec> {
    let src = &loaded.source;
    let road = &loaded.config.road;
    if road.spectrum.is_none()
        && road.profile.is_none()
        && road.fit != shaping_filters::FitOptions::default()
    {
        // It would be ignored otherwise: the paper's filter (eq. 12) is exact.
        bail!(
            "{src}: `road.fit` applies to a fitted filter, for `road.spectrum` or \
             `road.profile`; this road has neither (the class or `gr` gives the paper's \
             filter, eq. 12, exactly): remove `road.fit` or give a spectrum"
        );
    }
    let base = road.spec_in(&loaded.dir).with_context(|| src.clone())?;
    if road.profile.is_some() {
        if let (None, shaping_filters::TwoTrackRoad::Correlated { coherence_cutoff }) =
            (road.model, base.model)
        {
            notices.push(Notice::note(format!(
                "{src}: `road.profile` has two tracks: designing for correlated tracks with the fitted coherence cutoff {} cycle/m (set `road.model` to choose)",
                vehicle_models::format_sig(coherence_cutoff, 4))));
        }
    }
    Ok(base)
}

/// A vehicle variant of an operating point, with the point's name.
type Variant = (Option<String>, Option<VehicleDescription>);

/// An operating point's speed (m/s), road roughness `gr` and weight.
type PointSpec = (f64, f64, f64);

/// The operating points `(speed, gr, weight)` (the road's own without `[[road.points]]`),
/// checked, with their names and vehicle variants.
fn operating_points(
    loaded: &Loaded,
    vehicle: &VehicleDescription,
    base: &RoadSpec,
) -> Result<(Vec<PointSpec>, Vec<Variant>)> {
    let src = &loaded.source;
    let road = &loaded.config.road;
    let mut pts: Vec<PointSpec> = Vec::new();
    let mut variants: Vec<Variant> = Vec::new();
    if road.points.is_empty() {
        pts.push((base.speed, base.gr, 1.0));
        variants.push((None, None));
    } else {
        for (i, p) in road.points.iter().enumerate() {
            let at = base
                .at(p.speed, p.class, p.gr)
                .map_err(|e| point_error(src, i, e))?;
            check_point(src, road, i)?;
            pts.push((at.speed, at.gr, p.weight));
            let v = match &p.vehicle {
                Some(t) => Some(loaded.vehicle_variant(
                    vehicle,
                    t,
                    &format!("road.points[{i}].vehicle"),
                )?),
                None => None,
            };
            variants.push((p.name.clone(), v));
        }
    }
    if pts.iter().all(|p| p.2 == 0.0) {
        bail!(
            "{src}: every `road.points[].weight` is 0: the objective is identically zero; \
             give at least one point a positive weight"
        );
    }
    Ok((pts, variants))
}

/// The weight and the name of `road.points[i]`.
fn check_point(src: &str, road: &RoadSection, i: usize) -> Result<()> {
    let p = &road.points[i];
    if !(p.weight.is_finite() && p.weight >= 0.0) {
        bail!(
            "{src}: `road.points[{i}].weight` must be finite and >= 0, got {}",
            p.weight
        );
    }
    if p.weight > MAX_POINT_WEIGHT {
        bail!(
            "{src}: `road.points[{i}].weight` = {} is above the plausible range (at \
             most {MAX_POINT_WEIGHT:e}; only the ratios of the weights matter: scale \
             them all down)",
            crate::config::short(p.weight)
        );
    }
    if let Some(name) = &p.name {
        if name.trim().is_empty() {
            bail!("{src}: `road.points[{i}].name` is empty: give a name or leave it out");
        }
        if let Some(j) = road.points[..i]
            .iter()
            .position(|q| q.name.as_deref() == Some(name.as_str()))
        {
            // Tables, JSON and sweep columns are keyed by the point's name.
            bail!(
                "{src}: `road.points[{i}].name` = `{name}` repeats road.points[{j}]: \
                 point names must be unique"
            );
        }
    }
    Ok(())
}

/// The operating points with their plants.
fn points_with_plants(
    loaded: &Loaded,
    vehicle: &VehicleDescription,
    spec: &PlantSpec,
    pts: &[PointSpec],
    variants: Vec<Variant>,
) -> Result<Vec<Point>> {
    let src = &loaded.source;
    let road = &loaded.config.road;
    let mut points = Vec::with_capacity(pts.len());
    for (i, (&(speed, gr, weight), (name, variant))) in pts.iter().zip(variants).enumerate() {
        let plant =
            plant_at(variant.as_ref().unwrap_or(vehicle), spec, speed, gr).with_context(|| {
                if road.points.is_empty() {
                    src.clone()
                } else {
                    format!("{src}: road.points[{i}]")
                }
            })?;
        points.push(Point {
            weight,
            plant,
            name,
            vehicle: variant,
        });
    }
    Ok(points)
}

/// The `[[constraints]]`, each checked against every point's plant.
fn constraints(loaded: &Loaded, points: &[Point]) -> Result<Vec<ConstraintSpec>> {
    let src = &loaded.source;
    let cfg = &loaded.config;
    let mut constraints = Vec::with_capacity(cfg.constraints.len());
    for (i, c) in cfg.constraints.iter().enumerate() {
        let field = format!("constraints[{i}]");
        let limit = match (c.max, c.max_ratio) {
            (Some(v), None) => OutputLimit::Max(v),
            (None, Some(r)) => OutputLimit::MaxRatio(r),
            _ => bail!("{src}: `{field}` needs exactly one of `max` and `max_ratio`"),
        };
        for p in points {
            rms_constraint(&p.plant, 0, &c.output, limit, &field)
                .map_err(|e| invalid!("{src}: {e}"))?;
        }
        constraints.push(ConstraintSpec {
            output: c.output.clone(),
            limit,
            field,
        });
    }
    Ok(constraints)
}

/// Refuses a cost that is identically zero on the first point's plant.
fn check_cost_not_zero(src: &str, points: &[Point], vehicle: &VehicleDescription) -> Result<()> {
    // All weights zero (or only weights on outputs this vehicle lacks): J = 0 everywhere,
    // and an "optimum" would be the start.
    let p0 = &points[0].plant.plant;
    if p0.n_costs() == 0 || (p0.c1.iter().all(|&v| v == 0.0) && p0.d12.iter().all(|&v| v == 0.0)) {
        bail!(
            "{src}: every cost weight in `[cost.weights]` that applies to vehicle `{}` is 0: \
             the cost is identically zero and there is nothing to optimize or compare; give \
             at least one output a positive weight",
            vehicle.name
        );
    }
    Ok(())
}

/// A road error of `road.points[i]` naming the point's field.
fn point_error(src: &str, i: usize, e: shaping_filters::FilterError) -> StudyError {
    match e {
        shaping_filters::FilterError::InvalidRoad { field, reason } => {
            invalid!("{src}: invalid `road.points[{i}].{field}`: {reason}")
        }
        e => StudyError::from(e).within(format!("{src}: road.points[{i}]")),
    }
}

fn transform(kind: TransformKind) -> Transform {
    match kind {
        TransformKind::Free => Transform::Free,
        TransformKind::Square => Transform::Square,
        TransformKind::Fixed => Transform::Fixed,
    }
}

fn unit_of_measurement(name: &str) -> &'static str {
    if name.starts_with("dddot") {
        // A gain on a deflection acceleration is an inertance.
        "kg"
    } else if name.starts_with("ddot") || name.contains("rate") {
        "N s/m"
    } else {
        "N/m"
    }
}

/// `built` (a passive structure with its bounds and fixed parameters applied) with every damper
/// tied to its spring by one damping ratio `zeta` (`structure.tie_damping_ratio`), starting at
/// the mean damping ratio of the start values. Bounds on, or fixing, a tied damper are errors.
fn tie_damping_ratio(
    sec: &crate::config::StructureSection,
    vehicle: &vehicle_models::LinearVehicle,
    built: Built,
) -> Result<Built> {
    let (structure, names, units, theta0, _, sources) = built;
    let Structure::Linear(s) = structure else {
        bail!("`structure.tie_damping_ratio` applies to the passive kinds only");
    };
    let values = s.values(&theta0);
    let ps = vehicle_models::PassiveStructure {
        structure: s,
        nominal_values: values,
    };
    let (tied, theta) = vehicle_models::SharedDampingRatio::new(vehicle, &ps, Transform::Square)
        .context("`structure.tie_damping_ratio`")?;
    let kept: Vec<usize> = (0..tied.n_params() - 1)
        .map(|o| {
            let n = tied.param_name(o);
            names.iter().position(|m| *m == n).unwrap_or(o)
        })
        .collect();
    for (i, n) in names.iter().enumerate() {
        if kept.contains(&i) {
            continue;
        }
        if sec.bounds.contains_key(n) || sec.fixed.contains(n) {
            bail!(
                "`structure.tie_damping_ratio`: damper `{n}` follows its spring (c = 2 zeta \
                 sqrt(k m)); it cannot have `structure.bounds` or be `fixed` (bound the spring, \
                 or leave the tie out)"
            );
        }
    }
    let mut out_names: Vec<String> = kept.iter().map(|&i| names[i].clone()).collect();
    out_names.push("zeta".into());
    let mut out_units: Vec<String> = kept.iter().map(|&i| units[i].clone()).collect();
    out_units.push("-".into());
    let mut out_sources: Vec<Option<String>> = kept.iter().map(|&i| sources[i].clone()).collect();
    out_sources.push(None);
    Ok((
        Structure::DampingRatio(tied),
        out_names,
        out_units,
        theta,
        None,
        out_sources,
    ))
}

/// The gain structure of the config's `structure.kind`, with its names, units, start, scales
/// and bound sources.
fn build_structure(
    loaded: &Loaded,
    vehicle: &VehicleDescription,
    points: &[Point],
) -> Result<Built> {
    let plant = &points[0].plant;
    let sec = &loaded.config.structure;
    let (nu, ny) = (plant.plant.n_controls(), plant.plant.n_measurements());
    match sec.kind {
        StructureKind::Passive | StructureKind::PassivePerWheel => {
            let _ = vehicle;
            passive_kind(loaded, points)
        }
        StructureKind::Linear => linear_kind(loaded, nu, ny),
        StructureKind::ActiveSof => active_sof_kind(loaded, plant, nu, ny),
        StructureKind::Skyhook | StructureKind::Groundhook | StructureKind::Hybrid => {
            hook_kind(loaded, points)
        }
    }
}

/// The units of passive parameters by name: `k…` N/m, `b…` kg, the dampers (`c…`, `csky…`,
/// `cgnd…`) N s/m.
fn passive_units(names: &[String]) -> Vec<String> {
    names
        .iter()
        .map(|n| {
            if n.starts_with('k') {
                "N/m".to_string()
            } else if n.starts_with('b') {
                "kg".to_string()
            } else {
                "N s/m".to_string()
            }
        })
        .collect()
}

/// The skyhook kinds (`skyhook`, `groundhook`, `hybrid`): the passive springs and dampers per
/// axle (left = right) plus the absolute-velocity dampers `csky<axle>` and/or `cgnd<axle>`
/// ([`vehicle_models::hook_structure`]), on plants with the absolute velocity measurements.
/// Bounds, `fixed`, `start.values`, `max_sag`, anti-roll bars, ties and designed seats (which
/// keep their passive `kp_`, `cp_`) apply as for `passive`; `tie_damping_ratio` does not.
fn hook_kind(loaded: &Loaded, points: &[Point]) -> Result<Built> {
    let plant = &points[0].plant;
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    if sec.tie_damping_ratio {
        bail!("`structure.tie_damping_ratio` applies to the kinds `passive` and `passive-per-wheel` only");
    }
    if cfg.start.gain.is_some() {
        bail!("`start.gain` is only for structure kind `active-sof`");
    }
    let dampers = HookDampers {
        sky: matches!(sec.kind, StructureKind::Skyhook | StructureKind::Hybrid),
        ground: matches!(sec.kind, StructureKind::Groundhook | StructureKind::Hybrid),
    };
    let t = transform(sec.transform.unwrap_or(TransformKind::Square));
    let ps = hook_structure(plant, Symmetry::LeftRight, dampers, t)?;
    let ps = crate::hardware::extend_passive(sec, &plant.vehicle, ps, t)?;
    let units = passive_units(&ps.names());
    let sag = sag_limits(sec, points, &ps)?;
    linear_from(loaded, ps.structure, ps.nominal_values, units, sag)
}

/// A lower bound on a parameter with its source (`structure.max_sag…`), per parameter.
type SagBounds = Vec<Option<(f64, String)>>;

/// `base` with the config's start values, bounds (eq. 36) and fixed parameters applied (the
/// transforms re-applied by name).
fn linear_from(
    loaded: &Loaded,
    base: LinearStructure,
    starts: Vec<f64>,
    units: Vec<String>,
    sag: SagBounds,
) -> Result<Built> {
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    let passive = matches!(
        sec.kind,
        StructureKind::Passive | StructureKind::PassivePerWheel
    ) || sec.kind.uses_absolute_velocities();
    // Re-apply transforms: bounds (eq. 36) and fixed parameters by name.
    let names: Vec<String> = base.parameters().iter().map(|p| p.name.clone()).collect();
    for k in sec
        .bounds
        .keys()
        .chain(sec.fixed.iter())
        .chain(cfg.start.values.keys())
    {
        if !names.contains(k) {
            bail!("unknown parameter `{k}` (parameters: {})", names.join(", "));
        }
    }
    let mut values = starts;
    for (k, v) in &cfg.start.values {
        let i = names.iter().position(|n| n == k).unwrap_or_default();
        if !v.is_finite() {
            bail!("`start.values.{k}` = {v} is not finite");
        }
        check_plausible(&format!("start.values.{k}"), *v, &units[i])?;
        values[i] = *v;
    }
    let mut s =
        LinearStructure::new(base.shape().0, base.shape().1).with_offset(base.offset().clone())?;
    let mut sources = vec![None; names.len()];
    for (i, p) in base.parameters().iter().enumerate() {
        let (t, source) = param_transform(
            loaded,
            passive,
            p,
            &mut values[i],
            sag.get(i).cloned().flatten(),
        )?;
        sources[i] = source;
        s.add(p.name.clone(), t, p.entries.clone())?;
    }
    let theta0 = s.theta_from_values(&values).context("start values")?;
    Ok((Structure::Linear(s), names, units, theta0, None, sources))
}

/// The user's `structure.bounds` of parameter `name` (start value `value`), checked.
fn user_bound(
    sec: &crate::config::StructureSection,
    passive: bool,
    name: &str,
    value: f64,
) -> Result<Option<(f64, f64, String)>> {
    Ok(match sec.bounds.get(name) {
        Some(&[lo, hi]) => {
            if passive && lo < 0.0 {
                // A spring or damper of passive hardware is never negative.
                bail!(
                    "`structure.bounds.{}` = [{lo}, {hi}]: a passive spring or damper \
                     cannot be negative; give a lower bound >= 0",
                    name
                );
            }
            if !(lo.is_finite() && !hi.is_nan() && lo < hi) {
                bail!(
                    "`structure.bounds.{}` = [{lo}, {hi}]: need finite lo < hi \
                         (hi may be inf)",
                    name
                );
            }
            if !(value >= lo && value <= hi) {
                bail!(
                    "start value {} of `{}` is outside `structure.bounds` [{lo}, {hi}]",
                    value,
                    name
                );
            }
            Some((lo, hi, format!("structure.bounds.{}", name)))
        }
        None => None,
    })
}

/// The transform of parameter `p` under its bound (the user's or the sag limit's, the tighter
/// lower one) or its fixing, with the bound's source; lifts a nominal start inside the bound.
fn param_transform(
    loaded: &Loaded,
    passive: bool,
    p: &Parameter,
    value: &mut f64,
    sag: Option<(f64, String)>,
) -> Result<(Transform, Option<String>)> {
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    let mut t = p.transform;
    let mut source = None;
    let user = user_bound(sec, passive, &p.name, *value)?;
    // The tighter lower bound of the user's and the sag limit's.
    let bound = match (user, sag) {
        (None, None) => None,
        (Some(u), None) => Some(u),
        (None, Some((b, src))) => Some((b, f64::INFINITY, src)),
        (Some((lo, hi, usrc)), Some((b, src))) => {
            Some(if b > lo { (b, hi, src) } else { (lo, hi, usrc) })
        }
    };
    // A fixed parameter (`fixed = [..]` or `transform = "fixed"`) keeps its value
    // exactly: a bound is checked, never applied.
    let is_fixed = sec.fixed.contains(&p.name) || t == Transform::Fixed;
    if let (true, Some((lo, hi, src))) = (is_fixed, &bound) {
        check_fixed_within(loaded, &p.name, *value, (*lo, *hi, src))?;
    }
    if let (false, Some((lo, hi, src))) = (is_fixed, bound) {
        if lo >= hi {
            bail!(
                "`{}`: the lower bound {lo} ({src}) is not below the upper bound {hi} \
                     of `structure.bounds.{}`",
                p.name,
                p.name
            );
        }
        if *value < lo {
            if cfg.start.values.contains_key(&p.name) {
                bail!(
                    "`start.values.{}` = {} is below its lower bound {lo} ({src})",
                    p.name,
                    *value
                );
            }
            // The nominal start lifted inside the bound (10 % above it, or the
            // middle of a narrow interval): the sine map is stationary at its ends.
            *value = if hi.is_finite() {
                (1.1 * lo).min(0.5 * (lo + hi))
            } else {
                1.1 * lo
            };
        }
        t = if hi.is_finite() {
            Transform::Interval { lo, hi, alpha: 1.0 }
        } else {
            Transform::AtLeast { lo }
        };
        source = Some(src);
    }
    if is_fixed {
        t = Transform::Fixed;
        source = None;
    }
    Ok((t, source))
}

/// Refuses a fixed parameter `name` whose value lies outside its bound `(lo, hi, src)`.
fn check_fixed_within(
    loaded: &Loaded,
    name: &str,
    value: f64,
    (lo, hi, src): (f64, f64, &String),
) -> Result<()> {
    let why = if value < lo {
        Some(format!(
            "below its lower bound {} ({src})",
            vehicle_models::format_sig(lo, 6)
        ))
    } else if value > hi {
        Some(format!(
            "above its upper bound {} ({src})",
            vehicle_models::format_sig(hi, 6)
        ))
    } else {
        None
    };
    if let Some(why) = why {
        let from = if loaded.config.start.values.contains_key(name) {
            format!("`start.values.{}`", name)
        } else {
            "the vehicle's nominal value".to_string()
        };
        bail!(
            "fixed parameter `{}` = {} ({from}) is {why}: a fixed parameter keeps its \
             value; give it a value within the bound, or do not fix it",
            name,
            crate::config::short(value),
        );
    }
    Ok(())
}

/// The passive kinds (`passive`, `passive-per-wheel`): springs and dampers, with the sag
/// limits and the optional damping-ratio tie.
fn passive_kind(loaded: &Loaded, points: &[Point]) -> Result<Built> {
    let plant = &points[0].plant;
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    let sym = if sec.kind == StructureKind::Passive {
        Symmetry::LeftRight
    } else {
        Symmetry::PerWheel
    };
    let t = transform(sec.transform.unwrap_or(TransformKind::Square));
    let ps = passive_structure(&plant.vehicle, sym, t)?;
    let ps = crate::hardware::extend_passive(sec, &plant.vehicle, ps, t)?;
    let units = passive_units(&ps.names());
    if cfg.start.gain.is_some() {
        bail!("`start.gain` is only for structure kind `active-sof`");
    }
    let sag = sag_limits(sec, points, &ps)?;
    let built = linear_from(loaded, ps.structure, ps.nominal_values, units, sag)?;
    if sec.tie_damping_ratio {
        tie_damping_ratio(sec, &plant.vehicle, built)
    } else {
        Ok(built)
    }
}

/// The lower bounds of `structure.max_sag` per parameter of `ps` (the heaviest load case of
/// the points decides).
fn sag_limits(
    sec: &crate::config::StructureSection,
    points: &[Point],
    ps: &PassiveStructure,
) -> Result<SagBounds> {
    let plant = &points[0].plant;
    Ok(match &sec.max_sag {
        None => vec![None; ps.nominal_values.len()],
        Some(m) => {
            let v = &plant.vehicle;
            let na = v.n_axles();
            let per_axle = match m {
                MaxSag::All(x) => vec![*x; na],
                MaxSag::PerAxle(xs) => xs.clone(),
            };
            // The heaviest load case decides: the largest bound over the points.
            let mut b = sag_bounds(v, &ps.structure, &per_axle, "structure.max_sag")?;
            for p in &points[1..] {
                let bk = sag_bounds(
                    &p.plant.vehicle,
                    &ps.structure,
                    &per_axle,
                    "structure.max_sag",
                )?;
                for (x, y) in b.iter_mut().zip(bk) {
                    if let (Some(x), Some(y)) = (x.as_mut(), y) {
                        *x = x.max(y);
                    }
                }
            }
            b.into_iter()
                .zip(ps.structure.parameters())
                .map(|(b, p)| {
                    b.map(|lo| {
                        let axle = p.entries.first().map_or(0, |&(r, _, _)| v.channels[r].axle);
                        let label = match vehicle_models::axle_label(axle, na).as_str() {
                            "" => String::new(),
                            "f" => " front".into(),
                            "m" => " middle".into(),
                            "r" => " rear".into(),
                            l => format!(" axle {l}"),
                        };
                        (
                            lo,
                            format!(
                                "structure.max_sag{label}: {} m static deflection",
                                per_axle[axle]
                            ),
                        )
                    })
                })
                .collect()
        }
    })
}

/// The `linear` kind: the config's `[[structure.parameters]]` on an `nu x ny` gain.
fn linear_kind(loaded: &Loaded, nu: usize, ny: usize) -> Result<Built> {
    let sec = &loaded.config.structure;
    crate::hardware::reject_for_non_passive(sec)?;
    if sec.parameters.is_empty() {
        bail!("`structure.kind = \"linear\"` needs at least one `[[structure.parameters]]`");
    }
    let mut s = LinearStructure::new(nu, ny);
    let mut starts = Vec::new();
    for (i, p) in sec.parameters.iter().enumerate() {
        if p.name.trim().is_empty() {
            // Tables and JSON maps are keyed by name.
            bail!("`structure.parameters[{i}].name` is empty: every parameter needs a name");
        }
        let t = transform(p.transform.or(sec.transform).unwrap_or(TransformKind::Free));
        s.add(p.name.clone(), t, p.entries.clone())
            .with_context(|| format!("`structure.parameters[{i}]`"))?;
        starts.push(p.start);
    }
    if sec.max_sag.is_some() {
        bail!("`structure.max_sag` applies to the passive kinds only");
    }
    let units = vec!["-".to_string(); starts.len()];
    let n = starts.len();
    linear_from(loaded, s, starts, units, vec![None; n])
}

/// The `active-sof` kind: every entry of the `nu x ny` gain free, from `start.gain` or the
/// vehicle's nominal gain, scaled per column.
fn active_sof_kind(loaded: &Loaded, plant: &VehiclePlant, nu: usize, ny: usize) -> Result<Built> {
    let cfg = &loaded.config;
    let sec = &cfg.structure;
    crate::hardware::reject_for_non_passive(sec)?;
    if !sec.bounds.is_empty()
        || !sec.fixed.is_empty()
        || !cfg.start.values.is_empty()
        || sec.max_sag.is_some()
    {
        bail!("`structure.bounds`, `structure.max_sag`, `structure.fixed` and `start.values` do not apply to `active-sof`; give `start.gain`");
    }
    let s = FullStaticOutputFeedback::new(nu, ny);
    let f0 = match &cfg.start.gain {
        Some(rows) => matrix_from_rows("start.gain", rows)?,
        None => plant.vehicle.nominal_gain(),
    };
    let theta0 = s.theta_from_gain(&f0).context("`start.gain`")?;
    // Each entry scaled by the largest start entry of its column (zero entries included).
    let scales = s.column_scales(&f0).context("`start.gain`")?;
    let names: Vec<String> = (0..s.n_params()).map(|i| s.param_name(i)).collect();
    let units = (0..nu)
        .flat_map(|_| {
            plant
                .measurement_names
                .iter()
                .map(|m| unit_of_measurement(m).to_string())
        })
        .collect();
    let n = names.len();
    Ok((
        Structure::Full(s),
        names,
        units,
        theta0,
        Some(scales),
        vec![None; n],
    ))
}

fn settings(loaded: &Loaded) -> Result<Settings> {
    // Deserialized and validated as `structured_h2::Settings` when the config was parsed.
    Ok(loaded.config.optimizer.clone())
}

type Built = (
    Structure,
    Vec<String>,
    Vec<String>,
    Vec<f64>,
    Option<Vec<f64>>,
    Vec<Option<String>>,
);
