"""Structured static output feedback H2 design: the ``structured-h2`` crate.

A generalized plant (eq. 14 of the paper) with a static gain ``u = F(theta) y`` gives the
closed-loop H2 cost ``J = ||H_zw||_2^2``; :func:`cost_and_gradient` is eqs. 22-31 and
:func:`optimize` the library driver (start check, zero-start lift, stall restarts around
BFGS), the same one the ``suspension`` command runs.

Example (a one-state plant, gain ``u = -k y`` with ``k = theta^2``)::

    >>> import numpy as np
    >>> from structured_h2 import h2
    >>> plant = h2.Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...                  D12=[[0.0], [1.0]], C2=[[1.0]])
    >>> s = h2.LinearStructure(1, 1)
    >>> s.add("k", [(0, 0, -1.0)], transform="square")
    0
    >>> res = h2.optimize(plant, s, theta0=[2.0])
    >>> res.converged, round(float(res.values[0]), 6)   # k* = 1 + sqrt(2)
    (True, 2.414214)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import FullStaticOutputFeedback, LinearStructure, Plant

__all__ = [
    "Plant",
    "LinearStructure",
    "FullStaticOutputFeedback",
    "MultiModel",
    "Report",
    "OptimizeResult",
    "evaluate",
    "cost_and_gradient",
    "optimize",
    "TERMINATIONS",
]

#: The termination reasons of the Rust driver (``structured_h2::Termination``), as strings.
TERMINATIONS = (
    "GradientTolerance",
    "PaperGradientTolerance",
    "RelativeDecrease",
    "StepTolerance",
    "MaxIterations",
    "MaxEvaluations",
    "TimeLimit",
    "LineSearchFailed",
    "Interrupted",
)


class MultiModel:
    """A weighted sum of H2 costs over several plants sharing one gain structure,
    ``J = sum_k w_k J_k`` (the CLI's ``[[road.points]]``).

    >>> # mm = MultiModel([(plant_10ms, 1.0), (plant_30ms, 2.0)]); optimize(mm, s, theta0)
    """

    def __init__(self, models: Sequence[tuple]):
        self.models = [(p, float(w)) for p, w in models]
        for i, (p, _) in enumerate(self.models):
            if not isinstance(p, Plant):
                raise ValueError(f"`models[{i}]`: the first item must be a Plant")

    def __len__(self):
        return len(self.models)

    def __repr__(self):
        return f"MultiModel({len(self.models)} plants, weights={[w for _, w in self.models]})"


def _problem(plant):
    if isinstance(plant, MultiModel):
        return list(plant.models)
    if isinstance(plant, (list, tuple)):
        return [(p, float(w)) for p, w in plant]
    return plant


@dataclass
class Report:
    """The closed loop at one ``theta`` (:func:`evaluate`)."""

    cost: float
    """``J = ||H_zw||_2^2``; ``inf`` when the loop is unstable."""
    h2_norm: float
    """``sqrt(J)``."""
    output_rms: np.ndarray
    """RMS of each cost output ``z_i`` under unit white noise."""
    abscissa: float
    """Spectral abscissa of the closed-loop matrix."""
    stable: bool
    """Stable by the workspace's one numerical rule."""
    gain: np.ndarray
    """``F(theta)``."""
    values: np.ndarray
    """Physical parameter values ``g_i(theta_i)``."""


@dataclass
class OptimizeResult:
    """The outcome of :func:`optimize` (``structured_h2::Outcome``)."""

    theta: np.ndarray
    """Best parameters found."""
    values: np.ndarray
    """Their physical values (e.g. stiffness ``k = theta^2``)."""
    gain: np.ndarray
    """``F(theta)``."""
    cost: float
    """``J`` at ``theta``."""
    gradient: np.ndarray
    """``dJ/dtheta`` at ``theta``."""
    scales: np.ndarray
    iterations: int
    evaluations: int
    gradient_evaluations: int
    skipped_updates: int
    termination: str
    """One of :data:`TERMINATIONS`."""
    converged: bool
    """Whether the termination is a convergence criterion."""
    restarts: int
    history: list = field(repr=False)
    """One dict per accepted iterate: ``iteration``, ``cost``, ``gradient_inf``, ..."""
    inverse_hessian: np.ndarray = field(repr=False)

    @property
    def h2_norm(self) -> float:
        """``sqrt(cost)``."""
        return float(np.sqrt(self.cost))

    def to_dataframe(self):
        """The iteration history as a pandas DataFrame (pandas is optional)."""
        from ._util import require_pandas

        return require_pandas().DataFrame(self.history)


def evaluate(plant: Plant, structure, theta) -> Report:
    """Closed-loop report at ``theta``: cost, H2 norm, RMS of each ``z``, stability."""
    return Report(**_native.evaluate(plant, structure, theta))


def cost_and_gradient(plant, structure, theta):
    """``(J, dJ/dtheta)`` (eqs. 22-31). ``plant`` may be a :class:`MultiModel`.

    ``J = inf`` (and a zero gradient) when ``F(theta)`` does not stabilize the plant.
    """
    return _native.cost_and_gradient(_problem(plant), structure, theta)


def _settings_json(settings):
    if settings is None:
        return None
    if not isinstance(settings, dict):
        raise ValueError("`settings` must be a dict of the CLI's [optimizer] keys")
    return json.dumps(settings)


def optimize(
    plant: Union[Plant, MultiModel],
    structure,
    theta0,
    settings: Optional[dict] = None,
    callback: Optional[Callable[[dict], Optional[bool]]] = None,
) -> OptimizeResult:
    """Minimize ``J`` from ``theta0`` with the library driver (``structured_h2::optimize``).

    ``settings`` is a dict with the keys of the CLI's ``[optimizer]`` table (``stop =
    "tight" | "paper"``, ``gradient_tolerance``, ``max_iterations``, ``time_limit`` (s),
    ``find_stabilizing_start``, ``max_restarts``, ...); unknown keys raise ``ValueError``.
    ``callback(info)`` is called after every accepted iteration with a dict (``iteration``,
    ``cost``, ``gradient_inf``, ``step_length``, ``evaluations``, ``elapsed``); returning
    ``True`` stops the run at the best point (termination ``"Interrupted"``), raising an
    exception stops it and re-raises. The GIL is released during the run; Ctrl-C (checked
    once per iteration) stops it and raises ``KeyboardInterrupt``.

    Raises :class:`structured_h2.H2Error` when ``theta0`` does not stabilize the loop (set
    ``settings={"find_stabilizing_start": True}`` to search a stabilizing start).
    """
    d = _native.optimize(_problem(plant), structure, theta0, _settings_json(settings), callback)
    return OptimizeResult(**d)
