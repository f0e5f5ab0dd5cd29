//! Comfort points from the command line: body points with their own filters
//! and weights optimize, the tables and the JSON name every point, a `[[constraints]]` entry on a
//! point binds, and bad points are rejected with the field named.

use crate::support::{root, run, stderr, stdout, tempdir, write};
use serde_json::Value;

fn json_ok(args: &[&str]) -> Value {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("not JSON ({e}): {}", stdout(&o)))
}

/// The shipped example (a half car without seats, a Wk point over the front axle and an eq. 13
/// point at the driver's floor): both points named in `rms` and `outputs`; without its
/// constraint the front axle exceeds 0.40 m/s², with it the point sits on the limit.
#[test]
fn half_car_example_measures_two_points_and_binds_the_constraint() {
    let cfg = "examples/half_car_comfort.toml";
    let text = std::fs::read_to_string(root().join(cfg)).unwrap();
    let dir = tempdir("comfort-free");
    let free = write(
        &dir,
        "free.toml",
        text.split("[[constraints]]").next().unwrap(),
    );
    let jf = json_ok(&["optimize", &free, "--json", "-"]);
    let front_free = jf["outputs"]["comfort[front_axle]"].as_f64().unwrap();
    assert!(front_free > 0.40 * 1.05, "{front_free}");

    let j = json_ok(&["optimize", cfg, "--json", "-"]);
    assert_eq!(j["converged"], true);
    for name in ["comfort[front_axle]", "comfort[driver]"] {
        let v = j["outputs"][name].as_f64().unwrap();
        assert!(v > 0.0, "{name}");
        assert_eq!(j["rms"][name].as_f64(), Some(v), "{name}");
    }
    assert!(j["outputs"].get("seat_acceleration[body]").is_none());
    let c = &j["constraints"][0];
    assert_eq!(c["output"], "comfort[front_axle]");
    assert_eq!(c["active"], true);
    assert!(
        (c["value"].as_f64().unwrap() / 0.40 - 1.0).abs() < 1e-6,
        "{c}"
    );
    assert!(c["multiplier"].as_f64().unwrap() > 0.0);
    assert!(j["objective"]["cost"].as_f64().unwrap() > jf["objective"]["cost"].as_f64().unwrap());

    let o = run(&["optimize", cfg]);
    assert!(o.status.success());
    let t = stdout(&o);
    for word in [
        "RMS weighted vertical acceleration (front_axle, Wk)",
        "RMS weighted vertical acceleration (driver, eq. 13)",
        "comfort[front_axle]",
        "comfort[driver]",
    ] {
        assert!(t.contains(word), "table lacks {word}: {t}");
    }
}

/// A full car without seats: a Wk point at the driver's floor and a lateral Wd point at head
/// height, inline in the config; `optimize` and `evaluate` name both, the lateral point's weight
/// 0 keeps it out of J (the objective equals the same run without it).
#[test]
fn full_car_with_vertical_and_lateral_points() {
    let dir = tempdir("comfort-full");
    let base = "[vehicle]\npreset = \"full-car-7dof\"\n\
        [[vehicle.comfort_points]]\nname = \"driver_floor\"\nx = 1.0\ny = 0.35\nfilter = \"wk\"\n";
    let lateral = "[[vehicle.comfort_points]]\nname = \"head\"\ndirection = \"lateral\"\n\
        z = 0.8\nweight = 0.0\n";
    let both = write(&dir, "both.toml", &format!("{base}{lateral}"));
    let one = write(&dir, "one.toml", base);
    let j = json_ok(&["optimize", &both, "--json", "-"]);
    assert_eq!(j["converged"], true);
    for name in ["comfort[driver_floor]", "comfort[head]"] {
        assert!(j["outputs"][name].as_f64().unwrap() > 0.0, "{name}");
    }
    let j1 = json_ok(&["optimize", &one, "--json", "-"]);
    let (c, c1) = (
        j["objective"]["cost"].as_f64().unwrap(),
        j1["objective"]["cost"].as_f64().unwrap(),
    );
    assert!((c / c1 - 1.0).abs() < 1e-8, "{c} vs {c1}");
    let e = json_ok(&["evaluate", &both, "--json", "-"]);
    let text = e.to_string();
    assert!(text.contains("comfort[head]") && text.contains("comfort[driver_floor]"));
}

/// Bad comfort points: exit status 2 and the field named.
#[test]
fn bad_comfort_points_name_the_field() {
    let dir = tempdir("comfort-bad");
    let cases = [
        (
            "[vehicle]\npreset = \"half-car-pitch\"\n[[vehicle.comfort_points]]\nname = \"head\"\n\
             direction = \"lateral\"\nz = 0.8\n",
            "`vehicle.comfort_points[0] (head).direction`",
        ),
        (
            "[vehicle]\npreset = \"full-car-8dof\"\n[[vehicle.comfort_points]]\nname = \"driver\"\n",
            "`vehicle.comfort_points[0].name`: `driver` is also the name of seats[0]",
        ),
        (
            "[vehicle]\npreset = \"full-car-7dof\"\n[[vehicle.comfort_points]]\nname = \"p\"\n\
             filter = \"iso\"\n",
            "expected one of `paper`, `wk`, `wd`",
        ),
        (
            "[vehicle]\npreset = \"full-car-7dof\"\n[[vehicle.comfort_points]]\nname = \"p\"\n\
             x = 12.0\n",
            "`vehicle.comfort_points[0] (p).x`: 12 m lies outside the vehicle",
        ),
        (
            "[vehicle]\npreset = \"full-car-7dof\"\n[[vehicle.comfort_points]]\nname = \"p\"\n\
             [[constraints]]\noutput = \"comfort[q]\"\nmax = 0.5\n",
            "unknown output `comfort[q]` (outputs: comfort[p],",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let cfg = write(&dir, &format!("bad{i}.toml"), text);
        let o = run(&["optimize", &cfg]);
        assert_eq!(o.status.code(), Some(2), "{text}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(want),
            "{text}\n{}\nwanted: {want}",
            stderr(&o)
        );
    }
}
