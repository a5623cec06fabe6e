"""Evaluation of every controller on every task: the library behind ``eval.py``.

``eval.py`` flies every classical controller and every shipped policy through the rows of
each task (:func:`task_rows`) with batched rollouts
(:func:`agents.batch_rollout.run_batch`, bit-identical to single envs), writes the raw
per-episode results (:func:`write_raw`: ``episodes.csv.gz`` and ``meta.json``), and
:mod:`agents.report` builds the Markdown report from those files only.

**Rows** of a task: each rung of the conditions ladder (:data:`LEVELS`, the
``gust_level`` reset option; the task's default rung is marked) and, at the default rung,
perturbed vehicles (:data:`PERTURBED_FIELDS` of :data:`~wig_gym.physics.X113` each
:data:`PERTURBATION` (10 %) up and down, one at a time: the env gets ``params=``, the
controller is designed on the nominal ``X113``) and discrete gusts at unannounced times
(:func:`gust_for_seed`: a 1-cosine vertical gust of :data:`GUST`, start time and sign drawn
per episode).

**Seeds**: for rung ``k`` (index in :data:`LEVELS`) and episode ``i`` the seed is
``1_000_000 + 10_000 k + i`` (:func:`seeds_for_level`); the perturbed-vehicle and gust
rows fly the default rung's seeds (paired with its nominal row). Those seeds are disjoint
from the PID tuning seeds (500,000-999,999), the tests' (2,000,000+) and SB3 training
(below 100,000, its eval env at +10,000).
"""

from __future__ import annotations

import csv
import dataclasses
import gzip
import io
import json
import math
import sys
import warnings
import zipfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wig_gym.envs.conditions import RUNGS as LEVELS  # the ladder's rungs

from .controllers import APPLICABLE, make_controller
from .metrics import Trajectory, row_stats
from .rollout import run_episode

#: WIGThrustAltitude-v0's opt-in pitch damper (docs/envs.md): its turbulent rows are
#: flown both without (Fig. 3b, the default) and with it, labelled ``"<rung> +damper"``.
THRUST_DAMPER: dict[str, float] = {"pitch_damper_s": 1.0}
ENV_IDS: tuple[str, ...] = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
TEST_SEED_BASE = 1_000_000
#: Episodes per row of the full run (``eval.py``) and of ``eval.py --quick``.
DEFAULT_EPISODES = 300
QUICK_EPISODES = 5

#: The vehicle parameters perturbed, each alone, by ``+-PERTURBATION`` (relative).
PERTURBED_FIELDS: tuple[str, ...] = ("mu", "iy_over_c", "cm_alpha_scale")
PERTURBATION = 0.1
#: The discrete gust of the gust rows (``options["gust"]``, see
#: ``wig_gym.envs.tasks.parse_gust``): the amplitude's sign and the start time are drawn
#: per episode (:func:`gust_for_seed`).
GUST: dict[str, Any] = {"kind": "1-cosine", "component": "vertical", "amplitude_mps": 3.0,
                        "half_width_m": 15.0}
#: The range of the gust's start time, s (uniform): after the warm-up window
#: (:data:`agents.metrics.WARMUP_S`) and at least 10 s before the 60 s time limit.
GUST_START_RANGE_S: tuple[float, float] = (10.0, 50.0)
#: The spawn key of the gust draws' generator: ``SeedSequence(seed, spawn_key=(1,))``, a
#: stream independent of the env's own (``SeedSequence(seed)``).
GUST_STREAM = 1
#: Height bands of the report: the task's ``target_range_c`` in this many equal parts.
N_BANDS = 3

#: The raw file's names (in the ``out`` folder of ``eval.py``).
EPISODES_FILE = "episodes.csv.gz"
META_FILE = "meta.json"

#: Table columns of the summary tables (``results.md`` and the site): (key in
#: :func:`agents.metrics.row_stats`, header, format); each is defined in
#: ``agents/metrics.py``'s docstring (the glossary).
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("success", "success", "{:.1%}"),
    ("early_end", "early ends", "{:.1%}"),
    ("surface_contact", "contacts", "{:.1%}"),
    ("return", "return", "{:.1f}"),
    ("return_ci", "95% CI", "{}"),
    ("cvar10", "CVaR10", "{:.1f}"),
    ("cost", "cost", "{:.2f}"),
    ("rms_height_error_m", "RMS h err (m)", "{:.3f}"),
    ("action_change", "action change", "{:.4f}"),
)


def seeds_for_level(level: str, n: int) -> list[int]:
    """The first ``n`` test seeds of gust level ``level``:
    ``1_000_000 + 10_000 k + i`` for ``k`` its index in :data:`LEVELS`, ``i < n``.
    Raises ValueError for a level not in :data:`LEVELS`."""
    if level not in LEVELS:
        raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
    return [TEST_SEED_BASE + 10_000 * LEVELS.index(level) + i for i in range(n)]


class SB3Policy:
    """A saved SB3 policy (plus its VecNormalize statistics) behind ``predict``.

    ``path`` is a safe policy spec (``<stem>.json``, see :mod:`agents.policy_io`): the
    policy is rebuilt from the spec and its weights, the statistics read from
    ``<stem>_vecnormalize.npz`` and checked against the spec, and nothing is unpickled.
    A legacy SB3 zip (``<stem>.zip`` + ``<stem>_vecnormalize.pkl``) is loaded only with
    ``allow_pickle=True``, with a warning; otherwise it raises
    :class:`~agents.policy_io.UnsafeFileError`.
    """

    def __init__(self, path: str | Path, vecnormalize: str | Path | None = None,
                 allow_pickle: bool = False) -> None:
        from .policy_io import (
            load_legacy_model,
            load_legacy_stats,
            load_policy_files,
            load_stats,
        )

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"model file {self.path} does not exist")
        self.algo = self.path.stem.split("_")[-1].lower()
        self.spec: dict[str, Any] | None = None
        stats = None
        if self.path.suffix == ".json":
            if vecnormalize is not None:
                raise ValueError("a policy spec names its own statistics file "
                                 "(<stem>_vecnormalize.npz); do not pass vecnormalize")
            loaded = load_policy_files(self.path, allow_pickle=allow_pickle)
            self.model = loaded.policy  # an SB3 policy: predict() as the algorithm's
            self.spec = loaded.spec
            self.algo = loaded.spec["algo"]
            stats = loaded.stats
        else:
            if not zipfile.is_zipfile(self.path):
                raise ValueError(f"model file {self.path} is not an SB3 zip (truncated or "
                                 f"corrupt)")
            if self.algo not in ("ppo", "sac", "td3"):
                raise ValueError(f"model file {self.path}: name must end in _ppo, _sac or _td3")
            self.model = load_legacy_model(self.path, self.algo, allow_pickle=allow_pickle)
            if vecnormalize is not None and Path(vecnormalize).is_file():
                vn = Path(vecnormalize)
                stats = (load_stats(vn) if vn.suffix == ".npz"
                         else load_legacy_stats(vn, allow_pickle=allow_pickle))
            else:
                warnings.warn(f"{self.path}: legacy model without a statistics file; it is "
                              f"evaluated un-normalised, which is wrong if it was trained "
                              f"with VecNormalize", UserWarning, stacklevel=2)
        self.obs_rms = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        if stats is not None and stats.norm_obs:
            self.obs_rms = stats.obs_rms
            self.clip_obs = stats.clip_obs
            self.epsilon = stats.epsilon
        self.name = self.path.stem

    def check_env(self, env: Any) -> None:
        """Raise ValueError unless ``env``'s observation and action shapes match the
        policy's; warn (UserWarning) when the spec was trained on another env id."""
        space = self.model.observation_space
        if space.shape != env.observation_space.shape:
            raise ValueError(f"model file {self.path} expects observations {space.shape}, "
                             f"the env gives {env.observation_space.shape}")
        if self.model.action_space.shape != env.action_space.shape:
            raise ValueError(f"model file {self.path} acts in {self.model.action_space.shape}, "
                             f"the env takes {env.action_space.shape}")
        trained_on = (self.spec or {}).get("env_id")
        env_id = getattr(getattr(env, "spec", None), "id", None)
        if trained_on and env_id and trained_on != env_id:
            warnings.warn(f"{self.path} was trained on {trained_on}, evaluated on {env_id}",
                          UserWarning, stacklevel=2)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The policy's ``(action, state)`` for a raw observation, first normalised with
        the saved statistics (if any) and clipped to ``[-clip_obs, clip_obs]``; ``state``
        is passed through and ``episode_start`` ignored."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                          -self.clip_obs, self.clip_obs).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action, state


def pretrained_policies(env_id: str, directory: Path = PRETRAINED_DIR) -> dict[str, Path]:
    """Shipped policies for ``env_id``: ``<env_id>_<algo>.json`` (safe format) ->
    name ``<algo>``; a legacy ``<env_id>_<algo>.zip`` without a ``.json`` beside it is
    listed too, so that loading it asks for ``allow_pickle`` instead of silently dropping
    the row."""
    out = {}
    for p in sorted(Path(directory).glob(f"{env_id}_*.zip")):
        out[p.stem.split("_")[-1].lower()] = p
    for p in sorted(Path(directory).glob(f"{env_id}_*.json")):
        out[p.stem.split("_")[-1].lower()] = p
    return out


def load_policy(path: Path, allow_pickle: bool = False) -> SB3Policy:
    """A shipped or exported policy: ``<stem>.json`` (safe), or a legacy ``<stem>.zip``
    with ``<stem>_vecnormalize.npz`` or ``.pkl`` (only with ``allow_pickle``)."""
    path = Path(path)
    if path.suffix == ".json":
        return SB3Policy(path, allow_pickle=allow_pickle)
    for suffix in (".npz", ".pkl"):
        vn = path.with_name(path.stem + "_vecnormalize" + suffix)
        if vn.is_file():
            return SB3Policy(path, vn, allow_pickle=allow_pickle)
    return SB3Policy(path, None, allow_pickle=allow_pickle)


# ------------------------------------------------------------------------------ rows
def default_level(env_id: str) -> str:
    """The task's default rung (its task class's ``default_gust_level``)."""
    from wig_gym.envs import ENV_CLASSES

    if env_id not in ENV_CLASSES:
        raise ValueError(f"env id must be one of {sorted(ENV_CLASSES)}, got {env_id!r}")
    return ENV_CLASSES[env_id].task_class.default_gust_level


@dataclass(frozen=True)
class RowSpec:
    """One row of a task: the conditions every episode of the row is flown in.

    Attributes:
        env_id: the task.
        label: the row's name in the raw file and the report (a rung's name, e.g.
            ``"moderate"``; ``"mu +10%"``; ``"gust"``).
        kind: ``"rung"``, ``"vehicle"`` (perturbed parameters) or ``"gust"``.
        gust_level: the rung flown (reset option ``gust_level``).
        default: whether that rung is the task's default.
        vehicle: ``"nominal"`` or the perturbation (``"mu +10%"``).
        params: the env's vehicle (``params=``); controllers are designed on ``X113``.
        gust: whether each episode gets a discrete gust (:func:`gust_for_seed`).
        env_kwargs: constructor keywords of the row's env (``(name, value)`` pairs), e.g.
            WIGThrustAltitude-v0's pitch damper (:data:`THRUST_DAMPER`).
    """

    env_id: str
    label: str
    kind: str
    gust_level: str
    default: bool
    vehicle: str = "nominal"
    params: Any = None
    gust: bool = False
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    def seed(self) -> int:
        """The row's first seed (episode ``i`` has ``seed() + i``): its rung's."""
        return seeds_for_level(self.gust_level, 1)[0]


def perturbed_params(name: str, relative: float) -> Any:
    """``X113`` with field ``name`` times ``1 + relative`` (derived values, such as the
    chord for ``mu``, follow)."""
    from wig_gym.physics import X113

    if name not in {f.name for f in dataclasses.fields(X113)}:
        raise ValueError(f"{name!r} is not a VehicleParams field")
    return dataclasses.replace(X113, **{name: getattr(X113, name) * (1.0 + relative)})


def _pct_label(name: str, relative: float) -> str:
    return f"{name} {relative * 100:+.0f}%"


def task_rows(env_id: str, levels: Sequence[str] | None = None, stress: bool = True
              ) -> list[RowSpec]:
    """The rows of ``env_id``: one per rung of ``levels`` (default every rung of
    :data:`LEVELS`) and, when ``stress`` and the default rung is among them, the
    perturbed vehicles (each of :data:`PERTURBED_FIELDS` at ``+PERTURBATION`` then
    ``-PERTURBATION``) and the gust row, at the default rung."""
    from wig_gym.physics import X113

    default = default_level(env_id)
    levels = list(LEVELS if levels is None else levels)
    for lv in levels:
        if lv not in LEVELS:
            raise ValueError(f"level must be one of {LEVELS}, got {lv!r}")
    rows = [RowSpec(env_id, lv, "rung", lv, lv == default, "nominal", X113)
            for lv in LEVELS if lv in levels]
    if stress and default in levels:
        for name in PERTURBED_FIELDS:
            for rel in (PERTURBATION, -PERTURBATION):
                lab = _pct_label(name, rel)
                rows.append(RowSpec(env_id, lab, "vehicle", default, True, lab,
                                    perturbed_params(name, rel)))
        rows.append(RowSpec(env_id, "gust", "gust", default, True, "nominal", X113, True))
    if env_id == "WIGThrustAltitude-v0":
        kw = tuple(THRUST_DAMPER.items())
        rows += [RowSpec(env_id, f"{lv} +damper", "rung", lv, False, "nominal", X113,
                         env_kwargs=kw) for lv in LEVELS if lv in levels]
    return rows


def gust_for_seed(seed: int) -> dict[str, Any]:
    """The discrete gust of the episode with seed ``seed`` (reset option ``gust``):
    :data:`GUST` with the start time uniform in :data:`GUST_START_RANGE_S` and the
    amplitude's sign + or - with probability 1/2, drawn (in that order) from
    ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(GUST_STREAM,)))``."""
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(GUST_STREAM,)))
    start = float(rng.uniform(*GUST_START_RANGE_S))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    return {**GUST, "amplitude_mps": sign * GUST["amplitude_mps"], "start_s": start}


def height_bands(env_id: str) -> list[float]:
    """The edges (chords) of the report's commanded-height bands: the task's
    ``target_range_c`` in :data:`N_BANDS` equal parts."""
    import gymnasium as gym

    import wig_gym  # noqa: F401

    env = gym.make(env_id)
    try:
        lo, hi = env.unwrapped.task.target_range_c
    finally:
        env.close()
    return [lo + (hi - lo) * k / N_BANDS for k in range(N_BANDS + 1)]


def _band(target_c: float, edges: Sequence[float]) -> int:
    k = int(np.searchsorted(edges, target_c, side="right")) - 1
    return min(max(k, 0), len(edges) - 2)


def band_label(edges: Sequence[float], k: int) -> str:
    """The label of band ``k``: ``"0.60-1.00"`` (chords)."""
    return f"{edges[k]:.2f}-{edges[k + 1]:.2f}"


# ------------------------------------------------------------- per-episode options
_PER_EPISODE_IDS: dict[str, str] = {}


def _per_episode_env_id(env_id: str) -> str:
    """An env id (namespace ``wig_eval``) whose vector env takes ``episode_options`` (a
    list of one options dict per sub-env): after the ordinary reset, sub-env ``i`` is
    reset again alone (``reset_mask``) with its own seed and the options merged with its
    dict, so that it plays what a single env plays from
    ``reset(seed=seed + i, options={**options, **episode_options[i]})``."""
    if env_id in _PER_EPISODE_IDS:
        return _PER_EPISODE_IDS[env_id]
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    spec = gym.spec(env_id)
    base = spec.vector_entry_point
    base_cls = load_env_creator(base) if isinstance(base, str) else base

    class PerEpisodeOptions(base_cls):  # type: ignore[misc, valid-type]
        def __init__(self, num_envs: int = 1, *, episode_options: Sequence[dict] | None = None,
                     **kwargs: Any) -> None:
            super().__init__(num_envs, **kwargs)
            if episode_options is not None and len(episode_options) != self.num_envs:
                raise ValueError(f"episode_options must hold {self.num_envs} dicts, got "
                                 f"{len(episode_options)}")
            self._episode_options = None if episode_options is None else list(episode_options)

        def reset(self, *, seed: Any = None, options: Any = None) -> Any:
            out = super().reset(seed=seed, options=options)
            if self._episode_options is None:
                return out
            if not isinstance(seed, (int, np.integer)):
                raise ValueError("per-episode options need an int seed")
            n = self.num_envs
            for i, extra in enumerate(self._episode_options):
                if not extra:
                    continue
                mask = np.zeros(n, dtype=bool)
                mask[i] = True
                seeds: list[int | None] = [None] * n
                seeds[i] = int(seed) + i
                out = super().reset(seed=seeds, options={**(options or {}), **extra,
                                                         "reset_mask": mask})
            return out

    new_id = f"wig_eval/{spec.name}-v{spec.version}"
    gym.register(id=new_id, entry_point=spec.entry_point, vector_entry_point=PerEpisodeOptions,
                 kwargs=dict(spec.kwargs), max_episode_steps=spec.max_episode_steps)
    _PER_EPISODE_IDS[env_id] = new_id
    return new_id


# ----------------------------------------------------------------------- controllers
def build_controller(name: str, env: Any) -> Any:
    """Classical controller ``name`` for ``env`` designed on the nominal vehicle:
    ``make_controller(name, env, design=X113)``, or without ``design`` where
    ``make_controller`` does not take it (``env`` is nominal, so the design is ``X113``
    either way)."""
    from wig_gym.physics import X113

    try:
        return make_controller(name, env, design=X113)
    except TypeError as e:
        if "design" not in str(e):
            raise
        return make_controller(name, env)


def controllers_for(env_id: str, wanted: Iterable[str] | None = None,
                    pretrained_dir: Path = PRETRAINED_DIR) -> list[tuple[str, Path | None]]:
    """``(name, path)`` of the controllers that fly ``env_id``: its classical ones
    (``path`` None, :data:`agents.controllers.APPLICABLE`) then its shipped policies,
    filtered by ``wanted`` (all if None)."""
    if env_id not in APPLICABLE:
        raise ValueError(f"env id must be one of {sorted(APPLICABLE)}, got {env_id!r}")
    names: list[tuple[str, Path | None]] = [(n, None) for n in APPLICABLE[env_id]]
    names += list(pretrained_policies(env_id, pretrained_dir).items())
    keep = None if wanted is None else set(wanted)
    return [(n, p) for n, p in names if keep is None or n in keep]


class _OneTorchThread:
    """Run torch on one thread inside the block (a small MLP on a 300-row batch is ~10x
    faster than with torch's thread pool competing with the env's step); restores it."""

    def __enter__(self) -> _OneTorchThread:
        self.prev = None
        if "torch" in sys.modules:
            torch = sys.modules["torch"]
            self.prev = torch.get_num_threads()
            torch.set_num_threads(1)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.prev is not None:
            sys.modules["torch"].set_num_threads(self.prev)


# ------------------------------------------------------------------------ rollouts
#: The per-episode fields of :class:`agents.batch_rollout.BatchOutcome`, in its order.
def _outcome_fields() -> tuple[str, ...]:
    from .batch_rollout import BatchOutcome

    return tuple(f.name for f in dataclasses.fields(BatchOutcome))


#: The raw file's leading columns; then every BatchOutcome field, then :data:`TAIL_COLUMNS`.
HEAD_COLUMNS: tuple[str, ...] = (
    "env_id", "controller", "controller_kind", "row", "kind", "gust_level", "default_rung",
    "vehicle", "episode", "seed", "gust_start_s", "gust_amplitude_mps")
TAIL_COLUMNS: tuple[str, ...] = ("end_cause_name", "t_end_s", "band", "band_c")


def raw_columns() -> tuple[str, ...]:
    """The raw file's columns, in order: :data:`HEAD_COLUMNS`, every
    :class:`~agents.batch_rollout.BatchOutcome` field, :data:`TAIL_COLUMNS`."""
    return (*HEAD_COLUMNS, *_outcome_fields(), *TAIL_COLUMNS)


def run_row(spec: RowSpec, name: str, policy: Any, n: int, kind: str = "classical",
            edges: Sequence[float] | None = None) -> list[dict[str, Any]]:
    """``n`` episodes of ``policy`` (named ``name``; ``kind`` ``"classical"`` or
    ``"policy"``) in row ``spec``, batched (:func:`agents.batch_rollout.run_batch`);
    one raw dict per episode (:func:`raw_columns`)."""
    from wig_gym.envs import END_CAUSES

    from .batch_rollout import run_batch

    seed = spec.seed()
    options: dict[str, Any] = {"gust_level": spec.gust_level}
    env_id, kwargs = spec.env_id, dict(spec.env_kwargs)
    gusts: list[dict[str, Any] | None] = [None] * n
    if spec.gust:
        gusts = [gust_for_seed(seed + i) for i in range(n)]
        env_id = _per_episode_env_id(spec.env_id)
        kwargs["episode_options"] = [{"gust": g} for g in gusts]
    params = spec.params
    if params is None:
        from wig_gym.physics import X113

        params = X113
    out = run_batch(env_id, policy, seed, n, options, params=params, **kwargs)
    edges = height_bands(spec.env_id) if edges is None else edges
    dt_s = _dt_s(spec.env_id)
    rows = []
    for i, r in enumerate(out.rows(seed)):
        g = gusts[i]
        row: dict[str, Any] = {
            "env_id": spec.env_id, "controller": name, "controller_kind": kind,
            "row": spec.label, "kind": spec.kind, "gust_level": spec.gust_level,
            "default_rung": int(spec.default), "vehicle": spec.vehicle, "episode": i,
            "seed": r.pop("seed"),
            "gust_start_s": None if g is None else g["start_s"],
            "gust_amplitude_mps": None if g is None else g["amplitude_mps"]}
        row.update(r)
        code = int(row["end_cause"])
        row["end_cause_name"] = END_CAUSES[code] if 0 <= code < len(END_CAUSES) else str(code)
        row["t_end_s"] = int(row["steps"]) * dt_s
        k = _band(float(row["target_c"]), edges)
        row["band"] = k
        row["band_c"] = band_label(edges, k)
        rows.append(row)
    return rows


_DT: dict[str, float] = {}


def _dt_s(env_id: str) -> float:
    if env_id not in _DT:
        import gymnasium as gym

        import wig_gym  # noqa: F401

        env = gym.make(env_id)
        _DT[env_id] = float(env.unwrapped.setup.dt_s)
        env.close()
    return _DT[env_id]


@dataclass(frozen=True)
class Job:
    """One (task, controller, row) of a run."""

    spec: RowSpec
    controller: str
    path: Path | None  # a policy file; None for a classical controller

    @property
    def kind(self) -> str:
        """``"classical"`` or ``"policy"``."""
        return "classical" if self.path is None else "policy"


def plan(env_ids: Sequence[str] = ENV_IDS, controllers: Iterable[str] | None = None,
         levels: Sequence[str] | None = None, stress: bool = True, default_only: bool = False,
         pretrained_dir: Path = PRETRAINED_DIR, classical_only: bool = False) -> list[Job]:
    """The jobs of a run, task by task, controller by controller, row by row:
    ``levels`` (every rung if None; each task's default rung only with
    ``default_only``), the stress rows with ``stress`` (:func:`task_rows`). Raises
    ValueError for an unknown env id or a controller that flies none of the tasks."""
    wanted = None if controllers is None else list(controllers)
    jobs = []
    for env_id in env_ids:
        lv = [default_level(env_id)] if default_only else levels
        rows = task_rows(env_id, lv, stress)
        for name, path in controllers_for(env_id, wanted, pretrained_dir):
            if classical_only and path is not None:
                continue
            jobs += [Job(spec, name, path) for spec in rows]
    if wanted is not None:
        missing = set(wanted) - {j.controller for j in jobs}
        if missing and not classical_only:
            raise ValueError(f"unknown or inapplicable controllers {sorted(missing)}")
    return jobs


def load_policies(jobs: Iterable[Job], allow_pickle: bool = False) -> dict[tuple[str, str], Any]:
    """Every policy the jobs need, loaded and checked against its env before the first
    episode (legacy pickled files only with ``allow_pickle``)."""
    import gymnasium as gym

    import wig_gym  # noqa: F401

    out: dict[tuple[str, str], Any] = {}
    for job in jobs:
        key = (job.spec.env_id, job.controller)
        if job.path is not None and key not in out:
            env = gym.make(job.spec.env_id)
            out[key] = load_policy(job.path, allow_pickle=allow_pickle)
            out[key].check_env(env)
            env.close()
    return out


def run_jobs(jobs: Sequence[Job], n: int, progress: bool = False, allow_pickle: bool = False,
             on_row: Callable[[Job, list[dict[str, Any]]], None] | None = None,
             policies: dict[tuple[str, str], Any] | None = None) -> list[dict[str, Any]]:
    """Fly every job's ``n`` episodes (batched); the raw rows, in job order. A fresh
    classical controller per row, designed on the nominal vehicle
    (:func:`build_controller`); the policies (``policies``, else loaded first by
    :func:`load_policies`) run with torch on one thread. ``on_row(job, rows)`` is called
    after each row; ``progress``: a tqdm bar over the rows."""
    import gymnasium as gym

    import wig_gym  # noqa: F401

    if n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    if policies is None:
        policies = load_policies(jobs, allow_pickle)
    probes: dict[str, Any] = {}
    edges = {e: height_bands(e) for e in dict.fromkeys(j.spec.env_id for j in jobs)}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="eval", unit="row")
    rows: list[dict[str, Any]] = []
    try:
        with _OneTorchThread():
            for job in jobs:
                env_id = job.spec.env_id
                if job.path is None:
                    probe = probes.get(env_id) or probes.setdefault(env_id, gym.make(env_id))
                    policy = build_controller(job.controller, probe)
                else:
                    policy = policies[env_id, job.controller]
                if bar is not None:
                    bar.set_postfix_str(f"{env_id} {job.controller} {job.spec.label}")
                got = run_row(job.spec, job.controller, policy, n, job.kind, edges[env_id])
                rows += got
                if on_row is not None:
                    on_row(job, got)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        for probe in probes.values():
            probe.close()
    return rows


# ------------------------------------------------------------------------- raw files
def _cell_text(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        # Ten significant digits: the report needs far fewer, and ``check`` compares the
        # regenerated episodes' cells in this same form (half the file of repr's 17).
        return f"{float(v):.10g}"
    return str(v)


def format_rows(rows: Iterable[dict[str, Any]], columns: Sequence[str] | None = None
                ) -> list[list[str]]:
    """The raw rows as the file's cells (floats to ten significant digits; bools 0/1;
    None empty), in ``columns`` order (default :func:`raw_columns`)."""
    cols = list(raw_columns() if columns is None else columns)
    return [[_cell_text(r.get(c)) for c in cols] for r in rows]


_INT_COLUMNS = {"default_rung", "episode", "seed", "steps", "end_cause", "band",
                "surface_contact", "terminated", "success"}
_STR_COLUMNS = {"env_id", "controller", "controller_kind", "row", "kind", "gust_level",
                "vehicle", "end_cause_name", "band_c"}


def _typed(col: str, text: str) -> Any:
    if text == "":
        return None
    if col in _STR_COLUMNS:
        return text
    if col in _INT_COLUMNS:
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def write_raw(rows: Sequence[dict[str, Any]], out_dir: Path, meta: dict[str, Any]) -> Path:
    """Write ``episodes.csv.gz`` (one line per episode, :func:`raw_columns`; gzip with a
    zero mtime, so the same rows give the same bytes) and ``meta.json`` into
    ``out_dir`` (created); returns ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = raw_columns()
    w.writerow(cols)
    w.writerows(format_rows(rows, cols))
    with open(out_dir / EPISODES_FILE, "wb") as f, \
            gzip.GzipFile(filename="", mode="wb", fileobj=f, mtime=0) as gz:
        gz.write(buf.getvalue().encode())
    (out_dir / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return out_dir


def read_raw(raw_dir: Path, typed: bool = True) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The episodes (dicts; typed: ints, floats, strings, None for empty cells; else
    the cells as written) and the meta of a raw folder (:func:`write_raw`)."""
    raw_dir = Path(raw_dir)
    with gzip.open(raw_dir / EPISODES_FILE, "rt", newline="") as f:
        rows = list(csv.DictReader(f))
    if typed:
        rows = [{k: _typed(k, v) for k, v in r.items()} for r in rows]
    meta = json.loads((raw_dir / META_FILE).read_text())
    return rows, meta


def make_meta(env_ids: Sequence[str], n: int, jobs: Sequence[Job], wall_time_s: float,
              command: str | None = None) -> dict[str, Any]:
    """The meta of a run: the command line, the seeds rule, the rows, the stress rows'
    definitions, the bands, the step, the :func:`provenance` (versions, code revision, env
    kwargs) and the wall time."""
    import wig_gym
    from wig_gym.physics import X113

    env_ids = list(dict.fromkeys(env_ids))
    return {
        "command": command if command is not None else " ".join(["python", *sys.argv]),
        "wig_gym_version": wig_gym.__version__,
        "episodes_per_row": n,
        "rows": len(jobs),
        "episodes": n * len(jobs),
        "seeds": f"rung k (index in {', '.join(LEVELS)}), episode i: "
                 "1_000_000 + 10_000 k + i; the perturbed-vehicle and gust rows fly the "
                 "default rung's seeds",
        "seed_base": TEST_SEED_BASE,
        "levels": list(LEVELS),
        "default_rungs": {e: default_level(e) for e in env_ids},
        "perturbation": {"fields": list(PERTURBED_FIELDS), "relative": PERTURBATION,
                         "signs": "+ and -, each field alone",
                         "nominal": {f: getattr(X113, f) for f in PERTURBED_FIELDS},
                         "controllers": "designed on the nominal X113"},
        "gust": {**GUST, "amplitude_sign": "+ or - with probability 1/2",
                 "start_s_range": list(GUST_START_RANGE_S),
                 "draws": "numpy default_rng(SeedSequence(seed, spawn_key=(1,))): "
                          "start uniform, then sign"},
        "height_bands_c": {e: height_bands(e) for e in env_ids},
        "thrust_damper_rows": {"env_kwargs": THRUST_DAMPER,
                               "label": "<rung> +damper, seeds of the rung"},
        "dt_s": {e: _dt_s(e) for e in env_ids},
        "controllers": {e: list(dict.fromkeys(j.controller for j in jobs
                                              if j.spec.env_id == e)) for e in env_ids},
        "columns": list(raw_columns()),
        **provenance(env_ids),
        "python": sys.version.split()[0],
        "wall_time_s": round(wall_time_s, 1),
    }


# ------------------------------------------------------------- summary results (API)
@dataclass
class Result:
    """One summary row: the statistics (:func:`agents.metrics.row_stats`) of
    ``controller`` on ``env_id`` at gust level ``level`` over the test episodes."""

    env_id: str
    controller: str
    level: str
    metrics: dict[str, Any]


def evaluate(env_ids: Sequence[str] = ENV_IDS, controllers: Iterable[str] | None = None,
             levels: Sequence[str] = LEVELS, n_episodes: int = 50, progress: bool = True,
             pretrained_dir: Path = PRETRAINED_DIR, keep_traces_seed_index: int = 0,
             allow_pickle: bool = False
             ) -> tuple[list[Result], dict[str, dict[str, Trajectory]]]:
    """The rung rows of ``levels`` (no stress rows), batched, summarised: one
    :class:`Result` per (task, controller, level), and per env one trace per controller
    (episode ``keep_traces_seed_index`` of the first level, flown alone with
    :func:`agents.rollout.run_episode`) for the plots. Every policy is loaded (and
    checked against its env) before the first episode; legacy pickled model files only
    with ``allow_pickle``."""
    import gymnasium as gym

    import wig_gym  # noqa: F401

    jobs = plan(env_ids, controllers, levels, stress=False, pretrained_dir=pretrained_dir)
    policies = load_policies(jobs, allow_pickle)
    results: list[Result] = []

    def summarise(job: Job, rows: list[dict[str, Any]]) -> None:
        results.append(Result(job.spec.env_id, job.controller, job.spec.gust_level,
                              row_stats(rows)))

    run_jobs(jobs, n_episodes, progress=progress, on_row=summarise, policies=policies)
    traces: dict[str, dict[str, Trajectory]] = {}
    first = levels[0] if levels else None
    envs: dict[str, Any] = {}
    try:
        for job in jobs:
            env_id = job.spec.env_id
            if job.spec.gust_level != first or keep_traces_seed_index >= n_episodes:
                continue
            env = envs.get(env_id) or envs.setdefault(env_id, gym.make(env_id))
            policy = (build_controller(job.controller, env) if job.path is None
                      else policies[env_id, job.controller])
            seed = seeds_for_level(first, keep_traces_seed_index + 1)[-1]
            with _OneTorchThread():
                traces.setdefault(env_id, {})[job.controller] = run_episode(
                    env, policy, seed, options={"gust_level": first})
    finally:
        for env in envs.values():
            env.close()
    return results, traces


def format_cell(m: dict[str, Any], key: str, fmt: str) -> str:
    """One summary-table cell of :data:`COLUMNS` (``return_ci`` as ``[low, high]``,
    NaN as ``-``)."""
    if key == "return_ci":
        return f"[{m['return_ci_low']:.1f}, {m['return_ci_high']:.1f}]"
    v = m[key]
    return "-" if isinstance(v, float) and math.isnan(v) else fmt.format(v)


def provenance(env_ids: Iterable[str]) -> dict[str, Any]:
    """What made a set of results: the package versions, the code revision (when run
    from a git checkout) and each env's registered keyword arguments (its
    ``env.spec.kwargs``; the conditions are the default ``gust_level`` rung's unless the
    rows say otherwise)."""
    import json as _json
    import subprocess
    from importlib import metadata

    import gymnasium as gym

    versions = {}
    for name in ("wig-gym", "gymnasium", "numpy", "stable-baselines3", "torch"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:  # an extra that is not installed
            versions[name] = None
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).resolve().parent,
                             timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        rev = None
    kwargs = {e: _json.loads(_json.dumps(dict(gym.spec(e).kwargs), default=str))
              for e in env_ids}
    return {"versions": versions, "revision": rev, "env_kwargs": kwargs}


def write_tables(results: list[Result], out_dir: Path) -> tuple[Path, Path]:
    """Write ``results.csv`` (every scalar statistic, one row per result),
    ``results.md`` (one Markdown table of :data:`COLUMNS` per env) and ``results.json``
    (their :func:`provenance`) into ``out_dir``, created if needed; returns the first two
    paths. (``eval.py`` writes the raw files and :mod:`agents.report`'s report instead.)"""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "results.json").write_text(json.dumps(
        provenance(dict.fromkeys(r.env_id for r in results)), indent=2) + "\n")
    csv_path = out_dir / "results.csv"
    keys = sorted({k for r in results for k, v in r.metrics.items() if not isinstance(v, dict)})
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["env_id", "controller", "gust_level", *keys])
        for r in results:
            w.writerow([r.env_id, r.controller, r.level, *(r.metrics.get(k) for k in keys)])
    md_path = out_dir / "results.md"
    lines = []
    for env_id in dict.fromkeys(r.env_id for r in results):
        lines += [*summary_table(env_id, [r for r in results if r.env_id == env_id]), ""]
    md_path.write_text("\n".join(lines))
    return csv_path, md_path


def summary_table(env_id: str, results: Sequence[Result]) -> list[str]:
    """The lines of one env's summary table: a ``### <env_id>`` heading and the
    :data:`COLUMNS` table with the ``controller`` and ``gusts`` columns first (the
    format the site reads from ``docs/results.md``)."""
    lines = [f"### {env_id}", "",
             "| controller | gusts | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|---|" + "---|" * len(COLUMNS)]
    for r in results:
        cells = [format_cell(r.metrics, k, f) for k, _, f in COLUMNS]
        lines.append(f"| {r.controller} | {r.level} | " + " | ".join(cells) + " |")
    return lines


def plot(results: list[Result], traces: dict[str, dict[str, Trajectory]], out_dir: Path
         ) -> list[Path]:
    """Write ``traces_<env_id>.png`` per task (height, pitch and throttle of every
    controller on one shared test seed, titled with its gust level) and
    ``bars_success.png`` / ``bars_rms_height_error_m.png`` (per task and gust level, the
    legend above the panels) into ``out_dir``; return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for env_id, by_ctrl in traces.items():
        fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
        for name, tr in by_ctrl.items():
            ax[0].plot(tr.t, tr.h, label=name)
            ax[1].plot(tr.t, tr.extra["pitch_deg"], label=name)
            ax[2].plot(tr.t, tr.extra["throttle"], label=name)
        first = next(iter(by_ctrl.values()))
        ax[0].plot(first.t, first.ref, "k--", lw=1, label="target")
        ax[0].set_ylabel("height (m)")
        ax[1].set_ylabel("pitch (deg)")
        ax[2].set_ylabel("throttle")
        ax[2].set_xlabel("t (s)")
        ax[0].legend(fontsize=8, ncol=3)
        # evaluate() keeps the traces of the first level it runs: the env's first result.
        level = next((r.level for r in results if r.env_id == env_id), None)
        gusts = "" if level is None else f", gust level '{level}'"
        ax[0].set_title(f"{env_id}: one shared test seed{gusts}")
        p = out_dir / f"traces_{env_id}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    for key, label in (("success", "success rate"), ("rms_height_error_m", "RMS height error (m)")):
        fig, axes = plt.subplots(1, len(traces) or 1, figsize=(4 * max(len(traces), 1), 3.5),
                                 constrained_layout=True, squeeze=False)
        for ax, env_id in zip(axes[0], traces, strict=False):
            rs = [r for r in results if r.env_id == env_id]
            names = list(dict.fromkeys(r.controller for r in rs))
            levels = list(dict.fromkeys(r.level for r in rs))
            width = 0.8 / max(len(levels), 1)
            for j, lv in enumerate(levels):
                vals = [next((r.metrics[key] for r in rs if r.controller == n and r.level == lv),
                             np.nan) for n in names]
                ax.bar(np.arange(len(names)) + j * width, vals, width, label=lv)
            ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=30,
                          fontsize=8)
            ax.set_title(env_id, fontsize=9)
            ax.set_ylabel(label)
        # Above the panels, not over the bars (PPO's, last, are often the tallest).
        fig.legend(*axes[0][0].get_legend_handles_labels(), loc="outside upper center",
                   ncol=4, fontsize=7, title="gust level", title_fontsize=7)
        p = out_dir / f"bars_{key}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    return paths
