//! Inerters at the corners: a corner's `inerter` adds a measurement `d̈` (after every
//! channel's `[d, ḋ]`) whose feedthrough from the forces is `D22 ≠ 0`; closing the loop with
//! the inerter gain `b` must give exactly the model with `b` added to the mass matrix
//! (`M + b Cdᵀ Cd`, the independent construction), for the plant, its physical outputs and the
//! road-input plant of time runs.

use lti_core::h2_norm;
use nalgebra::DMatrix;
use vehicle_models::{
    build_plant, preset, road_input_plant, LinearVehicle, PlantSpec, Symmetry, VehicleDescription,
    VehicleModel,
};

/// The paper's full car with an inerter of `front` / `rear` kg at each wheel.
fn with_inerters(front: f64, rear: f64, tyre_damping: f64) -> VehicleDescription {
    let mut d = preset("full-car-8dof").unwrap();
    for c in &mut d.corners {
        c.inerter = Some(if c.x > 0.0 { front } else { rear });
        c.tyre_damping = tyre_damping;
    }
    d
}

/// The same vehicle without inerters, their nominal inertances added to its mass matrix.
struct AddedMass(VehicleDescription);

impl VehicleModel for AddedMass {
    fn name(&self) -> String {
        "added mass".into()
    }
    fn linear_model(&self) -> vehicle_models::Result<LinearVehicle> {
        let m = self.0.build()?.with_nominal_inerters();
        let mut bare = self.0.clone();
        for c in &mut bare.corners {
            c.inerter = None;
        }
        let mut v = bare.build()?;
        v.m = m;
        Ok(v)
    }
}

fn close(what: &str, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    assert_eq!(a.shape(), b.shape(), "{what}");
    let scale = a.amax().max(b.amax()).max(1e-300);
    let err = (a - b).amax();
    assert!(
        err <= 1e-10 * scale,
        "{what}: max difference {err:e} (scale {scale:e})"
    );
}

#[test]
fn a_vehicle_without_inerters_has_no_acceleration_measurement() {
    let plant = build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap();
    assert_eq!(plant.plant.n_measurements(), 8);
    assert!(plant.plant.d22_is_zero());
    assert!(plant.plant.d21.iter().all(|&v| v == 0.0));
    assert!(plant.vehicle.inerter_channels().is_empty());
    assert_eq!(plant.vehicle.acceleration_measurement(0), None);
    let ps = plant.passive_structure(Symmetry::LeftRight).unwrap();
    assert_eq!(ps.names(), ["kf", "cf", "kr", "cr"]);
    let f = plant.vehicle.nominal_gain();
    assert_eq!(plant.effective_gain(&f).unwrap(), f);
}

#[test]
fn inerters_add_one_acceleration_measurement_per_corner() {
    let plant = build_plant(&with_inerters(150.0, 100.0, 0.0), &PlantSpec::default()).unwrap();
    let g = &plant.plant;
    assert_eq!(g.n_measurements(), 12);
    assert_eq!(
        plant.measurement_names[8..],
        ["dddot fl", "dddot fr", "dddot rl", "dddot rr"]
    );
    assert_eq!(plant.vehicle.acceleration_measurement(2), Some(10));
    // D22 = Cd M⁻¹ Bu = −Cd M⁻¹ Cdᵀ in the d̈ rows: negative definite, zero elsewhere.
    assert!(!g.d22_is_zero());
    assert!(g.d22.rows(0, 8).iter().all(|&v| v == 0.0));
    let d = g.d22.rows(8, 4).clone_owned();
    close("D22 symmetric", &d, &d.transpose());
    assert!((-&d).cholesky().is_some(), "-D22 is not positive definite");
    // The d̈ rows of C2 are the accelerations' rows of A mapped by Cd.
    let v = &plant.vehicle;
    let nq = v.n_dof();
    let acc = g.a.rows(nq, nq);
    close(
        "C2 d̈ rows",
        &g.c2.rows(8, 4).clone_owned(),
        &(&v.deflection * acc),
    );
    let ps = plant.passive_structure(Symmetry::LeftRight).unwrap();
    assert_eq!(ps.names(), ["kf", "cf", "bf", "kr", "cr", "br"]);
    assert_eq!(ps.nominal_values[2], 150.0);
    assert_eq!(ps.nominal_values[5], 100.0);
    let theta = ps.nominal_theta().unwrap();
    let gain = structured_h2::GainStructure::gain(&ps.structure, &theta).unwrap();
    close("nominal gain", &gain, &v.nominal_gain());
    let pw = plant.passive_structure(Symmetry::PerWheel).unwrap();
    assert_eq!(pw.names().len(), 12);
    assert_eq!(pw.names()[2], "bfl");
}

#[test]
fn the_inerter_gain_is_the_inertance_added_to_the_mass_matrix() {
    for tyre_damping in [0.0, 150.0] {
        let desc = with_inerters(180.0, 90.0, tyre_damping);
        let spec = PlantSpec::default();
        let plant = build_plant(&desc, &spec).unwrap();
        let reference = build_plant(&AddedMass(desc.clone()), &spec).unwrap();
        assert_eq!(reference.plant.n_measurements(), 8);
        let f = plant.vehicle.nominal_gain();
        let f_ref = reference.vehicle.nominal_gain();
        let cl = plant.plant.close_static(&f).unwrap();
        let cl_ref = reference.plant.close_static(&f_ref).unwrap();
        close("closed-loop A", cl.a(), cl_ref.a());
        close("closed-loop B", cl.b(), cl_ref.b());
        close("closed-loop C", cl.c(), cl_ref.c());
        let (h, h_ref) = (h2_norm(&cl).unwrap(), h2_norm(&cl_ref).unwrap());
        assert!(
            (h - h_ref).abs() <= 1e-10 * h_ref,
            "H2 {h} vs {h_ref} (tyre damping {tyre_damping})"
        );
        // The channel forces differ: the reference's leaves out the inerter force `b d̈`,
        // which its mass matrix carries.
        let all: Vec<usize> = (0..plant.physical.len())
            .filter(|&i| {
                !matches!(
                    plant.physical[i].kind,
                    vehicle_models::OutputKind::ActuatorForce(_)
                )
            })
            .collect();
        let p = plant.physical_closed_loop(&f, &all).unwrap();
        let p_ref = reference.physical_closed_loop(&f_ref, &all).unwrap();
        close("physical A", p.a(), p_ref.a());
        close("physical B", p.b(), p_ref.b());
        close("physical C", p.c(), p_ref.c());
        close("physical D", p.d(), p_ref.d());
        let ri = road_input_plant(&plant).unwrap().close(&f).unwrap();
        let ri_ref = road_input_plant(&reference).unwrap().close(&f_ref).unwrap();
        close("road-input A", &ri.a, &ri_ref.a);
        close("road-input B", &ri.b, &ri_ref.b);
        let rows = |m: &DMatrix<f64>| DMatrix::from_fn(all.len(), m.ncols(), |i, j| m[(all[i], j)]);
        close("road-input C", &rows(&ri.c), &rows(&ri_ref.c));
        close("road-input D", &rows(&ri.d), &rows(&ri_ref.d));
        // The nominal natural frequencies see the inerters' mass.
        assert_eq!(
            plant.vehicle.natural_frequencies_hz().unwrap(),
            reference.vehicle.natural_frequencies_hz().unwrap()
        );
    }
}

#[test]
fn a_zero_inertance_keeps_the_measurement_and_the_passive_loop() {
    let desc = with_inerters(0.0, 0.0, 0.0);
    let plant = build_plant(&desc, &PlantSpec::default()).unwrap();
    assert_eq!(plant.plant.n_measurements(), 12);
    let bare = build_plant(&preset("full-car-8dof").unwrap(), &PlantSpec::default()).unwrap();
    let cl = plant
        .plant
        .close_static(&plant.vehicle.nominal_gain())
        .unwrap();
    let cl_bare = bare
        .plant
        .close_static(&bare.vehicle.nominal_gain())
        .unwrap();
    close("A", cl.a(), cl_bare.a());
}

#[test]
fn invalid_inertances_name_the_field() {
    for (b, what) in [(-1.0, ">= 0"), (f64::NAN, ">= 0"), (1e9, "plausible")] {
        let mut desc = with_inerters(100.0, 100.0, 0.0);
        desc.corners[1].inerter = Some(b);
        let e = desc.build().unwrap_err().to_string();
        assert!(e.contains("corners[1] (fr).inerter"), "{e}");
        assert!(e.contains(what), "{e}");
    }
    let bad = DMatrix::from_element(4, 12, f64::NAN);
    let plant = build_plant(&with_inerters(1.0, 1.0, 0.0), &PlantSpec::default()).unwrap();
    assert!(plant.effective_gain(&bad).is_err());
    assert!(plant.effective_gain(&DMatrix::zeros(4, 8)).is_err());
}

#[test]
fn a_description_round_trips_its_inerters() {
    let desc = with_inerters(120.0, 80.0, 0.0);
    let text = desc.to_toml_string().unwrap();
    assert!(text.contains("inerter = 120.0"), "{text}");
    assert_eq!(VehicleDescription::from_toml_str(&text).unwrap(), desc);
    let bare = preset("full-car-8dof").unwrap().to_toml_string().unwrap();
    assert!(!bare.contains("inerter"));
}
