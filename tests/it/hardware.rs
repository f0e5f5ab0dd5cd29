//! Structures for real hardware from the command line: anti-roll bars
//! (`structure.anti_roll_bars`), seat co-design (`structure.design_seats`) and linear ties
//! (`[[structure.ties]]`), inerters (a corner's `inerter`), on the shipped examples, each
//! against the plain configuration.

use crate::support::{run, stderr, stdout, tempdir, write};
use serde_json::Value;

fn json_ok(args: &[&str]) -> Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&o)))
}

fn cost(j: &Value) -> f64 {
    j["objective"]["cost"].as_f64().unwrap()
}

fn param(j: &Value, name: &str) -> f64 {
    j["parameters"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("no parameter {name} in {}", j["parameters"]))
}

/// The plain passive full car at the examples' operating point.
const PLAIN: &str = "[vehicle]\npreset = \"full-car-8dof\"\n[road]\nclass = \"B\"\nspeed = 30.0\n\
                     [structure]\nkind = \"passive\"\n";

/// Bars lower the optimum; the table prints each bar's roll stiffness `k_arb t²`; bars held at
/// 0 give the plain optimum.
#[test]
fn anti_roll_bars_example_lowers_the_cost() {
    let dir = tempdir("hardware-bars");
    let plain = write(&dir, "plain.toml", PLAIN);
    let jp = json_ok(&["optimize", &plain, "--json", "-"]);
    let cfg = "examples/anti_roll_bars.toml";
    let jb = json_ok(&["optimize", cfg, "--json", "-"]);
    assert_eq!(jb["converged"], true);
    assert!(
        cost(&jb) < cost(&jp) * (1.0 - 1e-4),
        "{} vs {}",
        cost(&jb),
        cost(&jp)
    );
    assert!(jb["parameter_units"]["karb_r"] == "N/m");
    let kr = param(&jb, "karb_r");
    assert!(kr > 0.0 && kr <= 60000.0);
    // Roll stiffness line: k_arb t², t = y_fl − y_fr of the preset.
    let car = vehicle_models::preset("full-car-8dof").unwrap();
    let t = car.corners[0].y - car.corners[1].y;
    let o = run(&["optimize", cfg]);
    let text = stdout(&o);
    let line = text
        .lines()
        .find(|l| l.starts_with("karb_r: roll stiffness"))
        .unwrap_or_else(|| panic!("no roll stiffness line in\n{text}"));
    let printed: f64 = line
        .split(" = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (printed / (kr * t * t) - 1.0).abs() < 1e-4,
        "{line} vs {kr} t = {t}"
    );

    let fixed = write(
        &dir,
        "fixed.toml",
        &format!("{PLAIN}anti_roll_bars = [\"f\", \"r\"]\nfixed = [\"karb_f\", \"karb_r\"]\n"),
    );
    let jf = json_ok(&["optimize", &fixed, "--json", "-"]);
    assert_eq!(param(&jf, "karb_f"), 0.0);
    assert!((cost(&jf) / cost(&jp) - 1.0).abs() < 1e-8);
    for k in ["kf", "cf", "kr", "cr"] {
        assert!((param(&jf, k) / param(&jp, k) - 1.0).abs() < 1e-3, "{k}");
    }
}

/// The seat at its nominal values is the passive-seat model (same cost); co-designed it lowers
/// the optimum, and its travel limit binds.
#[test]
fn seat_codesign_example_matches_the_passive_seat_and_lowers_the_cost() {
    let dir = tempdir("hardware-seat");
    let plain = write(&dir, "plain.toml", PLAIN);
    let designed = write(
        &dir,
        "designed.toml",
        &format!("{PLAIN}design_seats = true\n"),
    );
    let ep = json_ok(&["evaluate", &plain, "--json", "-"]);
    let ed = json_ok(&["evaluate", &designed, "--json", "-"]);
    assert!((cost(&ed) / cost(&ep) - 1.0).abs() < 1e-10);
    let car = vehicle_models::preset("full-car-8dof").unwrap();
    assert_eq!(param(&ed, "kp_driver"), car.seats[0].stiffness);
    assert_eq!(param(&ed, "cp_driver"), car.seats[0].damping);
    let jp = json_ok(&["optimize", &plain, "--json", "-"]);
    let j = json_ok(&["optimize", "examples/seat_codesign.toml", "--json", "-"]);
    assert_eq!(j["converged"], true);
    assert!(cost(&j) < cost(&jp) * (1.0 - 1e-3));
    let c = &j["constraints"][0];
    assert_eq!(c["output"], "seat_deflection[driver]");
    assert_eq!(c["active"], true);
    assert!((c["value"].as_f64().unwrap() / 0.008 - 1.0).abs() < 1e-6);
}

/// `cr = 0.8 cf`: `cr` is gone, and the untied structure at `cr = 0.8 cf` has the same cost.
#[test]
fn ties_example_is_the_untied_structure_on_the_tie() {
    let j = json_ok(&["optimize", "examples/ties.toml", "--json", "-"]);
    assert_eq!(j["converged"], true);
    assert!(j["parameters"].get("cr").is_none());
    let (kf, cf, kr) = (param(&j, "kf"), param(&j, "cf"), param(&j, "kr"));
    let dir = tempdir("hardware-ties");
    let untied = write(
        &dir,
        "untied.toml",
        &format!(
            "{PLAIN}[[designs]]\nname = \"tied\"\nvalues = {{ kf = {kf:e}, cf = {cf:e}, kr = {kr:e}, cr = {:e} }}\n",
            0.8 * cf
        ),
    );
    let e = json_ok(&["evaluate", &untied, "--json", "-"]);
    let designs = e.as_array().cloned().unwrap_or_else(|| vec![e.clone()]);
    let d = designs
        .iter()
        .find(|d| d["name"] == "tied")
        .unwrap_or_else(|| panic!("{e}"));
    assert!((cost(d) / cost(&j) - 1.0).abs() < 1e-9);
    // The untied optimum is lower (the tie is a restriction) or equal.
    let p = write(&dir, "plain.toml", PLAIN);
    assert!(cost(&json_ok(&["optimize", &p, "--json", "-"])) <= cost(&j) * (1.0 + 1e-9));
}

/// Misuse exits 2 and names the field.
#[test]
fn hardware_keys_reject_misuse() {
    let dir = tempdir("hardware-bad");
    for (body, needle) in [
        (
            "[vehicle]\npreset = \"half-car-pitch\"\n[structure]\nanti_roll_bars = [\"f\"]\n",
            "structure.anti_roll_bars.f",
        ),
        (
            &format!("{PLAIN}anti_roll_bars = [\"x\"]\n") as &str,
            "unknown axle `x`",
        ),
        (
            "[structure]\nkind = \"active-sof\"\nanti_roll_bars = [\"f\"]\n",
            "passive kinds only",
        ),
        (
            &format!("{PLAIN}[[structure.ties]]\nparameter = \"cx\"\nto = \"cf\"\n"),
            "structure.ties[0].parameter",
        ),
        (
            "[vehicle]\npreset = \"full-car-7dof\"\n[structure]\ndesign_seats = true\n",
            "has no seat",
        ),
    ] {
        let cfg = write(&dir, "bad.toml", body);
        let o = run(&["optimize", &cfg]);
        assert_eq!(o.status.code(), Some(2), "{body}");
        assert!(stderr(&o).contains(needle), "{body}: {}", stderr(&o));
    }
}

/// `structure.tie_damping_ratio`: the dampers follow their springs, `c_a = 2 ζ √(k_a m_a)`
/// (`m_a` = the spring's static load over g). The tied optimum, written out as plain `kf, cf,
/// kr, cr` and evaluated with the untied structure, has the same cost; it is no better than the
/// untied optimum; and the untied gradient vanishes along the tie's directions (KKT on the
/// tie: `∂J/∂k_a + ∂J/∂c_a · ζ √(m_a/k_a) = 0` per axle, `Σ_a ∂J/∂c_a · 2 √(k_a m_a) = 0`).
#[test]
fn shared_damping_ratio_from_the_config() {
    let dir = tempdir("hardware-zeta");
    let tied = write(
        &dir,
        "tied.toml",
        &format!("{PLAIN}tie_damping_ratio = true\n"),
    );
    let jt = json_ok(&["optimize", &tied, "--json", "-"]);
    assert_eq!(jt["converged"], true, "{jt}");
    let names: Vec<&str> = jt["parameters"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
    let (kf, kr, zeta) = (param(&jt, "kf"), param(&jt, "kr"), param(&jt, "zeta"));
    assert!(zeta > 0.05 && zeta < 2.0, "zeta = {zeta}");
    // m_a from the library (independent of the CLI's structure).
    let v = vehicle_models::preset("full-car-8dof")
        .unwrap()
        .build()
        .unwrap();
    let loads = vehicle_models::spring_loads(&v);
    let g = vehicle_models::GRAVITY;
    let (mf, mr) = (
        (loads[0] + loads[1]) / (2.0 * g),
        (loads[2] + loads[3]) / (2.0 * g),
    );
    let cf = 2.0 * zeta * (kf * mf).sqrt();
    let cr = 2.0 * zeta * (kr * mr).sqrt();
    let plain = write(
        &dir,
        "plain.toml",
        &format!(
            "{PLAIN}[[designs]]\nname = \"tied\"\nvalues = {{ kf = {kf:?}, cf = {cf:?}, kr = {kr:?}, cr = {cr:?} }}\n"
        ),
    );
    let je = json_ok(&["evaluate", &plain, "--json", "-"]);
    // One `[[designs]]` entry: the document is that design.
    let d = &je;
    assert_eq!(d["name"], "tied", "{je}");
    let ce = d["objective"]["cost"].as_f64().unwrap();
    assert!((ce - cost(&jt)).abs() <= 1e-9 * ce, "{ce} vs {}", cost(&jt));
    let jp = json_ok(&["optimize", &plain, "--json", "-"]);
    assert!(cost(&jp) <= cost(&jt) * (1.0 + 1e-9));
    let gr = |n: &str| d["gradient"][n].as_f64().unwrap();
    let scale = cost(&jt);
    let along_kf = (gr("kf") + gr("cf") * zeta * (mf / kf).sqrt()) * kf / scale;
    let along_kr = (gr("kr") + gr("cr") * zeta * (mr / kr).sqrt()) * kr / scale;
    let along_zeta = (gr("cf") * cf + gr("cr") * cr) / scale;
    for (what, r) in [("kf", along_kf), ("kr", along_kr), ("zeta", along_zeta)] {
        assert!(
            r.abs() < 1e-6,
            "untied gradient along the tie ({what}): {r:e}"
        );
    }
    // Not stationary without the tie: the tie binds.
    assert!(gr("cf").abs() * cf / scale > 1e-4 || gr("cr").abs() * cr / scale > 1e-4);
}

/// A tied damper cannot carry bounds or be fixed; the key applies to the passive kinds only.
#[test]
fn shared_damping_ratio_misuse_names_the_field() {
    let dir = tempdir("hardware-zeta-bad");
    for (name, extra, needle) in [
        (
            "bounds.toml",
            "tie_damping_ratio = true\n[structure.bounds]\ncf = [500.0, 5000.0]\n",
            "damper `cf`",
        ),
        (
            "fixed.toml",
            "tie_damping_ratio = true\nfixed = [\"cr\"]\n",
            "damper `cr`",
        ),
    ] {
        let cfg = write(&dir, name, &format!("{PLAIN}{extra}"));
        let o = run(&["optimize", &cfg]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("tie_damping_ratio") && e.contains(needle),
            "{name}: {e}"
        );
    }
    let cfg = write(
        &dir,
        "active.toml",
        "[structure]\nkind = \"active-sof\"\ntie_damping_ratio = true\n",
    );
    let o = run(&["optimize", &cfg]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`structure.tie_damping_ratio` applies to the passive kinds only"));
}

/// `examples/damping_ratio.toml`: the tie with a sag limit converges with the front spring on
/// its sag bound, reported (through the tie) with its source; `ζ` stays free.
#[test]
fn damping_ratio_example_reports_the_sag_bound() {
    let j = json_ok(&["optimize", "examples/damping_ratio.toml", "--json", "-"]);
    assert_eq!(j["converged"], true, "{j}");
    let bounds = j["active_bounds"].as_array().unwrap();
    assert_eq!(bounds.len(), 1, "{bounds:?}");
    assert_eq!(bounds[0]["parameter"], "kf");
    assert!(bounds[0]["source"].as_str().unwrap().contains("max_sag"));
    assert!((param(&j, "kf") / bounds[0]["bound"].as_f64().unwrap() - 1.0).abs() < 1e-6);
    assert!(param(&j, "zeta") > 0.1);
}

/// The full car with an inerter at each wheel: the parameters `bf`, `br` in kg; on the paper's
/// problem the optimal inertances are zero and the optimum is the spring–damper one.
#[test]
fn inerter_example_has_its_optimum_at_zero_inertance_on_the_papers_problem() {
    let j = json_ok(&["optimize", "examples/full_car_inerter.toml", "--json", "-"]);
    assert_eq!(j["converged"], true);
    assert_eq!(j["parameter_units"]["bf"], "kg");
    assert!(param(&j, "bf") < 1e-6 && param(&j, "br") < 1e-6, "{j}");
    let p = json_ok(&["optimize", "examples/paper_full_car.toml", "--json", "-"]);
    assert!((cost(&j) / cost(&p) - 1.0).abs() < 1e-8);
}
