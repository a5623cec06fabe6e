"""Single (non-vector) WIG environments: thin Gymnasium wrappers around the physics core.

Each step is one RK4 step of :meth:`wig_gym.physics.Model.step_scalar` on Python floats
(0.1 s, 10 Hz control; the compiled step where it was built, else pure Python, same bits),
the gust input from :mod:`wig_gym.envs.gusts`, and the task's observation, reward and
termination from :func:`wig_gym.envs.tasks.build_evaluator`, the same generic code the
vector env (:mod:`wig_gym.envs.vector`) runs on arrays. See ``docs/envs.md`` and the class
docstrings for the full specification.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wig_gym.physics import X113, VehicleParams, get_model

from . import constants as C
from ._pickling import RebuildOnUnpickle
from .gusts import (
    N_NOISE,
    N_STEP_FIELDS,
    gust_parameters,
    make_discrete_gust,
    make_gust_input,
    make_turbulence,
    tail_lag,
    turbulence_coefficients,
)
from .tasks import (
    FLOAT,
    Episode,
    FlareTask,
    HeightTask,
    Physics,
    Task,
    ThrustAltitudeTask,
    build_evaluator,
    check_level,
)

_DEG = 180.0 / math.pi
_STEPS_PER_S = 1.0 / C.DT_S  # exactly 10.0, so that t_s = t / 10 is exact in info


def observation_space() -> spaces.Box:
    """The observation space shared by all WIG envs (float32, ``OBS_LIMIT`` bounds)."""
    n = len(C.OBS_NAMES)
    return spaces.Box(-C.OBS_LIMIT, C.OBS_LIMIT, shape=(n,), dtype=np.float32)


def action_space(task: Task) -> spaces.Box:
    """``Box(-1, 1, (2,))`` (throttle, elevator) or ``(1,)`` (throttle), float32."""
    return spaces.Box(-1.0, 1.0, shape=(task.action_dim,), dtype=np.float32)


def inside_limit_in_envelope(ph: Physics, task: Task) -> bool:
    """Whether every observation of a state inside the flight envelope lies within
    ``OBS_LIMIT`` (so that only terminal steps can need clipping)."""
    lo, hi = C.SPEED_RANGE_OVER_VREF
    off, sc = C.OBS_OFFSET, C.OBS_SCALE
    a_lo, a_hi = C.ALPHA_MIN_RAD, ph.params.alpha_stall
    vs_max = hi * ph.v_ref * math.sin(C.FLIGHT_PATH_LIMIT_RAD) * ph.mu / ph.t_n
    bounds = [
        task.h_max_c / sc[0],
        max(abs(task.h_max_c - off[1]), abs(off[1])) / sc[1],
        max(abs(lo - 1.0), abs(hi - 1.0)) / sc[2],
        C.FLIGHT_PATH_LIMIT_RAD / sc[3],
        (C.PITCH_LIMIT_RAD + abs(off[4])) / sc[4],
        C.PITCH_RATE_LIMIT_RAD_S / sc[5],
        max(abs(a_lo - off[6]), abs(a_hi - off[6])) / sc[6],
        vs_max / sc[7],
        1.0,
        1.0,
    ]
    # A margin for rounding in the normalisation.
    return max(bounds) < 0.999 * C.OBS_LIMIT


def invalid_action(action: Any, dim: int) -> ValueError:
    """The ``ValueError`` for an action that is not ``dim`` finite numbers."""
    return ValueError(f"action must be {dim} finite numbers (float32 in [-1, 1]; values "
                      f"outside saturate), got {action!r}")


def parse_action(action: Any, dim: int) -> list[float]:
    """Slow path: any array-like of ``dim`` finite numbers -> floats, or ``ValueError``."""
    try:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise invalid_action(action, dim) from None
    if a.shape != (dim,) or not np.isfinite(a).all():
        raise invalid_action(action, dim)
    return [min(max(x, -1.0), 1.0) for x in a.tolist()]


class WIGEnv(RebuildOnUnpickle, gym.Env[np.ndarray, np.ndarray]):
    """Base class of the three WIG tasks; see the subclasses for their documentation.

    Common to all three:

    ## Observation Space

    ``Box(-20, 20, (10,), float32)``: ``obs[i] = (value[i] - OBS_OFFSET[i]) / OBS_SCALE[i]``
    with the constants of :mod:`wig_gym.envs.constants` (re-exported by
    :mod:`wig_gym.envs`), clipped to ``+-OBS_LIMIT`` (only ever active on a terminal step).

    | Num | Name           | Value (unit)                                       | Offset | Scale |
    |-----|----------------|----------------------------------------------------|--------|-------|
    | 0   | height_error   | ``(h - h_target)/c`` (chords)                      | 0      | 0.5   |
    | 1   | height         | ``h/c`` of the c.g. (chords)                       | 1      | 1     |
    | 2   | airspeed_error | ``(V_air - V_ref)/V_ref`` (pitot), ``V_ref``: trim | 0      | 0.1   |
    | 3   | flight_path    | ``gamma`` (rad, + climbing)                        | 0      | 0.1   |
    | 4   | pitch          | ``theta`` (rad, + nose up)                         | 0.05   | 0.1   |
    | 5   | pitch_rate     | ``d theta/dt`` (rad/s)                             | 0      | 0.5   |
    | 6   | alpha          | ``theta - gamma + w_g/V_air`` (rad, alpha vane)    | 0.08   | 0.1   |
    | 7   | vertical_speed | ``dh/dt / c`` (chords/s, + climbing)               | 0      | 1     |
    | 8   | throttle       | throttle applied over the last step, [0, 1]        | 0.5    | 0.5   |
    | 9   | elevator       | elevator / ``elevator_limit`` over the last step   | 0      | 1     |

    Airspeed and angle of attack are air data, as a pitot tube and an alpha vane at the
    wing measure them (they include the local gust); flight path, pitch, pitch rate,
    height and vertical speed are the inertial motion (INS/GPS, radar altimeter). The
    turbulence filter states and gust schedule (hidden state) are not observed. ``h`` is
    the height of the c.g. (mean quarter chord) above the surface.

    ## Action Space

    ``Box(-1, 1, (n,), float32)``: ``a[0]`` throttle, mapped to ``(a[0] + 1)/2`` in
    [0, 1] (fraction of ``params.thrust_max``); ``a[1]`` (two-control tasks) elevator,
    mapped to ``a[1] * params.elevator_limit`` (rad, + trailing edge down). Values
    outside [-1, 1] saturate; NaN or inf raise ``ValueError``.

    ## Episode End

    *Terminated* (reward ``TERMINAL_REWARD = -1`` on that step) on

    * surface contact: the lowest point of the craft at or below the surface. The
      craft is a line through the c.g. at pitch ``theta`` from the trailing edge /
      hull step ``params.cg_to_trailing_edge_over_c`` chords behind the c.g. to the bow
      ``nose_ahead_of_cg_over_c`` chords ahead: clearance
      ``min(h - l_te sin(theta), h + l_nose sin(theta))``;
    * stall: ``theta - gamma > params.alpha_stall`` (the craft's angle of attack;
      momentary gust-induced excursions act in the aerodynamics but do not end the
      episode);
    * leaving the flight envelope: ``h/c`` above the task's limit, speed outside
      ``SPEED_RANGE_OVER_VREF`` x ``V_ref``, ``|gamma| > 0.35`` rad, ``|theta| > 0.5``
      rad, ``|pitch rate| > 1.5`` rad/s or ``alpha < -0.2`` rad.

    *Truncated* only by the time limit, ``episode_steps`` (default 600 = 60 s); both
    flags can be true on the same step.

    ## Info

    Physical units: ``t_s``, ``height_m``, ``target_height_m``, ``height_error_m``,
    ``clearance_m``, ``downrange_m``, ``speed_mps``, ``flight_path_deg``, ``pitch_deg``,
    ``alpha_deg``, ``pitch_rate_dps``, ``vertical_speed_mps``, ``throttle``, ``elevator_deg``,
    ``gust_w_mps`` (vertical gust at the wing, + up) and ``gust_u_mps`` (headwind) now;
    flags ``surface_contact``, ``stalled``, ``envelope_exceeded``, ``success`` (true only
    on the last step of a successful episode) and task-specific entries.

    ## Arguments

    * ``params`` - :class:`~wig_gym.physics.VehicleParams` (default ``X113``).
    * ``gust_level`` - ``"none"``, ``"light"``, ``"moderate"`` or ``"severe"`` Dryden
      turbulence (MIL-F-8785C, W20 = 0/15/30/45 kt; default per task).
    * ``episode_steps`` - time limit in steps of 0.1 s, in [1, 10^6] (default 600).
    * ``nose_ahead_of_cg_over_c`` - bow distance ahead of the c.g., chords, in [0, 10]
      (default 1.5).
    * ``render_mode`` - ``None``, ``"rgb_array"`` or ``"human"``.
    * task-specific difficulty settings (see each task).

    Invalid arguments raise ``ValueError`` naming the argument and its allowed range.

    ## Reset options

    ``target_height_c`` (chords; every command segment), ``target_heights_c`` (one per
    command segment), ``initial_height_c`` (start trimmed there), ``initial_state``
    (the model state ``(v, gamma, theta, q, z, x)`` in the physics' units, inside the
    envelope), ``initial_control`` (``(throttle, elevator_rad)``, default the trim),
    ``gust_level`` (for this episode) and ``gust``: a discrete gust,
    ``{"kind": "1-cosine" | "triangular", "amplitude_mps": 3.0, "half_width_m": 15.0,
    "start_s": 5.0 | "start_x_m": ..., "component": "vertical" | "horizontal"}``.
    Random draws are made whatever the options, so an override changes only what it
    names.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"],
                                          "render_fps": 10}
    task_class: ClassVar[type[Task]] = Task
    _UNPICKLED = ("_step_fn", "_eval", "_turb_init", "_turb_step", "_gust_fn", "_inputs",
                  "_window")

    def __init__(self, *, params: VehicleParams = X113, gust_level: str | None = None,
                 episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None, **task_kwargs: Any) -> None:
        task = self.task_class(**task_kwargs)
        ph = Physics(params, nose_ahead_of_cg_over_c, episode_steps)
        task.configure(ph)
        task.check_starts(ph)
        level = task.default_gust_level if gust_level is None else gust_level
        self._level = check_level("gust_level", level)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.task = task
        self.physics = ph
        self.params = params
        self.observation_space = observation_space()
        self.action_space = action_space(task)
        self._adim = task.action_dim
        self._ashape = (task.action_dim,)
        self._lim = params.elevator_limit
        self._lag_m, self._lag_f = tail_lag(params)
        self._lag_1f = 1.0 - self._lag_f
        self._dt_tau = ph.dt_tau
        self._v_n = params.v_n
        self._inv_vn = 1.0 / params.v_n
        # Conversions for info: chord (m), mu, v_n (m/s), pitch rate per tau -> deg/s.
        self._info_k = (ph.chord, ph.mu, params.v_n, _DEG / ph.t_n)
        self._s_n = params.s_n
        self._has_mem_info = type(task).memory_info is not Task.memory_info
        self._clip_always = not inside_limit_in_envelope(ph, task)
        self._history: deque[tuple[float, float]] | None = (
            deque(maxlen=C.RENDER_HISTORY_STEPS) if render_mode is not None else None)
        self._window: Any = None
        self._reason: str | None = None  # why the episode terminated, for rendering
        self._y: tuple[float, ...] | None = None
        self._build()

    # -- construction helpers ------------------------------------------------------------
    def _build(self) -> None:
        """(Re)build the closures, which do not pickle."""
        self._step_fn = get_model(self.params).scalar_step
        self._eval = build_evaluator(self.physics, self.task, FLOAT)
        self._gust_fn = make_discrete_gust(FLOAT, self.params)
        self._inputs = make_gust_input(FLOAT, self.params)
        self._turb_init, self._turb_step = make_turbulence(
            turbulence_coefficients(self.params, getattr(self, "_ep_level", "none")))

    # -- Gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        ep = self.task.sample(self.np_random, self.physics, options, self._level)
        self._begin(ep)
        obs, _, _, _, info = self._observe(0.0, False)
        if self._history is not None:
            self._history.clear()
            self._history.append((0.0, info["height_m"]))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _begin(self, ep: Episode) -> None:
        """Install an episode; ``WIGVectorEnv._reset_envs`` does the same on arrays."""
        rng = self.np_random
        self._y = ep.state
        self._thr, self._de = ep.control
        self._a0 = 2.0 * self._thr - 1.0
        self._a1 = self._de / self._lim
        self._targets = ep.targets_c
        self._seg = self.task.segment_steps
        self._h_ref = ep.targets_c[0]
        self._t = 0
        self._m0 = self._m1 = self._m2 = 0.0
        self._ep_level = ep.gust_level
        self._turb_on = ep.gust_level != "none"
        coef = turbulence_coefficients(self.params, ep.gust_level)
        self._tc = coef[:N_STEP_FIELDS]
        self._turb_init, self._turb_step = make_turbulence(coef)
        w = wt = u = 0.0
        if self._turb_on:
            self._noise = rng.standard_normal((C.NOISE_BLOCK_STEPS, N_NOISE)).ravel().tolist()
            self._cur = N_NOISE
            e0, e1, e2, e3 = self._noise[0:N_NOISE]
            s0, s1, s2, s3, w, u = self._turb_init(e0, e1, e2, e3)
            self._s = (s0, s1, s2, s3)
            self._hist = (w,) * (self._lag_m + 2)
            wt = self._lag_1f * w + self._lag_f * w
        self._gust_on = ep.gust is not None
        self._gust_p = gust_parameters(ep.gust, self.params)
        if self._gust_on:
            dw, dwt, du = self._gust_fn(ep.state[5], *self._gust_p)
            w, wt, u = w + dw, wt + dwt, u + du
        self._gw, self._gu = w, u
        self._g = self._inputs(ep.state[0], w, wt, u)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        # The hot path of the single env: plain floats and locals, since every attribute
        # lookup and call costs tens of nanoseconds against a ~9 us physics step.
        if self._y is None:
            raise RuntimeError("call reset() before step()")
        two = self._adim == 2
        if type(action) is np.ndarray and action.shape == self._ashape:
            vals = action.tolist()
            a0 = vals[0]
            a1 = vals[1] if two else 0.0
            # Comparisons are False for NaN, so non-finite values take the slow path.
            if not (-1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0):
                vals = parse_action(action, self._adim)
                a0 = vals[0]
                a1 = vals[1] if two else 0.0
        else:
            vals = parse_action(action, self._adim)
            a0 = vals[0]
            a1 = vals[1] if two else 0.0
        d0 = a0 - self._a0
        self._a0 = a0
        thr = 0.5 * (a0 + 1.0)
        if two:
            d1 = a1 - self._a1
            da2 = (d0 * d0 + d1 * d1) * 0.125
            self._a1 = a1
            de = self._de = a1 * self._lim
        else:
            da2 = d0 * d0 * 0.25
            de = self._de
        self._thr = thr
        y = self._y = self._step_fn(self._y, (thr, de), self._dt_tau, self._g)
        t = self._t = self._t + 1
        if self._seg <= t:
            self._h_ref = self._targets[min(t // self._seg, len(self._targets) - 1)]
        # Gust input for the coming step (same arithmetic as wig_gym.envs.gusts).
        if self._turb_on:
            c = self._cur
            nz = self._noise
            if c == len(nz):
                nz = self._noise = self.np_random.standard_normal(
                    (C.NOISE_BLOCK_STEPS, 4)).ravel().tolist()  # 4 = N_NOISE
                c = 0
            self._cur = c + 4
            s0, s1, s2, s3 = self._s
            (p00, p01, p10, p11, p20, p21, p22, p33, f00, f10, f11, f20, f21, f22, f33,
             cu3) = self._tc
            e0 = nz[c]
            e1 = nz[c + 1]
            n0 = p00 * s0 + p01 * s1 + f00 * e0
            n1 = p10 * s0 + p11 * s1 + f10 * e0 + f11 * e1
            w = p20 * s0 + p21 * s1 + p22 * s2 + f20 * e0 + f21 * e1 + f22 * nz[c + 2]
            n3 = p33 * s3 + f33 * nz[c + 3]
            self._s = (n0, n1, w, n3)
            u = cu3 * n3
            hist = self._hist = (w, *self._hist[:-1])
            m = self._lag_m
            wt = self._lag_1f * hist[m] + self._lag_f * hist[m + 1]
        else:
            w = wt = u = 0.0
        if self._gust_on:
            dw, dwt, du = self._gust_fn(y[5], *self._gust_p)
            w, wt, u = w + dw, wt + dwt, u + du
        self._gw = w
        self._gu = u
        ug = u * self._inv_vn
        va = v + ug if (v := y[0]) + ug > 1e-3 else 1e-3
        va = va * self._v_n
        self._g = (w / va, wt / va, ug)
        obs, r, term, trunc, info = self._observe(da2, True)
        if self._history is not None:
            self._history.append((info["t_s"], info["height_m"]))
            if self.render_mode == "human":
                self.render()
        return obs, r, term, trunc, info

    def _observe(self, da2: float, stepping: bool
                 ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        v, gam, th, q, z, x = self._y
        (o, r, term, trunc, contact, stalled, outside, success, m0, m1, m2,
         low) = self._eval(v, gam, th, q, z, self._thr, self._de, da2, self._h_ref, self._t,
                           self._m0, self._m1, self._m2, self._g[0], self._g[2])
        if stepping:
            self._m0, self._m1, self._m2 = m0, m1, m2
            if term:
                self._reason = ("surface contact" if contact else "stall" if stalled
                                else "left the flight envelope")
        else:
            self._reason = None
            # At reset nothing has happened yet: report the flags of the initial state
            # but keep the success memory empty.
            m0, m1, m2 = self._m0, self._m1, self._m2
            success = False
        vs = o[7]  # vertical speed, chords/s (before any clipping)
        if term or self._clip_always:
            lim = C.OBS_LIMIT
            if not (-lim <= min(o) and max(o) <= lim):
                o = [min(max(x, -lim), lim) for x in o]
        obs = np.array(o, dtype=np.float32)
        chord, mu, v_n, deg_tn = self._info_k
        h = z * mu
        h_ref = self._h_ref
        info = {
            "t_s": self._t / _STEPS_PER_S,
            "downrange_m": x * self._s_n,
            "height_m": h * chord,
            "target_height_m": h_ref * chord,
            "height_error_m": (h - h_ref) * chord,
            "clearance_m": low * chord,
            "speed_mps": v * v_n,
            "flight_path_deg": gam * _DEG,
            "pitch_deg": th * _DEG,
            "alpha_deg": (th - gam) * _DEG,
            "pitch_rate_dps": q * deg_tn,
            "vertical_speed_mps": vs * chord,
            "throttle": self._thr,
            "elevator_deg": self._de * _DEG,
            "gust_w_mps": self._gw,
            "gust_u_mps": self._gu,
            "surface_contact": contact,
            "stalled": stalled,
            "envelope_exceeded": outside,
            "success": success,
        }
        if self._has_mem_info:
            info.update(self.task.memory_info(m0, m1, m2))
        return obs, r, term, trunc, info

    # -- rendering -----------------------------------------------------------------------
    def render_view(self) -> dict[str, Any]:
        """The physical quantities a renderer draws (m, deg, s)."""
        if self._y is None:
            raise RuntimeError("call reset() before render()")
        ph = self.physics
        v, gam, th, _q, z, _x = self._y
        chord = ph.chord
        hist = list(self._history or ())
        return {
            "t_s": self._t / _STEPS_PER_S,
            "height_m": z * ph.mu * chord,
            "target_height_m": self._h_ref * chord,
            "pitch_deg": th * _DEG,
            "alpha_deg": (th - gam) * _DEG,
            "flight_path_deg": gam * _DEG,
            "speed_mps": v * ph.v_n,
            "chord_m": chord,
            "trailing_edge_behind_cg_m": ph.te_c * chord,
            "nose_ahead_of_cg_m": ph.nose_c * chord,
            "transition_band_m": (C.TRANSITION_BAND_C[0] * chord,
                                  C.TRANSITION_BAND_C[1] * chord),
            "gust_w_mps": self._gw,
            "gust_u_mps": self._gu,
            "history_t_s": [p[0] for p in hist],
            "history_h_m": [p[1] for p in hist],
            "throttle": self._thr,
            "elevator_deg": self._de * _DEG,
            "title": self.task.env_id,
            "terminated_reason": self._reason,
        }

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode="
                            "'rgb_array' or 'human' to gymnasium.make")
            return None
        try:
            from . import rendering  # optional: written separately, needs pygame
        except ImportError as exc:
            raise RuntimeError("wig_gym.envs.rendering is not available (rendering needs "
                               "that module and pygame)") from exc
        view = self.render_view()
        if self.render_mode == "rgb_array":
            return rendering.render_frame(view, 600, 400)
        if self._window is None:
            self._window = rendering.HumanWindow(fps=self.metadata["render_fps"],
                                                 size=(600, 400), caption=self.task.env_id)
        self._window.show(view)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None


class WIGHeightEnv(WIGEnv):
    """Hold a commanded height through the transition regime (``WIGHeight-v0``).

    ## Description

    The note's "transition height regime" ``0.5 < h/c < 2`` is where the P-branch
    (phugoid) of the WIG is unstable and no stable trimmed flight exists with fixed
    controls (Staufenbiel 1978, Fig. 1 and Fig. 2a). The agent holds a commanded height
    there with elevator and throttle against Dryden turbulence (default moderate).

    ## Action Space

    | Num | Action   | Min | Max | Mapping                                 |
    |-----|----------|-----|-----|-----------------------------------------|
    | 0   | throttle | -1  | 1   | ``(a + 1)/2`` of ``thrust_max``          |
    | 1   | elevator | -1  | 1   | ``a * elevator_limit`` (rad)             |

    ## Observation Space

    See :class:`WIGEnv` (10 normalised components, float32).

    ## Rewards

    ``r = 1/(1 + (e/0.1)^2) - 0.1 min((dV/0.05)^2, 1) - 0.05 (da_thr^2 + da_elev^2)/8``
    with ``e`` the height error in chords, ``dV = (V - V_ref)/V_ref`` and ``da`` the
    change of the (saturated) action since the last step; so ``r`` is in
    ``[-0.15, 1]``, positive when holding the target, and ``-1`` on termination.

    ## Starting State

    Target ``h_target ~ U(target_range_c)`` (default 0.6-1.8 chords); the craft starts
    trimmed (``C_L = C_L0``, level, zero rates) at ``h_target + U(-1, 1) *
    initial_offset_c`` (default 0.15 chords), with the trim's throttle and elevator.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 4``. ``info["success"]`` is true on the
    last step if the episode reached the time limit and the height error stayed within
    ``band_c`` (0.1 chords) for the final ``hold_s`` (20 s, capped at the episode length);
    ``info["in_band_s"]`` is the current time in the band.

    ## Arguments

    Common ones (see :class:`WIGEnv`, default ``gust_level="moderate"``), plus
    ``target_range_c`` (pair within [0.1, 3]), ``initial_offset_c`` ([0, 0.5]),
    ``band_c`` ([0.005, 1]), ``hold_s`` ([0, 1e5] s).
    """

    task_class = HeightTask

    def __init__(self, *, params: VehicleParams = X113, gust_level: str | None = None,
                 episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None,
                 target_range_c: tuple[float, float] = (0.6, 1.8),
                 initial_offset_c: float = 0.15, band_c: float = 0.1,
                 hold_s: float = 20.0) -> None:
        super().__init__(params=params, gust_level=gust_level, episode_steps=episode_steps,
                         nose_ahead_of_cg_over_c=nose_ahead_of_cg_over_c,
                         render_mode=render_mode, target_range_c=target_range_c,
                         initial_offset_c=initial_offset_c, band_c=band_c, hold_s=hold_s)


class WIGFlareEnv(WIGEnv):
    """Flare from a descent into ground-effect cruise (``WIGFlare-v0``).

    ## Description

    The craft starts in a steady descent (default 2.5-3.5 deg) out of ground effect
    (default 3-5 chords) and must capture and hold a ground-effect cruise height
    (default 0.2-0.4 chords) without touching the surface: the note's "automatic flare"
    (Fig. 2b) done deliberately, with a bounded sink rate at capture.

    ## Action Space

    As :class:`WIGHeightEnv` (throttle, elevator).

    ## Rewards

    ``r = 1/(1 + |e|/0.2) - 0.3 [e < 0.5] min(max(sink - s_max, 0)/s_max, 1)
    - 0.05 (da_thr^2 + da_elev^2)/8`` with ``e`` the height error (chords), ``sink``
    the sink rate (m/s) and ``s_max = max_capture_sink_mps``; ``-1`` on termination.

    ## Starting State

    Trimmed (``C_L = C_L0``, zero rates) on the descent path at ``h0 ~
    U(start_height_range_c)``; target ``~ U(target_range_c)``; descent angle ``~
    U(descent_deg_range)``.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 7``. *Capture* is the first step with
    ``|e| <= band_c`` (0.1 chords); ``info["captured"]``, ``info["capture_sink_mps"]``
    (sink rate then) and ``info["left_band"]`` (left the band after capture) track it.
    ``info["success"]`` is true on the last step if the episode reached the time limit,
    the capture sink rate was at most ``max_capture_sink_mps`` (0.5 m/s) and the craft
    never left the band after capture.

    ## Arguments

    Common ones (default ``gust_level="light"``), plus ``start_height_range_c``
    (within [1, 6]), ``target_range_c`` (within [0.1, 1]), ``descent_deg_range``
    (within [0, 10]), ``band_c`` ([0.02, 0.5]), ``max_capture_sink_mps`` ([0.01, 10]).
    """

    task_class = FlareTask

    def __init__(self, *, params: VehicleParams = X113, gust_level: str | None = None,
                 episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None,
                 start_height_range_c: tuple[float, float] = (3.0, 5.0),
                 target_range_c: tuple[float, float] = (0.2, 0.4),
                 descent_deg_range: tuple[float, float] = (2.5, 3.5), band_c: float = 0.1,
                 max_capture_sink_mps: float = 0.5) -> None:
        super().__init__(params=params, gust_level=gust_level, episode_steps=episode_steps,
                         nose_ahead_of_cg_over_c=nose_ahead_of_cg_over_c,
                         render_mode=render_mode, start_height_range_c=start_height_range_c,
                         target_range_c=target_range_c, descent_deg_range=descent_deg_range,
                         band_c=band_c, max_capture_sink_mps=max_capture_sink_mps)


class WIGThrustAltitudeEnv(WIGEnv):
    """Change between ground-effect heights by throttle alone (``WIGThrustAltitude-v0``).

    ## Description

    The note's Fig. 3b: with the elevator fixed at its trim, thrust is "a very
    favorable means of height control" in ground effect. The elevator stays at the
    trim of the starting height all episode; the commanded height steps every
    ``segment_s`` (15 s) to a new value in ``target_range_c`` (0.15-0.45 chords).

    ## Action Space

    | Num | Action   | Min | Max | Mapping                         |
    |-----|----------|-----|-----|---------------------------------|
    | 0   | throttle | -1  | 1   | ``(a + 1)/2`` of ``thrust_max``  |

    ## Rewards

    ``r = 1/(1 + (e/0.05)^2) - 0.05 da_thr^2/4``; ``-1`` on termination.

    ## Starting State

    Trimmed level at ``h0 ~ U(target_range_c)``; each segment's command is the previous
    one (``h0`` for the first) moved up or down (random) by ``~ U(step_range_c)``
    (0.05-0.2 chords), flipped and clamped to stay in ``target_range_c``.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 2``. ``info["success"]`` is true on
    the last step if the episode reached the time limit and the height error was within
    ``band_c`` (0.05 chords) during the last ``settle_window_s`` (5 s) of every segment
    (``info["missed_settle"]`` turns true at the first miss).

    ## Arguments

    Common ones (default ``gust_level="none"``: throttle alone cannot reject the
    turbulence's headwind gusts), plus ``target_range_c`` (within [0.05, 1]),
    ``step_range_c`` (within [0, 0.95]), ``segment_s`` ([0.1, 1e5]), ``band_c``
    ([0.005, 0.5]), ``settle_window_s`` ([0, segment_s]).
    """

    task_class = ThrustAltitudeTask

    def __init__(self, *, params: VehicleParams = X113, gust_level: str | None = None,
                 episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None,
                 target_range_c: tuple[float, float] = (0.15, 0.45),
                 step_range_c: tuple[float, float] = (0.05, 0.2), segment_s: float = 15.0,
                 band_c: float = 0.05, settle_window_s: float = 5.0) -> None:
        super().__init__(params=params, gust_level=gust_level, episode_steps=episode_steps,
                         nose_ahead_of_cg_over_c=nose_ahead_of_cg_over_c,
                         render_mode=render_mode, target_range_c=target_range_c,
                         step_range_c=step_range_c, segment_s=segment_s, band_c=band_c,
                         settle_window_s=settle_window_s)


ENV_CLASSES: dict[str, type[WIGEnv]] = {
    cls.task_class.env_id: cls for cls in (WIGHeightEnv, WIGFlareEnv, WIGThrustAltitudeEnv)
}
