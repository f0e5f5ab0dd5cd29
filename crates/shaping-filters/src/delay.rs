//! Padé approximation of the wheelbase delay `e^{−sT}`.
//!
//! The `[N/N]` approximant is `R(s) = P(−sT)/P(sT)` with `P(x) = Σ_{k=0}^{N} c_k x^k` and
//! `c_k = (2N−k)! N! / ((2N)! k! (N−k)!)`. It is all-pass (`|R(jω)| = 1`), its phase follows
//! `−ωT` with error about `(N!)² / ((2N)! (2N+1)!) (ωT)^{2N+1}` for `ωT ≲ N`, and `R(∞) = (−1)^N`,
//! so the realization has `D = (−1)^N ≠ 0`.
//!
//! # Realization
//!
//! A companion form is badly scaled: with a monic denominator in `s` its last row holds
//! `(2N−k)!/(k!(N−k)!)/T^{N−k}`, spanning 21 orders of magnitude at `N = 10`, `T = 0.1 s`
//! (`‖A‖/ρ(A) ≈ 4e19`), and its eigenvector matrix (a Vandermonde matrix) is numerically
//! singular. [`pade_delay`] uses no polynomial coefficients and no root finding:
//! 1. In `p = 1/x`, `x = sT`, the `[N/N]` approximant is `(1 − G)/(1 + G)` with `1/G` the
//!    N-term truncation of the continued fraction
//!    `coth(x/2) = 2p + 1/(6p + 1/(10p + 1/(14p + …)))` (terms `2(2k−1) p`). Such a ladder is
//!    realized by `Ã = S − ½ e₁e₁ᵀ`, `B̃ = e₁`, `C̃ = −e₁ᵀ`, `D̃ = 1`, with `S` skew-symmetric
//!    tridiagonal, `S[k, k+1] = 1/(2√((2k+1)(2k+3)))` (Sherman–Morrison on
//!    `e₁ᵀ(pI − S)⁻¹e₁ = 1/(p + s₁²/(p + s₂²/…))`).
//! 2. The reciprocal transformation `A = Ã⁻¹`, `B = Ã⁻¹B̃`, `C = −C̃Ã⁻¹`, `D = (−1)^N` returns
//!    to `x` (`Ã`, a skew matrix plus a rank-one damping with eigenvalues `1/x_i`, is well
//!    conditioned: condition number ≈ 89 at N = 10).
//! 3. Time scaling `A ← A/T`, `B ← B/√T`, `C ← C/√T`.
//!
//! `Ã` satisfies the lossless equations `Ã + Ãᵀ + B̃B̃ᵀ = 0`, `B̃ᵀ + D̃ᵀC̃ = 0`, which the
//! reciprocal transformation and the time scaling preserve: the realization is **balanced**
//! with both Gramians equal to the identity (an all-pass system's Hankel singular values are
//! all 1). At `N = 10`, `T = 0.1 s`: entries at most `38/T`, `‖A‖/ρ(A) ≈ 8`, eigenvector
//! condition number `≈ 1e5` (tested), frequency response equal to the rational form within
//! `1e-12` (both tested).

use lti_core::StateSpace;
use nalgebra::DMatrix;

use crate::error::{positive, FilterError, Result};

/// Largest Padé order accepted (a sanity bound).
///
/// At `N = 20` the approximation is already exact to rounding for `ωT` up to about 10 (phase
/// error below 1e-14), far beyond the suspension bandwidth times any wheelbase delay, while the
/// coefficients of [`pade_coefficients`] span 1 to `40!/20! ≈ 3e29` (any use of them in
/// polynomial form is badly scaled), the condition number of the continued-fraction matrix
/// grows (≈ 16, 89, 340 at N = 4, 10, 20) and each order adds one state per delayed axle.
pub const MAX_PADE_ORDER: usize = 20;

fn check_order(order: usize) -> Result<()> {
    if order == 0 {
        return Err(FilterError::InvalidParameter {
            what: "order",
            value: 0.0,
            reason: "Padé order must be >= 1",
        });
    }
    if order > MAX_PADE_ORDER {
        return Err(FilterError::InvalidParameter {
            what: "order",
            value: order as f64,
            reason: "Padé order must be <= 20 (MAX_PADE_ORDER): N = 20 is already exact to \
                     rounding for ωT up to ~10, and its coefficients span 3e29",
        });
    }
    Ok(())
}

/// Monic coefficients `m_k = c_k / c_N = (2N−k)!/(k!(N−k)!)`, ascending `k = 0..=N`.
fn monic_ascending(n: usize) -> Vec<f64> {
    // m_N = 1, m_{k-1} = m_k (2N−k+1) k / (N−k+1).
    let mut m = vec![1.0f64; n + 1];
    for k in (1..=n).rev() {
        m[k - 1] = m[k] * ((2 * n - k + 1) * k) as f64 / ((n - k + 1) as f64);
    }
    m
}

/// Numerator and denominator of the `[N/N]` Padé approximant of `e^{−x}`, `x = sT`, in
/// **descending** powers of `x`, normalized so that the denominator is monic:
/// `den = [1, m_{N−1}, …, m_0]`, `num_k = (−1)^k m_k`, `m_k = (2N−k)!/(k!(N−k)!)`
/// (the `c_k` of the module docs divided by `c_N`). For `N = 3`: `num = [−1, 12, −60, 120]`,
/// `den = [1, 12, 60, 120]`. `order` must be in `1..=MAX_PADE_ORDER`.
pub fn pade_coefficients(order: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    check_order(order)?;
    let m = monic_ascending(order);
    let den: Vec<f64> = m.iter().rev().copied().collect();
    let num: Vec<f64> = (0..=order)
        .rev()
        .map(|k| if k % 2 == 0 { m[k] } else { -m[k] })
        .collect();
    Ok((num, den))
}

/// Complex Horner evaluation of `Σ a_k z^k` (ascending) and of its derivative.
#[cfg(test)]
fn horner(a: &[f64], z: lti_core::Complex64) -> (lti_core::Complex64, lti_core::Complex64) {
    let mut p = lti_core::Complex64::new(0.0, 0.0);
    let mut dp = lti_core::Complex64::new(0.0, 0.0);
    for &ak in a.iter().rev() {
        dp = dp * z + p;
        p = p * z + ak;
    }
    (p, dp)
}

/// Balanced lossless realization of `R_N(x) = P(−x)/P(x)` in the variable `x = sT` (T = 1).
///
/// In `p = 1/x` the continued fraction `coth(x/2) ≈ 2p + 1/(6p + 1/(10p + … + 1/(2(2N−1)p)))`
/// (whose truncation after N terms gives exactly the `[N/N]` approximant,
/// `R_N = (1 − G)/(1 + G)`, `G = 1/coth_N`) is realized by `Ã = S − ½ e₁e₁ᵀ`, `B̃ = e₁`,
/// `C̃ = −e₁ᵀ`, `D̃ = 1`, with `S` skew-symmetric tridiagonal,
/// `S[k, k+1] = −S[k+1, k] = 1/(2√((2k+1)(2k+3)))` (k = 0-based). The reciprocal transformation
/// `A = Ã⁻¹`, `B = Ã⁻¹B̃`, `C = −C̃Ã⁻¹`, `D = D̃ − C̃Ã⁻¹B̃` returns to `x` and keeps both Gramians
/// equal to the identity.
fn unit_delay_realization(n: usize) -> Result<StateSpace> {
    let mut at = DMatrix::<f64>::zeros(n, n);
    at[(0, 0)] = -0.5;
    for k in 0..n - 1 {
        let s = 0.5 / (((2 * k + 1) * (2 * k + 3)) as f64).sqrt();
        at[(k, k + 1)] = s;
        at[(k + 1, k)] = -s;
    }
    // Ã is a skew matrix plus a rank-one damping, well conditioned: ‖Ã‖‖Ã⁻¹‖ ≈ 16, 89, 340
    // at N = 4, 10, 20 (measured).
    let inv = at.try_inverse().ok_or(FilterError::InvalidParameter {
        what: "order",
        value: n as f64,
        reason: "Padé continued-fraction matrix is singular (cannot happen for N >= 1)",
    })?;
    let b = inv.columns(0, 1).into_owned();
    let c = inv.rows(0, 1).into_owned();
    // D = D̃ − C̃Ã⁻¹B̃ = 1 + Ã⁻¹[0,0] = R_N(∞) = (−1)^N exactly; use the exact value.
    let d = DMatrix::from_element(1, 1, if n % 2 == 0 { 1.0 } else { -1.0 });
    Ok(StateSpace::new(inv, b, c, d)?)
}

/// `[N/N]` Padé approximation of the delay `e^{−s T}` (`order` = N in `1..=MAX_PADE_ORDER`,
/// `delay` T in s, finite and `> 0`) as a balanced state space with N states, 1 input and
/// 1 output, `D = (−1)^N`; see the module docs for the realization and its scaling.
///
/// Because `D ≠ 0`, the Padé filter must not be driven by white noise directly (its H2 norm is
/// infinite); in the road model it sits behind the strictly proper road filter (see
/// [`crate::track_excitation`], whose `D = 0`).
pub fn pade_delay(order: usize, delay: f64) -> Result<StateSpace> {
    check_order(order)?;
    positive("delay", delay)?;
    let (a, b, c, d) = unit_delay_realization(order)?.into_parts();
    let rt = delay.sqrt();
    Ok(StateSpace::new(a / delay, b / rt, c / rt, d)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::eval;
    use lti_core::Complex64;
    use lti_core::{controllability_gramian, observability_gramian};
    use nalgebra::dmatrix;

    fn factorial(n: usize) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    /// The skeleton's naive companion form, kept as the badly scaled reference.
    fn companion(n: usize, t: f64) -> StateSpace {
        let mut c = vec![1.0f64; n + 1];
        for k in 1..=n {
            c[k] = c[k - 1] * ((n - k + 1) as f64) / (((2 * n - k + 1) * k) as f64);
        }
        let lead = c[n] * t.powi(n as i32);
        let den: Vec<f64> = (0..n).map(|k| c[k] * t.powi(k as i32) / lead).collect();
        let num: Vec<f64> = (0..=n).map(|k| c[k] * (-t).powi(k as i32) / lead).collect();
        let d = num[n];
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            a[(i, i + 1)] = 1.0;
        }
        for k in 0..n {
            a[(n - 1, k)] = -den[k];
        }
        let mut b = DMatrix::zeros(n, 1);
        b[(n - 1, 0)] = 1.0;
        let cm = DMatrix::from_fn(1, n, |_, k| num[k] - d * den[k]);
        StateSpace::new(a, b, cm, dmatrix![d]).unwrap()
    }

    /// `P(−jωT)/P(jωT)` straight from the coefficient formula.
    fn rational(n: usize, t: f64, w: f64) -> Complex64 {
        let c: Vec<f64> = (0..=n)
            .map(|k| {
                factorial(2 * n - k) * factorial(n)
                    / (factorial(2 * n) * factorial(k) * factorial(n - k))
            })
            .collect();
        let x = Complex64::new(0.0, w * t);
        horner(&c, -x).0 / horner(&c, x).0
    }

    /// `Σ m_k x^k / |P(jx)|`: the error amplification of evaluating `P(jx)` by Horner.
    fn horner_condition(n: usize, x: f64) -> f64 {
        let m = monic_ascending(n);
        let s: f64 = (0..=n).map(|k| m[k] * x.powi(k as i32)).sum();
        s / horner(&m, Complex64::new(0.0, x)).0.norm()
    }

    #[test]
    fn known_coefficients_n3() {
        let (num, den) = pade_coefficients(3).unwrap();
        assert_eq!(num, vec![-1.0, 12.0, -60.0, 120.0]);
        assert_eq!(den, vec![1.0, 12.0, 60.0, 120.0]);
        // N = 4: den = x⁴ + 20x³ + 180x² + 840x + 1680.
        let (_, den) = pade_coefficients(4).unwrap();
        assert_eq!(den, vec![1.0, 20.0, 180.0, 840.0, 1680.0]);
    }

    #[test]
    fn coefficients_match_factorial_formula() {
        for n in 1..=MAX_PADE_ORDER {
            let (num, den) = pade_coefficients(n).unwrap();
            let cn = factorial(n) / factorial(2 * n);
            for k in 0..=n {
                let ck = factorial(2 * n - k) * factorial(n)
                    / (factorial(2 * n) * factorial(k) * factorial(n - k));
                let d = den[n - k];
                assert!((d / (ck / cn) - 1.0).abs() < 1e-13, "N={n} k={k}");
                assert_eq!(num[n - k], if k % 2 == 0 { d } else { -d });
            }
        }
    }

    #[test]
    fn bad_orders_and_delays_are_rejected() {
        assert!(matches!(
            pade_delay(0, 0.1),
            Err(FilterError::InvalidParameter { what: "order", .. })
        ));
        assert!(matches!(
            pade_delay(21, 0.1),
            Err(FilterError::InvalidParameter { what: "order", .. })
        ));
        assert!(pade_coefficients(0).is_err() && pade_coefficients(21).is_err());
        for t in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                pade_delay(4, t),
                Err(FilterError::InvalidParameter { what: "delay", .. })
            ));
        }
    }

    #[test]
    fn all_pass_and_matches_rational_form_for_all_orders() {
        for n in 1..=MAX_PADE_ORDER {
            for t in [0.01, 0.1, 1.3] {
                let sys = pade_delay(n, t).unwrap();
                assert_eq!(sys.n_states(), n);
                assert_eq!(sys.d()[(0, 0)], if n % 2 == 0 { 1.0 } else { -1.0 });
                for i in 0..=40 {
                    let wt = 10f64.powf(-2.0 + 4.0 * i as f64 / 40.0) * n as f64;
                    let w = wt / t;
                    let h = eval(&sys, Complex64::new(0.0, w))[(0, 0)];
                    assert!((h.norm() - 1.0).abs() < 1e-11, "N={n} T={t} ωT={wt}");
                    let r = rational(n, t, w);
                    // Evaluating the expanded polynomial loses ε Σ|c_k|(ωT)^k / |P(jωT)|.
                    let kappa = horner_condition(n, wt);
                    assert!(
                        (h - r).norm() < 1e-13 + 1e-15 * kappa,
                        "N={n} T={t} ωT={wt}: {h} vs {r} (κ = {kappa:e})"
                    );
                }
            }
        }
    }

    #[test]
    fn phase_tracks_delay_within_pade_error_bound() {
        // For ωT ≤ N the phase error is below the leading term of the Padé remainder,
        // (N!)²/((2N)!(2N+1)!) (ωT)^{2N+1} (plus rounding).
        for n in [1, 2, 3, 4, 6, 8, 10, 15, 20] {
            let t = 0.2;
            let sys = pade_delay(n, t).unwrap();
            let lead = factorial(n).powi(2) / (factorial(2 * n) * factorial(2 * n + 1));
            for i in 1..=50 {
                let x = n as f64 * i as f64 / 50.0;
                let h = eval(&sys, Complex64::new(0.0, x / t))[(0, 0)];
                let err = (h * Complex64::from_polar(1.0, x)).arg().abs();
                let bound = lead * x.powi(2 * n as i32 + 1) + 1e-11;
                assert!(err <= bound, "N={n} ωT={x}: {err:e} > {bound:e}");
            }
        }
        // The paper's N = 4 at ωT = 1: error below 1e-7 rad.
        let sys = pade_delay(4, 0.1).unwrap();
        let h = eval(&sys, Complex64::new(0.0, 10.0))[(0, 0)];
        assert!((h * Complex64::from_polar(1.0, 1.0)).arg().abs() < 1e-7);
    }

    #[test]
    fn realization_is_balanced_with_identity_gramians() {
        for (n, t) in [(4, 0.09), (10, 0.1), (15, 0.05)] {
            let sys = pade_delay(n, t).unwrap();
            let p = controllability_gramian(&sys).unwrap();
            let q = observability_gramian(&sys).unwrap();
            let eye = DMatrix::<f64>::identity(n, n);
            assert!((p - &eye).amax() < 1e-9, "N={n}");
            assert!((q - &eye).amax() < 1e-9, "N={n}");
        }
    }

    /// Condition number of the eigenvector matrix of `A`, eigenvectors from the null vectors
    /// of `A − λI` (λ = known poles), cond by SVD.
    fn eigvec_cond(a: &DMatrix<f64>, poles: &[Complex64]) -> f64 {
        let n = a.nrows();
        let ac = a.map(|v| Complex64::new(v, 0.0));
        let mut v = DMatrix::<Complex64>::zeros(n, n);
        for (j, &l) in poles.iter().enumerate() {
            let m = &ac - DMatrix::<Complex64>::identity(n, n) * l;
            let svd = m.svd(false, true);
            let vt = svd.v_t.unwrap();
            let (imin, _) = svd
                .singular_values
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            for i in 0..n {
                v[(i, j)] = vt[(imin, i)].conj();
            }
        }
        let s = v.singular_values();
        s.max() / s.min()
    }

    /// Departure from a well-scaled, nearly normal matrix: `‖A‖₂ / ρ(A)` (1 for normal `A`).
    fn norm_over_radius(a: &DMatrix<f64>, poles: &[Complex64]) -> f64 {
        let rho = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
        a.singular_values().max() / rho
    }

    /// Condition number of the Vandermonde matrix `[λ_j^i]`: the eigenvector matrix of the
    /// companion form (columns `[1, λ, …, λ^{n−1}]`).
    fn vandermonde_cond(poles: &[Complex64]) -> f64 {
        let n = poles.len();
        // Columns normalized to unit length (the condition number of an eigenvector matrix
        // is taken over its column scalings); λ^i/|λ|^(n−1) keeps the entries in range.
        let mut v = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            poles[j].powi(i as i32) / poles[j].norm().powi(n as i32 - 1)
        });
        for mut col in v.column_iter_mut() {
            let nrm = col.norm();
            col /= Complex64::new(nrm, 0.0);
        }
        let s = v.singular_values();
        s.max() / s.min()
    }

    #[test]
    fn n10_t01_is_well_conditioned_unlike_companion_form() {
        let (n, t) = (10, 0.1);
        let good = pade_delay(n, t).unwrap();
        let poles: Vec<Complex64> = good.a().complex_eigenvalues().iter().copied().collect();
        // The poles are the roots of P(sT).
        let m = monic_ascending(n);
        for &l in &poles {
            let scale: f64 = (0..=n).map(|k| m[k] * (l.norm() * t).powi(k as i32)).sum();
            assert!(horner(&m, l * t).0.norm() < 1e-13 * scale, "pole {l}");
        }
        let bad = companion(n, t);
        let (kg, kb) = (eigvec_cond(good.a(), &poles), vandermonde_cond(&poles));
        let (sg, sb) = (
            norm_over_radius(good.a(), &poles),
            norm_over_radius(bad.a(), &poles),
        );
        // Measured: kg ≈ 9.9e4, kb beyond 1e17 (numerically singular: its smallest singular
        // values are below ε); sg ≈ 8.0, sb ≈ 3.8e19.
        assert!(kg < 1e6, "balanced eigenvector condition {kg:e}");
        assert!(kb > 1e15, "companion eigenvector condition {kb:e}");
        assert!(sg < 20.0, "balanced ‖A‖/ρ(A) = {sg:e}");
        assert!(sb > 1e15, "companion ‖A‖/ρ(A) = {sb:e}");
        // Entries of the balanced A are O(N/T) (measured max |A| T = 38 = 2(2N − 1)).
        let amax = good.a().amax() * t;
        assert!(amax <= 4.0 * n as f64, "max |A| T = {amax}");
        // Frequency response accurate to ~1e-13 across the band.
        for i in 0..=60 {
            let w = 10f64.powf(-1.0 + 4.0 * i as f64 / 60.0);
            let h = eval(&good, Complex64::new(0.0, w))[(0, 0)];
            assert!((h - rational(n, t, w)).norm() < 1e-12, "ω={w}");
        }
    }

    mod props {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(crate::testutil::proptest_cases(48)))]

            #[test]
            fn all_pass_and_exact_feedthrough(n in 1usize..=20, lt in -3.0f64..1.0, f in 0.0f64..3.0) {
                let t = 10f64.powf(lt);
                let sys = pade_delay(n, t).unwrap();
                let wt = f * n as f64;
                let h = eval(&sys, Complex64::new(0.0, wt / t))[(0, 0)];
                prop_assert!((h.norm() - 1.0).abs() < 1e-11);
                prop_assert_eq!(sys.d()[(0, 0)], if n % 2 == 0 { 1.0 } else { -1.0 });
            }

            #[test]
            fn gramians_are_identity(n in 1usize..=8, lt in -2.0f64..0.5) {
                let t = 10f64.powf(lt);
                let sys = pade_delay(n, t).unwrap();
                let eye = DMatrix::<f64>::identity(n, n);
                let p = controllability_gramian(&sys).unwrap();
                let q = observability_gramian(&sys).unwrap();
                prop_assert!((p - &eye).amax() < 1e-9);
                prop_assert!((q - &eye).amax() < 1e-9);
            }
        }
    }
}
