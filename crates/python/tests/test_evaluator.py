"""The persistent `h2.Evaluator`: the one-shot functions' numbers to the last bit, the gradient
against finite differences, bad input naming the argument, unstable points, the vehicles
layer's `evaluator()` methods, and one object used from several threads at once."""

import sys
import threading

import numpy as np
import pytest

import structured_h2 as sh2
from structured_h2 import h2, vehicles
from conftest import fd_gradient, stable_matrix


@pytest.fixture(scope="module")
def car():
    return vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})


def random_plant(rng, d21):
    """An 8-state plant, 2 controls, 3 measurements; with `d21` a measurement noise D21 != 0
    (and D12 = 0, so that D12 F D21 = 0 and the cost is finite)."""
    n, m, p, nw, nz = 8, 2, 3, 2, 4
    a = stable_matrix(rng, n, shift=1.0)
    b1, b2, c2 = rng.standard_normal((n, nw)), rng.standard_normal((n, m)), rng.standard_normal((p, n))
    if d21:
        return h2.Plant(a, b1, b2, rng.standard_normal((nz, n)), np.zeros((nz, m)), c2,
                        D21=rng.standard_normal((p, nw)))
    c1 = np.vstack([rng.standard_normal((nz - m, n)), np.zeros((m, n))])
    d12 = np.vstack([np.zeros((nz - m, m)), np.eye(m)])
    return h2.Plant(a, b1, b2, c1, d12, c2)


def assert_same_report(r, ref):
    for k in ("cost", "h2_norm", "abscissa", "stable"):
        assert getattr(r, k) == getattr(ref, k) or (
            np.isnan(getattr(ref, k)) and np.isnan(getattr(r, k))
        ), k
    for k in ("output_rms", "gain", "values"):
        np.testing.assert_array_equal(getattr(r, k), getattr(ref, k), err_msg=k)


def check_against_one_shot(plant, structure, thetas):
    """Every method of one Evaluator, called in a mixed order (so that its cache of the last
    theta is hit and missed), against fresh one-shot calls at the same theta: identical bits."""
    ev = h2.Evaluator(plant, structure)
    for k, th in enumerate(thetas):
        j_ref, g_ref = h2.cost_and_gradient(plant, structure, th)
        rep_ref = h2.evaluate(plant, structure, th)
        calls = ["cost", "grad", "report", "stability"]
        calls = calls[k % 4:] + calls[:k % 4]  # rotate the order per point
        for c in calls + ["grad", "cost"]:  # and a second look at the same point
            if c == "cost":
                assert ev.cost(th) == j_ref
            elif c == "grad":
                j, g = ev.cost_and_gradient(th)
                assert j == j_ref
                np.testing.assert_array_equal(g, g_ref)
            elif c == "report":
                assert_same_report(ev.report(th), rep_ref)
            else:
                st = ev.stability(th)
                assert st.abscissa == rep_ref.abscissa and st.stable == rep_ref.stable
    return ev


def test_same_numbers_as_one_shot_functions_paper_car(car):
    th0 = np.asarray(car.theta0)
    opt = h2.optimize(car.plant, car.structure, th0).theta
    unstable = np.array([1e-3, 1e-3, 1e-3, 1e-3])  # springs and dampers ~0: the car floats
    assert h2.cost_and_gradient(car.plant, car.structure, unstable)[0] == np.inf
    thetas = [th0, th0 * 1.01, opt, unstable, th0, opt * (1 - 1e-9), th0 * 0.5]
    ev = check_against_one_shot(car.plant, car.structure, thetas)
    # one factorization per new theta point visited in a row (repeats at a point reuse it)
    assert 0 < ev.evaluations <= 4 * len(thetas)


@pytest.mark.parametrize("d21", [False, True])
def test_same_numbers_as_one_shot_functions_full_sof(rng, d21):
    plant = random_plant(rng, d21)
    s = h2.FullStaticOutputFeedback(2, 3)
    thetas = [0.05 * rng.standard_normal(len(s)) for _ in range(4)] + [np.full(len(s), 50.0)]
    check_against_one_shot(plant, s, thetas)


def test_multimodel_evaluator_matches_one_shot(car):
    p10 = vehicles.build_plant("full-car-8dof", {"road": {"speed": 10.0}}).plant
    mm = h2.MultiModel([(p10, 1.0), (car.plant, 3.0)])
    ev = h2.Evaluator(mm, car.structure)
    assert ev.n_models == 2
    for th in [car.theta0, np.asarray(car.theta0) * 1.1]:
        j_ref, g_ref = h2.cost_and_gradient(mm, car.structure, th)
        j, g = ev.cost_and_gradient(th)
        assert j == j_ref and ev.cost(th) == j_ref
        np.testing.assert_array_equal(g, g_ref)
        reps = ev.report(th)
        assert isinstance(reps, list) and len(reps) == 2
        assert_same_report(reps[0], h2.evaluate(p10, car.structure, th))
        assert_same_report(reps[1], h2.evaluate(car.plant, car.structure, th))
        # the least stable plant decides
        st = ev.stability(th)
        assert st.abscissa == max(r.abscissa for r in reps)


def test_gradient_matches_finite_differences(car, rng):
    ev = car.evaluator()
    th = np.asarray(car.theta0) * 1.05
    j, g = ev.cost_and_gradient(th)
    fd = fd_gradient(ev.cost, th)
    np.testing.assert_allclose(g, fd, rtol=2e-5, atol=1e-9 * abs(j))
    plant, s = random_plant(rng, True), h2.FullStaticOutputFeedback(2, 3)
    ev = h2.Evaluator(plant, s)
    th = 0.05 * rng.standard_normal(len(s))
    j, g = ev.cost_and_gradient(th)
    assert np.isfinite(j)
    np.testing.assert_allclose(g, fd_gradient(ev.cost, th), rtol=1e-5, atol=1e-8 * abs(j))


def test_stability_is_the_spectrum_and_the_margin(car):
    ev = car.evaluator()
    for th in [car.theta0, np.asarray(car.theta0) * 0.5, np.full(4, 1e-3)]:
        st = ev.stability(th)
        ac = car.plant.close(car.structure.gain(th))[0]
        assert st.abscissa == pytest.approx(np.max(np.linalg.eigvals(ac).real), rel=1e-9, abs=1e-7)
        # NUMERICAL_MARGIN * n * eps * ||Ac||_F
        assert st.margin == pytest.approx(1e3 * 28 * np.finfo(float).eps * np.linalg.norm(ac), rel=1e-12)
        assert st.stable == (st.abscissa < -st.margin)


def test_out_array_is_filled_and_returned(car):
    ev = car.evaluator()
    th = np.asarray(car.theta0)
    j_ref, g_ref = ev.cost_and_gradient(th)
    out = np.full(4, np.nan)
    j, g = ev.cost_and_gradient(th * 1.0, out=out)
    assert g is out and j == j_ref
    np.testing.assert_array_equal(out, g_ref)
    big = np.full(8, -7.0)
    j, g = ev.cost_and_gradient(th, out=big[::2])  # a strided view
    np.testing.assert_array_equal(big[::2], g_ref)
    np.testing.assert_array_equal(big[1::2], -7.0)
    # unstable: inf and a zeroed gradient, in `out` too
    j, g = ev.cost_and_gradient(np.full(4, 1e-3), out=out)
    assert j == np.inf and g is out and not np.any(out)


def test_theta_in_any_layout_gives_the_same_bits(car):
    ev = car.evaluator()
    th = np.asarray(car.theta0) * 1.02
    ref = ev.cost_and_gradient(th)
    wide = np.zeros(12)
    wide[::3] = th
    for t in [th.tolist(), tuple(th), wide[::3], np.asfortranarray(th), th[::-1].copy()[::-1]]:
        j, g = ev.cost_and_gradient(t)
        assert j == ref[0]
        np.testing.assert_array_equal(g, ref[1])


def test_bad_input_is_valueerror_naming_the_argument(car):
    ev = car.evaluator()
    th = np.asarray(car.theta0)
    with pytest.raises(ValueError, match=r"`theta` has 3 entries, the structure has 4"):
        ev.cost(th[:3])
    with pytest.raises(ValueError, match=r"`theta` must be a 1-D array, got shape \(4, 1\)"):
        ev.cost_and_gradient(th.reshape(4, 1))
    for dt in [np.float32, np.int64, np.complex128]:
        with pytest.raises(ValueError, match=r"`theta` must be a float64 array, got dtype"):
            ev.report(th.astype(dt))
    with pytest.raises(ValueError, match=r"`theta`"):
        ev.stability("abc")
    with pytest.raises(ValueError, match=r"`kf`.*NaN"):
        ev.cost(np.array([np.nan, 1.0, 1.0, 1.0]))
    for bad, msg in [
        (np.zeros(3), r"`out` must have shape \(4,\), got \(3,\)"),
        (np.zeros((4, 1)), r"`out` must have shape \(4,\), got \(4, 1\)"),
        (np.zeros(4, dtype=np.float32), r"`out` must be a float64 array, got dtype"),
        ([0.0] * 4, r"`out` must be a float64 numpy array of shape \(4,\), got list"),
    ]:
        with pytest.raises(ValueError, match=msg):
            ev.cost_and_gradient(th, out=bad)
    ro = np.zeros(4)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"`out` must be a writeable array"):
        ev.cost_and_gradient(th, out=ro)
    with pytest.raises(ValueError, match=r"`structure` must be a LinearStructure"):
        h2.Evaluator(car.plant, "kf")
    with pytest.raises(ValueError, match=r"`plant` must be a Plant"):
        h2.Evaluator(42, car.structure)
    with pytest.raises(ValueError, match=r"gain structure F vs plant"):
        h2.Evaluator(car.plant, h2.FullStaticOutputFeedback(2, 2))
    with pytest.raises(ValueError, match=r"weights are zero"):
        h2.Evaluator(h2.MultiModel([(car.plant, 0.0)]), car.structure)
    # the same messages as the one-shot functions
    for f in (lambda t: ev.cost(t), lambda t: h2.cost_and_gradient(car.plant, car.structure, t)):
        with pytest.raises(ValueError, match=r"`theta` has 5 entries"):
            f(np.ones(5))


def test_unstable_points_as_the_one_shot_functions(car):
    ev = car.evaluator()
    th = np.full(4, 1e-3)
    assert ev.cost(th) == np.inf
    j, g = ev.cost_and_gradient(th)
    assert j == np.inf and g.shape == (4,) and not np.any(g)
    r = ev.report(th)
    assert r.cost == np.inf and not r.stable and np.all(r.output_rms == np.inf)
    assert not ev.stability(th).stable
    # a driver started there raises H2Error (the one-shot optimize's behaviour)
    with pytest.raises(sh2.H2Error, match="stabiliz"):
        h2.optimize(car.plant, car.structure, th)
    # and the evaluator is still good afterwards
    assert ev.cost(car.theta0) == h2.cost_and_gradient(car.plant, car.structure, car.theta0)[0]


def test_release_gil_false_gives_the_same_bits(car):
    a, b = car.evaluator(), car.evaluator(release_gil=False)
    assert a.release_gil and not b.release_gil
    for th in [car.theta0, np.asarray(car.theta0) * 0.9]:
        ja, ga = a.cost_and_gradient(th)
        jb, gb = b.cost_and_gradient(th)
        assert ja == jb
        np.testing.assert_array_equal(ga, gb)


def test_vehicle_problem_evaluators():
    one = vehicles.problem(vehicles.Config.paper())
    assert isinstance(one, vehicles.Problem) and len(one.plants) == 1
    ev = one.evaluator()
    assert ev.n_models == 1 and ev.plant is one.plants[0][0]
    assert vehicles.evaluator(vehicles.Config.paper()).cost(one.theta0) == ev.cost(one.theta0)
    assert ev.cost(one.theta0) == h2.cost_and_gradient(one.plants[0][0], one.structure, one.theta0)[0]
    two = vehicles.problem(
        {"road": {"points": [{"speed": 10.0, "weight": 1.0}, {"speed": 30.0, "weight": 2.0}]}}
    )
    assert two.speeds == [10.0, 30.0]
    ev = two.evaluator()
    assert ev.n_models == 2
    mm = h2.MultiModel(two.plants)
    j, g = ev.cost_and_gradient(two.theta0)
    j_ref, g_ref = h2.cost_and_gradient(mm, two.structure, two.theta0)
    assert j == j_ref
    np.testing.assert_array_equal(g, g_ref)
    # one point of it
    ev1 = two.evaluator(point=1)
    assert ev1.cost(two.theta0) == h2.cost_and_gradient(two.plants[1][0], two.structure, two.theta0)[0]


def test_one_evaluator_used_from_several_threads_at_once(car):
    """Four threads share one Evaluator, each at its own theta: the calls are serialized by the
    object's lock, none raises, and every result is the one-shot function's."""
    ev = car.evaluator()
    th0 = np.asarray(car.theta0)
    thetas = [th0 * (1.0 + 0.01 * k) for k in range(4)]
    refs = [h2.cost_and_gradient(car.plant, car.structure, t) for t in thetas]
    reps = [h2.evaluate(car.plant, car.structure, t) for t in thetas]
    barrier = threading.Barrier(4)
    problems = []
    rounds = 150

    def worker(k):
        try:
            out = np.empty(4)
            barrier.wait()
            for i in range(rounds):
                j, g = ev.cost_and_gradient(thetas[k], out=out)
                if j != refs[k][0] or not np.array_equal(g, refs[k][1]):
                    problems.append((k, i, "cost_and_gradient", j))
                other = (k + i) % 4
                if ev.cost(thetas[other]) != refs[other][0]:
                    problems.append((k, i, "cost"))
                if i % 25 == 0:
                    r = ev.report(thetas[k])
                    if r.cost != reps[k].cost or not np.array_equal(r.output_rms, reps[k].output_rms):
                        problems.append((k, i, "report"))
        except Exception as e:  # pragma: no cover - reported below
            problems.append((k, repr(e)))

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)  # switch threads as often as possible: interleave the calls
    try:
        threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert not problems, problems[:5]
    # at most one factorization per call (each call saw the cache its own way, never a torn one)
    assert ev.evaluations <= 4 * (2 * rounds + rounds // 25 + 1)
