"""Classical baselines with an SB3-like interface.

Every controller is built from an env (:func:`make_controller` or the class's
``from_env``) and sees only the observation. It exposes

    predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)

like an SB3 model: ``obs`` is one observation ``(10,)`` or a batch ``(N, 10)``; the
controller's memory (integrators, latched trims) travels in ``state`` (an array of
shape ``(N, k)``, as SB3's recurrent policies do), and rows whose ``episode_start`` is
true are re-initialised. ``state=None`` starts every row afresh.

What each controller uses of the observation (decoded with the constants of
:mod:`wig_gym.envs.constants`):

=================  ==========================================================================
``open_loop``      nothing but the target height (``height - height_error``) at the first
                   step: it holds that height's trim controls for the whole episode
``autothrottle``   elevator at trim (as open loop); throttle from an airspeed-hold PI loop
                   (``airspeed_error``) - the note's stabilisation of the P-branch
``pid``            height-hold PID on the elevator (height error, integral, vertical speed
                   as the derivative on measurement) commanding pitch, a pitch/pitch-rate
                   inner loop, anti-windup, plus the autothrottle
``pid_throttle``   throttle-only height PID (height error, integral, vertical speed) for
                   WIGThrustAltitude-v0, bumpless from the current throttle
``lqr``            full-state gain-scheduled discrete LQR (``agents/lqr_design.py``): speed
                   from ``airspeed_error``, flight path, pitch, pitch rate, height, plus the
                   integral of the height error it keeps itself
=================  ==========================================================================

Gains of the PID loops are in ``agents/pid_gains.json``, written by
``python -m agents.tune_pid`` (seeded tuning episodes disjoint from every evaluation
seed). Physical conventions: positive elevator is trailing edge down (nose-down
moment, ``C_mde < 0``).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from wig_gym.envs import constants as C
from wig_gym.physics import X113, VehicleParams, trim

GAINS_FILE = Path(__file__).resolve().parent / "pid_gains.json"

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


def load_gains(path: Path = GAINS_FILE) -> dict[str, dict[str, float]]:
    """The tuned PID gains; a missing or malformed file is a clear error."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"PID gains file {path} is missing; run "
                                "`python -m agents.tune_pid` to create it") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"PID gains file {path} is not valid JSON: {e}") from None
    return data["gains"]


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

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> Controller:
        base = env.unwrapped if hasattr(env, "unwrapped") else env
        params = getattr(base, "params", X113)
        space = getattr(env, "single_action_space", env.action_space)
        return cls(params=params, action_dim=int(space.shape[0]), **kwargs)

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
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs.reshape(-1, len(C.OBS_NAMES))
        if not np.isfinite(obs).all():
            raise ValueError("observation must be finite")
        n = obs.shape[0]
        d = decode(obs)
        if state is None:
            state = np.zeros((n, self.state_dim))
            fresh = np.ones(n, dtype=bool)
        else:
            state = np.array(state, dtype=np.float64).reshape(n, self.state_dim)
            fresh = (np.zeros(n, dtype=bool) if episode_start is None
                     else np.asarray(episode_start, dtype=bool).reshape(n))
        if fresh.any():
            self.init_state(d, np.nonzero(fresh)[0], state)
        thr, elev = self.control(d, state)
        a_thr = 2.0 * np.clip(thr, 0.0, 1.0) - 1.0
        if self.action_dim == 1:
            action = a_thr[:, None]
        else:
            a_el = np.clip(elev / self.params.elevator_limit, -1.0, 1.0)
            action = np.column_stack([a_thr, a_el])
        action = action.astype(np.float32)
        return (action[0] if single else action), state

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
        for r in rows:
            thr, el, _, _ = trim_at(self.params, float(self._targets(d)[r]))
            state[r] = (thr, el)

    def control(self, d, state):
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
        # Integrate only while unsaturated or when integrating back out of saturation.
        grow = (raw == sat) | (np.sign(v_err) != np.sign(raw - sat))
        integ = np.where(grow, integ + v_err * self.dt, integ)
        return sat, integ


class Autothrottle(Controller):
    """Elevator at trim, throttle by airspeed hold."""

    name = "autothrottle"
    state_dim = 3  # throttle trim, elevator trim, airspeed integral

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, gains=None):
        super().__init__(params, action_dim, dt_s)
        g = gains or load_gains()["autothrottle"]
        self.at = AirspeedHold(g, dt_s)

    def init_state(self, d, rows, state):
        for r in rows:
            thr, el, _, _ = trim_at(self.params, float(self._targets(d)[r]))
            state[r] = (thr, el, 0.0)

    def control(self, d, state):
        thr, state[:, 2] = self.at(state[:, 0], d["airspeed_error"], state[:, 2])
        return thr, state[:, 1].copy()


class PID(Controller):
    """Height PID -> pitch command -> elevator (pitch and pitch-rate feedback), with
    the airspeed-hold autothrottle. Trims follow the target height (scheduled); the
    height command is shaped by :class:`RefShaper`."""

    name = "pid"
    state_dim = 3  # height-error integral (chord s), airspeed integral, shaped command

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, gains=None):
        super().__init__(params, action_dim, dt_s)
        g = gains or load_gains()
        self.g = g["pid"]
        self.at = AirspeedHold(g["autothrottle"], dt_s)
        self.shape = RefShaper(g["shaping"]["tau_s"], g["shaping"]["max_rate_c"], dt_s)

    def init_state(self, d, rows, state):
        state[rows, :2] = 0.0
        state[rows, 2] = d["height"][rows]

    def control(self, d, state):
        g = self.g
        target = self._targets(d)
        state[:, 2], rate = self.shape(state[:, 2], target)
        trims = np.array([trim_at(self.params, float(h)) for h in state[:, 2]])
        thr_t, el_t, th_t = trims[:, 0], trims[:, 1], trims[:, 2]
        e = d["height"] - state[:, 2]
        integ = state[:, 0]
        theta_cmd = (th_t - g["kp_h"] * e - g["ki_h"] * integ
                     - g["kd_h"] * (d["vertical_speed"] - rate))
        lim = g["theta_cmd_limit"]
        theta_sat = np.clip(theta_cmd, th_t - lim, th_t + lim)
        grow = (theta_cmd == theta_sat) | (np.sign(e) == np.sign(theta_cmd - theta_sat))
        state[:, 0] = np.clip(np.where(grow, integ + e * self.dt_s, integ),
                              -g["int_limit"], g["int_limit"])
        elev = el_t + g["kp_theta"] * (d["pitch"] - theta_sat) + g["kq"] * d["pitch_rate"]
        thr, state[:, 1] = self.at(thr_t, d["airspeed_error"], state[:, 1])
        return thr, elev


class ThrottlePID(Controller):
    """Throttle-only height PID (elevator untouched): WIGThrustAltitude-v0's baseline."""

    name = "pid_throttle"
    state_dim = 2  # integrator in throttle units (starts at the current throttle), command

    def __init__(self, params=X113, action_dim=1, dt_s=C.DT_S, gains=None):
        super().__init__(params, action_dim, dt_s)
        g = gains or load_gains()
        self.g = g["pid_throttle"]
        self.shape = RefShaper(g["shaping"]["tau_s"], g["shaping"]["max_rate_c"], dt_s)

    def init_state(self, d, rows, state):
        state[rows, 0] = d["throttle"][rows]  # bumpless start
        state[rows, 1] = d["height"][rows]

    def control(self, d, state):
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
    """Gain-scheduled discrete LQR with integral action on the height error.

    Trims are interpolated (in log height) at the shaped height command
    (:class:`RefShaper`, the equilibrium being regulated to), gains at the current
    height, so the flare's descent uses the local linearisation.
    """

    name = "lqr"
    state_dim = 2  # integral of h/c error over tau, shaped command

    def __init__(self, params=X113, action_dim=2, dt_s=C.DT_S, schedule=None, gains=None):
        super().__init__(params, action_dim, dt_s)
        if action_dim != 2:
            raise ValueError("the LQR baseline needs both controls (action_dim 2)")
        self.schedule = schedule or _schedule_cached(params, dt_s)
        g = (gains or load_gains())["shaping"]
        self.shape = RefShaper(g["tau_s"], g["max_rate_c"], dt_s)
        self._int_limit = 2.0

    def init_state(self, d, rows, state):
        state[rows, 0] = 0.0
        state[rows, 1] = d["height"][rows]

    def control(self, d, state):
        p = self.params
        s = self.schedule
        state[:, 1], _ = self.shape(state[:, 1], self._targets(d))
        cmd = state[:, 1]
        n = len(cmd)
        thr = np.empty(n)
        elev = np.empty(n)
        tn = p.t_n
        x = np.column_stack([
            (1.0 + d["airspeed_error"]) * p.v_ref,
            d["flight_path"],
            d["pitch"],
            d["pitch_rate"] * tn,  # rad/s -> per tau
            d["height"] / p.mu,
        ])
        for i in range(n):
            k, _, _ = s.at(float(d["height"][i]))
            _, x_t, u_t = s.at(float(cmd[i]))
            dx = np.append(x[i] - x_t, state[i, 0])
            thr[i], elev[i] = u_t - k @ dx
        # Integral of the h/c error (per tau), clamped (anti-windup).
        state[:, 0] = np.clip(state[:, 0] + (d["height"] - cmd) * self.dt_s / tn,
                              -self._int_limit, self._int_limit)
        return thr, elev


@lru_cache(maxsize=16)
def _schedule_cached(params: VehicleParams, dt_s: float):
    from .lqr_design import design_schedule

    return design_schedule(params, dt_seconds=dt_s)


CONTROLLERS: dict[str, type[Controller]] = {
    c.name: c for c in (OpenLoop, Autothrottle, PID, ThrottlePID, LQR)
}

#: Which controllers apply to which task (throttle-only task: no elevator loops).
APPLICABLE: dict[str, tuple[str, ...]] = {
    "WIGHeight-v0": ("open_loop", "autothrottle", "pid", "lqr"),
    "WIGFlare-v0": ("open_loop", "autothrottle", "pid", "lqr"),
    "WIGThrustAltitude-v0": ("open_loop", "pid_throttle"),
}


def make_controller(name: str, env: Any, **kwargs: Any) -> Controller:
    """Build controller ``name`` for ``env`` (a single env or a vector env)."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {sorted(CONTROLLERS)}, got {name!r}")
    return CONTROLLERS[name].from_env(env, **kwargs)
