//! `[structure]` keys for real hardware on the passive kinds: anti-roll bars
//! (`anti_roll_bars`), seat co-design (`design_seats`) and linear ties (`[[structure.ties]]`),
//! on top of `vehicle_models::hardware`.

use crate::config::{AntiRollBars, StructureKind, StructureSection};
use crate::error::Result;
use vehicle_models::{
    add_anti_roll_bar, axle_of_label, tie_linear, LinearTie, LinearVehicle, PassiveStructure,
    VehicleDescription,
};

/// Marks every seat of `vehicle` as designed when `structure.design_seats` is set (before the
/// plants are built: a designed seat is a channel of the plant, not a passive element).
pub fn apply_design_seats(sec: &StructureSection, vehicle: &mut VehicleDescription) -> Result<()> {
    if !sec.design_seats {
        return Ok(());
    }
    if !(matches!(
        sec.kind,
        StructureKind::Passive | StructureKind::PassivePerWheel
    ) || sec.kind.uses_absolute_velocities())
    {
        bail!("`structure.design_seats` applies to the passive and skyhook kinds only");
    }
    if vehicle.seats.is_empty() {
        bail!(
            "`structure.design_seats = true` but vehicle `{}` has no seat",
            vehicle.name
        );
    }
    for s in &mut vehicle.seats {
        s.designed = true;
    }
    Ok(())
}

/// An error unless the hardware keys are absent (for the kinds they do not apply to).
pub fn reject_for_non_passive(sec: &StructureSection) -> Result<()> {
    if sec.anti_roll_bars.is_some() || !sec.ties.is_empty() {
        bail!("`structure.anti_roll_bars` and `structure.ties` apply to the passive kinds only");
    }
    if sec.tie_damping_ratio {
        bail!("`structure.tie_damping_ratio` applies to the passive kinds only");
    }
    Ok(())
}

/// `ps` with the configured anti-roll bars added (transform `transform`) and the ties applied.
pub fn extend_passive(
    sec: &StructureSection,
    vehicle: &LinearVehicle,
    mut ps: PassiveStructure,
    transform: structured_h2::Transform,
) -> Result<PassiveStructure> {
    let bars: Vec<(String, f64)> = match &sec.anti_roll_bars {
        None => Vec::new(),
        Some(AntiRollBars::Axles(v)) => v.iter().map(|a| (a.clone(), 0.0)).collect(),
        Some(AntiRollBars::Nominal(m)) => m.iter().map(|(a, &k)| (a.clone(), k)).collect(),
    };
    for (label, k) in bars {
        let field = format!("structure.anti_roll_bars.{label}");
        // A bar is a passive spring: a start outside `[0, MAX_STIFFNESS]` never moves to a
        // physical value (a start of 1e12 would stay there).
        let max = vehicle_models::ranges::MAX_STIFFNESS;
        if !(k.is_finite() && (0.0..=max).contains(&k)) {
            bail!(
                "`{field}` = {} N/m: an anti-roll bar's nominal stiffness must lie in 0 to {} N/m \
                 (a passive spring, within the plausible range of the vehicle's springs)",
                crate::config::short(k),
                crate::config::short(max)
            );
        }
        let axle = axle_of_label(vehicle, &label, &field)?;
        add_anti_roll_bar(&mut ps, vehicle, axle, k, transform, &field)?;
    }
    for (i, t) in sec.ties.iter().enumerate() {
        // `parameter = ratio · to` between passive elements: a zero ratio pins a spring or
        // damper to 0, a negative one makes it active.
        if !(t.ratio.is_finite() && t.ratio > 0.0) {
            bail!(
                "`structure.ties[{i}].ratio` = {} (`{} = ratio · {}`): a tie between passive \
                 springs or dampers needs a finite ratio > 0",
                crate::config::short(t.ratio),
                t.parameter,
                t.to
            );
        }
    }
    if !sec.ties.is_empty() {
        let ties: Vec<LinearTie> = sec
            .ties
            .iter()
            .map(|t| LinearTie {
                name: t.parameter.clone(),
                to: t.to.clone(),
                ratio: t.ratio,
            })
            .collect();
        let (s, kept) = tie_linear(&ps.structure, &ties, "structure.ties")?;
        ps = PassiveStructure {
            structure: s,
            nominal_values: kept.iter().map(|&i| ps.nominal_values[i]).collect(),
        };
    }
    Ok(ps)
}

/// One line per anti-roll bar parameter of `structure` (name `karb…`) at the physical values
/// `values`: its equivalent body roll stiffness `k_arb · t²` (N m/rad, `t` the track).
pub fn roll_stiffness_lines(
    vehicle: &LinearVehicle,
    structure: &structured_h2::LinearStructure,
    values: &[f64],
) -> Vec<String> {
    structure
        .parameters()
        .iter()
        .zip(values)
        .filter(|(p, _)| p.name.starts_with("karb"))
        .filter_map(|(p, &k)| {
            // Entries (l, 2l, +1), (l, 2r, −1), …: the first two name the pair.
            let (l, r) = match p.entries[..] {
                [(l, cl, _), (_, cr, _), ..] if cl == 2 * l && cr % 2 == 0 => (l, cr / 2),
                _ => return None,
            };
            let t = vehicle_models::bar_track(vehicle, l, r)?;
            Some(format!(
                "{}: roll stiffness k_arb t^2 = {} N m/rad (track t = {} m)",
                p.name,
                vehicle_models::format_sig(k * t * t, 6),
                vehicle_models::format_sig(t.abs(), 6)
            ))
        })
        .collect()
}
