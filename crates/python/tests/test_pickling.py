"""Pickling of the objects that hold data (plants, structures, multi-models, evaluators, the
problems of `vehicles`, results, errors): round trips give equal matrices and the same costs,
and an `h2`-layer study gives the serial run's numbers on a process pool and on a Dask
`LocalCluster` with two worker processes."""

import concurrent.futures as cf
import multiprocessing
import pickle

import numpy as np
import pytest

import structured_h2 as sh2
from structured_h2 import h2, vehicles
from conftest import stable_matrix

PROTOCOLS = sorted({2, pickle.DEFAULT_PROTOCOL, pickle.HIGHEST_PROTOCOL})
MATRICES = ("A", "B1", "B2", "C1", "D11", "D12", "C2", "D21", "D22")


def roundtrip(obj, protocol=pickle.HIGHEST_PROTOCOL):
    return pickle.loads(pickle.dumps(obj, protocol=protocol))


def assert_same_plant(p, q):
    assert type(q) is h2.Plant
    for name in MATRICES:
        a, b = getattr(p, name), getattr(q, name)
        assert a.dtype == b.dtype == np.float64, name
        assert a.shape == b.shape, name
        # bit for bit (signed zeros included)
        assert a.tobytes() == b.tobytes(), name


def assert_same_structure(s, t, rng):
    assert type(t) is type(s)
    assert t.shape == s.shape
    assert t.names == s.names
    assert len(t) == len(s)
    if isinstance(s, h2.LinearStructure):
        assert t.transforms == s.transforms
    for _ in range(3):
        theta = rng.uniform(0.2, 2.0, len(s))
        assert t.gain(theta).tobytes() == s.gain(theta).tobytes()
        if isinstance(s, h2.LinearStructure):
            assert t.values(theta).tobytes() == s.values(theta).tobytes()


def random_plant(rng, n=5, nw=2, nu=2, nz=3, ny=3):
    """A plant with every block nonzero (D11, D21 and a small D22 included), in C and
    Fortran order."""
    return h2.Plant(
        A=stable_matrix(rng, n),
        B1=rng.standard_normal((n, nw)),
        B2=np.asfortranarray(rng.standard_normal((n, nu))),
        C1=rng.standard_normal((nz, n)),
        D12=rng.standard_normal((nz, nu)),
        C2=rng.standard_normal((ny, n)),
        D11=np.zeros((nz, nw)),
        D21=rng.standard_normal((ny, nw)),
        D22=0.01 * rng.standard_normal((ny, nu)),
    )


# ---- round trips ------------------------------------------------------------------------


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_plant_round_trip(rng, protocol):
    p = random_plant(rng)
    q = roundtrip(p, protocol)
    assert_same_plant(p, q)
    f = 0.1 * rng.standard_normal((p.n_controls, p.n_measurements))
    for x, y in zip(p.close(f), q.close(f)):
        assert x.tobytes() == y.tobytes()
    # the default D11, D21, D22 (zeros) come back as zeros of the right shapes
    r = h2.Plant(A=[[-1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    assert_same_plant(r, roundtrip(r, protocol))


def test_plant_from_unaligned_out_of_band_buffers(rng):
    # Dask unpickles arrays (protocol 5) from out-of-band frames that may sit at any byte
    # offset: a plant rebuilt from unaligned arrays is the same plant
    p = random_plant(rng)
    buffers = []
    data = pickle.dumps(p, protocol=5, buffer_callback=buffers.append)
    assert len(buffers) == len(MATRICES)
    shifted = []
    for b in buffers:
        raw = bytearray(len(b.raw()) + 1)
        view = memoryview(raw)[1:]
        view[:] = b.raw()
        shifted.append(view)
    q = pickle.loads(data, buffers=shifted)
    assert_same_plant(p, q)


def test_vehicle_plant_round_trip_same_cost(rng):
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    vq = roundtrip(vp)
    assert type(vq) is vehicles.VehiclePlant
    assert_same_plant(vp.plant, vq.plant)
    assert_same_structure(vp.structure, vq.structure, rng)
    for name in ("theta0", "nominal_values", "Cp", "Dp"):
        assert getattr(vp, name).tobytes() == getattr(vq, name).tobytes(), name
    for name in ("names", "state_names", "disturbance_names", "control_names",
                 "measurement_names", "cost_names", "output_names", "output_units"):
        assert getattr(vp, name) == getattr(vq, name), name
    before = h2.evaluate(vp.plant, vp.structure, vp.theta0)
    after = h2.evaluate(vq.plant, vq.structure, vq.theta0)
    assert np.isfinite(before.cost) and before.cost > 0
    assert after.cost == before.cost
    assert after.output_rms.tobytes() == before.output_rms.tobytes()
    assert vq.evaluator().cost(vq.theta0) == before.cost


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_linear_structure_round_trip_every_transform(rng, protocol):
    s = h2.LinearStructure(2, 3, offset=[[1.0, -0.0, 2.0], [0.5, 0.0, -3.0]])
    s.add("free", [(0, 0, 1.0), (1, 2, -2.5)])
    s.add("square", [(0, 1, -1.0)], transform="square")
    s.add("interval", [(1, 0, 1.0)], transform="interval", lo=-1.0, hi=3.0, alpha=0.7)
    s.add("at_least", [(1, 1, 2.0)], transform="at_least", lo=0.25)
    s.add("fixed", [(0, 2, 1.0)], transform="fixed")
    t = roundtrip(s, protocol)
    assert t.transforms == ["free", "square", "interval", "at_least", "fixed"]
    assert_same_structure(s, t, rng)
    v = np.array([0.3, 1.2, 2.0, 0.9, -1.0])
    assert t.theta_from_values(v).tobytes() == s.theta_from_values(v).tobytes()
    # the offset came back: F(0) with every parameter at 0
    assert t.gain(np.zeros(5)).tobytes() == s.gain(np.zeros(5)).tobytes()
    # the copy is a structure of its own: adding to it leaves the original alone
    t.add("extra", [(0, 0, 1.0)])
    assert len(t) == 6 and len(s) == 5
    # an empty structure too
    e = roundtrip(h2.LinearStructure(1, 2), protocol)
    assert e.shape == (1, 2) and len(e) == 0


def test_linear_structure_setstate_checks_its_input():
    s = h2.LinearStructure(1, 1)
    with pytest.raises(ValueError, match="state"):
        s.__setstate__("not a list")
    with pytest.raises(ValueError, match="outside"):
        s.__setstate__([("k", [(3, 0, 1.0)], "free", None, None, 1.0)])
    with pytest.raises(ValueError, match="interval"):
        s.__setstate__([("k", [(0, 0, 1.0)], "interval", None, None, 1.0)])
    with pytest.raises(ValueError, match="transform"):
        s.__setstate__([("k", [(0, 0, 1.0)], "cubic", None, None, 1.0)])
    assert len(s) == 0  # a failed state leaves the structure as it was


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_full_static_output_feedback_round_trip(rng, protocol):
    f = h2.FullStaticOutputFeedback(2, 3)
    g = roundtrip(f, protocol)
    assert_same_structure(f, g, rng)
    k = rng.standard_normal((2, 3))
    assert g.theta_from_gain(k).tobytes() == f.theta_from_gain(k).tobytes()


def test_multimodel_and_problem_round_trip_same_cost(rng):
    cfg = vehicles.Config.from_dict(
        {"road": {"points": [{"speed": 15.0, "weight": 1.0}, {"speed": 30.0, "weight": 2.0}]}}
    )
    prob = vehicles.problem(cfg)
    assert len(prob.plants) == 2
    q = roundtrip(prob)
    assert type(q) is vehicles.Problem
    for (p1, w1), (p2, w2) in zip(prob.plants, q.plants):
        assert_same_plant(p1, p2)
        assert w1 == w2
    assert_same_structure(prob.structure, q.structure, rng)
    assert q.theta0.tobytes() == prob.theta0.tobytes()
    assert (q.names, q.units, q.speeds) == (prob.names, prob.units, prob.speeds)
    mm = prob.objective()
    assert isinstance(mm, h2.MultiModel)
    mm2 = roundtrip(mm)
    assert type(mm2) is h2.MultiModel and len(mm2) == 2
    j, g = h2.cost_and_gradient(mm, prob.structure, prob.theta0)
    j2, g2 = h2.cost_and_gradient(mm2, q.structure, q.theta0)
    assert np.isfinite(j) and j2 == j and g2.tobytes() == g.tobytes()
    for k in range(2):
        assert (
            h2.evaluate(q.plants[k][0], q.structure, q.theta0).cost
            == h2.evaluate(prob.plants[k][0], prob.structure, prob.theta0).cost
        )


@pytest.mark.parametrize("multi", [False, True])
def test_evaluator_round_trip(multi):
    cfg = {"road": {"points": [{"speed": 15.0}, {"speed": 30.0}]}} if multi else {}
    prob = vehicles.problem(cfg)
    ev = prob.evaluator(release_gil=False)
    j = ev.cost(prob.theta0)
    assert ev.evaluations > 0
    ev2 = roundtrip(ev)
    assert type(ev2) is h2.Evaluator
    assert (ev2.n_params, ev2.n_models, ev2.release_gil) == (ev.n_params, ev.n_models, False)
    assert ev2.evaluations == 0  # built afresh: the workspaces and the cache are not data
    assert ev2.cost(prob.theta0) == j
    j1, g1 = ev.cost_and_gradient(prob.theta0 * 1.1)
    j2, g2 = ev2.cost_and_gradient(prob.theta0 * 1.1)
    assert j2 == j1 and g2.tobytes() == g1.tobytes()
    r = ev2.report(prob.theta0)
    assert isinstance(r, list) == multi


def test_results_and_errors_pickle():
    plant = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    s = h2.LinearStructure(1, 1)
    s.add("k", [(0, 0, -1.0)], transform="square")
    rep = h2.evaluate(plant, s, [2.0])
    assert roundtrip(rep).cost == rep.cost
    res = h2.optimize(plant, s, [2.0])
    res2 = roundtrip(res)
    assert res2.theta.tobytes() == res.theta.tobytes() and res2.history == res.history
    d = vehicles.evaluate(vehicles.Config.paper())
    d2 = roundtrip(d)
    assert d2.h2_norm == d.h2_norm and d2.rows == d.rows
    # an H2Error raised in a worker comes back as one
    with pytest.raises(sh2.H2Error) as e:
        h2.optimize(plant, s, [0.5])  # k = 0.25 < 1 does not stabilize
    e2 = roundtrip(e.value)
    assert type(e2) is sh2.H2Error and str(e2) == str(e.value)


# ---- an h2-layer study on processes -------------------------------------------------------


def study_tasks():
    """Plants from `vehicles.problem` (one point; two weighted points as a MultiModel) and from
    `vehicles.build_plant`, with their passive structures and a full static output feedback,
    each with a persistent evaluator to be shipped too."""
    tasks = []
    for speed in (15.0, 30.0):
        prob = vehicles.problem({"road": {"speed": speed}})
        tasks.append((prob.objective(), prob.structure, prob.theta0, prob.evaluator()))
    prob = vehicles.problem({"road": {"points": [{"speed": 10.0}, {"speed": 25.0, "weight": 3.0}]}})
    tasks.append((prob.objective(), prob.structure, prob.theta0, prob.evaluator()))
    for name in ("quarter-car", "half-car-pitch"):
        vp = vehicles.build_plant(name, {"road": {"speed": 20.0}})
        tasks.append((vp.plant, vp.structure, vp.theta0, vp.evaluator()))
        full = h2.FullStaticOutputFeedback(*vp.structure.shape)
        theta = full.theta_from_gain(vp.structure.gain(vp.theta0))
        tasks.append((vp.plant, full, theta, h2.Evaluator(vp.plant, full)))
    return tasks


SETTINGS = {"max_iterations": 40}


def run_task(task):
    """Top level, so that process pools and Dask can pickle it: optimize, then evaluate the
    optimum with the one-shot functions and the shipped evaluator; plain values back (and the
    `OptimizeResult` itself, pickled on the way back)."""
    plant, structure, theta0, ev = task
    res = h2.optimize(plant, structure, theta0, settings=SETTINGS)
    j, g = h2.cost_and_gradient(plant, structure, res.theta)
    je, ge = ev.cost_and_gradient(res.theta)
    return res, j, g, je, ge


def summary(results):
    out = []
    for res, j, g, je, ge in results:
        out.append(
            (
                res.theta.tobytes(),
                res.cost,
                res.iterations,
                res.evaluations,
                res.termination,
                j,
                g.tobytes(),
                je,
                ge.tobytes(),
            )
        )
    return out


@pytest.fixture(scope="module")
def serial_study():
    got = summary([run_task(t) for t in study_tasks()])
    # the check below is not vacuous: finite optima that differ between the tasks, and the
    # evaluator agrees with the one-shot function
    assert all(np.isfinite(r[1]) for r in got)
    assert len({r[1] for r in got}) == len(got)
    assert all(r[5] == r[7] and r[6] == r[8] for r in got)
    return got


def test_h2_study_on_a_process_pool_equals_serial(serial_study):
    ctx = multiprocessing.get_context("spawn")  # nothing inherited: everything is pickled
    with cf.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as ex:
        got = summary(ex.map(run_task, study_tasks()))
    assert got == serial_study


def test_h2_study_on_a_dask_local_cluster_equals_serial(serial_study):
    distributed = pytest.importorskip(
        "distributed",
        reason="dask.distributed is not installed (pip install 'dask[distributed]', part of the "
        "test extra)",
    )
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        futures = client.map(run_task, study_tasks(), pure=False)
        got = summary(client.gather(futures))
    assert got == serial_study
