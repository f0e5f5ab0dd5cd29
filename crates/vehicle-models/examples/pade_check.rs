//! Nominal H2 norm of the Table 2 car against the Padé order (spec: 7.1237/7.1420/7.1451/7.1451).
use vehicle_models::{build_plant, preset, report, PlantSpec, RoadSpec};
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = preset("full-car-8dof")?;
    for n in [1, 2, 3, 4, 6, 8] {
        let spec = PlantSpec {
            road: RoadSpec {
                pade_order: n,
                ..RoadSpec::paper()
            },
            ..PlantSpec::default()
        };
        let p = build_plant(&car, &spec)?;
        let r = report(&p, &p.vehicle.nominal_gain())?;
        println!("pade {n}: h2 {:.5}", r.h2_norm);
    }
    Ok(())
}
