"""Structured H2 optimization of vehicle suspensions (Zuo & Nayfeh 2003) from Python.

The package wraps the Rust crates of this project; the numbers are the ones of the
``suspension`` command, at Rust speed. Layers, mirroring the crates:

- :mod:`structured_h2.lti` -- Lyapunov equations, H2 norm, Gramians, CARE/LQR, frequency
  response (``lti-core``); accepts python-control ``StateSpace`` objects (duck-typed).
- :mod:`structured_h2.h2` -- generalized plants, gain structures, cost and gradient, the
  library driver ``optimize`` (``structured-h2``).
- :mod:`structured_h2.vehicles` -- presets, vehicle descriptions, ``build_plant``, the CLI's
  ``Config`` and ``optimize``/``evaluate``/``sweep``/``freqresp``/``simulate``.
- :mod:`structured_h2.networks` -- isolation networks (bodies, mounts, inerters, series
  elements, tuned mass dampers, active mounts) from a network file: ``optimize``,
  ``evaluate``, the plant and the closed loop.
- :mod:`structured_h2.study` -- map a function over many configurations through any
  ``concurrent.futures`` executor or a ``dask.distributed.Client``.

Conventions: SI units; matrices are float64 numpy arrays (C or Fortran order); bad input
raises ``ValueError`` naming the argument or field; numerical failures raise
:class:`H2Error` (a ``RuntimeError``) with the Rust message; an optimization that ends
without converging returns its best point and emits :class:`NotConvergedWarning` (a
``UserWarning``; every result carries ``termination`` and ``converged``); long calls release the GIL;
Ctrl-C stops a running optimization and raises ``KeyboardInterrupt``.

Example (the paper's eq. 39)::

    >>> import structured_h2 as sh2
    >>> d = sh2.vehicles.optimize(sh2.vehicles.Config.paper())
    >>> {k: round(v) for k, v in d.parameters.items()}  # doctest: +SKIP
    {'kf': 17368, 'cf': 2380, 'kr': 19171, 'cr': 2428}
"""

from . import _native
from ._native import H2Error, __version__
from ._util import NotConvergedWarning
from . import lti, h2, vehicles, networks, study

__all__ = [
    "H2Error",
    "NotConvergedWarning",
    "lti",
    "h2",
    "vehicles",
    "networks",
    "study",
    "__version__",
]
