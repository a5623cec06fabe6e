"""Equations of motion (Eqs. 1-4) and the fixed-step RK4 integrator.

State, nondimensional as in the note (time ``tau = t/t_n``, lengths in ``s_n``):

=====  ==========  =====================================================
index  name        meaning
=====  ==========  =====================================================
0      ``v``       speed ``V/v_n``
1      ``gamma``   flight-path angle (rad, positive climbing)
2      ``theta``   pitch angle (rad); ``alpha = theta - gamma``
3      ``q``       pitch rate ``d theta/d tau``
4      ``z``       c.g. height ``z/s_n``; ``h/c = mu * z``
5      ``x``       downrange distance ``x/s_n``
=====  ==========  =====================================================

Controls: ``throttle`` in [0, 1] (fraction of ``thrust_max``) and ``elevator``
(rad). Disturbances, held constant over one step (zero-order hold):
``alpha_gust_wing``, ``alpha_gust_tail`` (rad; ``w_g/V`` at the wing now and at
the tail after its delay) and ``u_gust`` (headwind, ``/v_n``, added to airspeed).
The physics functions take physical values and do not saturate anything: the
environments map and saturate actions.

Why hand-written: this is the hot path. The right-hand side is written once,
as code generic over a tiny backend (Python floats with :mod:`math`, or NumPy
arrays), using only ``+ - * /``, ``min``/``max``, ``sin``, ``cos`` and an index
lookup, whose results do not depend on the backend (the arithmetic is IEEE
correctly rounded; ``sin``/``cos`` agree between libm and NumPy here, and a test
guards that). So the single env
(pure floats, ~25x faster than NumPy on one state) and the vector env (NumPy
over a batch) give bit-identical trajectories; ``tests/test_dynamics.py``
checks that on this machine.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .aero import TABULATED, AeroTables, build_tables
from .params import VehicleParams

STATE_NAMES: tuple[str, ...] = ("v", "gamma", "theta", "q", "z", "x")
N_STATE = 6
N_CONTROL = 2
N_GUST = 3

#: Default integration step: one RK4 step per 0.1 s (10 Hz control). Measured error
#: against ``solve_ivp`` (rtol 1e-10) over 60 s: ~4e-7 chords in height.
DEFAULT_DT_SECONDS = 0.1

_K = len(TABULATED)
_CMQ = -4.44  # Table 1's C_mq, constant over height


@dataclass(frozen=True)
class _Backend:
    sin: Callable[[Any], Any]
    cos: Callable[[Any], Any]
    maximum: Callable[[Any, float], Any]
    minimum: Callable[[Any, float], Any]
    lookup: Callable[[Any], tuple[Any, ...]]
    scalar: bool


def _make_rhs(params: VehicleParams, backend: _Backend):
    """Build ``rhs(v, gam, th, q, z, thr, de, agw, agt, ug) -> 6 derivatives``.

    The same source serves both backends; keep it free of backend-specific
    operations so that results stay bit-identical between them.
    """
    sin, cos, maximum, minimum, lookup = (backend.sin, backend.cos, backend.maximum,
                                          backend.minimum, backend.lookup)
    mu = params.mu
    kq = params.mu / params.iy_over_c**2
    cl0 = params.cl_design
    cl_de, cm_de = params.cl_de, params.cm_de
    cl_tail, cm_tail = params.tail_cl_alpha, params.tail_cm_alpha
    t_max, t_slope, v_ref = params.thrust_max, params.thrust_speed_slope, params.v_ref
    a_stall = params.alpha_stall
    w = params.stall_width
    w2 = 2.0 * w
    inv_w2 = 1.0 / w2
    d_stall = params.stall_drag
    cmq = _CMQ

    def ramp_formula(xs):
        # Smooth ramp max(xs, 0): a C2 quintic blend on +-w, exactly zero below -w, so
        # trim derivatives are untouched by the stall.
        u = (minimum(maximum(xs, -w), w) + w) * inv_w2
        uu = u * u
        return w2 * (uu * u - 0.5 * uu * uu) + maximum(xs, w) - w

    if t_slope == 0.0:
        def thrust_of(thr, va):
            # Equal to the general law bit for bit: the factor there is exactly 1.0.
            return thr * t_max
    else:
        def thrust_of(thr, va):
            return thr * t_max * maximum(1.0 - t_slope * (va - v_ref), 0.0)

    if backend.scalar:
        def ramp(xs):
            # The formula gives exactly +0.0 below -w (u = 0, then w - w); skipping it
            # there keeps the float path bit-identical to the array path, and fast.
            return 0.0 if xs <= -w else ramp_formula(xs)
    else:
        def ramp(xs):
            # Whole batch below the stall (the usual case): the formula would give +0.0
            # everywhere, and a scalar +0.0 broadcasts to exactly the same results.
            return 0.0 if xs.max() <= -w else ramp_formula(xs)

    def rhs(v, gam, th, q, z, thr, de, agw, agt, ug):
        h = maximum(mu * z, 0.0)  # aerodynamics frozen at surface contact
        s = 1.0 / (1.0 + h)
        cla, a_t, e_t, cma, cmad, d_t, cda, kd = lookup(s)
        sg = sin(gam)
        cg = cos(gam)
        va = v + ug
        qbar = va * va
        alpha = th - gam + agw
        da = alpha - a_t
        de_rel = de - e_t
        dtail = agt - agw  # the tail sees the gust later than the wing
        sp = ramp(alpha - a_stall)
        c_l = cl0 + cla * da + cl_de * de_rel + cl_tail * dtail - 2.0 * cla * sp
        c_d = d_t + (cda + kd * da) * da + d_stall * sp
        thrust = thrust_of(thr, va)
        # Lift and drag act normal and parallel to the air-relative velocity, which a
        # vertical gust tilts by agw from the flight path: lift tilts forward and drag
        # upward (small-angle, |agw| << 1). Without this the gust's drag rise would go
        # uncancelled (C_L0 = 0.9 ~ C_Da = 0.86 in Table 1).
        dv = thrust - (c_d - c_l * agw) * qbar - sg
        dgam = ((c_l + c_d * agw) * qbar - cg) / v
        adot = q - dgam
        c_m = cma * da + cm_de * de_rel + cm_tail * dtail + (cmad * adot + cmq * q) / (mu * va)
        dq = kq * c_m * qbar
        return dv, dgam, q, dq, v * sg, v * cg

    return rhs


def _scalar_lookup(tables: AeroTables):
    n = tables.n
    last = n - 1
    # One flat tuple per interval: (c3, c2, c1, c0) for each function in turn.
    rows = tuple(tuple(tables.coef[:, :, i].T.ravel().tolist()) for i in range(n))

    def lookup(s: float):
        u = s * n
        i = int(u)
        if i > last:
            i = last
        t = u - i
        r = rows[i]
        return (
            ((r[0] * t + r[1]) * t + r[2]) * t + r[3],
            ((r[4] * t + r[5]) * t + r[6]) * t + r[7],
            ((r[8] * t + r[9]) * t + r[10]) * t + r[11],
            ((r[12] * t + r[13]) * t + r[14]) * t + r[15],
            ((r[16] * t + r[17]) * t + r[18]) * t + r[19],
            ((r[20] * t + r[21]) * t + r[22]) * t + r[23],
            ((r[24] * t + r[25]) * t + r[26]) * t + r[27],
            ((r[28] * t + r[29]) * t + r[30]) * t + r[31],
        )

    assert _K == 8, "unrolled scalar lookup expects 8 tabulated functions"
    return lookup


def _array_lookup(tables: AeroTables):
    n = tables.n
    # (4*K, n), C order: one contiguous gather along the last axis serves all K cubics.
    rows = np.ascontiguousarray(tables.coef.reshape(4 * _K, n))
    c3, c2, c1 = slice(0, _K), slice(_K, 2 * _K), slice(2 * _K, 3 * _K)
    c0 = slice(3 * _K, 4 * _K)

    def lookup(s: np.ndarray):
        u = s * n
        i = u.astype(np.intp)
        np.minimum(i, n - 1, out=i)
        t = u - i
        c = rows.take(i, axis=1)
        # Horner in place (same operations, same rounding as the scalar path).
        r = c[c3] * t
        r += c[c2]
        r *= t
        r += c[c1]
        r *= t
        r += c[c0]
        return tuple(r)

    return lookup


class Model:
    """The compiled equations of motion of one vehicle.

    Build with :func:`get_model` (cached per parameter set). Provides

    * :meth:`rhs_batch` / :meth:`step_batch`: arrays of shape ``(N, 6)``;
    * :meth:`step_scalar`: one state as a tuple of floats, for single envs.
    """

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.tables = build_tables(params)
        self._rhs_f = _make_rhs(params, _Backend(math.sin, math.cos, max, min,
                                                 _scalar_lookup(self.tables), True))
        self._rhs_a = _make_rhs(params, _Backend(np.sin, np.cos, np.maximum, np.minimum,
                                                 _array_lookup(self.tables), False))

    # -- batched ---------------------------------------------------------
    def rhs_batch(self, state: np.ndarray, control: np.ndarray,
                  gust: np.ndarray | None = None) -> np.ndarray:
        """Time derivatives ``d state/d tau`` for ``state`` of shape ``(N, 6)``."""
        y = np.asarray(state, dtype=float)
        u = np.asarray(control, dtype=float)
        g = np.zeros((y.shape[0], N_GUST)) if gust is None else np.asarray(gust, dtype=float)
        out = self._rhs_a(*y.T[:5], *u.T, *g.T)
        return np.stack(np.broadcast_arrays(*out), axis=1)

    def step_batch(self, state: np.ndarray, control: np.ndarray, dt: float,
                   gust: np.ndarray | None = None, substeps: int = 1) -> np.ndarray:
        """Advance ``(N, 6)`` states by ``substeps`` RK4 steps of ``dt`` (in tau)."""
        y = np.ascontiguousarray(np.asarray(state, dtype=float).T)  # (6, N): rows contiguous
        u = np.asarray(control, dtype=float)
        n = y.shape[1]
        # Contiguous rows: each is read by many ufuncs per stage; strided views are slower.
        g = (np.zeros((N_GUST, n)) if gust is None
             else np.ascontiguousarray(np.asarray(gust, dtype=float).T))
        uc = np.ascontiguousarray(np.broadcast_to(u, (n, N_CONTROL)).T)
        thr, de = uc[0], uc[1]
        for _ in range(substeps):
            y = self._rk4_rows(y, thr, de, g[0], g[1], g[2], dt)
        return y.T.copy()

    def _rk4_rows(self, y: np.ndarray, thr, de, agw, agt, ug, dt: float) -> np.ndarray:
        f = self._rhs_a
        h2 = 0.5 * dt
        h6 = dt / 6.0
        k1 = np.array(f(*y[:5], thr, de, agw, agt, ug))
        k2 = np.array(f(*(y + h2 * k1)[:5], thr, de, agw, agt, ug))
        k3 = np.array(f(*(y + h2 * k2)[:5], thr, de, agw, agt, ug))
        k4 = np.array(f(*(y + dt * k3)[:5], thr, de, agw, agt, ug))
        return y + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def coefficients(self, state: np.ndarray, control: np.ndarray,
                     gust: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Aerodynamic coefficients ``c_L, c_D, c_m`` and ``T/W`` at ``(N, 6)`` states.

        Recovered exactly from the equations of motion (Eqs. 1-3 solved for the
        coefficients), so they are by construction the ones the step integrates. With a
        vertical gust they are the coefficients of the force normal and parallel to the
        flight path (lift and drag tilted by the wing's gust angle).
        """
        y = np.atleast_2d(np.asarray(state, dtype=float))
        u = np.atleast_2d(np.asarray(control, dtype=float))
        g = np.zeros((y.shape[0], N_GUST)) if gust is None else np.atleast_2d(gust)
        d = self.rhs_batch(y, u, g)
        p = self.params
        v, gam = y[:, 0], y[:, 1]
        va = v + g[:, 2]
        qbar = va * va
        thrust = u[:, 0] * p.thrust_max * np.maximum(
            1.0 - p.thrust_speed_slope * (va - p.v_ref), 0.0)
        return {
            "c_L": (d[:, 1] * v + np.cos(gam)) / qbar,
            "c_D": (thrust - d[:, 0] - np.sin(gam)) / qbar,
            "c_m": d[:, 3] / (p.mu / p.iy_over_c**2 * qbar),
            "thrust": thrust,
        }

    # -- scalar ----------------------------------------------------------
    def rhs_scalar(self, state, control, gust=(0.0, 0.0, 0.0)) -> tuple[float, ...]:
        """Time derivatives of one state (a sequence of 6 floats)."""
        return self._rhs_f(*state[:5], *control, *gust)

    def step_scalar(self, state, control, dt: float, gust=(0.0, 0.0, 0.0),
                    substeps: int = 1) -> tuple[float, ...]:
        """Advance one state (6 floats) by ``substeps`` RK4 steps; same arithmetic as
        :meth:`step_batch`, so the results are bit-identical."""
        f = self._rhs_f
        thr, de = control
        agw, agt, ug = gust
        h2 = 0.5 * dt
        h6 = dt / 6.0
        y0, y1, y2, y3, y4, y5 = state
        for _ in range(substeps):
            a0, a1, a2, a3, a4, a5 = f(y0, y1, y2, y3, y4, thr, de, agw, agt, ug)
            b0, b1, b2, b3, b4, b5 = f(y0 + h2 * a0, y1 + h2 * a1, y2 + h2 * a2, y3 + h2 * a3,
                                       y4 + h2 * a4, thr, de, agw, agt, ug)
            c0, c1, c2, c3, c4, c5 = f(y0 + h2 * b0, y1 + h2 * b1, y2 + h2 * b2, y3 + h2 * b3,
                                       y4 + h2 * b4, thr, de, agw, agt, ug)
            d0, d1, d2, d3, d4, d5 = f(y0 + dt * c0, y1 + dt * c1, y2 + dt * c2, y3 + dt * c3,
                                       y4 + dt * c4, thr, de, agw, agt, ug)
            y0 = y0 + h6 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
            y1 = y1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
            y2 = y2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
            y3 = y3 + h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
            y4 = y4 + h6 * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
            y5 = y5 + h6 * (a5 + 2.0 * b5 + 2.0 * c5 + d5)
        return y0, y1, y2, y3, y4, y5


@lru_cache(maxsize=64)
def get_model(params: VehicleParams) -> Model:
    """The compiled :class:`Model` for ``params`` (cached: parameters are frozen)."""
    return Model(params)
