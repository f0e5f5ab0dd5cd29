"""Vehicles and configurations: ``vehicle-models`` and the ``suspension`` command's library.

A :class:`Config` is the command's TOML configuration (the user guide's format), parsed and
validated by the command's own parser, from a file, a string or a dict. :func:`optimize`,
:func:`evaluate`, :func:`sweep`, :func:`freqresp` and :func:`simulate` run what the
subcommands of the same names run and return result objects whose fields are numpy arrays and
plain dicts (``to_dataframe()`` when pandas is installed).

Units are SI throughout (N/m, N s/m, m/s, m, s); the passive parameters ``kf, cf, kr, cr``
are per wheel (left = right on each axle); the Table 3 rows (``Design.rows``) are in the
paper's display units (mm, %, cm/s, 1e-2 rad/s; ``Design.row_units``).

Example: the paper's optimal passive design (eq. 39)::

    >>> from structured_h2 import vehicles
    >>> d = vehicles.optimize(vehicles.Config.paper())
    >>> sorted(d.parameters)
    ['cf', 'cr', 'kf', 'kr']
    >>> round(d.h2_norm, 4)
    6.6524
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import Config as _NativeConfig
from ._util import plain, warn_not_converged
from .h2 import Evaluator, MultiModel, OptimizeResult, Plant, LinearStructure

__all__ = [
    "Config",
    "Design",
    "presets",
    "preset",
    "load_vehicle",
    "build_plant",
    "VehiclePlant",
    "Problem",
    "problem",
    "evaluator",
    "optimize",
    "evaluate",
    "sweep",
    "SweepResult",
    "freqresp",
    "FrequencyResponse",
    "simulate",
    "Simulation",
    "bounds",
    "Bounds",
    "Rung",
]

#: A validated configuration: ``Config.from_toml(text)``, ``Config.from_file(path)``,
#: ``Config.from_dict(d)`` (the TOML tables as dicts), ``Config.paper()``. Picklable.
Config = _NativeConfig


def _load(cfg: Union[Config, str, os.PathLike, Mapping]) -> Config:
    """A Config from a Config, a dict, a TOML file path or TOML text."""
    if isinstance(cfg, _NativeConfig):
        return cfg
    if isinstance(cfg, Mapping):
        return _NativeConfig.from_dict(dict(cfg))
    if isinstance(cfg, os.PathLike) or (isinstance(cfg, str) and cfg.endswith(".toml") and "\n" not in cfg):
        return _NativeConfig.from_file(os.fspath(cfg))
    if isinstance(cfg, str):
        return _NativeConfig.from_toml(cfg)
    raise ValueError(
        f"`config` must be a Config, a dict, a TOML path or TOML text, got {type(cfg).__name__}"
    )


@dataclass
class Design:
    """One design evaluated (and possibly optimized) on a configuration's operating points."""

    name: str
    names: list
    """Parameter names (``kf, cf, kr, cr`` for the paper's car)."""
    units: list
    """Parameter units."""
    values: np.ndarray
    """Physical parameter values (SI, per wheel)."""
    gain: np.ndarray
    """The gain ``F`` (``n_controls x n_measurements``)."""
    objective: float
    """``sum_k w_k J_k`` over the operating points."""
    h2_norm: float
    """Closed-loop H2 norm (one point), or ``sqrt(objective)`` (several)."""
    points: list = field(repr=False)
    """Per operating point: ``speed``, ``gr``, ``weight``, ``cost``, ``h2_norm``, ``rows``
    (Table 3 rows by key), ``row_units``, ``row_labels``, ``outputs`` (RMS of every physical
    output, SI)."""
    outcome: Optional[OptimizeResult] = field(default=None, repr=False)
    """The optimizer's outcome when optimized (for a constrained run: the last inner run)."""
    json: dict = field(default_factory=dict, repr=False)
    """The document ``suspension optimize/evaluate --json`` writes, key for key."""
    termination: Optional[str] = None
    """Why the optimization stopped, one of :data:`structured_h2.h2.TERMINATIONS` (for a
    constrained run the outer loop's, e.g. ``Infeasible``); ``None`` for a design only
    evaluated."""
    converged: bool = True
    """Whether the optimization met its convergence test (``True`` for a design only
    evaluated)."""

    @classmethod
    def _from_native(cls, d: dict) -> "Design":
        d = dict(d)
        o = d.pop("outcome")
        doc = json.loads(d.pop("json"))
        return cls(outcome=None if o is None else OptimizeResult(**o), json=doc, **d)

    def _warn_if_not_converged(self, what: str, stacklevel: int = 4) -> None:
        if not self.converged:
            warn_not_converged(
                f"{what}: design {self.name!r} did not converge: it stopped on "
                f"{self.termination}; its values are the best point found",
                stacklevel=stacklevel,
            )

    @property
    def parameters(self) -> dict:
        """``{name: value}``."""
        return dict(zip(self.names, (float(v) for v in self.values)))

    @property
    def rows(self) -> dict:
        """Table 3 rows of the first operating point, ``{key: value}`` in display units."""
        return dict(self.points[0]["rows"])

    @property
    def row_units(self) -> dict:
        """Display units of :attr:`rows`."""
        return dict(self.points[0]["row_units"])

    @property
    def outputs(self) -> dict:
        """RMS (SI) of every physical output at the first operating point."""
        return dict(self.points[0]["outputs"])

    def to_dataframe(self):
        """Table 3 rows per operating point as a pandas DataFrame (pandas is optional)."""
        from ._util import require_pandas

        pd = require_pandas()
        recs = []
        for p in self.points:
            for k, v in p["rows"].items():
                recs.append(
                    {
                        "speed": p["speed"],
                        "key": k,
                        "label": p["row_labels"][k],
                        "unit": p["row_units"][k],
                        "value": v,
                    }
                )
        return pd.DataFrame(recs)


def presets() -> dict:
    """The built-in vehicles: ``{name: summary}``."""
    return dict(_native.presets())


def preset(name: str) -> dict:
    """A built-in vehicle description as a dict (edit it and pass it to :func:`build_plant`
    or as ``{"vehicle": ...}`` of a config dict)."""
    return json.loads(_native.preset_json(name))


@dataclass
class VehiclePlant:
    """A vehicle's generalized plant with its passive structure and names."""

    plant: Plant
    structure: LinearStructure
    """Passive structure, left = right per axle, ``k = theta^2``, ``c = theta^2``."""
    theta0: np.ndarray
    """``theta`` of the description's nominal springs and dampers."""
    names: list
    nominal_values: np.ndarray
    state_names: list
    disturbance_names: list
    control_names: list
    measurement_names: list
    cost_names: list
    output_names: list
    output_units: list
    Cp: np.ndarray = field(repr=False)
    """Unweighted physical outputs ``Cp x + Dp u`` (rows: ``output_names``)."""
    Dp: np.ndarray = field(repr=False)

    def evaluator(self, *, release_gil: bool = True) -> Evaluator:
        """A persistent :class:`structured_h2.h2.Evaluator` of this plant and its passive
        structure (``theta`` as :attr:`theta0`: ``k = theta^2``, ``c = theta^2``).

        >>> vp = build_plant("full-car-8dof", {"road": {"speed": 30.0}})
        >>> ev = vp.evaluator()
        >>> j, g = ev.cost_and_gradient(vp.theta0)
        >>> g.shape, round(float(np.sqrt(j)), 3)
        ((4,), 7.142)
        """
        return Evaluator(self.plant, self.structure, release_gil=release_gil)


def load_vehicle(path: Union[str, os.PathLike]) -> dict:
    """A vehicle description file (TOML or JSON, the user guide's format) as a dict, validated
    (``ValueError`` naming the file and the field otherwise)."""
    return json.loads(_native.vehicle_file_json(os.fspath(path)))


def build_plant(vehicle: Union[str, os.PathLike, Mapping], spec: Optional[Mapping] = None) -> VehiclePlant:
    """The generalized plant (eq. 14) of a vehicle (a preset name, a description file path
    ending in ``.toml``/``.json``, or a description dict as :func:`preset` returns) with plant
    options ``spec`` (``{"road": {"speed": 30.0, "class":
    "B", ...}, "comfort_filter": "paper", "weights": {...}}``, every key optional).

    >>> vp = build_plant("full-car-8dof", {"road": {"speed": 30.0}})
    >>> vp.plant.n_states, vp.names
    (28, ['kf', 'cf', 'kr', 'cr'])
    """
    if isinstance(vehicle, os.PathLike) or (
        isinstance(vehicle, str) and vehicle.endswith((".toml", ".json"))
    ):
        desc = load_vehicle(vehicle)
    elif isinstance(vehicle, str):
        desc = preset(vehicle)
    else:
        desc = vehicle
    d = _native.build_plant(
        json.dumps(plain(desc, what="`vehicle`")),
        None if spec is None else json.dumps(plain(spec, what="`spec`")),
    )
    return VehiclePlant(**d)


@dataclass
class Problem:
    """The problem a configuration describes, for :mod:`structured_h2.h2` (:func:`problem`)."""

    plants: list
    """``(Plant, weight)`` per operating point."""
    structure: object
    """The gain structure (``LinearStructure`` or ``FullStaticOutputFeedback``)."""
    theta0: np.ndarray
    """The start ``theta`` (the config's start design)."""
    names: list
    """Parameter names."""
    units: list
    """Parameter units."""
    speeds: list
    """Speed of each operating point, m/s."""

    def objective(self, point: Optional[int] = None):
        """The ``plant`` argument of the :mod:`~structured_h2.h2` functions: the plant of one
        operating point (``point``), or, by default, what ``suspension optimize`` minimizes:
        the only plant, or the weighted :class:`~structured_h2.h2.MultiModel` of all points."""
        if point is not None:
            return self.plants[point][0]
        if len(self.plants) == 1:
            return self.plants[0][0]
        return MultiModel(self.plants)

    def evaluator(self, point: Optional[int] = None, *, release_gil: bool = True) -> Evaluator:
        """A persistent :class:`~structured_h2.h2.Evaluator` of :meth:`objective` and the
        structure.

        >>> prob = problem(Config.paper())
        >>> ev = prob.evaluator()
        >>> round(float(np.sqrt(ev.cost(prob.theta0))), 3)
        7.142
        """
        return Evaluator(self.objective(point), self.structure, release_gil=release_gil)


def problem(config) -> Problem:
    """The :class:`Problem` a configuration describes, for :mod:`structured_h2.h2`: the
    plants (``(Plant, weight)`` per operating point), ``structure``, ``theta0``, ``names``,
    ``units``, ``speeds``; ``problem.evaluator()`` a persistent evaluator of its objective."""
    return Problem(**_native.config_problem(_load(config)))


def evaluator(config, point: Optional[int] = None, *, release_gil: bool = True) -> Evaluator:
    """A persistent :class:`~structured_h2.h2.Evaluator` of a configuration's objective (what
    ``suspension optimize`` minimizes; one operating point with ``point``):
    ``problem(config).evaluator(point)``. ``theta`` is in the order of
    ``problem(config).names``."""
    return problem(config).evaluator(point, release_gil=release_gil)


def optimize(config, callback: Optional[Callable[[dict], Optional[bool]]] = None) -> Design:
    """Optimize a configuration (``suspension optimize CONFIG``): the optimizer settings are
    the config's ``[optimizer]``. ``callback`` as in :func:`structured_h2.h2.optimize`.
    The GIL is released; Ctrl-C raises ``KeyboardInterrupt``. A run that stops without
    converging (``design.converged`` is ``False``) returns its best point and emits one
    :class:`~structured_h2.NotConvergedWarning` naming the design and the termination."""
    d = _optimize(config, callback)
    d._warn_if_not_converged("optimize")
    return d


def _optimize(config, callback=None) -> Design:
    """:func:`optimize` without the warning (for callers that emit their own)."""
    return Design._from_native(_native.optimize_config(_load(config), callback))


def evaluate(config, values: Optional[Mapping[str, float]] = None) -> Union[Design, list]:
    """Evaluate a design (``suspension evaluate CONFIG``): with ``values`` (``{name:
    value}``, missing names keep the start) one :class:`Design`; without, the config's
    ``[[designs]]`` as a list (the start design alone when there are none, returned as one
    :class:`Design`)."""
    ds = [
        Design._from_native(d)
        for d in _native.evaluate_config(_load(config), None if values is None else dict(values))
    ]
    return ds[0] if len(ds) == 1 else ds


@dataclass
class SweepResult:
    """Designs over speeds (the paper's Figures 4-7)."""

    speeds: np.ndarray
    names: list
    values: np.ndarray
    """``(n_speeds, n_params)`` physical parameter values."""
    h2_norm: np.ndarray
    designs: list = field(repr=False)
    nominal_h2_norm: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The start design's H2 norm at each speed (empty with ``optimize=False``)."""
    fixed_h2_norm: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    """The fixed design's (the optimum at ``fixed_at``) H2 norm at each speed."""
    fixed_at: Optional[float] = None
    complete: bool = True
    """Every speed finished (False when interrupted)."""

    @property
    def terminations(self) -> list:
        """The termination of the design at each speed (``None`` where only evaluated)."""
        return [d.termination for d in self.designs]

    @property
    def converged(self) -> np.ndarray:
        """Whether the optimization converged at each speed (bool array)."""
        return np.array([d.converged for d in self.designs], dtype=bool)

    @property
    def not_converged(self) -> list:
        """``(speed, termination)`` of every speed whose optimization did not converge."""
        return [
            (float(v), d.termination)
            for v, d in zip(self.speeds, self.designs)
            if not d.converged
        ]

    def to_dataframe(self):
        """One row per speed: the parameters, the H2 norm, ``termination``, ``converged`` and
        every Table 3 row."""
        from ._util import require_pandas

        pd = require_pandas()
        recs = []
        for v, d in zip(self.speeds, self.designs):
            r = {
                "speed": float(v),
                "h2_norm": d.h2_norm,
                "termination": d.termination,
                "converged": d.converged,
            }
            r.update(d.parameters)
            r.update(d.rows)
            recs.append(r)
        return pd.DataFrame(recs)


def sweep(
    config, speeds, optimize: bool = True, fixed_at=None, threads=None, callback=None
) -> SweepResult:
    """The speed sweep of ``suspension sweep`` (m/s): each speed optimized warm-started from
    the previous one, in contiguous chunks over ``threads`` (default: all cores), so the same
    numbers and evaluation counts as the command. ``fixed_at`` (default ``sweep.fixed_at``)
    is the speed of the fixed design. With ``optimize=False`` the start design is evaluated at
    each speed instead. ``callback(info)`` sees every accepted iterate (return True to stop).
    When some speeds do not converge, one :class:`~structured_h2.NotConvergedWarning` names
    how many and which (``result.not_converged``; ``termination`` and ``converged`` columns in
    ``to_dataframe()``).
    """
    speeds = np.asarray(speeds, dtype=float)
    r = _native.sweep_config(_load(config), speeds, optimize, fixed_at, threads, callback)
    ds = [Design._from_native(d) for d in r["designs"]]
    done = np.asarray(r["speeds"], dtype=float) if "speeds" in r else speeds
    res = SweepResult(
        speeds=done,
        names=ds[0].names if ds else [],
        values=np.array([d.values for d in ds]),
        h2_norm=np.array([d.h2_norm for d in ds]),
        designs=ds,
        nominal_h2_norm=np.asarray(r.get("nominal_h2_norm", []), dtype=float),
        fixed_h2_norm=np.asarray(r.get("fixed_h2_norm", []), dtype=float),
        fixed_at=r.get("fixed_at"),
        complete=r.get("complete", True),
    )
    bad = res.not_converged
    if bad:
        by = {}
        for v, t in bad:
            by.setdefault(t, []).append(f"{v:g}")
        which = "; ".join(f"{t} at {', '.join(vs)} m/s" for t, vs in by.items())
        warn_not_converged(
            f"sweep: {len(bad)} of {len(res.speeds)} speeds did not converge ({which}); "
            "their designs are the best points found"
        )
    return res


@dataclass
class FrequencyResponse:
    """|H(j 2 pi f)| from each road input to each physical output (Figure 8)."""

    frequency: np.ndarray
    """Hz."""
    outputs: list
    units: list
    inputs: list
    magnitude: np.ndarray
    """``(n_frequencies, n_outputs, n_inputs)``, SI per unit white-noise input."""

    def to_dataframe(self):
        """Long format: frequency, output, input, magnitude."""
        from ._util import require_pandas

        pd = require_pandas()
        f, o, i = np.meshgrid(
            np.arange(len(self.frequency)), np.arange(len(self.outputs)), np.arange(len(self.inputs)),
            indexing="ij",
        )
        return pd.DataFrame(
            {
                "frequency": self.frequency[f.ravel()],
                "output": np.array(self.outputs, dtype=object)[o.ravel()],
                "input": np.array(self.inputs, dtype=object)[i.ravel()],
                "magnitude": self.magnitude.ravel(),
            }
        )


def freqresp(config, frequencies, values: Optional[Mapping[str, float]] = None) -> FrequencyResponse:
    """Frequency response of a design (``values`` by name; default: the start)."""
    d = _native.freqresp_config(
        _load(config), np.asarray(frequencies, dtype=float), None if values is None else dict(values)
    )
    return FrequencyResponse(**d)


@dataclass
class Simulation:
    """A time-domain run under the road noise."""

    time: np.ndarray
    outputs: list
    units: list
    y: np.ndarray = field(repr=False)
    """``(n_steps + 1, n_outputs)``, SI."""
    rms: np.ndarray
    """Measured RMS of each output."""
    predicted_rms: np.ndarray
    """RMS from the Lyapunov equation (what the run should approach)."""

    def to_dataframe(self):
        """Time and every output as columns."""
        from ._util import require_pandas

        pd = require_pandas()
        df = pd.DataFrame(self.y, columns=self.outputs)
        df.insert(0, "time", self.time)
        return df


def simulate(
    config,
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    seed: Optional[int] = None,
    values: Optional[Mapping[str, float]] = None,
) -> Simulation:
    """Simulate a design (default: the start) for ``duration`` s with step ``dt`` s (defaults:
    the config's ``[simulate]``), exact discretization, stationary start."""
    d = _native.simulate_config(
        _load(config), duration, dt, seed, None if values is None else dict(values)
    )
    return Simulation(**d)


@dataclass
class Rung:
    """One rung of the active-limits ladder (:func:`bounds`), evaluated on the noise-free plant
    with the control-effort weight."""

    key: str
    """``passive``, ``skyhook``, ``structured``, ``full_order`` or ``full_state``."""
    label: str
    cost: float
    """``J`` with the effort term ``ρ² Σ RMS(u)²``."""
    h2_norm: float
    performance_h2: float
    """``√(J − ρ² Σ RMS(u)²)``: the config's own weighted outputs."""
    force_rms: dict
    """RMS force of each channel, N."""
    rows: dict
    """The Table 3 rows (display units)."""
    converged: bool
    termination: str
    gain: Optional[np.ndarray] = field(default=None, repr=False)
    """``F`` (static designs), ``K`` (full state, ``u = K x``)."""
    parameters: dict = field(default_factory=dict)
    controller: Optional[tuple] = field(default=None, repr=False)
    """``(A, B, C, D)`` of the full-order controller ``y → u`` (positive feedback ``u = K(s) y``)."""
    synthesis_cost: Optional[float] = None
    """The synthesis' own optimum: ``trace(B1ᵀ X B1)`` (full state), the cost with the
    measurement noise (full order)."""


@dataclass
class Bounds:
    """The ladder passive → skyhook → structured active → full-order → full-state H2 on one
    plant and one cost, and the control-effort front (``suspension bounds``)."""

    speed: float
    effort_weight: float
    rungs: dict
    """:class:`Rung` by key, in ladder order."""
    orderings: list
    """``{"statement", "lhs", "rhs", "holds"}`` for each ordering the ladder must satisfy."""
    gap_closed: float
    """Share of the passive-to-full-state gap in ``J`` that the structured design closes."""
    front: list = field(repr=False)
    """One dict per effort weight: ``effort_weight``, ``structured_h2``,
    ``structured_force_rms``, ``full_state_h2``, ``full_state_force_rms``, …"""
    document: dict = field(repr=False)
    """The whole JSON document (``bounds.json``)."""

    def to_dataframe(self):
        """One row per rung: cost, H2 norm, performance, mean RMS force and the Table 3 rows."""
        from ._util import require_pandas

        pd = require_pandas()
        recs = []
        for r in self.rungs.values():
            f = np.array(list(r.force_rms.values()), dtype=float)
            rec = {
                "rung": r.key,
                "cost": r.cost,
                "h2_norm": r.h2_norm,
                "performance_h2": r.performance_h2,
                "force_rms": float(np.sqrt(np.mean(f**2))) if f.size else 0.0,
                "converged": r.converged,
            }
            rec.update(r.rows)
            recs.append(rec)
        return pd.DataFrame(recs).set_index("rung")

    def front_dataframe(self):
        """The control-effort front, one row per effort weight."""
        from ._util import require_pandas

        return require_pandas().DataFrame(self.front)


def _num(v):
    return float("inf") if v is None else float(v)


def bounds(
    config,
    effort_weight: Optional[float] = None,
    front: Optional[Sequence[float]] = None,
    skyhook: Optional[bool] = None,
    callback: Optional[Callable[[dict], Optional[bool]]] = None,
) -> Bounds:
    """The active limits of a configuration (``suspension bounds CONFIG``): passive optimum,
    skyhook, structured static output feedback, full-order H2 output feedback and full-state
    H2 on one plant, each with ``J``, H2 norm, Table 3 rows and RMS actuator forces, the
    orderings checked, and the control-effort front over ``front`` (effort weights in 1/N;
    ``[]`` for none); a rung whose optimization did not converge emits one
    :class:`~structured_h2.NotConvergedWarning` (with the others of the call). ``effort_weight`` ``ρ`` must be positive (default: the config's
    ``[bounds] effort_weight``, else ``cost.weights.actuator_force``, else 1e-3). The GIL is
    released; Ctrl-C raises ``KeyboardInterrupt``."""
    fr = None if front is None else [float(x) for x in front]
    ew = None if effort_weight is None else float(effort_weight)
    doc = json.loads(_native.bounds_config(_load(config), ew, fr, skyhook, callback))
    rungs = {}
    for r in doc["rungs"]:
        ctrl = r.get("controller")
        rungs[r["key"]] = Rung(
            key=r["key"],
            label=r["label"],
            cost=_num(r["cost"]),
            h2_norm=_num(r["h2_norm"]),
            performance_h2=_num(r["performance_h2"]),
            force_rms={k: _num(v) for k, v in r["force_rms"].items()},
            rows={k: _num(v) for k, v in r["rows"].items()},
            converged=bool(r["converged"]),
            termination=r["termination"],
            gain=None if "gain" not in r else np.array(r["gain"], dtype=float),
            parameters={k: _num(v) for k, v in r.get("parameters", {}).items()},
            controller=None
            if ctrl is None
            else tuple(np.array(ctrl[k], dtype=float, ndmin=2) for k in ("a", "b", "c", "d")),
            synthesis_cost=r.get("synthesis_cost"),
        )
    bad = [f"{r.key} ({r.termination})" for r in rungs.values() if not r.converged]
    if bad:
        warn_not_converged(
            f"bounds: {len(bad)} of {len(rungs)} rungs did not converge: {', '.join(bad)}; "
            "their designs are the best points found"
        )
    return Bounds(
        speed=float(doc["speed"]),
        effort_weight=float(doc["effort_weight"]),
        rungs=rungs,
        orderings=doc["orderings"],
        gap_closed=_num(doc["gap_closed"]),
        front=doc["front"],
        document=doc,
    )
