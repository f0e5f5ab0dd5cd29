//! Helper binary of the end-to-end benchmark (see `docs/performance.md`):
//!
//! - `pipeline_stream eval N`: `N` cost+gradient evaluations of the full car at 30 m/s (for
//!   `perf stat` instruction counts, which do not depend on the machine's load);
//! - `pipeline_stream sweep N THREADS`: a passive sweep over `N` speeds evenly spaced in 5..40
//!   m/s, split into `THREADS` contiguous chunks warm-started within each chunk, streaming one
//!   JSON line per operating point to stdout as soon as it is done (plants are built inside the
//!   loop, so memory stays flat in `N`; measure with `/usr/bin/time -v`).
//!
//! Run: `cargo run --release -p vehicle-models --example pipeline_stream -- sweep 36 2`.

use std::io::Write;
use std::sync::Mutex;
use structured_h2::{optimize, Evaluator, Settings};
use vehicle_models::{build_plant, passive_structure_default, preset, PlantSpec, Symmetry};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let car = preset("full-car-8dof")?;
    let vp = build_plant(&car, &PlantSpec::default())?;
    let ps = passive_structure_default(&vp.vehicle, Symmetry::LeftRight)?;
    let theta0 = ps.nominal_theta()?;
    match args.get(1).map(String::as_str) {
        Some("eval") => {
            let n: usize = args.get(2).map_or(Ok(1000), |s| s.parse())?;
            let mut ev = Evaluator::new(&vp.plant, &ps.structure)?;
            let mut g = vec![0.0; theta0.len()];
            let mut th = theta0.clone();
            let t = std::time::Instant::now();
            let mut acc = 0.0;
            for i in 0..n {
                th[0] = theta0[0] * (1.0 + 1e-6 * (i % 2) as f64);
                acc += ev.cost_and_gradient(&th, &mut g)?;
            }
            eprintln!(
                "{n} evaluations, {:.1} µs each (J mean {:.6})",
                t.elapsed().as_secs_f64() * 1e6 / n as f64,
                acc / n as f64
            );
        }
        Some("sweep") => {
            let n: usize = args.get(2).map_or(Ok(36), |s| s.parse())?;
            let threads: usize = args.get(3).map_or(Ok(1), |s| s.parse())?;
            let speeds: Vec<f64> = (0..n)
                .map(|i| 5.0 + 35.0 * i as f64 / (n.max(2) - 1) as f64)
                .collect();
            let out = Mutex::new(std::io::stdout());
            let t = std::time::Instant::now();
            let chunk = n.div_ceil(threads.max(1));
            std::thread::scope(|sc| {
                for part in speeds.chunks(chunk) {
                    let (car, ps, theta0, out) = (&car, &ps, &theta0, &out);
                    sc.spawn(move || {
                        let mut theta = theta0.clone();
                        let mut s = Settings::default();
                        s.record_history = false;
                        for &v in part {
                            let mut spec = PlantSpec::default();
                            spec.road.speed = v;
                            let vp = build_plant(car, &spec).expect("plant");
                            let mut ev =
                                Evaluator::new(&vp.plant, &ps.structure).expect("evaluator");
                            let o = optimize(&mut ev, &theta, &s).expect("optimize");
                            let line = serde_json::json!({
                                "speed": v, "h2_norm": o.h2_norm, "values": o.values(&ps.structure),
                                "iterations": o.iterations, "evaluations": o.evaluations,
                                "termination": format!("{:?}", o.termination),
                            });
                            writeln!(out.lock().expect("stdout"), "{line}").expect("write");
                            theta = o.theta;
                            s.initial_inverse_hessian = Some(o.inverse_hessian);
                        }
                    });
                }
            });
            let el = t.elapsed().as_secs_f64();
            eprintln!(
                "{n} speeds on {threads} thread(s): {:.1} ms, {:.0} designs/s",
                el * 1e3,
                n as f64 / el
            );
        }
        _ => eprintln!("usage: pipeline_stream eval N | sweep N THREADS"),
    }
    Ok(())
}
