"""One mapping from the study library's error kinds to Python exceptions, whichever entry
point raised them: bad input is ValueError, a numerical failure H2Error, an unreadable file
OSError; the study's warnings are UserWarnings."""

import warnings

import pytest

import structured_h2 as sh2
from structured_h2 import h2, vehicles

QUARTER_ZERO = {
    "vehicle": {"preset": "quarter-car"},
    "start": {"find_stabilizing": False, "values": {"k": 0.0, "c": 0.0}},
}


def test_a_refused_start_is_h2error_from_both_layers():
    cfg = vehicles.Config.from_dict(QUARTER_ZERO)
    with pytest.raises(sh2.H2Error, match="does not stabilize"):
        vehicles.optimize(cfg)
    prob = vehicles.problem(cfg)
    with pytest.raises(sh2.H2Error, match="stabiliz"):
        h2.optimize(
            prob.objective(), prob.structure, prob.theta0, settings={"find_stabilizing_start": False}
        )


def test_bad_input_is_valueerror_and_a_missing_file_oserror(tmp_path):
    with pytest.raises(ValueError, match="road.speed"):
        vehicles.Config.from_dict({"road": {"speed": -3.0}})
    with pytest.raises(ValueError):
        vehicles.Config.from_dict({"vehicle": {"preset": "no-such-car"}})
    # A config is checked where it is made: its vehicle file is read then.
    with pytest.raises(OSError, match="missing.toml"):
        vehicles.Config.from_dict({"vehicle": {"file": str(tmp_path / "missing.toml")}})


def test_study_notices_are_user_warnings():
    with pytest.warns(UserWarning, match="gradient_tolerance"):
        vehicles.Config.from_dict(
            {"optimizer": {"stop": "paper", "gradient_tolerance": 1e-9}}
        )
    searched = dict(QUARTER_ZERO, start={"find_stabilizing": True, "values": {"k": 0.0, "c": 0.0}})
    with pytest.warns(UserWarning, match="searched a stabilizing start"):
        d = vehicles.optimize(vehicles.Config.from_dict(searched))
    assert d.outcome.converged
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        vehicles.optimize(vehicles.Config.paper())
