"""Design studies: serial, executors and a Dask LocalCluster with two worker processes give
the same results."""

import concurrent.futures as cf

import pytest

from structured_h2 import study

AXES = {"road.speed": [12.0, 25.0], "road.class": ["B", "C"]}


def variants():
    return study.grid({"structure": {"kind": "passive"}}, AXES)


def test_grid_is_the_cartesian_product():
    vs = variants()
    assert [v.params for v in vs] == [
        {"road.speed": 12.0, "road.class": "B"},
        {"road.speed": 12.0, "road.class": "C"},
        {"road.speed": 25.0, "road.class": "B"},
        {"road.speed": 25.0, "road.class": "C"},
    ]
    assert vs[1].config == {"structure": {"kind": "passive"}, "road": {"speed": 12.0, "class": "C"}}


def test_set_path_into_lists():
    d = {"vehicle": {"corners": [{"x": 1.0}, {"x": 2.0}]}}
    study.set_path(d, "vehicle.corners.1.x", 5.0)
    assert d["vehicle"]["corners"][1]["x"] == 5.0


@pytest.fixture(scope="module")
def serial():
    return study.map(study.optimize_variant, variants())


def test_threads_equal_serial(serial):
    with cf.ThreadPoolExecutor(2) as ex:
        assert study.map(study.optimize_variant, variants(), executor=ex) == serial


def test_dask_local_cluster_two_processes_equals_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        got = study.map(study.optimize_variant, variants(), executor=client)
    assert got == serial
    # the results differ between variants (the check is not vacuous): the optimum depends on
    # the speed, the road class only scales J (the same optimum, a larger norm)
    assert len({r["kf"] for r in serial}) == 2
    assert len({r["h2_norm"] for r in serial}) == 4


def test_errors_of_the_function_are_raised_here():
    bad = study.grid({}, {"road.speed": [-1.0]})
    with pytest.raises(ValueError, match="speed"):
        study.map(study.optimize_variant, bad)


def test_to_dataframe(serial):
    df = study.to_dataframe(serial)
    assert list(df["road.speed"]) == [12.0, 12.0, 25.0, 25.0]
