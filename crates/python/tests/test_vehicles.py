"""vehicles layer: the paper's example against the CLI's JSON (identical numbers), the paper's
printed values, configuration errors naming the field, sweep/freqresp/simulate against
independent computations."""

import json
import pickle
import subprocess

import numpy as np
import pytest

from paper_values import EQ39, H2_NORM
from structured_h2 import h2, vehicles


@pytest.fixture(scope="module")
def paper_design():
    return vehicles.optimize(vehicles.Config.paper())


def cli_json(bin_, *args):
    out = subprocess.run([bin_, *args, "--json", "-"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_optimize_matches_cli_json_to_the_last_digit(root, suspension_bin):
    path = root / "examples" / "paper_full_car.toml"
    cli = cli_json(suspension_bin, "optimize", str(path))
    d = vehicles.optimize(vehicles.Config.from_file(str(path)))
    # eq. (39): the parameters, bit for bit
    assert d.parameters == cli["parameters"]
    # Table 3: every row of the column, bit for bit
    rows = {k: v for k, v in d.rows.items() if k != "h2_norm"}
    assert rows == cli["rms"]
    assert d.h2_norm == cli["h2_norm"]
    assert d.outputs == cli["outputs"]
    assert d.outcome.iterations == cli["iterations"]
    assert d.outcome.termination == cli["termination"]
    # the optimizer's gradient is the one in θ (`gradient` in the JSON is ∂J/∂p in physical units)
    assert dict(zip(d.names, d.outcome.gradient.tolist())) == cli["gradient_theta"]
    # the whole document
    assert d.json == cli


def test_paper_problem_matches_cli_paper_json(suspension_bin, paper_design):
    cli = cli_json(suspension_bin, "paper")
    assert paper_design.json["parameters"] == cli["designs"]["optimal_passive"]["parameters"]
    assert paper_design.json["rms"] == cli["designs"]["optimal_passive"]["rms"]


def test_paper_values_eq39_and_table3(paper_design):
    # independent reference: the paper's printed numbers (eq. 39 within 0.2 %, H2 within 0.1 %)
    for k, v in EQ39.items():
        assert paper_design.parameters[k] == pytest.approx(v, rel=2e-3)
    assert paper_design.h2_norm == pytest.approx(H2_NORM["optimal_passive"], rel=1e-3)
    nominal = vehicles.evaluate(vehicles.Config.paper())
    assert nominal.h2_norm == pytest.approx(H2_NORM["nominal_passive"], rel=1e-3)
    assert paper_design.units == ["N/m", "N s/m", "N/m", "N s/m"]


def test_evaluate_given_values_and_designs(root):
    cfg = vehicles.Config.from_file(str(root / "examples" / "paper_full_car.toml"))
    ds = vehicles.evaluate(cfg)
    assert [d.name for d in ds] == ["nominal (Table 2)", "eq. (39)"]
    given = vehicles.evaluate(cfg, values=EQ39)
    assert given.parameters == ds[1].parameters
    assert given.h2_norm == ds[1].h2_norm
    with pytest.raises(ValueError, match="unknown parameter `kx`"):
        vehicles.evaluate(cfg, values={"kx": 1.0})


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="no_such_table"):
        vehicles.Config.from_dict({"no_such_table": {}})
    with pytest.raises(ValueError, match=r"speed"):
        vehicles.Config.from_dict({"road": {"speed": -5.0}})
    with pytest.raises(ValueError, match=r"max_iterations"):
        vehicles.Config.from_toml("[optimizer]\nmax_iterations = -1\n")
    with pytest.raises(ValueError, match="bogus"):
        vehicles.Config.from_toml("[vehicle]\npreset = \"bogus\"\n")
    with pytest.raises(ValueError, match="cannot read config file"):
        vehicles.Config.from_file("/nonexistent/x.toml")
    with pytest.raises(ValueError, match="None"):
        vehicles.Config.from_dict({"road": {"speed": None}})


def test_config_is_picklable_and_dict_equals_toml():
    c = vehicles.Config.from_dict({"road": {"speed": 20.0, "class": "C"}})
    c2 = pickle.loads(pickle.dumps(c))
    assert c2.text == c.text
    t = vehicles.Config.from_toml('[road]\nspeed = 20.0\nclass = "C"\n')
    assert vehicles.evaluate(c2).h2_norm == vehicles.evaluate(t).h2_norm


def test_presets_and_build_plant_match_config_problem():
    assert "full-car-8dof" in vehicles.presets()
    desc = vehicles.preset("full-car-8dof")
    vp = vehicles.build_plant(desc, {"road": {"speed": 30.0}})
    assert vp.names == ["kf", "cf", "kr", "cr"] and vp.plant.n_states == 28
    prob = vehicles.problem(vehicles.Config.paper())
    p = prob.plants[0][0]
    np.testing.assert_array_equal(vp.plant.A, p.A)
    np.testing.assert_array_equal(vp.plant.B1, p.B1)
    j1 = h2.cost_and_gradient(vp.plant, vp.structure, vp.theta0)[0]
    j2 = h2.cost_and_gradient(p, prob.structure, prob.theta0)[0]
    assert j1 == j2
    with pytest.raises(ValueError, match="invalid vehicle description"):
        vehicles.build_plant({"name": "x"})


def test_vehicle_files_toml_and_json(tmp_path):
    desc = vehicles.preset("half-car-pitch")
    jp = tmp_path / "car.json"
    jp.write_text(json.dumps(desc))
    assert vehicles.load_vehicle(jp) == desc
    a = vehicles.build_plant(str(jp)).plant.A
    np.testing.assert_array_equal(a, vehicles.build_plant("half-car-pitch").plant.A)
    bad = dict(desc, body=dict(desc["body"], mass=-1.0))
    bp = tmp_path / "bad.json"
    bp.write_text(json.dumps(bad))
    with pytest.raises(ValueError, match=r"bad.json.*mass"):
        vehicles.load_vehicle(bp)
    q = vehicles.preset("quarter-car")
    c = q["corners"][0]
    tp = tmp_path / "quarter.toml"
    tp.write_text(
        f'name = "q"\n[body]\nmass = {q["body"]["mass"]!r}\n[[corners]]\nname = "{c["name"]}"\n'
        f'x = {c["x"]!r}\ny = {c["y"]!r}\nunsprung_mass = {c["unsprung_mass"]!r}\n'
        f'tyre_stiffness = {c["tyre_stiffness"]!r}\nspring = {c["spring"]!r}\ndamper = {c["damper"]!r}\n'
    )
    np.testing.assert_array_equal(vehicles.build_plant(tp).plant.A, vehicles.build_plant("quarter-car").plant.A)
    tp.write_text('name = "x"\n[body]\nmass = 300.0\n')
    with pytest.raises(ValueError, match="quarter.toml"):
        vehicles.load_vehicle(tp)


def test_sweep_matches_single_optimizations(paper_design):
    sw = vehicles.sweep(vehicles.Config.paper(), [15.0, 30.0])
    assert sw.values.shape == (2, 4)
    # the fixed design is the optimum at `fixed_at` (the paper's 30 m/s), and each chunk of
    # speeds starts from it: the 15 m/s point is, bit for bit, the single optimization at
    # 15 m/s started there
    assert sw.fixed_at == 30.0
    np.testing.assert_array_equal(sw.values[1], paper_design.values)
    start = {"road": {"speed": 15.0}, "start": {"values": paper_design.parameters}}
    single = vehicles.optimize(vehicles.Config.from_dict(start))
    np.testing.assert_array_equal(sw.values[0], single.values)
    assert sw.h2_norm[0] == single.h2_norm
    # and the same optimum as a cold start from the config's start design
    cold = vehicles.optimize(vehicles.Config.from_dict({"road": {"speed": 15.0}}))
    np.testing.assert_allclose(sw.values[0], cold.values, rtol=1e-6)
    assert sw.h2_norm[0] == pytest.approx(cold.h2_norm, rel=1e-9)
    df = sw.to_dataframe()
    assert list(df["speed"]) == [15.0, 30.0] and "kf" in df.columns


def test_freqresp_matches_numpy_closed_loop(paper_design):
    f = np.array([0.5, 1.2, 10.0])
    fr = vehicles.freqresp(vehicles.Config.paper(), f, values=paper_design.parameters)
    vp = vehicles.build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    p, g = vp.plant, paper_design.gain
    a = p.A + p.B2 @ g @ p.C2
    c = vp.Cp + vp.Dp @ g @ p.C2
    for k, fk in enumerate(f):
        h = c @ np.linalg.solve(2j * np.pi * fk * np.eye(a.shape[0]) - a, p.B1)
        np.testing.assert_allclose(fr.magnitude[k], np.abs(h), rtol=1e-8, atol=1e-14)
    assert fr.outputs == vp.output_names
    assert len(fr.to_dataframe()) == fr.magnitude.size


def test_simulate_rms_approaches_theory(paper_design):
    sim = vehicles.simulate(vehicles.Config.paper(), duration=200.0, dt=0.005, seed=7)
    nominal = vehicles.evaluate(vehicles.Config.paper())
    # the prediction is the evaluator's RMS (an independent route: Gramian vs the report)
    for name, rms in nominal.outputs.items():
        i = sim.outputs.index(name)
        assert sim.predicted_rms[i] == pytest.approx(rms, rel=1e-8)
    # 200 s of a stationary run: every sample RMS within 15 % of theory
    ok = sim.predicted_rms > 0
    np.testing.assert_allclose(sim.rms[ok], sim.predicted_rms[ok], rtol=0.15)
    assert sim.y.shape == (len(sim.time), len(sim.outputs))
    with pytest.raises(ValueError, match="dt"):
        vehicles.simulate(vehicles.Config.paper(), duration=1.0, dt=-1.0)


def test_design_to_dataframe(paper_design):
    df = paper_design.to_dataframe()
    assert set(df["key"]) == set(paper_design.rows)
    assert paper_design.outcome.to_dataframe().shape[0] == paper_design.outcome.iterations + 1
