//! Bad input (each error names its field) and serde round trips of the presets.

use vehicle_models::{
    build_plant, preset, presets, PlantSpec, RoadSpec, VehicleDescription, VehicleError,
    PRESET_NAMES,
};

fn field_of(e: VehicleError) -> String {
    match e {
        VehicleError::InvalidField { field, .. } => field,
        other => panic!("expected InvalidField, got {other:?}"),
    }
}

fn err_field(d: &VehicleDescription) -> String {
    field_of(d.build().unwrap_err())
}

#[test]
fn nonpositive_and_nonfinite_parameters_name_the_field() {
    let base = presets::full_car_8dof();
    let mut d = base.clone();
    d.body.mass = 0.0;
    assert_eq!(err_field(&d), "body.mass");
    let mut d = base.clone();
    d.body.roll_inertia = Some(-1.0);
    assert_eq!(err_field(&d), "body.roll_inertia");
    let mut d = base.clone();
    d.body.pitch_inertia = Some(f64::NAN);
    assert_eq!(err_field(&d), "body.pitch_inertia");
    let mut d = base.clone();
    d.corners[2].unsprung_mass = -40.0;
    assert_eq!(err_field(&d), "corners[2] (rl).unsprung_mass");
    let mut d = base.clone();
    d.corners[1].spring = f64::INFINITY;
    assert_eq!(err_field(&d), "corners[1] (fr).spring");
    let mut d = base.clone();
    d.corners[3].damper = -1.0;
    assert_eq!(err_field(&d), "corners[3] (rr).damper");
    let mut d = base.clone();
    d.corners[0].x = f64::NAN;
    assert_eq!(err_field(&d), "corners[0] (fl).x");
    let mut d = base.clone();
    d.seats[0].mass = 0.0;
    assert_eq!(err_field(&d), "seats[0] (driver).mass");
    let mut d = base.clone();
    d.seats[0].stiffness = -5.0;
    assert_eq!(err_field(&d), "seats[0] (driver).stiffness");
}

#[test]
fn corner_without_tyre_is_rejected() {
    let mut d = presets::full_car_8dof();
    d.corners[1].tyre_stiffness = 0.0;
    let e = d.build().unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("corners[1] (fr).tyre_stiffness") && msg.contains("tyre"),
        "{msg}"
    );
}

#[test]
fn missing_or_superfluous_inertias() {
    let mut d = presets::full_car_8dof();
    d.body.roll_inertia = None;
    assert_eq!(err_field(&d), "body.roll_inertia");
    let mut d = presets::full_car_8dof();
    d.body.pitch_inertia = None;
    assert_eq!(err_field(&d), "body.pitch_inertia");
    let mut d = presets::quarter_car();
    d.body.roll_inertia = Some(100.0);
    assert_eq!(err_field(&d), "body.roll_inertia");
}

#[test]
fn axle_consistency() {
    let mut d = presets::full_car_8dof();
    for (i, c) in d.corners.iter_mut().enumerate() {
        c.axle = Some(i / 2);
    }
    assert!(d.build().is_ok());
    d.corners[0].axle = Some(1);
    d.corners[2].axle = Some(0); // rear corner on the front axle: x differs
    assert!(err_field(&d).ends_with(".x"));
    // `axle` on one corner only: the message names the corner where it was written (it used to
    // name corners[1], which has none) and one that lacks it.
    let mut d = presets::full_car_8dof();
    d.corners[2].axle = Some(1);
    match d.build().unwrap_err() {
        VehicleError::InvalidField { field, reason } => {
            assert_eq!(field, "corners[2] (rl).axle");
            assert!(
                reason.contains("corners[0] (fl)") && reason.contains("1 of 4"),
                "{reason}"
            );
        }
        e => panic!("{e:?}"),
    }
    let mut d = presets::full_car_8dof();
    d.corners[1].name = "fl".into();
    assert_eq!(err_field(&d), "corners[1] (fl).name");
    let mut d = presets::full_car_8dof();
    d.corners.clear();
    assert_eq!(err_field(&d), "corners");
}

#[test]
fn bad_road_names_the_field() {
    let car = presets::full_car_8dof();
    for (road, field) in [
        (
            RoadSpec {
                speed: 0.0,
                ..RoadSpec::paper()
            },
            "road.speed",
        ),
        (
            RoadSpec {
                gr: -1.0,
                ..RoadSpec::paper()
            },
            "road.gr",
        ),
        (
            RoadSpec {
                cutoff: f64::NAN,
                ..RoadSpec::paper()
            },
            "road.cutoff",
        ),
        (
            RoadSpec {
                pade_order: 0,
                ..RoadSpec::paper()
            },
            "road.pade_order",
        ),
    ] {
        let spec = PlantSpec {
            road,
            ..PlantSpec::default()
        };
        assert_eq!(field_of(build_plant(&car, &spec).unwrap_err()), field);
    }
    let mut spec = PlantSpec::default();
    spec.weights.tyre_force = -1.0;
    assert_eq!(
        field_of(build_plant(&car, &spec).unwrap_err()),
        "weights.tyre_force"
    );
}

#[test]
fn unknown_preset_lists_valid_names() {
    let e = preset("full-car-9dof").unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("full-car-9dof"));
    for n in PRESET_NAMES {
        assert!(msg.contains(n), "{msg}");
    }
    assert_eq!(preset("paper").unwrap(), presets::full_car_8dof());
}

#[test]
fn presets_round_trip_toml_and_json() {
    for name in PRESET_NAMES {
        let d = preset(name).unwrap();
        assert_eq!(d.name, *name);
        let t = d.to_toml_string().unwrap();
        assert_eq!(
            VehicleDescription::from_toml_str(&t).unwrap(),
            d,
            "{name} TOML:\n{t}"
        );
        let j = d.to_json_string().unwrap();
        assert_eq!(
            VehicleDescription::from_json_str(&j).unwrap(),
            d,
            "{name} JSON"
        );
    }
    let s = PlantSpec::default();
    let t = toml::to_string(&s).unwrap();
    assert_eq!(toml::from_str::<PlantSpec>(&t).unwrap(), s);
}

#[test]
fn unknown_fields_are_rejected() {
    let t = presets::quarter_car().to_toml_string().unwrap();
    let bad = t.replace("unsprung_mass", "unsprung_mas");
    let e = VehicleDescription::from_toml_str(&bad).unwrap_err();
    assert!(e.to_string().contains("unsprung_mas"), "{e}");
    let bad = format!("colour = \"red\"\n{t}");
    assert!(VehicleDescription::from_toml_str(&bad)
        .unwrap_err()
        .to_string()
        .contains("colour"));
    let j = presets::quarter_car().to_json_string().unwrap();
    let bad = j.replacen("\"mass\"", "\"mass\": 1.0, \"masss\"", 1);
    let e = VehicleDescription::from_json_str(&bad).unwrap_err();
    assert!(e.to_string().contains("masss"), "{e}");
    assert!(toml::from_str::<PlantSpec>("[road]\ngr = 1e-6\nspeed = 20\nfoo = 1").is_err());
}

#[test]
fn minimal_toml_description_with_defaults() {
    let text = r#"
        name = "mine"
        [body]
        mass = 300.0
        [[corners]]
        name = "w"
        x = 0.0
        y = 0.0
        unsprung_mass = 35.0
        tyre_stiffness = 200000.0
        spring = 20000.0
        damper = 1500.0
    "#;
    let d = VehicleDescription::from_toml_str(text).unwrap();
    let v = d.build().unwrap();
    assert_eq!(v.n_dof(), 2);
    assert_eq!(v.contacts[0].track, vehicle_models::Track::Left);
    let spec: PlantSpec = toml::from_str("[road]\ngr = 16e-7\nspeed = 30.0").unwrap();
    assert_eq!(spec, PlantSpec::default());
}

#[test]
fn road_by_class_or_gr() {
    let a: PlantSpec = toml::from_str("[road]\nclass = \"b\"\nspeed = 30.0").unwrap();
    assert_eq!(a, PlantSpec::default());
    assert_eq!(
        RoadSpec::from_class(vehicle_models::RoadClass::D, 30.0).gr,
        256e-7
    );
    let both = toml::from_str::<PlantSpec>("[road]\nclass = \"b\"\ngr = 1e-6\nspeed = 30.0");
    assert!(both.unwrap_err().to_string().contains("not both"));
    let bad = toml::from_str::<PlantSpec>("[road]\ngr = 1e-6\nspeed = 0.0");
    assert!(bad.unwrap_err().to_string().contains("road.speed"));
}

#[test]
fn description_files_by_extension() {
    let dir = std::env::temp_dir().join(format!("vehicle-models-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = presets::half_car_roll();
    let t = dir.join("car.toml");
    std::fs::write(&t, d.to_toml_string().unwrap()).unwrap();
    assert_eq!(VehicleDescription::from_file(&t).unwrap(), d);
    let j = dir.join("car.json");
    std::fs::write(&j, d.to_json_string().unwrap()).unwrap();
    assert_eq!(VehicleDescription::from_file(&j).unwrap(), d);
    std::fs::write(&t, "name = 3").unwrap();
    assert!(VehicleDescription::from_file(&t)
        .unwrap_err()
        .to_string()
        .contains("car.toml"));
    let missing = VehicleDescription::from_file(dir.join("nope.toml")).unwrap_err();
    assert!(missing.to_string().contains("nope.toml"));
    std::fs::remove_dir_all(&dir).ok();
}

fn reason_of(d: &VehicleDescription) -> (String, String) {
    match d.build().unwrap_err() {
        VehicleError::InvalidField { field, reason } => (field, reason),
        other => panic!("expected InvalidField, got {other:?}"),
    }
}

/// Values far outside any vehicle (`mass = 1e300`, `spring = 1e9`) are
/// rejected at their field with the plausible range, instead of surfacing as an unstable or
/// overflowing closed loop; the presets are well inside the ranges.
#[test]
fn implausible_magnitudes_name_the_field_and_the_range() {
    use vehicle_models::ranges;
    for name in PRESET_NAMES {
        preset(name).unwrap().build().unwrap();
    }
    let base = presets::full_car_8dof();
    type Change = Box<dyn Fn(&mut VehicleDescription)>;
    let cases: Vec<(Change, &str, &str)> = vec![
        (
            Box::new(|d| d.body.mass = 1e300),
            "body.mass",
            "at most 1e6 kg",
        ),
        (
            Box::new(|d| d.body.mass = 1e-3),
            "body.mass",
            "at least 0.1 kg",
        ),
        (
            Box::new(|d| d.body.roll_inertia = Some(1e12)),
            "body.roll_inertia",
            "at most",
        ),
        (
            Box::new(|d| d.corners[1].spring = 1e9),
            "corners[1] (fr).spring",
            "at most 1e8 N/m",
        ),
        (
            Box::new(|d| d.corners[2].tyre_stiffness = 1e300),
            "corners[2] (rl).tyre_stiffness",
            "N/m",
        ),
        (
            Box::new(|d| d.corners[3].damper = 1e9),
            "corners[3] (rr).damper",
            "at most 1e7 N s/m",
        ),
        (
            Box::new(|d| d.corners[0].unsprung_mass = 1e7),
            "corners[0] (fl).unsprung_mass",
            "kg",
        ),
        (
            Box::new(|d| d.seats[0].stiffness = 1e15),
            "seats[0] (driver).stiffness",
            "N/m",
        ),
        (
            Box::new(|d| d.seats[0].y = 1e3),
            "seats[0] (driver).y",
            "at most 100 m",
        ),
    ];
    for (change, field, needle) in cases {
        let mut d = base.clone();
        change(&mut d);
        let (f, reason) = reason_of(&d);
        assert_eq!(f, field, "{reason}");
        assert!(reason.contains(needle), "{field}: {reason}");
        assert!(
            !reason.contains("00000000"),
            "{field}: a long number in {reason}"
        );
    }
    // The limits themselves are accepted.
    let mut d = presets::quarter_car();
    d.corners[0].spring = ranges::MAX_STIFFNESS;
    d.corners[0].damper = ranges::MAX_DAMPING;
    d.validate().unwrap();
}

/// A seat 50 m ahead of the axles lifts the rear wheels off the ground; the error is at the
/// seat's `x` (the reason names the wheel it lifts, corner `rl`). A body whose centre of
/// mass lies outside the axles still names a corner's `x`. Loads print without binary noise.
#[test]
fn a_seat_outside_the_axles_is_blamed_on_the_seat() {
    let mut d = presets::full_car_8dof();
    d.seats[0].x = 50.0;
    let (field, reason) = reason_of(&d);
    assert_eq!(field, "seats[0] (driver).x", "{reason}");
    assert!(
        reason.contains("x = 50 m") && reason.contains("corner rl") && reason.contains("outside"),
        "{reason}"
    );
    // The load printed has at most 6 significant digits.
    let load = reason.rsplit("static wheel load ").next().unwrap();
    let digits = load
        .chars()
        .take_while(|c| *c != ' ')
        .filter(char::is_ascii_digit)
        .count();
    assert!(digits <= 6, "{reason}");
    let mut d = presets::full_car_8dof();
    for c in d.corners.iter_mut() {
        c.x += 5.0;
    }
    let (field, reason) = reason_of(&d);
    assert!(
        field.starts_with("corners[") && field.ends_with(".x"),
        "{field}: {reason}"
    );
    assert!(reason.contains("centre of mass"), "{reason}");
}

/// Two corners at one position are rejected, naming both.
#[test]
fn two_corners_at_one_position_are_rejected() {
    let mut d = presets::full_car_8dof();
    d.corners[1].y = d.corners[0].y;
    let (field, reason) = reason_of(&d);
    assert_eq!(field, "corners[1] (fr).x");
    assert!(
        reason.contains("corners[0] (fl)") && reason.contains("same position"),
        "{reason}"
    );
}

/// A seat heavier than the body is legal but almost surely a mistake: a
/// warning naming the field (the CLI prints it on standard error); the presets have none.
#[test]
fn a_seat_heavier_than_the_body_is_warned_about() {
    for name in PRESET_NAMES {
        assert!(preset(name).unwrap().warnings().is_empty(), "{name}");
    }
    let mut d = presets::full_car_8dof();
    d.seats[0].mass = 2000.0;
    d.build().unwrap();
    let w = d.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("seats[0] (driver).mass") && w[0].contains("heavier than the body"),
        "{w:?}"
    );
}
