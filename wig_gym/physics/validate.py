"""The one family of argument checks: each raises ``ValueError`` naming the argument and
its allowed range (or choices), and returns the converted value."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["check_choice", "check_int", "check_number", "check_range_pair"]


def check_number(name: str, value: object, lo: float, hi: float) -> float:
    """``float(value)`` if it is a finite real number in ``[lo, hi]``, else ``ValueError``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    v = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ValueError(f"{name} must be a finite number in [{lo:g}, {hi:g}], got {value!r}")
    return v


def check_int(name: str, value: object, lo: int, hi: int) -> int:
    """``int(value)`` if it is an integer (not a bool) in ``[lo, hi]``, else ``ValueError``."""
    if (isinstance(value, bool) or not isinstance(value, (int, np.integer))
            or not lo <= value <= hi):
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def check_range_pair(name: str, value: object, lo: float, hi: float) -> tuple[float, float]:
    """A ``(low, high)`` pair with ``lo <= low <= high <= hi``, else ``ValueError``."""
    try:
        a, b = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high) within [{lo:g}, {hi:g}], "
                         f"got {value!r}") from None
    a = check_number(f"{name}[0]", a, lo, hi)
    b = check_number(f"{name}[1]", b, lo, hi)
    if a > b:
        raise ValueError(f"{name} must be a pair (low, high) with low <= high within "
                         f"[{lo:g}, {hi:g}], got {value!r}")
    return a, b


def check_choice(name: str, value: object, allowed: Sequence[str]) -> str:
    """``value`` if it is one of ``allowed`` (strings), else ``ValueError``."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)}, got {value!r}")
    return value
