"""Unstructured H2 synthesis: ``h2.state_feedback_h2`` against ``control.lqr`` and
``h2.h2syn`` against ``control.h2syn`` (slycot's SB10HD), on seeded random plants."""

import numpy as np
import pytest

import structured_h2 as sh2
from structured_h2 import h2, lti

control = pytest.importorskip("control")


def random_plant(seed, n=4, nw=2, nu=2, ny=2, nq=3):
    """A regular plant: D11 = 0, D12 = [0.5 R; diag] (full column rank, cross term
    D12' C1 != 0), D21 = [0.3 R, I] (full row rank, B1 D21' = 0), D22 = 0."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.5, 1.5, (n, n))
    b1 = np.hstack([rng.uniform(-1, 1, (n, nw)), np.zeros((n, ny))])
    b2 = rng.uniform(-1, 1, (n, nu))
    c1 = np.vstack([rng.uniform(-1, 1, (nq, n)), 0.3 * rng.uniform(-1, 1, (nu, n))])
    d12 = np.vstack([0.5 * rng.uniform(-1, 1, (nq, nu)), np.diag(rng.uniform(0.3, 1.5, nu))])
    c2 = rng.uniform(-1, 1, (ny, n))
    d21 = np.hstack([0.3 * rng.uniform(-1, 1, (ny, nw)), np.diag(rng.uniform(0.2, 1.0, ny))])
    return h2.Plant(A=a, B1=b1, B2=b2, C1=c1, D12=d12, C2=c2, D21=d21)


def closed_loop_h2(plant, k):
    a, b, c, d = plant.close_dynamic(k.A, k.B, k.C, k.D)
    return lti.h2_norm(a, b, c, d)


@pytest.mark.parametrize("seed", range(8))
def test_state_feedback_matches_control_lqr(seed):
    p = random_plant(seed)
    res = h2.state_feedback_h2(p)
    q, r, nn = p.C1.T @ p.C1, p.D12.T @ p.D12, p.C1.T @ p.D12
    k, x, _ = control.lqr(p.A, p.B2, q, r, nn)
    # control.lqr: u = -K x; here u = F x.
    np.testing.assert_allclose(res.gain, -np.asarray(k), rtol=1e-8, atol=1e-8 * np.abs(k).max())
    np.testing.assert_allclose(res.X, x, rtol=1e-8, atol=1e-8 * np.abs(x).max())
    assert res.cost == pytest.approx(np.trace(p.B1.T @ x @ p.B1), rel=1e-8)
    assert res.h2_norm == pytest.approx(np.sqrt(res.cost), rel=1e-14)
    # The cost is the H2 norm of the loop closed with the full state measured.
    n = p.n_states
    full = h2.Plant(A=p.A, B1=p.B1, B2=p.B2, C1=p.C1, D12=p.D12, C2=np.eye(n))
    a, b, c, d = full.close(res.gain)
    assert lti.h2_norm(a, b, c, d) ** 2 == pytest.approx(res.cost, rel=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_h2syn_matches_control_h2syn(seed):
    pytest.importorskip("slycot")
    p = random_plant(seed)
    res = h2.h2syn(p)
    ours = closed_loop_h2(p, res)
    assert ours ** 2 == pytest.approx(res.cost, rel=1e-8)
    assert res.h2_norm == pytest.approx(ours, rel=1e-8)
    # python-control: P with inputs [w; u], outputs [z; y]; K from the last ny outputs to
    # the last nu inputs; P.lft(K) is the loop u = K y (positive feedback).
    big = control.ss(
        p.A,
        np.hstack([p.B1, p.B2]),
        np.vstack([p.C1, p.C2]),
        np.block([[p.D11, p.D12], [p.D21, p.D22]]),
    )
    kc = control.h2syn(big, p.n_measurements, p.n_controls)
    theirs_lft = big.lft(kc)
    theirs = float(control.norm(theirs_lft, 2))
    # Their controller in our loop, and ours in theirs: the same optimum.
    theirs_here = closed_loop_h2(p, kc)
    ours_there = float(control.norm(big.lft(control.ss(*res.controller)), 2))
    for v in (theirs, theirs_here, ours_there):
        assert v == pytest.approx(ours, rel=1e-6)


def test_h2syn_needs_measurement_noise():
    p = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]], D12=[[0.0], [1.0]], C2=[[1.0]])
    with pytest.raises(sh2.H2Error, match="D21 full row rank"):
        h2.h2syn(p)
    res = h2.h2syn(p.with_measurement_noise([1.0]))
    s = 1 + np.sqrt(2)
    assert res.cost == pytest.approx(s + s**3, rel=1e-12)
    # State feedback ignores the measurement: J_sf = X = 1 + sqrt 2 <= J_of.
    sf = h2.state_feedback_h2(p)
    assert sf.cost == pytest.approx(s, rel=1e-12) and sf.cost <= res.cost


def test_state_feedback_errors_name_the_condition():
    # No control weight in z.
    p = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0]], D12=[[0.0]], C2=[[1.0]])
    with pytest.raises(sh2.H2Error, match="D12 full column rank"):
        h2.state_feedback_h2(p)
    # The unstable mode is not controllable.
    p = h2.Plant(
        A=np.diag([1.0, -1.0]), B1=np.eye(2), B2=[[0.0], [1.0]],
        C1=np.vstack([np.eye(2), [[0.0, 0.0]]]), D12=[[0.0], [0.0], [1.0]], C2=np.eye(2),
    )
    with pytest.raises(sh2.H2Error, match=r"\(A, B2\) stabilizable"):
        h2.state_feedback_h2(p)
    with pytest.raises(ValueError, match="intensities"):
        p.with_measurement_noise([1.0, -1.0])
