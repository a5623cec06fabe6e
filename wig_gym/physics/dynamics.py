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

Why hand-written: this is the hot path. The right-hand side is written once, as code
generic over a tiny backend (Python floats with :mod:`math`, or NumPy arrays), using only
``+ - * /``, ``min``/``max``, ``sin``, ``cos`` and an index lookup, whose results do not
depend on the backend (the arithmetic is IEEE correctly rounded; ``sin``/``cos`` agree
between libm and NumPy here, and a test guards that). Two faster writings of the same
arithmetic, operation for operation, serve the envs:

* the compiled step ``_rk4.c`` (built by ``setup.py`` where a C compiler exists; ~0.25 us
  per step against ~5.7 us in Python, ``python benchmarks/rk4.py``), used by
  :meth:`Model.step_scalar` (single env) and :meth:`Model.step_rows` (vector env);
* where it is not built, :func:`_make_scalar_step` (the rhs inlined into one Python
  function) and the NumPy batch.

All of them give bit-identical trajectories (``tests/test_dynamics.py``), so the same
seed gives the same episode single or vectorised, with or without the compiled step.
:data:`STEP_BACKEND` says which is in use.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .aero import TABULATED, AeroTables, build_tables
from .params import VehicleParams

try:  # the optional compiled step (setup.py); same bits, ~15x faster per state
    from . import _rk4
except ImportError:  # pragma: no cover - only where no C compiler was available
    _rk4 = None

#: Which implementation :meth:`Model.step_scalar` and :meth:`Model.step_rows` use:
#: ``"c"`` (the compiled ``_rk4`` module) or ``"python"`` (pure Python / NumPy). Both
#: give bit-identical results; set the environment variable ``WIG_GYM_PURE_PYTHON=1``
#: before import to force ``"python"``.
STEP_BACKEND = "python" if _rk4 is None or os.environ.get("WIG_GYM_PURE_PYTHON") else "c"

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


def _constants(params: VehicleParams) -> dict[str, float]:
    return {
        "mu": params.mu,
        "kq": params.mu / params.iy_over_c**2,
        "cl0": params.cl_design,
        "t_max": params.thrust_max,
        "t_slope": params.thrust_speed_slope,
        "v_ref": params.v_ref,
        "cl_de": params.cl_de,
        "cm_de": params.cm_de,
        "cl_tail": params.tail_cl_alpha,
        "cm_tail": params.tail_cm_alpha,
        "a_stall": params.alpha_stall,
        "w": params.stall_width,
        "d_stall": params.stall_drag,
    }


def _make_forcing(params: VehicleParams):
    """``forcing(thr, agw, agt) -> (ft, fl, fm)``: the factors constant over a step.

    Thrust before its speed factor, and the tail's lift and moment from the gust lag
    (controls and gusts are held over the step). These are the very products the
    per-stage formula would form, so precomputing them changes no bit.
    """
    k = _constants(params)
    t_max, cl_tail, cm_tail = k["t_max"], k["cl_tail"], k["cm_tail"]

    def forcing(thr, agw, agt):
        dtail = agt - agw  # the tail sees the gust later than the wing
        return thr * t_max, cl_tail * dtail, cm_tail * dtail

    return forcing


def _make_rhs(params: VehicleParams, backend: _Backend):
    """Build ``rhs(v, gam, th, q, z, de, ft, fl, fm, agw, ug) -> 6 derivatives``.

    ``ft, fl, fm`` come from :func:`_make_forcing`. The same source serves both
    backends; keep it free of backend-specific operations so that results stay
    bit-identical between them (and with the fused scalar step and the C step, which
    inline it).
    """
    sin, cos, maximum, minimum, lookup = (backend.sin, backend.cos, backend.maximum,
                                          backend.minimum, backend.lookup)
    k = _constants(params)
    mu, kq, t_slope, v_ref = k["mu"], k["kq"], k["t_slope"], k["v_ref"]
    cl0, cl_de, cm_de = k["cl0"], k["cl_de"], k["cm_de"]
    a_stall, w, d_stall = k["a_stall"], k["w"], k["d_stall"]
    ramp_formula = _make_ramp(w, maximum, minimum)
    cmq = _CMQ

    if t_slope == 0.0:
        def thrust_of(ft, va):
            # Equal to the general law bit for bit: the factor there is exactly 1.0.
            return ft
    else:
        def thrust_of(ft, va):
            return ft * maximum(1.0 - t_slope * (va - v_ref), 0.0)

    # ``ramp`` gives None where the stall terms are exact zeros (below the stall), so
    # that the usual case skips them; elsewhere ``sp(x)``, which is exactly +0.0 below
    # -w, so that skipping or adding the terms gives the same bits there.
    if backend.scalar:
        def ramp(xs):
            return None if xs <= -w else ramp_formula(xs)
    else:
        def ramp(xs):
            below = xs <= -w
            if below.all():
                return None
            # Only the stalled few through the formula (elementwise, so same bits).
            sp = np.zeros_like(xs)
            hit = np.flatnonzero(~below)
            sp[hit] = ramp_formula(xs[hit])
            return sp

    def rhs(v, gam, th, q, z, de, ft, fl, fm, agw, ug):
        h = maximum(mu * z, 0.0)  # aerodynamics frozen at surface contact
        cla, a_t, e_t, cma, cmad, d_t, cda, kd = lookup(1.0 / (1.0 + h))
        sg = sin(gam)
        cg = cos(gam)
        va = v + ug
        qbar = va * va
        alpha = th - gam + agw
        da = alpha - a_t
        de_rel = de - e_t
        sp = ramp(alpha - a_stall)
        # Eq. (5); the stall takes 2 C_La sp from lift and adds stall drag. (c_L != -0.0
        # and c_D > 0, so adding those terms with sp = +0.0 would change no bit: both
        # branches agree below the stall.)
        if sp is None:
            c_l = cl0 + cla * da + cl_de * de_rel + fl
            c_d = d_t + (cda + kd * da) * da
        else:
            c_l = cl0 + cla * da + cl_de * de_rel + fl - 2.0 * cla * sp
            c_d = d_t + (cda + kd * da) * da + d_stall * sp
        # Lift and drag act normal and parallel to the air-relative velocity, which a
        # vertical gust tilts by agw from the flight path: lift tilts forward and drag
        # upward (small-angle, |agw| << 1). Without this the gust's drag rise would go
        # uncancelled (C_L0 = 0.9 ~ C_Da = 0.86 in Table 1).
        dv = thrust_of(ft, va) - (c_d - c_l * agw) * qbar - sg
        dgam = ((c_l + c_d * agw) * qbar - cg) / v
        c_m = cma * da + cm_de * de_rel + fm + (cmad * (q - dgam) + cmq * q) / (mu * va)
        return dv, dgam, q, kq * c_m * qbar, v * sg, v * cg

    return rhs


def _make_ramp(w: float, maximum, minimum):
    w2 = 2.0 * w
    inv_w2 = 1.0 / w2

    def ramp_formula(xs):
        # Smooth ramp max(xs, 0): a C2 quintic blend on +-w, exactly zero below -w, so
        # trim derivatives are untouched by the stall.
        u = (minimum(maximum(xs, -w), w) + w) * inv_w2
        uu = u * u
        return w2 * (uu * u - 0.5 * uu * uu) + maximum(xs, w) - w

    return ramp_formula


def _scalar_rows(tables: AeroTables) -> tuple[tuple[float, ...], ...]:
    # One flat tuple per interval: (c3, c2, c1, c0) for each function in turn.
    return tuple(tuple(tables.coef[:, :, i].T.ravel().tolist()) for i in range(tables.n))


def _scalar_lookup(tables: AeroTables):
    n = tables.n
    last = n - 1
    rows = _scalar_rows(tables)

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


def _c_constants(params: VehicleParams) -> bytes:
    k = _constants(params)
    names = ("mu", "kq", "cl0", "t_max", "t_slope", "v_ref", "cl_de", "cm_de", "cl_tail",
             "cm_tail", "a_stall", "w", "d_stall")
    return np.array([k[x] for x in names] + [_CMQ], dtype=np.float64).tobytes()


def _c_rows(tables: AeroTables) -> bytes:
    # (n, K, 4): per interval, per function, (c3, c2, c1, c0), as _scalar_rows.
    return np.ascontiguousarray(tables.coef.transpose(2, 1, 0)).tobytes()


def _make_scalar_step(params: VehicleParams, tables: AeroTables):
    """The RK4 step on Python floats with :func:`_make_rhs` inlined into it.

    Why: this is the single env's hot path where the compiled step is unavailable, and
    in CPython the calls, the argument passing and the tuples of the generic form cost
    about as much as the arithmetic. The arithmetic is :func:`_make_rhs`'s, operation
    for operation and in the same order (the stall terms, exact zeros below the stall,
    left out there); ``tests/test_dynamics.py`` checks the result bit for bit against
    RK4 over the generic float ``rhs`` and against the batched step, stall and gusts
    included.
    """
    k = _constants(params)
    mu, kq, t_slope, v_ref = k["mu"], k["kq"], k["t_slope"], k["v_ref"]
    cl0, cl_de, cm_de = k["cl0"], k["cl_de"], k["cm_de"]
    a_stall, w, d_stall = k["a_stall"], k["w"], k["d_stall"]
    forcing = _make_forcing(params)
    ramp_formula = _make_ramp(w, max, min)
    cmq = _CMQ
    nw = -w
    n = tables.n
    last = n - 1
    rows = _scalar_rows(tables)
    sin, cos = math.sin, math.cos
    slope = t_slope != 0.0

    def step(state, control, dt, gust=(0.0, 0.0, 0.0), substeps=1):
        thr, de = control
        agw, agt, ug = gust
        ft, fl, fm = forcing(thr, agw, agt)
        h2 = 0.5 * dt
        h6 = dt / 6.0
        y0, y1, y2, y3, y4, y5 = state
        for _ in range(substeps):
            v, gam, th, q, z = y0, y1, y2, y3, y4
            for stage in range(4):
                # -- rhs(v, gam, th, q, z, de, ft, fl, fm, agw, ug), inlined --
                h = mu * z
                if h < 0.0:
                    h = 0.0
                u = 1.0 / (1.0 + h) * n
                i = int(u)
                if i > last:
                    i = last
                t = u - i
                r = rows[i]
                cla = ((r[0] * t + r[1]) * t + r[2]) * t + r[3]
                a_t = ((r[4] * t + r[5]) * t + r[6]) * t + r[7]
                e_t = ((r[8] * t + r[9]) * t + r[10]) * t + r[11]
                cma = ((r[12] * t + r[13]) * t + r[14]) * t + r[15]
                cmad = ((r[16] * t + r[17]) * t + r[18]) * t + r[19]
                d_t = ((r[20] * t + r[21]) * t + r[22]) * t + r[23]
                cda = ((r[24] * t + r[25]) * t + r[26]) * t + r[27]
                kd = ((r[28] * t + r[29]) * t + r[30]) * t + r[31]
                sg = sin(gam)
                cg = cos(gam)
                va = v + ug
                qbar = va * va
                alpha = th - gam + agw
                da = alpha - a_t
                de_rel = de - e_t
                xs = alpha - a_stall
                if xs <= nw:
                    c_l = cl0 + cla * da + cl_de * de_rel + fl
                    c_d = d_t + (cda + kd * da) * da
                else:
                    sp = ramp_formula(xs)
                    c_l = cl0 + cla * da + cl_de * de_rel + fl - 2.0 * cla * sp
                    c_d = d_t + (cda + kd * da) * da + d_stall * sp
                if slope:
                    f = 1.0 - t_slope * (va - v_ref)
                    thrust = ft * (0.0 if f < 0.0 else f)  # max(f, 0.0)
                else:
                    thrust = ft
                dv = thrust - (c_d - c_l * agw) * qbar - sg
                dgam = ((c_l + c_d * agw) * qbar - cg) / v
                c_m = cma * da + cm_de * de_rel + fm + (cmad * (q - dgam) + cmq * q) / (mu * va)
                dq = kq * c_m * qbar
                dz = v * sg
                dx = v * cg
                # -- RK4 bookkeeping: ((k1 + 2 k2) + 2 k3) + k4, as the array path --
                if stage == 0:
                    s0, s1, s2, s3, s4, s5 = dv, dgam, q, dq, dz, dx
                elif stage < 3:
                    s0 = s0 + 2.0 * dv
                    s1 = s1 + 2.0 * dgam
                    s2 = s2 + 2.0 * q
                    s3 = s3 + 2.0 * dq
                    s4 = s4 + 2.0 * dz
                    s5 = s5 + 2.0 * dx
                if stage < 3:
                    hs = dt if stage == 2 else h2
                    v, gam, th, q, z = (y0 + hs * dv, y1 + hs * dgam, y2 + hs * q,
                                        y3 + hs * dq, y4 + hs * dz)
                else:
                    y0 = y0 + h6 * (s0 + dv)
                    y1 = y1 + h6 * (s1 + dgam)
                    y2 = y2 + h6 * (s2 + q)
                    y3 = y3 + h6 * (s3 + dq)
                    y4 = y4 + h6 * (s4 + dz)
                    y5 = y5 + h6 * (s5 + dx)
        return y0, y1, y2, y3, y4, y5

    return step


class Model:
    """The compiled equations of motion of one vehicle.

    Build with :func:`get_model` (cached per parameter set). Provides

    * :meth:`rhs_batch` / :meth:`step_batch`: arrays of shape ``(N, 6)``;
    * :meth:`step_scalar`: one state as a tuple of floats, for single envs.
    """

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.tables = build_tables(params)
        self._forcing = _make_forcing(params)
        self._rhs_f = _make_rhs(params, _Backend(math.sin, math.cos, max, min,
                                                 _scalar_lookup(self.tables), True))
        self._rhs_a = _make_rhs(params, _Backend(np.sin, np.cos, np.maximum, np.minimum,
                                                 _array_lookup(self.tables), False))
        self._step_py = _make_scalar_step(params, self.tables)
        self._c = None if _rk4 is None else _rk4.new(_c_constants(params),
                                                     _c_rows(self.tables))
        #: ``step(state, control, dt, gust[, substeps])``: :meth:`step_scalar` without
        #: the method call, for hot loops (the single env).
        self.scalar_step: Callable[..., tuple[float, ...]] = (
            functools.partial(_rk4.step, self._c) if STEP_BACKEND == "c" else self._step_py)

    # -- batched ---------------------------------------------------------
    def rhs_batch(self, state: np.ndarray, control: np.ndarray,
                  gust: np.ndarray | None = None) -> np.ndarray:
        """Time derivatives ``d state/d tau`` for ``state`` of shape ``(N, 6)``."""
        y = np.asarray(state, dtype=float)
        u = np.asarray(control, dtype=float)
        g = np.zeros((y.shape[0], N_GUST)) if gust is None else np.asarray(gust, dtype=float)
        agw, agt, ug = np.broadcast_to(g, (y.shape[0], N_GUST)).T
        ft, fl, fm = self._forcing(u[..., 0], agw, agt)
        out = self._rhs_a(*y.T[:5], u[..., 1], ft, fl, fm, agw, ug)
        return np.stack(np.broadcast_arrays(*out), axis=1)

    def step_batch(self, state: np.ndarray, control: np.ndarray, dt: float,
                   gust: np.ndarray | None = None, substeps: int = 1) -> np.ndarray:
        """Advance ``(N, 6)`` states by ``substeps`` RK4 steps of ``dt`` (in tau)."""
        y = np.ascontiguousarray(np.asarray(state, dtype=float).T)  # (6, N): rows contiguous
        u = np.asarray(control, dtype=float)
        n = y.shape[1]
        # Contiguous rows: each is read by many ufuncs per stage; strided views are slower.
        g = (np.zeros((N_GUST, n)) if gust is None
             else np.ascontiguousarray(np.broadcast_to(np.asarray(gust, dtype=float),
                                                       (n, N_GUST)).T))
        uc = np.ascontiguousarray(np.broadcast_to(u, (n, N_CONTROL)).T)
        return self.step_rows(y, uc[0], uc[1], g[0], g[1], g[2], dt, substeps).T.copy()

    def step_rows(self, y: np.ndarray, thr: np.ndarray, de: np.ndarray, agw: np.ndarray,
                  agt: np.ndarray, ug: np.ndarray, dt: float, substeps: int = 1
                  ) -> np.ndarray:
        """:meth:`step_batch` on states stored as rows: ``y`` of shape ``(6, N)`` and
        the controls and gust inputs as separate ``(N,)`` float64 arrays; returns a new
        ``(6, N)`` array. For callers that keep their state in this layout (the vector
        env), which saves two transposes per step; the arithmetic is the same."""
        if STEP_BACKEND == "c":
            out = np.array(y, dtype=np.float64, order="C")
            _rk4.step_rows(self._c, out, *(np.ascontiguousarray(a, dtype=np.float64)
                                           for a in (thr, de, agw, agt, ug)),
                           float(dt), int(substeps))
            return out
        return self.step_rows_numpy(y, thr, de, agw, agt, ug, dt, substeps)

    def step_rows_numpy(self, y: np.ndarray, thr: np.ndarray, de: np.ndarray,
                        agw: np.ndarray, agt: np.ndarray, ug: np.ndarray, dt: float,
                        substeps: int = 1) -> np.ndarray:
        """:meth:`step_rows` in NumPy (the fallback without the compiled step)."""
        f = self._rhs_a
        ft, fl, fm = self._forcing(thr, agw, agt)
        h2 = 0.5 * dt
        h6 = dt / 6.0
        for _ in range(substeps):
            k1 = np.array(f(*y[:5], de, ft, fl, fm, agw, ug))
            k2 = np.array(f(*(y[:5] + h2 * k1[:5]), de, ft, fl, fm, agw, ug))
            k3 = np.array(f(*(y[:5] + h2 * k2[:5]), de, ft, fl, fm, agw, ug))
            k4 = np.array(f(*(y[:5] + dt * k3[:5]), de, ft, fl, fm, agw, ug))
            k2 *= 2.0
            k1 += k2
            k3 *= 2.0
            k1 += k3
            k1 += k4
            k1 *= h6
            y = y + k1
        return y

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
        agw, agt, ug = gust
        thr, de = control
        ft, fl, fm = self._forcing(thr, agw, agt)
        return self._rhs_f(*state[:5], de, ft, fl, fm, agw, ug)

    def step_scalar(self, state, control, dt: float, gust=(0.0, 0.0, 0.0),
                    substeps: int = 1) -> tuple[float, ...]:
        """Advance one state (6 floats) by ``substeps`` RK4 steps; same arithmetic as
        :meth:`step_batch`, so the results are bit-identical."""
        return self.scalar_step(state, control, dt, gust, substeps)

    def step_scalar_python(self, state, control, dt: float, gust=(0.0, 0.0, 0.0),
                           substeps: int = 1) -> tuple[float, ...]:
        """:meth:`step_scalar` in pure Python (the fallback without the compiled step)."""
        return self._step_py(state, control, dt, gust, substeps)

    def step_scalar_reference(self, state, control, dt: float, gust=(0.0, 0.0, 0.0),
                              substeps: int = 1) -> tuple[float, ...]:
        """:meth:`step_scalar` written plainly over :meth:`rhs_scalar` (the generic
        form); slower, kept as the reference the fused step is tested against."""
        y = tuple(state)
        f = self.rhs_scalar
        for _ in range(substeps):
            k1 = f(y, control, gust)
            k2 = f([a + 0.5 * dt * b for a, b in zip(y, k1, strict=True)], control, gust)
            k3 = f([a + 0.5 * dt * b for a, b in zip(y, k2, strict=True)], control, gust)
            k4 = f([a + dt * b for a, b in zip(y, k3, strict=True)], control, gust)
            y = tuple(a + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True))
        return y


@lru_cache(maxsize=64)
def get_model(params: VehicleParams) -> Model:
    """The compiled :class:`Model` for ``params`` (cached: parameters are frozen)."""
    return Model(params)
