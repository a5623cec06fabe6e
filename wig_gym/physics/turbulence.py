"""Dryden turbulence as the envs apply it: the filter design at the env step, its named
coefficients, and the one per-step filter update (generic over the Backend).

The design (MIL-F-8785C low-altitude scales, exact Van Loan discretisation, span
averaging) is :class:`~wig_gym.physics.disturbances.DrydenDiscrete`; here it is built
for a vehicle at its reference speed and the env step, with the span of
:data:`SPAN_OVER_C` chords. The filter state ``s = (s0, s1, s2, s3)`` is the Dryden
``w`` filter (s0, s1), the span filter (s2 = ``w``, span-averaged) and the ``u`` filter
(s3); per step ``s <- Phi s + F e`` with ``e`` four standard normals, ``w = s2`` and
``u = cu3 s3`` (m/s). At reset ``s = chol(P) e`` (stationary). Only the structurally
non-zero terms are written out (:func:`turbulence_coefficients` checks the structure).
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields
from functools import lru_cache
from typing import Any

from .backend import Backend
from .disturbances import LEVELS, DrydenDiscrete
from .dynamics import DEFAULT_DT_SECONDS
from .params import VehicleParams

#: Wing span over chord, for the span averaging of the vertical turbulence: the X-113's
#: span of 5.89 m over the 1.864 m chord.
SPAN_OVER_C = 3.16
#: Standard normals per step (and at reset) with turbulence on.
N_NOISE = 4


@dataclass(frozen=True)
class TurbulenceCoefficients:
    """The Dryden filter at the env step, by name (all zero for ``"none"``).

    ``Phi`` (lower block-triangular ``w`` block: ``p02 = p12 = 0``), ``F = chol(Q_d)``
    (lower triangular), ``u = cu3 s3`` (m/s; ``w = s2``), and the Cholesky factor ``cp``
    of the stationary covariance (for the draw at reset).
    """

    p00: float = 0.0
    p01: float = 0.0
    p10: float = 0.0
    p11: float = 0.0
    p20: float = 0.0
    p21: float = 0.0
    p22: float = 0.0
    p33: float = 0.0
    f00: float = 0.0
    f10: float = 0.0
    f11: float = 0.0
    f20: float = 0.0
    f21: float = 0.0
    f22: float = 0.0
    f33: float = 0.0
    cu3: float = 0.0
    cp00: float = 0.0
    cp10: float = 0.0
    cp11: float = 0.0
    cp20: float = 0.0
    cp21: float = 0.0
    cp22: float = 0.0
    cp33: float = 0.0

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def values(self) -> tuple[float, ...]:
        return astuple(self)


def span_m(params: VehicleParams) -> float:
    """Span (m) of the span-averaging filter: ``SPAN_OVER_C * chord``."""
    return SPAN_OVER_C * params.chord


@lru_cache(maxsize=64)
def turbulence_filter(params: VehicleParams, level: str,
                      dt_s: float = DEFAULT_DT_SECONDS) -> DrydenDiscrete:
    """The envs' Dryden filter of ``level`` (not ``"none"``): at the env step, reference
    speed, 10 ft scales, with ``u`` and span averaging at :func:`span_m`."""
    return DrydenDiscrete.build(level, speed_mps=params.v_ref * params.v_n, dt_s=dt_s,
                                height_m=0.0, longitudinal=True, span_m=span_m(params))


@lru_cache(maxsize=64)
def turbulence_coefficients(params: VehicleParams, level: str,
                            dt_s: float = DEFAULT_DT_SECONDS) -> TurbulenceCoefficients:
    """The Dryden filter of ``level`` at the env step, by name (zeros for ``"none"``)."""
    if level not in LEVELS:
        raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
    if level == "none":
        return TurbulenceCoefficients()
    d = turbulence_filter(params, level, dt_s)
    phi, f, p, cw, cu = d.phi, d.chol_qd, d.chol_p, d.c_w, d.c_u
    zeros = [phi[0, 2], phi[1, 2], f[0, 1], f[0, 2], f[1, 2], p[0, 1], p[0, 2], p[1, 2],
             cw[0], cw[1], cw[3], cu[0], cu[1], cu[2]]
    for i in range(3):  # w block and u block do not couple
        zeros += [phi[i, 3], phi[3, i], f[i, 3], f[3, i], p[i, 3], p[3, i]]
    if (d.k != N_NOISE or cw[2] != 1.0
            or any(z != 0.0 for z in zeros)):  # pragma: no cover - module contract
        raise RuntimeError("unexpected Dryden filter structure: expected a lower "
                           "block-triangular w block (3 states, w = s2) and a separate u state")
    vals = (phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], phi[2, 0], phi[2, 1], phi[2, 2],
            phi[3, 3], f[0, 0], f[1, 0], f[1, 1], f[2, 0], f[2, 1], f[2, 2], f[3, 3], cu[3],
            p[0, 0], p[1, 0], p[1, 1], p[2, 0], p[2, 1], p[2, 2], p[3, 3])
    out = TurbulenceCoefficients(*(float(x) for x in vals))
    if not all(math.isfinite(x) for x in out.values()):  # pragma: no cover
        raise ValueError(f"the Dryden filter of {level!r} is not finite for these params")
    return out


def dryden_init(B: Backend, c: Any, e0: Any, e1: Any, e2: Any, e3: Any
                ) -> tuple[Any, Any, Any, Any, Any, Any]:
    """``(s0, s1, s2, s3, w, u)``: the stationary draw at reset from four normals."""
    s0 = c.cp00 * e0
    s1 = c.cp10 * e0 + c.cp11 * e1
    s2 = c.cp20 * e0 + c.cp21 * e1 + c.cp22 * e2
    s3 = c.cp33 * e3
    return s0, s1, s2, s3, s2, c.cu3 * s3


def dryden_step(B: Backend, c: Any, s0: Any, s1: Any, s2: Any, s3: Any, e0: Any, e1: Any,
                e2: Any, e3: Any) -> tuple[Any, Any, Any, Any, Any, Any]:
    """The Dryden update ``s <- Phi s + F e``: ``(s0, s1, s2, s3, w, u)`` of the new state."""
    n0 = c.p00 * s0 + c.p01 * s1 + c.f00 * e0
    n1 = c.p10 * s0 + c.p11 * s1 + c.f10 * e0 + c.f11 * e1
    n2 = c.p20 * s0 + c.p21 * s1 + c.p22 * s2 + c.f20 * e0 + c.f21 * e1 + c.f22 * e2
    n3 = c.p33 * s3 + c.f33 * e3
    return n0, n1, n2, n3, n2, c.cu3 * n3
