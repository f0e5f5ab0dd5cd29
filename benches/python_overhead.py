#!/usr/bin/env python3
"""Python-side costs of the `structured_h2` package (crates/python), in one run:

  1. per-call time of `h2.cost_and_gradient` on a 1-state plant (the Rust work is well under
     a microsecond: this is the fixed cost of a call from Python: argument conversion, the
     evaluator's set-up, releasing and re-taking the GIL, the result arrays);
  2. per-call time of `h2.cost_and_gradient` on the paper's full car at 30 m/s (28 states),
     to compare with the Rust criterion figure of the same evaluation
     (`cargo bench -p vehicle-models --bench pipeline`, docs/performance.md);
  3. the paper's passive optimization at 30 m/s from the nominal design, from Python
     (`h2.optimize` on the plant, and `vehicles.optimize(Config.paper())` including the plant
     assembly and the Table 3 report), against the scipy implementation of
     benches/scipy_pipeline.py (factor-once evaluator + scipy BFGS) on the same matrices.

Run inside the package's virtual environment (`cargo xtask test` creates target/python-venv):
    target/python-venv/bin/python benches/python_overhead.py
BLAS/LAPACK single-threaded, like the Rust benches.
"""
import os
import sys

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
os.environ["SCIPY_BENCH_IN_VENV"] = "1"  # use this interpreter, not benches/.venv
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import scipy_pipeline as ref  # noqa: E402
from structured_h2 import h2, vehicles  # noqa: E402


def main():
    # 1. Fixed cost of a call.
    p1 = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    s1 = h2.LinearStructure(1, 1)
    s1.add("k", [(0, 0, -1.0)], transform="square")
    th1 = np.array([2.0])
    med, best = ref.median_time(lambda: h2.cost_and_gradient(p1, s1, th1))
    print(f"cost_and_gradient, 1-state plant (fixed per-call cost): median {med * 1e6:.2f} us (min {best * 1e6:.2f} us)")

    # 2. The full car.
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    p, s, th0 = vp.plant, vp.structure, np.asarray(vp.theta0)
    med, best = ref.median_time(lambda: h2.cost_and_gradient(p, s, th0))
    print(f"cost_and_gradient, full car 30 m/s: median {med * 1e6:.1f} us (min {best * 1e6:.1f} us)")

    # 3. Passive optimization: Python package vs scipy on the same matrices.
    res = h2.optimize(p, s, th0)
    print(
        f"h2.optimize passive 30 m/s: {res.iterations} iterations, {res.evaluations} evaluations, "
        f"{res.termination}, ||H||2 = {res.h2_norm:.6f}, k,c = {np.round(res.values, 1).tolist()}"
    )
    med_rs, best_rs = ref.median_time(lambda: h2.optimize(p, s, th0))
    print(f"h2.optimize passive 30 m/s: median {med_rs * 1e3:.3f} ms (min {best_rs * 1e3:.3f} ms)")
    cfg = vehicles.Config.paper()
    med_cfg, best_cfg = ref.median_time(lambda: vehicles.optimize(cfg))
    print(f"vehicles.optimize(Config.paper()) (plant + optimize + report): median {med_cfg * 1e3:.3f} ms (min {best_cfg * 1e3:.3f} ms)")

    plant = ref.Plant({k: getattr(p, k).tolist() for k in ("A", "B1", "B2", "C1", "D12", "C2")} | {"speed": 30.0})
    es = [s.gain(np.eye(len(s))[i]) for i in range(len(s))]  # F = sum theta_i^2 E_i (F0 = 0)

    def gain(theta):
        return sum(t * t * e for t, e in zip(theta, es))

    def pullback(theta, djdf):
        return np.array([2.0 * t * np.sum(e * djdf) for t, e in zip(theta, es)])

    r, th_sp, _ = ref.bfgs(ref.Problem(plant, gain, pullback), th0, np.abs(th0))
    print(f"scipy passive 30 m/s: {r.nit} iterations, {r.nfev} evaluations, status {r.status}, k,c = {np.round(th_sp**2, 1).tolist()}")
    med_sp, best_sp = ref.median_time(lambda: ref.bfgs(ref.Problem(plant, gain, pullback), th0, np.abs(th0)))
    print(f"scipy passive 30 m/s: median {med_sp * 1e3:.2f} ms (min {best_sp * 1e3:.2f} ms)")
    print(f"ratio scipy / h2.optimize: {med_sp / med_rs:.1f}x (medians), scipy / vehicles.optimize: {med_sp / med_cfg:.1f}x")


if __name__ == "__main__":
    main()
