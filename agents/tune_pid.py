"""Tune the PID gains reproducibly: ``python -m agents.tune_pid`` writes agents/pid_gains.json.

Nelder-Mead (scipy.optimize) over log-gains, on seeded tuning episodes whose seeds
(:data:`TUNING_SEEDS`) are disjoint from every evaluation seed (``eval.py`` uses
1,000,000 and up; the tests use 2,000,000 and up; SB3 training uses seeds below 100,000
offset by 10,000 for its evaluation env). The cost per episode is the RMS height error
in chords plus 5 for a surface contact and 2 x the unflown share of the episode for any
other early end.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.optimize import minimize

import wig_gym  # noqa: F401
from wig_gym.physics import X113

from .controllers import GAINS_FILE, PID, Autothrottle, ThrottlePID, load_gains
from .rollout import run_episode

TUNING_SEEDS = tuple(range(500_000, 500_016))

#: (controller, env id, gust level, names of the gains tuned, the rest held)
PLANS: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "autothrottle": ("WIGHeight-v0", "light", ("kp_v", "ki_v")),
    "pid": ("WIGHeight-v0", "light", ("kp_h", "ki_h", "kd_h", "kp_theta", "kq")),
    "pid_throttle": ("WIGThrustAltitude-v0", "none", ("kp_h", "ki_h", "kd_h")),
}


def episode_cost(env, ctrl, seed: int, level: str) -> float:
    tr = run_episode(env, ctrl, seed, options={"gust_level": level})
    chord = X113.chord
    rms = float(np.sqrt(np.mean((tr.h - tr.ref) ** 2))) / chord
    early = 1.0 - len(tr.t) / env.unwrapped.physics.episode_steps if tr.terminated else 0.0
    return rms + (5.0 if tr.surface_contact else 2.0 * early)


def make(name: str, gains: dict[str, dict[str, float]], env) -> Any:
    if name == "autothrottle":
        return Autothrottle(X113, 2, gains=gains["autothrottle"])
    if name == "pid":
        return PID(X113, 2, gains=gains)
    return ThrottlePID(X113, 1, gains=gains)


def tune(name: str, gains: dict[str, dict[str, float]], maxfev: int) -> dict[str, float]:
    env_id, level, keys = PLANS[name]
    env = gym.make(env_id)
    section = "autothrottle" if name == "autothrottle" else name
    x0 = np.log([gains[section][k] for k in keys])

    def cost(x: np.ndarray) -> float:
        g = json.loads(json.dumps(gains))
        g[section].update({k: float(math.exp(v)) for k, v in zip(keys, x, strict=True)})
        ctrl = make(name, g, env)
        return float(np.mean([episode_cost(env, ctrl, s, level) for s in TUNING_SEEDS]))

    c0 = cost(x0)
    res = minimize(cost, x0, method="Nelder-Mead",
                   options={"maxfev": maxfev, "xatol": 0.05, "fatol": 1e-3,
                            "initial_simplex": x0 + np.vstack([np.zeros(len(x0)),
                                                               0.7 * np.eye(len(x0))])})
    out = dict(gains[section])
    out.update({k: float(math.exp(v)) for k, v in zip(keys, res.x, strict=True)})
    print(f"{name}: cost {c0:.4f} -> {res.fun:.4f} in {res.nfev} evaluations")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--maxfev", type=int, default=80)
    parser.add_argument("--only", choices=sorted(PLANS), nargs="*")
    args = parser.parse_args(argv)
    gains = load_gains()
    t0 = time.time()
    for name in args.only or list(PLANS):
        section = "autothrottle" if name == "autothrottle" else name
        gains[section] = tune(name, gains, args.maxfev)
    GAINS_FILE.write_text(json.dumps({
        "note": "written by `python -m agents.tune_pid`; seeds agents.tune_pid.TUNING_SEEDS",
        "wall_time_s": round(time.time() - t0, 1),
        "gains": gains,
    }, indent=2) + "\n")
    print(f"wrote {GAINS_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
