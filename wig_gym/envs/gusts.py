"""Gust input of the envs: Dryden turbulence and one discrete gust, per env step.

Built on :mod:`wig_gym.physics.disturbances` (its exact discretisation of the
MIL-F-8785C Dryden filters, its gust shapes and conventions) but evaluated per env
with code generic over Python floats and NumPy arrays, so that a single env (floats,
about a microsecond per step) and the vector env (arrays over envs) produce
bit-identical gust inputs from the same standard normals:

* turbulence: the filter state ``s`` (``w``: 3 states, the Dryden filter's 2 and the
  span-averaging filter's 1; ``u``: 1 state) advances as ``s <- Phi s + F e`` with
  ``e`` four standard normals per step, ``w = s2`` (the span-averaged vertical gust),
  ``u = c_u . s``; at reset ``s`` is drawn from its stationary distribution. The
  tail sees ``w`` delayed by ``l_t / V_ref``, linearly interpolated between steps.
  Span averaging (an approximation, see :class:`~wig_gym.physics.disturbances.
  DrydenDiscrete`): the point Dryden ``w`` through ``1/(1 + T_b s)``, ``T_b = 4 b /
  (pi V_ref)``, ``b = SPAN_OVER_C * chord``, because at WIG heights ``L_w`` is clamped
  to 3.05 m, shorter than the span, and a point gust overstates the wing's response.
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

#: Names of the 23 turbulence coefficients, in the order of :func:`turbulence_coefficients`.
#: State ``(s0, s1, s2, s3)``: Dryden ``w`` filter (s0, s1), span filter (s2 = ``w``), ``u``
#: filter (s3). The first 16 are all the per-step update needs.
TURBULENCE_FIELDS: tuple[str, ...] = (
    "p00", "p01", "p10", "p11", "p20", "p21", "p22", "p33",  # Phi (w block lower: p02 = p12 = 0)
    "f00", "f10", "f11", "f20", "f21", "f22", "f33",  # F = chol(Q_d), lower triangular
    "cu3",  # u = cu3 s3 (m/s); w = s2 (m/s)
    "cp00", "cp10", "cp11", "cp20", "cp21", "cp22", "cp33",  # chol of the stationary cov.
)
#: Coefficients the per-step update reads (a prefix of :data:`TURBULENCE_FIELDS`).
N_STEP_FIELDS = 16
#: Standard normals per step (and at reset) with turbulence on.
N_NOISE = 4
_MIN_AIRSPEED_ND = 1e-3


def span_m(params: VehicleParams) -> float:
    """Span (m) of the span-averaging filter: ``SPAN_OVER_C * chord``."""
    return C.SPAN_OVER_C * params.chord


@lru_cache(maxsize=64)
def turbulence_filter(params: VehicleParams, level: str) -> DrydenDiscrete:
    """The envs' Dryden filter of ``level`` (not ``none``): at the env step, reference
    speed, 10 ft scales, with ``u`` and span averaging at :func:`span_m`."""
    return DrydenDiscrete.build(level, speed_mps=params.v_ref * params.v_n, dt_s=C.DT_S,
                                height_m=0.0, longitudinal=True, span_m=span_m(params))


@lru_cache(maxsize=64)
def turbulence_coefficients(params: VehicleParams, level: str) -> tuple[float, ...]:
    """The Dryden filter of ``level`` at the env step, as 23 floats (zeros for ``none``)."""
    if level == "none":
        return (0.0,) * len(TURBULENCE_FIELDS)
    d = turbulence_filter(params, level)
    phi, f, p, cw, cu = d.phi, d.chol_qd, d.chol_p, d.c_w, d.c_u
    # The generic update below writes out only the structurally nonzero terms.
    zeros = [phi[0, 2], phi[1, 2], f[0, 1], f[0, 2], f[1, 2], p[0, 1], p[0, 2], p[1, 2],
             cw[0], cw[1], cw[3], cu[0], cu[1], cu[2]]
    for i in range(3):  # w block and u block do not couple
        zeros += [phi[i, 3], phi[3, i], f[i, 3], f[3, i], p[i, 3], p[3, i]]
    if (d.k != N_NOISE or cw[2] != 1.0
            or any(z != 0.0 for z in zeros)):  # pragma: no cover - module contract
        raise RuntimeError("unexpected Dryden filter structure from wig_gym.physics."
                           "disturbances; the envs expect a lower block-triangular w block "
                           "(3 states, w = s2) and a separate u state")
    vals = (phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], phi[2, 0], phi[2, 1], phi[2, 2],
            phi[3, 3], f[0, 0], f[1, 0], f[1, 1], f[2, 0], f[2, 1], f[2, 2], f[3, 3], cu[3],
            p[0, 0], p[1, 0], p[1, 1], p[2, 0], p[2, 1], p[2, 2], p[3, 3])
    return tuple(float(x) for x in vals)


def tail_lag(params: VehicleParams) -> tuple[int, float]:
    """``(m, f)``: the tail's turbulence is ``(1 - f) w[t - m] + f w[t - m - 1]``."""
    lag = params.tail_arm_over_c * params.chord / (params.v_ref * params.v_n) / C.DT_S
    m = math.floor(lag)
    return m, lag - m


def make_turbulence(c: tuple[Any, ...]) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """``(init, step)`` for coefficients ``c`` (floats, or arrays over envs), generic.

    ``init(e0, e1, e2, e3) -> (s0, s1, s2, s3, w, u)`` and
    ``step(s0, s1, s2, s3, e0, e1, e2, e3) -> (s0, s1, s2, s3, w, u)``: the outputs
    are those of the new state (``w = s2``, span-averaged).
    """
    (p00, p01, p10, p11, p20, p21, p22, p33, f00, f10, f11, f20, f21, f22, f33, cu3,
     cp00, cp10, cp11, cp20, cp21, cp22, cp33) = c

    def init(e0, e1, e2, e3):
        s0 = cp00 * e0
        s1 = cp10 * e0 + cp11 * e1
        s2 = cp20 * e0 + cp21 * e1 + cp22 * e2
        s3 = cp33 * e3
        return s0, s1, s2, s3, s2, cu3 * s3

    def step(s0, s1, s2, s3, e0, e1, e2, e3):
        n0 = p00 * s0 + p01 * s1 + f00 * e0
        n1 = p10 * s0 + p11 * s1 + f10 * e0 + f11 * e1
        n2 = p20 * s0 + p21 * s1 + p22 * s2 + f20 * e0 + f21 * e1 + f22 * e2
        n3 = p33 * s3 + f33 * e3
        return n0, n1, n2, n3, n2, cu3 * n3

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
