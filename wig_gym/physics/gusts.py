"""Discrete gusts, the tail delay and the gust input of the equations of motion: each
written once, generic over the Backend.

Conventions: ``w`` positive up, ``u`` positive headwind (m/s). The gust input of
:func:`~wig_gym.physics.dynamics.rk4` is ``(w_wing / V_air, w_tail / V_air, u / v_n)``
with ``V_air = max(v + u / v_n, 1e-3) v_n`` (:func:`gust_input`). The tail meets the air
``l_t / V_ref`` later than the wing: turbulence through :func:`tail_delay` (a delay line
interpolated between steps), a discrete gust as a frozen spatial profile met at
``x - l_t`` (:func:`discrete_gust`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .backend import Backend
from .params import VehicleParams

__all__ = ["GUST_COMPONENTS", "GUST_KINDS", "MIN_AIRSPEED_ND", "GustEvent", "GustParameters",
           "discrete_gust", "gust_input", "gust_parameters", "gust_shape", "tail_delay",
           "tail_lag"]

#: Discrete gust kinds and components (:class:`GustEvent`).
GUST_KINDS: tuple[str, ...] = ("triangular", "1-cosine")
GUST_COMPONENTS: tuple[str, ...] = ("vertical", "horizontal")
#: Floor of the airspeed in the gust angles (guards ``w / V`` against zero airspeed).
MIN_AIRSPEED_ND = 1e-3


@dataclass(frozen=True)
class GustEvent:
    """A discrete gust scheduled by ``reset(options={"gust": {...}})``.

    ``kind`` ``"1-cosine"`` (CS-25.341 shape, peak at one ``half_width_m`` into it) or
    ``"triangular"`` (the gust note's Eq. 1 frozen in space, peak at ``half_width_m``);
    ``amplitude_mps`` positive up (vertical) or headwind (horizontal); the leading
    edge lies at ``start_x_m`` downrange of the start.
    """

    kind: str
    amplitude_mps: float
    half_width_m: float
    start_x_m: float
    component: str


@dataclass(frozen=True)
class GustParameters:
    """A discrete gust as the step reads it (all zero amplitudes when there is none, so
    that the step adds exact zeros): shape weights, amplitudes (m/s), leading edge
    ``x0`` (``s_n``) and ``1 / half-width`` (per ``s_n``)."""

    gust_kt: float = 0.0
    gust_kc: float = 0.0
    gust_amp_v: float = 0.0
    gust_amp_h: float = 0.0
    gust_x0: float = 0.0
    gust_inv_l: float = 1.0


def gust_parameters(g: GustEvent | None, params: VehicleParams) -> GustParameters:
    """The :class:`GustParameters` of a scheduled gust (or of none)."""
    if g is None:
        return GustParameters()
    vertical = g.component == "vertical"
    return GustParameters(
        1.0 if g.kind == "triangular" else 0.0, 1.0 if g.kind == "1-cosine" else 0.0,
        g.amplitude_mps if vertical else 0.0, 0.0 if vertical else g.amplitude_mps,
        g.start_x_m / params.s_n, params.s_n / g.half_width_m)


def gust_shape(B: Backend, u: Any, kt: Any, kc: Any) -> Any:
    """``kt * tent(u) + kc * (1 - cos(pi u)) / 2`` on ``u`` = distance / half-width; both
    exactly 0 outside ``[0, 2]`` (clamping makes ``1 - cos`` exact: ``cos(2 pi) == 1``)."""
    tent = B.maximum(1.0 - B.abs(u - 1.0), 0.0)
    one_cos = 0.5 * (1.0 - B.cos(math.pi * B.minimum(B.maximum(u, 0.0), 2.0)))
    return kt * tent + kc * one_cos


def discrete_gust(B: Backend, G: Any, x: Any, tail_nd: Any) -> tuple[Any, Any, Any]:
    """``(w_wing, w_tail, u)`` in m/s of the gust ``G`` (:class:`GustParameters` fields)
    at downrange ``x`` (``s_n``); the tail ``tail_nd = l_t / s_n`` behind the wing."""
    def shapes() -> tuple[Any, Any, Any]:
        uw = (x - G.gust_x0) * G.gust_inv_l
        sw = gust_shape(B, uw, G.gust_kt, G.gust_kc)
        st = gust_shape(B, uw - tail_nd * G.gust_inv_l, G.gust_kt, G.gust_kc)
        return G.gust_amp_v * sw, G.gust_amp_v * st, G.gust_amp_h * sw

    # Without a gust (zero amplitudes) the products are exactly +0.0: skip the shapes.
    none = (G.gust_amp_v == 0.0) & (G.gust_amp_h == 0.0)
    return B.cond(none, lambda: (0.0, 0.0, 0.0), shapes)


def tail_lag(params: VehicleParams, dt_s: float) -> tuple[int, float]:
    """``(m, f)``: the tail's turbulence is ``(1 - f) w[t - m] + f w[t - m - 1]``, the
    delay ``l_t / V_ref`` in steps of ``dt_s`` split into whole steps and a fraction."""
    lag = params.tail_arm_over_c * params.chord / (params.v_ref * params.v_n) / dt_s
    m = math.floor(lag)
    return m, lag - m


def tail_delay(B: Backend, get: Any, pos: Any, length: Any, m: Any, f1: Any, f: Any) -> Any:
    """The tail's turbulence from a ring buffer of the last ``length`` wing values, the
    newest at ``pos``: ``f1 w[t - m] + f w[t - m - 1]`` with ``f1 = 1 - f``."""
    i = pos - m
    i = B.where(i < 0.0, i + length, i)
    j = i - 1.0
    j = B.where(j < 0.0, j + length, j)
    return f1 * get(i) + f * get(j)


def gust_input(B: Backend, v: Any, w_wing: Any, w_tail: Any, u: Any, v_n: Any, inv_vn: Any
               ) -> tuple[Any, Any, Any]:
    """``(alpha_gust_wing, alpha_gust_tail, u_gust)``: the input of the step."""
    ug = u * inv_vn
    va = B.maximum(v + ug, MIN_AIRSPEED_ND) * v_n
    return w_wing / va, w_tail / va, ug
