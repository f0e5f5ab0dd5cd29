//! Starts at zero. A passive full car started with zero dampers is lightly stable but sits on
//! a stationary point of the `θ²` parameterization (`∂J/∂θ_c = 2θ_c ∂J/∂c = 0`): plain BFGS
//! would never turn the dampers on and would stop with `LineSearchFailed` at J = 3629 (optimum
//! 44.25), so the study moves the start off it. Zero springs and dampers give a marginal loop:
//! refused with `start.find_stabilizing = false`, searched (the default) (abscissa ≤ −1 first,
//! then the default target) with it. Both reach the optimum of eq. (39).

use suspension_study::config::parse;
use suspension_study::Study as Problem;
use test_support::paper;

fn optimum(text: &str) -> (Vec<f64>, f64) {
    let l = parse(text, "start.toml").unwrap();
    let p = Problem::from_config(&l).unwrap();
    let d = p
        .optimize("opt", &p.theta0, &mut suspension_study::Silent)
        .unwrap();
    let o = d.outcome.as_ref().unwrap();
    println!(
        "{text:?}: {:?} after {} iterations ({} restarts): {:?}, J = {}",
        o.termination, o.iterations, o.restarts, d.values, d.cost
    );
    assert!(o.termination.is_converged(), "{:?}", o.termination);
    (d.values.clone(), d.cost)
}

#[test]
fn zero_dampers_are_searched_and_optimized() {
    let (v_ref, j_ref) = optimum("");
    // eq. (39) (the paper's values, 4 digits).
    for (v, want) in v_ref.iter().zip(paper::values(&paper::EQ39)) {
        assert!((v - want).abs() / want < 2e-3, "{v} vs {want}");
    }
    for start in [
        "[start]\nfind_stabilizing = true\n[start.values]\ncf = 0.0\ncr = 0.0\n",
        "[start]\nfind_stabilizing = true\n[start.values]\nkf = 0.0\ncf = 0.0\nkr = 0.0\ncr = 0.0\n",
    ] {
        let (v, j) = optimum(start);
        assert!((j - j_ref).abs() / j_ref < 1e-8, "{start}: J = {j} vs {j_ref}");
        for (a, b) in v.iter().zip(&v_ref) {
            assert!((a - b).abs() / b < 1e-4, "{start}: {v:?} vs {v_ref:?}");
        }
    }
    // Zero springs and dampers: rigid-body modes at 0, refused with `find_stabilizing = false`
    // (the CLI's default searches, as above).
    let l = parse(
        "[start]\nfind_stabilizing = false\n[start.values]\nkf = 0.0\ncf = 0.0\nkr = 0.0\ncr = 0.0\n",
        "start.toml",
    )
    .unwrap();
    let p = Problem::from_config(&l).unwrap();
    match p.optimize("opt", &p.theta0, &mut suspension_study::Silent) {
        Ok(d) => panic!("accepted: J = {}", d.cost),
        Err(e) => {
            let e = e.chain_message();
            assert!(
                e.contains("start.toml") && e.contains("find_stabilizing"),
                "{e}"
            );
        }
    }
}

/// A run that stalls (here forced by a coarse step tolerance) is restarted from where it
/// stopped, rescaled, at most twice; the counts add up and the cost never rises. With the
/// default tolerances the paper's problem never restarts.
#[test]
fn stalled_runs_are_restarted_at_most_twice() {
    let l = parse("", "start.toml").unwrap();
    let mut p = Problem::from_config(&l).unwrap();
    let plain = p
        .optimize("opt", &p.theta0, &mut suspension_study::Silent)
        .unwrap();
    assert_eq!(plain.outcome.as_ref().unwrap().restarts, 0);

    // A coarse step tolerance stops BFGS long before the optimum.
    p.settings.step_tolerance = 0.3;
    let mut accepted = Vec::new();
    let d = p
        .optimize(
            "opt",
            &p.theta0,
            &mut suspension_study::observer::OnIteration(|info: &structured_h2::IterationInfo| {
                accepted.push(info.cost)
            }),
        )
        .unwrap();
    let o = d.outcome.as_ref().unwrap();
    println!(
        "restarts {}, {:?} after {} iterations, J = {} (optimum {})",
        o.restarts, o.termination, o.iterations, d.cost, plain.cost
    );
    assert!((1..=2).contains(&o.restarts), "{} restarts", o.restarts);
    // Across the restarts the accepted costs never rise (beyond the approximate-Wolfe window).
    if let Some(k) = accepted.windows(2).position(|w| w[1] > w[0] * (1.0 + 1e-9)) {
        panic!("cost rose after accepted iterate {k}: {accepted:?}");
    }
    // The observer sees each run's start and every accepted iterate.
    assert_eq!(accepted.len(), o.iterations + 1 + o.restarts);
    assert!(d.cost >= plain.cost * (1.0 - 1e-12) && d.cost <= plain.cost * 1.01);
}

/// `suspension plant` runs the library driver too: the paper's plant exported as plant JSON,
/// its passive structure as structure JSON with every parameter starting at exactly 0, and
/// `--find-stabilizing` converge to the optimum of the config run started from zero (same
/// start search, zero-start lift and restarts), itself eq. (39).
#[test]
fn a_plant_json_started_from_zero_converges_like_the_config_run() {
    use serde_json::json;
    let rows = |m: &lti_core::nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().copied().collect())
            .collect()
    };
    let vp = vehicle_models::build_plant(
        &vehicle_models::preset("full-car-8dof").unwrap(),
        &vehicle_models::PlantSpec::default(),
    )
    .unwrap();
    let pl = &vp.plant;
    let plant = json!({
        "A": rows(&pl.a), "B1": rows(&pl.b1), "B2": rows(&pl.b2),
        "C1": rows(&pl.c1), "D12": rows(&pl.d12), "C2": rows(&pl.c2),
    });
    let ps =
        vehicle_models::passive_structure_default(&vp.vehicle, vehicle_models::Symmetry::LeftRight)
            .unwrap();
    let params: Vec<_> = ps
        .structure
        .parameters()
        .iter()
        .map(|p| {
            let entries: Vec<_> = p
                .entries
                .iter()
                .map(|&(r, c, a)| json!([r, c, a]))
                .collect();
            json!({ "name": p.name, "entries": entries, "start": 0.0, "transform": "square" })
        })
        .collect();
    let (plant_text, structure_text) = (
        plant.to_string(),
        json!({ "parameters": params }).to_string(),
    );
    let run = |settings: &structured_h2::Settings| -> suspension_study::Result<serde_json::Value> {
        use suspension_study::user_plant::{self, StructureChoice};
        let (p, pf) = user_plant::parse_plant(&plant_text, "plant.json")?;
        let choice = StructureChoice::File {
            text: &structure_text,
            source: "structure.json",
        };
        let built = user_plant::structure_for(choice, &p, &pf, "plant.json", &mut Vec::new())?;
        let r = user_plant::run(
            (p, pf),
            "plant.json",
            built,
            false,
            settings,
            &mut suspension_study::Silent,
        )?;
        Ok(user_plant::document(&r))
    };
    let mut settings = structured_h2::Settings::default();
    let refused = run(&settings).unwrap_err().chain_message();
    assert!(refused.contains("--no-find-stabilizing"), "{refused}");
    settings.find_stabilizing_start = true;
    let doc = run(&settings).unwrap();
    assert_eq!(doc["converged"], json!(true), "{doc:#}");
    assert_eq!(doc["start_searched"], json!(true), "{doc:#}");
    let (v_cfg, j_cfg) = optimum(
        "[start]\nfind_stabilizing = true\n[start.values]\nkf = 0.0\ncf = 0.0\nkr = 0.0\ncr = 0.0\n",
    );
    let h2 = doc["h2_norm"].as_f64().unwrap();
    assert!(
        (h2 * h2 - j_cfg).abs() <= 1e-8 * j_cfg,
        "J = {} vs {j_cfg}",
        h2 * h2
    );
    for (name, want) in ["kf", "cf", "kr", "cr"].iter().zip(&v_cfg) {
        let got = doc["parameters"][*name].as_f64().unwrap();
        assert!((got - want).abs() <= 1e-4 * want, "{name}: {got} vs {want}");
    }
}
