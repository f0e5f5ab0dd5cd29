"""Small helpers shared by the layers (pandas is optional)."""

from __future__ import annotations


def require_pandas():
    """Import pandas or raise ImportError explaining that it is optional."""
    try:
        import pandas  # noqa: F401
    except ImportError as e:  # pragma: no cover - exercised only without pandas
        raise ImportError(
            "to_dataframe() needs pandas, an optional dependency: pip install pandas"
        ) from e
    return pandas


class NotConvergedWarning(UserWarning):
    """An optimization ended without meeting its convergence test (termination
    ``StabilityBoundary``, ``MaxIterations``, ``LineSearchFailed``, ``Infeasible``, ...): the
    result is the best point found, not an optimum. Emitted once per call; silence it with
    ``warnings.simplefilter("ignore", NotConvergedWarning)`` or make it an error with
    ``warnings.simplefilter("error", NotConvergedWarning)``."""


def warn_not_converged(message: str, stacklevel: int = 3) -> None:
    """Emit :class:`NotConvergedWarning` (``stacklevel`` 3: the caller of the public function
    that calls this)."""
    import warnings

    warnings.warn(message, NotConvergedWarning, stacklevel=stacklevel)


def plain(obj, path: str = "", what: str = "value"):
    """``obj`` with numpy scalars and arrays replaced by Python numbers and lists (for
    ``json.dumps``), dicts and lists walked; a NaN or an infinity raises ``ValueError`` naming
    its dotted path (``what`` names the argument)."""
    import math

    if isinstance(obj, dict):
        return {k: plain(v, f"{path}.{k}" if path else str(k), what) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v, f"{path}[{i}]", what) for i, v in enumerate(obj)]
    mod = type(obj).__module__
    if (mod == "numpy" or mod.startswith("numpy.")) and hasattr(obj, "tolist"):
        return plain(obj.tolist(), path, what)
    if isinstance(obj, float) and not math.isfinite(obj):
        where = f"`{path}`" if path else "it"
        raise ValueError(f"{what}: {where} = {obj!r} is not a finite number")
    return obj
