#!/usr/bin/env python3
"""Python-side costs of the `structured_h2` package (crates/python), in one run:

  1. the per-call overhead of evaluating from Python on the paper's full car at 30 m/s
     (28 states, 4 parameters): `h2.Evaluator.cost_and_gradient` / `.cost` timed exactly as
     the Rust criterion benches `pipeline/evaluate cost+gradient` and `pipeline/evaluate cost
     only` time `structured_h2::Evaluator` (one evaluator, calls alternating between theta0
     and theta0 with theta[0] * (1 + 1e-6), so that its cache never hits), minus the Rust
     time: the criterion samples of `cargo bench -p vehicle-models --bench pipeline`, read from
     target/criterion (run with `--criterion N` to run that bench N times first, in the same sitting).
     Also with the GIL kept (`release_gil=False`), with the gradient into a caller's array
     (`out=`), and the one-shot `h2.cost_and_gradient` (a new Rust evaluator per call);
  2. the fixed cost of a call on a 1-state plant (the Rust work is well under a microsecond);
  3. the paper's passive optimization at 30 m/s from the nominal design, from Python
     (`h2.optimize` on the plant, and `vehicles.optimize(Config.paper())` including the plant
     assembly and the Table 3 report), against the scipy implementation of
     benches/scipy_pipeline.py (factor-once evaluator + scipy BFGS) on the same matrices.

Each Python figure is a per-call time: samples of a batch of calls (a batch takes about
`--sample-ms`), their median and their minimum, like criterion's samples; the minimum is the
least disturbed by other processes on a shared machine. The load average is printed.

Run inside the package's virtual environment (`cargo xtask test` creates target/python-venv,
which holds the package built in release mode):
    target/python-venv/bin/python benches/python_overhead.py [--criterion 3] [--skip-scipy]
BLAS/LAPACK single-threaded, like the Rust benches.
"""
import argparse
import json
import os
import subprocess
import sys
import time

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
os.environ["SCIPY_BENCH_IN_VENV"] = "1"  # use this interpreter, not benches/.venv
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

from structured_h2 import h2, vehicles  # noqa: E402

CRITERION = os.path.join(ROOT, "target", "criterion", "pipeline")
RUST_BENCHES = {"cost_and_gradient": "evaluate cost+gradient", "cost": "evaluate cost only"}


def load():
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def per_call(batch, samples, sample_s):
    """`batch(k)` makes k calls; returns the per-call times (s) of `samples` batches of about
    `sample_s` each."""
    k = 1
    while True:
        t0 = time.perf_counter()
        batch(k)
        dt = time.perf_counter() - t0
        if dt >= sample_s / 4 or k >= 1 << 24:
            break
        k *= 2
    k = max(1, int(k * sample_s / max(dt, 1e-9)))
    out = []
    for _ in range(samples):
        t0 = time.perf_counter()
        batch(k)
        out.append((time.perf_counter() - t0) / k)
    return np.array(out)


def alternating(call, th0, ev=None):
    """Batches of `call(theta)` alternating between two points, as the criterion bench does
    (`ev`: the evaluator `call` uses, whose cache must never hit)."""
    th_a = np.array(th0, dtype=float)
    th_b = th_a.copy()
    th_b[0] *= 1.0 + 1e-6
    ths = (th_b, th_a)

    def batch(k):
        # go on alternating across batches and cases sharing an evaluator: no call repeats the
        # point of the call before it
        j = _FLIP.setdefault(id(ev), 0)
        for i in range(j, j + k):
            call(ths[i & 1])
        _FLIP[id(ev)] += k
        batch.calls += k

    batch.calls = 0
    return batch


_FLIP = {}


def read_criterion(name):
    """Per-iteration times (s) of criterion's samples of `pipeline/<name>`, and the file's age."""
    path = os.path.join(CRITERION, name, "new", "sample.json")
    if not os.path.exists(path):
        return None, None
    with open(path) as fh:
        d = json.load(fh)
    t = np.array(d["times"]) / np.array(d["iters"]) * 1e-9
    return t, time.time() - os.path.getmtime(path)


_RUST = {}


def rust_samples(name):
    """The samples of every `--criterion` run of this invocation, else the last saved ones."""
    if name in _RUST:
        return np.concatenate(_RUST[name]), 0.0
    return read_criterion(name)


def us(t):
    return f"median {np.median(t) * 1e6:7.2f} us, min {np.min(t) * 1e6:7.2f} us"


def overhead_section(args):
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    p, s, th0 = vp.plant, vp.structure, np.asarray(vp.theta0)
    n, reps = args.samples, args.repeats
    ev = h2.Evaluator(p, s)
    ev_gil = h2.Evaluator(p, s, release_gil=False)
    out = np.empty(len(s))
    cases = {
        "cost_and_gradient": [
            ("Evaluator.cost_and_gradient", alternating(ev.cost_and_gradient, th0, ev)),
            ("  same, out=", alternating(lambda t: ev.cost_and_gradient(t, out=out), th0, ev)),
            ("  same, release_gil=False", alternating(ev_gil.cost_and_gradient, th0, ev_gil)),
            ("  same, release_gil=False, out=", alternating(lambda t: ev_gil.cost_and_gradient(t, out=out), th0, ev_gil)),
            ("h2.cost_and_gradient (one-shot)", alternating(lambda t: h2.cost_and_gradient(p, s, t), th0)),
        ],
        "cost": [
            ("Evaluator.cost", alternating(ev.cost, th0, ev)),
            ("  same, release_gil=False", alternating(ev_gil.cost, th0, ev_gil)),
        ],
    }
    print(f"1. full car 30 m/s, per call ({n} samples of ~{args.sample_ms} ms, best of {reps} runs; {load()})")
    for kind, rows in cases.items():
        rust, age = rust_samples(RUST_BENCHES[kind])
        if rust is None:
            print(f"   Rust criterion `pipeline/{RUST_BENCHES[kind]}`: no results in {CRITERION} (run with --criterion)")
        else:
            print(f"   Rust criterion `pipeline/{RUST_BENCHES[kind]}` ({len(rust)} samples, {age / 60:.0f} min old) {us(rust)}")
        for label, batch in rows:
            evaluators = [e for e in (ev, ev_gil) if label.startswith(("Evaluator", "  "))]
            before = sum(e.evaluations for e in evaluators)
            runs = [per_call(batch, n, args.sample_ms / 1e3) for _ in range(reps)]
            best = min(runs, key=np.min)  # the run least disturbed by other processes
            if evaluators:
                # every call factored a new closed loop: no cache hit inflates the figure
                assert sum(e.evaluations for e in evaluators) - before == batch.calls, label
            line = f"   {label:34s} {us(best)}"
            if rust is not None:
                line += (
                    f"  overhead: {(np.median(best) - np.median(rust)) * 1e6:+6.2f} us (medians), "
                    f"{(np.min(best) - np.min(rust)) * 1e6:+6.2f} us (minima)"
                )
            print(line)
    print(f"   ({load()})")


def fixed_cost_section(args):
    p1 = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    s1 = h2.LinearStructure(1, 1)
    s1.add("k", [(0, 0, -1.0)], transform="square")
    ev, ev_gil = h2.Evaluator(p1, s1), h2.Evaluator(p1, s1, release_gil=False)
    out = np.empty(1)
    th = [2.0]
    rows = [
        ("Evaluator.cost_and_gradient", alternating(ev.cost_and_gradient, th, ev)),
        ("  same, out=", alternating(lambda t: ev.cost_and_gradient(t, out=out), th, ev)),
        ("  same, release_gil=False", alternating(ev_gil.cost_and_gradient, th, ev_gil)),
        ("Evaluator.cost", alternating(ev.cost, th, ev)),
        ("  same, release_gil=False", alternating(ev_gil.cost, th, ev_gil)),
        ("h2.cost_and_gradient (one-shot)", alternating(lambda t: h2.cost_and_gradient(p1, s1, t), th)),
        ("Python loop alone (lambda t: None)", alternating(lambda t: None, th)),
    ]
    print(f"2. 1-state plant, per call (the fixed cost of a call; {load()})")
    for label, batch in rows:
        best = min((per_call(batch, args.samples, args.sample_ms / 1e3) for _ in range(args.repeats)), key=np.min)
        print(f"   {label:34s} {us(best)}")


def median_time(fn, repeat=7):
    import scipy_pipeline as ref

    return ref.median_time(fn, repeat=repeat)


def optimization_section(args):
    import scipy_pipeline as ref

    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    p, s, th0 = vp.plant, vp.structure, np.asarray(vp.theta0)
    res = h2.optimize(p, s, th0)
    print(f"3. passive optimization 30 m/s ({load()})")
    print(
        f"   h2.optimize: {res.iterations} iterations, {res.evaluations} evaluations, "
        f"{res.termination}, ||H||2 = {res.h2_norm:.6f}, k,c = {np.round(res.values, 1).tolist()}"
    )
    med_rs, best_rs = median_time(lambda: h2.optimize(p, s, th0))
    print(f"   h2.optimize: median {med_rs * 1e3:.3f} ms (min {best_rs * 1e3:.3f} ms)")
    cfg = vehicles.Config.paper()
    med_cfg, best_cfg = median_time(lambda: vehicles.optimize(cfg))
    print(f"   vehicles.optimize(Config.paper()) (plant + optimize + report): median {med_cfg * 1e3:.3f} ms (min {best_cfg * 1e3:.3f} ms)")
    if args.skip_scipy:
        return
    plant = ref.Plant({k: getattr(p, k).tolist() for k in ("A", "B1", "B2", "C1", "D12", "C2")} | {"speed": 30.0})
    es = [s.gain(np.eye(len(s))[i]) for i in range(len(s))]  # F = sum theta_i^2 E_i (F0 = 0)

    def gain(theta):
        return sum(t * t * e for t, e in zip(theta, es))

    def pullback(theta, djdf):
        return np.array([2.0 * t * np.sum(e * djdf) for t, e in zip(theta, es)])

    r, th_sp, _ = ref.bfgs(ref.Problem(plant, gain, pullback), th0, np.abs(th0))
    print(f"   scipy: {r.nit} iterations, {r.nfev} evaluations, status {r.status}, k,c = {np.round(th_sp**2, 1).tolist()}")
    med_sp, best_sp = median_time(lambda: ref.bfgs(ref.Problem(plant, gain, pullback), th0, np.abs(th0)), repeat=5)
    print(f"   scipy: median {med_sp * 1e3:.2f} ms (min {best_sp * 1e3:.2f} ms)")
    print(f"   ratio scipy / h2.optimize: {med_sp / med_rs:.1f}x (medians), scipy / vehicles.optimize: {med_sp / med_cfg:.1f}x")


def run_criterion(runs):
    """Runs the two criterion evaluation benches `runs` times, keeping every run's samples
    (short samples, as the Python ones: their minimum is the least disturbed)."""
    cmd = ["cargo", "bench", "-p", "vehicle-models", "--bench", "pipeline", "--",
           "--warm-up-time", "0.5", "--measurement-time", "1", "evaluate cost"]
    print(f"running {runs} x {' '.join(cmd)} ({load()})", flush=True)
    for _ in range(runs):
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for name in RUST_BENCHES.values():
            _RUST.setdefault(name, []).append(read_criterion(name)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--criterion", type=int, default=0, metavar="RUNS",
                    help="run the Rust criterion benches RUNS times first (e.g. 3)")
    ap.add_argument("--skip-scipy", action="store_true", help="skip the scipy optimization (slow)")
    ap.add_argument("--samples", type=int, default=60, help="samples per run (default 60)")
    ap.add_argument("--sample-ms", type=float, default=5.0, help="duration of a sample (default 5 ms)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per figure; the best one is shown (default 3)")
    args = ap.parse_args()
    if args.criterion:
        run_criterion(args.criterion)
    overhead_section(args)
    fixed_cost_section(args)
    optimization_section(args)


if __name__ == "__main__":
    main()
