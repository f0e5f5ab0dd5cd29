//! Finite-difference gradient of J = ‖H‖₂² at eq. (39) (spec: about 1e-6 per N/m, N s/m).
use structured_h2::GainStructure;
use vehicle_models::{build_plant, closed_loop_h2, preset, PlantSpec, Symmetry};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let plant = build_plant(&preset("full-car-8dof")?, &PlantSpec::default())?;
    let s = plant.passive_structure(Symmetry::LeftRight)?;
    let st = s.structure.clone();
    let j = |v: &[f64]| -> f64 {
        let th: Vec<f64> = v.iter().map(|x| x.sqrt()).collect();
        let f = st.gain(&th).unwrap();
        closed_loop_h2(&plant, &f).unwrap().powi(2)
    };
    let x = test_support::paper::values(&test_support::paper::EQ39);
    println!("J = {}", j(&x));
    for i in 0..4 {
        let h = 1e-3 * x[i];
        let (mut a, mut b) = (x, x);
        a[i] += h;
        b[i] -= h;
        println!("dJ/d{} = {:.3e}", s.names()[i], (j(&a) - j(&b)) / (2.0 * h));
    }
    // Two Newton steps with a finite-difference Hessian: where is the true stationary point?
    let mut x = x.to_vec();
    for _ in 0..2 {
        let h: Vec<f64> = x.iter().map(|v| 1e-3 * v).collect();
        let mut g = nalgebra::DVector::zeros(4);
        let mut hess = nalgebra::DMatrix::zeros(4, 4);
        let j0 = j(&x);
        for i in 0..4 {
            let mut a = x.clone();
            a[i] += h[i];
            let mut b = x.clone();
            b[i] -= h[i];
            let (ja, jb) = (j(&a), j(&b));
            g[i] = (ja - jb) / (2.0 * h[i]);
            hess[(i, i)] = (ja - 2.0 * j0 + jb) / (h[i] * h[i]);
            for k in 0..i {
                let mut pp = x.clone();
                pp[i] += h[i];
                pp[k] += h[k];
                let mut pm = x.clone();
                pm[i] += h[i];
                pm[k] -= h[k];
                let mut mp = x.clone();
                mp[i] -= h[i];
                mp[k] += h[k];
                let mut mm = x.clone();
                mm[i] -= h[i];
                mm[k] -= h[k];
                let v = (j(&pp) - j(&pm) - j(&mp) + j(&mm)) / (4.0 * h[i] * h[k]);
                hess[(i, k)] = v;
                hess[(k, i)] = v;
            }
        }
        let step = hess.lu().solve(&(-&g)).unwrap();
        for i in 0..4 {
            x[i] += step[i];
        }
        println!("Newton: x = {x:?}, J = {}", j(&x));
    }
    let th: Vec<f64> = x.iter().map(|v| v.sqrt()).collect();
    let r = vehicle_models::report(&plant, &st.gain(&th)?)?;
    for row in &r.rows {
        println!("  {:<24} {:.5}", row.key, row.value);
    }
    Ok(())
}
