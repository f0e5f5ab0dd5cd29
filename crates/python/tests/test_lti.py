"""lti layer against scipy and python-control (independent implementations)."""

import numpy as np
import pytest
import scipy.linalg as sla

import structured_h2 as sh2
from structured_h2 import lti
from conftest import stable_matrix


@pytest.mark.parametrize("n", [1, 2, 5, 12, 30])
def test_lyap_matches_scipy(rng, n):
    a = stable_matrix(rng, n)
    g = rng.standard_normal((n, n))
    q = g @ g.T
    x = lti.lyap(a, q)
    ref = sla.solve_continuous_lyapunov(a, -q)
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    # and the residual is small on its own
    r = a @ x + x @ a.T + q
    assert np.abs(r).max() <= 1e-10 * np.abs(q).max() * max(1, np.abs(x).max())


@pytest.mark.parametrize("n", [1, 3, 10])
def test_lyap_adjoint_matches_scipy(rng, n):
    a = stable_matrix(rng, n)
    q = np.diag(rng.uniform(0.5, 2.0, n))
    x = lti.lyap_adjoint(a, q)
    ref = sla.solve_continuous_lyapunov(a.T, -q)
    np.testing.assert_allclose(x, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_lyap_nonsymmetric_q_is_rejected(rng):
    # the solver solves the symmetric equation: a nonsymmetric Q is refused rather than
    # answered for its symmetric part
    a = stable_matrix(rng, 6)
    q = rng.standard_normal((6, 6))
    with pytest.raises(ValueError, match=r"`Q` must be symmetric"):
        lti.lyap(a, q)
    with pytest.raises(ValueError, match=r"`Q` must be symmetric"):
        lti.lyap_adjoint(a, q)
    qs = (q + q.T) / 2
    np.testing.assert_allclose(lti.lyap(a, qs), sla.solve_continuous_lyapunov(a, -qs), rtol=1e-9, atol=1e-12)


def test_h2_norm_matches_python_control(rng):
    control = pytest.importorskip("control")
    for n, m, p in [(1, 1, 1), (4, 2, 3), (15, 3, 2)]:
        a = stable_matrix(rng, n)
        b = rng.standard_normal((n, m))
        c = rng.standard_normal((p, n))
        sys = control.ss(a, b, c, np.zeros((p, m)))
        ref = control.norm(sys, p=2)
        ours = lti.h2_norm(a, b, c)
        assert ours == pytest.approx(ref, rel=1e-9)
        # a python-control StateSpace is accepted as it is (duck-typed .A .B .C .D)
        assert lti.h2_norm(sys) == pytest.approx(ours, rel=1e-15)


DISCRETE_FUNCTIONS = {
    "h2_norm": (lambda sys: lti.h2_norm(sys), "control.norm"),
    "controllability_gramian": (lambda sys: lti.controllability_gramian(sys), "control.gram"),
    "observability_gramian": (lambda sys: lti.observability_gramian(sys), "control.gram"),
    "freqresp": (lambda sys: lti.freqresp(sys, [1.0]), "control.frequency_response"),
}


@pytest.mark.parametrize("name", sorted(DISCRETE_FUNCTIONS))
@pytest.mark.parametrize("dt", [0.1, True])
def test_discrete_time_python_control_system_is_rejected(name, dt):
    # x+ = 0.5 x + u, y = x: ||H||_2 = 1/sqrt(1 - 0.25) = 1.1547 (python-control), where the
    # continuous-time equations would give 1/sqrt(2 * 0.5) = 1.0: a ValueError, not a number
    control = pytest.importorskip("control")
    sys = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt)
    if dt is not True:
        assert control.norm(sys, 2) == pytest.approx(2 / np.sqrt(3), rel=1e-12)
    call, alternative = DISCRETE_FUNCTIONS[name]
    with pytest.raises(ValueError, match=rf"lti\.{name}: discrete-time systems .* not supported") as e:
        call(sys)
    assert alternative in str(e.value)


def test_discrete_time_scipy_system_is_rejected_continuous_ones_are_not():
    signal = pytest.importorskip("scipy.signal")
    d = signal.StateSpace([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1)
    with pytest.raises(ValueError, match="discrete-time systems"):
        lti.h2_norm(d)
    c = signal.StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]])  # dt = None: continuous
    assert c.dt is None
    assert lti.h2_norm(c) == pytest.approx(np.sqrt(0.5), rel=1e-14)


def test_continuous_python_control_system_matches_control(rng):
    # dt = 0 (python-control's continuous time) is accepted: the numbers against python-control
    control = pytest.importorskip("control")
    a = stable_matrix(rng, 4)
    b, c = rng.standard_normal((4, 2)), rng.standard_normal((3, 4))
    sys = control.ss(a, b, c, np.zeros((3, 2)))
    assert sys.dt == 0
    assert lti.h2_norm(sys) == pytest.approx(control.norm(sys, 2), rel=1e-9)
    np.testing.assert_allclose(lti.controllability_gramian(sys), control.gram(sys, "c"), rtol=1e-9)
    np.testing.assert_allclose(lti.observability_gramian(sys), control.gram(sys, "o"), rtol=1e-9)
    w = np.array([0.3, 2.0])
    ref = control.frequency_response(sys, w)
    h = lti.freqresp(sys, w)  # (n_freq, n_out, n_in); python-control: (n_out, n_in, n_freq)
    np.testing.assert_allclose(h, np.moveaxis(ref.complex, -1, 0), rtol=1e-10)


def test_h2_norm_closed_form():
    # 1/(s + a): ||H||_2^2 = 1/(2a)
    for a in [0.1, 1.0, 37.0]:
        assert lti.h2_norm([[-a]], [[1.0]], [[1.0]]) ** 2 == pytest.approx(1 / (2 * a), rel=1e-14)


def test_h2_norm_unstable_or_feedthrough_is_inf():
    assert lti.h2_norm(np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]])) == np.inf
    assert lti.h2_norm([[-1.0]], [[1.0]], [[1.0]], [[0.5]]) == np.inf
    assert lti.h2_norm([[-1.0]], [[1.0]], [[1.0]], [[0.0]]) == pytest.approx(np.sqrt(0.5), rel=1e-14)


def test_gramians_match_scipy(rng):
    a = stable_matrix(rng, 7)
    b = rng.standard_normal((7, 2))
    c = rng.standard_normal((3, 7))
    np.testing.assert_allclose(
        lti.controllability_gramian(a, b), sla.solve_continuous_lyapunov(a, -b @ b.T), rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(
        lti.observability_gramian(a, c), sla.solve_continuous_lyapunov(a.T, -c.T @ c), rtol=1e-9, atol=1e-12
    )


def test_care_matches_scipy(rng):
    n, m = 6, 2
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, m))
    q = np.eye(n)
    r = np.diag([1.0, 3.0])
    sol = lti.care(a, b, q, r)
    ref = sla.solve_continuous_are(a, b, q, r)
    np.testing.assert_allclose(sol["P"], ref, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(sol["K"], np.linalg.solve(r, b.T @ ref), rtol=1e-8, atol=1e-10)
    assert sol["closed_loop_abscissa"] < 0


def test_lqr_matches_python_control(rng):
    control = pytest.importorskip("control")
    a = rng.standard_normal((4, 4))
    b = rng.standard_normal((4, 1))
    q = np.diag([1.0, 2.0, 3.0, 4.0])
    r = np.array([[0.5]])
    k, p = lti.lqr(a, b, q, r)
    kref, pref, _ = control.lqr(a, b, q, r)
    np.testing.assert_allclose(k, kref, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(p, pref, rtol=1e-8, atol=1e-10)


def test_freqresp_matches_direct_solve(rng):
    a = stable_matrix(rng, 5)
    b = rng.standard_normal((5, 2))
    c = rng.standard_normal((3, 5))
    d = rng.standard_normal((3, 2))
    w = np.array([0.01, 0.3, 1.0, 7.0, 100.0])
    h = lti.freqresp(a, w, B=b, C=c, D=d)
    assert h.shape == (5, 3, 2) and h.dtype == np.complex128
    for k, wk in enumerate(w):
        ref = c @ np.linalg.solve(1j * wk * np.eye(5) - a, b) + d
        np.testing.assert_allclose(h[k], ref, rtol=1e-10, atol=1e-12)


def test_singular_lyapunov_is_h2error():
    # eigenvalues 1 and -1 sum to zero: A X + X A^T + Q = 0 is singular
    with pytest.raises(sh2.H2Error, match="(?i)singular"):
        lti.lyap(np.diag([1.0, -1.0]), np.eye(2))
