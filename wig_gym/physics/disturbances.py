"""Atmospheric disturbances batched over envs: discrete gusts and Dryden turbulence.

The equations of motion (:mod:`wig_gym.physics.dynamics`) take, per step, the
input ``gust = (alpha_gust_wing, alpha_gust_tail, u_gust)`` of shape ``(N, 3)``:
gust angles of attack (rad, ``w_g / V``; positive ``w_g`` is *upward* air, which
raises the angle of attack) at the wing now and at the tail after the tail delay,
and the headwind ``u_gust`` in units of ``v_n`` (added to the airspeed). This
module produces that input. It is held constant over one control step
(zero-order hold), so everything here is sampled once per env step of ``dt_s``.

Three models, combined additively by :class:`Disturbances`:

* **Triangular gust** (the gust note's Eq. 1): ``alpha_g(t) = a (r(t) - 2 r(t - T_I)
  + r(t - 2 T_I))`` with the ramp ``r(t) = max(t, 0)``. Modelled as a *frozen spatial
  profile* of vertical gust velocity (a tent of half-width ``L = V T_I``) that the
  craft flies through, so the wing meets it at its c.g. position ``x`` and the tail
  at ``x - l_t`` (the delay ``T = l_t / V`` of the note's Eq. 3, exact at constant
  speed). :func:`triangular_gust_from_note` converts the note's ``(a, T_I)``.
* **1-cosine discrete gust** (CS-25.341 shape): ``U(s) = (U_ds/2)(1 - cos(pi s/H))``
  for ``0 <= s <= 2H``, vertical by default or horizontal (headwind).
* **Dryden continuous turbulence**, MIL-F-8785C low-altitude form, vertical ``w``
  and (optionally) longitudinal ``u``; see :class:`DrydenDiscrete`.

Every formula is the one writing the envs run, on the NUMPY backend: the gust shapes
and the discrete gusts of :mod:`wig_gym.physics.gusts` (``gust_shape``,
``discrete_gust``), its tail delay line (``tail_delay``) and gust input
(``gust_input``), and the Dryden design and per-step update of
:mod:`wig_gym.physics.turbulence` (``DrydenDiscrete``, ``filter_coefficients``,
``dryden_init``, ``dryden_step``). This module adds only the batching: gust slots per
env, the ring buffer of the tail delay, per-env noise and partial resets. The design's
names (``LEVELS``, ``DrydenDiscrete``, ``dryden_scales``, ...) and the gust kinds are
re-exported here.

Positions are in the note's length unit ``s_n`` (like the state's ``x``); gust
amplitudes in m/s, gust widths in metres (as in the regulations).

Determinism: all randomness enters as standard normals of shape
``(N, noise_dim)`` passed by the caller, or drawn from one
:class:`numpy.random.Generator` per env (:class:`PerEnvNoise`, used when
:meth:`Disturbances.reset` is given ``rngs``). The per-step arithmetic is
elementwise over envs (no BLAS matrix products, no reductions across envs), so a batch
of ``N`` envs is bit-identical to ``N`` batches of one with the same noise.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import fields
from types import SimpleNamespace

import numpy as np

from . import gusts as _gusts
from . import turbulence as _turb
from .backend import NUMPY
from .gusts import (
    GUST_COMPONENTS,
    GUST_KINDS,
    GustParameters,
)
from .params import VehicleParams
from .turbulence import (
    FT,
    H_MAX_FT,
    H_MIN_FT,
    KT,
    LEVELS,
    W20_KT,
    DrydenDiscrete,
    DrydenScales,
    _finite,
    dryden_psd,
    dryden_scales,
    filter_coefficients,
    filter_slots,
    span_averaged_w_variance,
    span_filter_time_constant,
    van_loan,
)
from .turbulence import _psd_factor as _psd_factor
from .validate import check_choice, check_int

__all__ = [
    "FT", "GUST_COMPONENTS", "GUST_KINDS", "H_MAX_FT", "H_MIN_FT", "KT", "LEVELS", "W20_KT",
    "Disturbances", "DrydenDiscrete", "DrydenScales", "PerEnvNoise", "dryden_psd",
    "dryden_scales", "one_minus_cosine_profile", "span_averaged_w_variance",
    "span_filter_time_constant", "triangular_gust_from_note", "triangular_profile",
    "van_loan",
]


# -- validation ------------------------------------------------------------------------------
def _finite_array(name: str, value, shape: tuple[int, ...] | None = None, *,
                  positive: bool = False) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if shape is not None and a.shape != shape:
        try:
            a = np.broadcast_to(a, shape)
        except ValueError:
            raise ValueError(f"{name} must have shape {shape}, got {a.shape}") from None
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite (no NaN/inf)")
    if positive and not (a > 0).all():
        raise ValueError(f"{name} must be > 0, in (0, inf)")
    return a



# -- discrete gust shapes ----------------------------------------------------------------------
def _profile(s, name: str, width: float, kt: float, kc: float) -> np.ndarray:
    """:func:`~wig_gym.physics.gusts.gust_shape` of weights ``(kt, kc)`` at ``s / width``."""
    w = _finite(name, width, 0.0, math.inf, lo_open=True)
    return _gusts.gust_shape(NUMPY, np.asarray(s, dtype=float) / w, kt, kc)


def triangular_profile(s, half_width: float) -> np.ndarray:
    """Triangular gust shape of Eq. 1 in space, peak 1.

    ``(r(s) - 2 r(s - L) + r(s - 2L)) / L`` with ``r = max(., 0)``: rises linearly
    from 0 at ``s = 0`` to 1 at ``s = L``, back to 0 at ``2L`` and 0 outside.
    ``s`` is the distance into the gust (any length unit, array-like), ``half_width``
    ``L`` > 0 in the same unit.
    """
    return _profile(s, "half_width", half_width, 1.0, 0.0)


def one_minus_cosine_profile(s, gradient_distance: float) -> np.ndarray:
    """1-cosine gust shape (CS-25.341), peak 1 at ``s = H``, zero outside ``[0, 2H]``;
    ``s`` into the gust and the gradient distance ``H`` > 0 in the same unit."""
    return _profile(s, "gradient_distance", gradient_distance, 0.0, 1.0)


def triangular_gust_from_note(a: float, t_i: float, speed_nd: float,
                              params: VehicleParams) -> tuple[float, float]:
    """Convert the note's triangular gust ``(a, T_I)`` into its frozen spatial form.

    The note gives the gust angle of attack in time, ``alpha_g(tau) = a (r(tau) -
    2 r(tau - T_I) + r(tau - 2 T_I))``, peak ``a T_I``, for a craft at speed ``V``.
    The same air, frozen in space, is a tent of vertical velocity of peak
    ``w = a T_I V`` and half-width ``L = V T_I``.

    Args:
        a: slope of ``alpha_g`` per unit nondimensional time ``tau`` (rad per tau;
            may be negative for a downdraft).
        t_i: ``T_I``, nondimensional time to cross the half-width (tau), > 0.
        speed_nd: the craft's speed ``V/v_n`` at which the note's gust is defined, > 0.
        params: vehicle (for ``v_n`` and ``s_n``).

    Returns:
        ``(amplitude_mps, half_width_m)`` for :meth:`Disturbances.schedule_gust`
        with ``kind="triangular"``.
    """
    a = _finite("a", a)
    t_i = _finite("t_i", t_i, 0.0, math.inf, lo_open=True)
    v = _finite("speed_nd", speed_nd, 0.0, math.inf, lo_open=True)
    return a * t_i * v * params.v_n, v * t_i * params.s_n


# -- noise -----------------------------------------------------------------------------------
class PerEnvNoise:
    """Standard-normal rows from one :class:`numpy.random.Generator` per env.

    Each env draws blocks of ``block_steps`` rows of ``dim`` normals from its own
    generator (``rng.standard_normal((block_steps, dim))``), so env ``i``'s stream
    depends only on its generator: a batch with generators seeded ``s_0..s_{N-1}``
    gives bit-identically the rows of ``N`` single-env instances with the same seeds.
    Refills loop over the (few) envs whose block ran out, once per ``block_steps``
    steps per env; the per-step path is one gather.

    Memory: ``n_envs * block_steps * dim * 8`` bytes (12 MiB for 4096 x 128 x 3). Drawing the
    normals costs about 12 ns each, i.e. ~150 us per step for 4096 envs x 3.
    """

    def __init__(self, n_envs: int, dim: int, block_steps: int = 128) -> None:
        self.n_envs = check_int("n_envs", n_envs, 1, 1 << 24)
        self.dim = check_int("dim", dim, 1, 64)
        self.block_steps = check_int("block_steps", block_steps, 1, 1 << 20)
        self._buf = np.zeros((self.n_envs * self.block_steps, self.dim))
        self._cursor = np.zeros(self.n_envs, dtype=np.intp)
        self._base = np.arange(self.n_envs, dtype=np.intp) * self.block_steps
        self._flat = np.empty(self.n_envs, dtype=np.intp)
        self._rows = np.empty((self.n_envs, self.dim))
        self._gens: list[np.random.Generator | None] = [None] * self.n_envs
        self._n_ready = 0

    @property
    def ready(self) -> bool:
        """Whether every env has a generator."""
        return self._n_ready == self.n_envs

    def _refill(self, i: int) -> None:
        b = self.block_steps
        self._gens[i].standard_normal(out=self._buf[i * b:(i + 1) * b])
        self._cursor[i] = 0

    def seed(self, env_ids: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Install one generator per env in ``env_ids`` and draw its first block."""
        if len(rngs) != len(env_ids):
            raise ValueError(f"rngs must have one Generator per reset env ({len(env_ids)}), "
                             f"got {len(rngs)}")
        for i, rng in zip(env_ids, rngs, strict=True):
            if not isinstance(rng, np.random.Generator):
                raise ValueError(f"rngs must contain numpy.random.Generator, got {type(rng)}")
            if self._gens[int(i)] is None:
                self._n_ready += 1
            self._gens[int(i)] = rng
            self._refill(int(i))

    def draw_rows(self, env_ids: np.ndarray) -> np.ndarray:
        """Next row of each env in ``env_ids`` (only those envs advance), ``(len, dim)``."""
        out = np.empty((len(env_ids), self.dim))
        for j, i in enumerate(env_ids):
            i = int(i)
            if self._gens[i] is None:
                raise RuntimeError(f"env {i} has no generator: reset it with rngs")
            out[j] = self._buf[self._base[i] + self._cursor[i]]
            self._cursor[i] += 1
            if self._cursor[i] == self.block_steps:
                self._refill(i)
        return out

    def next(self) -> np.ndarray:
        """The next row of every env, ``(n_envs, dim)``; a buffer reused by the next call."""
        if not self.ready:
            raise RuntimeError("every env needs a generator: reset all envs with rngs, "
                               "or pass noise to step()")
        np.add(self._base, self._cursor, out=self._flat)
        np.take(self._buf, self._flat, axis=0, out=self._rows)
        self._cursor += 1
        full = np.flatnonzero(self._cursor == self.block_steps)
        for i in full:
            self._refill(int(i))
        return self._rows



# -- combined model --------------------------------------------------------------------------
class Disturbances:
    """Discrete gusts plus Dryden turbulence for ``n_envs`` envs, as the model's gust input.

    Per env step (every ``dt_s`` seconds) call :meth:`step` with the envs' downrange
    positions ``x`` (units ``s_n``, the state's ``x``) and speeds ``v`` (units ``v_n``,
    the state's ``v``); it returns the ``(N, 3)`` input ``(alpha_gust_wing,
    alpha_gust_tail, u_gust)`` for the *coming* step, to be held over it.

    * Discrete gusts are frozen in space: the wing (c.g.) samples them at ``x``, the
      tail at ``x - l_t/s_n`` (``l_t = tail_arm_over_c * chord``), so the tail delay is
      exactly ``l_t / V`` at constant speed and follows the real speed otherwise.
      Horizontal gusts are headwinds at the c.g.
    * Turbulence is a function of time (frozen turbulence at the constant reference
      speed ``speed_ref_mps``, default the reference trim ``v_ref * v_n``): its time
      scales ``L/V`` are fixed at construction, as are its scale lengths (at
      ``scale_height_m``, default 0, i.e. the 10 ft clamp, which covers WIG flight
      below 3 m). The tail sees the wing's turbulent ``w`` delayed by
      ``T = l_t / speed_ref``, linearly interpolated from a short ring buffer of the
      per-step samples (after a reset the history is filled with the initial value).
    * ``alpha = w / V_air`` (small angles) with ``V_air = v + u_gust``, the airspeed
      the equations of motion use; ``u_gust = u / v_n`` (positive = headwind).

    Randomness: turbulence consumes ``noise_dim`` standard normals per env per step
    (0 with ``level="none"``), passed to :meth:`step` as ``noise`` of shape
    ``(N, noise_dim)``, or, with ``noise=None``, taken from per-env generators given
    to :meth:`reset` (``rngs``; see :class:`PerEnvNoise`). Same noise -> bit-identical
    output, and rows of a batch are independent of the other rows.

    The returned arrays are internal buffers, overwritten by the next :meth:`step`:
    copy them to keep them.

    Args:
        params: the vehicle.
        n_envs: number of envs ``N`` >= 1.
        dt_s: env step in seconds, in (0, 60].
        level: turbulence level, one of :data:`LEVELS`.
        longitudinal: include the Dryden ``u`` component (headwind).
        scale_height_m: height (m, [0, 304.8]) for the Dryden scales, clamped to >= 10 ft.
        span_m: wing span (m) for the span-averaging filter of the vertical turbulence
            (:class:`DrydenDiscrete`); 0 (default) = point gust. The tail sees the
            span-averaged ``w`` delayed.
        speed_ref_mps: reference airspeed for turbulence time scales and the tail delay
            of turbulence; default ``params.v_ref * params.v_n``.
        max_gusts: discrete gusts that can be pending per env at once.
        noise_block: rows pre-drawn per env by the generator convenience.
    """

    def __init__(self, params: VehicleParams, n_envs: int, dt_s: float, level: str = "none",
                 *, longitudinal: bool = True, scale_height_m: float = 0.0,
                 speed_ref_mps: float | None = None, max_gusts: int = 4,
                 noise_block: int = 128, span_m: float = 0.0) -> None:
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a VehicleParams, got {type(params)}")
        self.params = params
        self.n_envs = n = check_int("n_envs", n_envs, 1, 1 << 24)
        self.dt_s = _finite("dt_s", dt_s, 0.0, 60.0, lo_open=True)
        self.level = check_choice("level", level, LEVELS)
        self.max_gusts = check_int("max_gusts", max_gusts, 1, 64)
        v_ref = params.v_ref * params.v_n if speed_ref_mps is None else speed_ref_mps
        self.speed_ref_mps = _finite("speed_ref_mps", v_ref, 0.0, math.inf, lo_open=True)
        self._v_n = params.v_n
        self._s_n = params.s_n
        self._tail_nd = params.tail_arm_over_c * params.chord / params.s_n
        self.tail_delay_s = params.tail_arm_over_c * params.chord / self.speed_ref_mps

        # Turbulence.
        self.scale_height_m = _finite("scale_height_m", scale_height_m, 0.0, H_MAX_FT * FT)
        self.span_m = _finite("span_m", span_m, 0.0, math.inf)
        self.turbulence: DrydenDiscrete | None = None
        k = 0
        if level != "none":
            self.turbulence = DrydenDiscrete.build(level, self.speed_ref_mps, self.dt_s,
                                                   self.scale_height_m, bool(longitudinal),
                                                   span_m=self.span_m)
            k = self.turbulence.k
        self.noise_dim = k
        # The filter state in the named layout of turbulence.dryden_step, and the outputs
        # (w, u) of the current state: the turbulence of the next step.
        self._s = [np.zeros(n) for _ in range(4)]
        self._w = np.zeros(n)
        self._u = np.zeros(n)
        self._zeros = np.zeros(n)
        if k:
            self._coef = filter_coefficients(self.turbulence)
            # The noise column of each slot s0..s3 (None: a slot without noise of its own).
            cols: list[int | None] = [None] * 4
            for j, slot in enumerate(filter_slots(self.turbulence)):
                cols[slot] = j
            self._cols = tuple(cols)
            # The tail delay line: gusts.tail_delay at this speed_ref_mps (gusts.tail_lag
            # is the same split at the vehicle's v_ref).
            lag = self.tail_delay_s / self.dt_s
            self._lag_m = math.floor(lag)
            self._lag_f = lag - self._lag_m
            self._hist = np.zeros((self._lag_m + 2, n))
            self._ptr = 0
            self._noise = PerEnvNoise(n, k, noise_block)

        # Discrete gusts: slots (G, N) of the fields of gusts.GustParameters (shape weights
        # gust_kt/gust_kc, amplitudes, leading edge, 1 / half-width). Inactive slots keep
        # zero amplitudes, so they add exact zeros.
        g = self.max_gusts
        blank = GustParameters()
        self._g = {f.name: np.full((g, n), getattr(blank, f.name)) for f in fields(blank)}
        self._g_active = np.zeros((g, n), dtype=bool)
        self._any_gust = False

        self._last_x = np.zeros(n)
        self._vel = np.zeros((n, 3))
        self._out = np.zeros((n, 3))

    # -- helpers ---------------------------------------------------------------------------
    def _env_ids(self, env_ids) -> np.ndarray:
        n = self.n_envs
        if env_ids is None:
            return np.arange(n)
        a = np.asarray(env_ids)
        if a.dtype == bool:
            if a.shape != (n,):
                raise ValueError(f"env_ids as a mask must have shape ({n},), got {a.shape}")
            return np.flatnonzero(a)
        a = np.atleast_1d(a)
        if a.ndim != 1 or not np.issubdtype(a.dtype, np.integer):
            raise ValueError("env_ids must be None, an int, a sequence of ints or a bool mask")
        if a.size and (a.min() < 0 or a.max() >= n):
            raise ValueError(f"env_ids must lie in [0, {n - 1}], got {a.tolist()}")
        if np.unique(a).size != a.size:
            raise ValueError(f"env_ids must not repeat, got {a.tolist()}")
        return a.astype(np.intp)

    def _per_env(self, name: str, value, ids: np.ndarray) -> np.ndarray:
        """``value`` for the envs ``ids``: a scalar, one per id, or a full ``(N,)`` array."""
        a = np.asarray(value, dtype=float)
        if a.ndim == 1 and a.shape[0] == self.n_envs and ids.size != self.n_envs:
            a = a[ids]
        return np.array(_finite_array(name, a, (ids.size,)))

    # -- public API ------------------------------------------------------------------------
    def reset(self, env_ids=None, x_nd=0.0, *, rngs: Sequence[np.random.Generator] | None = None,
              init_noise=None) -> None:
        """Reset the envs ``env_ids`` (None = all, int, ints or a bool mask of shape ``(N,)``).

        Clears their pending gusts and restarts their turbulence. The turbulence state
        is drawn from its stationary distribution using ``noise_dim`` standard normals
        per env: from ``rngs`` (one Generator per reset env, installed for later
        ``step(noise=None)`` calls too), or from ``init_noise`` ``(len(env_ids),
        noise_dim)``; with neither, it starts from zero (turbulence builds up within
        a few ``L/V``).

        Args:
            env_ids: which envs.
            x_nd: their downrange positions (units ``s_n``): scalar, one per env reset,
                or an ``(N,)`` array (reset rows picked).
            rngs: per-env generators, in the order of ``env_ids``.
            init_noise: explicit standard normals for the stationary start.
        """
        ids = self._env_ids(env_ids)
        self._last_x[ids] = self._per_env("x_nd", x_nd, ids)
        self._clear(ids)
        self._vel[ids] = 0.0
        self._out[ids] = 0.0
        k = self.noise_dim
        if not k:
            if rngs is not None and len(rngs) != ids.size:
                raise ValueError(f"rngs must have one Generator per reset env ({ids.size}), "
                                 f"got {len(rngs)}")
            return
        if rngs is not None and init_noise is not None:
            raise ValueError("pass rngs or init_noise, not both")
        if rngs is not None:
            self._noise.seed(ids, list(rngs))
            e = self._noise.draw_rows(ids)
        elif init_noise is not None:
            e = _finite_array("init_noise", init_noise)
            if e.shape != (ids.size, k):
                raise ValueError(f"init_noise must have shape ({ids.size}, {k}), got {e.shape}")
        else:
            e = None
        if e is None:
            for s in self._s:
                s[ids] = 0.0
            self._w[ids] = 0.0
            self._u[ids] = 0.0
        else:
            *s, w, u = _turb.dryden_init(NUMPY, self._coef, *self._noise_slots(e))
            for dst, src in zip(self._s, s, strict=True):
                dst[ids] = src
            self._w[ids] = w
            self._u[ids] = u
        self._hist[:, ids] = self._w[ids]

    def schedule_gust(self, env_ids, kind: str, amplitude_mps, half_width_m, *,
                      start_x_nd=None, start_delay_s=None,
                      component: str = "vertical") -> None:
        """Schedule a discrete gust in each env of ``env_ids``.

        Args:
            env_ids: int, ints or a bool mask.
            kind: ``"triangular"`` (Eq. 1 of the gust note; see
                :func:`triangular_gust_from_note`) or ``"1-cosine"`` (CS-25.341).
            amplitude_mps: peak gust velocity (m/s; ``U_ds`` for 1-cosine); positive is
                upward (vertical) or a headwind (horizontal). Scalar or one per env.
            half_width_m: half the gust length in metres, > 0: ``L = V T_I`` (triangular),
                the gradient distance ``H`` (1-cosine). Scalar or one per env.
            start_x_nd: downrange position (units ``s_n``) of the gust's leading edge;
                the wing enters it when ``x`` reaches it.
            start_delay_s: alternatively, the leading edge is placed
                ``start_delay_s * speed_ref_mps`` metres ahead of the env's last known
                position (last ``step``/``reset``), i.e. met after about that many seconds.
            component: ``"vertical"`` or ``"horizontal"`` (headwind, at the c.g.).
        """
        ids = self._env_ids(env_ids)
        check_choice("kind", kind, GUST_KINDS)
        check_choice("component", component, GUST_COMPONENTS)
        if (start_x_nd is None) == (start_delay_s is None):
            raise ValueError("give exactly one of start_x_nd or start_delay_s")
        amp = self._per_env("amplitude_mps", amplitude_mps, ids)
        width = self._per_env("half_width_m", half_width_m, ids)
        if not (width > 0).all():
            raise ValueError(f"half_width_m must be > 0, in (0, inf), got {width.tolist()}")
        if start_x_nd is not None:
            start = self._per_env("start_x_nd", start_x_nd, ids)
        else:
            delay = self._per_env("start_delay_s", start_delay_s, ids)
            if (delay < 0).any():
                raise ValueError(f"start_delay_s must be >= 0, in [0, inf), got {delay.tolist()}")
            start = self._last_x[ids] + delay * (self.speed_ref_mps / self._s_n)
        free = ~self._g_active[:, ids]
        if not free.any(axis=0).all():
            raise ValueError(f"max_gusts={self.max_gusts} pending gusts per env exceeded")
        slot = np.argmax(free, axis=0)
        horizontal = component == "horizontal"
        g = self._g
        self._g_active[slot, ids] = True
        g["gust_kt"][slot, ids] = 1.0 if kind == "triangular" else 0.0
        g["gust_kc"][slot, ids] = 1.0 if kind == "1-cosine" else 0.0
        g["gust_amp_v"][slot, ids] = 0.0 if horizontal else amp
        g["gust_amp_h"][slot, ids] = amp if horizontal else 0.0
        g["gust_x0"][slot, ids] = start
        g["gust_inv_l"][slot, ids] = self._s_n / width
        self._any_gust = True

    def clear_gusts(self, env_ids=None) -> None:
        """Cancel the pending discrete gusts of ``env_ids`` (None = all)."""
        self._clear(self._env_ids(env_ids))

    def _clear(self, ids: np.ndarray) -> None:
        self._g_active[:, ids] = False
        self._g["gust_amp_v"][:, ids] = 0.0
        self._g["gust_amp_h"][:, ids] = 0.0
        self._any_gust = bool(self._g_active.any())

    def _noise_slots(self, e: np.ndarray) -> list:
        """The four normals of dryden_init/dryden_step from the ``noise_dim`` columns of
        ``e``: 0.0 for a slot without noise of its own (its coefficients are zero)."""
        return [0.0 if j is None else e[:, j] for j in self._cols]

    def _hist_row(self, i) -> np.ndarray:
        return self._hist[int(i)]

    def step(self, x_nd, speed_nd, noise=None) -> np.ndarray:
        """The model's gust input for the coming step, ``(N, 3)``.

        Args:
            x_nd: downrange positions ``x / s_n`` of the c.g., shape ``(N,)``.
            speed_nd: speeds ``V / v_n`` (the state's ``v``), shape ``(N,)``.
            noise: standard normals ``(N, noise_dim)`` for the turbulence update, or
                None to use the generators given to :meth:`reset`. Ignored (may be
                None) when ``noise_dim == 0``.

        Returns:
            ``(alpha_gust_wing, alpha_gust_tail, u_gust)`` per env (rad, rad, ``/v_n``);
            an internal buffer. The gust velocities in m/s are in
            :attr:`gust_velocities_mps`.
        """
        n = self.n_envs
        x = np.asarray(x_nd, dtype=float)
        v = np.asarray(speed_nd, dtype=float)
        if x.shape != (n,) or not np.isfinite(x).all():
            raise ValueError(f"x_nd must be a finite array of shape ({n},)")
        if v.shape != (n,) or not np.isfinite(v).all():
            raise ValueError(f"speed_nd must be a finite array of shape ({n},)")
        self._last_x[:] = x

        k = self.noise_dim
        if k:
            if noise is None:
                e = self._noise.next()
            else:
                e = np.asarray(noise, dtype=float)
                if e.shape != (n, k) or not np.isfinite(e).all():
                    raise ValueError(f"noise must be a finite array of shape ({n}, {k})")
            # The outputs of the current state, the wing's into the tail delay line.
            w_wing, u = self._w, self._u
            hist = self._hist
            hlen = hist.shape[0]
            p = self._ptr + 1
            self._ptr = p = p - hlen if p >= hlen else p
            hist[p] = w_wing
            w_tail = _gusts.tail_delay(NUMPY, self._hist_row, p, hlen, self._lag_m,
                                1.0 - self._lag_f, self._lag_f)
            # The state update s <- Phi s + F e (the outputs of the new state: next step's).
            *self._s, self._w, self._u = _turb.dryden_step(NUMPY, self._coef, *self._s,
                                                     *self._noise_slots(e))
        else:
            w_wing = w_tail = u = self._zeros

        if self._any_gust:
            # Slots fill from 0, so only the prefix up to the last slot in use matters.
            r = int(np.flatnonzero(self._g_active.any(axis=1))[-1]) + 1
            g = SimpleNamespace(**{name: a[:r] for name, a in self._g.items()})
            dw, dwt, du = _gusts.discrete_gust(NUMPY, g, x, self._tail_nd)  # (r, N) each
            for gi in range(r):
                w_wing = w_wing + dw[gi]
                w_tail = w_tail + dwt[gi]
                u = u + du[gi]
            # A gust is done once the tail is past its trailing edge (its shape there is 0).
            act = self._g_active[:r]
            done = act & ((x - g.gust_x0) * g.gust_inv_l - self._tail_nd * g.gust_inv_l > 2.0)
            if done.any():
                act &= ~done
                g.gust_amp_v[done] = 0.0
                g.gust_amp_h[done] = 0.0
                self._any_gust = bool(self._g_active.any())

        vel, out = self._vel, self._out
        vel[:, 0] = w_wing
        vel[:, 1] = w_tail
        vel[:, 2] = u
        out[:, 0], out[:, 1], out[:, 2] = _gusts.gust_input(NUMPY, v, w_wing, w_tail, u, self._v_n,
                                                     1.0 / self._v_n)
        return out

    @property
    def gust_velocities_mps(self) -> np.ndarray:
        """``(N, 3)``: vertical gust at the wing, at the tail (m/s, up positive) and
        headwind (m/s), as used by the last :meth:`step` (an internal buffer)."""
        return self._vel
