//! Starts at zero (issue 8). A passive full car started with zero dampers is lightly stable but
//! sits on a stationary point of the `θ²` parameterization (`∂J/∂θ_c = 2θ_c ∂J/∂c = 0`): before
//! the fix in `Problem::run` BFGS never turned the dampers on and stopped with
//! `LineSearchFailed` at J = 3629 (optimum 44.25). Zero springs and dampers give a marginal loop:
//! refused without `start.find_stabilizing`, searched (abscissa ≤ −1 first, then the default
//! target) with it. Both reach the optimum of eq. (39).

use suspension_cli::config::parse;
use suspension_cli::problem::Problem;

fn optimum(text: &str) -> (Vec<f64>, f64) {
    let l = parse(text, "start.toml").unwrap();
    let p = Problem::from_config(&l).unwrap();
    let d = p.optimize("opt", &p.theta0, &mut |_| {}).unwrap();
    let o = d.outcome.as_ref().unwrap();
    println!(
        "{text:?}: {:?} after {} iterations ({} restarts): {:?}, J = {}",
        o.termination, o.iterations, d.restarts, d.values, d.cost
    );
    assert!(o.termination.is_converged(), "{:?}", o.termination);
    (d.values.clone(), d.cost)
}

#[test]
fn zero_dampers_are_searched_and_optimized() {
    let (v_ref, j_ref) = optimum("");
    // eq. (39): kf 17358, cf 2380, kr 19181, cr 2429 (paper values, 4 digits).
    for (v, want) in v_ref.iter().zip([17358.0, 2380.0, 19181.0, 2429.0]) {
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
    // Zero springs and dampers: rigid-body modes at 0, refused without the flag.
    let l = parse(
        "[start.values]\nkf = 0.0\ncf = 0.0\nkr = 0.0\ncr = 0.0\n",
        "start.toml",
    )
    .unwrap();
    let p = Problem::from_config(&l).unwrap();
    match p.optimize("opt", &p.theta0, &mut |_| {}) {
        Ok(d) => panic!("accepted: J = {}", d.cost),
        Err(e) => {
            let e = format!("{e:#}");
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
    let plain = p.optimize("opt", &p.theta0, &mut |_| {}).unwrap();
    assert_eq!(plain.restarts, 0);

    // A coarse step tolerance stops BFGS long before the optimum.
    p.settings.step_tolerance = 0.3;
    let mut accepted = Vec::new();
    let d = p
        .optimize("opt", &p.theta0, &mut |info| accepted.push(info.cost))
        .unwrap();
    let o = d.outcome.as_ref().unwrap();
    println!(
        "restarts {}, {:?} after {} iterations, J = {} (optimum {})",
        d.restarts, o.termination, o.iterations, d.cost, plain.cost
    );
    assert!((1..=2).contains(&d.restarts), "{} restarts", d.restarts);
    // Across the restarts the accepted costs never rise (beyond the approximate-Wolfe window).
    if let Some(k) = accepted.windows(2).position(|w| w[1] > w[0] * (1.0 + 1e-9)) {
        panic!("cost rose after accepted iterate {k}: {accepted:?}");
    }
    // The observer sees each run's start and every accepted iterate.
    assert_eq!(accepted.len(), o.iterations + 1 + d.restarts);
    assert!(d.cost >= plain.cost * (1.0 - 1e-12) && d.cost <= plain.cost * 1.01);
}
