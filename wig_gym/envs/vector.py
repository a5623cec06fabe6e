"""Native batched vector envs: a thin Gymnasium adapter over N envs' transition.

``gymnasium.make_vec("WIGHeight-v0", num_envs=N, vectorization_mode="vector_entry_point")``
returns a :class:`WIGVectorEnv` (the ``CartPoleVectorEnv`` pattern): one
:class:`~wig_gym.envs.state.EnvState` of N envs and one call of the generated kernel per
step (the same transition as the single env's, :mod:`wig_gym.envs.transition`; the
generic NumPy form without a compiler). Sub-env ``i`` has its own ``np.random.Generator``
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

from wig_gym.physics import X113, VehicleParams
from wig_gym.physics.validate import check_int

from . import constants as C
from .engine import Engine, env_signature, make_engine
from .noise import NOISE_KEYS
from .tasks import FlareTask, HeightTask, Task, ThrustAltitudeTask
from .time_limit import episode_steps_for

_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
          "disabled": AutoresetMode.DISABLED}


def _autoreset_mode(value: object) -> AutoresetMode:
    if isinstance(value, AutoresetMode):
        return value
    if isinstance(value, str) and value.lower() in _MODES:
        return _MODES[value.lower()]
    raise ValueError(f"autoreset_mode must be one of {tuple(_MODES)} or a gymnasium "
                     f"AutoresetMode, got {value!r}")


def _is_seed(value: object) -> bool:
    return (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            and value >= 0)


def _seeds(seed: object, n: int) -> list[int | None]:
    """The N envs' seeds of ``reset(seed=...)``: None, an int ``s`` (env ``i`` gets
    ``s + i``) or a sequence of N ints / None; ``ValueError`` naming ``seed`` otherwise."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
        if seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        return [int(seed) + i for i in range(n)]
    if not isinstance(seed, (Sequence, np.ndarray)) or isinstance(seed, (str, bytes)):
        raise ValueError(f"seed must be None, a non-negative int or a sequence of {n} "
                         f"non-negative ints or None, got {seed!r}")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be None, an int or a sequence of {n} seeds, "
                         f"got {len(seeds)}")
    for i, s in enumerate(seeds):
        if s is not None and not _is_seed(s):
            raise ValueError(f"seed[{i}] must be None or a non-negative integer, got {s!r}")
    return [None if s is None else int(s) for s in seeds]


class WIGVectorEnv(VectorEnv):
    """``num_envs`` copies of a WIG task, stepped as one batch.

    Same arguments as the single env (:class:`~wig_gym.envs.single.WIGEnv` and its
    task subclasses), plus ``num_envs`` (>= 1) and ``autoreset_mode``. Observations
    ``(N, 10)`` float32, actions exactly ``(N, n)`` of a real dtype (saturated to
    [-1, 1]; NaN/inf, another shape or a complex dtype raise ``ValueError``), rewards
    float64, flags bool. ``infos`` holds the single env's info entries as arrays (with
    Gymnasium's ``_key`` masks); with ``randomize`` on, ``infos["randomized"]`` is a dict
    of ``(N,)`` arrays of each env's factors (with its own ``_key`` masks, as Gymnasium
    nests a dict entry). Each env draws its craft from its own generator, as a single env
    does, on autoreset too.

    ``reset(seed=..., options=...)`` takes the single env's options (applied to every env
    being reset) plus ``"reset_mask"`` (bool ``(N,)``: reset only those envs); ``seed``
    may be an int (env ``i`` gets ``seed + i``) or a sequence of N ints/None. A reset
    that raises changes nothing.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10,
                                          "autoreset_mode": AutoresetMode.NEXT_STEP}
    task_class: ClassVar[type[Task]] = Task

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        cls.__signature__ = env_signature(cls.task_class, vector=True)

    def __init__(self, num_envs: int = 1, *, params: VehicleParams = X113,
                 gust_level: str | None = None, episode_steps: int = C.EPISODE_STEPS,
                 nose_ahead_of_cg_over_c: float = C.NOSE_AHEAD_OF_CG_OVER_C,
                 render_mode: str | None = None, autoreset_mode: object = "next_step",
                 randomize: Mapping[str, float] | None = None, **task_kwargs: Any) -> None:
        n = check_int("num_envs", num_envs, 1, 1 << 22)
        if "max_episode_steps" in task_kwargs:  # gymnasium.make_vec(..., max_episode_steps=N)
            episode_steps = episode_steps_for(task_kwargs.pop("max_episode_steps"),
                                              episode_steps, episode_steps != C.EPISODE_STEPS)
        engine = make_engine(self.task_class, task_kwargs, params, gust_level, episode_steps,
                             nose_ahead_of_cg_over_c, n, randomize)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of "
                             f"{self.metadata['render_modes']}, got {render_mode!r}")
        mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.num_envs = n
        self.engine: Engine = engine
        self.task = engine.task
        self.setup = engine.setup
        self.params = params
        self.single_observation_space = gym.spaces.Box(-C.OBS_LIMIT, C.OBS_LIMIT,
                                                       shape=(len(C.OBS_NAMES),),
                                                       dtype=np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.task.action_dim,),
                                                  dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._adim = self.task.action_dim
        self._ar = np.arange(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._prev_done = np.zeros(n, dtype=bool)
        self._started = False
        idx = engine.state_layout.index
        self._k = (idx["reward"], idx["terminated"], idx["truncated"], idx["success"])
        #: In same-step mode, ``(ids, final_obs, final_info)`` of the envs that ended in
        #: the last step (None if none did); the SB3 adapter reads it.
        self.last_final: tuple[np.ndarray, np.ndarray, dict[str, Any]] | None = None

    @property
    def physics(self):  # pragma: no cover - the earlier name
        """The :class:`~wig_gym.envs.tasks.EnvSetup` (earlier name ``physics``)."""
        return self.setup

    # -- reset ---------------------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: Mapping[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env (or those of ``options["reset_mask"]`` with
        ``autoreset_mode="disabled"``): env ``i`` is seeded with ``seed + i`` (or ``seed[i]``)
        and the options apply to every env reset. Returns ``(observations, infos)``.
        """
        n = self.num_envs
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        opts = dict(options) if options is not None else {}
        mask = opts.pop("reset_mask", None)
        if mask is None:
            ids = self._ar
        else:
            try:
                mask = np.asarray(mask)
            except (TypeError, ValueError):  # e.g. nested lists of unequal lengths
                mask = np.zeros(0)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},) "
                                 f"with at least one True")
            ids = np.flatnonzero(mask)
        seeds = _seeds(seed, n)
        if mask is not None and not self._started:
            raise RuntimeError("reset() without reset_mask must come first")
        # A reset that raises changes nothing: new generators go in a copy of the list, the
        # episodes are drawn and checked before anything is installed, and on an error
        # the generators' states are restored.
        per_env = _split_noise(opts.pop("noise"), n) if "noise" in opts else None
        eng = self.engine
        rngs = list(self._rngs)
        for i in ids.tolist():
            if seeds[i] is not None or rngs[i] is None:
                rngs[i], _ = seeding.np_random(seeds[i])
        saved = {i: rngs[i].bit_generator.state for i in ids.tolist()}
        try:
            # (Randomised crafts are drawn and checked first too: each env's differs.)
            eps = ([eng.sample(rngs[i], opts if per_env is None else
                               {**opts, "noise": per_env[i]}) for i in ids.tolist()]
                   if opts or per_env is not None or eng.randomize is not None else None)
        except Exception:
            for i, st in saved.items():
                rngs[i].bit_generator.state = st
            raise
        self._rngs = rngs
        if eps is None:
            eng.install_batch(ids, rngs)
        else:
            for i, ep in zip(ids.tolist(), eps, strict=True):
                eng.install(ep, rngs[i], i)
        if seed is not None:
            super().reset(seed=seeds[0])
        self._started = True
        self._prev_done[ids] = False
        return eng.obs.copy(), self._infos()

    # -- step ----------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray, dict[str, Any]]:
        """Step all envs with ``actions`` of shape exactly ``(num_envs, action_dim)``;
        returns ``(observations, rewards, terminations, truncations, infos)`` with the
        autoreset of ``autoreset_mode``.
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        try:
            a = np.asarray(actions)
        except (TypeError, ValueError):  # e.g. nested lists of unequal lengths
            raise ValueError(f"actions must have shape ({n}, {self._adim}), got a "
                             f"{type(actions).__name__} that is not an array") from None
        if a.shape != (n, self._adim):
            raise ValueError(f"actions must have shape ({n}, {self._adim}), got {a.shape}")
        if a.dtype.kind not in "biuf":
            raise ValueError(f"actions must be real numbers, got dtype {a.dtype}")
        eng = self.engine
        act = eng.actions
        act[...] = a  # float64, C-contiguous, whatever the input's layout
        if not np.isfinite(act).all():
            raise ValueError("actions must be finite (no NaN/inf); values outside [-1, 1] "
                             "saturate")
        prev = self._prev_done
        mode = self.autoreset_mode
        infos: dict[str, Any] = {}
        self.last_final = None
        if mode == AutoresetMode.NEXT_STEP and prev.any():
            # Envs that ended last step start anew instead (their actions are ignored).
            done_ids = np.flatnonzero(prev)
            live = np.flatnonzero(~prev)
            if len(live):
                eng.refill(self._rngs, live)
                eng.step(live)
            eng.install_batch(done_ids, self._rngs)
        else:
            eng.refill(self._rngs)
            eng.step()
        s = eng.state.s
        kr, kt, ku, _ = self._k
        rew = s[kr].copy()
        term = s[kt] > 0.5
        trunc = s[ku] > 0.5
        if mode == AutoresetMode.SAME_STEP:
            done = term | trunc
            if done.any():
                ids = np.flatnonzero(done)
                final_obs = np.full(n, None, dtype=object)
                for i in ids.tolist():
                    final_obs[i] = eng.obs[i].copy()
                final_info = self._infos()
                for k in list(final_info):
                    if k.startswith("_"):
                        final_info[k] = done.copy()
                    elif isinstance(final_info[k], dict):  # "randomized"
                        for kk in list(final_info[k]):
                            if kk.startswith("_"):
                                final_info[k][kk] = done.copy()
                self.last_final = (ids, eng.obs[ids].copy(), final_info)
                eng.install_batch(ids, self._rngs)
                infos["final_obs"] = final_obs
                infos["_final_obs"] = done.copy()
                infos["final_info"] = final_info
                infos["_final_info"] = done.copy()
        else:
            self._prev_done = term | trunc
        infos.update(self._infos())
        return eng.obs.copy(), rew, term, trunc, infos

    def _infos(self) -> dict[str, Any]:
        info = self.engine.info()
        mask = np.ones(self.num_envs, dtype=bool)
        for k in list(info):
            v = info[k]
            if isinstance(v, dict):  # "randomized": a dict of arrays, as Gymnasium nests
                for kk in list(v):
                    v["_" + kk] = mask
            info["_" + k] = mask
        return info

    # -- misc ----------------------------------------------------------------------------
    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``rgb_array`` frame per env (a tuple), or ``None`` without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        try:
            from . import rendering  # optional: written separately, needs pygame
        except ImportError as exc:
            raise RuntimeError("wig_gym.envs.rendering is not available") from exc
        return tuple(rendering.render_frame(self.engine.render_view(i, ()), 600, 400)
                     for i in range(self.num_envs))


class WIGHeightVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.single.WIGHeightEnv`."""

    task_class = HeightTask


class WIGFlareVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.single.WIGFlareEnv`."""

    task_class = FlareTask


class WIGThrustAltitudeVectorEnv(WIGVectorEnv):
    """Vector version of :class:`~wig_gym.envs.single.WIGThrustAltitudeEnv`."""

    task_class = ThrustAltitudeTask


VECTOR_ENV_CLASSES: dict[str, type[WIGVectorEnv]] = {
    cls.task_class.env_id: cls
    for cls in (WIGHeightVectorEnv, WIGFlareVectorEnv, WIGThrustAltitudeVectorEnv)
}


def _split_noise(value: object, n: int) -> list[dict[str, Any]]:
    """``options["noise"]`` of the vector env (each array with a leading axis of ``n``
    envs) as one dict per env (each then checked as the single env checks it)."""
    where = "options['noise']"
    if not isinstance(value, Mapping):
        raise ValueError(f"{where} must be a dict with keys among {NOISE_KEYS}, got "
                         f"{type(value).__name__}")
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for k, v in value.items():
        try:
            a = np.asarray(v)
        except (TypeError, ValueError):
            a = np.zeros(0)
        if a.ndim < 1 or a.shape[0] != n or a.dtype == object:
            raise ValueError(f"{where}[{k!r}] must be an array with a leading axis of "
                             f"num_envs = {n}, got shape {a.shape}")
        for i in range(n):
            out[i][k] = a[i]
    return out

