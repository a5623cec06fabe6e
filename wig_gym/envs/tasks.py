"""The pluggable pieces of the three tasks, shared by the single and the vector envs.

A :class:`Task` holds a task's difficulty settings and supplies

* :meth:`Task.sample` - the initial condition and command schedule of an episode
  (scalar Python, one env at a time, from that env's own ``np.random.Generator``);
* :meth:`Task.reward` and :meth:`Task.progress` - the per-step reward and the success
  bookkeeping on the task's named memory (:attr:`Task.memory_fields`) and settings
  (:attr:`Task.param_fields`), written once as code generic over the
  :class:`~wig_gym.physics.backend.Backend`, so that every backend (floats, arrays, the
  generated kernel) computes bit-identical values.

:func:`wig_gym.envs.transition.evaluate` wraps those into the per-step evaluation common
to all tasks (observation, termination, reward, success). The generic code uses only
``+ - * /``, comparisons, ``|``/``&`` on booleans and the backend's ``min``/``max``/
``abs``/``sin``/``where``: their results do not depend on the backend (IEEE arithmetic is correctly
rounded; libm and NumPy agree on ``sin``, which ``tests/test_dynamics.py`` guards).
No ``exp``/``log``/``pow``/``tanh``, whose last bits differ between libm and NumPy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from wig_gym.physics import VehicleParams, get_model
from wig_gym.physics import aero as _aero
from wig_gym.physics import dynamics as _dyn
from wig_gym.physics.backend import FLOAT, NUMPY, Backend
from wig_gym.physics.disturbances import GUST_COMPONENTS, GUST_KINDS
from wig_gym.physics.gusts import GustEvent
from wig_gym.physics.validate import check_choice, check_int, check_number, check_range_pair
from wig_gym.physics.wind import WindProfile

from . import constants as C
from .conditions import CONDITION_KEYS, RUNGS, Conditions, episode_conditions
from .state import Field

__all__ = ["ARRAY", "FLOAT", "OPTION_KEYS", "TASKS", "Backend", "EnvSetup", "Episode",
           "FlareTask", "GustEvent", "HeightTask", "Task", "ThrustAltitudeTask",
           "check_level", "check_number", "check_range_pair", "parse_gust"]

#: The NumPy backend (the name the tasks used before it moved to wig_gym.physics.backend).
ARRAY = NUMPY


def check_level(name: str, value: object) -> str:
    """A rung of :data:`~wig_gym.envs.conditions.RUNGS` (the MIL-F-8785C levels
    :data:`~wig_gym.physics.disturbances.LEVELS` are its first four), else
    ``ValueError``."""
    return check_choice(name, value, RUNGS)


#: The tabulated functions of the trim curve: alpha_t, eta_t, D_t.
_TRIM_CURVES = tuple(_aero.TABULATED.index(k) for k in ("alpha_t", "eta_t", "Dt"))


# -- physical context ------------------------------------------------------------------------


class EnvSetup:
    """The vehicle, the env geometry and the episode length: what the tasks need to draw
    and check episodes (picklable).

    Args:
        params: the vehicle.
        nose_ahead_of_cg_over_c: the lowest nose point's distance ahead of the c.g. (chords).
        episode_steps: time limit in steps.
    """

    def __init__(self, params: VehicleParams, nose_ahead_of_cg_over_c: float,
                 episode_steps: int) -> None:
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a wig_gym.physics.VehicleParams, got "
                             f"{type(params).__name__}")
        self.params = params
        self.nose_c = check_number("nose_ahead_of_cg_over_c", nose_ahead_of_cg_over_c, 0.0, 10.0)
        self.episode_steps = check_int("episode_steps", episode_steps, 1, 1_000_000)
        p = params
        self.mu = p.mu
        self.t_n = p.t_n
        self.v_n = p.v_n
        self.s_n = p.s_n
        self.chord = p.chord
        self.v_ref = p.v_ref
        self.dt_s = C.DT_S
        self.dt_tau = C.DT_S / p.t_n
        self.te_c = p.cg_to_trailing_edge_over_c
        self.tab_n = float(self.tables.n)

    @property
    def tables(self):
        """The vehicle's aerodynamic tables (cached per vehicle, not pickled)."""
        return get_model(self.params).tables

    def _curves(self, B: Backend, h: Any) -> tuple[Any, Any, Any]:
        """``(alpha_t, eta_t, D_t)`` at ``h`` (chords): the step's own spline lookup."""
        return _aero.lookup(B, self.tables, self.tab_n, 1.0 / (1.0 + B.maximum(h, 0.0)),
                            _TRIM_CURVES)

    def _trim_values(self, B: Backend, h: Any, gamma: Any, wind: WindProfile | None = None
                     ) -> tuple[Any, Any, Any, Any, Any, Any]:
        """``(v, theta, throttle, elevator, alpha, airspeed)`` on the trim curve, generic.

        In a mean wind the trim is in airspeed: the speed ``v`` over the water is what puts
        the airspeed ``V_w`` where the lift balances the weight, found by eight fixed-point
        steps ``v <- v + V_req - V_w(v)`` (``dV_w/dv ~ 1``), from the same air data as the
        step (:func:`~wig_gym.physics.dynamics.air_data`).
        """
        p = self.params
        a_t, e_t, d_t = self._curves(B, h)
        if wind is None or wind.calm:
            v = B.sqrt(B.cos(gamma) / p.cl_design)
            vw, th, cd, sd = v, a_t + gamma, 1.0, 0.0
        else:
            k = _WindK(p, wind)
            sg, cg = B.sin(gamma), B.cos(gamma)
            u = _dyn.mean_wind(B, k, p.mu * (h / p.mu))
            v = B.sqrt(cg / p.cl_design) - u * cg
            for _ in range(8):
                _, vw, cd, sd, _ = _dyn.air_data(B, k, v, sg, cg, h / p.mu)
                v = v + (B.sqrt(cg / (p.cl_design * cd + d_t * sd)) - vw)
            _, vw, cd, sd, dl = _dyn.air_data(B, k, v, sg, cg, h / p.mu)
            th = a_t + gamma - dl
        f = _dyn.thrust_factor(B, vw, p.thrust_speed_slope, self.v_ref) * p.thrust_max
        ok = f > 0.0
        drag = d_t if wind is None or wind.calm else d_t * cd - p.cl_design * sd
        thr = B.where(ok, (drag * vw * vw + B.sin(gamma)) / B.where(ok, f, 1.0), math.inf)
        return v, th, thr, e_t, a_t, vw

    def trim_batch(self, h: np.ndarray, gamma: np.ndarray, check: bool = True,
                   wind: WindProfile | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`trim` for arrays: ``(v, theta, throttle, elevator)``, bit-identical.

        ``check=False`` skips the validity checks, for starts drawn from ranges that
        :meth:`Task.check_starts` validated.
        """
        v, th, thr, e_t, a_t, vw = self._trim_values(NUMPY, h, gamma, wind)
        if not check:
            return v, th, thr, e_t
        p = self.params
        lo, hi = C.SPEED_RANGE_OVER_VREF
        good = ((thr >= 0.0) & (thr <= 1.0) & (np.abs(e_t) <= p.elevator_limit)
                & (a_t > C.ALPHA_MIN_RAD) & (a_t < p.alpha_stall - p.stall_width)
                & (np.abs(th) < C.PITCH_LIMIT_RAD) & (vw > lo * self.v_ref)
                & (vw < hi * self.v_ref) & (v > 0.0))
        if not good.all():
            j = int(np.flatnonzero(~good)[0])
            self.trim("params", float(h[j]), float(gamma[j]), wind)  # raises the same error
        return v, th, thr, e_t

    def trim(self, name: str, h: float, gamma: float = 0.0, wind: WindProfile | None = None
             ) -> tuple[tuple[float, ...], tuple[float, float]]:
        """Steady flight at ``C_L = cl_design`` at height ``h`` (chords) on path ``gamma``.

        On the model's reference trim curve ``alpha = alpha_t(h)``, ``eta = eta_t(h)``
        the lift coefficient is ``C_L0`` and the moment zero exactly, so the trim is
        analytic in calm air: ``v = sqrt(cos(gamma)/C_L0)``, throttle from Eq. (1). Same
        spline values as the step (no root finding, a few microseconds). In a mean wind
        (``wind``) the airspeed is trimmed and ``v`` is the speed over the water.

        Raises:
            ValueError: naming ``name`` when the trim needs controls out of range or
                flies outside the envelope.
        """
        p = self.params
        v, th, thr, e_t, a_t, vw = self._trim_values(FLOAT, h, gamma, wind)
        problem = None
        if not 0.0 <= thr <= 1.0:
            problem = f"throttle {thr:.3f} outside [0, 1]"
        elif abs(e_t) > p.elevator_limit:
            problem = f"elevator {e_t:.3f} rad outside +-{p.elevator_limit:.3f}"
        elif not C.ALPHA_MIN_RAD < a_t < p.alpha_stall - p.stall_width:
            problem = (f"alpha {a_t:.3f} rad outside ({C.ALPHA_MIN_RAD:g}, "
                       f"alpha_stall - stall_width = {p.alpha_stall - p.stall_width:.3f})")
        elif abs(th) >= C.PITCH_LIMIT_RAD:
            problem = f"pitch {th:.3f} rad outside +-{C.PITCH_LIMIT_RAD:g}"
        elif not v > 0.0:
            problem = f"a speed over the water of {v:.3f} v_n (the wind exceeds the airspeed)"
        lo, hi = C.SPEED_RANGE_OVER_VREF
        if problem is None and not lo * self.v_ref < vw < hi * self.v_ref:
            problem = f"airspeed {vw:.3f} v_n outside the envelope"
        if problem is not None:
            raise ValueError(f"{name}: no trim for these params at h/c = {h:g}, "
                             f"gamma = {gamma:g} rad: needs {problem}")
        return (v, gamma, th, 0.0, h / self.mu, 0.0), (thr, e_t)

    def check_start(self, h: float, gamma: float = 0.0, wind: WindProfile | None = None
                    ) -> None:
        """``ValueError`` unless the trim at ``h`` exists and clears the surface."""
        state = self.trim("params", h, gamma, wind)[0]
        if self.clearance_c(h, state[2]) <= 0.0:
            raise ValueError(f"params: the trim at h/c = {h:g} puts the craft on the surface "
                             f"(check nose_ahead_of_cg_over_c and "
                             f"cg_to_trailing_edge_over_c)")

    def clearance_c(self, h: float, theta: float) -> float:
        """Height of the lowest point (trailing edge or nose) in chords."""
        return _dyn.clearance(FLOAT, h, theta, self.te_c, self.nose_c)


class _WindK:
    """The fields :func:`~wig_gym.physics.dynamics.air_data` reads, for a trim in wind."""

    def __init__(self, params: VehicleParams, wind: WindProfile) -> None:
        self.mu = params.mu
        for k, x in wind.coefficients(params).items():
            setattr(self, k, x)


# -- episodes and options --------------------------------------------------------------------


@dataclass(frozen=True)
class Episode:
    """The initial condition and commands of one episode (scalars)."""

    state: tuple[float, ...]
    control: tuple[float, float]
    targets_c: tuple[float, ...]
    gust_level: str
    gust: GustEvent | None
    conditions: Conditions = Conditions()  # noqa: RUF009 - frozen, so shared safely
    #: The episode's random inputs given by ``options["noise"]`` (an
    #: :class:`~wig_gym.envs.noise.EpisodeNoise`; None: all drawn from the generator).
    noise: Any = None

    @property
    def wind(self) -> WindProfile | None:
        """The episode's mean wind (None: calm)."""
        return self.conditions.wind


OPTION_KEYS: tuple[str, ...] = ("target_height_c", "target_heights_c", "initial_height_c",
                                "initial_state", "initial_control", "gust_level", "gust",
                                *CONDITION_KEYS, "noise")

_GUST_KEYS = ("kind", "amplitude_mps", "half_width_m", "start_s", "start_x_m", "component")


def parse_gust(value: object, v_ref_mps: float) -> GustEvent:
    """Validate ``options["gust"]``."""
    if not isinstance(value, Mapping):
        raise ValueError(f"options['gust'] must be a dict with keys {_GUST_KEYS}, got {value!r}")
    bad = _unknown_keys(value, _GUST_KEYS)
    if bad:
        raise ValueError(f"options['gust'] has unknown keys {bad}; allowed {_GUST_KEYS}")
    kind = value.get("kind", "1-cosine")
    if kind not in GUST_KINDS:
        raise ValueError(f"options['gust']['kind'] must be one of {GUST_KINDS}, got {kind!r}")
    comp = value.get("component", "vertical")
    if comp not in GUST_COMPONENTS:
        raise ValueError(f"options['gust']['component'] must be one of {GUST_COMPONENTS}, "
                         f"got {comp!r}")
    amp = check_number("options['gust']['amplitude_mps']", value.get("amplitude_mps", 3.0),
                       -30.0, 30.0)
    width = check_number("options['gust']['half_width_m']", value.get("half_width_m", 15.0),
                         0.1, 1000.0)
    if "start_s" in value and "start_x_m" in value:
        raise ValueError("options['gust'] takes at most one of start_s and start_x_m")
    if "start_x_m" in value:
        x0 = check_number("options['gust']['start_x_m']", value["start_x_m"], -1e5, 1e5)
    else:
        x0 = check_number("options['gust']['start_s']", value.get("start_s", 5.0), 0.0,
                          3600.0) * v_ref_mps
    return GustEvent(kind=kind, amplitude_mps=amp, half_width_m=width, start_x_m=x0,
                     component=comp)


def _check_options(options: Mapping[str, Any] | None) -> Mapping[str, Any]:
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    bad = _unknown_keys(options, OPTION_KEYS)
    if bad:
        raise ValueError(f"unknown reset options {bad}; allowed {OPTION_KEYS}")
    return options


def _unknown_keys(keys: Any, allowed: Sequence[str]) -> list[Any]:
    """The keys not in ``allowed``, sorted by their repr (keys of mixed types, such as
    ``1`` and ``"a"``, do not compare)."""
    return sorted((k for k in keys if not (isinstance(k, str) and k in allowed)), key=repr)


def parse_target_heights(value: object, n_segments: int, h_max_c: float) -> tuple[float, ...]:
    """``options["target_heights_c"]``: one height (chords) per command segment, as a
    sequence or a 1-D NumPy array of ``n_segments`` finite numbers in ``[0.02, h_max_c]``."""
    name = "options['target_heights_c']"
    ok = (isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))
          and np.ndim(value) == 1 and len(value) == n_segments)
    if not ok:
        raise ValueError(f"{name} must be a sequence (or 1-D array) of {n_segments} heights "
                         f"in [0.02, {h_max_c:g}] chords (one per command segment), "
                         f"got {value!r}")
    return tuple(check_number(f"{name}[{i}]", x, 0.02, h_max_c)
                 for i, x in enumerate(value))  # type: ignore[arg-type]


def _check_state(ph: EnvSetup, task: Task, value: object) -> tuple[float, ...]:
    """``options["initial_state"]``: the model state inside the flight envelope."""
    name = "options['initial_state']"
    try:
        vals = [float(x) for x in value]  # type: ignore[union-attr]
    except (TypeError, ValueError):
        vals = []
    if len(vals) != 6 or not all(math.isfinite(x) for x in vals):
        raise ValueError(f"{name} must be 6 finite numbers (v, gamma, theta, q, z, x) in the "
                         f"model's units (wig_gym.physics.STATE_NAMES), got {value!r}")
    v, gam, th, q, z, _x = vals
    lo, hi = C.SPEED_RANGE_OVER_VREF
    h = z * ph.mu
    checks = [
        ("v", v, lo * ph.v_ref, hi * ph.v_ref),
        ("gamma", gam, -C.FLIGHT_PATH_LIMIT_RAD, C.FLIGHT_PATH_LIMIT_RAD),
        ("theta", th, -C.PITCH_LIMIT_RAD, C.PITCH_LIMIT_RAD),
        ("q", q, -C.PITCH_RATE_LIMIT_RAD_S * ph.t_n, C.PITCH_RATE_LIMIT_RAD_S * ph.t_n),
        ("theta - gamma", th - gam, C.ALPHA_MIN_RAD, ph.params.alpha_stall),
        ("mu*z (h/c)", h, 0.0, task.h_max_c),
    ]
    for label, x, a, b in checks:
        if not a <= x <= b:
            raise ValueError(f"{name}: {label} must lie in [{a:g}, {b:g}] (the flight "
                             f"envelope), got {x:g}")
    if ph.clearance_c(h, th) <= 0.0:
        raise ValueError(f"{name}: the craft touches the surface (lowest point at "
                         f"{ph.clearance_c(h, th):g} chords); raise z or reduce |theta|")
    return tuple(vals)


def _check_control(ph: EnvSetup, value: object) -> tuple[float, float]:
    name = "options['initial_control']"
    try:
        thr, de = (float(x) for x in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (throttle in [0, 1], elevator in rad within "
                         f"+-elevator_limit), got {value!r}") from None
    lim = ph.params.elevator_limit
    check_number(f"{name}[0] (throttle)", thr, 0.0, 1.0)
    check_number(f"{name}[1] (elevator, rad)", de, -lim, lim)
    return thr, de


# -- tasks -----------------------------------------------------------------------------------

class Task:
    """Base class: one task's settings and its pluggable pieces."""

    #: Env id this task is registered under.
    env_id: str = ""
    #: Name of the task's kernels in the generated code (``step_<name>`` ...).
    kernel_name: str = ""
    #: Number of action components (2: throttle, elevator; 1: throttle only).
    action_dim: int = 2
    #: Upper edge of the flight envelope in height, chords.
    h_max_c: float = 4.0
    #: Gust level when neither the constructor nor reset options name one.
    default_gust_level: str = "moderate"
    #: Steps per command segment (the whole episode unless the task steps its command).
    segment_steps: int = 1 << 30
    #: Number of command segments.
    n_segments: int = 1

    def configure(self, ph: EnvSetup) -> None:
        """Check the settings against the vehicle and episode length (ValueError)."""

    def check_starts(self, ph: EnvSetup, wind: WindProfile | None = None) -> None:
        """``ValueError`` unless the trims of a dense sample of the random starts exist
        and clear the surface (every corner of the uniforms' cube plus 4096 points).

        After this the vector env's autoresets skip the per-reset checks.
        """
        n = self.n_uniform
        corners = ((np.arange(1 << min(n, 10))[:, None] >> np.arange(n)) & 1).astype(float)
        u = np.concatenate([corners, np.random.default_rng(0).random((4096, n))])
        h0, _, gamma = self.from_uniform(ARRAY, list(u.T))
        gamma = gamma * np.ones_like(h0)
        _, th, _, _ = ph.trim_batch(h0, gamma, wind=wind)
        low = _dyn.clearance(NUMPY, h0, th, ph.te_c, ph.nose_c)
        if not (low > 0.0).all():
            j = int(np.argmin(low))
            ph.check_start(float(h0[j]), float(gamma[j]), wind)  # raises naming the cause

    def settings(self) -> dict[str, Any]:
        """The difficulty settings (for repr and docs)."""
        return {}

    #: Uniform random numbers drawn per episode (one ``rng.random(n_uniform)`` call).
    n_uniform: int = 1

    def from_uniform(self, B: Backend, u: Sequence[Any]) -> tuple[Any, tuple[Any, ...], Any]:
        """``(initial height, command schedule, initial flight-path angle)`` from the
        uniforms ``u`` (floats, or arrays over envs: generic code)."""
        raise NotImplementedError

    def draw(self, rng: np.random.Generator, ph: EnvSetup,
             start: Sequence[float] | None = None) -> tuple[float, tuple[float, ...], float]:
        """Random ``(initial height, command schedule, initial flight-path angle)``, from
        the uniforms ``start`` where given (``options["noise"]["start"]``).

        Always the same draws, so that option overrides keep the stream.
        """
        u = rng.random(self.n_uniform).tolist()
        return self.from_uniform(FLOAT, u if start is None else list(start))

    def sample(self, rng: np.random.Generator, ph: EnvSetup, options: Mapping[str, Any] | None,
               default_level: str, condition_kwargs: Mapping[str, Any] | None = None,
               start: Sequence[float] | None = None) -> Episode:
        """Initial condition of an episode, with ``options`` overriding the random draws.

        The random numbers are drawn in the same order whatever the options, so that an
        override changes only what it names.
        """
        opts = _check_options(options)
        h0, targets, gamma = self.draw(rng, ph, start)
        if "target_heights_c" in opts:
            targets = parse_target_heights(opts["target_heights_c"], self.n_segments,
                                           self.h_max_c)
        if "target_height_c" in opts:
            if "target_heights_c" in opts:
                raise ValueError("give at most one of target_height_c and target_heights_c")
            hc = check_number("options['target_height_c']", opts["target_height_c"], 0.02,
                              self.h_max_c)
            targets = (hc,) * self.n_segments
        if "initial_height_c" in opts:
            h0 = check_number("options['initial_height_c']", opts["initial_height_c"], 0.02,
                              self.h_max_c)
        level = check_level("options['gust_level']", opts.get("gust_level", default_level))
        # Checked now (a bad gust is an error whatever else is wrong), placed below.
        gust = parse_gust(opts["gust"], ph.v_ref * ph.v_n) if "gust" in opts else None
        given = {k: opts[k] for k in CONDITION_KEYS if k in opts}
        cond = episode_conditions(level, {**(condition_kwargs or {}), **given}, "options: ")
        wind = cond.wind
        if "initial_state" in opts:
            if "initial_height_c" in opts:
                raise ValueError("give at most one of initial_state and initial_height_c")
            state = _check_state(ph, self, opts["initial_state"])
            if "initial_control" in opts:
                control = _check_control(ph, opts["initial_control"])
            else:
                control = ph.trim("options['initial_state']", state[4] * ph.mu, 0.0, wind)[1]
        else:
            state, control = ph.trim("options['initial_height_c']" if "initial_height_c"
                                     in opts else "params", h0, gamma, wind)
            if "initial_control" in opts:
                control = _check_control(ph, opts["initial_control"])
            if ph.clearance_c(h0, state[2]) <= 0.0:
                who = "options['initial_height_c']" if "initial_height_c" in opts else "params"
                raise ValueError(f"{who}: the trim at h/c = {h0:g} puts the craft on the "
                                 f"surface (check nose_ahead_of_cg_over_c and "
                                 f"cg_to_trailing_edge_over_c)")
        if gust is not None and "start_x_m" not in opts["gust"]:
            # start_s: where the craft is after start_s at its starting speed over the water
            # (in a headwind far less than v_ref; wig-gym <= 0.2 used v_ref, so in a gale a
            # gust "at 30 s" was met after the episode's end).
            gust = parse_gust(opts["gust"], state[0] * ph.v_n)
        return Episode(state=state, control=control, targets_c=targets, gust_level=level,
                       gust=gust, conditions=cond)

    #: The task's named memory (per-env state fields, zero at reset).
    memory_fields: tuple[Field, ...] = ()
    #: The task's settings the step reads (per-env parameter fields).
    param_fields: tuple[Field, ...] = ()

    def param_values(self, ph: EnvSetup) -> dict[str, float]:
        """The values of :attr:`param_fields` (after :meth:`configure`)."""
        return {}

    # -- the reward's shared terms (documented in docs/envs.md, "Rewards") -----------
    #: Below ``MARGIN_C`` chords of clearance (lowest point above the local surface) the
    #: safety-margin penalty rises linearly to ``W_MARGIN`` at contact: second in rank
    #: after tracking (a full step of margin lost costs half a step of perfect tracking).
    MARGIN_C = 0.2
    W_MARGIN = 0.5
    #: Energy: ``W_THRUST * throttle`` per step (thrust over its maximum). Third in rank:
    #: the trim throttle at h/c = 1 and v_ref costs about 0.04 per step.
    W_THRUST = 0.1
    #: Speed: ``W_SPEED * (ev / SPEED_SCALE)^2`` per step for the relative airspeed error
    #: ``ev``, not saturating, so cruise speed is not a free choice: 0.05 at 10 % fast,
    #: 0.8 at 40 % fast (more than the whole tracking reward).
    SPEED_SCALE = 0.1
    W_SPEED = 0.05
    #: Weight of the action-change penalty (``da2``: the squared action change, each
    #: component over its range).
    W_ACTION = 0.05

    def costs(self, B: Backend, low: Any, ev: Any, thr: Any, da2: Any) -> Any:
        """The reward's shared penalties (generic): safety margin (clearance ``low``,
        chords), energy (throttle ``thr``), speed (relative airspeed error ``ev``) and
        action change ``da2``."""
        m = B.minimum(B.maximum(1.0 - low * (1.0 / self.MARGIN_C), 0.0), 1.0)
        y = ev * (1.0 / self.SPEED_SCALE)
        return (self.W_MARGIN * m + self.W_THRUST * thr + self.W_SPEED * (y * y)
                + self.W_ACTION * da2)

    #: The task's own penalties' largest value per step (beyond :meth:`costs`).
    EXTRA_PENALTY = 0.0

    def reward_bounds(self) -> tuple[float, float]:
        """``(lowest, highest)`` reward of any step: tracking in [0, 1] less every penalty
        at its largest (a non-terminal step flies inside the envelope, so the airspeed
        error is at most 0.5; the action change ``da2`` at most 1), or
        :data:`~wig_gym.envs.constants.TERMINAL_REWARD`."""
        lo, hi = C.SPEED_RANGE_OVER_VREF
        ev = max(1.0 - lo, hi - 1.0) / self.SPEED_SCALE
        worst = (self.W_MARGIN + self.W_THRUST + self.W_SPEED * ev * ev + self.W_ACTION
                 + self.EXTRA_PENALTY)
        return min(-worst, C.TERMINAL_REWARD), 1.0

    def reward(self, B: Backend, P: Any, M: Any, e: Any, ev: Any, vs: Any, da2: Any,
               thr: Any, low: Any) -> Any:
        """The reward of a non-terminal step (generic): height error ``e`` (chords),
        relative airspeed error ``ev``, vertical speed ``vs`` (m/s), action change ``da2``,
        throttle ``thr``, clearance ``low`` (chords); ``P`` the env's parameters, ``M``
        the task memory after :meth:`progress` of this step."""
        raise NotImplementedError

    def progress(self, B: Backend, P: Any, M: Any, e: Any, vs: Any, t: Any, term: Any,
                 trunc: Any) -> Any:
        """Update the memory ``M`` (named fields) after a step at step index ``t`` and
        return whether the episode succeeded (generic). Runs before :meth:`reward`."""
        raise NotImplementedError

    @staticmethod
    def window_count(B: Backend, P: Any, M: Any, e: Any, t: Any) -> Any:
        """Count the steps of the final window (step index above ``P.window_start``)
        with ``|e| <= P.band_c`` in ``M.window_in_band_steps``; returns the count."""
        inwin = (t > P.window_start) & (B.abs(e) <= P.band_c)
        n = B.where(inwin, M.window_in_band_steps + 1.0, M.window_in_band_steps)
        M.window_in_band_steps = n
        return n

    def memory_info(self, M: Any) -> dict[str, Any]:
        """Task-specific info entries from the memory ``M`` (generic)."""
        return {}


class HeightTask(Task):
    """Hold a commanded height in the transition regime (WIGHeight-v0)."""

    env_id = "WIGHeight-v0"
    kernel_name = "height"
    h_max_c = 4.0
    # Chosen on tuning seeds by tools/choose_defaults.py (the mildest rung where the best
    # parity-tuned baseline succeeds in 20-90 % with few early ends; docs/results.md).
    default_gust_level = "gale"
    #: Height error (chords) at which the tracking reward has fallen to 1/2.
    HEIGHT_SCALE_C = 0.1

    def __init__(self, target_range_c: tuple[float, float] = (0.6, 1.8),
                 initial_offset_c: float = 0.15, band_c: float = 0.1,
                 hold_s: float = 20.0, band_share: float = 0.95) -> None:
        self.target_range_c = check_range_pair("target_range_c", target_range_c, 0.1, 3.0)
        self.initial_offset_c = check_number("initial_offset_c", initial_offset_c, 0.0, 0.5)
        self.band_c = check_number("band_c", band_c, 0.005, 1.0)
        self.hold_s = check_number("hold_s", hold_s, 0.0, 1e5)
        self.band_share = check_number("band_share", band_share, 0.0, 1.0)

    def configure(self, ph: EnvSetup) -> None:
        """Set the final window (``hold_s`` in steps, at most the episode length) and the
        steps of it needed in the band, and check the trims at the lowest and highest
        start heights (``target_range_c`` widened by ``initial_offset_c``, floored at 0.05
        chords); ValueError if one fails."""
        # Capped at the episode: a shortened episode keeps a reachable success.
        self.hold_steps = min(round(self.hold_s / ph.dt_s), ph.episode_steps)
        self.window_start = ph.episode_steps - self.hold_steps
        self.window_need = _need(self.band_share, self.hold_steps)
        lo, hi = self.target_range_c
        for h in (max(lo - self.initial_offset_c, 0.05), hi + self.initial_offset_c):
            ph.check_start(h)

    def settings(self) -> dict[str, Any]:
        """``target_range_c``, ``initial_offset_c``, ``band_c``, ``hold_s`` and
        ``band_share``."""
        return {"target_range_c": self.target_range_c, "initial_offset_c": self.initial_offset_c,
                "band_c": self.band_c, "hold_s": self.hold_s, "band_share": self.band_share}

    n_uniform = 2

    def from_uniform(self, B: Backend, u: Sequence[Any]):
        """Target uniform in ``target_range_c`` (``u[0]``), start height within
        ``+-initial_offset_c`` of it (``u[1]``, at least 0.05 chords), level flight:
        ``(h0, (target,), 0)``."""
        u0, u1 = u
        lo, hi = self.target_range_c
        target = lo + (hi - lo) * u0
        h0 = B.maximum(target + (2.0 * u1 - 1.0) * self.initial_offset_c, 0.05)
        return h0, (target,), 0.0 * u0

    memory_fields = (Field("window_in_band_steps", "steps",
                           "steps of the final window within the band so far"),)
    param_fields = (Field("band_c", "chord", "success band"),
                    Field("window_start", "steps", "the final window starts after this step"),
                    Field("window_need", "steps", "steps of the final window needed in band"))

    def param_values(self, ph: EnvSetup) -> dict[str, float]:
        """``band_c`` (chords), ``window_start`` and ``window_need`` (steps)."""
        return {"band_c": self.band_c, "window_start": float(self.window_start),
                "window_need": float(self.window_need)}

    def reward(self, B, P, M, e, ev, vs, da2, thr, low):
        """``1 / (1 + (e / 0.1)^2)`` (tracking, :attr:`HEIGHT_SCALE_C`) minus the shared
        penalties of :meth:`Task.costs` (safety margin, thrust, speed, action change)."""
        x = e * (1.0 / self.HEIGHT_SCALE_C)
        return 1.0 / (1.0 + x * x) - self.costs(B, low, ev, thr, da2)

    def progress(self, B, P, M, e, vs, t, term, trunc):
        """Count the final window's steps within ``band_c``; success at the time limit,
        not terminated, with at least ``band_share`` of the window in the band."""
        n = self.window_count(B, P, M, e, t)
        return trunc & B.logical_not(term) & (n >= P.window_need)

    def memory_info(self, M):
        """``window_in_band_s``: the time (s) of the final window spent within the band so
        far."""
        return {"window_in_band_s": M.window_in_band_steps * C.DT_S}


class FlareTask(Task):
    """Capture a ground-effect cruise height from a descent (WIGFlare-v0)."""

    env_id = "WIGFlare-v0"
    kernel_name = "flare"
    h_max_c = 7.0
    # Chosen on tuning seeds by tools/choose_defaults.py (as WIGHeight-v0's).
    default_gust_level = "severe"
    #: Height error (chords) at which the tracking reward ``1/(1 + |e|/s)`` is 1/2.
    HEIGHT_SCALE_C = 0.2
    #: Below ``NEAR_C`` chords above the target, sink beyond the capture limit is
    #: penalised each step (weight W_SINK, saturating at twice the limit).
    NEAR_C = 0.5
    W_SINK = 0.3
    #: A hard capture costs ``W_HARD`` per capture limit of excess sink (at most
    #: ``HARD_CAP`` limits) once, on the capture step: a capture at twice the limit
    #: costs 25, as much as 25 steps of perfect tracking, so diving to arrive early
    #: (which the tracking term pays for) does not pay.
    W_HARD = 25.0
    HARD_CAP = 4.0
    EXTRA_PENALTY = W_SINK + W_HARD * HARD_CAP

    def __init__(self, start_height_range_c: tuple[float, float] = (3.0, 5.0),
                 target_range_c: tuple[float, float] = (0.2, 0.4),
                 descent_deg_range: tuple[float, float] = (2.5, 3.5), band_c: float = 0.1,
                 max_capture_sink_mps: float = 0.5, hold_s: float = 20.0,
                 band_share: float = 0.95) -> None:
        self.start_height_range_c = check_range_pair("start_height_range_c",
                                                     start_height_range_c, 1.0, 6.0)
        self.target_range_c = check_range_pair("target_range_c", target_range_c, 0.1, 1.0)
        self.descent_deg_range = check_range_pair("descent_deg_range", descent_deg_range,
                                                  0.0, 10.0)
        self.band_c = check_number("band_c", band_c, 0.02, 0.5)
        self.max_capture_sink_mps = check_number("max_capture_sink_mps", max_capture_sink_mps,
                                                 0.01, 10.0)
        self.hold_s = check_number("hold_s", hold_s, 0.0, 1e5)
        self.band_share = check_number("band_share", band_share, 0.0, 1.0)
        if self.start_height_range_c[0] <= self.target_range_c[1] + self.band_c:
            raise ValueError("start_height_range_c must start above target_range_c + band_c, "
                             f"got {start_height_range_c!r} and {target_range_c!r}")

    def configure(self, ph: EnvSetup) -> None:
        """Set the final window (``hold_s``, at most the episode) and check the trims at
        the four corners of ``start_height_range_c`` x ``descent_deg_range``
        (descending); ValueError if one fails."""
        self.hold_steps = min(round(self.hold_s / ph.dt_s), ph.episode_steps)
        self.window_start = ph.episode_steps - self.hold_steps
        self.window_need = _need(self.band_share, self.hold_steps)
        for h in self.start_height_range_c:
            for d in self.descent_deg_range:
                ph.check_start(h, -math.radians(d))

    def settings(self) -> dict[str, Any]:
        """``start_height_range_c``, ``target_range_c``, ``descent_deg_range``, ``band_c``,
        ``max_capture_sink_mps``, ``hold_s`` and ``band_share``."""
        return {"start_height_range_c": self.start_height_range_c,
                "target_range_c": self.target_range_c,
                "descent_deg_range": self.descent_deg_range, "band_c": self.band_c,
                "max_capture_sink_mps": self.max_capture_sink_mps, "hold_s": self.hold_s,
                "band_share": self.band_share}

    n_uniform = 3

    def from_uniform(self, B: Backend, u: Sequence[Any]):
        """Start height, target and descent angle each uniform in their range
        (``u[0..2]``): ``(h0, (target,), -descent)``, the angle in rad (negative:
        descending)."""
        u0, u1, u2 = u
        a, b = self.start_height_range_c
        h0 = a + (b - a) * u0
        a, b = self.target_range_c
        target = a + (b - a) * u1
        a, b = self.descent_deg_range
        gamma = -(a + (b - a) * u2) * (math.pi / 180.0)
        return h0, (target,), gamma

    memory_fields = (Field("captured", "bool", "the height was captured (within the band)"),
                     Field("capture_sink_mps", "m/s", "sink rate at capture"),
                     Field("hard_capture", "1", "excess sink over the limit, in limits, on "
                           "the capture step (0 on every other step)"),
                     Field("window_in_band_steps", "steps",
                           "steps of the final window within the band so far"))
    param_fields = (Field("band_c", "chord", "capture band"),
                    Field("max_sink_mps", "m/s", "largest sink rate at capture"),
                    Field("inv_max_sink", "s/m", "1 / max_sink_mps"),
                    Field("window_start", "steps", "the final window starts after this step"),
                    Field("window_need", "steps", "steps of the final window needed in band"))

    def param_values(self, ph: EnvSetup) -> dict[str, float]:
        """``band_c`` (chords), ``max_sink_mps`` (``max_capture_sink_mps``, m/s), its
        inverse ``inv_max_sink`` (s/m), ``window_start`` and ``window_need`` (steps)."""
        return {"band_c": self.band_c, "max_sink_mps": self.max_capture_sink_mps,
                "inv_max_sink": 1.0 / self.max_capture_sink_mps,
                "window_start": float(self.window_start),
                "window_need": float(self.window_need)}

    def reward(self, B, P, M, e, ev, vs, da2, thr, low):
        """``1 / (1 + |e| / 0.2) - 0.3 s - 25 hard`` minus the shared penalties of
        :meth:`Task.costs`: tracking (:attr:`HEIGHT_SCALE_C`), the sink penalty
        ``s = min(max(-vs - max_sink_mps, 0) / max_sink_mps, 1)`` while ``e < NEAR_C``
        (0.5 chords), else 0 (:attr:`W_SINK`), and the hard-capture cost on the capture
        step (:attr:`W_HARD`, ``hard`` the excess sink in limits, at most
        :attr:`HARD_CAP`)."""
        excess = B.minimum(B.maximum(-vs - P.max_sink_mps, 0.0) * P.inv_max_sink, 1.0)
        return (1.0 / (1.0 + B.abs(e) * (1.0 / self.HEIGHT_SCALE_C))
                - self.W_SINK * B.where(e < self.NEAR_C, excess, 0.0)
                - self.W_HARD * M.hard_capture - self.costs(B, low, ev, thr, da2))

    def progress(self, B, P, M, e, vs, t, term, trunc):
        """Mark the capture (first step with ``|e| <= band_c``), record its sink rate
        ``-vs`` (m/s) and its excess over the limit (``hard_capture``, that step only),
        and count the final window's steps in the band; success at the time limit, not
        terminated, when captured at a sink of at most ``max_sink_mps`` with at least
        ``band_share`` of the final window in the band."""
        in_band = B.abs(e) <= P.band_c
        newly = (M.captured < 0.5) & in_band
        sink = B.where(newly, -vs, M.capture_sink_mps)
        captured = B.where(newly, 1.0, M.captured)
        hard = B.minimum(B.maximum(-vs - P.max_sink_mps, 0.0) * P.inv_max_sink, self.HARD_CAP)
        M.hard_capture = B.where(newly, hard, 0.0)
        M.captured, M.capture_sink_mps = captured, sink
        n = self.window_count(B, P, M, e, t)
        return (trunc & B.logical_not(term) & (captured > 0.5) & (sink <= P.max_sink_mps)
                & (n >= P.window_need))

    def memory_info(self, M):
        """``captured`` (bool), ``capture_sink_mps`` (sink rate at capture, m/s; 0 before
        it) and ``window_in_band_s`` (time of the final window in the band so far, s)."""
        return {"captured": M.captured > 0.5, "capture_sink_mps": M.capture_sink_mps,
                "window_in_band_s": M.window_in_band_steps * C.DT_S}


class ThrustAltitudeTask(Task):
    """Step between ground-effect heights by throttle alone (WIGThrustAltitude-v0)."""

    env_id = "WIGThrustAltitude-v0"
    kernel_name = "thrust_altitude"
    action_dim = 1
    h_max_c = 2.0
    # None: Fig. 3b is a deterministic step response, and throttle alone cannot reject
    # the headwind turbulence (a PD throttle loop in "light" turbulence lasts ~6 s).
    default_gust_level = "none"
    #: Height error (chords) at which the tracking reward has fallen to 1/2.
    HEIGHT_SCALE_C = 0.05
    #: No speed cost: the throttle is the height control, the speed follows.
    W_SPEED = 0.0
    #: Weight of the throttle-change penalty ``da_throttle^2 / 4``.
    W_ACTION = 0.05

    def __init__(self, target_range_c: tuple[float, float] = (0.15, 0.45),
                 step_range_c: tuple[float, float] = (0.05, 0.2), segment_s: float = 15.0,
                 band_c: float = 0.05, settle_window_s: float = 5.0, band_share: float = 0.95,
                 pitch_damper_s: float = 0.0) -> None:
        self.target_range_c = check_range_pair("target_range_c", target_range_c, 0.05, 1.0)
        self.step_range_c = check_range_pair("step_range_c", step_range_c, 0.0, 0.95)
        self.segment_s = check_number("segment_s", segment_s, 0.1, 1e5)
        self.band_c = check_number("band_c", band_c, 0.005, 0.5)
        self.settle_window_s = check_number("settle_window_s", settle_window_s, 0.0, 1e5)
        self.band_share = check_number("band_share", band_share, 0.0, 1.0)
        self.pitch_damper_s = check_number("pitch_damper_s", pitch_damper_s, 0.0, 5.0)
        if self.settle_window_s > self.segment_s:
            raise ValueError(f"settle_window_s must be in [0, segment_s = {self.segment_s:g}], "
                             f"got {settle_window_s!r}")

    def configure(self, ph: EnvSetup) -> None:
        """Derive the command schedule from the episode: ``segment_steps`` (``segment_s``
        in steps, at least 1), ``n_segments`` (enough to cover the episode),
        ``window_steps`` (``settle_window_s`` in steps), the settle steps the episode
        holds and how many of them success needs (``band_share``), and ``n_uniform``
        (``1 + 2 n_segments``); check the trims at both ends of ``target_range_c``
        (ValueError)."""
        self.segment_steps = max(round(self.segment_s / ph.dt_s), 1)
        self.n_segments = -(-ph.episode_steps // self.segment_steps)
        self.window_steps = round(self.settle_window_s / ph.dt_s)
        t = np.arange(1, ph.episode_steps + 1)
        end = (np.minimum(t // self.segment_steps, self.n_segments - 1) + 1) * self.segment_steps
        self.settle_steps = int(np.count_nonzero(t >= end - self.window_steps))
        self.settle_need = _need(self.band_share, self.settle_steps)
        self.n_uniform = 1 + 2 * self.n_segments
        for h in self.target_range_c:
            ph.check_start(h)

    def settings(self) -> dict[str, Any]:
        """``target_range_c``, ``step_range_c``, ``segment_s``, ``band_c``,
        ``settle_window_s``, ``band_share`` and ``pitch_damper_s``."""
        return {"target_range_c": self.target_range_c, "step_range_c": self.step_range_c,
                "segment_s": self.segment_s, "band_c": self.band_c,
                "settle_window_s": self.settle_window_s, "band_share": self.band_share,
                "pitch_damper_s": self.pitch_damper_s}

    def from_uniform(self, B: Backend, u: Sequence[Any]):
        """Start height uniform in ``target_range_c`` (``u[0]``); each segment's target
        steps from the previous one by a size uniform in ``step_range_c``
        (``u[1 + 2j]``), up when ``u[2 + 2j] < 0.5``, the direction flipped where the
        step would leave ``target_range_c`` and the result clamped to it; level flight:
        ``(h0, targets, 0)``."""
        lo, hi = self.target_range_c
        h0 = lo + (hi - lo) * u[0]
        a, b = self.step_range_c
        targets = []
        h = h0
        for j in range(self.n_segments):
            step = a + (b - a) * u[1 + 2 * j]
            up = u[2 + 2 * j] < 0.5
            # Flip the direction when the step would leave the range, then clamp.
            flip = (up & (h + step > hi)) | (B.logical_not(up) & (h - step < lo))
            up = up ^ flip
            h = B.minimum(B.maximum(B.where(up, h + step, h - step), lo), hi)
            targets.append(h)
        return h0, tuple(targets), 0.0 * u[0]

    memory_fields = (Field("settle_in_band_steps", "steps",
                           "settle-window steps within the band so far"),)
    param_fields = (Field("band_c", "chord", "settle band"),
                    Field("window_steps", "steps", "settle window at the end of each segment"),
                    Field("settle_need", "steps", "settle-window steps needed in the band"),
                    Field("damper_kq", "rad per rad/s", "pitch damper gain (0: elevator fixed)"))

    def param_values(self, ph: EnvSetup) -> dict[str, float]:
        """``band_c`` (chords), ``window_steps``, ``settle_need`` (steps) and
        ``damper_kq`` (``pitch_damper_s``: elevator per pitch rate, rad per rad/s)."""
        return {"band_c": self.band_c, "window_steps": float(self.window_steps),
                "settle_need": float(self.settle_need), "damper_kq": self.pitch_damper_s}

    def reward(self, B, P, M, e, ev, vs, da2, thr, low):
        """``1 / (1 + (e / 0.05)^2)`` (tracking, :attr:`HEIGHT_SCALE_C`) minus the shared
        penalties of :meth:`Task.costs` (safety margin, thrust, throttle change; no speed
        cost, :attr:`W_SPEED` = 0)."""
        x = e * (1.0 / self.HEIGHT_SCALE_C)
        return 1.0 / (1.0 + x * x) - self.costs(B, low, ev, thr, da2)

    def progress(self, B, P, M, e, vs, t, term, trunc):
        """Count the steps with ``|e| <= band_c`` in the last ``window_steps`` of each
        command segment (segment ``k`` ends at step ``(k + 1) segment_steps``); success
        at the time limit, not terminated, with at least ``band_share`` of the episode's
        settle steps in the band."""
        end = (B.minimum(B.floordiv(t, P.seg_steps), P.last_seg) + 1.0) * P.seg_steps
        good = (t >= end - P.window_steps) & (B.abs(e) <= P.band_c)
        n = B.where(good, M.settle_in_band_steps + 1.0, M.settle_in_band_steps)
        M.settle_in_band_steps = n
        return trunc & B.logical_not(term) & (n >= P.settle_need)

    def memory_info(self, M):
        """``settle_in_band_s``: the settle-window time (s) spent within the band so far."""
        return {"settle_in_band_s": M.settle_in_band_steps * C.DT_S}


def _need(share: float, steps: int) -> int:
    """Steps of ``steps`` needed for a share ``share`` (rounded up; exact shares such as
    0.95 of 200 steps need 190, not 191)."""
    return min(math.ceil(share * steps - 1e-9), steps)


TASKS: dict[str, type[Task]] = {t.env_id: t for t in (HeightTask, FlareTask, ThrustAltitudeTask)}
