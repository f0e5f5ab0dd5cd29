//! H2 synthesis: closed forms, agreement with the closed-loop H2 norm, the ordering of the
//! optima, first-order optimality, loop shifting for `D22 ≠ 0`, and one test per error
//! condition.

use crate::common;

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::synthesis::condition;
use lti_core::{
    h2_norm, h2_norm_squared, h2_output_feedback, h2_state_feedback, GeneralizedPlant, LtiError,
    StateSpace,
};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// The 1-DOF isolator `ẋ1 = x2 − w`, `ẋ2 = u/m`, `z = [q x1; r u]`, measured fully.
fn isolator(q: f64, r: f64, m: f64) -> GeneralizedPlant {
    GeneralizedPlant::from_eq14(
        dmatrix![0.0, 1.0; 0.0, 0.0],
        dmatrix![-1.0; 0.0],
        dmatrix![0.0; 1.0 / m],
        dmatrix![q, 0.0; 0.0, 0.0],
        dmatrix![0.0; r],
        DMatrix::identity(2, 2),
    )
    .unwrap()
}

#[test]
fn isolator_state_feedback_closed_form() {
    // X = [[q√(2qrm), qrm], [qrm, rm√(2qrm)]], F = −[q/r, √(2qm/r)], J = X11 = q√(2qrm).
    for (q, r, m) in [
        (1.0, 1.0, 1.0),
        (10.0, 0.1, 2.0),
        (1e2, 1e-3, 300.0),
        (0.5, 4.0, 0.01),
    ] {
        let sf = h2_state_feedback(&isolator(q, r, m)).unwrap();
        let s = (2.0 * q * r * m).sqrt();
        let x = dmatrix![q * s, q * r * m; q * r * m, r * m * s];
        let f = dmatrix![-q / r, -(2.0 * q * m / r).sqrt()];
        assert!(
            (&sf.x - &x).norm() <= 1e-10 * x.norm(),
            "q={q} r={r} m={m}: X {} vs {x}",
            sf.x
        );
        assert!(
            (&sf.gain - &f).norm() <= 1e-10 * f.norm(),
            "F {} vs {f}",
            sf.gain
        );
        assert!(rel(sf.cost, q * s) < 1e-10, "J {} vs {}", sf.cost, q * s);
        assert!(rel(sf.h2_norm, (q * s).sqrt()) < 1e-10);
        // Closed loop s² + √(2q/(rm)) s + q/(rm): abscissa −√(q/(2rm)).
        let ab = -(q / (2.0 * r * m)).sqrt();
        assert!(
            rel(sf.closed_loop_abscissa, ab) < 1e-8,
            "{}",
            sf.closed_loop_abscissa
        );
        assert!(sf.residual < 1e-12);
    }
}

/// `ẋ = a x + w1 + b u`, `z = [c x; ρ u]`, `y = x + θ w2`.
fn scalar_plant(a: f64, b: f64, c: f64, rho: f64, theta: f64) -> GeneralizedPlant {
    GeneralizedPlant::new(
        dmatrix![a],
        dmatrix![1.0, 0.0],
        dmatrix![b],
        dmatrix![c; 0.0],
        DMatrix::zeros(2, 2),
        dmatrix![0.0; rho],
        dmatrix![1.0],
        dmatrix![0.0, theta],
        dmatrix![0.0],
    )
    .unwrap()
}

#[test]
fn scalar_output_feedback_closed_form() {
    // X = ρ²(a + √(a² + b²c²/ρ²))/b², Y = θ²(a + √(a² + 1/θ²)), F = −bX/ρ², L = Y/θ²,
    // J = X + (b²/ρ²) X² Y = X + 2aXY + c²Y.
    for (a, b, c, rho, theta) in [
        (1.0, 1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.2, 0.1),
        (3.0, 2.0, 0.5, 1.5, 2.0),
        (0.0, 1.0, 1.0, 0.1, 0.3),
    ] {
        let p = scalar_plant(a, b, c, rho, theta);
        let of = h2_output_feedback(&p).unwrap();
        let x = rho * rho * (a + (a * a + b * b * c * c / (rho * rho)).sqrt()) / (b * b);
        let y = theta * theta * (a + (a * a + 1.0 / (theta * theta)).sqrt());
        let (f, l) = (-b * x / (rho * rho), y / (theta * theta));
        let j = x + 2.0 * a * x * y + c * c * y;
        assert!(rel(of.x[(0, 0)], x) < 1e-10, "a={a}: X {} vs {x}", of.x);
        assert!(rel(of.y[(0, 0)], y) < 1e-10, "Y {} vs {y}", of.y);
        assert!(rel(of.state_gain[(0, 0)], f) < 1e-10);
        assert!(rel(of.filter_gain[(0, 0)], l) < 1e-10);
        assert!(rel(of.cost, j) < 1e-10, "J {} vs {j}", of.cost);
        // Controller (a + bF − L, L, F, 0) and its closed loop.
        let k = &of.controller;
        assert!(rel(k.a()[(0, 0)], a + b * f - l) < 1e-10);
        let cl = p.close_dynamic(k).unwrap();
        assert!(rel(h2_norm_squared(&cl).unwrap(), j) < 1e-10);
        // Closed-loop poles a + bF and a − L.
        let ab = (a + b * f).max(a - l);
        assert!(rel(of.closed_loop_abscissa, ab) < 1e-9);
        // State feedback on the same plant: J_sf = X ≤ J.
        let sf = h2_state_feedback(&p).unwrap();
        assert!(rel(sf.cost, x) < 1e-10);
    }
}

/// A random plant with `D11 = 0`, cross terms `D12ᵀC1 ≠ 0` and `B1 D21ᵀ ≠ 0`, full-rank
/// `D12` and `D21`; `A` unstable in general.
fn random_plant(r: &mut ChaCha8Rng, n: usize, stable_a: bool) -> GeneralizedPlant {
    let nw = r.random_range(1..=3usize);
    let nu = r.random_range(1..=2usize);
    let ny = r.random_range(1..=3usize);
    let nq = r.random_range(1..=3usize);
    let a = if stable_a {
        let kind = r.random_range(0..4u32);
        common::stable(r, n, kind)
    } else {
        common::uniform(r, n, n) * 1.5
    };
    let mut c1 = DMatrix::zeros(nq + nu, n);
    c1.rows_mut(0, nq).copy_from(&common::uniform(r, nq, n));
    c1.rows_mut(nq, nu)
        .copy_from(&(common::uniform(r, nu, n) * 0.3));
    let mut d12 = DMatrix::zeros(nq + nu, nu);
    d12.rows_mut(0, nq)
        .copy_from(&(common::uniform(r, nq, nu) * 0.5));
    for i in 0..nu {
        d12[(nq + i, i)] = r.random_range(0.3..1.5);
    }
    let base = GeneralizedPlant::new(
        a,
        common::uniform(r, n, nw),
        common::uniform(r, n, nu),
        c1,
        DMatrix::zeros(nq + nu, nw),
        d12,
        common::uniform(r, ny, n),
        common::uniform(r, ny, nw) * 0.3,
        DMatrix::zeros(ny, nu),
    )
    .unwrap();
    let theta: Vec<f64> = (0..ny).map(|_| r.random_range(0.2..1.0)).collect();
    base.with_measurement_noise(&theta).unwrap()
}

fn cases() -> u64 {
    u64::from(common::proptest_cases(16))
}

#[test]
fn state_feedback_cost_is_the_closed_loop_h2_norm() {
    let mut worst = 0.0_f64;
    for seed in 0..cases() {
        let r = &mut common::rng(1000 + seed);
        let n = r.random_range(1..=6usize);
        let p = random_plant(r, n, false);
        let sf = h2_state_feedback(&p).unwrap();
        let cl = p
            .with_full_state_measurement()
            .close_static(&sf.gain)
            .unwrap();
        let j = h2_norm_squared(&cl).unwrap();
        worst = worst.max(rel(j, sf.cost));
        assert!(rel(j, sf.cost) < 1e-9, "seed {seed}: {j} vs {}", sf.cost);
        assert!(sf.closed_loop_abscissa < 0.0);
        assert!((sf.h2_norm - sf.cost.sqrt()).abs() <= 1e-15 * sf.h2_norm);
    }
    eprintln!("state feedback: worst relative gap cost vs ‖T‖₂² = {worst:e}");
}

#[test]
fn output_feedback_cost_is_the_closed_loop_h2_norm() {
    let (mut worst_dyn, mut worst_aug, mut worst_dual) = (0.0_f64, 0.0_f64, 0.0_f64);
    for seed in 0..cases() {
        let r = &mut common::rng(2000 + seed);
        let n = r.random_range(1..=6usize);
        let p = random_plant(r, n, false);
        let of = h2_output_feedback(&p).unwrap();
        let j_dyn = h2_norm_squared(&p.close_dynamic(&of.controller).unwrap()).unwrap();
        let aug = p.with_controller_states(n);
        let g = GeneralizedPlant::dynamic_as_static_gain(&of.controller);
        let j_aug = h2_norm_squared(&aug.close_static(&g).unwrap()).unwrap();
        // Dual form trace(C1 Y C1ᵀ) + trace(V Lᵀ X L).
        let v = &p.d21 * p.d21.transpose();
        let l = &of.filter_gain;
        let j_dual =
            (&p.c1 * &of.y * p.c1.transpose()).trace() + (&v * l.transpose() * &of.x * l).trace();
        worst_dyn = worst_dyn.max(rel(j_dyn, of.cost));
        worst_aug = worst_aug.max(rel(j_aug, of.cost));
        worst_dual = worst_dual.max(rel(j_dual, of.cost));
        assert!(
            rel(j_dyn, of.cost) < 1e-8,
            "seed {seed}: {j_dyn} vs {}",
            of.cost
        );
        assert!(
            rel(j_aug, of.cost) < 1e-8,
            "seed {seed}: {j_aug} vs {}",
            of.cost
        );
        assert!(
            rel(j_dual, of.cost) < 1e-8,
            "seed {seed}: {j_dual} vs {}",
            of.cost
        );
        assert!(of.closed_loop_abscissa < 0.0);
        assert!(of.residuals.0 < 1e-8 && of.residuals.1 < 1e-8);
    }
    eprintln!(
        "output feedback: worst relative gap cost vs close_dynamic {worst_dyn:e}, vs augmented \
         static {worst_aug:e}, vs dual form {worst_dual:e}"
    );
}

#[test]
fn augmented_static_gain_equals_close_dynamic() {
    // Random (non-optimal) controllers with Dk ≠ 0 on plants with D21 = 0 (finite norm)
    // and D22 ≠ 0 (the algebraic loop through both forms).
    let mut worst = 0.0_f64;
    let mut compared = 0;
    for seed in 0..cases() {
        let r = &mut common::rng(3000 + seed);
        let n = r.random_range(1..=5usize);
        let nk = r.random_range(0..=4usize);
        let mut p = random_plant(r, n, true);
        p.d21.fill(0.0);
        p.d22 = common::uniform(r, p.n_measurements(), p.n_controls()) * 0.3;
        let (nu, ny) = (p.n_controls(), p.n_measurements());
        let k = StateSpace::new(
            common::stable(r, nk, 0),
            common::uniform(r, nk, ny) * 0.2,
            common::uniform(r, nu, nk) * 0.2,
            common::uniform(r, nu, ny) * 0.2,
        )
        .unwrap();
        let cl = p.close_dynamic(&k).unwrap();
        let g = GeneralizedPlant::dynamic_as_static_gain(&k);
        let cl_aug = p.with_controller_states(nk).close_static(&g).unwrap();
        for (x, y) in [
            (cl.a(), cl_aug.a()),
            (cl.b(), cl_aug.b()),
            (cl.c(), cl_aug.c()),
            (cl.d(), cl_aug.d()),
        ] {
            assert!((x - y).norm() <= 1e-12 * x.norm().max(1.0), "seed {seed}");
        }
        let (h, h_aug) = (h2_norm(&cl).unwrap(), h2_norm(&cl_aug).unwrap());
        if h.is_finite() {
            compared += 1;
            worst = worst.max(rel(h_aug, h));
            assert!(rel(h_aug, h) < 1e-12, "seed {seed}: {h_aug} vs {h}");
        } else {
            assert_eq!(h_aug, f64::INFINITY);
        }
        // No controller states: the static loop itself.
        if nk == 0 {
            assert_eq!(cl, p.close_static(k.d()).unwrap());
        }
    }
    assert!(compared > 0);
    eprintln!(
        "augmented static vs close_dynamic: worst relative H2 gap {worst:e} ({compared} finite)"
    );
}

#[test]
fn close_dynamic_of_a_static_gain_is_close_static() {
    for seed in 0..cases() {
        let r = &mut common::rng(4000 + seed);
        let mut p = random_plant(r, 4, false);
        p.d22 = common::uniform(r, p.n_measurements(), p.n_controls()) * 0.5;
        let f = common::uniform(r, p.n_controls(), p.n_measurements());
        let k = StateSpace::gain(f.clone()).unwrap();
        assert_eq!(p.close_dynamic(&k).unwrap(), p.close_static(&f).unwrap());
    }
}

/// `u = K y` stabilizes `p` (finite cost), else `None`.
fn cost_dynamic(p: &GeneralizedPlant, k: &StateSpace) -> Option<f64> {
    let j = h2_norm_squared(&p.close_dynamic(k).ok()?).ok()?;
    j.is_finite().then_some(j)
}

#[test]
fn optimal_costs_are_ordered() {
    // J_sf ≤ J_of ≤ J(any stabilizing controller); J_sf ≤ J(any stabilizing static output
    // feedback without measurement noise), which is a state feedback u = F C2 x.
    let (mut n_dyn, mut n_sof, mut n_static_noisy) = (0, 0, 0);
    let mut min_margin = f64::INFINITY;
    for seed in 0..cases() {
        let r = &mut common::rng(5000 + seed);
        let n = r.random_range(2..=5usize);
        let p = random_plant(r, n, true);
        let (nu, ny) = (p.n_controls(), p.n_measurements());
        let sf = h2_state_feedback(&p).unwrap();
        let of = h2_output_feedback(&p).unwrap();
        assert!(sf.cost <= of.cost * (1.0 + 1e-12), "seed {seed}");
        for trial in 0..8 {
            // Random strictly proper controllers of random order, and perturbed
            // observer-based ones.
            let k = if trial % 2 == 0 {
                let nk = r.random_range(1..=n + 1);
                StateSpace::strictly_proper(
                    common::stable(r, nk, trial),
                    common::uniform(r, nk, ny) * 0.5,
                    common::uniform(r, nu, nk) * 0.5,
                )
                .unwrap()
            } else {
                let f = &of.state_gain + common::uniform(r, nu, n) * 0.3;
                let l = &of.filter_gain + common::uniform(r, n, ny) * 0.3;
                StateSpace::strictly_proper(&p.a + &p.b2 * &f - &l * &p.c2, l, f).unwrap()
            };
            if let Some(j) = cost_dynamic(&p, &k) {
                n_dyn += 1;
                min_margin = min_margin.min(j / of.cost - 1.0);
                assert!(
                    j >= of.cost * (1.0 - 1e-10),
                    "seed {seed}: {j} < {}",
                    of.cost
                );
            }
            // Static output feedback: infinite with measurement noise (D12 F D21 ≠ 0) ...
            let f = common::uniform(r, nu, ny) * 0.3;
            let cl = p.close_static(&f).unwrap();
            if cl.is_stable().unwrap() {
                n_static_noisy += 1;
                assert_eq!(h2_norm_squared(&cl).unwrap(), f64::INFINITY);
            }
            // ... and at least J_sf on the noise-free plant.
            let mut quiet = p.clone();
            quiet.d21.fill(0.0);
            let j = h2_norm_squared(&quiet.close_static(&f).unwrap()).unwrap();
            if j.is_finite() {
                n_sof += 1;
                assert!(
                    j >= sf.cost * (1.0 - 1e-10),
                    "seed {seed}: SOF {j} < {}",
                    sf.cost
                );
            }
        }
    }
    assert!(n_dyn > 0 && n_sof > 0 && n_static_noisy > 0);
    eprintln!(
        "ordering: {n_dyn} stabilizing dynamic controllers (smallest J/J_of - 1 = \
         {min_margin:e}), {n_sof} static output feedbacks, {n_static_noisy} noisy static (inf)"
    );
}

/// First-order optimality along one direction: `J(h) = J(x0 + h d)` with `J(0) = j0`.
/// The step is halved from `h0` until the curvature term `c = J(h) + J(−h) − 2 j0` is below
/// `1e-6 j0` (the quadratic regime). With the central-difference slope `g = (J(h) − J(−h)) / 2h`
/// and curvature `a = c / 2h²`, the quadratic model's minimum along `d` lies `g² / 4a` below
/// `j0`; returns that possible improvement relative to `j0`, `(J(h) − J(−h))² / (8 c j0)`
/// (zero at a stationary point up to rounding and the cubic term, independent of `h`
/// elsewhere), after checking `c > 0` and, when `at_minimum`, `J(±h) ≥ j0`.
fn stationarity(j0: f64, j: impl Fn(f64) -> f64, h0: f64, at_minimum: bool, what: &str) -> f64 {
    let mut h = h0;
    for _ in 0..60 {
        let (jp, jm) = (j(h), j(-h));
        let c = jp + jm - 2.0 * j0;
        if c <= 1e-6 * j0 {
            assert!(
                c > 1e-12 * j0,
                "{what}: curvature {c:e} at h = {h:e} (J0 = {j0})"
            );
            assert!(
                !at_minimum || (jp >= j0 && jm >= j0),
                "{what}: J({h:e}) = {jp}, J(-h) = {jm} < {j0}"
            );
            return (jp - jm).powi(2) / (8.0 * c * j0);
        }
        h *= 0.5;
    }
    panic!("{what}: no quadratic regime down to h = {h:e}");
}

#[test]
fn state_feedback_gain_is_stationary_and_minimal() {
    let mut worst = 0.0_f64;
    for seed in 0..cases() {
        let r = &mut common::rng(6000 + seed);
        let n = r.random_range(1..=5usize);
        let p = random_plant(r, n, false);
        let sf = h2_state_feedback(&p).unwrap();
        let full = p.with_full_state_measurement();
        let j = |f: &DMatrix<f64>| h2_norm_squared(&full.close_static(f).unwrap()).unwrap();
        let j0 = j(&sf.gain);
        for _ in 0..3 {
            let mut dir = common::uniform(r, p.n_controls(), n);
            dir /= dir.norm();
            let h0 = 1e-2 * sf.gain.norm().max(1.0);
            let what = format!("seed {seed}");
            let ratio = stationarity(j0, |h| j(&(&sf.gain + &dir * h)), h0, true, &what);
            worst = worst.max(ratio);
            assert!(
                ratio < 1e-9,
                "{what}: possible relative improvement {ratio:e}"
            );
        }
    }
    eprintln!("state feedback: worst possible relative improvement along a direction {worst:e}");
}

#[test]
fn output_feedback_controller_is_stationary_and_minimal() {
    let (mut worst, mut least_away) = (0.0_f64, f64::INFINITY);
    for seed in 0..cases() {
        let r = &mut common::rng(7000 + seed);
        let n = r.random_range(1..=4usize);
        let p = random_plant(r, n, false);
        let of = h2_output_feedback(&p).unwrap();
        let (ak, bk, ck, _) = of.controller.clone().into_parts();
        for _ in 0..3 {
            let (da, db, dc) = (
                common::uniform(r, n, n),
                common::uniform(r, n, bk.ncols()),
                common::uniform(r, ck.nrows(), n),
            );
            let size = (da.norm_squared() + db.norm_squared() + dc.norm_squared()).sqrt();
            let j = |h: f64| {
                let s = h / size;
                let k = StateSpace::strictly_proper(&ak + &da * s, &bk + &db * s, &ck + &dc * s)
                    .unwrap();
                cost_dynamic(&p, &k).unwrap_or(f64::INFINITY)
            };
            let h0 = 1e-2 * (ak.norm() + bk.norm() + ck.norm()).max(1.0);
            let what = format!("seed {seed}");
            let ratio = stationarity(of.cost, j, h0, true, &what);
            worst = worst.max(ratio);
            assert!(
                ratio < 1e-9,
                "{what}: possible relative improvement {ratio:e}"
            );
            // The same measure off the optimum, at δ along d with J(δ) ≈ J0 (1 + 1e-6): there
            // it finds (about) that excess again.
            let probe = h0 * 1e-3;
            let delta = probe * (1e-6 * of.cost / (j(probe) - of.cost).max(1e-300)).sqrt();
            let off = j(delta);
            let away = stationarity(off, |h| j(delta + h), h0, false, &what);
            least_away = least_away.min(away / ((off - of.cost) / off));
            assert!(
                away > 1e3 * ratio.max(1e-15),
                "{what}: {away:e} vs {ratio:e}"
            );
        }
    }
    eprintln!(
        "output feedback: worst possible relative improvement along a direction {worst:e}; \
         off the optimum the measure finds at least {least_away:.3} of the true excess"
    );
}

#[test]
fn d22_is_handled_by_loop_shifting() {
    let mut worst = 0.0_f64;
    for seed in 0..cases() {
        let r = &mut common::rng(8000 + seed);
        let n = r.random_range(1..=5usize);
        let p0 = random_plant(r, n, false);
        let mut p = p0.clone();
        p.d22 = common::uniform(r, p.n_measurements(), p.n_controls()) * 0.7;
        let (of, of0) = (
            h2_output_feedback(&p).unwrap(),
            h2_output_feedback(&p0).unwrap(),
        );
        // F, L, X, Y, J do not depend on D22; Ak = Ak0 − L D22 F.
        assert_eq!(of.state_gain, of0.state_gain);
        assert_eq!(of.filter_gain, of0.filter_gain);
        assert_eq!(of.cost, of0.cost);
        let shift = &of.filter_gain * &p.d22 * &of.state_gain;
        let ak = of0.controller.a() - shift;
        assert!((of.controller.a() - &ak).norm() <= 1e-13 * ak.norm().max(1.0));
        // The closed loops are the same system.
        let (cl, cl0) = (
            p.close_dynamic(&of.controller).unwrap(),
            p0.close_dynamic(&of0.controller).unwrap(),
        );
        for (x, y) in [(cl.a(), cl0.a()), (cl.b(), cl0.b()), (cl.c(), cl0.c())] {
            assert!((x - y).norm() <= 1e-12 * y.norm().max(1.0), "seed {seed}");
        }
        let (j, j0) = (
            h2_norm_squared(&cl).unwrap(),
            h2_norm_squared(&cl0).unwrap(),
        );
        worst = worst.max(rel(j, j0));
        assert!(rel(j, j0) < 1e-10 && rel(j, of.cost) < 1e-8, "seed {seed}");
    }
    eprintln!("D22 loop shifting: worst relative closed-loop H2 gap {worst:e}");
}

// ---- errors, one per condition ----

fn condition_of(e: LtiError) -> &'static str {
    match e {
        LtiError::SynthesisCondition { condition, reason } => {
            assert!(!reason.is_empty());
            condition
        }
        other => panic!("expected SynthesisCondition, got {other:?}"),
    }
}

/// A regular plant: `ẋ = A x + B1 [w; v] + B2 u`, `z = [x; u]`, `y = C2 x + v`.
fn regular(a: DMatrix<f64>, b2: DMatrix<f64>, c2: DMatrix<f64>) -> GeneralizedPlant {
    let (n, nu, ny) = (a.nrows(), b2.ncols(), c2.nrows());
    let mut c1 = DMatrix::zeros(n + nu, n);
    c1.rows_mut(0, n).copy_from(&DMatrix::identity(n, n));
    let mut d12 = DMatrix::zeros(n + nu, nu);
    d12.rows_mut(n, nu).copy_from(&DMatrix::identity(nu, nu));
    GeneralizedPlant::from_eq14(a, DMatrix::identity(n, n), b2, c1, d12, c2)
        .unwrap()
        .with_measurement_noise(&vec![1.0; ny])
        .unwrap()
}

#[test]
fn error_d11_nonzero() {
    let mut p = regular(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]);
    p.d11[(0, 0)] = 0.5;
    let e = h2_state_feedback(&p).unwrap_err();
    assert!(e.to_string().contains("D11[(0, 0)] = 0.5"), "{e}");
    assert_eq!(condition_of(e), condition::D11_ZERO);
    assert_eq!(
        condition_of(h2_output_feedback(&p).unwrap_err()),
        condition::D11_ZERO
    );
}

#[test]
fn error_d12_rank_deficient() {
    // z = [x] only: no control weight.
    let p = GeneralizedPlant::from_eq14(
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![0.0],
        dmatrix![1.0],
    )
    .unwrap();
    let e = h2_state_feedback(&p).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("rank 0 < 1") && text.contains("control-effort weight"),
        "{text}"
    );
    assert_eq!(condition_of(e), condition::D12_FULL_COLUMN_RANK);
    // Two controls weighted by one row: rank 1 < 2.
    let p2 = GeneralizedPlant::from_eq14(
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0, 1.0],
        dmatrix![1.0; 0.0],
        dmatrix![0.0, 0.0; 1.0, 1.0],
        dmatrix![1.0],
    )
    .unwrap();
    let e = h2_state_feedback(&p2).unwrap_err();
    assert!(e.to_string().contains("rank 1 < 2"), "{e}");
    assert_eq!(condition_of(e), condition::D12_FULL_COLUMN_RANK);
}

#[test]
fn error_d21_rank_deficient() {
    // Eq. 14: D21 = 0, no measurement noise. State feedback does not need it.
    let p = GeneralizedPlant::from_eq14(
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0],
        dmatrix![1.0; 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0],
    )
    .unwrap();
    assert!(h2_state_feedback(&p).is_ok());
    let e = h2_output_feedback(&p).unwrap_err();
    assert!(e.to_string().contains("measurement noise"), "{e}");
    assert_eq!(condition_of(e), condition::D21_FULL_ROW_RANK);
    // With noise on the measurement the problem is regular.
    assert!(h2_output_feedback(&p.with_measurement_noise(&[0.1]).unwrap()).is_ok());
}

#[test]
fn error_not_stabilizable() {
    // The unstable mode 1 is not reached by u.
    let p = regular(
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dmatrix![0.0; 1.0],
        DMatrix::identity(2, 2),
    );
    let e = h2_state_feedback(&p).unwrap_err();
    assert!(e.to_string().contains("λ = 1e0"), "{e}");
    assert_eq!(condition_of(e), condition::STABILIZABLE);
    assert_eq!(
        condition_of(h2_output_feedback(&p).unwrap_err()),
        condition::STABILIZABLE
    );
}

#[test]
fn error_not_detectable() {
    // The unstable mode 1 is not seen by y.
    let p = regular(
        dmatrix![1.0, 0.0; 0.0, -1.0],
        DMatrix::identity(2, 2),
        dmatrix![0.0, 1.0],
    );
    assert!(h2_state_feedback(&p).is_ok());
    let e = h2_output_feedback(&p).unwrap_err();
    assert!(e.to_string().contains("unobservable from y"), "{e}");
    assert_eq!(condition_of(e), condition::DETECTABLE);
}

#[test]
fn error_control_hamiltonian_on_the_axis() {
    // An undamped oscillator that z does not see (z = u only): modes ±i unobservable.
    let a = dmatrix![0.0, 1.0; -1.0, 0.0];
    let p = GeneralizedPlant::from_eq14(
        a,
        DMatrix::identity(2, 2),
        dmatrix![0.0; 1.0],
        DMatrix::zeros(1, 2),
        dmatrix![1.0],
        DMatrix::identity(2, 2),
    )
    .unwrap();
    let e = h2_state_feedback(&p).unwrap_err();
    assert!(e.to_string().contains("imaginary axis"), "{e}");
    assert_eq!(condition_of(e), condition::CONTROL_AXIS);
}

#[test]
fn error_filter_hamiltonian_on_the_axis() {
    // The disturbance enters only as measurement noise: the oscillator's modes ±i are not
    // excited, so the filter Riccati equation has no stabilizing solution.
    let a = dmatrix![0.0, 1.0; -1.0, 0.0];
    let p = GeneralizedPlant::new(
        a,
        DMatrix::zeros(2, 1),
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0; 0.0, 1.0; 0.0, 0.0],
        DMatrix::zeros(3, 1),
        dmatrix![0.0; 0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![1.0],
        dmatrix![0.0],
    )
    .unwrap();
    assert!(h2_state_feedback(&p).is_ok());
    let e = h2_output_feedback(&p).unwrap_err();
    assert!(
        e.to_string()
            .contains("uncontrollable from the disturbance"),
        "{e}"
    );
    assert_eq!(condition_of(e), condition::FILTER_AXIS);
}

#[test]
fn error_empty_shapes_and_non_finite() {
    let p = regular(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]);
    let mut no_u = p.clone();
    no_u.b2 = DMatrix::zeros(1, 0);
    no_u.d12 = DMatrix::zeros(2, 0);
    no_u.d22 = DMatrix::zeros(1, 0);
    assert_eq!(
        h2_state_feedback(&no_u).unwrap_err(),
        LtiError::Empty { what: "B2" }
    );
    let mut no_y = p.clone();
    no_y.c2 = DMatrix::zeros(0, 1);
    no_y.d21 = DMatrix::zeros(0, p.n_disturbances());
    no_y.d22 = DMatrix::zeros(0, 1);
    assert!(h2_state_feedback(&no_y).is_ok());
    assert_eq!(
        h2_output_feedback(&no_y).unwrap_err(),
        LtiError::Empty { what: "C2" }
    );
    let mut bad_shape = p.clone();
    bad_shape.b1 = DMatrix::zeros(2, 1);
    assert!(matches!(
        h2_output_feedback(&bad_shape).unwrap_err(),
        LtiError::DimensionMismatch { what: "B1", .. }
    ));
    let mut nan = p.clone();
    nan.c1[(0, 0)] = f64::NAN;
    assert!(matches!(
        h2_state_feedback(&nan).unwrap_err(),
        LtiError::NonFinite { what: "C1", .. }
    ));
    assert!(matches!(
        nan.close_dynamic(&StateSpace::gain(dmatrix![1.0]).unwrap())
            .unwrap_err(),
        LtiError::NonFinite { what: "C1", .. }
    ));
}

#[test]
fn measurement_noise_blocks_and_errors() {
    let p = GeneralizedPlant::from_eq14(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        dmatrix![1.0; 1.0],
        dmatrix![1.0; 0.0],
        dmatrix![1.0, 0.0; 0.0, 0.0],
        dmatrix![0.0; 1.0],
        DMatrix::identity(2, 2),
    )
    .unwrap();
    let q = p.with_measurement_noise(&[0.5, 0.0]).unwrap();
    assert_eq!(q.b1, dmatrix![1.0, 0.0, 0.0; 1.0, 0.0, 0.0]);
    assert_eq!(q.d11, DMatrix::zeros(2, 3));
    assert_eq!(q.d21, dmatrix![0.0, 0.5, 0.0; 0.0, 0.0, 0.0]);
    assert!(matches!(
        p.with_measurement_noise(&[1.0]).unwrap_err(),
        LtiError::DimensionMismatch { .. }
    ));
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = p.with_measurement_noise(&[1.0, bad]).unwrap_err();
        assert!(
            matches!(&e, LtiError::InvalidArgument { what: "intensities", reason } if reason.contains("entry 1")),
            "{e}"
        );
    }
    // θ = 0 on one measurement keeps D21 rank deficient.
    assert_eq!(
        condition_of(h2_output_feedback(&q).unwrap_err()),
        condition::D21_FULL_ROW_RANK
    );
}

#[test]
fn close_dynamic_errors() {
    let mut p = regular(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]);
    // Wrong controller size.
    let k = StateSpace::gain(DMatrix::zeros(2, 1)).unwrap();
    assert!(matches!(
        p.close_dynamic(&k).unwrap_err(),
        LtiError::DimensionMismatch { .. }
    ));
    // Ill posed: Dk D22 = 1.
    p.d22 = dmatrix![2.0];
    let k = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.5]).unwrap();
    assert!(matches!(
        p.close_dynamic(&k).unwrap_err(),
        LtiError::InvalidArgument { .. }
    ));
}

#[test]
fn full_state_measurement_and_augmentation_shapes() {
    let r = &mut common::rng(9);
    let p = random_plant(r, 3, false);
    let full = p.with_full_state_measurement();
    assert_eq!(full.c2, DMatrix::identity(3, 3));
    assert!(full.d21.iter().all(|&v| v == 0.0) && full.d22_is_zero());
    assert_eq!(full.d21.shape(), (3, p.n_disturbances()));
    let aug = p.with_controller_states(2);
    aug.validate().unwrap();
    assert_eq!(aug.n_states(), 5);
    assert_eq!(aug.n_controls(), p.n_controls() + 2);
    assert_eq!(aug.n_measurements(), p.n_measurements() + 2);
    assert_eq!(p.with_controller_states(0), p);
}

#[test]
fn actuator_noise_drives_the_states_as_the_controls_do() {
    let p = scalar_plant(-1.0, 2.0, 1.0, 0.5, 0.3);
    let q = p.with_actuator_noise(0.7).unwrap();
    assert_eq!(q.n_disturbances(), p.n_disturbances() + p.n_controls());
    let nw = p.n_disturbances();
    assert_eq!(q.b1[(0, nw)], 0.7 * p.b2[(0, 0)]);
    assert_eq!(q.d11.column(nw).amax(), 0.0);
    assert_eq!(q.d21[(0, nw)], 0.7 * p.d22[(0, 0)]);
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            p.with_actuator_noise(bad),
            Err(LtiError::InvalidArgument {
                what: "intensity",
                ..
            })
        ));
    }
}
