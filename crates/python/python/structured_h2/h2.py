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
    "Evaluator",
    "Report",
    "Stability",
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
    "StabilityBoundary",
    "NotStationary",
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


@dataclass
class Stability:
    """The stability of the closed loop at one ``theta`` (:meth:`Evaluator.stability`)."""

    abscissa: float
    """Spectral abscissa ``max Re eig(Ac)``, 1/s (``inf`` when ``Ac`` overflowed)."""
    margin: float
    """The workspace's numerical margin: the loop is stable when ``abscissa < -margin``."""
    stable: bool
    """``abscissa < -margin``."""


class Evaluator(_native.Evaluator):
    """A persistent evaluator of ``J(theta)`` and ``dJ/dtheta`` for one plant (or a
    :class:`MultiModel`) and one gain structure: built once, then called as often as wanted.

    :func:`cost_and_gradient` and :func:`evaluate` build a new Rust evaluator (state balancing,
    Schur and Lyapunov workspaces) at every call; this object keeps one, so a call costs the
    Rust evaluation plus about a microsecond of binding (docs/performance.md). The numbers are
    identical, bit for bit, to the one-shot functions'.

    - ``cost(theta)`` -> ``J`` (``inf`` when ``F(theta)`` does not stabilize the loop);
    - ``cost_and_gradient(theta, out=None)`` -> ``(J, dJ/dtheta)``; with ``out`` (a writeable
      float64 array of shape ``(n_params,)``) the gradient is written into it and ``out`` is
      returned, so a loop allocates no array;
    - ``report(theta)`` -> :class:`Report` (a list of them, one per plant, for a multi-model);
    - ``stability(theta)`` -> :class:`Stability`;
    - ``n_params``, ``n_models``, ``evaluations`` (closed-loop factorizations so far; a call
      at the ``theta`` of the preceding finite cost reuses its factorization), ``plant``,
      ``structure``, ``release_gil``.

    Calls release the GIL during the Rust computation (``release_gil=False`` keeps it: other
    Python threads then wait). One object may be used from several threads at once: the calls
    are serialized by a lock (each sees a consistent evaluator); for parallel evaluations give
    each thread its own ``Evaluator``. It does not pickle (its Rust workspaces are not data):
    send the plant and structure to a process or Dask worker and build it there. Bad input (wrong length, dtype or shape of ``theta`` or
    ``out``) raises ``ValueError`` naming the argument.

    >>> import numpy as np
    >>> plant = Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...               D12=[[0.0], [1.0]], C2=[[1.0]])
    >>> s = LinearStructure(1, 1)
    >>> s.add("k", [(0, 0, -1.0)], transform="square")
    0
    >>> ev = Evaluator(plant, s)
    >>> round(ev.cost([np.sqrt(2.0)]), 12)      # J(k) = (1 + k^2) / (2 (k - 1)) at k = 2
    2.5
    >>> g = np.empty(1)
    >>> j, g2 = ev.cost_and_gradient([np.sqrt(2.0)], out=g)
    >>> g2 is g, j == ev.cost([np.sqrt(2.0)])
    (True, True)
    >>> ev.cost([0.5]), ev.stability([0.5]).stable  # k = 0.25 < 1: unstable
    (inf, False)
    """

    __slots__ = ()

    def __new__(cls, plant: Union[Plant, "MultiModel"], structure, *, release_gil: bool = True):
        return super().__new__(cls, _problem(plant), structure, release_gil=release_gil)

    def report(self, theta) -> Union[Report, list]:
        """Closed-loop :class:`Report` at ``theta`` (one per plant for a multi-model)."""
        r = super().report(theta)
        if isinstance(r, list):
            return [Report(**d) for d in r]
        return Report(**r)

    def stability(self, theta) -> Stability:
        """:class:`Stability` of the closed loop at ``theta`` (for a multi-model: the least
        stable plant with a positive weight)."""
        return Stability(**super().stability(theta))


def evaluate(plant: Plant, structure, theta) -> Report:
    """Closed-loop report at ``theta``: cost, H2 norm, RMS of each ``z``, stability.

    Builds a Rust evaluator for this call; for many calls on one plant use :class:`Evaluator`."""
    return Report(**_native.evaluate(plant, structure, theta))


def cost_and_gradient(plant, structure, theta):
    """``(J, dJ/dtheta)`` (eqs. 22-31). ``plant`` may be a :class:`MultiModel`.

    ``J = inf`` (and a zero gradient) when ``F(theta)`` does not stabilize the plant.
    Builds a Rust evaluator for this call; for many calls on one plant use :class:`Evaluator`.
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
