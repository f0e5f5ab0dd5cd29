//! Seeded random plants and structures for the property tests.

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::GeneralizedPlant;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use structured_h2::{GainStructure, LinearStructure, Transform};

/// Case-count knob and seeded generators shared with the other crates' tests (`randn`: uniform
/// entries in [-1, 1); `stable_a`: `A = M − (‖M‖_F + 1) I`, logarithmic norm ≤ −1, so `A + E`
/// is stable for `‖E‖₂ < 1`).
pub use test_support::cases::proptest_cases;
pub use test_support::random::{rng, stable_lognorm as stable_a, uniform as randn};

/// Plant dimensions.
#[derive(Debug, Clone, Copy)]
pub struct Dims {
    pub n: usize,
    pub nw: usize,
    pub nu: usize,
    pub nz: usize,
    pub ny: usize,
}

pub fn random_dims(r: &mut ChaCha8Rng, nmax: usize) -> Dims {
    Dims {
        n: r.random_range(1..=nmax),
        nw: r.random_range(1..=3),
        nu: r.random_range(1..=3),
        nz: r.random_range(1..=4),
        ny: r.random_range(1..=4),
    }
}

/// A random plant; with `d21` a nonzero `D21` (and then `D12 = 0` so that `Dc = 0`).
pub fn random_plant(r: &mut ChaCha8Rng, d: Dims, d21: bool) -> GeneralizedPlant {
    let a = stable_a(r, d.n);
    let b1 = randn(r, d.n, d.nw);
    let b2 = randn(r, d.n, d.nu);
    let c1 = randn(r, d.nz, d.n);
    let c2 = randn(r, d.ny, d.n);
    let (d12, d21m) = if d21 {
        (DMatrix::zeros(d.nz, d.nu), randn(r, d.ny, d.nw))
    } else {
        (randn(r, d.nz, d.nu), DMatrix::zeros(d.ny, d.nw))
    };
    GeneralizedPlant::new(
        a,
        b1,
        b2,
        c1,
        DMatrix::zeros(d.nz, d.nw),
        d12,
        c2,
        d21m,
        DMatrix::zeros(d.ny, d.nu),
    )
    .unwrap()
}

/// Rescales `B2` so that `‖B2 F C2‖_F ≤ 0.5`: the loop is then stable (see [`stable_a`]).
pub fn make_stabilizing(plant: &mut GeneralizedPlant, f: &DMatrix<f64>) {
    let e = (&plant.b2 * f * &plant.c2).norm();
    if e > 0.5 {
        plant.b2 *= 0.5 / e;
    }
}

pub fn random_transform(r: &mut ChaCha8Rng, allow: &[u8]) -> Transform {
    match allow[r.random_range(0..allow.len())] {
        0 => Transform::Free,
        1 => Transform::Square,
        2 => {
            let lo = r.random_range(-2.0..0.0);
            let hi = lo + r.random_range(0.5..3.0);
            Transform::Interval {
                lo,
                hi,
                alpha: r.random_range(0.3..2.0),
            }
        }
        4 => Transform::AtLeast {
            lo: r.random_range(-2.0..2.0),
        },
        _ => Transform::Fixed,
    }
}

/// A random linear structure (1-5 parameters, 1-3 entries each, random offset) and a `θ`.
pub fn random_structure(
    r: &mut ChaCha8Rng,
    m: usize,
    p: usize,
    transforms: &[u8],
) -> (LinearStructure, Vec<f64>) {
    let mut s = LinearStructure::new(m, p)
        .with_offset(randn(r, m, p) * 0.3)
        .unwrap();
    let k = r.random_range(1..=5);
    let mut theta = Vec::new();
    for i in 0..k {
        let ne = r.random_range(1..=3);
        let entries = (0..ne)
            .map(|_| {
                (
                    r.random_range(0..m),
                    r.random_range(0..p),
                    r.random_range(-2.0..2.0),
                )
            })
            .collect();
        s.add(format!("p{i}"), random_transform(r, transforms), entries)
            .unwrap();
        theta.push(r.random_range(-1.5..1.5));
    }
    (s, theta)
}

/// Central-difference gradient with steps relative to θ.
pub fn fd_gradient(mut cost: impl FnMut(&[f64]) -> f64, theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut g = Vec::new();
    let mut hs = Vec::new();
    let mut t = theta.to_vec();
    for i in 0..theta.len() {
        let h = 1e-5 * theta[i].abs().max(1.0);
        t[i] = theta[i] + h;
        let fp = cost(&t);
        t[i] = theta[i] - h;
        let fm = cost(&t);
        t[i] = theta[i];
        g.push((fp - fm) / (2.0 * h));
        hs.push(h);
    }
    (g, hs)
}

/// Checks `analytic ≈ fd` with a tolerance relative to the gradient norm (plus the round-off
/// floor `1e-12 J / h` of the central difference).
pub fn assert_gradient_close(analytic: &[f64], fd: &[f64], hs: &[f64], j: f64, what: &str) {
    let gmax = analytic.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..analytic.len() {
        let tol = 1e-5 * gmax + 1e-12 * j.abs() / hs[i];
        assert!(
            (analytic[i] - fd[i]).abs() <= tol,
            "{what}: component {i}: analytic {} vs finite difference {} (tol {tol:e}, |g|∞ {gmax:e})",
            analytic[i],
            fd[i]
        );
    }
}

/// `F(θ)` for a structure.
pub fn gain(s: &dyn GainStructure, theta: &[f64]) -> DMatrix<f64> {
    s.gain(theta).unwrap()
}

/// Quarter-car constants (kg, kg, N/m) of the crate example.
pub const MS: f64 = 250.0;
pub const MU: f64 = 40.0;
pub const KT: f64 = 1.6e5;

/// The crate example's quarter car: states `[zs − zu, vs, zu − zr, vu]`, road velocity `w`,
/// `u = k d + c ḋ` with `d = zu − zs`; `z = [u/ms; 30 (zs − zu); 1e-3 kt (zu − zr)]`.
pub fn quarter_car() -> GeneralizedPlant {
    GeneralizedPlant::from_eq14(
        dmatrix![0.0, 1.0, 0.0, -1.0; 0.0, 0.0, 0.0, 0.0; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -KT / MU, 0.0],
        dmatrix![0.0; 0.0; -1.0; 0.0],
        dmatrix![0.0; 1.0 / MS; 0.0; -1.0 / MU],
        dmatrix![0.0, 0.0, 0.0, 0.0; 30.0, 0.0, 0.0, 0.0; 0.0, 0.0, 1e-3 * KT, 0.0],
        dmatrix![1.0 / MS; 0.0; 0.0],
        dmatrix![-1.0, 0.0, 0.0, 0.0; 0.0, -1.0, 0.0, 1.0],
    )
    .unwrap()
}
