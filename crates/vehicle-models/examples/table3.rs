//! Table 3 of the paper (nominal and eq. 39 passive designs) for the Table 2 car at 30 m/s on a
//! class B road: `cargo run --release -p vehicle-models --example table3`.
use structured_h2::GainStructure;
use test_support::paper;
use vehicle_models::{build_plant, preset, report, PlantSpec, Symmetry};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plant = build_plant(&preset("full-car-8dof")?, &PlantSpec::default())?;
    let s = plant.passive_structure(Symmetry::LeftRight)?;
    let designs = [
        ("nominal", s.nominal_values.clone()),
        ("eq. (39)", paper::values(&paper::EQ39).to_vec()),
    ];
    for (label, values) in designs {
        let f = s.structure.gain(&s.structure.theta_from_values(&values)?)?;
        let r = report(&plant, &f)?;
        println!("{label}: {:?} = {values:?}", s.names());
        for row in &r.rows {
            println!("  {:<45} {:>10.4} {}", row.label, row.value, row.unit);
        }
    }
    Ok(())
}
