"""Gust input of the envs: Dryden turbulence and one discrete gust, per env step.

Built on :mod:`wig_gym.physics.disturbances` (its exact discretisation of the
MIL-F-8785C Dryden filters, its gust shapes and conventions) but evaluated per env
with code generic over Python floats and NumPy arrays, so that a single env (floats,
about a microsecond per step) and the vector env (arrays over envs) produce
bit-identical gust inputs from the same standard normals:

* turbulence: the filter state ``s`` (``w``: 2 states, ``u``: 1 state) advances as
  ``s <- Phi s + F e`` with ``e`` three standard normals per step, ``w = c_w . s``,
  ``u = c_u . s``; at reset ``s`` is drawn from its stationary distribution. The
  tail sees ``w`` delayed by ``l_t / V_ref``, linearly interpolated between steps.
  At WIG heights the Dryden scale lengths are clamped (constant), and the time scales
  use the constant reference speed, so nothing here depends on the craft's state.
* discrete gust: a frozen spatial profile met by the wing at the c.g. position
  ``x`` and by the tail ``l_t`` behind it (1-cosine or the gust note's triangle).

Everything is in the model's conventions: ``w`` positive up, ``u`` positive headwind
(m/s), gust input ``(w_wing / V_air, w_tail / V_air, u / v_n)`` with
``V_air = max(v + u / v_n, 1e-3) v_n``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Any

from wig_gym.physics import VehicleParams
from wig_gym.physics.disturbances import DrydenDiscrete

from . import constants as C
from .tasks import Backend, GustEvent

#: Names of the 16 turbulence coefficients, in the order of :func:`turbulence_coefficients`.
TURBULENCE_FIELDS: tuple[str, ...] = (
    "p00", "p01", "p10", "p11", "p22",  # Phi (block diagonal: w filter 2x2, u filter 1x1)
    "f00", "f10", "f11", "f22",  # F = chol(Q_d), lower triangular
    "cw0", "cw1", "cu2",  # outputs w = c_w . s, u = c_u . s (m/s)
    "cp00", "cp10", "cp11", "cp22",  # chol of the stationary covariance (reset draw)
)
N_NOISE = 3
_MIN_AIRSPEED_ND = 1e-3


@lru_cache(maxsize=64)
def turbulence_coefficients(params: VehicleParams, level: str) -> tuple[float, ...]:
    """The Dryden filter of ``level`` at the env step, as 16 floats (zeros for ``none``)."""
    if level == "none":
        return (0.0,) * len(TURBULENCE_FIELDS)
    d = DrydenDiscrete.build(level, speed_mps=params.v_ref * params.v_n, dt_s=C.DT_S,
                             height_m=0.0, longitudinal=True)
    phi, f, p = d.phi, d.chol_qd, d.chol_p
    # The generic update below writes out only the structurally nonzero terms.
    zeros = [phi[0, 2], phi[1, 2], phi[2, 0], phi[2, 1], f[0, 1], f[0, 2], f[1, 2], f[2, 0],
             f[2, 1], p[0, 1], p[0, 2], p[1, 2], p[2, 0], p[2, 1], d.c_w[2], d.c_u[0],
             d.c_u[1]]
    if d.k != N_NOISE or any(z != 0.0 for z in zeros):  # pragma: no cover - module contract
        raise RuntimeError("unexpected Dryden filter structure from wig_gym.physics."
                           "disturbances; the envs expect block-diagonal w (2) and u (1)")
    vals = (phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], phi[2, 2], f[0, 0], f[1, 0], f[1, 1],
            f[2, 2], d.c_w[0], d.c_w[1], d.c_u[2], p[0, 0], p[1, 0], p[1, 1], p[2, 2])
    return tuple(float(x) for x in vals)


def tail_lag(params: VehicleParams) -> tuple[int, float]:
    """``(m, f)``: the tail's turbulence is ``(1 - f) w[t - m] + f w[t - m - 1]``."""
    lag = params.tail_arm_over_c * params.chord / (params.v_ref * params.v_n) / C.DT_S
    m = math.floor(lag)
    return m, lag - m


def make_turbulence(c: tuple[Any, ...]) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """``(init, step)`` for coefficients ``c`` (floats, or arrays over envs), generic.

    ``init(e0, e1, e2) -> (s0, s1, s2, w, u)`` and
    ``step(s0, s1, s2, e0, e1, e2) -> (s0, s1, s2, w, u)``: the outputs are those of
    the new state.
    """
    (p00, p01, p10, p11, p22, f00, f10, f11, f22, cw0, cw1, cu2, cp00, cp10, cp11,
     cp22) = c

    def init(e0, e1, e2):
        s0 = cp00 * e0
        s1 = cp10 * e0 + cp11 * e1
        s2 = cp22 * e2
        return s0, s1, s2, cw0 * s0 + cw1 * s1, cu2 * s2

    def step(s0, s1, s2, e0, e1, e2):
        n0 = p00 * s0 + p01 * s1 + f00 * e0
        n1 = p10 * s0 + p11 * s1 + f10 * e0 + f11 * e1
        n2 = p22 * s2 + f22 * e2
        return n0, n1, n2, cw0 * n0 + cw1 * n1, cu2 * n2

    return init, step


def gust_parameters(g: GustEvent | None, params: VehicleParams
                    ) -> tuple[float, float, float, float, float, float]:
    """``(k_tri, k_cos, amp_vertical, amp_horizontal, x0_nd, 1/L_nd)`` of a discrete gust.

    All zero amplitudes (and unit shape weights off) when there is none, so that the
    generic evaluation adds exact zeros.
    """
    if g is None:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 1.0
    vertical = g.component == "vertical"
    return (1.0 if g.kind == "triangular" else 0.0, 1.0 if g.kind == "1-cosine" else 0.0,
            g.amplitude_mps if vertical else 0.0, 0.0 if vertical else g.amplitude_mps,
            g.start_x_m / params.s_n, params.s_n / g.half_width_m)


def make_discrete_gust(B: Backend, params: VehicleParams) -> Callable[..., Any]:
    """``gust(x, kt, kc, av, ah, x0, inv_l) -> (w_wing, w_tail, u)`` in m/s, generic."""
    maximum, minimum, absf, cos = B.maximum, B.minimum, B.abs, B.cos
    tail_nd = params.tail_arm_over_c * params.chord / params.s_n
    pi = math.pi

    def shape(u, kt, kc):
        tent = maximum(1.0 - absf(u - 1.0), 0.0)
        # Clamping to [0, 2] makes 1 - cos exactly 0 outside the gust (cos(2 pi) == 1.0).
        one_cos = 0.5 * (1.0 - cos(pi * minimum(maximum(u, 0.0), 2.0)))
        return kt * tent + kc * one_cos

    def gust(x, kt, kc, av, ah, x0, inv_l):
        uw = (x - x0) * inv_l
        sw = shape(uw, kt, kc)
        st = shape(uw - tail_nd * inv_l, kt, kc)
        return av * sw, av * st, ah * sw

    return gust


def make_gust_input(B: Backend, params: VehicleParams) -> Callable[..., Any]:
    """``inputs(v, w_wing, w_tail, u) -> (alpha_gust_wing, alpha_gust_tail, u_gust)``."""
    maximum = B.maximum
    v_n = params.v_n
    inv_vn = 1.0 / v_n

    def inputs(v, w_wing, w_tail, u):
        ug = u * inv_vn
        va = maximum(v + ug, _MIN_AIRSPEED_ND) * v_n
        return w_wing / va, w_tail / va, ug

    return inputs
