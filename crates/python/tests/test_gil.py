"""Long calls release the GIL.

Two checks: (1) deterministic: while one thread is inside a Rust optimization, another thread
runs Python code (impossible if the GIL were held for the call); (2) timing, with a generous
margin and retries because the 2-core machine is shared: two threads optimizing at once take
less wall time than the same two runs in sequence, or use more than one core's CPU time.
"""

import threading
import time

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
        t0 = time.perf_counter()
        one_run()
        one_run()
        seq = time.perf_counter() - t0
        threads = [threading.Thread(target=one_run) for _ in range(2)]
        c0, t0 = time.process_time(), time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        par = time.perf_counter() - t0
        cpu = time.process_time() - c0
        ratios.append((par / seq, cpu / par))
        if par < 0.85 * seq or cpu / par > 1.3:
            return
    raise AssertionError(
        f"two threads never overlapped (parallel/sequential wall, CPU/wall): {ratios}"
    )
