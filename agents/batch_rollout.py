"""Many seeded episodes at once: a controller on wig-gym's native vector env.

``run_batch(env_id, policy, seed, n)`` plays the episodes that single envs would play
from ``reset(seed=seed + i)``, ``i < n`` (the vector env seeds sub-env ``i`` with
``seed + i`` and is bit-identical to single envs, ``wig_gym.envs.vector``), with one
batched ``policy.predict`` per step, so a classical controller costs about as much for
100 episodes as for one. Only each sub-env's first episode counts.

The outcome holds one row per episode: the return, the safety cost
(``info["cost"]`` summed), how and when it ended (``info["end_cause"]``, the codes of
:data:`wig_gym.envs.END_CAUSES`), the RMS height error, the action variation, and the
lowest clearance; :meth:`BatchOutcome.rows` gives them as dicts (the raw per-episode
files of ``eval.py`` and the tuning scripts).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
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
    returns: np.ndarray  # sum of rewards
    cost: np.ndarray  # sum of info["cost"]
    end_cause: np.ndarray  # info["end_cause"] code of the last step (0: not terminated)
    min_clearance_m: np.ndarray  # lowest clearance over the episode (info["clearance_m"])

    def rows(self, seed: int) -> list[dict[str, Any]]:
        """One dict per episode (``seed`` is the first episode's seed), plain Python
        values."""
        out = []
        cols = {f.name: getattr(self, f.name) for f in fields(self)}
        for i in range(len(self.steps)):
            row: dict[str, Any] = {"seed": seed + i}
            for k, a in cols.items():
                x = a[i]
                row[k] = bool(x) if a.dtype == bool else (
                    int(x) if np.issubdtype(a.dtype, np.integer) else float(x))
            out.append(row)
        return out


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
        cause = np.zeros(n, dtype=int)
        sq = np.zeros(n)
        da2 = np.zeros(n)
        ret = np.zeros(n)
        cost = np.zeros(n)
        low = np.asarray(info["clearance_m"], dtype=float).copy()
        # The observation's last throttle and elevator are the applied actions' values.
        prev = np.asarray(obs, dtype=float)[:, 8:8 + venv.single_action_space.shape[0]]
        state, start = None, np.ones(n, dtype=bool)
        while not done.all():
            action, state = policy.predict(obs, state=state, episode_start=start)
            obs, r, te, tr, info = venv.step(action)
            live = ~done
            e = np.asarray(info["height_error_m"], dtype=float)
            sq[live] += e[live] ** 2
            ret[live] += np.asarray(r, dtype=float)[live]
            if "cost" in info:
                cost[live] += np.asarray(info["cost"], dtype=float)[live]
            cl = np.asarray(info["clearance_m"], dtype=float)
            low[live] = np.minimum(low[live], cl[live])
            a = np.clip(np.asarray(action, dtype=float).reshape(n, -1), -1.0, 1.0)
            da2[live] += ((a - prev) ** 2).sum(axis=1)[live]
            prev = a
            steps[live] += 1
            end = (te | tr) & live
            contact[end] = np.asarray(info["surface_contact"])[end]
            success[end] = np.asarray(info["success"])[end]
            if "end_cause" in info:
                cause[end] = np.asarray(info["end_cause"]).astype(int)[end]
            term[end] = te[end]
            done |= te | tr
            start = te | tr  # next_step autoreset: those rows restart (and are ignored)
    finally:
        venv.close()
    return BatchOutcome(surface_contact=contact, terminated=term, success=success,
                        steps=steps, rms_height_error_m=np.sqrt(sq / steps),
                        mean_sq_action_change=da2 / steps, target_c=target, returns=ret,
                        cost=cost, end_cause=cause, min_clearance_m=low)
