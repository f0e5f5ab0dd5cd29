#!/usr/bin/env python3
"""Side-by-side timing of scipy's real Schur and continuous Lyapunov solver at n = 8, 16, 28, 64.

Runs the same kind of problem as `crates/lti-core/benches/lti_core.rs`: a random matrix M with
entries uniform in [-1, 1], shifted to A = M - (g + 0.1) I where g is the Gershgorin radius of
the symmetric part of M (so A is stable with complex pairs), and Q = B B^T with B of size n x 3.
(The numbers come from numpy's seeded generator, not ChaCha8, so the matrices are statistically
alike rather than bit-identical; timings of dense O(n^3) kernels depend only on n and the
spectrum type.)

Usage (from the workspace root):
    python3 benches/scipy_lyapunov.py            # creates benches/.venv on first run

It creates a virtual environment in benches/.venv, installs numpy and scipy there with pip, and
re-executes itself inside it. It prints, per n, the median and minimum of many timed runs of
  scipy.linalg.schur(A, output='real')                   (LAPACK dgees)
  scipy.linalg.solve_continuous_lyapunov(A, -Q)          (dgees + dtrsyl, A X + X A^T + Q = 0)
  the H2 norm sqrt(trace(C P C^T)) with P from solve_continuous_lyapunov(A, -B B^T), B n x 3
  and C 12 x n (what `h2_norm` computes; scipy has no H2-norm routine, and this path does not
  balance A, which lti-core's `h2_norm` does),
  the pair at n = 28: scipy does not expose Bartels-Stewart on a given Schur form, so the pair
  is two solve_continuous_lyapunov calls (A and A^T), what a straightforward scipy optimizer
  does.
BLAS/LAPACK run single-threaded (OPENBLAS_NUM_THREADS=1 etc.), like the Rust benches.
"""
import sys
import timeit



def ensure_venv():
    from venv_bootstrap import ensure_venv as bootstrap

    bootstrap(__file__)


def inputs(n, seed):
    import numpy as np

    rng = np.random.default_rng(seed)
    m = rng.uniform(-1.0, 1.0, (n, n))
    sym = 0.5 * (m + m.T)
    g = np.abs(sym).sum(axis=1).max()
    a = m - (g + 0.1) * np.eye(n)
    b = rng.uniform(-1.0, 1.0, (n, 3))
    return a, b @ b.T


def timeit_us(fn, min_time=1.0):
    t = timeit.Timer(fn)
    number, _ = t.autorange()
    reps = max(5, int(min_time / max(t.timeit(number) / number, 1e-9) / number))
    runs = t.repeat(repeat=min(reps, 50), number=number)
    per = sorted(r / number * 1e6 for r in runs)
    return per[len(per) // 2], per[0]


def main():
    ensure_venv()
    import numpy as np
    import scipy
    import scipy.linalg as sl

    print(f"numpy {np.__version__}, scipy {scipy.__version__}, python {sys.version.split()[0]}")
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg.get("Build Dependencies", {}).get("blas", {}).get("name", "?")
        print(f"BLAS: {blas}")
    except Exception:  # older numpy
        pass
    print(f"{'task':<34}{'n':>4}{'median us':>12}{'min us':>10}{'rel.resid':>11}")
    for n in (8, 16, 28, 64):
        a, q = inputs(n, 42 + n)
        x = sl.solve_continuous_lyapunov(a, -q)
        hrng = np.random.default_rng(1000 + n)
        hb = hrng.uniform(-1.0, 1.0, (n, 3))
        hc = hrng.uniform(-1.0, 1.0, (12, n))

        def h2():
            p = sl.solve_continuous_lyapunov(a, -(hb @ hb.T))
            return np.sqrt(np.trace(hc @ p @ hc.T))

        res = np.linalg.norm(a @ x + x @ a.T + q) / (
            np.linalg.norm(a) * np.linalg.norm(x) + np.linalg.norm(q)
        )
        rows = [
            ("schur (dgees)", lambda: sl.schur(a, output="real")),
            ("solve_continuous_lyapunov", lambda: sl.solve_continuous_lyapunov(a, -q)),
            (
                "pair: 2x solve_continuous_lyapunov",
                lambda: (
                    sl.solve_continuous_lyapunov(a, -q),
                    sl.solve_continuous_lyapunov(a.T, -q),
                ),
            ),
            ("h2 norm (lyapunov + trace)", h2),
        ]
        for name, fn in rows:
            if name.startswith("pair") and n != 28:
                continue
            med, mn = timeit_us(fn)
            r = f"{res:.1e}" if name.startswith("solve") else ""
            print(f"{name:<34}{n:>4}{med:>12.1f}{mn:>10.1f}{r:>11}")


if __name__ == "__main__":
    main()
