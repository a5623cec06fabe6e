"""Native batched vector envs: N WIG envs stepped together by ``Model.step_batch``.

``gymnasium.make_vec("WIGHeight-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns a :class:`WIGVectorEnv` (the ``CartPoleVectorEnv`` pattern): one NumPy state of
shape ``(N, 6)``, one RK4 step for all envs, and the task logic of
:mod:`wig_gym.envs.tasks` on arrays. Sub-env ``i`` has its own ``np.random.Generator``
(``reset(seed=s)`` seeds it with ``s + i``, Gymnasium's convention) which it uses
exactly as a single env would, including on autoreset, so with the same seeds and
actions the vector env is bit-identical to N single envs (``tests/test_env_vector.py``).

Autoreset: ``autoreset_mode="next_step"`` (Gymnasium's default: the step after an
episode ends returns the reset observation with reward 0 and both flags false, and
ignores that env's action), ``"same_step"`` (the reset observation comes in the same
step; the final observation and info are in ``infos["final_obs"]`` /
``infos["final_info"]``, as ``SyncVectorEnv`` does), or ``"disabled"`` (reset ended envs
with ``reset(options={"reset_mask": mask})``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from wig_gym.physics import X113, VehicleParams, get_model

from . import constants as C
from ._pickling import RebuildOnUnpickle
from .core import _DEG, _STEPS_PER_S, WIGEnv, WIGFlareEnv, WIGHeightEnv, WIGThrustAltitudeEnv
from .gusts import (
    N_NOISE,
    TURBULENCE_FIELDS,
    gust_parameters,
    make_discrete_gust,
    make_gust_input,
    make_turbulence,
    tail_lag,
    turbulence_coefficients,
)
from .tasks import ARRAY, Physics, Task, build_evaluator, check_level

_NO_GUST = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])[:, None]  # gust_parameters(None)
_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
          "disabled": AutoresetMode.DISABLED}


def _autoreset_mode(value: object) -> AutoresetMode:
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str) and value.lower() in _MODES:
        return _MODES[value.lower()]
    raise ValueError(f"autoreset_mode must be one of {tuple(_MODES)} or a gymnasium "
                     f"AutoresetMode, got {value!r}")


class WIGVectorEnv(RebuildOnUnpickle, VectorEnv):
    """``num_envs`` copies of a WIG task, stepped as one batch.

    Same arguments as the single env (:class:`~wig_gym.envs.core.WIGEnv` and its
    task subclasses), plus ``num_envs`` (>= 1) and ``autoreset_mode``. Observations
    ``(N, 10)`` float32, actions ``(N, n)`` float32 in [-1, 1] (saturated; NaN/inf raise
    ``ValueError``), rewards float64, flags bool. ``infos`` holds the single env's info
    entries as arrays (with Gymnasium's ``_key`` masks).

    ``reset(seed=..., options=...)`` takes the single env's options (applied to every env
    being reset) plus ``"reset_mask"`` (bool ``(N,)``: reset only those envs); ``seed``
    may be an int (env ``i`` gets ``seed + i``) or a sequence of N ints/None.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10,
                                          "autoreset_mode": AutoresetMode.NEXT_STEP}
    single_env_class: ClassVar[type[WIGEnv]] = WIGEnv
    _UNPICKLED = ("_model", "_eval", "_turb_init", "_turb_step", "_gust_fn", "_inputs",
                  "_noise_flat", "_turb_inits")

    def __init__(self, num_envs: int = 1, *, params: VehicleParams = X113,
                 gust_level: str | None = None, episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None, autoreset_mode: object = "next_step",
                 **task_kwargs: Any) -> None:
        if (isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer))
                or not 1 <= num_envs <= 1 << 22):
            raise ValueError(f"num_envs must be an integer in [1, {1 << 22}], got {num_envs!r}")
        task: Task = self.single_env_class.task_class(**task_kwargs)
        ph = Physics(params, nose_ahead_of_cg_over_c, episode_steps)
        task.configure(ph)
        task.check_starts(ph)
        self._level = check_level("gust_level", task.default_gust_level if gust_level is None
                                  else gust_level)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.num_envs = n = int(num_envs)
        self.task = task
        self.physics = ph
        self.params = params
        self.single_observation_space = gym.spaces.Box(-C.OBS_LIMIT, C.OBS_LIMIT,
                                                       shape=(len(C.OBS_NAMES),),
                                                       dtype=np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(task.action_dim,),
                                                  dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._adim = task.action_dim
        self._lim = params.elevator_limit
        self._lag_m, self._lag_f = tail_lag(params)
        self._ar = np.arange(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        # Per-env state (see WIGEnv for the meaning of each).
        self._y = np.zeros((n, 6))
        self._thr = np.zeros(n)
        self._de = np.zeros(n)
        self._a0 = np.zeros(n)
        self._a1 = np.zeros(n)
        self._t = np.zeros(n, dtype=np.int64)
        self._targets = np.zeros((n, task.n_segments))
        self._h_ref = np.zeros(n)
        self._m = np.zeros((3, n))
        self._tc = np.zeros((len(TURBULENCE_FIELDS), n))
        self._s = np.zeros((N_NOISE, n))
        self._hist = [np.zeros(n) for _ in range(self._lag_m + 2)]
        self._turb_on = np.zeros(n, dtype=bool)
        self._noise = np.zeros((n, C.NOISE_BLOCK_STEPS, N_NOISE))
        self._row0 = np.arange(n) * C.NOISE_BLOCK_STEPS
        self._cur = np.ones(n, dtype=np.intp)
        self._gp = np.zeros((6, n))
        self._gp[5] = 1.0
        self._tcache: dict[str, np.ndarray] = {}
        self._gust_any = False
        self._g = np.zeros((n, 3))
        self._gw = np.zeros(n)
        self._gu = np.zeros(n)
        self._prev_done = np.zeros(n, dtype=bool)
        self._obs = np.zeros((n, len(C.OBS_NAMES)), dtype=np.float32)
        self._flags = np.zeros((4, n), dtype=bool)  # contact, stalled, outside, success
        self._low = np.zeros(n)
        self._vs = np.zeros(n)
        self._started = False
        #: In same-step mode, ``(ids, final_obs, final_info)`` of the envs that ended in
        #: the last step (None if none did); the SB3 adapter reads it.
        self.last_final: tuple[np.ndarray, np.ndarray, dict[str, Any]] | None = None
        self._build()

    # -- construction helpers ------------------------------------------------------------
    def _build(self) -> None:
        # Views and closures: rebuilt after unpickling so that they alias the new arrays.
        self._noise_flat = self._noise.reshape(self.num_envs * C.NOISE_BLOCK_STEPS, N_NOISE)
        self._turb_inits: dict[str, Any] = {}
        self._model = get_model(self.params)
        self._eval = build_evaluator(self.physics, self.task, ARRAY)
        self._turb_init, self._turb_step = make_turbulence(tuple(self._tc))
        self._gust_fn = make_discrete_gust(ARRAY, self.params)
        self._inputs = make_gust_input(ARRAY, self.params)

    # -- reset ---------------------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        opts = dict(options) if options is not None else {}
        mask = opts.pop("reset_mask", None)
        if mask is None:
            ids = self._ar
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},) "
                                 f"with at least one True")
            ids = np.flatnonzero(mask)
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            if seed < 0:
                raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)  # type: ignore[arg-type]
            if len(seeds) != n:
                raise ValueError(f"seed must be None, an int or a sequence of {n} seeds, "
                                 f"got {len(seeds)}")
        if seed is not None:
            super().reset(seed=seeds[0])
        for i in ids.tolist():
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        if mask is None and not self._started:
            self._started = True
        elif not self._started:
            raise RuntimeError("reset() without reset_mask must come first")
        self._reset_envs(ids, opts or None)
        self._prev_done[ids] = False
        return self._obs.copy(), self._infos()

    def _reset_envs(self, ids: np.ndarray, options: Mapping[str, Any] | None,
                    observe: bool = True) -> None:
        """Start new episodes in envs ``ids``, exactly as :meth:`WIGEnv.reset` would.

        Without options (every autoreset) only the random draws loop over envs, each on
        its own generator in the single env's order; the rest is the same generic
        arithmetic on arrays. With options each env goes through the scalar path.
        """
        task, ph = self.task, self.physics
        noise = self._noise
        k = len(ids)
        if options is None:
            level = self._level
            turb = level != "none"
            nu = task.n_uniform
            rows = []
            rngs = self._rngs
            for i in ids.tolist():
                rng = rngs[i]
                rows.append(rng.random(nu))
                if turb:
                    rng.standard_normal(out=noise[i])
            u = np.array(rows)
            if not turb:
                noise[ids] = 0.0  # exact +0.0 gust terms, as the single env's constants
            h0, targets, gamma = task.from_uniform(ARRAY, list(u.T))
            # Starts from the task's ranges were validated at construction (check_starts).
            v, th, thr, de = ph.trim_batch(h0, gamma, check=False)
            zero = np.zeros(k)
            y = np.stack((v, gamma, th, zero, h0 / ph.mu, zero), axis=1)
            self._targets[ids] = np.stack(targets, axis=1)
            tc = np.repeat(self._coefficients(level)[:, None], k, axis=1)
            self._turb_on[ids] = turb
            gp = None
        else:
            eps = []
            levels = []
            for i in ids.tolist():
                rng = self._rngs[i]
                ep = task.sample(rng, ph, options, self._level)
                eps.append(ep)
                levels.append(ep.gust_level)
                if ep.gust_level != "none":
                    rng.standard_normal(out=noise[i])
                else:
                    noise[i] = 0.0
            y = np.array([ep.state for ep in eps])
            ctl = np.array([ep.control for ep in eps])
            thr, de = ctl[:, 0], ctl[:, 1]
            self._targets[ids] = np.array([ep.targets_c for ep in eps])
            tc = np.stack([self._coefficients(lv) for lv in levels], axis=1)
            self._turb_on[ids] = np.array([lv != "none" for lv in levels])
            gp = np.array([gust_parameters(ep.gust, self.params) for ep in eps]).T
            if not np.any(gp[2:4] != 0.0):
                gp = None
        self._y[ids] = y
        self._thr[ids] = thr
        self._de[ids] = de
        self._a0[ids] = 2.0 * thr - 1.0
        self._a1[ids] = de / self._lim
        self._t[ids] = 0
        self._h_ref[ids] = self._targets[ids, 0]
        self._m[:, ids] = 0.0
        self._tc[:, ids] = tc
        e = noise[ids, 0].T
        if options is None:
            init = self._turb_inits.get(self._level)
            if init is None:
                # Float coefficients times array noise: the single env's products.
                init = self._turb_inits[self._level] = make_turbulence(
                    turbulence_coefficients(self.params, self._level))[0]
        else:
            init = make_turbulence(tuple(tc))[0]
        s0, s1, s2, s3, w, u_ = init(e[0], e[1], e[2], e[3])
        self._s[:, ids] = (s0, s1, s2, s3)
        for h in self._hist:
            h[ids] = w
        wt = (1.0 - self._lag_f) * w + self._lag_f * w
        self._cur[ids] = 1
        if gp is None:
            if self._gust_any:
                self._gp[:, ids] = _NO_GUST
                self._gust_any = bool(np.any(self._gp[2:4] != 0.0))
        else:
            self._gp[:, ids] = gp
            dw, dwt, du = self._gust_fn(y[:, 5], *gp)
            w, wt, u_ = w + dw, wt + dwt, u_ + du
            self._gust_any = bool(np.any(self._gp[2:4] != 0.0))
        self._gw[ids] = w
        self._gu[ids] = u_
        ga, gt, ug = self._inputs(y[:, 0], w, wt, u_)
        g = self._g
        g[ids, 0] = ga
        g[ids, 1] = gt
        g[ids, 2] = ug
        if observe:
            self._observe(ids, 0.0)

    def _coefficients(self, level: str) -> np.ndarray:
        c = self._tcache.get(level)
        if c is None:
            c = self._tcache[level] = np.array(turbulence_coefficients(self.params, level))
        return c

    # -- step ----------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, self._adim):
            try:
                a = a.reshape(n, self._adim)
            except ValueError:
                raise ValueError(f"actions must have shape ({n}, {self._adim}), got "
                                 f"{np.shape(actions)}") from None
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite (no NaN/inf); values outside [-1, 1] "
                             "saturate")
        a = np.clip(a, -1.0, 1.0)
        a0 = a[:, 0]
        d0 = a0 - self._a0
        thr = 0.5 * (a0 + 1.0)
        if self._adim == 2:
            a1 = a[:, 1]
            d1 = a1 - self._a1
            da2 = (d0 * d0 + d1 * d1) * 0.125
            self._a1 = a1
            self._de = a1 * self._lim
        else:
            da2 = d0 * d0 * 0.25
        self._a0 = a0
        self._thr = thr
        prev = self._prev_done
        any_prev = bool(prev.any())
        y = self._y = self._model.step_batch(self._y, np.stack((thr, self._de), axis=1),
                                             self.physics.dt_tau, self._g)
        t = self._t = self._t + 1
        if self.task.n_segments > 1:
            self._h_ref = self._targets[self._ar, np.minimum(t // self.task.segment_steps,
                                                             self.task.n_segments - 1)]
        self._advance_gusts(y, prev if any_prev else None)
        infos: dict[str, Any] = {}
        self.last_final = None
        mode = self.autoreset_mode
        if mode == AutoresetMode.NEXT_STEP and any_prev:
            # Start the new episodes first, so that one evaluation over all envs gives
            # their reset observations too; then undo what a reset does not report.
            ids = np.flatnonzero(prev)
            self._reset_envs(ids, None, observe=False)
            self._observe(None, da2)
            self._rew[ids] = 0.0
            self._term[ids] = False
            self._trunc[ids] = False
            self._flags[3, ids] = False
            self._m[:, ids] = 0.0
        else:
            self._observe(None, da2)
        rew, term, trunc = self._rew, self._term, self._trunc
        if mode == AutoresetMode.SAME_STEP:
            done = term | trunc
            if done.any():
                ids = np.flatnonzero(done)
                final_obs = np.full(n, None, dtype=object)
                for i in ids.tolist():
                    final_obs[i] = self._obs[i].copy()
                final_info = self._infos()
                for k in list(final_info):
                    if k.startswith("_"):
                        final_info[k] = done.copy()
                self.last_final = (ids, self._obs[ids], final_info)
                self._reset_envs(ids, None)
                infos["final_obs"] = final_obs
                infos["_final_obs"] = done.copy()
                infos["final_info"] = final_info
                infos["_final_info"] = done.copy()
        else:
            self._prev_done = term | trunc
        infos.update(self._infos())
        return self._obs.copy(), rew, term, trunc, infos

    def _advance_gusts(self, y: np.ndarray, skip: np.ndarray | None) -> None:
        """The gust input for the coming step (as :meth:`WIGEnv.step`, on arrays)."""
        b = C.NOISE_BLOCK_STEPS
        cur = self._cur
        need = (cur == b) & self._turb_on
        if skip is not None:
            # Envs about to be reset must not draw: their single twin resets instead.
            need &= ~skip
        if need.any():
            noise = self._noise
            rngs = self._rngs
            for i in np.flatnonzero(need).tolist():
                rngs[i].standard_normal(out=noise[i])
            cur[need] = 0
        e = self._noise_flat.take(self._row0 + np.minimum(cur, b - 1), axis=0).T.copy()
        cur += 1
        sv = self._s
        s0, s1, s2, s3, w, u = self._turb_step(sv[0], sv[1], sv[2], sv[3], e[0], e[1], e[2],
                                                e[3])
        sv[0], sv[1], sv[2], sv[3] = s0, s1, s2, s3
        hist = self._hist = [w, *self._hist[:-1]]
        m = self._lag_m
        wt = (1.0 - self._lag_f) * hist[m] + self._lag_f * hist[m + 1]
        if self._gust_any:
            dw, dwt, du = self._gust_fn(y[:, 5], *self._gp)
            w, wt, u = w + dw, wt + dwt, u + du
        self._gw = w
        self._gu = u
        g = self._g
        g[:, 0], g[:, 1], g[:, 2] = self._inputs(y[:, 0], w, wt, u)

    def _observe(self, ids: np.ndarray | None, da2: np.ndarray | float) -> None:
        """Evaluate the task on all envs (``ids is None``) or on ``ids``."""
        if ids is None:
            yt = self._y.T
            m = self._m
            g = self._g
            args = (yt[0], yt[1], yt[2], yt[3], yt[4], self._thr, self._de, da2, self._h_ref,
                    self._t, m[0], m[1], m[2], g[:, 0], g[:, 2])
        else:
            yt = self._y[ids].T
            args = (yt[0], yt[1], yt[2], yt[3], yt[4], self._thr[ids], self._de[ids], da2,
                    self._h_ref[ids], self._t[ids], self._m[0, ids], self._m[1, ids],
                    self._m[2, ids], self._g[ids, 0], self._g[ids, 2])
        (o, r, term, trunc, contact, stalled, outside, success, m0, m1, m2,
         low) = self._eval(*args)
        # Casting first and clipping in float32 equals clipping first (the rounding is
        # monotonic and +-OBS_LIMIT are exact in float32), as the single env does.
        a = np.array(o, dtype=np.float32)
        np.clip(a, -C.OBS_LIMIT, C.OBS_LIMIT, out=a)
        if ids is None:
            self._obs = np.ascontiguousarray(a.T)
            self._rew = r
            self._term = term
            self._trunc = trunc
            self._m = np.array((m0, m1, m2))
            self._flags = np.array((contact, stalled, outside, success))
            self._low = low
            self._vs = o[7]
        else:
            self._obs[ids] = a.T
            self._low[ids] = low
            self._vs[ids] = o[7]
            fl = self._flags
            fl[0, ids] = contact
            fl[1, ids] = stalled
            fl[2, ids] = outside
            fl[3, ids] = False

    def _infos(self) -> dict[str, Any]:
        ph = self.physics
        chord = ph.chord
        yt = self._y.T
        v, gam, th, q, z = yt[0], yt[1], yt[2], yt[3], yt[4]
        h = z * ph.mu
        info: dict[str, Any] = {
            "t_s": self._t / _STEPS_PER_S,
            "downrange_m": yt[5] * ph.s_n,
            "height_m": h * chord,
            "target_height_m": self._h_ref * chord,
            "height_error_m": (h - self._h_ref) * chord,
            "clearance_m": self._low * chord,
            "speed_mps": v * ph.v_n,
            "flight_path_deg": gam * _DEG,
            "pitch_deg": th * _DEG,
            "alpha_deg": (th - gam) * _DEG,
            "pitch_rate_dps": q * (_DEG / ph.t_n),
            "vertical_speed_mps": self._vs * chord,
            "throttle": self._thr.copy(),
            "elevator_deg": self._de * _DEG,
            "gust_w_mps": self._gw.copy(),
            "gust_u_mps": self._gu.copy(),
            "surface_contact": self._flags[0].copy(),
            "stalled": self._flags[1].copy(),
            "envelope_exceeded": self._flags[2].copy(),
            "success": self._flags[3].copy(),
        }
        # Copies: the memory rows are overwritten in place by resets.
        info.update({k: np.array(v_) for k, v_ in
                     self.task.memory_info(self._m[0], self._m[1], self._m[2]).items()})
        mask = np.ones(self.num_envs, dtype=bool)
        for k in list(info):
            info["_" + k] = mask
        return info

    # -- misc ----------------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        try:
            from . import rendering  # optional: written separately, needs pygame
        except ImportError as exc:
            raise RuntimeError("wig_gym.envs.rendering is not available") from exc
        frames = []
        ph = self.physics
        for i in range(self.num_envs):
            v, gam, th, _q, z, _x = self._y[i].tolist()
            view = {
                "t_s": float(self._t[i]) / _STEPS_PER_S, "height_m": z * ph.mu * ph.chord,
                "target_height_m": float(self._h_ref[i]) * ph.chord,
                "pitch_deg": th * _DEG, "alpha_deg": (th - gam) * _DEG,
                "flight_path_deg": gam * _DEG, "speed_mps": v * ph.v_n,
                "chord_m": ph.chord, "trailing_edge_behind_cg_m": ph.te_c * ph.chord,
                "nose_ahead_of_cg_m": ph.nose_c * ph.chord,
                "transition_band_m": (C.TRANSITION_BAND_C[0] * ph.chord,
                                      C.TRANSITION_BAND_C[1] * ph.chord),
                "gust_w_mps": float(self._gw[i]), "gust_u_mps": float(self._gu[i]),
                "history_t_s": [], "history_h_m": [],
                "throttle": float(self._thr[i]), "elevator_deg": float(self._de[i]) * _DEG,
                "title": self.task.env_id,
            }
            frames.append(rendering.render_frame(view, 600, 400))
        return tuple(frames)


class WIGHeightVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.core.WIGHeightEnv`."""

    single_env_class = WIGHeightEnv


class WIGFlareVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.core.WIGFlareEnv`."""

    single_env_class = WIGFlareEnv


class WIGThrustAltitudeVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.core.WIGThrustAltitudeEnv`."""

    single_env_class = WIGThrustAltitudeEnv


VECTOR_ENV_CLASSES: dict[str, type[WIGVectorEnv]] = {
    cls.single_env_class.task_class.env_id: cls
    for cls in (WIGHeightVectorEnv, WIGFlareVectorEnv, WIGThrustAltitudeVectorEnv)
}
