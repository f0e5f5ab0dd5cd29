//! Theory against simulation: the closed-loop full car (Table 2, 30 m/s, class B,
//! nominal passive design) simulated over a long seeded random road by the exact white-noise
//! discretization (`lti_core::discrete`), against the Lyapunov (H2) prediction of every cost
//! output's RMS.
//!
//! Bound: with `T = 2000 s` of samples at `dt = 10 ms` (the discretization is exact for any
//! step; 200 001 samples), the batch-means standard error of each mean square (40 batches of
//! 50 s, far longer than the outputs' correlation times of at most ~0.2 s) is about 1-2 %; the
//! test requires `|ms_sample − ms_theory| ≤ 4 σ` for every output and, independently, the RMS
//! ratio within 5 % of 1. A noise covariance off by a factor 2 (RMS off by √2) fails both, as
//! the test checks explicitly.

use lti_core::discrete::{discretize, psd_factor};
use lti_core::{controllability_gramian, nalgebra::DMatrix};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use test_support::paper::{self, Column};
use vehicle_models::{build_plant, preset, PlantSpec};

struct Normal {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Normal {
    fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let t = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * t.sin());
        r * t.cos()
    }
}

const T: f64 = 2000.0;
const DT: f64 = 0.01;
const BATCHES: usize = 40;
const K_SIGMA: f64 = 4.0;
const HARD_REL: f64 = 0.05;

#[test]
fn full_car_sample_rms_matches_lyapunov_prediction() {
    let desc = preset("full-car-8dof").unwrap();
    let plant = build_plant(&desc, &PlantSpec::default()).unwrap();
    let f = plant.vehicle.nominal_gain();
    let cl = plant.plant.close_static(&f).unwrap();
    let n = cl.n_states();
    assert_eq!(n, 28);
    let p = controllability_gramian(&cl).unwrap();
    let cc = cl.c().clone();
    let nz = cc.nrows();
    assert_eq!(nz, 12);
    let pred_ms: Vec<f64> = (0..nz)
        .map(|i| (cc.row(i) * &p * cc.row(i).transpose())[(0, 0)])
        .collect();
    // Sanity: the prediction is Table 3's nominal H2 norm.
    let h2 = pred_ms.iter().sum::<f64>().sqrt();
    let want = paper::table3("h2_norm").value(Column::Nominal);
    assert!((h2 - want).abs() < 1e-3, "nominal H2 {h2}");

    let disc = discretize(cl.a(), cl.b(), DT).unwrap();
    let lp = psd_factor(&((&p + p.transpose()) * 0.5)).unwrap();
    let mut rng = Normal {
        rng: ChaCha8Rng::seed_from_u64(20030),
        spare: None,
    };
    let mut xi: Vec<f64> = (0..n).map(|_| rng.sample()).collect();
    let mut x: Vec<f64> = (&lp * DMatrix::from_column_slice(n, 1, &xi))
        .iter()
        .copied()
        .collect();
    let mut xn = vec![0.0; n];
    let steps = (T / DT).round() as usize;
    let samples = steps + 1;
    let batch_len = samples.div_ceil(BATCHES);
    let mut batch = vec![vec![0.0; nz]; BATCHES];
    let mut batch_n = [0usize; BATCHES];
    for k in 0..samples {
        let b = k / batch_len;
        for i in 0..nz {
            let mut z = 0.0;
            for j in 0..n {
                z += cc[(i, j)] * x[j];
            }
            batch[b][i] += z * z;
        }
        batch_n[b] += 1;
        xi.iter_mut().for_each(|v| *v = rng.sample());
        disc.step(&x, &xi, &mut xn);
        std::mem::swap(&mut x, &mut xn);
    }
    let within = |ms: f64, se: f64, pred: f64| -> bool {
        (ms - pred).abs() <= K_SIGMA * se && ((ms / pred).sqrt() - 1.0).abs() <= HARD_REL
    };
    let mut report = String::new();
    for i in 0..nz {
        let means: Vec<f64> = (0..BATCHES)
            .map(|b| batch[b][i] / batch_n[b] as f64)
            .collect();
        let nb = BATCHES as f64;
        let total: f64 = (0..BATCHES).map(|b| batch[b][i]).sum::<f64>() / samples as f64;
        let mbar = means.iter().sum::<f64>() / nb;
        let se = (means.iter().map(|m| (m - mbar).powi(2)).sum::<f64>() / (nb - 1.0) / nb).sqrt();
        let pred = pred_ms[i];
        report.push_str(&format!(
            "{:<28} rms {:.5e} pred {:.5e} ratio {:.4} (rel. s.e. of rms {:.2} %)\n",
            plant.cost_names[i],
            total.sqrt(),
            pred.sqrt(),
            (total / pred).sqrt(),
            50.0 * se / total
        ));
        // The bound is meaningful: the standard error is small but not zero.
        assert!(
            se > 0.0 && se / pred < 0.03,
            "output {i}: s.e. {se:e} vs {pred:e}\n{report}"
        );
        assert!(
            within(total, se, pred),
            "output {}: outside {K_SIGMA} sigma\n{report}",
            plant.cost_names[i]
        );
        // Sensitivity: a noise intensity off by a factor 2 scales this (linear, stationary)
        // process by √2 exactly, mean squares by 2; the same check must reject it.
        assert!(
            !within(2.0 * total, 2.0 * se, pred),
            "check cannot detect a factor-2 error in Qd"
        );
        assert!(
            !within(0.5 * total, 0.5 * se, pred),
            "check cannot detect a factor-1/2 error in Qd"
        );
    }
    eprintln!("{report}");
}
