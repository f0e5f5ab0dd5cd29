//! The road seam: a track model chosen in the `RoadSpec` (shaping-filters) reaches the plant
//! with no vehicle-models code of its own.

use vehicle_models::{build_plant, preset, report, PlantSpec, RoadSpec, TwoTrackRoad};

fn spec(model: TwoTrackRoad) -> PlantSpec {
    PlantSpec {
        road: RoadSpec {
            model,
            ..RoadSpec::paper()
        },
        ..PlantSpec::default()
    }
}

#[test]
fn correlated_tracks_lower_the_roll_of_the_paper_car() {
    let car = preset("full-car-8dof").unwrap();
    let indep = build_plant(&car, &spec(TwoTrackRoad::Independent)).unwrap();
    let corr = build_plant(
        &car,
        &spec(TwoTrackRoad::Correlated {
            coherence_cutoff: 0.1,
        }),
    )
    .unwrap();
    // Two more road states (4 instead of 2), the same delays and vehicle.
    assert_eq!(corr.plant.n_states(), indep.plant.n_states() + 2);
    assert_eq!(corr.disturbance_names, ["road common", "road difference"]);
    assert_eq!(indep.disturbance_names, ["road left", "road right"]);
    let f = indep.vehicle.nominal_gain();
    let (ri, rc) = (report(&indep, &f).unwrap(), report(&corr, &f).unwrap());
    let roll = |r: &vehicle_models::Report| r.rms("roll_rate").unwrap();
    let heave = |r: &vehicle_models::Report| r.rms("heave_velocity").unwrap();
    // Coherent tracks excite roll less (the left-right difference is smaller at long
    // wavelengths) and heave more (the common part adds up); the H2 norm moves with them.
    assert!(
        roll(&rc) < 0.9 * roll(&ri),
        "{} vs {}",
        roll(&rc),
        roll(&ri)
    );
    assert!(heave(&rc) > heave(&ri), "{} vs {}", heave(&rc), heave(&ri));
    assert!((rc.h2_norm / ri.h2_norm - 1.0).abs() > 1e-3);
    // The less coherent the tracks, the closer to independent.
    let weak = build_plant(
        &car,
        &spec(TwoTrackRoad::Correlated {
            coherence_cutoff: 1e-4,
        }),
    )
    .unwrap();
    let rw = report(&weak, &f).unwrap();
    eprintln!(
        "roll-rate RMS at the nominal gain: independent {:.6e}, Ωc = 0.1: {:.6e}, Ωc = 1e-4: {:.6e} rad/s; H2 {:.6} vs {:.6}",
        roll(&ri), roll(&rc), roll(&rw), ri.h2_norm, rc.h2_norm
    );
    assert!(roll(&rc) < roll(&rw) && roll(&rw) <= roll(&ri) * 1.0001);
}

#[test]
fn the_model_deserializes_in_the_plant_spec() {
    let s: PlantSpec =
        toml::from_str("[road]\nclass = \"B\"\n[road.model.correlated]\ncoherence_cutoff = 0.1\n")
            .unwrap();
    assert_eq!(
        s,
        spec(TwoTrackRoad::Correlated {
            coherence_cutoff: 0.1
        })
    );
    let e =
        toml::from_str::<PlantSpec>("[road]\n[road.model.correlated]\ncoherence_cutoff = -0.1\n")
            .unwrap_err();
    assert!(e.to_string().contains("road.model"), "{e}");
}
