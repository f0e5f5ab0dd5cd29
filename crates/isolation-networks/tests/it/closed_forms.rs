//! Closed forms: the base-isolated mass under white ground acceleration, Warburton's TMD.

use crate::common::{cost, cost_covariance, example, param};
use structured_h2::{optimize, Evaluator, GainStructure, Settings};

#[test]
fn base_isolation_matches_closed_forms() {
    let np = example("base_isolation").plant().unwrap();
    let (m, k, c, q) = (100.0, 1.0e4, 200.0, 0.5);
    let w = f64::sqrt(k / m);
    let z = c / (2.0 * m * w);
    let cov = cost_covariance(&np, &np.theta0);
    let rel_disp = cov[(0, 0)] / np.outputs[0].weight;
    let abs_acc = cov[(1, 1)] / np.outputs[1].weight;
    let want_disp = q / (4.0 * z * w.powi(3));
    let want_acc = q * w * (1.0 + 4.0 * z * z) / (4.0 * z);
    let e1 = (rel_disp - want_disp).abs() / want_disp;
    let e2 = (abs_acc - want_acc).abs() / want_acc;
    eprintln!("base isolation: relative errors {e1:e} (displacement), {e2:e} (acceleration)");
    assert!(
        e1 < 1e-10,
        "relative displacement {rel_disp} vs {want_disp} ({e1:e})"
    );
    assert!(
        e2 < 1e-10,
        "absolute acceleration {abs_acc} vs {want_acc} ({e2:e})"
    );
    // The same through the optimizer's evaluator.
    let mut ev = Evaluator::new(&np.plant, &np.structure).unwrap();
    let j = ev.cost(&np.theta0).unwrap();
    let want = np.outputs[0].weight * want_disp + want_acc;
    assert!((j - want).abs() < 1e-10 * want, "{j} vs {want}");
}

/// Warburton (1982), white force on an undamped primary, displacement variance.
fn warburton(mu: f64) -> (f64, f64) {
    let f = (1.0 + mu / 2.0).sqrt() / (1.0 + mu);
    let z = (mu * (1.0 + 0.75 * mu) / (4.0 * (1.0 + mu) * (1.0 + mu / 2.0))).sqrt();
    (f, z)
}

#[test]
fn tmd_optimum_recovers_warburton() {
    let np = example("tmd_warburton").plant().unwrap();
    let (mu, m2) = (0.05, 0.05);
    let (ik, ic) = (param(&np, "tmd_mount.k"), param(&np, "tmd_mount.c"));
    let mut ev = Evaluator::new(&np.plant, &np.structure).unwrap();
    let out = optimize(&mut ev, &np.theta0, &Settings::default()).unwrap();
    let v = np.structure.physical_values(&out.theta);
    let w2 = (v[ik] / m2).sqrt();
    let (f, z) = (w2, v[ic] / (2.0 * m2 * w2));
    let (fw, zw) = warburton(mu);
    eprintln!(
        "Warburton μ = {mu}: optimum f = {f:.10}, ζ = {z:.10}; closed form f = {fw:.10}, ζ = {zw:.10} \
         (rel {:e}, {:e}); {:?}",
        (f - fw).abs() / fw,
        (z - zw).abs() / zw,
        out.termination
    );
    assert!((f - fw).abs() < 1e-6 * fw, "f = {f} vs Warburton {fw}");
    assert!((z - zw).abs() < 1e-6 * zw, "ζ = {z} vs Warburton {zw}");
}

/// An independent check of the formulas: a brute-force scan of J around Warburton's values has
/// its minimum at the centre.
#[test]
fn warburton_formulas_minimize_a_scan_of_the_cost() {
    let np = example("tmd_warburton").plant().unwrap();
    let (mu, m2) = (0.05, 0.05);
    let (ik, ic) = (param(&np, "tmd_mount.k"), param(&np, "tmd_mount.c"));
    let (fw, zw) = warburton(mu);
    let at = |f: f64, z: f64| {
        let mut v = np.structure.physical_values(&np.theta0);
        v[ik] = m2 * f * f;
        v[ic] = 2.0 * m2 * f * z;
        cost(&np, &np.structure.theta_from_values(&v).unwrap())
    };
    let centre = at(fw, zw);
    let mut best = (f64::INFINITY, 0, 0);
    for i in -10i32..=10 {
        for j in -10i32..=10 {
            let j_ = at(
                fw * (1.0 + 2e-3 * f64::from(i)),
                zw * (1.0 + 1e-2 * f64::from(j)),
            );
            if j_ < best.0 {
                best = (j_, i, j);
            }
        }
    }
    assert_eq!(
        (best.1, best.2),
        (0, 0),
        "scan minimum {} vs centre {centre}",
        best.0
    );
}
