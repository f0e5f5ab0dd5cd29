//! Series / parallel / append / feedback and the generalized plant's closed loop (eq. 16),
//! checked through transfer functions at test frequencies.

use crate::common;

use lti_core::nalgebra::{dmatrix, DMatrix};
use lti_core::{
    append, feedback, freqresp, parallel, series, Complex64, FeedbackSign, GeneralizedPlant,
    StateSpace,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const OMEGAS: [f64; 3] = [0.0, 0.7, 3.1];

/// A random system with eigenvalues well inside the left half plane (Gershgorin shift).
fn random_sys(rng: &mut ChaCha8Rng, n: usize, m: usize, p: usize) -> StateSpace {
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    for i in 0..n {
        a[(i, i)] -= n as f64 + 0.5;
    }
    let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    let c = DMatrix::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
    let d = DMatrix::from_fn(p, m, |_, _| rng.random_range(-0.3..0.3));
    StateSpace::new(a, b, c, d).unwrap()
}

fn resp(g: &StateSpace) -> Vec<DMatrix<Complex64>> {
    freqresp(g, &OMEGAS).unwrap()
}

fn close(x: &DMatrix<Complex64>, y: &DMatrix<Complex64>, tol: f64) -> bool {
    x.shape() == y.shape() && (x - y).norm() <= tol * (1.0 + y.norm())
}

fn eye(n: usize) -> DMatrix<Complex64> {
    DMatrix::identity(n, n)
}

fn check_all(seed: u64, n1: usize, n2: usize, m: usize, p: usize, k: usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g1 = random_sys(&mut rng, n1, m, p);
    let g2 = random_sys(&mut rng, n2, p, k);
    let g3 = random_sys(&mut rng, n2, m, p);
    let gf = random_sys(&mut rng, n2, p, m);
    let (h1, h2, h3, hf) = (resp(&g1), resp(&g2), resp(&g3), resp(&gf));
    let hs = resp(&series(&g1, &g2).unwrap());
    let hp = resp(&parallel(&g1, &g3).unwrap());
    let ha = resp(&append(&g1, &g2).unwrap());
    let hn = resp(&feedback(&g1, &gf, FeedbackSign::Negative).unwrap());
    let hpos = resp(&feedback(&g1, &gf, FeedbackSign::Positive).unwrap());
    for w in 0..OMEGAS.len() {
        assert!(close(&hs[w], &(&h2[w] * &h1[w]), 1e-12), "series");
        assert!(close(&hp[w], &(&h1[w] + &h3[w]), 1e-12), "parallel");
        let mut blk = DMatrix::zeros(p + k, m + p);
        blk.view_mut((0, 0), (p, m)).copy_from(&h1[w]);
        blk.view_mut((p, m), (k, p)).copy_from(&h2[w]);
        assert!(close(&ha[w], &blk, 1e-12), "append");
        let neg = (eye(p) + &h1[w] * &hf[w]).lu().solve(&h1[w]).unwrap();
        assert!(close(&hn[w], &neg, 1e-10), "negative feedback");
        let pos = (eye(p) - &h1[w] * &hf[w]).lu().solve(&h1[w]).unwrap();
        assert!(close(&hpos[w], &pos, 1e-10), "positive feedback");
    }
}

#[test]
fn fixed_cases_including_static_gains() {
    check_all(1, 2, 3, 1, 2, 1);
    check_all(2, 0, 2, 2, 1, 2); // g1 a static gain
    check_all(3, 3, 0, 1, 1, 1); // g2 a static gain
}

#[test]
fn series_of_first_orders_is_product() {
    // 1/(s+1) then 2/(s+3): 2/((s+1)(s+3)).
    let g1 = StateSpace::strictly_proper(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
    let g2 = StateSpace::strictly_proper(dmatrix![-3.0], dmatrix![1.0], dmatrix![2.0]).unwrap();
    let s = series(&g1, &g2).unwrap();
    assert_eq!(s.a(), &dmatrix![-1.0, 0.0; 1.0, -3.0]);
    let h = freqresp(&s, &[2.0]).unwrap();
    let z = Complex64::new(0.0, 2.0);
    let exact = Complex64::new(2.0, 0.0) / ((z + 1.0) * (z + 3.0));
    assert!((h[0][(0, 0)] - exact).norm() < 1e-15);
    // Unity negative feedback around 1/s: 1/(s+1).
    let int = StateSpace::strictly_proper(dmatrix![0.0], dmatrix![1.0], dmatrix![1.0]).unwrap();
    let one = StateSpace::gain(dmatrix![1.0]).unwrap();
    let cl = feedback(&int, &one, FeedbackSign::Negative).unwrap();
    assert_eq!(cl.a(), &dmatrix![-1.0]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(common::proptest_cases(32)))]
    #[test]
    fn interconnection_identities_hold_on_random_systems(
        seed in any::<u64>(),
        n1 in 0usize..=3, n2 in 0usize..=3,
        m in 1usize..=2, p in 1usize..=2, k in 1usize..=2,
    ) {
        check_all(seed, n1, n2, m, p, k);
    }
}

fn two_state_plant(d11: f64, d21: f64, d22: f64) -> GeneralizedPlant {
    GeneralizedPlant::new(
        dmatrix![0.0, 1.0; -2.0, -3.0],
        dmatrix![0.0; 1.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![d11],
        dmatrix![0.5],
        dmatrix![1.0, 1.0],
        dmatrix![d21],
        dmatrix![d22],
    )
    .unwrap()
}

#[test]
fn close_static_matches_hand_computation() {
    let cl = two_state_plant(0.0, 0.0, 0.0)
        .close_static(&dmatrix![-2.0])
        .unwrap();
    // A + B2 F C2, B1 + B2 F D21, C1 + D12 F C2, D11 + D12 F D21.
    assert_eq!(cl.a(), &dmatrix![0.0, 1.0; -4.0, -5.0]);
    assert_eq!(cl.b(), &dmatrix![0.0; 1.0]);
    assert_eq!(cl.c(), &dmatrix![0.0, -1.0]);
    assert_eq!(cl.d(), &dmatrix![0.0]);
}

#[test]
fn close_static_with_d22_uses_effective_gain() {
    // F_e = F/(1 − F D22) = −2/(1 + 1) = −1.
    let plant = two_state_plant(0.3, 0.2, 0.5);
    assert!(!plant.d22_is_zero());
    let cl = plant.close_static(&dmatrix![-2.0]).unwrap();
    let tol = 1e-15;
    assert!((cl.a() - dmatrix![0.0, 1.0; -3.0, -4.0]).norm() < tol);
    assert!((cl.b() - dmatrix![0.0; 0.8]).norm() < tol);
    assert!((cl.c() - dmatrix![0.5, -0.5]).norm() < tol);
    assert!((cl.d() - dmatrix![0.2]).norm() < tol);
    // Against the lower LFT of the open-loop response: P11 + P12 (I − F P22)⁻¹ F P21.
    let open = plant.to_state_space().unwrap();
    let hp = freqresp(&open, &OMEGAS).unwrap();
    let hc = freqresp(&cl, &OMEGAS).unwrap();
    let f = Complex64::new(-2.0, 0.0);
    for w in 0..OMEGAS.len() {
        let (p11, p12, p21, p22) = (hp[w][(0, 0)], hp[w][(0, 1)], hp[w][(1, 0)], hp[w][(1, 1)]);
        let lft = p11 + p12 * f * p21 / (1.0 - f * p22);
        assert!((hc[w][(0, 0)] - lft).norm() < 1e-13, "omega {}", OMEGAS[w]);
    }
}

#[test]
fn partition_round_trip() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let sys = random_sys(&mut rng, 3, 3, 4);
    let plant = GeneralizedPlant::from_state_space_partition(&sys, 2, 1, 3, 1).unwrap();
    assert_eq!(
        (
            plant.n_disturbances(),
            plant.n_controls(),
            plant.n_costs(),
            plant.n_measurements()
        ),
        (2, 1, 3, 1)
    );
    assert_eq!(plant.b2, sys.b().columns(2, 1).into_owned());
    assert_eq!(plant.d21, sys.d().view((3, 0), (1, 2)).into_owned());
    assert_eq!(plant.to_state_space().unwrap(), sys);
    // Closing with F = 0 leaves the w -> z channel.
    let cl = plant.close_static(&DMatrix::zeros(1, 1)).unwrap();
    assert_eq!(cl.d(), &plant.d11);
    assert_eq!(cl.b(), &plant.b1);
}
