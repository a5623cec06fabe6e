"""Table 1 of Staufenbiel (1978): the X-113 derivatives, as data.

The seed's OCR garbles some row labels; this is the clean reading. Columns are
the height of the mean quarter-chord point in chords, ``h/c``. Derivatives with
respect to height (``*_h``) are per unit ``h/c``. Angles are in radians.
"""

from __future__ import annotations

import math
from types import MappingProxyType

#: Column heights h/c of Table 1 (``math.inf`` is "out of ground effect").
HEIGHTS: tuple[float, ...] = (math.inf, 1.0, 0.4, 0.168, 0.084)

_ROWS = {
    "CL0": (0.9, 0.9, 0.9, 0.9, 0.9),
    "CD0": (0.12, 0.10, 0.08, 0.06, 0.04),
    "CLa": (3.0, 3.2, 3.6, 5.6, 7.9),
    "CLh": (0.0, -0.035, -0.35, -1.1, -2.9),
    "CDa": (0.86, 0.82, 0.70, 0.82, 0.72),
    "CDh": (0.0, 0.001, 0.002, 0.005, 0.008),
    "Cma": (-0.68, -0.70, -0.73, -0.85, -1.12),
    "Cmh": (0.0, 0.003, 0.055, 0.100, 0.210),
    "Cmad": (-1.33, -1.29, -1.20, -1.11, -0.98),
    "Cmq": (-4.44, -4.44, -4.44, -4.44, -4.44),
}

#: Table 1, row name -> values at :data:`HEIGHTS`. Read-only.
TABLE1: MappingProxyType[str, tuple[float, ...]] = MappingProxyType(_ROWS)

#: Names of the rows that are derivatives with respect to h/c.
HEIGHT_DERIVATIVE_ROWS: tuple[str, ...] = ("CLh", "CDh", "Cmh")


def column(h_over_c: float) -> dict[str, float]:
    """Return the Table 1 column at one of the tabulated heights exactly."""
    for i, h in enumerate(HEIGHTS):
        if h == h_over_c:
            return {k: v[i] for k, v in _ROWS.items()}
    raise ValueError(f"h_over_c={h_over_c!r} is not a Table 1 column; allowed: {HEIGHTS}")
