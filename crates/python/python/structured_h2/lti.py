"""Linear time-invariant systems: the ``lti-core`` crate.

Every function takes float64 arrays (C or Fortran order; lists are converted) and returns new
C-ordered arrays. Where a function takes a system, it accepts either the matrices or any object
with ``.A .B .C .D`` attributes (a python-control ``StateSpace``; no dependency on it).
Every function is for continuous-time systems: a system object with a sampling time (``dt``
neither ``0`` nor ``None``, as python-control's and scipy's discrete-time systems) raises
``ValueError`` naming what to use instead, rather than being taken as continuous.

Example::

    >>> import numpy as np
    >>> from structured_h2 import lti
    >>> A = np.array([[-1.0]]); B = np.array([[1.0]]); C = np.array([[1.0]])
    >>> round(lti.h2_norm(A, B, C) ** 2, 12)   # 1/(s+1): ||H||_2^2 = 1/2
    0.5
    >>> lti.lyap(A, np.array([[2.0]]))          # -X - X + 2 = 0
    array([[1.]])
"""

from __future__ import annotations

import numpy as np

from . import _native

__all__ = [
    "lyap",
    "lyap_adjoint",
    "h2_norm",
    "controllability_gramian",
    "observability_gramian",
    "care",
    "lqr",
    "freqresp",
]


#: What to use instead, by function, for a discrete-time system.
_DISCRETE_ALTERNATIVE = {
    "h2_norm": "control.norm(sys, 2)",
    "controllability_gramian": "control.gram(sys, 'c') or "
    "scipy.linalg.solve_discrete_lyapunov(A, B @ B.T)",
    "observability_gramian": "control.gram(sys, 'o') or "
    "scipy.linalg.solve_discrete_lyapunov(A.T, C.T @ C)",
    "freqresp": "control.frequency_response(sys, omega) or sys(np.exp(1j * omega * sys.dt))",
}


def _check_continuous(sys, function: str) -> None:
    """``ValueError`` for a discrete-time system object: one with a ``dt`` that is neither
    ``0`` nor ``None`` (python-control's and scipy's convention; ``dt=True`` is discrete with
    an unspecified sampling period). These functions solve the continuous-time equations
    only, so a discrete-time system would get a wrong number."""
    dt = getattr(sys, "dt", None)
    if dt is None or (dt is not True and dt == 0):
        return
    raise ValueError(
        f"lti.{function}: discrete-time systems (dt = {dt!r}) are not supported: it solves the "
        f"continuous-time equations, which would give a wrong number. Use "
        f"{_DISCRETE_ALTERNATIVE[function]} for a discrete-time system, or pass a "
        f"continuous-time one (dt = 0)."
    )


def _abcd(sys, B=None, C=None, D=None, *, function: str):
    """(A, B, C, D) from a continuous-time system object or from matrices; ``ValueError``
    for a discrete-time system object (:func:`_check_continuous`)."""
    if B is None and C is None and hasattr(sys, "A") and hasattr(sys, "B"):
        _check_continuous(sys, function)
        d = getattr(sys, "D", None)
        return np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float), np.asarray(
            sys.C, dtype=float
        ), (None if d is None else np.asarray(d, dtype=float))
    if B is None or C is None:
        raise ValueError("give a system with .A .B .C .D, or the matrices A, B, C (and D)")
    return sys, B, C, D


def lyap(A, Q):
    """Solve ``A X + X A^T + Q = 0`` (Bartels-Stewart on one real Schur factorization).

    Same convention as ``scipy.linalg.solve_continuous_lyapunov(A, -Q)``.
    Raises ``ValueError`` for non-square or mismatched ``A``/``Q`` and non-finite entries,
    :class:`structured_h2.H2Error` when the equation is singular (eigenvalues of ``A`` summing
    to zero).

    >>> import numpy as np
    >>> lyap(np.array([[-2.0, 0.0], [0.0, -1.0]]), np.eye(2))
    array([[0.25, 0.  ],
           [0.  , 0.5 ]])
    """
    return _native.lyap(A, Q)


def lyap_adjoint(A, Q):
    """Solve ``A^T X + X A + Q = 0`` (the observability form)."""
    return _native.lyap_adjoint(A, Q)


def h2_norm(sys, B=None, C=None, D=None) -> float:
    """H2 norm of a system ``(A, B, C, D)`` or a ``StateSpace`` object.

    ``inf`` when ``A`` is not stable or ``D != 0`` (as python-control's ``norm(sys, 2)``).
    Continuous time only: a discrete-time system object (``sys.dt`` neither 0 nor None)
    raises ``ValueError`` (use ``control.norm(sys, 2)`` for it).

    >>> import numpy as np
    >>> round(h2_norm(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]])), 6)
    0.707107
    """
    A, B, C, D = _abcd(sys, B, C, D, function="h2_norm")
    if D is not None and not np.any(D):
        D = None
    return _native.h2_norm(A, B, C, D)


def controllability_gramian(sys, B=None):
    """``P`` with ``A P + P A^T + B B^T = 0`` (``A`` stable). Continuous time only: a
    discrete-time system object raises ``ValueError`` (use ``control.gram(sys, 'c')``)."""
    if B is None:
        A, B, _, _ = _abcd(sys, function="controllability_gramian")
    else:
        A = sys
    return _native.controllability_gramian(A, B)


def observability_gramian(sys, C=None):
    """``K`` with ``A^T K + K A + C^T C = 0`` (``A`` stable). Continuous time only: a
    discrete-time system object raises ``ValueError`` (use ``control.gram(sys, 'o')``)."""
    if C is None:
        A, _, C, _ = _abcd(sys, function="observability_gramian")
    else:
        A = sys
    return _native.observability_gramian(A, C)


def care(A, B, Q, R, N=None) -> dict:
    """Stabilizing solution of ``A^T P + P A - (P B + N) R^-1 (B^T P + N^T) + Q = 0``.

    Returns a dict: ``P``, ``K = R^-1 (B^T P + N^T)``, ``closed_loop_abscissa``,
    ``residual``, ``sign_iterations``, ``newton_steps``. Same ``P`` as
    ``scipy.linalg.solve_continuous_are(A, B, Q, R, s=N)``.
    """
    return _native.care(A, B, Q, R, N)


def lqr(A, B, Q, R):
    """LQR gain ``(K, P)``: ``u = -K x`` minimizes ``int x^T Q x + u^T R u dt``.

    Same ``K`` as python-control's ``control.lqr(A, B, Q, R)[0]``.
    """
    return _native.lqr(A, B, Q, R)


def freqresp(sys, omega, B=None, C=None, D=None):
    """Frequency response ``H(j w)`` at ``omega`` (rad/s) of ``sys`` (object or ``A`` with
    ``B``, ``C``, ``D``): a complex array of shape ``(len(omega), n_outputs, n_inputs)``.
    Continuous time only: a discrete-time system object raises ``ValueError`` (use
    ``control.frequency_response(sys, omega)``)."""
    A, B, C, D = _abcd(sys, B, C, D, function="freqresp")
    return _native.freqresp(A, B, C, D, np.asarray(omega, dtype=float))
