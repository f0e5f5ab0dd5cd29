"""Long calls release the GIL.

Two checks: (1) deterministic: while one thread is inside a Rust optimization, another thread
runs Python code (impossible if the GIL were held for the call); (2) timing, with a generous
margin and retries because the 2-core machine is shared: two threads optimizing at once take
less wall time than the same two runs in sequence, or use more than one core's CPU time.
"""

import threading
import time

import pytest

from structured_h2 import vehicles

ACTIVE = {"structure": {"kind": "active-sof"}, "optimizer": {"max_iterations": 60}}


def one_run():
    return vehicles.optimize(vehicles.Config.from_dict(ACTIVE))


def test_other_threads_run_python_during_an_optimization():
    cfg = vehicles.Config.from_dict(ACTIVE)
    started = threading.Event()
    done = threading.Event()

    def worker():
        started.set()
        vehicles.optimize(cfg)
        done.set()

    t = threading.Thread(target=worker)
    t.start()
    started.wait(30)
    n = 0
    while not done.is_set():
        n += 1  # pure Python work in this thread while the optimizer runs in the other
    t.join()
    assert n > 1000


def test_two_threads_faster_than_sequence():
    one_run()  # warm up
    ratios = []
    for _ in range(3):
        c0, t0 = time.process_time(), time.perf_counter()
        one_run()
        one_run()
        seq = time.perf_counter() - t0
        cpu_seq = time.process_time() - c0
        threads = [threading.Thread(target=one_run) for _ in range(2)]
        c0, t0 = time.process_time(), time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        par = time.perf_counter() - t0
        cpu_par = time.process_time() - c0
        # cores this process got: in sequence (at most 1) and with two threads (up to 2 when
        # the GIL is released and the machine has a free core; at most 1 if it were held)
        cores_seq, cores_par = cpu_seq / seq, cpu_par / par
        ratios.append((round(par / seq, 3), round(cores_seq, 2), round(cores_par, 2)))
        if par < 0.85 * seq or cores_par > max(1.1, 1.15 * cores_seq):
            return
    if max(r[1] for r in ratios) < 0.8:
        pytest.skip(
            "the machine is too loaded to compare timings (one run got less than 0.8 of a core: "
            f"(parallel/sequential wall, cores in sequence, cores with two threads) = {ratios}); "
            "the GIL release is still checked by test_other_threads_run_python_during_an_optimization"
        )
    raise AssertionError(
        "two threads never overlapped: (parallel/sequential wall, cores in sequence, cores with "
        f"two threads) = {ratios}"
    )
