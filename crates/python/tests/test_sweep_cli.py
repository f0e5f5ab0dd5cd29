"""``vehicles.sweep`` against ``suspension sweep`` on examples/paper_full_car.toml: the same
warm-started run of the study crate on one thread, so per speed the same optimal parameters
and H2 norm (to 1e-12 relative) and the very same evaluation and iteration counts."""

import json
import subprocess

import pytest

from structured_h2 import vehicles

SPEEDS = [20.0, 30.0, 40.0]


@pytest.fixture(scope="module")
def cli_sweep(root, suspension_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep-cli")
    doc = out / "s.json"
    subprocess.run(
        [
            suspension_bin,
            "sweep",
            "examples/paper_full_car.toml",
            "--speeds",
            ",".join(f"{v:g}" for v in SPEEDS),
            "--threads",
            "1",
            "--out",
            str(out / "set"),
            "--json",
            str(doc),
            "--quiet",
        ],
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(doc.read_text())


@pytest.fixture(scope="module")
def py_sweep(root):
    config = vehicles.Config.from_file(str(root / "examples" / "paper_full_car.toml"))
    return vehicles.sweep(config, [20, 30, 40], threads=1)


def test_sweep_runs_every_speed(cli_sweep, py_sweep):
    assert cli_sweep["complete"] is True
    assert py_sweep.complete
    assert [p["speed"] for p in cli_sweep["points"]] == SPEEDS
    assert py_sweep.speeds.tolist() == SPEEDS
    assert len(py_sweep.designs) == len(SPEEDS)


@pytest.mark.parametrize("k", range(len(SPEEDS)))
def test_sweep_point_equals_the_cli_point(cli_sweep, py_sweep, k):
    cli = cli_sweep["points"][k]["optimal"]
    d = py_sweep.designs[k]
    assert d.outcome is not None, f"{SPEEDS[k]} m/s: not optimized"
    # the optimal parameters
    assert sorted(d.parameters) == sorted(cli["parameters"])
    for name, value in cli["parameters"].items():
        assert d.parameters[name] == pytest.approx(value, rel=1e-12, abs=0.0), name
    # the H2 norm
    assert d.h2_norm == pytest.approx(cli["h2_norm"], rel=1e-12, abs=0.0)
    assert py_sweep.h2_norm[k] == pytest.approx(cli["h2_norm"], rel=1e-12, abs=0.0)
    # the same run: the same counts
    assert d.outcome.evaluations == cli["evaluations"]
    assert d.outcome.iterations == cli["iterations"]
    # a real optimization (a count of 0 would match trivially)
    assert d.outcome.iterations > 0
