"""Single (non-vector) WIG environments: a thin Gymnasium adapter over the transition.

Each step is one call of the generated kernel (``wig_gym/physics/_kernel.c`` where it was
built, else the same program as straight-line Python) on this env's
:class:`~wig_gym.envs.state.EnvState`: the one transition of
:mod:`wig_gym.envs.transition`, which the vector env (:mod:`wig_gym.envs.vector`) runs on
N envs. See ``docs/envs.md`` and the class docstrings for the full specification.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wig_gym.physics import X113, VehicleParams

from . import constants as C
from .engine import Engine, env_signature, make_engine
from .tasks import FlareTask, HeightTask, Task, ThrustAltitudeTask
from .time_limit import apply_enclosing_time_limit


def observation_space() -> spaces.Box:
    """The observation space shared by all WIG envs (float32, ``OBS_LIMIT`` bounds)."""
    n = len(C.OBS_NAMES)
    return spaces.Box(-C.OBS_LIMIT, C.OBS_LIMIT, shape=(n,), dtype=np.float32)


def action_space(task: Task) -> spaces.Box:
    """``Box(-1, 1, (2,))`` (throttle, elevator) or ``(1,)`` (throttle), float32."""
    return spaces.Box(-1.0, 1.0, shape=(task.action_dim,), dtype=np.float32)


def invalid_action(action: Any, dim: int) -> ValueError:
    """The ``ValueError`` for an action that is not ``dim`` finite real numbers."""
    return ValueError(f"action must be {dim} finite real numbers (float32 in [-1, 1]; values "
                      f"outside saturate), got {action!r}")


def parse_action(action: Any, dim: int) -> np.ndarray:
    """Any array-like of ``dim`` finite real numbers -> float64 ``(dim,)``, or
    ``ValueError`` (complex, non-numeric, wrong size, NaN, inf)."""
    try:
        a = np.asarray(action)
        if a.dtype.kind not in "biuf":
            raise TypeError
        a = a.astype(np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise invalid_action(action, dim) from None
    if a.shape != (dim,) or not np.isfinite(a).all():
        raise invalid_action(action, dim)
    return a


class WIGEnv(gym.Env[np.ndarray, np.ndarray]):
    """Base class of the three WIG tasks; see the subclasses for their documentation.

    Common to all three:

    ## Observation Space

    ``Box(-20, 20, (10,), float32)``: ``obs[i] = (value[i] - OBS_OFFSET[i]) / OBS_SCALE[i]``
    with the constants of :mod:`wig_gym.envs.constants` (re-exported by
    :mod:`wig_gym.envs`), clipped to ``+-OBS_LIMIT`` (only ever active on a terminal step).

    | Num | Name           | Value (unit)                                       | Offset | Scale |
    |-----|----------------|----------------------------------------------------|--------|-------|
    | 0   | height_error   | ``(h - h_target)/c`` (chords)                      | 0      | 0.5   |
    | 1   | height         | ``(h - eta)/c`` under the c.g. (radio altimeter)   | 1      | 1     |
    | 2   | airspeed_error | ``(V_air - V_ref)/V_ref`` (pitot), ``V_ref``: trim | 0      | 0.1   |
    | 3   | flight_path    | ``gamma`` (rad, + climbing)                        | 0      | 0.1   |
    | 4   | pitch          | ``theta`` (rad, + nose up)                         | 0.05   | 0.1   |
    | 5   | pitch_rate     | ``d theta/dt`` (rad/s)                             | 0      | 0.5   |
    | 6   | alpha          | ``alpha + w_g/V_air`` (rad, alpha vane)            | 0.08   | 0.1   |
    | 7   | vertical_speed | ``dh/dt / c`` (chords/s, + climbing)               | 0      | 1     |
    | 8   | throttle       | throttle applied over the last step, [0, 1]        | 0.5    | 0.5   |
    | 9   | elevator       | elevator / ``elevator_limit`` over the last step   | 0      | 1     |

    Airspeed and angle of attack are air data, as a pitot tube and an alpha vane at the
    wing measure them (they include the local gust); flight path, pitch, pitch rate,
    height and vertical speed are the inertial motion (INS/GPS, radar altimeter). The
    turbulence filter states and gust schedule (hidden state) are not observed. ``h`` is
    the height of the c.g. (mean quarter chord) above mean sea level, ``eta`` the sea's
    elevation under it (0 over a flat sea): ``obs[1]`` is a radio altimeter over the local
    surface, while ``height_error`` and the command stay relative to mean sea level.

    ## Action Space

    ``Box(-1, 1, (n,), float32)``: ``a[0]`` throttle, mapped to ``(a[0] + 1)/2`` in
    [0, 1] (fraction of ``params.thrust_max``); ``a[1]`` (two-control tasks) elevator,
    mapped to ``a[1] * params.elevator_limit`` (rad, + trailing edge down). Values
    outside [-1, 1] saturate; NaN or inf raise ``ValueError``.

    ## Episode End

    *Terminated* (reward ``TERMINAL_REWARD = -1`` on that step) on

    * surface contact: the lowest point of the craft at or below the local surface
      (crests included; each of the two candidate points against the sea under it). The
      craft is a line through the c.g. at pitch ``theta`` from the trailing edge /
      hull step ``params.cg_to_trailing_edge_over_c`` chords behind the c.g. to the bow
      ``nose_ahead_of_cg_over_c`` chords ahead: clearance
      ``min(h - l_te sin(theta), h + l_nose sin(theta))``;
    * stall: ``alpha > params.alpha_stall``, ``alpha = theta - gamma + d`` the craft's
      angle of attack in the mean wind (``d`` the air-relative path's angle below the
      flight path, 0 in calm air; momentary gust-induced excursions act in the
      aerodynamics but do not end the episode);
    * leaving the flight envelope: ``h/c`` above the task's limit, airspeed in the mean
      wind outside ``SPEED_RANGE_OVER_VREF`` x ``V_ref``, ``|gamma| > 0.35`` rad,
      ``|theta| > 0.5``
      rad, ``|pitch rate| > 1.5`` rad/s or ``alpha < -0.2`` rad.

    *Truncated* only by the time limit, ``episode_steps`` (default 600 = 60 s); both
    flags can be true on the same step.

    ## Info

    Physical units: ``t_s``, ``height_m``, ``target_height_m``, ``height_error_m``,
    ``clearance_m``, ``downrange_m``, ``speed_mps``, ``flight_path_deg``, ``pitch_deg``,
    ``alpha_deg``, ``pitch_rate_dps``, ``vertical_speed_mps``, ``throttle``, ``elevator_deg``,
    ``gust_w_mps`` (vertical gust at the wing, + up) and ``gust_u_mps`` (headwind) now,
    ``airspeed_mps`` (in the mean wind, without the gusts) and ``wind_mps`` (the mean
    longitudinal wind at the c.g., + = headwind; ``speed_mps`` is over the water),
    ``surface_elevation_m`` (the sea under the c.g.) and ``height_above_surface_m``;
    flags ``surface_contact``, ``stalled``, ``envelope_exceeded``, ``success`` (true only
    on the last step of a successful episode) and task-specific entries. With
    ``randomize`` on, ``randomized``: the episode's factors by key (absent when off).

    ## Arguments

    * ``params`` - :class:`~wig_gym.physics.VehicleParams` (default ``X113``).
    * ``gust_level`` - ``"none"``, ``"light"``, ``"moderate"`` or ``"severe"``: a rung of
      the ladder of conditions (default per task; ``docs/conditions.md``): Beaufort 0 /
      3 / 4 / 5, its mean 10 m wind as a headwind, the fetch-limited sea it raises and
      the marine surface-layer turbulence of the same ``u*``
      (:mod:`wig_gym.envs.conditions`). Each part can be replaced by its own key below;
      wig-gym 0.1's conditions (MIL-F-8785C turbulence at W20 = 0/15/30/45 kt, calm
      air, a flat sea) are ``wig_gym.envs.conditions.LEGACY_0_1``.
    * ``episode_steps`` - time limit in steps of 0.1 s, in [1, 10^6] (default 600).
      ``gymnasium.make(id, max_episode_steps=N)`` is mapped to it
      (:mod:`wig_gym.envs.time_limit`).
    * ``nose_ahead_of_cg_over_c`` - bow distance ahead of the c.g., chords, in [0, 10]
      (default 1.5).
    * ``render_mode`` - ``None``, ``"rgb_array"`` or ``"human"``.
    * ``wind_speed_mps`` - mean wind at the reference height (10 m; 20 ft for
      ``wind_model="mil-f-8785c"``), in [0, 40] (default: the rung's).
      ``wind_direction_deg`` - 0 headwind, 180 tailwind (its longitudinal component
      acts), in [-360, 360]. ``wind_model`` - ``"log"`` (marine log law, Charnock
      roughness) or ``"mil-f-8785c"`` (:mod:`wig_gym.physics.wind`). Episodes start
      trimmed in airspeed; the rewards and the envelope use airspeed.
    * ``turbulence_model`` - ``"marine"`` (default) or ``"mil-f-8785c"`` (the rung's
      W20 = 15/30/45 kt Dryden model, height-independent below 10 ft).
    * ``significant_wave_height_m`` in [0, 4] (default: the rung's sea) and
      ``peak_period_s`` in [1, 20] (default: the fully developed sea's): an irregular
      long-crested JONSWAP sea travelling downwind (head seas in calm air), redrawn each
      episode; ``swell_height_m`` in [0, 4] with ``swell_period_s`` in [2, 30]: a
      regular swell added to it (:mod:`wig_gym.envs.conditions`). The ground effect sees
      the height above the sea averaged over the chord (``docs/sea.md``).
    * ``randomize`` - ``None`` (default: off, episodes exactly as without it) or a dict of
      relative half-widths ``w`` in [0, 0.5] with keys from ``"mu"``, ``"iy_over_c"`` and
      ``"cm_alpha"``: each episode draws a factor ``~ U[1 - w, 1 + w]`` per key and flies
      that craft. ``"mu"`` scales the mass at fixed geometry (``mu`` and the wing loading;
      the chord stays: a heavier craft trims faster, in the same ``C_L``), ``"iy_over_c"``
      the pitch radius of gyration (``k_q = mu / (i_y/c)^2``), ``"cm_alpha"`` the wing's
      pitch stiffness ``C_m,alpha`` about the unchanged trim curve. The factors come from
      their own generator (derived from, not drawn from, the env's), so each seed's start
      height, command, turbulence noise and sea are those of the unrandomised env; the
      air is the same in m/s (the turbulence filter stays the nominal vehicle's). The
      factors are ``info["randomized"]`` (at reset and every step). ``initial_state``
      options are read in the drawn craft's units. See ``docs/envs.md``.
    * task-specific difficulty settings (see each task).

    Invalid arguments raise ``ValueError`` naming the argument and its allowed range.

    ## Version History

    * v0 (wig-gym 0.1.0): first release. Unchanged in 0.1.1, which rewrote the step as
      one generated transition (explicit state, compiled kernel): episodes are
      bit-identical to 0.1.0's (``tests/test_transition_fixture.py``), so results and
      policies stay valid.
    * v0 (wig-gym 0.2.0): the free-air trim drag corrected (the free-air phugoid's damping
      matches Table 1), which changes every episode slightly (the rollout fixture was
      re-recorded); a mean wind with its shear (``wind_speed_mps``,
      ``wind_direction_deg``, ``wind_model``; default calm) in the dynamics, the trim,
      the envelope and the rewards (airspeed); ``alpha_deg`` and the stall test include
      the wind's angle; an irregular sea and a swell (default flat) in the ground effect,
      the contact test and ``obs[1]`` (a radio altimeter over the local surface); new
      info ``airspeed_mps``, ``wind_mps``, ``surface_elevation_m`` and
      ``height_above_surface_m``; ``gust_level`` names a rung of a ladder of wind, sea
      and marine turbulence (the defaults change with it: the default rungs stay
      moderate / light / none, now with their wind and sea). Results and shipped
      policies were redone for 0.2.0 (``docs/results.md``).
    * v0 (wig-gym 0.3.0): rewards rank tracking, safety margin, thrust and a
      non-saturating speed cost, the flare charges hard captures; success is 95 % of the
      final window in band (``band_share``); ``info["cost"]`` and ``info["end_cause"]``;
      new info ``window_in_band_s`` / ``settle_in_band_s`` (``in_band_s``, ``left_band``
      and ``missed_settle`` are gone); the ladder gains the rungs ``strong`` ...
      ``strong_gale`` and the default rungs change (Height ``gale``, Flare ``severe``,
      chosen on tuning seeds; ThrustAltitude stays ``none``); the opt-in
      ``pitch_damper_s`` (ThrustAltitude) and ``randomize``; each episode's sea comes from
      its own seeded generator. Results, tuned gains and shipped policies were redone for
      0.3.0.

    ## Reset options

    ``target_height_c`` (chords; every command segment), ``target_heights_c`` (one per
    command segment), ``initial_height_c`` (start trimmed there), ``initial_state``
    (the model state ``(v, gamma, theta, q, z, x)`` in the physics' units, inside the
    envelope), ``initial_control`` (``(throttle, elevator_rad)``, default the trim),
    ``gust_level`` (for this episode: its rung), the conditions ``wind_speed_mps``,
    ``wind_direction_deg``, ``wind_model``, ``significant_wave_height_m``,
    ``peak_period_s``, ``swell_height_m``, ``swell_period_s``, ``turbulence_model`` (each
    replaces only its part of the rung; the constructor's keys apply first) and ``gust``: a
    discrete gust,
    ``{"kind": "1-cosine" | "triangular", "amplitude_mps": 3.0, "half_width_m": 15.0,
    "start_s": 5.0 | "start_x_m": ..., "component": "vertical" | "horizontal"}``.
    Random draws are made whatever the options, so an override changes only what it
    names. ``noise`` gives the episode's random inputs themselves (``{"start": ...,
    "sea": ..., "turbulence": ...}``, :mod:`wig_gym.envs.noise`; with the numbers a seed
    would draw, the seed's episode bit for bit; the hook of ``agents.rare_events``).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"],
                                          "render_fps": 10}
    task_class: ClassVar[type[Task]] = Task

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        cls.__signature__ = env_signature(cls.task_class)  # the task's settings by name

    def __init__(self, *, params: VehicleParams = X113, gust_level: str | None = None,
                 episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None,
                 randomize: Mapping[str, float] | None = None, **task_kwargs: Any) -> None:
        engine = make_engine(self.task_class, task_kwargs, params, gust_level, episode_steps,
                             nose_ahead_of_cg_over_c, None, randomize)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.engine: Engine = engine
        self.task = engine.task
        self.setup = engine.setup
        self.params = params
        self.observation_space = observation_space()
        self.action_space = action_space(self.task)
        self._adim = self.task.action_dim
        self._ashape = (self._adim,)
        self._history: deque[tuple[float, float]] | None = (
            deque(maxlen=C.RENDER_HISTORY_STEPS) if render_mode is not None else None)
        self._window: Any = None
        self._started = False

    @property
    def physics(self):  # pragma: no cover - the earlier name
        """The :class:`~wig_gym.envs.tasks.EnvSetup` (earlier name ``physics``)."""
        return self.setup

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_window"] = None  # a pygame window does not pickle
        return d

    # -- Gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        # A reset that raises changes nothing: the episode is drawn and checked before
        # anything is installed, and on an error the generator is restored.
        """Start an episode (Gymnasium's ``reset``): draw it from ``seed`` and
        ``options`` (see Reset options above) and return ``(observation, info)``.

        A reset that raises (a bad option, say) changes nothing: the env and its generator
        carry on as before.
        """
        apply_enclosing_time_limit(self)  # make(..., max_episode_steps=N): episode_steps=N
        old = self.__dict__.get("_np_random")
        saved = (old, self.__dict__.get("_np_random_seed"),
                 None if old is None else old.bit_generator.state)
        try:
            super().reset(seed=seed)
            ep = self.engine.sample(self.np_random, options)
        except Exception:
            self._np_random, self._np_random_seed, state = saved
            if state is not None:
                self._np_random.bit_generator.state = state
            raise
        self.engine.install(ep, self.np_random)
        self._started = True
        info = self.engine.info()
        if self._history is not None:
            self._history.clear()
            self._history.append((0.0, info["height_m"]))
        if self.render_mode == "human":
            self.render()
        return self.engine.obs.copy(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Advance one 0.1 s step (Gymnasium's ``step``): returns ``(observation, reward,
        terminated, truncated, info)``. Raises ``ValueError`` for an action that is not
        ``action_dim`` finite real numbers.
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        reward, term, trunc, info = self.engine.step_one(action, self.np_random, self._parse)
        if self._history is not None:
            self._history.append((info["t_s"], info["height_m"]))
            if self.render_mode == "human":
                self.render()
        return self.engine.obs.copy(), reward, term, trunc, info

    def _parse(self, action: Any) -> np.ndarray:
        return parse_action(action, self._adim)

    # -- rendering -----------------------------------------------------------------------
    def render_view(self) -> dict[str, Any]:
        """The physical quantities a renderer draws (m, deg, s)."""
        if not self._started:
            raise RuntimeError("call reset() before render()")
        return self.engine.render_view(None, list(self._history or ()))

    def render(self) -> np.ndarray | None:
        """The frame of the current state: an ``(400, 600, 3)`` ``uint8`` array for
        ``render_mode="rgb_array"``; shown in a window for ``"human"`` (returns ``None``).
        """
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
        """Close the render window, if one is open."""
        if self._window is not None:
            self._window.close()
            self._window = None


class WIGHeightEnv(WIGEnv):
    """Hold a commanded height through the transition regime (``WIGHeight-v0``).

    ## Description

    The note's "transition height regime" ``0.5 < h/c < 2`` is where the P-branch
    (phugoid) of the WIG is unstable and no stable trimmed flight exists with fixed
    controls (Staufenbiel 1978, Fig. 1 and Fig. 2a). The agent holds a commanded height
    there with elevator and throttle in wind, waves and marine turbulence (default rung
    ``gale``, chosen on tuning seeds).

    ## Action Space

    | Num | Action   | Min | Max | Mapping                                 |
    |-----|----------|-----|-----|-----------------------------------------|
    | 0   | throttle | -1  | 1   | ``(a + 1)/2`` of ``thrust_max``          |
    | 1   | elevator | -1  | 1   | ``a * elevator_limit`` (rad)             |

    ## Observation Space

    See :class:`WIGEnv` (10 normalised components, float32).

    ## Rewards

    ``r = 1/(1 + (e/0.1)^2) - P`` with ``e`` the height error in chords and the shared
    penalties ``P = 0.5 min(max(1 - low/0.2, 0), 1) + 0.1 thr + 0.05 (dV/0.1)^2 +
    0.05 (da_thr^2 + da_elev^2)/8`` (safety margin on the clearance ``low`` in chords,
    thrust, a non-saturating cost of the airspeed error ``dV = (V_air - V_ref)/V_ref``,
    the action change); ``-1`` on termination (docs/envs.md, "Rewards").

    ## Starting State

    Target ``h_target ~ U(target_range_c)`` (default 0.6-1.8 chords); the craft starts
    trimmed (``C_L = C_L0``, level, zero rates) at ``h_target + U(-1, 1) *
    initial_offset_c`` (default 0.15 chords), with the trim's throttle and elevator.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 4``. ``info["success"]`` is true on the
    last step if the episode reached the time limit without an early end and the height
    error was within ``band_c`` (0.1 chords) for at least ``band_share`` (0.95) of the
    final ``hold_s`` (20 s, capped at the episode length); ``info["window_in_band_s"]``
    is the time in the band within that window so far.

    ## Arguments

    Common ones (see :class:`WIGEnv`, default ``gust_level="gale"``), plus
    ``target_range_c`` (pair within [0.1, 3]), ``initial_offset_c`` ([0, 0.5]),
    ``band_c`` ([0.005, 1]), ``hold_s`` ([0, 1e5] s), ``band_share`` ([0, 1]).
    """

    task_class = HeightTask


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
    - 25 hard - P`` with ``e`` the height error (chords), ``sink`` the sink rate (m/s),
    ``s_max = max_capture_sink_mps``, ``hard = min(max(sink - s_max, 0)/s_max, 4)`` on
    the capture step only (0 on the others) and ``P`` the shared penalties of
    :class:`WIGHeightEnv`; ``-1`` on termination.

    ## Starting State

    Trimmed (``C_L = C_L0``, zero rates) on the descent path at ``h0 ~
    U(start_height_range_c)``; target ``~ U(target_range_c)``; descent angle ``~
    U(descent_deg_range)``.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 7``. *Capture* is the first step with
    ``|e| <= band_c`` (0.1 chords); ``info["captured"]`` and ``info["capture_sink_mps"]``
    (sink rate then) track it. ``info["success"]`` is true on the last step if the
    episode reached the time limit without an early end, the capture sink rate was at
    most ``max_capture_sink_mps`` (0.5 m/s) and at least ``band_share`` (0.95) of the
    final ``hold_s`` (20 s) lay in the band (``info["window_in_band_s"]``).

    ## Arguments

    Common ones (default ``gust_level="severe"``), plus ``start_height_range_c``
    (within [1, 6]), ``target_range_c`` (within [0.1, 1]), ``descent_deg_range``
    (within [0, 10]), ``band_c`` ([0.02, 0.5]), ``max_capture_sink_mps`` ([0.01, 10]),
    ``hold_s`` ([0, 1e5] s), ``band_share`` ([0, 1]).
    """

    task_class = FlareTask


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

    ``r = 1/(1 + (e/0.05)^2) - P``, ``P`` the shared penalties of :class:`WIGHeightEnv`
    without the speed cost and with ``0.05 da_thr^2/4`` for the action change; ``-1`` on
    termination.

    ## Starting State

    Trimmed level at ``h0 ~ U(target_range_c)``; each segment's command is the previous
    one (``h0`` for the first) moved up or down (random) by ``~ U(step_range_c)``
    (0.05-0.2 chords), flipped and clamped to stay in ``target_range_c``.

    ## Episode End

    See :class:`WIGEnv`; height envelope ``h/c <= 2``. ``info["success"]`` is true on
    the last step if the episode reached the time limit without an early end and the
    height error was within ``band_c`` (0.05 chords) for at least ``band_share`` (0.95)
    of the settle windows, the last ``settle_window_s`` (5 s) of every segment
    (``info["settle_in_band_s"]``).

    ## Arguments

    Common ones (default ``gust_level="none"``: throttle alone cannot reject the
    turbulence's headwind gusts), plus ``target_range_c`` (within [0.05, 1]),
    ``step_range_c`` (within [0, 0.95]), ``segment_s`` ([0.1, 1e5]), ``band_c``
    ([0.005, 0.5]), ``settle_window_s`` ([0, segment_s]), ``band_share`` ([0, 1]) and
    ``pitch_damper_s`` ([0, 5] s; 0, the default, keeps the elevator fixed as in Fig. 3b;
    otherwise the elevator follows ``de_trim + pitch_damper_s * q``, a pitch damper).
    """

    task_class = ThrustAltitudeTask


ENV_CLASSES: dict[str, type[WIGEnv]] = {
    cls.task_class.env_id: cls for cls in (WIGHeightEnv, WIGFlareEnv, WIGThrustAltitudeEnv)
}
