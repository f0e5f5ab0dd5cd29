"""Results say when they did not converge, and config dicts take numpy values and name the
dotted path of a bad value.

A. Every termination the Rust driver and the constrained outer loop can return is listed in
   ``h2.TERMINATIONS``; every result object carries ``termination`` and ``converged``; a run
   that does not converge emits one ``NotConvergedWarning`` (a ``UserWarning`` subclass the
   user can filter or turn into an error) naming the design and the termination.
B. ``Config.from_dict`` accepts numpy scalars and arrays, refuses NaN and infinities naming
   the dotted path, and a type error names the dotted path, not a line of generated TOML.
"""

import re
import warnings

import numpy as np
import pytest

import structured_h2 as sh2
from structured_h2 import h2, study, vehicles
from structured_h2 import NotConvergedWarning

# Two iterations cannot meet the gradient test on the paper's problem.
SHORT = {"optimizer": {"max_iterations": 2}}


def _enum_variants(path, name):
    """The variant names of `pub enum <name> { ... }` in a Rust source file."""
    text = path.read_text()
    m = re.search(r"pub enum " + name + r" \{(.*?)\n\}", text, re.S)
    assert m, f"enum {name} not found in {path}"
    body = re.sub(r"//[^\n]*", "", m.group(1))
    return {v for v in re.findall(r"^\s*([A-Z]\w*)\s*,?\s*$", body, re.M)}


def _not_converged(record):
    return [w for w in record if issubclass(w.category, NotConvergedWarning)]


# --- A. terminations ------------------------------------------------------------------------


def test_terminations_list_every_rust_variant(root):
    driver = _enum_variants(root / "crates/structured-h2/src/optimizer/mod.rs", "Termination")
    outer = _enum_variants(
        root / "crates/structured-h2/src/constrained.rs", "ConstrainedTermination"
    )
    assert "StabilityBoundary" in driver and "Infeasible" in outer
    assert set(h2.DRIVER_TERMINATIONS) == driver
    assert set(h2.CONSTRAINED_TERMINATIONS) == outer
    assert set(h2.TERMINATIONS) == driver | outer
    assert len(h2.TERMINATIONS) == len(set(h2.TERMINATIONS))
    assert set(h2.CONVERGED_TERMINATIONS) == {
        "GradientTolerance",
        "PaperGradientTolerance",
        "Converged",
    }
    assert issubclass(NotConvergedWarning, UserWarning)
    assert sh2.NotConvergedWarning is h2.NotConvergedWarning is NotConvergedWarning


def test_optimize_not_converged_warns_once_and_carries_termination():
    with pytest.warns(NotConvergedWarning) as rec:
        d = vehicles.optimize(SHORT)
    ws = _not_converged(rec)
    assert len(ws) == 1
    msg = str(ws[0].message)
    assert "'optimized'" in msg and "MaxIterations" in msg
    assert ws[0].filename == __file__  # points at the caller
    assert d.termination == "MaxIterations" and d.converged is False
    assert d.outcome.termination == "MaxIterations" and not d.outcome.converged
    assert d.termination in h2.TERMINATIONS


def test_not_converged_warning_can_be_an_error():
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        with pytest.raises(NotConvergedWarning, match="MaxIterations"):
            vehicles.optimize(SHORT)


def test_converged_optimize_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        d = vehicles.optimize(vehicles.Config.paper())
    assert d.converged is True and d.termination in h2.CONVERGED_TERMINATIONS


def test_evaluated_design_has_no_termination():
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        d = vehicles.evaluate(vehicles.Config.paper())
    assert d.termination is None and d.converged is True


def test_stability_boundary_is_reported():
    # The half car at 10 m/s: the optimum lies on the stability boundary (docs/reliability.md).
    cfg = {
        "vehicle": {"preset": "half-car-pitch"},
        "road": {"class": "B", "pade_order": 4, "speed": 10.0},
    }
    with pytest.warns(NotConvergedWarning, match="StabilityBoundary") as rec:
        d = vehicles.optimize(cfg)
    assert len(_not_converged(rec)) == 1
    assert d.termination == "StabilityBoundary" and d.converged is False


def test_h2_optimize_warns():
    plant = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
                     D12=[[0.0], [1.0]], C2=[[1.0]])
    s = h2.LinearStructure(1, 1)
    s.add("k", [(0, 0, -1.0)], transform="square")
    with pytest.warns(NotConvergedWarning, match="h2.optimize.*MaxIterations") as rec:
        res = h2.optimize(plant, s, [5.0], settings={"max_iterations": np.int64(1)})
    assert len(_not_converged(rec)) == 1
    assert res.termination == "MaxIterations" and not res.converged
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        assert h2.optimize(plant, s, [2.0]).converged


def test_sweep_warns_once_naming_the_speeds_and_has_columns():
    with pytest.warns(NotConvergedWarning) as rec:
        r = vehicles.sweep(SHORT, [10.0, 20.0], threads=1)
    ws = _not_converged(rec)
    assert len(ws) == 1
    msg = str(ws[0].message)
    assert "2 of 2 speeds" in msg and "MaxIterations at 10, 20 m/s" in msg
    assert r.terminations == ["MaxIterations", "MaxIterations"]
    assert r.converged.tolist() == [False, False]
    assert r.not_converged == [(10.0, "MaxIterations"), (20.0, "MaxIterations")]
    assert all(d.termination == "MaxIterations" for d in r.designs)
    df = r.to_dataframe()
    assert df["termination"].tolist() == ["MaxIterations"] * 2
    assert df["converged"].tolist() == [False, False]


def test_sweep_of_the_half_car_names_the_boundary_speeds():
    # 5-16 m/s end on the stability boundary, 17-40 m/s converge (docs/reliability.md).
    cfg = {"vehicle": {"preset": "half-car-pitch"}, "road": {"class": "B", "pade_order": 4}}
    with pytest.warns(NotConvergedWarning) as rec:
        r = vehicles.sweep(cfg, [8.0, 10.0, 30.0], threads=1)
    ws = _not_converged(rec)
    assert len(ws) == 1
    assert "2 of 3 speeds did not converge (StabilityBoundary at 8, 10 m/s)" in str(ws[0].message)
    df = r.to_dataframe()
    assert df["converged"].tolist() == [False, False, True]
    assert df["termination"].tolist()[:2] == ["StabilityBoundary"] * 2
    assert df["termination"].tolist()[2] in h2.CONVERGED_TERMINATIONS


def test_sweep_converged_and_evaluated_columns():
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        r = vehicles.sweep(vehicles.Config.paper(), [20.0, 30.0], threads=1)
        e = vehicles.sweep(vehicles.Config.paper(), [20.0], optimize=False)
    df = r.to_dataframe()
    assert df["converged"].tolist() == [True, True]
    assert set(df["termination"]) <= set(h2.CONVERGED_TERMINATIONS)
    assert e.to_dataframe()["termination"].tolist() == [None]
    assert e.to_dataframe()["converged"].tolist() == [True]


def test_study_records_carry_termination():
    variants = study.grid(SHORT, {"road.speed": [20.0]})
    with pytest.warns(NotConvergedWarning, match=r"\{'road.speed': 20.0\}.*MaxIterations"):
        rows = study.map(study.optimize_variant, variants)
    assert rows[0]["termination"] == "MaxIterations" and rows[0]["converged"] is False
    df = study.to_dataframe(rows)
    assert df["converged"].tolist() == [False]
    # Designs and records without the keys get the columns too.
    d = vehicles.evaluate(vehicles.Config.paper())
    df2 = study.to_dataframe([d, {"x": 1.0}])
    assert df2["termination"].tolist() == [None, None]
    assert df2["converged"].tolist() == [True, True]
    assert list(study.to_dataframe([]).columns) == ["termination", "converged"]


# --- B. config dicts --------------------------------------------------------------------------


def test_numpy_scalars_and_arrays_in_config_dicts():
    cfg = vehicles.Config.from_dict(
        {
            "road": {"speed": np.float32(20.0), "class": "C"},
            "optimizer": {"max_iterations": np.int64(50)},
            "bounds": {"front": np.array([1e-2, 1e-3]), "skyhook": np.bool_(True)},
        }
    )
    ref = vehicles.Config.from_toml(
        '[road]\nspeed = 20.0\nclass = "C"\n[optimizer]\nmax_iterations = 50\n'
        "[bounds]\nfront = [0.01, 0.001]\nskyhook = true\n"
    )
    assert "max_iterations = 50\n" in cfg.text and "skyhook = true\n" in cfg.text
    assert "front = [0.01, 0.001]" in cfg.text
    assert vehicles.evaluate(cfg).h2_norm == vehicles.evaluate(ref).h2_norm


def test_grid_over_numpy_arange():
    variants = study.grid({"road": {"class": "B"}}, {"road.speed": np.arange(10, 41, 10)})
    norms = [vehicles.evaluate(v.config).h2_norm for v in variants]
    ref = [vehicles.evaluate({"road": {"class": "B", "speed": float(s)}}).h2_norm
           for s in (10, 20, 30, 40)]
    assert norms == ref


def test_set_path_takes_the_message_spelling():
    d = {"road": {"points": [{"speed": 10.0}, {"speed": 20.0}]}}
    study.set_path(d, "road.points[1].speed", 25.0)
    study.set_path(d, "road.points.0.speed", 15.0)
    assert d["road"]["points"] == [{"speed": 15.0}, {"speed": 25.0}]


@pytest.mark.parametrize(
    "value, shown",
    [(float("nan"), "nan"), (np.float64("inf"), "inf"), (np.float32("-inf"), "-inf")],
)
def test_non_finite_values_name_the_path(value, shown):
    d = {"road": {"points": [{"speed": 10.0}, {"speed": value}]}}
    with pytest.raises(ValueError, match=re.escape(f"`road.points[1].speed` = {shown} is not a finite number")):
        vehicles.Config.from_dict(d)


def test_type_errors_name_the_path_not_a_line():
    cases = [
        ({"road": {"points": [{"speed": 10.0}, {"speed": "fast"}]}}, "road.points[1].speed"),
        ({"optimizer": {"max_iterations": "many"}}, "optimizer.max_iterations"),
        ({"road": {"class": "B", "sped": 10.0}}, "road.sped"),
        ({"bounds": {"front": [1e-2, "x"]}}, "bounds.front"),
    ]
    for d, path in cases:
        with pytest.raises(ValueError) as e:
            vehicles.Config.from_dict(d)
        msg = str(e.value)
        assert f"`{path}`" in msg, msg
        assert "line" not in msg and "column" not in msg, msg


def test_other_bad_values_name_the_path():
    with pytest.raises(ValueError, match=r"`road.speed` is None"):
        vehicles.Config.from_dict({"road": {"speed": None}})
    with pytest.raises(ValueError, match=r"`road.speed`: a object is not a config value"):
        vehicles.Config.from_dict({"road": {"speed": object()}})
    with pytest.raises(ValueError, match=r"`road`: the key 1 is not a string"):
        vehicles.Config.from_dict({"road": {1: 2.0}})


def test_numpy_in_plant_options_and_settings():
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": np.float32(30.0)}})
    ref = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    assert np.array_equal(vp.plant.A, ref.plant.A)
    with pytest.raises(ValueError, match=r"`road.speed` = nan is not a finite number"):
        vehicles.build_plant("full-car-8dof", {"road": {"speed": np.nan}})
