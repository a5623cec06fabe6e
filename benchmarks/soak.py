"""Soak test: random actions through the three WIG envs in severe turbulence.

    python benchmarks/soak.py                 # 10^6 steps in all (about a minute)
    python benchmarks/soak.py --steps 30000   # a quick one (the test suite runs this)

Each env is made with ``gymnasium.make`` (so the passive env checker is in the loop),
with ``gust_level="severe"``, and driven by uniform random actions, plus every 50th
episode one with a random discrete gust and random reset options. Every step is checked:
observation float32, finite and inside the observation space, reward a finite float in
[-1, 1], flags booleans, info values finite. Any failure raises; the summary prints
steps, episodes, how they ended, the largest observation component seen and the
process's resident memory at 20 points of the run (flat: it grows by less than
``--max-growth-mib`` from the first point after warm-up, 5 % in, to the end).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time
import warnings
from collections import Counter
from typing import Any

import gymnasium as gym
import numpy as np

import wig_gym  # noqa: F401  (registers the envs)

ENV_IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")


def _random_options(rng: np.random.Generator) -> dict[str, Any]:
    return {
        "gust": {
            "kind": str(rng.choice(["1-cosine", "triangular"])),
            "amplitude_mps": float(rng.uniform(-8.0, 8.0)),
            "half_width_m": float(rng.uniform(2.0, 100.0)),
            "start_s": float(rng.uniform(0.0, 20.0)),
            "component": str(rng.choice(["vertical", "horizontal"])),
        }
    }


def rss_mib() -> float:
    """Resident set size of this process in MiB (peak RSS where /proc is missing)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):  # pragma: no cover - non-Linux
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 2**20 if sys.platform == "darwin" else peak / 2**10


def soak(steps: int = 1_000_000, seed: int = 0) -> dict[str, Any]:
    """Run ``steps`` random-action steps split over the three envs; return a summary
    (``rss_mib``: resident memory at 20 evenly spaced points, the first 5 % in)."""
    rng = np.random.default_rng(seed)
    marks = {max(1, round(steps * (j + 1) / 20)) for j in range(20)}
    rss: list[float] = []
    done = 0
    ends: Counter[str] = Counter()
    episodes = 0
    max_abs_obs = 0.0
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a passive-checker warning is a failure
        for k, env_id in enumerate(ENV_IDS):
            per_env = steps // len(ENV_IDS) + (k < steps % len(ENV_IDS))
            env = gym.make(env_id, gust_level="severe")
            space = env.observation_space
            env.action_space.seed(seed + k)
            obs, _ = env.reset(seed=seed + k)
            for i in range(per_env):
                obs, reward, term, trunc, info = env.step(env.action_space.sample())
                done += 1
                if done in marks:
                    rss.append(rss_mib())
                if not (obs.dtype == np.float32 and np.isfinite(obs).all()
                        and space.contains(obs)):
                    raise AssertionError(f"{env_id} step {i}: bad observation {obs!r}")
                lo, hi = env.unwrapped.task.reward_bounds()
                if not (isinstance(reward, float) and math.isfinite(reward)
                        and lo <= reward <= hi):
                    raise AssertionError(f"{env_id} step {i}: bad reward {reward!r}")
                if not (isinstance(term, bool) and isinstance(trunc, bool)):
                    raise AssertionError(f"{env_id} step {i}: flags not bool")
                for key, val in info.items():
                    if isinstance(val, float) and not math.isfinite(val):
                        raise AssertionError(f"{env_id} step {i}: info[{key!r}] = {val}")
                max_abs_obs = max(max_abs_obs, float(np.abs(obs).max()))
                if term or trunc:
                    episodes += 1
                    why = ("contact" if info["surface_contact"] else "stall"
                           if info["stalled"] else "envelope" if info["envelope_exceeded"]
                           else "time limit")
                    ends[f"{env_id}: {why}"] += 1
                    opts = _random_options(rng) if episodes % 50 == 0 else None
                    env.reset(options=opts)
            env.close()
    elapsed = time.perf_counter() - t0
    return {"steps": steps, "episodes": episodes, "ends": dict(ends),
            "max_abs_obs": max_abs_obs, "seconds": elapsed, "rss_mib": rss}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-growth-mib", type=float, default=8.0,
                        help="resident-memory growth after warm-up that counts as a leak")
    args = parser.parse_args()
    s = soak(args.steps, args.seed)
    print(f"{s['steps']} steps, {s['episodes']} episodes in {s['seconds']:.1f} s "
          f"({s['steps'] / s['seconds']:.0f} steps/s), no failures")
    print(f"largest |obs| component: {s['max_abs_obs']:.3f}")
    for key, n in sorted(s["ends"].items()):
        print(f"  {key:40s} {n}")
    rss = s["rss_mib"]
    growth = rss[-1] - rss[0]
    print("resident memory (MiB) at 5 %, 10 %, ..., 100 %: "
          + " ".join(f"{r:.1f}" for r in rss))
    print(f"growth after warm-up: {growth:+.2f} MiB "
          f"({'flat' if growth < args.max_growth_mib else 'GROWING'})")
    if growth >= args.max_growth_mib:
        raise SystemExit(f"resident memory grew by {growth:.1f} MiB")


if __name__ == "__main__":
    main()
