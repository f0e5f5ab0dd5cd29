//! Search for a stabilizing start: minimize the spectral abscissa `α(θ) = max Re λ(Ac(θ))` with a
//! derivative-free Nelder–Mead simplex (the abscissa is not differentiable where eigenvalues
//! cross), stopping as soon as `α(θ) ≤ target`.

use crate::stability::ClosedLoopStability;
use crate::{H2Error, Result};

/// Options of [`find_stabilizing_start`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct StartSearch {
    /// Stop when the spectral abscissa is `≤ target` (must be `< 0`). Default `-1e-3`.
    pub target: f64,
    /// Cap on abscissa evaluations (one Schur factorization each). Default 2000.
    pub max_evaluations: usize,
    /// Initial simplex size relative to `max(|θ0_i|, 1)`. Default `1.0` (grows 4x at each restart).
    pub initial_size: f64,
}

impl Default for StartSearch {
    fn default() -> Self {
        Self {
            target: -1e-3,
            max_evaluations: 2000,
            initial_size: 1.0,
        }
    }
}

/// A stabilizing parameter vector found by [`find_stabilizing_start`].
#[derive(Debug, Clone, PartialEq)]
pub struct StabilizingStart {
    /// Parameters with spectral abscissa `≤ target`.
    pub theta: Vec<f64>,
    /// Their spectral abscissa.
    pub abscissa: f64,
    /// Abscissa evaluations used.
    pub evaluations: usize,
}

/// Checks the options of [`find_stabilizing_start`]: a finite negative target, a finite
/// positive initial size, at least one evaluation.
fn check_options(options: &StartSearch) -> Result<()> {
    if !(options.target.is_finite() && options.target < 0.0) {
        return Err(H2Error::InvalidSettings {
            field: "target",
            reason: format!("must be finite and < 0, got {}", options.target),
        });
    }
    if !(options.initial_size.is_finite() && options.initial_size > 0.0) {
        return Err(H2Error::InvalidSettings {
            field: "initial_size",
            reason: format!("must be finite and > 0, got {}", options.initial_size),
        });
    }
    if options.max_evaluations == 0 {
        return Err(H2Error::InvalidSettings {
            field: "max_evaluations",
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

/// The spectral abscissa at `th` (counting the evaluation in `evals`), except that a loop the
/// stability rule rejects (abscissa within the numerical margin below 0) counts as 0: it never
/// meets the (negative) target. NaN counts as `+∞`.
fn guarded_abscissa(
    obj: &mut dyn ClosedLoopStability,
    th: &[f64],
    evals: &mut usize,
) -> Result<f64> {
    *evals += 1;
    let s = obj.stability(th)?;
    let a = s.abscissa;
    Ok(if a.is_nan() {
        f64::INFINITY
    } else if s.is_stable() {
        a
    } else {
        a.max(0.0)
    })
}

/// The largest relative distance `|v_i − b_i| / max(|b_i|, 1)` of a vertex `v` of `simplex` from
/// its first (best) vertex `b`.
fn relative_diameter(simplex: &[(Vec<f64>, f64)]) -> f64 {
    simplex
        .iter()
        .map(|(v, _)| {
            v.iter()
                .zip(&simplex[0].0)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Finds `θ` with `max Re λ(A + B2 F(θ) C2) ≤ options.target` (and stable by the workspace's
/// rule, [`crate::stability`]), starting from `theta0`, by
/// Nelder–Mead on the spectral abscissa (restarted around the best point when the simplex
/// collapses). Returns `theta0` itself if it already qualifies. For a [`crate::MultiModel`] the
/// abscissa is the maximum over its models.
///
/// Errors: invalid `theta0` or options, [`H2Error::NoStabilizingStart`] when the cap is reached.
pub fn find_stabilizing_start(
    objective: &mut dyn ClosedLoopStability,
    theta0: &[f64],
    options: &StartSearch,
) -> Result<StabilizingStart> {
    check_options(options)?;
    let n = theta0.len();
    if n == 0 {
        return Err(H2Error::EmptyStructure);
    }
    let mut evals = 0usize;
    // Stops the search at the first point that meets the target.
    macro_rules! found {
        ($theta:expr, $abscissa:expr) => {
            return Ok(StabilizingStart {
                theta: $theta,
                abscissa: $abscissa,
                evaluations: evals,
            })
        };
    }
    let eval = guarded_abscissa;
    let a0 = eval(objective, theta0, &mut evals)?;
    let mut best = (theta0.to_vec(), a0);
    if a0 <= options.target {
        found!(best.0, a0);
    }
    let mut size = options.initial_size;
    'restart: while evals < options.max_evaluations {
        // Simplex around the best point.
        let center = best.0.clone();
        let mut simplex: Vec<(Vec<f64>, f64)> = vec![(center.clone(), best.1)];
        for i in 0..n {
            let mut v = center.clone();
            v[i] += size * center[i].abs().max(1.0);
            let a = eval(objective, &v, &mut evals)?;
            if a <= options.target {
                found!(v, a);
            }
            simplex.push((v, a));
        }
        // Adaptive coefficients (Gao & Han 2012) for larger dimensions.
        let nf = n as f64;
        let (alpha, gamma, rho, sigma) = (1.0, 1.0 + 2.0 / nf, 0.75 - 0.5 / nf, 1.0 - 1.0 / nf);
        loop {
            if evals >= options.max_evaluations {
                break 'restart;
            }
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            if simplex[0].1 < best.1 {
                best = simplex[0].clone();
            }
            let spread = simplex[n].1 - simplex[0].1;
            let diam = relative_diameter(&simplex);
            if diam < 1e-10 || (spread.is_finite() && spread <= 1e-14 * best.1.abs().max(1e-300)) {
                // Collapsed at a (local) minimum of the abscissa: restart with a larger simplex.
                size *= 4.0;
                if size > 1e4 {
                    size = options.initial_size;
                }
                continue 'restart;
            }
            let mut centroid = vec![0.0; n];
            for (v, _) in &simplex[..n] {
                for i in 0..n {
                    centroid[i] += v[i] / nf;
                }
            }
            let worst = simplex[n].clone();
            let point = |t: f64| -> Vec<f64> {
                (0..n)
                    .map(|i| centroid[i] + t * (worst.0[i] - centroid[i]))
                    .collect()
            };
            let xr = point(-alpha);
            let fr = eval(objective, &xr, &mut evals)?;
            let accept = |v: Vec<f64>, a: f64, simplex: &mut Vec<(Vec<f64>, f64)>| {
                simplex[n] = (v, a);
            };
            if fr <= options.target {
                found!(xr, fr);
            }
            if fr < simplex[0].1 {
                let xe = point(-alpha * gamma);
                let fe = eval(objective, &xe, &mut evals)?;
                if fe <= options.target {
                    found!(xe, fe);
                }
                if fe < fr {
                    accept(xe, fe, &mut simplex);
                } else {
                    accept(xr, fr, &mut simplex);
                }
            } else if fr < simplex[n - 1].1 {
                accept(xr, fr, &mut simplex);
            } else {
                let t = if fr < worst.1 { -alpha * rho } else { rho };
                let xc = point(t);
                let fc = eval(objective, &xc, &mut evals)?;
                if fc <= options.target {
                    found!(xc, fc);
                }
                if fc < worst.1.min(fr) {
                    accept(xc, fc, &mut simplex);
                } else {
                    // Shrink towards the best vertex.
                    let b = simplex[0].0.clone();
                    for k in 1..=n {
                        let v: Vec<f64> = (0..n)
                            .map(|i| b[i] + sigma * (simplex[k].0[i] - b[i]))
                            .collect();
                        let a = eval(objective, &v, &mut evals)?;
                        if a <= options.target {
                            found!(v, a);
                        }
                        simplex[k] = (v, a);
                    }
                }
            }
        }
    }
    Err(H2Error::NoStabilizingStart {
        best_abscissa: best.1,
        evaluations: evals,
    })
}
