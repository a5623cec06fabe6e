"""Many seeded episodes at once: a controller on wig-gym's native vector env.

``run_batch(env_id, policy, seed, n)`` plays the episodes that single envs would play
from ``reset(seed=seed + i)``, ``i < n`` (the vector env seeds sub-env ``i`` with
``seed + i`` and is bit-identical to single envs, ``wig_gym.envs.vector``), with one
batched ``policy.predict`` per step, so a classical controller costs about as much for
100 episodes as for one. Only each sub-env's first episode counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.physics import X113, VehicleParams


@dataclass(frozen=True)
class BatchOutcome:
    """Per-episode results (arrays of length ``n``)."""

    surface_contact: np.ndarray
    terminated: np.ndarray
    success: np.ndarray
    steps: np.ndarray  # steps flown
    rms_height_error_m: np.ndarray  # over the steps flown
    mean_sq_action_change: np.ndarray  # mean over steps of |a[t] - a[t-1]|^2 (action units)
    target_c: np.ndarray  # first target height (chords)


def run_batch(env_id: str, policy: Any, seed: int, n: int,
              options: dict[str, Any] | None = None, params: VehicleParams = X113,
              **env_kwargs: Any) -> BatchOutcome:
    """``n`` episodes of ``policy`` (SB3-style ``predict`` with batched state)."""
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        params=params, **env_kwargs)
    try:
        obs, info = venv.reset(seed=seed, options=options)
        target = np.asarray(info["target_height_m"], dtype=float) / params.chord
        done = np.zeros(n, dtype=bool)
        contact = np.zeros(n, dtype=bool)
        term = np.zeros(n, dtype=bool)
        success = np.zeros(n, dtype=bool)
        steps = np.zeros(n, dtype=int)
        sq = np.zeros(n)
        da2 = np.zeros(n)
        # The observation's last throttle and elevator are the applied actions' values.
        prev = np.asarray(obs, dtype=float)[:, 8:8 + venv.single_action_space.shape[0]]
        state, start = None, np.ones(n, dtype=bool)
        while not done.all():
            action, state = policy.predict(obs, state=state, episode_start=start)
            obs, _, te, tr, info = venv.step(action)
            live = ~done
            e = np.asarray(info["height_error_m"], dtype=float)
            sq[live] += e[live] ** 2
            a = np.clip(np.asarray(action, dtype=float).reshape(n, -1), -1.0, 1.0)
            da2[live] += ((a - prev) ** 2).sum(axis=1)[live]
            prev = a
            steps[live] += 1
            end = (te | tr) & live
            contact[end] = np.asarray(info["surface_contact"])[end]
            success[end] = np.asarray(info["success"])[end]
            term[end] = te[end]
            done |= te | tr
            start = te | tr  # next_step autoreset: those rows restart (and are ignored)
    finally:
        venv.close()
    return BatchOutcome(surface_contact=contact, terminated=term, success=success,
                        steps=steps, rms_height_error_m=np.sqrt(sq / steps),
                        mean_sq_action_change=da2 / steps, target_c=target)
