"""The one Backend: the few non-arithmetic operations the generic physics may use.

Every formula of the step (spline lookup, thrust law, right-hand side, RK4, Dryden filter,
discrete gusts, tail delay, gust input, clearance, the tasks' rewards) is written once, as
Python code generic over a :class:`Backend`: ``+ - * /``, comparisons, ``& | ^`` on
booleans, and the operations below. Three backends run that one writing:

* :data:`FLOAT` - Python floats with :mod:`math` (one env; the reference);
* :data:`NUMPY` - NumPy arrays over envs (the vector env without a compiler);
* :class:`wig_gym.physics.trace.Tracer` - records the operations in order, from which
  ``tools/gen_kernel.py`` generates the compiled kernel (C) and the straight-line Python
  step; so the compiled forms are the same arithmetic, operation for operation.

Their results do not depend on the backend: IEEE ``+ - * /`` and ``sqrt`` are correctly
rounded, ``min``/``max``/``where`` select (the generated C spells them as Python's
``min``/``max`` do), and libm's ``sin``/``cos`` agree with NumPy's here
(``tests/test_dynamics.py`` guards that). No ``exp``/``log``/``pow``, whose last bits
differ between libraries.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


def _where_float(cond: Any, a: Any, b: Any) -> Any:
    return a if cond else b


_INT_LIMIT = 4503599627370496.0  # 2**52: below it a float's int() is exact


def _index_float(u: float, last: int) -> int:
    # Truncation toward zero, clamped to the last interval; anything outside [0, 2^52)
    # (NaN) takes interval 0, so that the NaN reaches the result, as in the kernel.
    i = int(u) if 0.0 <= u < _INT_LIMIT else 0
    return int(last) if i > last else i


def _index_array(u: np.ndarray, last: int) -> np.ndarray:
    i = np.where((u >= 0.0) & (u < _INT_LIMIT), u, 0.0).astype(np.intp)
    np.minimum(i, np.asarray(last).astype(np.intp), out=i)
    return i


def _rows_float(table: Any, i: int) -> Any:
    return table.rows[i]


def _rows_array(table: Any, i: np.ndarray) -> Any:
    return table.rows_t.take(i, axis=1)


def _floordiv_array(a: Any, b: Any) -> Any:
    return np.floor_divide(a, b)


def _cond_float(pred: Any, then: Callable[[], Any], other: Callable[[], Any]) -> Any:
    return then() if pred else other()


def _cond_array(pred: Any, then: Callable[[], Any], other: Callable[[], Any]) -> Any:
    a, b = then(), other()
    if isinstance(a, tuple):
        return tuple(np.where(pred, x, y) for x, y in zip(a, b, strict=True))
    return np.where(pred, a, b)


@dataclass(frozen=True)
class Backend:
    """The operations generic code may call besides arithmetic and comparisons."""

    name: str
    sin: Callable[[Any], Any]
    cos: Callable[[Any], Any]
    sqrt: Callable[[Any], Any]
    minimum: Callable[[Any, Any], Any]
    maximum: Callable[[Any, Any], Any]
    abs: Callable[[Any], Any]
    where: Callable[[Any, Any, Any], Any]
    logical_not: Callable[[Any], Any]
    isfinite: Callable[[Any], Any]
    #: ``floordiv(a, b)``: ``floor(a / b)`` of floats holding integers (Python's ``//``).
    floordiv: Callable[[Any, Any], Any]
    #: ``index(u, last)``: ``min(int(u), last)`` for ``u >= 0`` (the spline interval).
    index: Callable[[Any, int], Any]
    #: ``rows(table, i)``: the coefficients of interval ``i`` of a
    #: :class:`~wig_gym.physics.aero.AeroTables`, indexable by ``4 k + j``.
    rows: Callable[[Any, Any], Any]
    #: Whether values are Python scalars (one env).
    scalar: bool
    #: ``cond(pred, then, other)``: ``then()`` where ``pred`` else ``other()`` (each a
    #: function of no arguments returning a value or a tuple of values, and free of side
    #: effects). One env and the generated code evaluate only the branch taken; arrays
    #: evaluate both and select. For work that a case makes exactly zero (the stall
    #: below the stall, a discrete gust that is not there), so skipping it changes no bit.
    cond: Callable[[Any, Callable[[], Any], Callable[[], Any]], Any] = _cond_float


#: Python floats (one env).
FLOAT = Backend("float", math.sin, math.cos, math.sqrt, min, max, abs, _where_float,
                lambda x: not x, math.isfinite, lambda a, b: a // b, _index_float,
                _rows_float, True)
#: NumPy arrays over envs.
NUMPY = Backend("numpy", np.sin, np.cos, np.sqrt, np.minimum, np.maximum, np.abs, np.where,
                np.logical_not, np.isfinite, _floordiv_array, _index_array, _rows_array,
                False, _cond_array)
