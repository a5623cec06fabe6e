"""An episode's random inputs given from outside: ``reset(options={"noise": {...}})``.

An episode of a WIG env draws three kinds of random numbers from its generator
(``env.np_random``), in this order:

``"start"``
    the task's ``n_uniform`` uniforms in [0, 1) (start height, command schedule: one
    ``rng.random(n_uniform)`` call, :meth:`~wig_gym.envs.tasks.Task.from_uniform`);
``"sea"``
    with waves, the sea's ``2 x n`` uniforms in [0, 1) (row 0: each component's
    frequency jitter within its bin, row 1: its phase / 2 pi; ``n`` = 32, or 31 with a
    swell), drawn from a generator seeded by the env's generator
    (:meth:`~wig_gym.envs.engine.Engine._install_sea`);
``"turbulence"``
    with turbulence, 4 standard normals per row: row 0 sets the turbulence at reset and
    row ``t`` the turbulence for the step after step ``t`` (an episode of ``E`` steps
    reads ``E + 1`` rows), drawn in blocks of
    :data:`~wig_gym.envs.constants.NOISE_BLOCK_STEPS` rows: the first block at reset, the
    next when a block is used up.

Each key given replaces that draw; the generator is advanced exactly as without the
option (an override changes only what it names), so with the numbers a seed would draw,
``reset(seed=s, options={"noise": ...})`` plays the episode of ``reset(seed=s)`` bit for
bit. ``"turbulence"`` may hold fewer rows than the episode has steps: later rows come from
the generator. This is the hook for variance-reduction estimators of rare events
(``agents.rare_events``: subset simulation over these numbers). The vector env takes the
same keys with a leading axis of ``num_envs`` (one row per env; the envs a
``reset_mask`` leaves alone ignore theirs); autoresets draw from the generator.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..physics import surface as _surface
from .constants import NOISE_BLOCK_STEPS

__all__ = ["NOISE_KEYS", "EpisodeNoise", "noise_shapes", "parse_noise"]

#: The keys ``options["noise"]`` may hold.
NOISE_KEYS: tuple[str, ...] = ("start", "sea", "turbulence")
#: Standard normals per step of the turbulence (the Dryden filters' inputs).
N_CHANNELS = 4
#: The most turbulence rows accepted (an episode of 10^6 steps).
MAX_ROWS = 1_000_000


@dataclass(frozen=True, eq=False)
class EpisodeNoise:
    """The checked ``options["noise"]`` of one episode (None: drawn from the generator)."""

    start: tuple[float, ...] | None = None
    sea: tuple[np.ndarray, np.ndarray] | None = None  # (jitter, phase / 2 pi) uniforms
    turbulence: np.ndarray | None = None  # (rows, 4) float64, C-contiguous


def _array(where: str, value: object) -> np.ndarray:
    if isinstance(value, (str, bytes)) or value is None:
        raise ValueError(f"{where} must be an array of real numbers, got {value!r}")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where} must be an array of real numbers ({exc})") from None
    if a.dtype == np.bool_ or a.dtype.kind not in "iuf":
        raise ValueError(f"{where} must hold real numbers, got dtype {a.dtype}")
    a = np.array(a, dtype=np.float64)  # a copy: later edits of the caller's array are not seen
    if not np.isfinite(a).all():
        raise ValueError(f"{where} must be finite (no NaN or inf)")
    return a


def _uniforms(where: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    a = _array(where, value)
    if a.shape != shape:
        raise ValueError(f"{where} must have shape {shape}, got {a.shape}")
    if not ((a >= 0.0) & (a < 1.0)).all():
        raise ValueError(f"{where} must hold uniforms in [0, 1)")
    return a


def sea_components(swell: bool) -> int:
    """The number of random sea components (the swell, if any, is deterministic)."""
    return _surface.N_SEA - (1 if swell else 0)


def parse_noise(value: object, n_uniform: int, *, turbulence: bool, sea: int | None,
                where: str = "options['noise']") -> EpisodeNoise:
    """Check ``options["noise"]`` against the episode: ``n_uniform`` start uniforms,
    whether it has ``turbulence``, and its number of random ``sea`` components (None: a
    flat sea). ``ValueError`` naming the key, its shape and its range otherwise."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{where} must be a dict with keys among {NOISE_KEYS}, "
                         f"got {type(value).__name__}")
    bad = sorted(str(k) for k in value if k not in NOISE_KEYS)
    if bad:
        raise ValueError(f"{where} has unknown keys {bad}; allowed {NOISE_KEYS}")
    start = None
    if "start" in value:
        start = tuple(_uniforms(f"{where}['start']", value["start"], (n_uniform,)).tolist())
    sea_u = None
    if "sea" in value:
        if sea is None:
            raise ValueError(f"{where}['sea'] is given but the episode's sea is flat")
        a = _uniforms(f"{where}['sea']", value["sea"], (2, sea))
        sea_u = (a[0].copy(), a[1].copy())
    turb = None
    if "turbulence" in value:
        if not turbulence:
            raise ValueError(f"{where}['turbulence'] is given but the episode has no "
                             f"turbulence (gust_level 'none')")
        a = _array(f"{where}['turbulence']", value["turbulence"])
        if a.ndim != 2 or a.shape[1] != N_CHANNELS or not 1 <= a.shape[0] <= MAX_ROWS:
            raise ValueError(f"{where}['turbulence'] must have shape (rows, {N_CHANNELS}) "
                             f"with 1 <= rows <= {MAX_ROWS}, got {a.shape}")
        turb = np.ascontiguousarray(a)
    return EpisodeNoise(start=start, sea=sea_u, turbulence=turb)


def noise_shapes(env: Any, options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The shapes of ``options["noise"]``'s arrays for an episode of ``env`` (single or
    vector, wrapped or not) with these reset ``options``: ``{"start": (n,), "sea":
    (2, n) or None, "turbulence": (episode_steps + 1, 4) or None}`` (None: the episode
    draws none; a vector env's arrays take a leading ``num_envs`` axis)."""
    eng = env.unwrapped.engine
    opts = {k: v for k, v in (options or {}).items() if k != "noise"}
    # Draw on a throwaway generator: only the episode's conditions are read.
    ep = eng.sample(np.random.default_rng(0), opts or None)
    cond = ep.conditions
    return {"start": (eng.task.n_uniform,),
            "sea": None if cond.sea is None else (2, sea_components(
                cond.sea.swell_height_m > 0.0)),
            "turbulence": (eng.setup.episode_steps + 1, N_CHANNELS) if ep.gust_level != "none"
            else None}


def inject_rows(noise: Any, rows: np.ndarray) -> None:
    """Overwrite the first rows of a noise block (``NOISE_BLOCK_STEPS x 4`` flat: a list,
    or a 1-D float64 array view) with ``rows`` (at most a block)."""
    m = min(len(rows), NOISE_BLOCK_STEPS)
    flat = rows[:m].reshape(-1)
    if isinstance(noise, list):
        noise[:flat.size] = flat.tolist()
    else:
        noise[:flat.size] = flat
