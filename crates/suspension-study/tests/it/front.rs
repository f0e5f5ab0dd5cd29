//! Trade-off fronts through the library (`front::trace`): on a quarter car the ε-constraint
//! points are feasible, on their constraint, no worse than any point of a brute-force `(k, c)`
//! grid whose goals are computed independently (`lti_core::h2_norm` of the closed loop), within
//! the grid's resolution, and monotone; the slope from the multipliers against a finite
//! difference of two nearby fronts; the non-dominated filter; a front over several operating
//! points holding every constraint at each.

use crate::root;
use lti_core::nalgebra::DMatrix;
use lti_core::StateSpace;
use suspension_study::front::{self, dominated, FrontSpec, PointKind, Trace};
use suspension_study::study::{Structure, Study as Problem};

/// The quarter car's cost against travel, seven points, within spring and damper bounds.
const QUARTER: &str = r#"
[vehicle]
preset = "quarter-car"
[road]
class = "C"
speed = 20.0
[structure]
kind = "passive"
[structure.bounds]
k = [5000.0, 60000.0]
c = [300.0, 6000.0]
[front]
x = "cost"
y = "deflection[w]"
points = 7
"#;

fn problem(text: &str) -> (Problem, FrontSpec) {
    let loaded = suspension_study::config::parse(text, "<test>").unwrap();
    let p = Problem::from_config(&loaded).unwrap();
    let spec = FrontSpec::from_section(&loaded.config.front, &p).unwrap();
    (p, spec)
}

fn traced(p: &Problem, spec: &FrontSpec) -> Trace {
    let mut tr = Trace::default();
    front::trace(p, spec, &mut suspension_study::Silent, &mut tr).unwrap();
    front::finish(&mut tr);
    tr
}

/// `(J, travel RMS)` at `(k, c)` by an independent route: the closed loop `plant.close_static`
/// and `lti_core::h2_norm` (no `Evaluator`); `None` when unstable.
fn exact(p: &Problem, k: f64, c: f64) -> Option<(f64, f64)> {
    let Structure::Linear(s) = &p.structure else {
        panic!("passive")
    };
    let vp = &p.points[0].plant;
    let theta = s.theta_from_values(&[k, c]).ok()?;
    let f = structured_h2::GainStructure::gain(s, &theta).ok()?;
    let cl = vp.plant.close_static(&f).ok()?;
    let j = lti_core::h2_norm(&cl).ok()?.powi(2);
    let i = vp.physical_index("deflection[w]").unwrap();
    let c_out = vp.cp.rows(i, 1) + vp.dp.rows(i, 1) * &f * &vp.plant.c2;
    let sys = StateSpace::new(cl.a().clone(), cl.b().clone(), c_out, DMatrix::zeros(1, 1)).ok()?;
    let t = lti_core::h2_norm(&sys).ok()?;
    (j.is_finite() && t.is_finite()).then_some((j, t))
}

/// The quarter car's cost-against-travel front: every ε point converged, feasible and on its
/// constraint; goal 1 non-increasing in ε; each point at most the best grid point meeting the
/// same travel limit (both goals from `exact`) and within the grid's resolution of it (the
/// largest change of `J` over one grid step around the point, twice); the ends are the goals'
/// own optima (the grid's unconstrained minimum, the grid's least travel).
#[test]
fn quarter_car_front_matches_a_brute_force_grid() {
    let (p, spec) = problem(QUARTER);
    let tr = traced(&p, &spec);
    assert_eq!(tr.points.len(), 7);
    assert_eq!(tr.points[0].kind, PointKind::YOptimum);
    assert_eq!(tr.points[6].kind, PointKind::XOptimum);
    // The grid: 121 x 121 over the bounds.
    let n = 121;
    let (k0, k1, c0, c1) = (5000.0, 60000.0, 300.0, 6000.0);
    let (dk, dc) = ((k1 - k0) / (n - 1) as f64, (c1 - c0) / (n - 1) as f64);
    let mut grid = Vec::with_capacity(n * n);
    for a in 0..n {
        for b in 0..n {
            let (k, c) = (k0 + dk * a as f64, c0 + dc * b as f64);
            if let Some((j, t)) = exact(&p, k, c) {
                grid.push((j, t));
            }
        }
    }
    assert!(grid.len() > n * n / 2);
    for (i, pt) in tr.points.iter().enumerate() {
        assert!(pt.converged, "point {i}: {}", pt.termination);
        assert!(!pt.dominated, "point {i}");
        let (k, c) = (pt.values[0], pt.values[1]);
        // The goals agree with the independent route.
        let (j, t) = exact(&p, k, c).unwrap();
        assert!(
            (pt.x / j - 1.0).abs() < 1e-9,
            "point {i}: x {} vs {j}",
            pt.x
        );
        assert!(
            (pt.y / t - 1.0).abs() < 1e-9,
            "point {i}: y {} vs {t}",
            pt.y
        );
        // Feasible; on the constraint where it binds (every interior point).
        assert!(
            t <= pt.epsilon * (1.0 + 1e-8),
            "point {i}: {t} > ε {}",
            pt.epsilon
        );
        if pt.kind == PointKind::Epsilon {
            assert!(pt.active, "point {i}");
            assert!((t / pt.epsilon - 1.0).abs() < 1e-8, "point {i}: {t} vs ε");
            assert!(pt.slope < 0.0, "point {i}: slope {}", pt.slope);
        }
        // The grid's best design meeting the same limit.
        let best = grid
            .iter()
            .filter(|g| g.1 <= pt.epsilon)
            .map(|g| g.0)
            .fold(f64::INFINITY, f64::min);
        assert!(best.is_finite(), "point {i}: no feasible grid point");
        let res = [(dk, 0.0), (-dk, 0.0), (0.0, dc), (0.0, -dc)]
            .iter()
            .filter_map(|(a, b)| exact(&p, k + a, c + b))
            .fold(0.0f64, |m, (jn, _)| m.max((jn - j).abs()));
        assert!(
            pt.x <= best * (1.0 + 1e-7),
            "point {i}: front {} above the grid's best {best}",
            pt.x
        );
        assert!(
            best - pt.x <= 2.0 * res,
            "point {i}: grid best {best} vs front {}: gap {} > 2 x resolution {res}",
            pt.x,
            best - pt.x
        );
    }
    // Ends: the least travel of the grid is not below the goal-2 optimum's.
    let tmin = grid.iter().map(|g| g.1).fold(f64::INFINITY, f64::min);
    assert!(tr.points[0].y <= tmin * (1.0 + 1e-7));
    // Monotone: goal 1 does not increase as ε grows.
    for w in tr.points.windows(2) {
        assert!(w[1].epsilon > w[0].epsilon);
        assert!(
            w[1].x <= w[0].x * (1.0 + 1e-9),
            "{} then {}",
            w[0].x,
            w[1].x
        );
    }
}

/// The slope `dx/dε` from the multipliers against the central difference of two ε-solves
/// `δ = 1e-4 ε` apart (a user range of three points: every point is an ε-constraint solve).
#[test]
fn slope_from_multipliers_matches_a_finite_difference() {
    let (p, spec) = problem(QUARTER);
    let e = 0.0066;
    let d = 1e-4 * e;
    let mut s = spec.clone();
    s.points = 3;
    s.range = Some((e - d, e + d));
    let tr = traced(&p, &s);
    assert_eq!(tr.points.len(), 3);
    assert!(tr
        .points
        .iter()
        .all(|q| q.kind == PointKind::Epsilon && q.converged));
    let fd = (tr.points[2].x - tr.points[0].x) / (2.0 * d);
    let slope = tr.points[1].slope;
    assert!(
        (slope / fd - 1.0).abs() < 1e-3,
        "slope {slope} vs finite difference {fd}"
    );
}

/// The filter: dominated points flagged, ties (within the relative tolerance) and the front
/// itself not, non-finite points always.
#[test]
fn non_dominated_filter() {
    let pts = [
        (1.0, 5.0),
        (2.0, 3.0),
        (3.0, 3.5), // beaten by (2, 3)
        (2.0, 3.0), // a duplicate: a tie, not beaten
        (4.0, 1.0),
        (2.0 + 1e-9, 3.0 + 1e-9), // within the tolerance of (2, 3)
        (4.0, 1.5),               // same x as (4, 1), worse y
        (f64::NAN, 0.0),
        (0.5, f64::INFINITY),
    ];
    assert_eq!(
        dominated(&pts),
        vec![false, false, true, false, false, false, true, true, true]
    );
    assert!(dominated(&[]).is_empty());
}

/// Several operating points (`examples/load_cases.toml`: curb and gross weight, with its own
/// `[[constraints]]`): at every point of the front the config's constraints and goal 2's hold at
/// both load cases, goal 2 is the largest tyre load ratio over both, and goal 1 is `Σ w_k J_k`.
#[test]
fn load_case_front_holds_every_constraint_at_every_point() {
    let loaded = suspension_study::config::load(&root().join("examples/load_cases.toml")).unwrap();
    let p = Problem::from_config(&loaded).unwrap();
    assert_eq!(p.points.len(), 2);
    let mut section = loaded.config.front.clone();
    section.points = Some(4);
    let spec = FrontSpec::from_section(&section, &p).unwrap();
    let tr = traced(&p, &spec);
    assert_eq!(tr.points.len(), 4);
    let n_user = p.constraints.len() * 2;
    for (i, pt) in tr.points.iter().enumerate() {
        assert!(pt.converged, "point {i}: {}", pt.termination);
        for c in &pt.constraints {
            assert!(c.value <= c.limit * (1.0 + 1e-8), "point {i}: {c:?}");
        }
        let d = p.evaluate("front point", &pt.theta).unwrap();
        assert!(
            (pt.x / d.cost - 1.0).abs() < 1e-9,
            "point {i}: {} vs {}",
            pt.x,
            d.cost
        );
        if pt.kind == PointKind::Epsilon {
            // The config's constraints at both points, then four tyres at both points.
            assert_eq!(pt.constraints.len(), n_user + 8);
            let goal2 = &pt.constraints[n_user..];
            assert_eq!(
                goal2.iter().map(|c| c.point).collect::<Vec<_>>(),
                vec![0, 0, 0, 0, 1, 1, 1, 1]
            );
            // y = the largest ratio (value / limit · ε for a ratio limit ε W).
            let ymax = goal2
                .iter()
                .map(|c| c.value / c.limit * pt.epsilon)
                .fold(0.0f64, f64::max);
            assert!(
                (pt.y / ymax - 1.0).abs() < 1e-9,
                "point {i}: {} vs {ymax}",
                pt.y
            );
        }
    }
}
