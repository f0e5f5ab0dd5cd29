"""Design studies: one function mapped over many configurations, serially, through any
``concurrent.futures``-style executor, or on a ``dask.distributed.Client`` (a laptop's
processes or a cluster: the same code). No scheduler of its own.

Example::

    >>> from structured_h2 import study
    >>> variants = study.grid({"road": {"class": "B"}}, {"road.speed": [10.0, 20.0]})
    >>> [v.params for v in variants]
    [{'road.speed': 10.0}, {'road.speed': 20.0}]
    >>> rows = study.map(study.optimize_variant, variants)   # serial
    >>> [round(r["kf"]) for r in rows]                        # doctest: +SKIP
    [...]

With Dask::

    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        rows = study.map(study.optimize_variant, variants, executor=client)
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence

from ._util import warn_not_converged

__all__ = ["Variant", "grid", "set_path", "map", "optimize_variant", "to_dataframe"]


@dataclass
class Variant:
    """One configuration of a study: the config dict and the study parameters that made it."""

    config: dict
    """A config dict (the TOML file's tables), for :meth:`structured_h2.vehicles.Config.from_dict`."""
    params: dict = field(default_factory=dict)
    """The study's coordinates of this variant, e.g. ``{"road.speed": 20.0}``."""


def _keys(path: str) -> list:
    """``"a.b[1].c"`` or ``"a.b.1.c"`` -> ``["a", "b", "1", "c"]``."""
    return [k for k in path.replace("[", ".").replace("]", "").split(".") if k != ""]


def set_path(d: dict, path: str, value: Any) -> None:
    """Sets ``d["a"]["b"]... = value`` for ``path = "a.b..."``, creating tables on the way.
    A list index may appear as a number or in brackets: ``"vehicle.corners.0.x"``,
    ``"road.points[1].speed"`` (the spelling of error messages)."""
    keys = _keys(path)
    cur: Any = d
    for k in keys[:-1]:
        if isinstance(cur, list):
            cur = cur[int(k)]
        else:
            cur = cur.setdefault(k, {})
    last = keys[-1]
    if isinstance(cur, list):
        cur[int(last)] = value
    else:
        cur[last] = value


def grid(
    base: Mapping,
    axes: Mapping[str, Sequence],
    transform: Optional[Callable[[dict, dict], dict]] = None,
) -> list:
    """The Cartesian product of ``axes`` (``{dotted path: values}``) over the ``base`` config
    dict, as :class:`Variant` objects. Each axis value is written at its path; with
    ``transform(config, params)`` (called last, must return the config) an axis may stand
    for anything, e.g. a mass scale applied to a vehicle description.
    """
    names = list(axes)
    out = []
    for combo in itertools.product(*(list(axes[n]) for n in names)):
        params = dict(zip(names, combo))
        cfg = copy.deepcopy(dict(base))
        if transform is None:
            for n, v in params.items():
                set_path(cfg, n, v)
        else:
            cfg = transform(cfg, params)
        out.append(Variant(config=cfg, params=params))
    return out


def _is_dask_client(ex) -> bool:
    return type(ex).__module__.split(".")[0] == "distributed" and hasattr(ex, "gather")


def map(fn: Callable, items: Iterable, executor=None) -> list:
    """``[fn(x) for x in items]``, in order, computed by ``executor``:

    - ``None``: serially in this process;
    - a ``dask.distributed.Client``: ``client.map`` then ``client.gather`` (``fn`` and the
      items are pickled to the workers: use module-level functions);
    - anything else with ``.map(fn, items)`` (``concurrent.futures.ProcessPoolExecutor`` or
      ``ThreadPoolExecutor``; the Rust calls release the GIL, so threads run in parallel).

    An exception of ``fn`` is raised here.
    """
    items = list(items)
    if executor is None:
        return [fn(x) for x in items]
    if _is_dask_client(executor):
        futures = executor.map(fn, items, pure=False)
        return executor.gather(futures)
    return list(executor.map(fn, items))


def optimize_variant(v: Variant) -> dict:
    """Optimizes one variant and returns a flat record: the study parameters, the optimal
    parameters by name, ``h2_norm``, ``iterations``, ``termination``, ``converged``, and every
    Table 3 row (``row:<key>``). Module-level, so executors and Dask can pickle it. A variant
    whose optimization does not converge emits one
    :class:`~structured_h2.NotConvergedWarning` naming its parameters and the termination (in
    the process that runs it: a Dask worker logs it; the record's ``converged`` says it
    everywhere)."""
    from . import vehicles

    d = vehicles._optimize(vehicles.Config.from_dict(v.config))
    if not d.converged:
        warn_not_converged(
            f"optimize_variant: variant {v.params!r} did not converge: it stopped on "
            f"{d.termination}; its values are the best point found",
            stacklevel=3,
        )
    return _record(d, v.params)


def _record(d, params: Mapping) -> dict:
    rec = dict(params)
    rec.update(d.parameters)
    rec["h2_norm"] = d.h2_norm
    rec["iterations"] = d.outcome.iterations if d.outcome else 0
    rec["termination"] = d.termination
    rec["converged"] = d.converged
    for k, val in d.rows.items():
        rec["row:" + k] = val
    return rec


def to_dataframe(records: Sequence):
    """Records as a pandas DataFrame (pandas optional): dicts (e.g. of
    :func:`optimize_variant`) as they are, :class:`~structured_h2.vehicles.Design` objects as
    :func:`optimize_variant`'s record. The frame always has ``termination`` and ``converged``
    columns (``None`` and ``True`` where a record has none: a design only evaluated)."""
    from ._util import require_pandas

    recs = []
    for r in records:
        if isinstance(r, Mapping):
            r = dict(r)
        elif hasattr(r, "parameters") and hasattr(r, "rows"):
            r = _record(r, {})
        else:
            raise ValueError(
                f"`records`: a {type(r).__name__} is not a record (a dict or a Design)"
            )
        r.setdefault("termination", None)
        r.setdefault("converged", True)
        recs.append(r)
    pd = require_pandas()
    if not recs:
        return pd.DataFrame(columns=["termination", "converged"])
    return pd.DataFrame(recs)
