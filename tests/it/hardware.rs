//! Structures for real hardware from the command line (issue 16, part 5): anti-roll bars
//! (`structure.anti_roll_bars`), seat co-design (`structure.design_seats`) and linear ties
//! (`[[structure.ties]]`), on the shipped examples, each against the plain configuration.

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
