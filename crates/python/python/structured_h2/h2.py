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
from ._util import NotConvergedWarning, plain, warn_not_converged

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
    "StateFeedbackH2",
    "H2Syn",
    "state_feedback_h2",
    "h2syn",
    "TERMINATIONS",
    "DRIVER_TERMINATIONS",
    "CONSTRAINED_TERMINATIONS",
    "CONVERGED_TERMINATIONS",
    "NotConvergedWarning",
]

#: The termination reasons of the Rust driver (``structured_h2::Termination``), as strings:
#: the ``termination`` of an :class:`OptimizeResult`.
DRIVER_TERMINATIONS = (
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

#: The outer loop's termination reasons of a constrained run (``[[constraints]]``;
#: ``structured_h2::ConstrainedTermination``): the ``termination`` of such a design.
CONSTRAINED_TERMINATIONS = (
    "Converged",
    "Infeasible",
    "MaxOuterIterations",
    "InnerNotConverged",
    "Interrupted",
    "MaxIterations",
    "MaxEvaluations",
    "TimeLimit",
    "NotStationary",
)

#: Every termination a design or an :class:`OptimizeResult` can report: the driver's and the
#: constrained outer loop's, each name once.
TERMINATIONS = DRIVER_TERMINATIONS + tuple(
    t for t in CONSTRAINED_TERMINATIONS if t not in DRIVER_TERMINATIONS
)

#: The terminations that are convergence (``converged`` is ``True``); every other one of
#: :data:`TERMINATIONS` returns the best point found and emits :class:`NotConvergedWarning`.
CONVERGED_TERMINATIONS = ("GradientTolerance", "PaperGradientTolerance", "Converged")


class MultiModel:
    """A weighted sum of H2 costs over several plants sharing one gain structure,
    ``J = sum_k w_k J_k`` (the CLI's ``[[road.points]]``).

    It pickles (its plants and weights), for process pools and Dask.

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
    each thread its own ``Evaluator``. It pickles as its plant (or plants and weights), its
    structure and ``release_gil``: unpickling builds a fresh evaluator from them (its Rust
    workspaces are not data), with the same numbers and ``evaluations`` counted from 0, so an
    ``Evaluator``, like the :class:`Plant`, :class:`LinearStructure`,
    :class:`FullStaticOutputFeedback` and :class:`MultiModel` it is built from, can be sent
    to a process pool or a Dask worker. Bad input (wrong length, dtype or shape of ``theta``
    or ``out``) raises ``ValueError`` naming the argument.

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
    return json.dumps(plain(settings, what="`settings`"))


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
    ``settings={"find_stabilizing_start": True}`` to search a stabilizing start). A run that
    stops without converging (``result.converged`` is ``False``) returns its best point and
    emits one :class:`~structured_h2.NotConvergedWarning` naming the termination.
    """
    d = _native.optimize(_problem(plant), structure, theta0, _settings_json(settings), callback)
    res = OptimizeResult(**d)
    if not res.converged:
        warn_not_converged(
            f"h2.optimize did not converge: it stopped on {res.termination} after "
            f"{res.iterations} iterations; the result is the best point found"
        )
    return res


@dataclass
class StateFeedbackH2:
    """The optimal full-state H2 design (:func:`state_feedback_h2`)."""

    gain: np.ndarray
    """``F = -R^-1 (B2' X + D12' C1)``; the control is ``u = F x`` (``control.lqr`` returns
    ``-F``)."""
    X: np.ndarray
    """The stabilizing solution of the control Riccati equation."""
    cost: float
    """``J = ||T_zw||_2^2 = trace(B1' X B1)``."""
    h2_norm: float
    """``sqrt(cost)``."""
    closed_loop_abscissa: float
    """Spectral abscissa of ``A + B2 F``."""
    residual: float
    """Relative residual of the Riccati equation."""


@dataclass
class H2Syn:
    """The optimal full-order H2 controller (:func:`h2syn`), ``u = K(s) y`` with
    ``K = (A, B, C, D)``."""

    A: np.ndarray
    """``A + B2 F - L C2 - L D22 F``."""
    B: np.ndarray
    """``L``."""
    C: np.ndarray
    """``F``."""
    D: np.ndarray
    """Zero (the controller is strictly proper)."""
    state_gain: np.ndarray
    """``F = -R^-1 (B2' X + D12' C1)``."""
    filter_gain: np.ndarray
    """``L = (Y C2' + B1 D21') (D21 D21')^-1``."""
    X: np.ndarray
    """Control Riccati solution."""
    Y: np.ndarray
    """Filter Riccati solution (the estimation-error covariance)."""
    cost: float
    """``J = ||T_zw||_2^2 = trace(B1' X B1) + trace(R F Y F')``."""
    h2_norm: float
    """``sqrt(cost)``."""
    closed_loop_abscissa: float
    """Spectral abscissa of the closed loop (``2 n`` states)."""
    residuals: tuple
    """Relative residuals of the (control, filter) Riccati equations."""

    @property
    def controller(self) -> tuple:
        """``(A, B, C, D)``, e.g. for ``control.ss(*res.controller)``."""
        return (self.A, self.B, self.C, self.D)


def state_feedback_h2(plant: Plant) -> StateFeedbackH2:
    """The optimal full-state H2 (LQR) gain of ``plant`` (``Q = C1'C1``, ``R = D12'D12``,
    ``N = C1'D12``; ``C2``, ``D21``, ``D22`` are not used): the lower bound of every static
    or dynamic controller's ``J``.

    Raises :class:`structured_h2.H2Error` naming the failed condition (``D11 = 0``,
    ``D12 full column rank``, ``(A, B2) stabilizable``, no unobservable imaginary-axis mode).

    >>> plant = Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...               D12=[[0.0], [1.0]], C2=[[1.0]])
    >>> res = state_feedback_h2(plant)
    >>> round(float(res.gain[0, 0]), 12), round(res.cost, 12)   # -(1 + sqrt 2), 1 + sqrt 2
    (-2.414213562373, 2.414213562373)
    """
    return StateFeedbackH2(**_native.state_feedback_h2(plant))


def h2syn(plant: Plant) -> H2Syn:
    """The optimal full-order H2 output-feedback controller of ``plant`` (python-control's
    and MATLAB's ``h2syn``, with the positive-feedback sign ``u = K(s) y``). Needs
    measurement noise (``D21`` of full row rank; :meth:`Plant.with_measurement_noise` adds
    it) and, besides the conditions of :func:`state_feedback_h2`, ``(C2, A)`` detectable.

    >>> plant = Plant(A=[[1.0]], B1=[[1.0]], B2=[[1.0]], C1=[[1.0], [0.0]],
    ...               D12=[[0.0], [1.0]], C2=[[1.0]]).with_measurement_noise([1.0])
    >>> res = h2syn(plant)
    >>> s = 1 + np.sqrt(2)
    >>> bool(abs(res.cost - (s + s**3)) < 1e-10)
    True
    """
    d = _native.h2syn(plant)
    d["residuals"] = tuple(d["residuals"])
    return H2Syn(**d)
