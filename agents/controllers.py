"""Classical baselines with an SB3-like interface.

Every controller is built from an env (:func:`make_controller` or the class's
``from_env``) and sees only the observation. It exposes

    predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)

like an SB3 model: ``obs`` is one observation ``(10,)`` or a batch ``(N, 10)``. The
controller's memory (integrators, latched trims, filter states) is an array of shape
``(N, k)``, kept in two ways:

* **by the controller itself** (the default): ``a, _ = ctl.predict(obs)`` carries the
  memory from one call to the next, as an SB3 model's caller expects, so a plain SB3-style
  loop flies correctly. Call :meth:`Controller.reset` before each new episode (or pass
  ``episode_start``); a call with a different batch size also starts afresh.
* **threaded by the caller** (batched use, SB3's recurrent-policy convention):
  ``a, state = ctl.predict(obs, state, episode_start=starts)`` uses the given ``state``
  (the first call may pass ``None``); the controller's own memory then follows it too.

Either way rows whose ``episode_start`` is true are re-initialised, and the two give the
same actions bit for bit (``tests/test_controller_state.py``).

What each controller uses of the observation (decoded with the constants of
:mod:`wig_gym.envs.constants`):

=================  ==========================================================================
``open_loop``      nothing but the target height (``height - height_error``) at the first
                   step: it holds that height's trim controls for the whole episode
``autothrottle``   elevator at trim (as open loop); throttle from an airspeed-hold PI loop
                   (``airspeed_error``) - the note's stabilisation of the P-branch
``pid``            height-hold PID on the elevator (height error, integral, vertical speed
                   as the derivative on measurement) commanding pitch, a pitch/pitch-rate
                   inner loop (gains scheduled with dynamic pressure), anti-windup, a
                   two-sided alpha limiter (``flight_path``), the lift-hold gust feed-forward
                   to the pitch command from ``airspeed_error`` (pitot) and the vane's gust
                   angle ``alpha - (pitch - flight_path)``; throttle from a speed hold on an
                   inertial-speed estimate (complementary filter: pitot ``airspeed_error``
                   below, the design model's along-path acceleration from the observation
                   and the applied ``throttle``/``elevator`` above). Flies the cruise speed
                   ``speed_ratio`` (below)
``pid_throttle``   throttle-only height PID (height error, integral, vertical speed) for
                   WIGThrustAltitude-v0, bumpless from the current throttle
``lqr``            gain-scheduled discrete LQG (``agents/lqr_design.py``): a steady-state
                   Kalman filter with the Dryden gust model of the design turbulence
                   (below) estimates inertial speed and gust states from
                   ``airspeed_error``, ``flight_path``, ``pitch``, ``pitch_rate``, ``height``,
                   ``alpha`` and the applied ``throttle``/``elevator``; an LQR on the plant,
                   gust and height-error-integral states flies it (gust feed-forward), with
                   a two-sided alpha limiter. Flies the cruise speed ``speed_ratio``
=================  ==========================================================================

**What the feedback controllers know besides the observation.**

* *The design vehicle* (``design`` of :func:`make_controller`; default the env's
  constructor ``params``, its nominal vehicle): trims, the LQR's linearisation and the
  filters' predictions. The env may fly another vehicle (a model error).
* *The design turbulence* (``design_conditions``; default the env's own default
  conditions, read off ``env.unwrapped.engine``): :func:`agents.lqr_design.design_turbulence`
  turns them into a Dryden model - the marine surface layer's at the conditions' 10 m wind
  taken at :data:`~agents.lqr_design.DESIGN_HEIGHT_C` = 1 chord, MIL-F-8785C's of the rung
  with that model, and a floor (the marine model of a 1 m/s wind) where there is no
  turbulence. The LQG's Kalman filter and gust feed-forward are designed for it; the PID
  takes its complementary filter's time constant from it (5 ``L_u / V``). A reset option
  that changes the conditions of one episode does not change the design.
* Episodes start trimmed at ``v_ref``: both take that as the speed prior.

**Cruise speed.** ``pid`` and ``lqr`` accelerate from ``v_ref`` (at the spare thrust of
the reference trim, :class:`SpeedCommand`) to the cruise ratio ``speed_ratio`` (over
``v_ref``), a tuned entry of the gains file (:data:`~agents.lqr_design.DEFAULT_SPEED_RATIO`
= 1.25 where the entry has none; the ``speed_ratio`` keyword overrides it); the LQR's
schedule is designed at that ratio. Faster, a gust is a smaller share of the airspeed and
the stall margin is larger; the task's speed penalty prices it.

**Alpha limiter, both sides.** The pitch command (PID) or the elevator (LQR, as an
alpha-hold loop with the LQR's own pitch and rate gains) keeps ``theta - gamma`` (the
envelope's alpha in calm air) between :func:`alpha_floor` = ``ALPHA_MIN_RAD + 0.05`` rad
(-0.15 rad) and :func:`alpha_limit` = ``alpha_stall - 2 stall_width``; without the floor a
strong up-gust ended episodes as ``"alpha_low"``.

**Gains** are in ``agents/pid_gains.json``, per task and controller, written by
``python -m agents.tune`` (the task's own return on seeded tuning episodes disjoint from
every evaluation seed; ``docs/baselines.md``); :func:`controller_gains` reads them with
the stated defaults (:data:`GAIN_DEFAULTS`) for what an older file lacks. Physical
conventions: positive elevator is trailing edge down (nose-down moment, ``C_mde < 0``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from wig_gym.envs import constants as C
from wig_gym.physics import X113, VehicleParams, get_model, gusts, trim, turbulence
from wig_gym.physics.backend import NUMPY

from .lqr_design import (
    BRYSON_WEIGHTS,
    DEFAULT_SPEED_RATIO,
    WEIGHT_KEYS,
    DesignTurbulence,
    design_turbulence,
    gust_model,
)

GAINS_FILE = Path(__file__).resolve().parent / "pid_gains.json"
#: The schema of the gains file :mod:`agents.tune` writes (1: the earlier flat sections).
GAINS_SCHEMA = 2

_SCALE = np.asarray(C.OBS_SCALE, dtype=np.float64)
_OFFSET = np.asarray(C.OBS_OFFSET, dtype=np.float64)
_IDX = {name: i for i, name in enumerate(C.OBS_NAMES)}


def decode(obs: np.ndarray) -> dict[str, np.ndarray]:
    """Physical values (units of ``OBS_UNITS``) from observations of shape ``(N, 10)``."""
    v = np.asarray(obs, dtype=np.float64) * _SCALE + _OFFSET
    return {name: v[:, i] for name, i in _IDX.items()}


@lru_cache(maxsize=4096)
def _trim_cached(params: VehicleParams, h_over_c: float) -> tuple[float, float, float, float]:
    t = trim(h_over_c, params)
    return t.throttle, t.elevator, t.theta, t.v


def trim_at(params: VehicleParams, h_over_c: float) -> tuple[float, float, float, float]:
    """``(throttle, elevator, theta, v)`` of the reference trim, cached on a 1e-4 chord grid."""
    h = float(np.clip(h_over_c, 0.03, 20.0))
    return _trim_cached(params, round(h, 4))


#: The task whose gains entry a controller built without an env uses.
DEFAULT_TASK: dict[str, str] = {"autothrottle": "WIGHeight-v0", "pid": "WIGHeight-v0",
                                "lqr": "WIGHeight-v0", "pid_throttle": "WIGThrustAltitude-v0"}
#: Command shaping of the height reference (:class:`RefShaper`) where an entry has none.
DEFAULT_SHAPING: dict[str, float] = {"tau_s": 3.0, "max_rate_c": 0.15}
#: What a gains entry may lack and its stated default (files written before the speed
#: command and the LQR weights were tuned): the cruise speed :data:`DEFAULT_SPEED_RATIO`,
#: the LQR's Bryson weights (multipliers 1), the default shaping, no PID feed-forward.
GAIN_DEFAULTS: dict[str, dict[str, float]] = {
    "autothrottle": {},
    "pid": {"speed_ratio": DEFAULT_SPEED_RATIO, "kff_v": 0.0, "kff_w": 0.0,
            **DEFAULT_SHAPING},
    "pid_throttle": dict(DEFAULT_SHAPING),
    "lqr": {"speed_ratio": DEFAULT_SPEED_RATIO, **DEFAULT_SHAPING,
            **dict(zip(WEIGHT_KEYS, BRYSON_WEIGHTS, strict=True))},
}
#: The keys each controller needs (besides :data:`GAIN_DEFAULTS`).
GAIN_KEYS: dict[str, tuple[str, ...]] = {
    "autothrottle": ("kp_v", "ki_v"),
    "pid": ("kp_h", "ki_h", "kd_h", "kp_theta", "kq", "theta_cmd_limit", "int_limit",
            "kp_v", "ki_v"),
    "pid_throttle": ("kp_h", "ki_h", "kd_h"),
    "lqr": (),
}
#: Cruise speeds (over ``v_ref``) a controller accepts: the trims exist over 0.03-20 c.
SPEED_RATIO_RANGE: tuple[float, float] = (0.85, 1.45)


def _schema1(gains: Mapping[str, Any]) -> dict[str, dict[str, dict[str, float]]]:
    """The flat sections of a schema-1 file (``autothrottle``, ``pid``, ``pid_throttle``,
    ``shaping``, shared by every task) as per-task entries."""
    shaping = dict(gains.get("shaping", DEFAULT_SHAPING))
    at = dict(gains.get("autothrottle", {}))
    pid = {**{k: at[k] for k in ("kp_v", "ki_v") if k in at}, **gains.get("pid", {}),
           **shaping}
    entries = {"autothrottle": at, "pid": pid,
               "pid_throttle": {**gains.get("pid_throttle", {}), **shaping},
               "lqr": dict(shaping)}
    present = {n: n == "lqr" or n in gains for n in entries}
    return {task: {n: dict(entries[n]) for n in names if present.get(n)}
            for task, names in APPLICABLE.items()}


def load_gains(path: Path | str = GAINS_FILE) -> dict[str, dict[str, dict[str, float]]]:
    """The tuned gains as ``{task: {controller: {gain: value}}}``; a missing or malformed
    file is a clear error. Reads both schemas: 2 (``agents.tune``: ``controllers[task]
    [name]["gains"]``) and 1 (flat sections shared by every task: each task gets them).
    Values are as in the file: :func:`controller_gains` fills the stated defaults."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"gains file {path} is missing; run "
                                "`python -m agents.tune` to create it") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"gains file {path} is not valid JSON: {e}") from None
    if not isinstance(data, dict) or not ("controllers" in data or "gains" in data):
        raise ValueError(f"gains file {path} has neither 'controllers' (schema 2) nor "
                         "'gains' (schema 1)")
    if "controllers" in data:
        return {task: {name: dict(entry["gains"]) for name, entry in entries.items()}
                for task, entries in data["controllers"].items()}
    return _schema1(data["gains"])


def controller_gains(name: str, task: str | None = None,
                     path: Path | str = GAINS_FILE) -> dict[str, float]:
    """The gains of controller ``name`` for ``task`` (default :data:`DEFAULT_TASK`) from
    the gains file, with :data:`GAIN_DEFAULTS` for what the entry lacks. A task without an
    entry of its own (a file tuned for fewer tasks) uses the default task's entry."""
    if name not in GAIN_DEFAULTS:
        raise ValueError(f"no gains for controller {name!r}; tuned: {sorted(GAIN_DEFAULTS)}")
    g = load_gains(path)
    entry = g.get(task or DEFAULT_TASK[name], {}).get(name)
    if entry is None:
        entry = g.get(DEFAULT_TASK[name], {}).get(name)
    if entry is None:
        raise ValueError(f"gains file {path} has no entry for {name!r}")
    return complete_gains(name, entry)


def complete_gains(name: str, gains: Mapping[str, Any]) -> dict[str, float]:
    """``gains`` of controller ``name`` with :data:`GAIN_DEFAULTS` filled in; a schema-1
    style mapping of sections (``{"pid": {...}, "shaping": {...}, ...}``) is taken apart.
    ``ValueError`` naming a missing key."""
    if name in gains and isinstance(gains[name], Mapping):
        gains = _schema1(gains)[DEFAULT_TASK[name]][name]
    out = {**GAIN_DEFAULTS[name], **{k: float(v) for k, v in gains.items()}}
    missing = [k for k in GAIN_KEYS[name] if k not in out]
    if missing:
        raise ValueError(f"{name} gains lack {missing}")
    return out


def _gains(name: str, gains: Mapping[str, Any] | None, task: str | None) -> dict[str, float]:
    return controller_gains(name, task) if gains is None else complete_gains(name, gains)


def env_task_id(env: Any) -> str | None:
    """The registered id (``"WIGHeight-v0"``, ...) of a wig-gym env, single or vector
    (None for another env)."""
    spec = getattr(env, "spec", None)
    if spec is not None and getattr(spec, "id", None) in APPLICABLE:
        return spec.id
    base = env.unwrapped if hasattr(env, "unwrapped") else env
    cls = type(base).__name__
    for task in APPLICABLE:
        stem = task.split("-")[0]
        if cls in (f"{stem}Env", f"{stem}VectorEnv"):
            return task
    return None


#: Margin (in stall-model ramp widths) of the alpha limiters below the stall angle.
ALPHA_MARGIN_WIDTHS = 2.0


def alpha_limit(params: VehicleParams) -> float:
    """Alpha the limiters hold at most (rad): ``alpha_stall - 2 stall_width``, below the
    stall model's ramp (which starts at ``alpha_stall - stall_width``) with one more width
    for the overshoot."""
    return params.alpha_stall - ALPHA_MARGIN_WIDTHS * params.stall_width


#: Margin (rad) of the alpha limiters above the envelope's lower bound
#: :data:`wig_gym.envs.constants.ALPHA_MIN_RAD` (-0.2 rad), for the overshoot of the
#: pitch loop: 0.05 rad (2.9 deg), so the floor is -0.15 rad (-8.6 deg).
ALPHA_LOW_MARGIN_RAD = 0.05


def alpha_floor() -> float:
    """Alpha the limiters hold at least (rad): ``ALPHA_MIN_RAD + ALPHA_LOW_MARGIN_RAD``.
    Without it a strong up-gust (+6 m/s, 1-cosine over 30 m, in calm air) ends the
    episode as ``"alpha_low"``: the craft rises with the gust while the height loop holds
    the nose down, and ``theta - gamma`` falls below -0.2 rad."""
    return C.ALPHA_MIN_RAD + ALPHA_LOW_MARGIN_RAD


class Controller:
    """Base class: batching, state handling and action mapping."""

    name = "controller"
    #: Number of memory slots per env row.
    state_dim = 1

    def __init__(self, params: VehicleParams = X113, action_dim: int = 2,
                 dt_s: float = C.DT_S) -> None:
        if action_dim not in (1, 2):
            raise ValueError(f"action_dim must be 1 or 2, got {action_dim!r}")
        self.params = params
        self.action_dim = action_dim
        self.dt_s = dt_s
        #: The memory of the last :meth:`predict` (None: the next call starts afresh).
        self._state: np.ndarray | None = None
        #: Rows that start afresh in the current call (the LQR's estimator skips them).
        self._fresh = np.zeros(0, dtype=bool)

    def reset(self) -> None:
        """Start a new episode: the next :meth:`predict` without ``state`` initialises
        every row from its observation."""
        self._state = None

    #: What :meth:`from_env` reads off the env for the constructor besides the vehicle
    #: and the action dimension: ``"task"`` (the gains entry) and ``"design_conditions"``
    #: (the design turbulence).
    env_keywords: tuple[str, ...] = ()

    @classmethod
    def from_env(cls, env: Any, design: VehicleParams | None = None,
                 **kwargs: Any) -> Controller:
        """Build the controller for ``env`` (single or vector).

        ``design``: the :class:`~wig_gym.physics.VehicleParams` the controller's model
        (trims, the LQR's linearisation, the filters' predictions) is built from; None:
        the env's own constructor ``params`` (its nominal vehicle; ``X113`` for an env
        without any). It may differ from the vehicle the env flies (a model error).
        Also read off the env, unless given in ``kwargs``: the action dimension, the task
        (which gains entry) and the env's default conditions (the design turbulence,
        :func:`agents.lqr_design.design_turbulence`). ``kwargs`` go to the constructor.
        """
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        if design is None:
            design = getattr(base, "params", X113)
        if not isinstance(design, VehicleParams):
            raise TypeError(f"design must be a VehicleParams (or None: the env's), got "
                            f"{type(design).__name__}")
        space = getattr(env, "single_action_space", env.action_space)
        if "task" in cls.env_keywords and "task" not in kwargs:
            kwargs["task"] = env_task_id(env)
        if "design_conditions" in cls.env_keywords and "design_conditions" not in kwargs:
            engine = getattr(base, "engine", None)
            if engine is not None:
                kwargs["design_conditions"] = (engine.level, engine.conditions)
        return cls(params=design, action_dim=int(space.shape[0]), **kwargs)

    # -- to implement -------------------------------------------------------------
    def init_state(self, d: dict[str, np.ndarray], rows: np.ndarray, state: np.ndarray) -> None:
        """Initialise ``state[rows]`` from the decoded first observation."""
        state[rows] = 0.0

    def control(self, d: dict[str, np.ndarray], state: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(throttle in [0, 1], elevator rad)`` for every row; may update ``state``."""
        raise NotImplementedError

    # -- SB3-like API -------------------------------------------------------------
    def predict(self, observation: np.ndarray, state: np.ndarray | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, np.ndarray]:
        """SB3's ``predict``: actions in [-1, 1] for one observation or a batch. Keeps its
        own per-row episode state when ``state`` is None (rows flagged in
        ``episode_start``, or a batch of a new size, start afresh); an explicit ``state``
        is copied, advanced and returned. ``ValueError`` for a non-finite observation or
        a wrongly shaped state."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs.reshape(-1, len(C.OBS_NAMES))
        if not np.isfinite(obs).all():
            raise ValueError("observation must be finite")
        n = obs.shape[0]
        d = decode(obs)
        if state is None and self._state is not None and self._state.shape[0] == n:
            state = self._state  # the controller's own memory of the last call
        if state is None:
            state = np.zeros((n, self.state_dim))
            fresh = np.ones(n, dtype=bool)
        else:
            state = np.array(state, dtype=np.float64)
            if state.size != n * self.state_dim:
                raise ValueError(f"state must have shape ({n}, {self.state_dim}) for "
                                 f"{n} observation(s), got {state.shape}")
            state = state.reshape(n, self.state_dim)
            fresh = (np.zeros(n, dtype=bool) if episode_start is None
                     else np.asarray(episode_start, dtype=bool).reshape(n))
        self._fresh = fresh
        if fresh.any():
            self.init_state(d, np.nonzero(fresh)[0], state)
        thr, elev = self.control(d, state)
        self._state = state
        a_thr = 2.0 * np.clip(thr, 0.0, 1.0) - 1.0
        if self.action_dim == 1:
            action = a_thr[:, None]
        else:
            a_el = np.clip(elev / self.params.elevator_limit, -1.0, 1.0)
            action = np.column_stack([a_thr, a_el])
        action = action.astype(np.float32)
        return (action[0] if single else action), state.copy()

    def _targets(self, d: dict[str, np.ndarray]) -> np.ndarray:
        return d["height"] - d["height_error"]


class RefShaper:
    """Command shaping of the height reference: the commanded height approaches the
    target along a first-order path (time constant ``tau_s``) at no more than
    ``max_rate`` chords/s, so a large step (the flare's 4 chords, a new altitude
    command) is flown as a bounded-sink approach rather than a dive. Feedback loops then
    act on ``h - h_cmd`` and ``dh/dt - dh_cmd/dt``."""

    def __init__(self, tau_s: float, max_rate: float, dt_s: float) -> None:
        self.tau, self.rate, self.dt = tau_s, max_rate, dt_s

    def __call__(self, h_cmd: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rate = np.clip((target - h_cmd) / self.tau, -self.rate, self.rate)
        return h_cmd + rate * self.dt, rate


class OpenLoop(Controller):
    """Trim controls of the first target, held (shows the transition instability)."""

    name = "open_loop"
    state_dim = 2

    def init_state(self, d, rows, state):
        """Start the rows ``rows``: the trim throttle and elevator at each row's target height."""
        for r in rows:
            thr, el, _, _ = trim_at(self.params, float(self._targets(d)[r]))
            state[r] = (thr, el)

    def control(self, d, state):
        """The held trim controls: ``(throttle, elevator)`` from the state."""
        return state[:, 0].copy(), state[:, 1].copy()


class AirspeedHold:
    """PI airspeed hold on the throttle around the trim throttle (with anti-windup)."""

    def __init__(self, gains: dict[str, float], dt_s: float) -> None:
        self.kp, self.ki = gains["kp_v"], gains["ki_v"]
        self.dt = dt_s

    def __call__(self, thr_trim: np.ndarray, v_err: np.ndarray, integ: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        raw = thr_trim - self.kp * v_err - self.ki * integ
        sat = np.clip(raw, 0.0, 1.0)
        # Integrate only while unsaturated or when integrating back out of saturation
        # (the integral moves raw by -ki v_err dt: back when v_err has raw - sat's sign).
        grow = (raw == sat) | (np.sign(v_err) == np.sign(raw - sat))
        integ = np.where(grow, integ + v_err * self.dt, integ)
        return sat, integ


class Autothrottle(Controller):
    """Elevator at trim, throttle by airspeed hold."""

    name = "autothrottle"
    state_dim = 3  # throttle trim, elevator trim, airspeed integral
    env_keywords = ("task",)

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, gains=None, *, task=None):
        super().__init__(params, action_dim, dt_s)
        #: The gains flown (``gains``, else the gains file's entry of ``task``).
        self.g = _gains("autothrottle", gains, task)
        self.at = AirspeedHold(self.g, dt_s)

    def init_state(self, d, rows, state):
        """Start the rows ``rows``: the trim at each row's target; the airspeed hold's
        integrator at zero."""
        for r in rows:
            thr, el, _, _ = trim_at(self.params, float(self._targets(d)[r]))
            state[r] = (thr, el, 0.0)

    def control(self, d, state):
        """Throttle from the airspeed hold on the pitot airspeed error; the trim elevator held."""
        thr, state[:, 2] = self.at(state[:, 0], d["airspeed_error"], state[:, 2])
        return thr, state[:, 1].copy()


class SpeedCommand:
    """The commanded (inertial) speed over ``v_ref``: from ``v_ref``, where episodes
    start trimmed, to the cruise ratio ``target`` (a tuned gain, ``speed_ratio``),
    changing at :attr:`RAMP_FRACTION` of the spare thrust-to-weight of the reference trim
    at h/c = 1 per unit time (all of it: the quickest the engine allows, about 4.6 s to
    1.25 v_ref)."""

    RAMP_FRACTION = 1.0

    def __init__(self, params: VehicleParams, dt_s: float, target: float) -> None:
        lo, hi = SPEED_RATIO_RANGE
        if not lo <= float(target) <= hi:
            raise ValueError(f"speed_ratio must be in [{lo:g}, {hi:g}], got {target!r}")
        self.target = float(target)
        spare = params.thrust_max * (1.0 - trim_at(params, 1.0)[0])
        self.step = self.RAMP_FRACTION * spare * (dt_s / params.t_n) / params.v_ref

    def __call__(self, v_cmd: np.ndarray) -> np.ndarray:
        r = self.target
        return np.where(v_cmd <= r, np.minimum(v_cmd + self.step, r),
                        np.maximum(v_cmd - self.step, r))

    def blend(self, v_cmd: np.ndarray) -> np.ndarray:
        """Weight of the cruise-speed trim: 0 at ``v_ref``, 1 at the target."""
        if self.target == 1.0:
            return np.zeros_like(v_cmd)
        return np.clip((v_cmd - 1.0) / (self.target - 1.0), 0.0, 1.0)


@lru_cache(maxsize=16)
def _speed_trim_table(params: VehicleParams, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """``(log h/c, (throttle, elevator, theta, v) rows)``: trims at ``ratio * v_ref`` on
    a fine log-height grid (0.03-20 c, 600 points)."""
    from .lqr_design import trim_at_speed as solve

    heights = np.geomspace(0.03, 20.0, 600)
    rows = []
    for h in heights:
        t = solve(float(h), params, ratio)
        rows.append((t.throttle, t.elevator, t.theta, t.v))
    return np.log(heights), np.array(rows)


def trims_at_speed(params: VehicleParams, h_over_c: np.ndarray, ratio: float) -> np.ndarray:
    """``(N, 4)`` rows ``(throttle, elevator, theta, v)`` of the trims at ``ratio * v_ref``
    (as :func:`trim_at`), interpolated linearly in log height on a fine grid."""
    lx, tab = _speed_trim_table(params, float(ratio))
    lh = np.log(np.clip(np.asarray(h_over_c, dtype=float), 0.03, 20.0))
    return np.column_stack([np.interp(lh, lx, tab[:, i]) for i in range(4)])


class PID(Controller):
    """Height PID -> pitch command -> elevator (pitch and pitch-rate feedback), with
    the airspeed-hold autothrottle, the lift-hold gust feed-forward and an alpha
    limiter. Trims follow the shaped height command (:class:`RefShaper`) and the speed
    command (:class:`SpeedCommand`)."""

    name = "pid"
    # height-error integral (chord s), speed integral, shaped command, speed command,
    # inertial speed estimate (v_n)
    state_dim = 5
    env_keywords = ("task", "design_conditions")

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, gains=None, *, task=None,
                 speed_ratio=None, design_conditions=None, low_alpha_limit=True):
        super().__init__(params, action_dim, dt_s)
        #: The gains flown (``gains``, else the gains file's entry of ``task``), with the
        #: stated defaults filled in (:data:`GAIN_DEFAULTS`).
        self.g = g = _gains("pid", gains, task)
        self.at = AirspeedHold(g, dt_s)  # its own speed-loop gains, tuned with the PID
        self.shape = RefShaper(g["tau_s"], g["max_rate_c"], dt_s)
        self.speed = SpeedCommand(params, dt_s, g["speed_ratio"] if speed_ratio is None
                                  else speed_ratio)
        #: Whether the alpha limiter also guards the low side (:func:`alpha_floor`).
        self.low_alpha_limit = bool(low_alpha_limit)
        self._model = get_model(params)
        #: What the controller is told of the turbulence (:func:`design_turbulence`).
        self.design = design_turbulence(design_conditions)
        # Complementary filter of the inertial speed: pitot airspeed below 1/T_c, the
        # modelled along-path acceleration above; T_c = 5 u-gust correlation times L_u/V
        # of the design turbulence.
        length_u = gust_model(params, self.design, dt_s).length_u_m
        t_c = 5.0 * length_u / (params.v_ref * params.v_n)
        self._k_c = dt_s / t_c

    def init_state(self, d, rows, state):
        """Start the rows ``rows``: integrators at zero, the command shaper at the measured
        height (radio altimeter)."""
        state[rows, :2] = 0.0
        state[rows, 2] = d["height"][rows]
        state[rows, 3] = 1.0
        state[rows, 4] = self.params.v_ref  # a priori: the trim the episodes start from

    def _speed_estimate(self, d, v_hat: np.ndarray) -> np.ndarray:
        """One step of the complementary filter (inertial speed, v_n)."""
        p = self.params
        va = (1.0 + d["airspeed_error"]) * p.v_ref
        agw = d["alpha"] - d["pitch"] + d["flight_path"]
        x = np.column_stack([v_hat, d["flight_path"], d["pitch"], d["pitch_rate"] * p.t_n,
                             d["height"] / p.mu, np.zeros_like(v_hat)])
        u = np.column_stack([d["throttle"], d["elevator"] * p.elevator_limit])
        g = np.column_stack([agw, agw, va - v_hat])
        acc = self._model.rhs_batch(x, u, g)[:, 0]
        return v_hat + acc * self.dt_s / p.t_n + self._k_c * (va - v_hat)

    def _trims(self, h_cmd: np.ndarray, v_cmd: np.ndarray) -> np.ndarray:
        slow = trims_at_speed(self.params, h_cmd, 1.0)
        r = self.speed.target
        if r == 1.0:
            return slow
        fast = trims_at_speed(self.params, h_cmd, r)
        w = self.speed.blend(v_cmd)[:, None]
        return (1.0 - w) * slow + w * fast

    def control(self, d, state):
        """Throttle and elevator from the PID loops on the shaped height command, the speed
        command and the alpha limiter (the gains of ``agents/pid_gains.json``)."""
        g = self.g
        target = self._targets(d)
        state[:, 2], rate = self.shape(state[:, 2], target)
        state[:, 3] = self.speed(state[:, 3])
        v_cmd = state[:, 3]
        trims = self._trims(state[:, 2], v_cmd)
        thr_t, el_t, th_t = trims[:, 0], trims[:, 1], trims[:, 2]
        e = d["height"] - state[:, 2]
        integ = state[:, 0]
        # Airspeed error about the commanded speed (pitot: gusts included).
        v_err = (1.0 + d["airspeed_error"]) / v_cmd - 1.0
        # Lift hold (gust alleviation): pitch down as the airspeed rises and against the
        # vane's gust angle w/V = alpha_vane - (theta - gamma), the classical feed-forward
        # holding C_L V_air^2 (model values about 2 C_L/C_La and 1; tuned).
        alpha_gust = d["alpha"] - d["pitch"] + d["flight_path"]
        theta_cmd = (th_t - g["kp_h"] * e - g["ki_h"] * integ
                     - g["kd_h"] * (d["vertical_speed"] - rate)
                     - g.get("kff_v", 0.0) * v_err - g.get("kff_w", 0.0) * alpha_gust)
        lim = g["theta_cmd_limit"]
        # Alpha limiter (after the command limit about trim, so it has the last word): no
        # pitch command above the flight path plus the alpha limit, nor below it plus the
        # alpha floor (theta - gamma is the envelope's alpha in calm air).
        theta_sat = np.minimum(np.clip(theta_cmd, th_t - lim, th_t + lim),
                               d["flight_path"] + alpha_limit(self.params))
        if self.low_alpha_limit:
            theta_sat = np.maximum(theta_sat, d["flight_path"] + alpha_floor())
        grow = (theta_cmd == theta_sat) | (np.sign(e) == np.sign(theta_cmd - theta_sat))
        state[:, 0] = np.clip(np.where(grow, integ + e * self.dt_s, integ),
                              -g["int_limit"], g["int_limit"])
        # Inner-loop gains scheduled with dynamic pressure (pitch control power ~ V^2):
        # the tuned gains hold at v_ref.
        k_q = (self.params.v_ref / trims[:, 3]) ** 2
        elev = el_t + k_q * (g["kp_theta"] * (d["pitch"] - theta_sat)
                             + g["kq"] * d["pitch_rate"])
        # The autothrottle holds the inertial speed (not the gusts) at the command.
        state[:, 4] = self._speed_estimate(d, state[:, 4])
        v_in_err = state[:, 4] / (self.params.v_ref * v_cmd) - 1.0
        thr, state[:, 1] = self.at(thr_t, v_in_err, state[:, 1])
        return thr, elev


class ThrottlePID(Controller):
    """Throttle-only height PID (elevator untouched): WIGThrustAltitude-v0's baseline."""

    name = "pid_throttle"
    state_dim = 2  # integrator in throttle units (starts at the current throttle), command
    env_keywords = ("task",)

    def __init__(self, params=X113, action_dim=1, dt_s=C.DT_S, gains=None, *, task=None):
        super().__init__(params, action_dim, dt_s)
        #: The gains flown (``gains``, else the gains file's entry of ``task``).
        self.g = g = _gains("pid_throttle", gains, task)
        self.shape = RefShaper(g["tau_s"], g["max_rate_c"], dt_s)

    def init_state(self, d, rows, state):
        """Start the rows ``rows``: the throttle integrator at the applied throttle (a bumpless
        start), the command shaper at the measured height."""
        state[rows, 0] = d["throttle"][rows]  # bumpless start
        state[rows, 1] = d["height"][rows]

    def control(self, d, state):
        """Throttle from the PID on the shaped height command (the elevator stays fixed)."""
        g = self.g
        state[:, 1], rate = self.shape(state[:, 1], self._targets(d))
        e = d["height"] - state[:, 1]
        raw = state[:, 0] - g["kp_h"] * e - g["kd_h"] * (d["vertical_speed"] - rate)
        sat = np.clip(raw, 0.0, 1.0)
        grow = (raw == sat) | (np.sign(-e) != np.sign(raw - sat))
        state[:, 0] = np.where(grow, state[:, 0] - g["ki_h"] * e * self.dt_s, state[:, 0])
        state[:, 0] = np.clip(state[:, 0], 0.0, 1.0)
        return sat, np.zeros_like(sat)


class LQR(Controller):
    """Gain-scheduled discrete LQG: a steady-state Kalman filter with the design
    turbulence's Dryden model estimates the plant and gust states, and an LQR on the
    augmented state (integral action on the height error, gust feed-forward) flies the
    craft (``agents/lqr_design.py``).

    The filter predicts with the nonlinear model (one RK4 step of the nominal
    :class:`~wig_gym.physics.Model` with the applied controls from the observation and
    the estimated gust input) and corrects with the Kalman gain scheduled at the measured
    height; it starts from the trim speed ``v_ref`` (the prior mean), the observed
    attitude and height, and the gust states' conditional mean given the first vane and
    pitot readings. Trims are interpolated (in log height) at the shaped height command
    (:class:`RefShaper`, the equilibrium being regulated to), gains at the current
    height, so the flare's descent uses the local linearisation; trims and gains blend
    between the designs at ``v_ref`` and at the cruise ratio ``speed_ratio`` with the speed
    command (:class:`SpeedCommand`). A two-sided alpha limiter (max-select on the elevator
    at :func:`alpha_limit`, min-select at :func:`alpha_floor`) guards the stall and the
    envelope's low alpha; the height integral holds while it acts.

    ``schedule`` (a :class:`~agents.lqr_design.SpeedSchedule`) replaces the design;
    otherwise it is :func:`~agents.lqr_design.schedule_cached` at the entry's (or the
    keyword's) ``speed_ratio`` and ``weights`` for ``design_conditions``.
    """

    name = "lqr"
    state_dim = 15  # xi, h command, speed command, x_hat (5), s_hat (4), w history (3)
    env_keywords = ("task", "design_conditions")

    # slices of the state
    _XI, _CMD, _V, _X, _S, _H = 0, 1, 2, slice(3, 8), slice(8, 12), 12

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, schedule=None, gains=None, *,
                 task=None, speed_ratio=None, design_conditions=None, weights=None,
                 low_alpha_limit=True):
        super().__init__(params, action_dim, dt_s)
        if action_dim != 2:
            raise ValueError("the LQR baseline needs both controls (action_dim 2)")
        from .lqr_design import schedule_cached

        #: The gains flown (``gains``, else the gains file's entry of ``task``): shaping,
        #: ``speed_ratio`` and the weight multipliers of :data:`WEIGHT_KEYS`.
        self.g = g = _gains("lqr", gains, task)
        if weights is None:
            weights = tuple(g[k] for k in WEIGHT_KEYS)
        elif isinstance(weights, Mapping):
            weights = tuple(float(weights.get(k, 1.0)) for k in WEIGHT_KEYS)
        if schedule is None:
            ratio = g["speed_ratio"] if speed_ratio is None else speed_ratio
            SpeedCommand(params, dt_s, ratio)  # checks the ratio before the design
            schedule = schedule_cached(params, dt_s, ratio,
                                       design_turbulence(design_conditions), tuple(weights))
        self.schedule = schedule
        #: What the controller is told of the turbulence (the schedule's gust model).
        self.design: DesignTurbulence = schedule.gust.turbulence
        self.shape = RefShaper(g["tau_s"], g["max_rate_c"], dt_s)
        self._int_limit = 2.0
        self.speed = SpeedCommand(params, dt_s, target=self.schedule.ratios[1])
        #: Whether the alpha limiter also guards the low side (:func:`alpha_floor`).
        self.low_alpha_limit = bool(low_alpha_limit)
        self._gm = gm = self.schedule.gust
        self.state_dim = self._H + gm.n_delay + 1  # history w[k], ..., w[k - m - 1]
        self._model = get_model(params)
        self._cov = gm.p
        self._tc = gm.coefficients

    def _w_measured(self, d):
        va = (1.0 + d["airspeed_error"]) * self.params.v_ref * self.params.v_n
        return (d["alpha"] - d["pitch"] + d["flight_path"]) * va

    def _y(self, d):
        p = self.params
        return np.column_stack([(1.0 + d["airspeed_error"]) * p.v_ref, d["flight_path"],
                                d["pitch"], d["pitch_rate"] * p.t_n, d["height"],
                                self._w_measured(d)])

    def init_state(self, d, rows, state):
        """Start the rows ``rows``: the integral state at zero, the command at the measured
        height, the Kalman filter's state at the first observation (``v_ref``, the
        measured path, pitch, pitch rate and height) and its turbulence states at their
        mean given the gust the air data show."""
        p = self.params
        state[rows, self._XI] = 0.0
        state[rows, self._CMD] = d["height"][rows]
        state[rows, self._V] = 1.0
        state[rows, self._X] = np.column_stack([
            np.full(len(rows), p.v_ref), d["flight_path"][rows], d["pitch"][rows],
            d["pitch_rate"][rows] * p.t_n, d["height"][rows] / p.mu])
        w = self._w_measured(d)[rows]
        s = np.zeros((len(rows), 4))
        s[:, :3] = np.outer(w, self._cov[:3, 2] / self._cov[2, 2])  # E[s0, s1 | s2 = w]
        s[:, 3] = d["airspeed_error"][rows] * p.v_ref * p.v_n / self._gm.cu3  # v = v_ref
        state[rows, self._S] = s
        state[rows, self._H:] = w[:, None]

    def _estimate(self, d, state, rows):
        """Kalman predict (nonlinear model) and correct, in place, for ``rows``."""
        p, gm, s = self.params, self._gm, self.schedule
        st = state[rows]
        xh, sh, hist = st[:, self._X], st[:, self._S], st[:, self._H:]
        # The envs' own tail delay and gust input (wig_gym.physics.gusts), on the estimate;
        # the history holds w[k], w[k - 1], ...: ring position r is column (L - r) mod L.
        hl = hist.shape[1]
        wt = gusts.tail_delay(NUMPY, lambda r: hist[:, (hl - int(r)) % hl], 0.0, float(hl),
                              float(gm.lag_m), 1.0 - gm.lag_f, gm.lag_f)
        gust = np.column_stack(gusts.gust_input(NUMPY, xh[:, 0], hist[:, 0], wt,
                                                gm.cu3 * sh[:, 3], p.v_n, 1.0 / p.v_n))
        ctrl = np.column_stack([d["throttle"][rows], d["elevator"][rows] * p.elevator_limit])
        y6 = np.column_stack([xh, np.zeros(len(rows))])
        if len(rows) <= 8:  # the float path is much faster on a few rows (same arithmetic)
            step = self._model.step_scalar
            xp = np.array([step(y6[i].tolist(), ctrl[i].tolist(), s.dt_tau,
                                gust[i].tolist())[:5] for i in range(len(rows))])
        else:
            xp = self._model.step_batch(y6, ctrl, s.dt_tau, gust)[:, :5]
        # The envs' Dryden update (wig_gym.physics.turbulence) without noise: the prediction.
        zero = np.zeros(len(rows))
        sp = np.column_stack(turbulence.dryden_step(NUMPY, self._tc, *sh.T, zero, zero, zero,
                                                    zero)[:4])
        y = self._y(d)[rows]
        pred = np.column_stack([xp[:, 0] + gm.cu3 * sp[:, 3] / p.v_n, xp[:, 1], xp[:, 2],
                                xp[:, 3], p.mu * xp[:, 4], sp[:, 2]])
        lg = s.batch("kalman", d["height"][rows], st[:, self._V])
        corr = np.einsum("nij,nj->ni", lg, y - pred)
        state[rows, self._X] = xp + corr[:, :5]
        state[rows, self._S] = sp + corr[:, 5:]
        hist = np.roll(hist, 1, axis=1)
        hist[:, 0] = y[:, 5]
        state[rows, self._H:] = hist

    def control(self, d, state):
        """Throttle and elevator from the gain-scheduled LQR on the Kalman filter's estimate
        (state and gusts), after the filter's update with this observation."""
        s = self.schedule
        rows = np.nonzero(~self._fresh)[0]  # rows starting afresh have no prediction
        if len(rows):
            self._estimate(d, state, rows)
        state[:, self._CMD], _ = self.shape(state[:, self._CMD], self._targets(d))
        state[:, self._V] = self.speed(state[:, self._V])
        cmd, vr, h = state[:, self._CMD], state[:, self._V], d["height"]
        u_t, x_t = s.sample(cmd, vr, "u_trim", "x_trim")
        parts = [state[:, self._X] - x_t, state[:, self._XI], state[:, self._S],
                 state[:, self._H + 1:]]
        k = s.batch("gains", h, vr)
        u = u_t - np.einsum("nij,nj->ni", k, np.column_stack(parts))
        # Alpha limiter (max-select on the elevator): the nose-up command is capped by an
        # alpha-hold loop at alpha_limit, with the LQR's own pitch and pitch-rate gains
        # acting on alpha - alpha_limit in place of the pitch error; likewise (min-select)
        # the nose-down command by an alpha-hold loop at alpha_floor. (The LQR's pitch
        # gain is negative, so the floor's elevator is always the larger: at most one acts.)
        xh = state[:, self._X]
        alpha = xh[:, 2] - xh[:, 1]
        a_lim = alpha_limit(self.params)
        de_prot = u_t[:, 1] - k[:, 1, 2] * (alpha - a_lim) - k[:, 1, 3] * xh[:, 3]
        limited = de_prot > u[:, 1]
        u[:, 1] = np.where(limited, de_prot, u[:, 1])
        e = h - cmd
        hold = limited & (e < 0.0)
        if self.low_alpha_limit:
            de_floor = u_t[:, 1] - k[:, 1, 2] * (alpha - alpha_floor()) - k[:, 1, 3] * xh[:, 3]
            floored = de_floor < u[:, 1]
            u[:, 1] = np.where(floored, de_floor, u[:, 1])
            hold |= floored & (e > 0.0)
        # Integral of the h/c error (per tau), clamped, and held while an alpha limiter
        # holds the climb or descent it asks for (anti-windup).
        xi = state[:, self._XI]
        xi = np.where(hold, xi, xi + e * self.dt_s / self.params.t_n)
        state[:, self._XI] = np.clip(xi, -self._int_limit, self._int_limit)
        return u[:, 0], u[:, 1]


CONTROLLERS: dict[str, type[Controller]] = {
    c.name: c for c in (OpenLoop, Autothrottle, PID, ThrottlePID, LQR)
}

#: Which controllers apply to which task (throttle-only task: no elevator loops).
APPLICABLE: dict[str, tuple[str, ...]] = {
    "WIGHeight-v0": ("open_loop", "autothrottle", "pid", "lqr"),
    "WIGFlare-v0": ("open_loop", "autothrottle", "pid", "lqr"),
    "WIGThrustAltitude-v0": ("open_loop", "pid_throttle"),
}


def make_controller(name: str, env: Any, design: VehicleParams | None = None,
                    **kwargs: Any) -> Controller:
    """Build controller ``name`` for ``env`` (a single env or a vector env).

    ``design``: the vehicle the controller's model (trims, the LQR's linearisation, the
    filters) is built from; None: the env's constructor ``params`` (its nominal vehicle).
    ``kwargs`` go to the constructor (e.g. ``gains``, ``speed_ratio``,
    ``design_conditions``); see :meth:`Controller.from_env` for what is read off the env.
    """
    if name == "mpc":  # the MPC baseline (agents/mpc.py; imported here: it needs osqp)
        from .mpc import MPC

        return MPC.from_env(env, design=design, **kwargs)
    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {sorted(CONTROLLERS)}, got {name!r}")
    return CONTROLLERS[name].from_env(env, design=design, **kwargs)
