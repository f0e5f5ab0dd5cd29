//! `road_input_plant`: the vehicle with the road under each contact as input. Composed with the
//! plant's own road model (`q0 = Cr xr`, `q̇0 = Cr Ar xr + Cr Br w`) it must give back the
//! plant of `build_plant` exactly, for every preset, with tyre damping, the ISO filters and
//! the correlated road, so that the two assemblies cannot drift apart.

use nalgebra::DMatrix;
use vehicle_models::{
    build_plant, preset, road_input_plant, BodyComfortPoint, ComfortDirection, ComfortFilter,
    PlantSpec, RoadSpec, TwoTrackRoad, VehicleDescription, PRESET_NAMES,
};

fn close(what: &str, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    assert_eq!(a.shape(), b.shape(), "{what}");
    let scale = a.amax().max(b.amax()).max(1.0);
    let err = (a - b).amax();
    assert!(
        err <= 1e-12 * scale,
        "{what}: max difference {err:e} (scale {scale:e})"
    );
}

fn check(desc: &VehicleDescription, spec: &PlantSpec) {
    let plant = build_plant(desc, spec).unwrap();
    let ri = road_input_plant(&plant).unwrap();
    let n = plant.plant.n_states();
    let keep = &ri.plant_states;
    let road: Vec<usize> = (0..n).filter(|i| !keep.contains(i)).collect();
    // The kept states are the mechanical and comfort-filter ones (the plant's names).
    assert!(keep.iter().all(|&i| {
        let s = &plant.state_names[i];
        s.starts_with("q ") || s.starts_with("qdot ") || s.starts_with("comfort ")
    }));
    assert!(road
        .iter()
        .all(|&i| !plant.state_names[i].starts_with("comfort ")));
    assert_eq!(keep.len() + road.len(), n);
    let sub = |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
        DMatrix::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
    };
    let all_w: Vec<usize> = (0..plant.plant.b1.ncols()).collect();
    let ar = sub(&plant.plant.a, &road, &road);
    let br = sub(&plant.plant.b1, &road, &all_w);
    // Cr from the tyre rows: F_j = kt_j (Cr_j xr − z_wheel).
    let nc = ri.n_contacts();
    let cr = DMatrix::from_fn(nc, road.len(), |j, k| {
        let row = plant
            .physical_index(&format!("tyre_force[{}]", ri.contact_names[j]))
            .unwrap();
        plant.cp[(row, road[k])] / plant.vehicle.contacts[j].tyre_stiffness
    });
    let (q0_x, q0_w) = (&cr, DMatrix::<f64>::zeros(nc, all_w.len()));
    let qd0_x = &cr * &ar;
    let qd0_w = &cr * &br;
    // The road is autonomous: no vehicle state drives it.
    assert_eq!(sub(&plant.plant.a, &road, keep).amax(), 0.0);
    close(
        "A (vehicle rows, road columns)",
        &sub(&plant.plant.a, keep, &road),
        &(&ri.b_q0 * q0_x + &ri.b_qd0 * &qd0_x),
    );
    close(
        "B1 (vehicle rows)",
        &sub(&plant.plant.b1, keep, &all_w),
        &(&ri.b_q0 * &q0_w + &ri.b_qd0 * &qd0_w),
    );
    let all_p: Vec<usize> = (0..plant.physical.len()).collect();
    close(
        "Cp (road columns)",
        &sub(&plant.cp, &all_p, &road),
        &(&ri.d_q0 * q0_x + &ri.d_qd0 * &qd0_x),
    );
    close(
        "Cp (vehicle columns)",
        &sub(&plant.cp, &all_p, keep),
        &ri.cp,
    );
    close("A (vehicle block)", &sub(&plant.plant.a, keep, keep), &ri.a);
    let ncols: Vec<usize> = (0..plant.plant.c2.nrows()).collect();
    close("C2", &sub(&plant.plant.c2, &ncols, keep), &ri.c2);
    // The plant's feedthrough from the road noise (weighted rows) is D_q̇0 Cr Br.
    let sel: Vec<usize> = (0..plant.physical.len())
        .filter(|&i| plant.physical[i].weight > 0.0)
        .collect();
    let d11 = DMatrix::from_fn(sel.len(), all_w.len(), |i, j| {
        plant.physical[sel[i]].weight * (&ri.d_qd0 * &qd0_w)[(sel[i], j)]
    });
    close("D11", &plant.plant.d11, &d11);
    // The closed loop's road columns are the open loop's.
    let f = plant.vehicle.nominal_gain();
    let cl = ri.close(&f).unwrap();
    let full = plant.plant.close_static(&f).unwrap();
    close("closed-loop A", &sub(full.a(), keep, keep), &cl.a);
    assert!(ri.close(&DMatrix::zeros(1, 1)).is_err());
}

#[test]
fn road_input_plant_composed_with_the_road_model_is_the_plant() {
    for name in PRESET_NAMES {
        let mut desc = preset(name).unwrap();
        check(&desc, &PlantSpec::default());
        // Tyre damping (q̇0 enters the wheels' accelerations and the comfort filters).
        for c in &mut desc.corners {
            c.tyre_damping = 300.0;
        }
        for filter in [ComfortFilter::Paper, ComfortFilter::Wk] {
            check(
                &desc,
                &PlantSpec {
                    comfort_filter: filter,
                    ..PlantSpec::default()
                },
            );
        }
        check(
            &desc,
            &PlantSpec {
                road: RoadSpec {
                    model: TwoTrackRoad::Correlated {
                        coherence_cutoff: 0.1,
                    },
                    ..RoadSpec::paper()
                },
                ..PlantSpec::default()
            },
        );
    }
}

/// Comfort points with their own filters (a Wk and a paper vertical point, a Wd lateral one,
/// beside the seat on the spec's filter): the filter blocks differ in size and feedthrough, so
/// a layout that assumed one filter for every point would misplace the rows.
#[test]
fn per_point_comfort_filters_compose_to_the_plant() {
    let mut desc = preset("full-car-8dof").unwrap();
    for c in &mut desc.corners {
        c.tyre_damping = 200.0;
    }
    let point = |name: &str, x: f64, y: f64, filter, direction, z| BodyComfortPoint {
        name: name.into(),
        x,
        y,
        z,
        direction,
        filter: Some(filter),
        weight: 1.0,
    };
    desc.comfort_points = vec![
        point(
            "front",
            1.0,
            0.3,
            ComfortFilter::Wk,
            ComfortDirection::Vertical,
            None,
        ),
        point(
            "rear",
            -1.2,
            -0.3,
            ComfortFilter::Paper,
            ComfortDirection::Vertical,
            None,
        ),
        point(
            "head",
            0.2,
            0.35,
            ComfortFilter::Wd,
            ComfortDirection::Lateral,
            Some(0.9),
        ),
    ];
    // A designed seat adds a channel without a contact (a `B2` column, no road column).
    let mut designed = desc.clone();
    designed.seats[0].designed = true;
    check(&designed, &PlantSpec::default());
    for filter in [ComfortFilter::Paper, ComfortFilter::Wk] {
        check(
            &desc,
            &PlantSpec {
                comfort_filter: filter,
                ..PlantSpec::default()
            },
        );
    }
}

#[test]
fn tyre_damping_shows_in_the_road_velocity_columns_only() {
    let mut desc = preset("quarter-car").unwrap();
    let plant = build_plant(&desc, &PlantSpec::default()).unwrap();
    let ri = road_input_plant(&plant).unwrap();
    assert_eq!(ri.b_qd0.amax(), 0.0);
    // Tyre force row: kt on its contact, nothing else.
    let t = plant.physical_index("tyre_force[q]").unwrap_or_else(|| {
        plant
            .physical
            .iter()
            .position(|p| p.name.starts_with("tyre_force"))
            .unwrap()
    });
    assert_eq!(ri.d_q0[(t, 0)], plant.vehicle.contacts[0].tyre_stiffness);
    desc.corners[0].tyre_damping = 500.0;
    let plant = build_plant(&desc, &PlantSpec::default()).unwrap();
    let ri = road_input_plant(&plant).unwrap();
    // The wheel's acceleration row: ct / m_wheel.
    let w = plant.vehicle.contacts[0].wheel_dof;
    let nq = plant.vehicle.n_dof();
    let mw = plant.vehicle.m[(w, w)];
    assert!((ri.b_qd0[(nq + w, 0)] - 500.0 / mw).abs() < 1e-12 * 500.0 / mw);
}
