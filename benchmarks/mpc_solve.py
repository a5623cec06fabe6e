"""Per-step cost of the MPC's ``predict`` against the LQR's, on the same observations.

    python benchmarks/mpc_solve.py [--env WIGFlare-v0] [--level severe] [--steps 300]
                                   [--batch 16] [--seed 3000000]

One run per batch size (1 and ``--batch``): the vector env is flown by the MPC; at every
step the same observation batch also goes to an LQR (its own state, fed the same
observations), and each ``predict`` call is timed (``time.perf_counter``). Prints the
median and 99th percentile per call and per env row, and the MPC / LQR ratio. Nothing is
asserted (timings depend on the machine); seeds 3,000,000+ are neither tuning nor report
seeds.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import wig_gym  # noqa: F401
from agents.controllers import make_controller


def measure(env_id: str, level: str, n: int, steps: int, seed: int) -> dict[str, np.ndarray]:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        gust_level=level)
    probe = gym.make(env_id, gust_level=level)
    mpc, lqr = make_controller("mpc", probe), make_controller("lqr", probe)
    obs, _ = venv.reset(seed=seed)
    start = np.ones(n, dtype=bool)
    s_m = s_l = None
    times: dict[str, list[float]] = {"mpc": [], "lqr": []}
    for _ in range(steps):
        t = time.perf_counter()
        a, s_m = mpc.predict(obs, s_m, episode_start=start)
        times["mpc"].append(time.perf_counter() - t)
        t = time.perf_counter()
        _, s_l = lqr.predict(obs, s_l, episode_start=start)
        times["lqr"].append(time.perf_counter() - t)
        obs, _, te, tr, _ = venv.step(a)
        start = te | tr
    venv.close()
    return {k: np.array(v) for k, v in times.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="WIGFlare-v0")
    ap.add_argument("--level", default="severe")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--seed", type=int, default=3_000_000)
    args = ap.parse_args(argv)
    print(f"{args.env} gust_level={args.level}, {args.steps} steps per run")
    print(f"{'rows':>5} {'ctl':>4} {'median ms':>10} {'p99 ms':>8} {'median ms/row':>14} "
          f"{'ratio med':>10} {'ratio p99':>10}")
    for n in (1, args.batch):
        t = measure(args.env, args.level, n, args.steps, args.seed)
        med = {k: 1e3 * float(np.median(v)) for k, v in t.items()}
        p99 = {k: 1e3 * float(np.percentile(v, 99)) for k, v in t.items()}
        for k in ("lqr", "mpc"):
            ratio = (f"{med['mpc'] / med['lqr']:10.1f} {p99['mpc'] / p99['lqr']:10.1f}"
                     if k == "mpc" else "")
            print(f"{n:5d} {k:>4} {med[k]:10.3f} {p99[k]:8.3f} {med[k] / n:14.3f} {ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
