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
