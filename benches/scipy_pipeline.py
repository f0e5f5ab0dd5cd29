#!/usr/bin/env python3
"""scipy reference of the four end-to-end tasks of `crates/vehicle-models/benches/pipeline.rs`.

The same 28-state full-car plant (exported from Rust, so both sides optimize bit-identical
matrices) and the same method: J = trace(Cc L Cc^T) with A_c L + L A_c^T + B1 B1^T = 0, the
analytic gradient of eq. (25) dJ/dF = 2 (D12^T Cc + B2^T K) L C2^T with
A_c^T K + K A_c + Cc^T Cc = 0, chain rule through the structure, and
scipy.optimize.minimize(method="BFGS", jac=True).

Tasks (timed with timeit, median of repeats):
  1. one cost+gradient evaluation at the nominal passive design, 30 m/s;
  2. one passive optimization at 30 m/s from the nominal design;
  3. the 36-speed sweep 5..40 m/s, warm-started (theta and inverse Hessian of the previous speed);
  4. the active 4 x 8 static-output-feedback design at 30 m/s from the nominal passive gain.

Two evaluators are timed:
  * "straightforward": two scipy.linalg.solve_continuous_lyapunov calls (each LAPACK dgees +
    dtrsyl) plus numpy.linalg.eigvals(A_c) for the stability test (J = inf when unstable);
  * "factor-once": one scipy.linalg.schur (dgees) of A_c, stability from its diagonal blocks,
    and two LAPACK dtrsyl solves on it (what the Rust evaluator does, in scipy).
The optimizations use the factor-once evaluator (the faster of the two).

Variables and stopping rule (as in Rust's default): BFGS runs in xi = theta / |theta0| and
stops at max|dJ/dxi| <= 1e-8 * max(1, J0) (scipy's gtol is absolute, so it is set from the cost
J0 at the start; Rust uses 1e-8 * max(1, J) at the current point, J <= J0: Rust's rule is the
same or tighter). Of the variants tried at 30 m/s this one needs the fewest evaluations in scipy
(raw theta: 40 iterations; objective J/J0 with gtol 1e-8: 14 iterations but 67 evaluations).
The sweep keeps the scales of the nominal design for all speeds so that hess_inv carries over.

Usage (from the workspace root):
    cargo run --release -p vehicle-models --example pipeline_export > target/pipeline.json
    python3 benches/scipy_pipeline.py [target/pipeline.json]   # creates benches/.venv on first run
BLAS/LAPACK are single-threaded (OPENBLAS_NUM_THREADS=1), like the Rust benches.
"""
import json
import os
import sys
import timeit

HERE = os.path.dirname(os.path.abspath(__file__))


def ensure_venv():
    from venv_bootstrap import ensure_venv as bootstrap

    bootstrap(__file__)


ensure_venv()

import numpy as np  # noqa: E402
import scipy  # noqa: E402
import scipy.linalg as sla  # noqa: E402
from scipy.linalg import lapack  # noqa: E402
from scipy.optimize import minimize  # noqa: E402


class Plant:
    def __init__(self, d):
        self.speed = d["speed"]
        for k in ("A", "B1", "B2", "C1", "D12", "C2"):
            setattr(self, k, np.array(d[k], dtype=float))
        self.Q_L = self.B1 @ self.B1.T


def lyap_trsyl(t, u, q, adjoint):
    """Solve A X + X A^T + Q = 0 (or A^T X + X A + Q = 0) on A = U T U^T via dtrsyl."""
    qt = u.T @ q @ u
    # dtrsyl: op(A) X + isgn X op(B) = scale C
    if adjoint:
        y, scale, info = lapack.dtrsyl(t, t, -qt, trana="T", tranb="N")
    else:
        y, scale, info = lapack.dtrsyl(t, t, -qt, trana="N", tranb="T")
    if info < 0:
        raise RuntimeError("dtrsyl failed")
    x = u @ (y / scale) @ u.T
    return 0.5 * (x + x.T)


def schur_stable(t):
    n = t.shape[0]
    i = 0
    while i < n:
        if i + 1 < n and t[i + 1, i] != 0.0:
            if t[i, i] + t[i + 1, i + 1] >= 0.0:  # real part of the pair = mean of the diagonal
                return False
            i += 2
        else:
            if t[i, i] >= 0.0:
                return False
            i += 1
    return True


class Problem:
    """J(theta) and dJ/dtheta for F = gain(theta), with dJ/dtheta = pullback(theta, dJ/dF)."""

    def __init__(self, plant, gain, pullback, factor_once=True):
        self.p = plant
        self.gain = gain
        self.pullback = pullback
        self.factor_once = factor_once

    def cost_grad(self, theta):
        p = self.p
        f = self.gain(theta)
        ac = p.A + p.B2 @ f @ p.C2
        cc = p.C1 + p.D12 @ f @ p.C2
        qk = cc.T @ cc
        if self.factor_once:
            t, u = sla.schur(ac, output="real")
            if not schur_stable(t):
                return np.inf, np.zeros_like(theta)
            l = lyap_trsyl(t, u, p.Q_L, adjoint=False)
            k = lyap_trsyl(t, u, qk, adjoint=True)
        else:
            if np.linalg.eigvals(ac).real.max() >= 0.0:
                return np.inf, np.zeros_like(theta)
            l = sla.solve_continuous_lyapunov(ac, -p.Q_L)
            k = sla.solve_continuous_lyapunov(ac.T, -qk)
        j = float(np.sum((cc @ l) * cc))
        if not np.isfinite(j) or j < 0.0:
            return np.inf, np.zeros_like(theta)
        djdf = 2.0 * (p.D12.T @ cc + p.B2.T @ k) @ l @ p.C2.T
        return j, self.pullback(theta, djdf)


def passive_maps(spec):
    shape = tuple(spec["shape"])
    params = spec["params"]
    assert all(prm["transform"] == "Square" for prm in params)
    es = []
    for prm in params:
        e = np.zeros(shape)
        for r, c, coef in prm["entries"]:
            e[r, c] += coef
        es.append(e)

    def gain(theta):
        return sum(t * t * e for t, e in zip(theta, es))

    def pullback(theta, djdf):
        return np.array([2.0 * t * np.sum(e * djdf) for t, e in zip(theta, es)])

    return gain, pullback, np.array(spec["theta0"], dtype=float)


def active_maps(shape):
    def gain(theta):
        return theta.reshape(shape)  # row-major: theta index = row * p + col

    def pullback(theta, djdf):
        return djdf.reshape(-1)

    return gain, pullback


def bfgs(problem, theta0, scales, hess_inv0=None, tol=1e-8):
    """BFGS in xi = theta / scales, stopping at max|dJ/dxi| <= tol * J0; returns (result, theta, J0)."""
    j0, _ = problem.cost_grad(theta0)

    def fun(xi):
        j, g = problem.cost_grad(xi * scales)
        return j, g * scales

    opts = {"gtol": tol * max(1.0, j0), "maxiter": 5000}
    if hess_inv0 is not None:
        opts["hess_inv0"] = hess_inv0
    res = minimize(fun, theta0 / scales, jac=True, method="BFGS", options=opts)
    return res, res.x * scales, j0


def sweep(plants, gain, pullback, theta0):
    scales = np.abs(theta0)
    theta, h = theta0, None
    its = nfev = 0
    results = []
    for pl in plants:
        prob = Problem(pl, gain, pullback)
        res, theta, _ = bfgs(prob, theta, scales, h)
        # scipy's final hess_inv is not always positive definite (its BFGS never skips an
        # update); then the next run starts from the identity.
        h = 0.5 * (res.hess_inv + res.hess_inv.T)
        try:
            np.linalg.cholesky(h)
        except np.linalg.LinAlgError:
            h = None
        its += res.nit
        nfev += res.nfev
        results.append((pl.speed, res.fun, res.status))
    return its, nfev, results


def median_time(fn, min_time=2.0, repeat=5):
    t = timeit.Timer(fn)
    number, _ = t.autorange()
    number = max(1, int(number * min_time / max(t.timeit(number), 1e-9) / repeat)) if number else 1
    times = [x / number for x in t.repeat(repeat=repeat, number=number)]
    return float(np.median(times)), min(times)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "target", "pipeline.json")
    with open(path) as fh:
        data = json.load(fh)
    plants = [Plant(d) for d in data["plants"]]
    p30 = next(p for p in plants if p.speed == 30)
    gain, pullback, theta0 = passive_maps(data["passive"])
    print(f"numpy {np.__version__}, scipy {scipy.__version__}, plants: {len(plants)} x n = {p30.A.shape[0]}")

    # 1. One evaluation.
    th = theta0.copy()
    for label, fo in (("straightforward", False), ("factor-once", True)):
        prob = Problem(p30, gain, pullback, factor_once=fo)
        j, g = prob.cost_grad(th)
        med, best = median_time(lambda: prob.cost_grad(th))
        print(f"eval cost+gradient [{label}]: median {med * 1e6:.0f} us (min {best * 1e6:.0f} us), J = {j:.9g}")
    ac = p30.A + p30.B2 @ gain(th) @ p30.C2
    med, _ = median_time(lambda: np.linalg.eigvals(ac))
    print(f"  of which numpy eigvals(Ac): {med * 1e6:.0f} us")
    med, _ = median_time(lambda: sla.schur(ac, output="real"))
    print(f"  scipy schur(Ac) (dgees): {med * 1e6:.0f} us")

    # 2. Passive optimization at 30 m/s.
    prob = Problem(p30, gain, pullback)
    res, th_opt, j0 = bfgs(prob, theta0, np.abs(theta0))
    j, g = prob.cost_grad(th_opt)
    print(
        f"passive 30 m/s: {res.nit} iterations, {res.nfev} evaluations, status {res.status} ({res.message}), "
        f"||H||2 = {np.sqrt(j):.6f}, k,c = {np.round(th_opt**2, 1).tolist()}, "
        f"max|dJ/dxi| = {np.max(np.abs(g * np.abs(theta0))):.2e}"
    )
    med, best = median_time(lambda: bfgs(Problem(p30, gain, pullback), theta0, np.abs(theta0)), repeat=5)
    print(f"passive optimization 30 m/s: median {med * 1e3:.2f} ms (min {best * 1e3:.2f} ms)")

    # 3. Sweep.
    its, nfev, results = sweep(plants, gain, pullback, theta0)
    bad = [r for r in results if r[2] != 0]
    print(f"sweep 36 speeds: {its} iterations, {nfev} evaluations, {len(bad)} runs with status != 0: {bad[:3]}")
    med, best = median_time(lambda: sweep(plants, gain, pullback, theta0), min_time=4.0, repeat=3)
    print(f"sweep 36 speeds: median {med * 1e3:.1f} ms (min {best * 1e3:.1f} ms)")

    # 4. Active design.
    f0 = np.array(data["active"]["gain0"], dtype=float)
    col = np.array(data["active"]["column_scales"], dtype=float)
    ga, pa = active_maps(f0.shape)
    th0a = f0.reshape(-1).copy()
    sc = np.tile(col, f0.shape[0])
    proba = Problem(p30, ga, pa)
    res, tha, j0 = bfgs(proba, th0a, sc)
    j, g = proba.cost_grad(tha)
    print(
        f"active 30 m/s: {res.nit} iterations, {res.nfev} evaluations, status {res.status} ({res.message}), "
        f"||H||2 = {np.sqrt(j):.6f}, max|dJ/dxi| = {np.max(np.abs(g * sc)):.2e}"
    )
    med, best = median_time(lambda: bfgs(Problem(p30, ga, pa), th0a, sc), min_time=3.0, repeat=3)
    print(f"active design 30 m/s: median {med * 1e3:.1f} ms (min {best * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
