"""examples/python/design_study.py --small runs end to end on a local Dask cluster, writes its
figure, and its records are the serial optimizations of the same variants."""

import importlib.util

import pytest

from structured_h2 import study, vehicles


def test_design_study_small(root, tmp_path):
    pytest.importorskip("distributed")
    pytest.importorskip("matplotlib")
    spec = importlib.util.spec_from_file_location("design_study", root / "examples" / "python" / "design_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "study.png"
    records = mod.main(["--small", "--out", str(out)])
    assert out.stat().st_size > 10_000
    assert len(records) == 4
    variants = study.grid({}, mod.axes(True), transform=mod.variant_config)
    for v, r in zip(variants, records):
        d = vehicles.optimize(vehicles.Config.from_dict(v.config))
        assert {k: r[k] for k in d.names} == d.parameters
    # the variants differ (the comparison is not vacuous)
    assert len({r["kf"] for r in records}) == 4
