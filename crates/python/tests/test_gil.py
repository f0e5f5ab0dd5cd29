"""Long calls release the GIL.

Two kinds of checks:

1. Deterministic (no timing): with a switch interval of 30 s no thread gives up the GIL unless
   it blocks or releases it. A worker thread runs Rust calls while the main thread, waiting for
   the GIL, counts Python steps until the worker is done. If the calls release the GIL the main
   thread gets it at the first call and runs all its steps before the worker can finish; if
   they held it, the worker would finish first and the main thread would count nothing. The
   `release_gil=False` evaluator is the negative control: the same measurement reads 0.

2. Parallelism (timing, on the shared 2-core machine): two threads optimizing at once use more
   than 1.3 cores (CPU time of the process over wall time; with the GIL held it cannot exceed
   one core, whatever the load), so they finish in less than 1/1.3 of the time the same work
   takes in sequence. A control workload that certainly runs in
   parallel (two threads hashing large buffers: `hashlib` releases the GIL) is measured just
   before and just after each try: the test fails only when the control got two cores on both
   sides of a try and the optimizations did not, in every try; when the machine cannot give the
   control two cores it is skipped with the numbers (check 1 still holds).
"""

import hashlib
import math
import sys
import threading
import time

import numpy as np
import pytest

from structured_h2 import h2, vehicles

ACTIVE = {"structure": {"kind": "active-sof"}, "optimizer": {"max_iterations": 60}}


def one_run():
    return vehicles.optimize(vehicles.Config.from_dict(ACTIVE))


def steps_while_running(call, steps=20000):
    """Main-thread Python steps (at most `steps`) while another thread runs `call()`, with a
    switch interval so long that the GIL changes hands only when a thread blocks or releases
    it."""
    started, done = threading.Event(), threading.Event()

    def worker():
        started.set()
        call()
        done.set()

    old = sys.getswitchinterval()
    sys.setswitchinterval(30.0)
    try:
        t = threading.Thread(target=worker)
        t.start()
        started.wait(60)
        n = 0
        while n < steps and not done.is_set():
            n += 1
        t.join()
    finally:
        sys.setswitchinterval(old)
    return n


def test_other_threads_run_python_during_an_optimization():
    cfg = vehicles.Config.from_dict(ACTIVE)
    assert steps_while_running(lambda: [vehicles.optimize(cfg) for _ in range(30)]) == 20000


def test_evaluator_releases_the_gil_and_the_control_does_not():
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    th = [np.asarray(vp.theta0), np.asarray(vp.theta0) * 1.001]

    def calls(ev):
        return lambda: [ev.cost_and_gradient(th[i % 2]) for i in range(2000)]

    assert steps_while_running(calls(vp.evaluator())) == 20000
    assert steps_while_running(calls(vp.evaluator(release_gil=False))) == 0
    # the one-shot functions release it too
    assert steps_while_running(
        lambda: [h2.cost_and_gradient(vp.plant, vp.structure, th[i % 2]) for i in range(2000)]
    ) == 20000


def cores_used(fn, threads=2):
    """CPU time of this process per wall time while `threads` threads run `fn` once each."""
    ts = [threading.Thread(target=fn) for _ in range(threads)]
    c0, t0 = time.process_time(), time.perf_counter()
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return (time.process_time() - c0) / (time.perf_counter() - t0), time.perf_counter() - t0


def repeated(fn, seconds):
    """`fn` repeated to take about `seconds` of one thread's time."""
    t0 = time.perf_counter()
    fn()
    k = max(1, math.ceil(seconds / max(time.perf_counter() - t0, 1e-6)))

    def run():
        for _ in range(k):
            fn()

    return run


def test_two_threads_optimize_in_parallel():
    one_run()  # warm up
    buf = bytes(4 << 20)
    work = repeated(one_run, 0.15)
    control = repeated(lambda: hashlib.sha256(buf).digest(), 0.15)
    tries = []
    for _ in range(5):
        before, _ = cores_used(control)
        cores, wall = cores_used(work)
        after, _ = cores_used(control)
        tries.append(
            {"control": (round(before, 2), round(after, 2)), "cores": round(cores, 2),
             "wall": round(wall, 3)}
        )
        # with the GIL held two threads use at most one core between them
        if cores > 1.3:
            return
    if not any(min(t["control"]) >= 1.6 for t in tries):
        pytest.skip(
            "the machine did not give two threads two cores even for the control workload: "
            f"{tries}; the GIL release is checked deterministically by the other tests here"
        )
    raise AssertionError(f"the control ran on two cores but two optimizations did not: {tries}")
