//! Writes the inputs of the end-to-end benchmark (`benches/pipeline.rs`) as JSON for the scipy
//! reference (`benches/scipy_pipeline.py`): the paper's 28-state full-car plant at the speeds
//! 5..=40 m/s (class B road, Padé 4, paper weights), the passive structure (`F = Σ θ_i² E_i`)
//! with its nominal `θ0`, and the active start (nominal gain, per-column scales).
//!
//! Run: `cargo run --release -p vehicle-models --example pipeline_export > target/pipeline.json`.

use lti_core::nalgebra::DMatrix;
use serde_json::{json, Value};
use structured_h2::GainStructure;
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};

fn rows(m: &DMatrix<f64>) -> Value {
    json!((0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = preset("full-car-8dof")?;
    let mut plants = Vec::new();
    let mut first = None;
    for v in 5..=40 {
        let mut spec = PlantSpec::default();
        spec.road.speed = f64::from(v);
        let vp = build_plant(&car, &spec)?;
        let p = &vp.plant;
        plants.push(json!({
            "speed": v,
            "A": rows(&p.a), "B1": rows(&p.b1), "B2": rows(&p.b2),
            "C1": rows(&p.c1), "D12": rows(&p.d12), "C2": rows(&p.c2),
        }));
        if v == 30 {
            first = Some(vp);
        }
    }
    let vp = first.expect("30 m/s is in the sweep");
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight)?;
    let theta0 = ps.nominal_theta()?;
    let params: Vec<Value> = ps
        .structure
        .parameters()
        .iter()
        .map(|p| json!({"name": p.name, "transform": format!("{:?}", p.transform), "entries": p.entries}))
        .collect();
    let f0 = vp.vehicle.nominal_gain();
    let (nu, ny) = f0.shape();
    // One scale per column (the first row of the per-parameter scales).
    let col =
        structured_h2::FullStaticOutputFeedback::new(nu, ny).column_scales(&f0)?[..ny].to_vec();
    let out = json!({
        "plants": plants,
        "passive": {"shape": [nu, ny], "params": params, "theta0": theta0,
                    "gain0": rows(&ps.structure.gain(&theta0)?)},
        "active": {"gain0": rows(&f0), "column_scales": col},
    });
    println!("{out}");
    Ok(())
}
