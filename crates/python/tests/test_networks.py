"""``structured_h2.networks``: the shipped network examples optimized from Python with the
numbers of ``suspension optimize NETWORK.toml --json`` (the same library run), Warburton's
tuned-mass-damper optimum, the closed loop against the base isolator's closed form, the plant
with ``D22 ≠ 0`` through the ``h2`` layer, and bad input."""

import json
import math
import subprocess

import numpy as np
import pytest

from structured_h2 import h2, lti, networks

EXAMPLES = [
    "tmd_warburton.toml",
    "base_isolation.toml",
    "quarter_car_inerter.toml",
    "quarter_car_series_inerter.toml",
    "powertrain_mounts.toml",
    "powertrain_active_mount.toml",
    "seat.toml",
]


@pytest.mark.parametrize("name", EXAMPLES)
def test_python_and_cli_give_the_same_optimum(root, suspension_bin, name):
    path = root / "examples" / name
    out = subprocess.run(
        [suspension_bin, "optimize", str(path), "--json", "-"],
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    )
    cli = json.loads(out.stdout)
    d = networks.optimize(path)
    assert d.converged
    assert d.h2_norm == pytest.approx(cli["h2_norm"], rel=1e-12)
    for k, v in d.values.items():
        assert v == pytest.approx(cli["parameters"][k]["value"], rel=1e-12, abs=1e-300)
    assert d.document()["h2_norm"] == cli["h2_norm"]


def test_tmd_recovers_warburton(root):
    mu = 0.05
    f = math.sqrt(1 + mu / 2) / (1 + mu)
    zeta = math.sqrt(mu * (1 + 0.75 * mu) / (4 * (1 + mu) * (1 + mu / 2)))
    d = networks.optimize(str(root / "examples" / "tmd_warburton.toml"))
    assert d.values["tmd_mount.k"] == pytest.approx(0.05 * f * f, rel=1e-6)
    assert d.values["tmd_mount.c"] == pytest.approx(2 * zeta * 0.05 * f, rel=1e-6)
    assert d.document()["reference"]["values"]["tmd_mount.k"] == pytest.approx(0.05 * f * f, rel=1e-12)


def test_closed_loop_and_plant_of_the_base_isolator(root):
    path = root / "examples" / "base_isolation.toml"
    q, m, k, c = 0.5, 100.0, 1.0e4, 1000.0
    a, b, cm, dm = networks.closed_loop(path, {"isolator.c": c})
    # Output covariance of the closed loop under unit white noise: C L Cᵀ, A L + L Aᵀ + B Bᵀ = 0.
    assert not np.any(dm)
    L = lti.lyap(a, b @ b.T)
    cov = cm @ L @ cm.T
    rel = math.sqrt(q * m * m / (2 * c * k))
    acc = math.sqrt(q * (k / (2 * c) + c / (2 * m)))
    assert math.sqrt(cov[0, 0]) == pytest.approx(rel, rel=1e-10)
    assert math.sqrt(cov[1, 1]) == pytest.approx(acc, rel=1e-10)
    d = networks.evaluate(path, {"isolator.c": c})
    assert d.outputs["absolute_acceleration"] == pytest.approx(acc, rel=1e-10)
    p = networks.plant(path)
    assert p["names"] == ["isolator.c"]
    assert isinstance(p["plant"], h2.Plant)
    assert p["output_names"] == ["relative_displacement", "absolute_acceleration"]


def test_bad_network_raises_value_error_naming_the_field(root):
    text = (root / "examples" / "tmd_warburton.toml").read_text().replace("mass = 0.05", "mass = -2.0")
    with pytest.raises(ValueError, match=r"bodies\.tmd\.mass"):
        networks.optimize(text)
    with pytest.raises(ValueError, match="names no parameter"):
        networks.evaluate(root / "examples" / "tmd_warburton.toml", {"nothing": 1.0})
    with pytest.raises(TypeError):
        networks.optimize(42)
