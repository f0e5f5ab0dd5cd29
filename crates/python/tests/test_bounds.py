"""The active-limits ladder from Python (``vehicles.bounds``): its orderings, its full-state
rung against python-control's ``lqr`` on the same vehicle plant, its full-order rung against
``h2.h2syn`` and against the controller closed by ``Plant.close_dynamic``, and bad input."""

import numpy as np
import pytest

from structured_h2 import h2, lti, vehicles

control = pytest.importorskip("control")

QUARTER = {
    "vehicle": {"preset": "quarter-car"},
    "road": {"class": "B", "speed": 20.0},
    "cost": {"weights": {"actuator_force": 2e-3}},
}


@pytest.fixture(scope="module")
def ladder():
    return vehicles.bounds(vehicles.Config.from_dict(QUARTER), front=[1e-2, 1e-3])


def test_ladder_orderings_hold(ladder):
    assert list(ladder.rungs) == ["passive", "skyhook", "structured", "full_order", "full_state"]
    assert ladder.effort_weight == 2e-3
    assert all(o["holds"] for o in ladder.orderings), ladder.orderings
    fs = ladder.rungs["full_state"].cost
    assert all(fs <= r.cost * (1 + 1e-9) for r in ladder.rungs.values())
    df = ladder.to_dataframe()
    assert list(df.index) == list(ladder.rungs)
    assert (df["force_rms"] > 0).all()
    front = ladder.front_dataframe()
    assert len(front) == 2
    assert front["full_state_force_rms"].iloc[1] > front["full_state_force_rms"].iloc[0]


def test_full_state_rung_matches_control_lqr(ladder):
    p = vehicles.problem(vehicles.Config.from_dict(QUARTER)).plants[0][0]
    q, r, nn = p.C1.T @ p.C1, p.D12.T @ p.D12, p.C1.T @ p.D12
    k, x, _ = control.lqr(p.A, p.B2, q, r, nn)
    gain = ladder.rungs["full_state"].gain
    np.testing.assert_allclose(gain, -np.asarray(k), rtol=1e-8, atol=1e-8 * np.abs(k).max())
    j = float(np.trace(p.B1.T @ x @ p.B1))
    assert abs(ladder.rungs["full_state"].cost - j) <= 1e-8 * j


def test_full_order_rung_matches_h2syn_and_close_dynamic(ladder):
    rung = ladder.rungs["full_order"]
    a, b, c, d = rung.controller
    p = vehicles.problem(vehicles.Config.from_dict(QUARTER)).plants[0][0]
    # Evaluated on the noise-free plant: the controller closed directly.
    ca, cb, cc, cd = p.close_dynamic(a, b, c, d)
    j = lti.h2_norm(ca, cb, cc, cd) ** 2
    assert abs(j - rung.cost) <= 1e-8 * j
    # Its synthesis cost is the h2syn optimum of the plant with the default noise.
    doc = ladder.document["noise"]
    theta = [doc["deflection"], doc["rate"]]  # the quarter car measures [d, ḋ]
    noisy = p.with_measurement_noise(theta)
    # The actuator noise columns: B1 gains actuator · B2, D21 gains actuator · D22 (= 0 here).
    b1 = np.hstack([noisy.B1, doc["actuator"] * p.B2])
    d21 = np.hstack([noisy.D21, np.zeros((p.C2.shape[0], p.B2.shape[1]))])
    d11 = np.hstack([noisy.D11, np.zeros((p.C1.shape[0], p.B2.shape[1]))])
    full = h2.Plant(A=p.A, B1=b1, B2=p.B2, C1=p.C1, D11=d11, D12=p.D12, C2=p.C2, D21=d21)
    syn = h2.h2syn(full)
    assert abs(syn.cost - rung.synthesis_cost) <= 1e-8 * syn.cost


def test_bounds_refuse_a_zero_effort_weight():
    with pytest.raises(ValueError, match="positive control-effort weight"):
        vehicles.bounds(vehicles.Config.from_dict(QUARTER), effort_weight=0.0, front=[])
    with pytest.raises(ValueError, match=r"bounds.front\[0\]|front"):
        vehicles.bounds(vehicles.Config.from_dict(QUARTER), front=[-1.0])
