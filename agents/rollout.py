"""Run a controller (classical or SB3) through episodes of a wig-gym env."""

from __future__ import annotations

from typing import Any

import numpy as np

from .metrics import Trajectory


def run_episode(env: Any, policy: Any, seed: int, options: dict[str, Any] | None = None,
                deterministic: bool = True) -> Trajectory:
    """One episode with ``policy.predict`` (SB3 signature) from ``env.reset(seed=seed)``.

    The policy's state is threaded through and ``episode_start`` is true on the first
    call, as SB3 does for recurrent policies; stateless policies ignore both.
    """
    obs, info = env.reset(seed=seed, options=options)
    state = None
    start = np.array([True])
    t, h, ref, acts, rews = [], [], [], [], []
    extra: dict[str, list[float]] = {"pitch_deg": [], "throttle": [], "elevator_deg": [],
                                      "alpha_deg": []}
    h0 = info["height_m"]
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start,
                                       deterministic=deterministic)
        start = np.array([False])
        obs, reward, terminated, truncated, info = env.step(action)
        t.append(info["t_s"])
        h.append(info["height_m"])
        ref.append(info["target_height_m"])
        acts.append(np.asarray(action, dtype=float).reshape(-1))
        rews.append(float(reward))
        for k in extra:
            extra[k].append(float(info[k]))
        if terminated or truncated:
            break
    tr = Trajectory(t=np.array(t), h=np.array(h), ref=np.array(ref), actions=np.array(acts),
                    rewards=np.array(rews), success=bool(info["success"]),
                    surface_contact=bool(info["surface_contact"]), terminated=bool(terminated),
                    extra={k: np.array(v) for k, v in extra.items()}, h_start_m=h0)
    return tr
