"""h2 layer: closed forms, the gradient against finite differences, the driver's settings,
callback, termination and interrupt."""

import _thread
import threading

import numpy as np
import pytest

import structured_h2 as sh2
from structured_h2 import h2, vehicles
from conftest import fd_gradient, stable_matrix


def scalar_plant():
    # x' = x + w + u, z = [x; u], y = x; u = -k y, k = theta^2:
    # J(k) = (1 + k^2) / (2 (k - 1)) for k > 1, minimum at k = 1 + sqrt(2)
    return h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])


def scalar_structure():
    s = h2.LinearStructure(1, 1)
    assert s.add("k", [(0, 0, -1.0)], transform="square") == 0
    return s


def test_cost_closed_form():
    p, s = scalar_plant(), scalar_structure()
    for k in [1.5, 2.0, 5.0]:
        j, g = h2.cost_and_gradient(p, s, [np.sqrt(k)])
        assert j == pytest.approx((1 + k * k) / (2 * (k - 1)), rel=1e-13)
        # dJ/dtheta = dJ/dk * 2 theta
        djdk = (k * k - 2 * k - 1) / (2 * (k - 1) ** 2)
        assert g[0] == pytest.approx(djdk * 2 * np.sqrt(k), rel=1e-10)
    r = h2.evaluate(p, s, [np.sqrt(2.0)])
    assert r.stable and r.h2_norm == pytest.approx(np.sqrt(2.5), rel=1e-13)
    # unstable: k = 0.25 < 1
    j, g = h2.cost_and_gradient(p, s, [0.5])
    assert j == np.inf and not np.any(g)
    assert not h2.evaluate(p, s, [0.5]).stable


def test_optimize_closed_form():
    res = h2.optimize(scalar_plant(), scalar_structure(), theta0=[2.0])
    assert res.converged and res.termination in h2.TERMINATIONS
    assert res.values[0] == pytest.approx(1 + np.sqrt(2), rel=1e-8)
    assert res.cost == pytest.approx((1 + (1 + np.sqrt(2)) ** 2) / (2 * np.sqrt(2)), rel=1e-12)
    assert res.gain.shape == (1, 1) and res.gain[0, 0] == pytest.approx(-res.values[0])
    assert len(res.history) == res.iterations + 1


def test_gradient_matches_finite_differences_paper_car():
    prob = vehicles.problem(vehicles.Config.paper())
    plant, _ = prob.plants[0]
    s, th = prob.structure, np.asarray(prob.theta0)
    j, g = h2.cost_and_gradient(plant, s, th)
    fd = fd_gradient(lambda t: h2.cost_and_gradient(plant, s, t)[0], th)
    np.testing.assert_allclose(g, fd, rtol=2e-5, atol=1e-9 * abs(j))


def test_gradient_matches_finite_differences_full_sof(rng):
    n, m, p, nw, nz = 8, 2, 3, 2, 4
    a = stable_matrix(rng, n, shift=1.0)
    plant = h2.Plant(a, rng.standard_normal((n, nw)), rng.standard_normal((n, m)),
                     np.vstack([rng.standard_normal((nz - m, n)), np.zeros((m, n))]),
                     np.vstack([np.zeros((nz - m, m)), np.eye(m)]), rng.standard_normal((p, n)))
    s = h2.FullStaticOutputFeedback(m, p)
    th = 0.05 * rng.standard_normal(len(s))
    j, g = h2.cost_and_gradient(plant, s, th)
    assert np.isfinite(j)
    fd = fd_gradient(lambda t: h2.cost_and_gradient(plant, s, t)[0], th)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-8 * abs(j))


def test_full_static_output_feedback_theta_is_row_major(rng):
    # the documented order: theta[i * p + j] is F[i, j] (row-major), named "F[i,j]"
    m, p = 2, 3
    s = h2.FullStaticOutputFeedback(m, p)
    theta = np.arange(1.0, m * p + 1)
    f = s.gain(theta)
    assert f.shape == (m, p)
    for i in range(m):
        for j in range(p):
            assert f[i, j] == theta[i * p + j]
            assert s.names[i * p + j] == f"F[{i},{j}]"
    np.testing.assert_array_equal(f, theta.reshape(m, p))  # numpy's default (C) order
    assert not np.array_equal(f, theta.reshape((m, p), order="F"))
    k = rng.standard_normal((m, p))
    np.testing.assert_array_equal(s.theta_from_gain(k), k.ravel())
    # the optimizer's gradient is in the same order: dJ/dtheta[i * p + j] = dJ/dF[i, j]
    n = 4
    plant = h2.Plant(stable_matrix(rng, n, shift=1.0), rng.standard_normal((n, 1)),
                     rng.standard_normal((n, m)),
                     np.vstack([rng.standard_normal((1, n)), np.zeros((m, n))]),
                     np.vstack([np.zeros((1, m)), np.eye(m)]), rng.standard_normal((p, n)))
    th = 0.05 * rng.standard_normal(m * p)
    _, g = h2.cost_and_gradient(plant, s, th)
    lin = h2.LinearStructure(m, p)
    for i in range(m):
        for j in range(p):
            lin.add(f"F[{i},{j}]", [(i, j, 1.0)])  # parameter i * p + j drives F[i, j]
    _, g_lin = h2.cost_and_gradient(plant, lin, th)
    np.testing.assert_allclose(g, g_lin, rtol=1e-13, atol=0)


def test_multimodel_is_weighted_sum():
    c1 = vehicles.problem({"road": {"speed": 10.0}})
    c2 = vehicles.problem({"road": {"speed": 30.0}})
    p1, p2 = c1.plants[0][0], c2.plants[0][0]
    s, th = c1.structure, c1.theta0
    mm = h2.MultiModel([(p1, 1.0), (p2, 3.0)])
    j, g = h2.cost_and_gradient(mm, s, th)
    j1, g1 = h2.cost_and_gradient(p1, s, th)
    j2, g2 = h2.cost_and_gradient(p2, s, th)
    assert j == pytest.approx(j1 + 3 * j2, rel=1e-13)
    np.testing.assert_allclose(g, g1 + 3 * g2, rtol=1e-12)
    res = h2.optimize(mm, s, th, settings={"max_iterations": 5})
    assert res.iterations <= 5


def test_settings_keys_are_the_clis():
    p, s = scalar_plant(), scalar_structure()
    res = h2.optimize(p, s, [2.0], settings={"max_iterations": 1})
    assert res.termination == "MaxIterations" and res.iterations == 1
    with pytest.raises(ValueError, match="no_such_key"):
        h2.optimize(p, s, [2.0], settings={"no_such_key": 1})
    with pytest.raises(ValueError, match="gradient_tolerance"):
        h2.optimize(p, s, [2.0], settings={"gradient_tolerance": -1.0})


def test_not_stabilizing_start_is_h2error_and_search_fixes_it():
    p, s = scalar_plant(), scalar_structure()
    with pytest.raises(sh2.H2Error, match="stabiliz"):
        h2.optimize(p, s, [0.5])
    res = h2.optimize(p, s, [0.5], settings={"find_stabilizing_start": True})
    assert res.converged and res.values[0] == pytest.approx(1 + np.sqrt(2), rel=1e-6)


def test_callback_sees_iterations_and_can_stop():
    seen = []
    prob = vehicles.problem(vehicles.Config.paper())
    plant, s, th = prob.plants[0][0], prob.structure, prob.theta0

    def cb(info):
        seen.append(info)
        return info["iteration"] >= 2

    res = h2.optimize(plant, s, th, callback=cb)
    assert res.termination == "Interrupted"
    assert [i["iteration"] for i in seen] == [0, 1, 2]
    assert res.cost <= seen[-1]["cost"]


def test_callback_exception_propagates():
    def cb(info):
        if info["iteration"] == 1:
            raise RuntimeError("stop here")

    prob = vehicles.problem(vehicles.Config.paper())
    with pytest.raises(RuntimeError, match="stop here"):
        h2.optimize(prob.plants[0][0], prob.structure, prob.theta0, callback=cb)


def test_ctrl_c_raises_keyboard_interrupt_promptly():
    # What Ctrl-C does: the signal flag is set while the optimization runs; the next
    # iteration's check runs the handler and stops the run.
    assert threading.current_thread() is threading.main_thread()
    calls = []

    def cb(info):
        calls.append(info["iteration"])
        if info["iteration"] == 2:
            _thread.interrupt_main()

    prob = vehicles.problem(vehicles.Config.paper())
    with pytest.raises(KeyboardInterrupt):
        h2.optimize(prob.plants[0][0], prob.structure, prob.theta0, callback=cb)
    assert calls[-1] <= 3
    # and the next run is not affected
    res = h2.optimize(prob.plants[0][0], prob.structure, prob.theta0, settings={"max_iterations": 2})
    assert res.iterations == 2


def test_structure_validation_names_parameter():
    s = h2.LinearStructure(2, 2)
    s.add("a", [(0, 0, 1.0)])
    with pytest.raises(ValueError, match="`a`"):
        s.add("a", [(1, 1, 1.0)])
    with pytest.raises(ValueError, match="`b`.*outside"):
        s.add("b", [(2, 0, 1.0)])
    with pytest.raises(ValueError, match="entries"):
        s.add("c", [(-1, 0, 1.0)])
    with pytest.raises(ValueError, match="transform"):
        s.add("d", [(1, 1, 1.0)], transform="cubic")
    with pytest.raises(ValueError, match="lo"):
        s.add("e", [(1, 1, 1.0)], transform="interval")
    s.add("f", [(1, 1, 1.0)], transform="interval", lo=1.0, hi=3.0)
    assert s.names == ["a", "f"] and s.transforms == ["free", "interval"]
    v = s.values(s.theta_from_values([0.5, 2.5]))
    np.testing.assert_allclose(v, [0.5, 2.5], rtol=1e-12)


def test_d22_algebraic_loop_matches_the_inerter_in_the_mass_matrix():
    # A mass m on a spring k and damper c to ground, with an inerter b to ground as feedback on
    # its own acceleration: y = [x, v, a] with a = (w + u) / m, so D22 = [0, 0, 1/m]ᵀ.
    # The loop u = -(k x + c v + b a) is the mass m + b on the spring and damper:
    # the variance of x under unit white force is 1 / (2 k c) (independent of the mass).
    m, k, c, b = 2.0, 50.0, 3.0, 0.7
    plant = h2.Plant(
        A=[[0.0, 1.0], [0.0, 0.0]],
        B1=[[0.0], [1.0 / m]],
        B2=[[0.0], [1.0 / m]],
        C1=[[1.0, 0.0], [0.0, 1.0]],
        D12=[[0.0], [0.0]],
        C2=[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]],
        D21=[[0.0], [0.0], [1.0 / m]],
        D22=[[0.0], [0.0], [1.0 / m]],
    )
    assert plant.D22.shape == (3, 1)
    s = h2.LinearStructure(1, 3)
    for i, name in enumerate(["k", "c", "b"]):
        s.add(name, [(0, i, -1.0)], transform="square")
    theta = np.sqrt([k, c, b])
    j, g = h2.cost_and_gradient(plant, s, theta)
    # x variance 1/(2kc); v variance 1/(2c(m+b)).
    assert j == pytest.approx(1 / (2 * k * c) + 1 / (2 * c * (m + b)), rel=1e-12)
    fd = fd_gradient(lambda t: h2.cost_and_gradient(plant, s, t)[0], theta)
    np.testing.assert_allclose(g, fd, rtol=1e-6)
    # b = -m: the total mass is zero, the loop is ill posed: an infinite cost, never NaN.
    s2 = h2.LinearStructure(1, 3)
    for i, name in enumerate(["k", "c", "b"]):
        s2.add(name, [(0, i, -1.0)])
    j, g = h2.cost_and_gradient(plant, s2, [k, c, -m])
    assert j == np.inf and not np.any(g)
