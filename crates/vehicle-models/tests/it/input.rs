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
    let mut d = presets::full_car_8dof();
    d.corners[0].axle = Some(0);
    assert_eq!(err_field(&d), "corners[1] (fr).axle");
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
