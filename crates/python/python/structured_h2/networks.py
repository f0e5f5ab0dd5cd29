"""Isolation networks: bodies, mounts, springs, dampers, inerters, series elements, tuned mass
dampers and active mounts described in a TOML network file (the ``[network]`` format of the
user guide's chapter "Isolation systems"), evaluated and optimized by the same library as
``suspension optimize|evaluate NETWORK.toml``.

:func:`optimize` and :func:`evaluate` return :class:`NetworkDesign` objects; :func:`plant`
gives the generalized plant (an :class:`structured_h2.h2.Plant`, with ``D22 ≠ 0`` when the
network has inerters) and :func:`closed_loop` the closed loop from the excitations to the
outputs at a design, as ``(A, B, C, D)`` arrays for :mod:`structured_h2.lti` or
python-control. A network is given as a path (``str`` ending in ``.toml`` or a
``os.PathLike``) or as the TOML text itself. Units are SI.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional, Union

import numpy as np

from . import _native
from ._util import warn_not_converged

__all__ = ["NetworkDesign", "optimize", "evaluate", "plant", "closed_loop"]

Network = Union[str, "os.PathLike[str]"]


def _text(network: Network) -> tuple[str, str]:
    if isinstance(network, os.PathLike) or (
        isinstance(network, str) and "\n" not in network and network.endswith(".toml")
    ):
        path = os.fspath(network)
        with open(path, encoding="utf-8") as f:
            return f.read(), path
    if not isinstance(network, str):
        raise TypeError(f"network: expected a path or the TOML text, got {type(network).__name__}")
    return network, "<network>"


@dataclass
class NetworkDesign:
    """A network design: parameter values (SI) by name, every output's RMS, the H2 norm
    (``sqrt(Σ weight · RMS²)``), the gradient ``dJ/dp`` by name, and the optimizer's outcome
    (a dict, ``None`` for a design only evaluated)."""

    name: str
    values: dict
    units: dict
    h2_norm: float
    cost: float
    outputs: dict
    output_units: dict
    output_weights: dict
    stable: bool
    spectral_abscissa: float
    gradient: Optional[dict]
    converged: bool
    """Whether the optimization met its convergence test (``True`` for a design only
    evaluated)."""
    outcome: Optional[dict] = field(default=None, repr=False)
    json: str = field(default="", repr=False)
    """The document of ``suspension optimize|evaluate --json``, as JSON text."""
    termination: Optional[str] = None
    """Why the optimization stopped (:data:`structured_h2.h2.TERMINATIONS`; the outer loop's
    for a constrained run); ``None`` for a design only evaluated."""

    @classmethod
    def _from_native(cls, d: dict) -> "NetworkDesign":
        return cls(
            name=d["name"],
            values=dict(d["values"]),
            units=dict(zip(d["names"], d["units"])),
            h2_norm=d["h2_norm"],
            cost=d["cost"],
            outputs=dict(d["outputs"]),
            output_units=dict(d["output_units"]),
            output_weights=dict(d["output_weights"]),
            stable=d["stable"],
            spectral_abscissa=d["spectral_abscissa"],
            gradient=None if d["gradient"] is None else dict(d["gradient"]),
            converged=d["converged"],
            outcome=d["outcome"],
            json=d["json"],
            termination=d.get("termination"),
        )

    def document(self) -> dict:
        """The JSON document as a dict."""
        return json.loads(self.json)


def optimize(
    network: Network, callback: Optional[Callable[[dict], Optional[bool]]] = None
) -> NetworkDesign:
    """Optimize a network's design variables from their start values (with its
    ``[[constraints]]`` when it has any; the optimizer settings are its ``[optimizer]``).
    ``callback`` as in :func:`structured_h2.h2.optimize`. The GIL is released; Ctrl-C raises
    ``KeyboardInterrupt``. A run that stops without converging emits one
    :class:`~structured_h2.NotConvergedWarning`."""
    text, source = _text(network)
    d = NetworkDesign._from_native(_native.network_optimize(text, source, callback))
    if not d.converged:
        warn_not_converged(
            f"networks.optimize: design {d.name!r} did not converge: it stopped on "
            f"{d.termination}; its values are the best point found"
        )
    return d


def evaluate(
    network: Network, values: Optional[Mapping[str, float]] = None
) -> Union[NetworkDesign, list]:
    """Evaluate a design: with ``values`` (``{name: value}``, missing names keep the start)
    one :class:`NetworkDesign`; without, the network file's ``[[designs]]`` as a list (the
    start design alone, returned as one :class:`NetworkDesign`, when there are none)."""
    text, source = _text(network)
    ds = [
        NetworkDesign._from_native(d)
        for d in _native.network_evaluate(text, source, None if values is None else dict(values))
    ]
    return ds[0] if len(ds) == 1 else ds


def plant(network: Network) -> dict:
    """The network's generalized plant and names: ``plant`` (:class:`structured_h2.h2.Plant`),
    ``names``, ``units``, ``start`` (start values), ``theta0``, ``state_names``,
    ``disturbance_names``, ``output_names``, ``output_units``, ``output_weights``, ``Cp``,
    ``Dp`` (unweighted outputs ``z_p = Cp x + Dp u``)."""
    text, source = _text(network)
    return _native.network_plant(text, source)


def closed_loop(
    network: Network, values: Optional[Mapping[str, float]] = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of the closed loop at a design (``values`` by name, missing ones keep
    the start) from the excitations' unit white noises to the unweighted outputs (in the
    order of ``plant(network)["output_names"]``)."""
    text, source = _text(network)
    return _native.network_closed_loop(text, source, None if values is None else dict(values))
