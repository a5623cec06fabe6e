"""SB3 training throughput on WIGHeight-v0 beside Pendulum-v1, in one run.

    python benchmarks/train_fps.py [--timesteps 50000]

PPO with the same settings (hyperparams/ppo.yml's WIGHeight-v0 entry, 16 envs, one torch
thread) on: Pendulum-v1 in SB3's DummyVecEnv, WIGHeight-v0 in DummyVecEnv, and WIGHeight-v0
on the native vector env through wig_gym.sb3.WIGVecEnv. Prints env steps per second of the
whole learn() call and the ratios to Pendulum-v1.
"""

from __future__ import annotations

import argparse
import time

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

import wig_gym  # noqa: F401
from agents.training import _ZOO_KEYS, load_hyperparams
from wig_gym.sb3 import WIGVecEnv


def fps(venv, steps: int) -> float:
    hp = load_hyperparams("ppo", "WIGHeight-v0")
    kwargs = {k: v for k, v in hp.items() if k not in _ZOO_KEYS}
    model = PPO("MlpPolicy", VecNormalize(venv), seed=0, device="cpu", verbose=0, **kwargs)
    t0 = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--timesteps", type=int, default=50_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    n = 16
    rows = [
        ("Pendulum-v1, DummyVecEnv", fps(make_vec_env("Pendulum-v1", n_envs=n, seed=0),
                                          args.timesteps)),
        ("WIGHeight-v0, DummyVecEnv", fps(make_vec_env("WIGHeight-v0", n_envs=n, seed=0),
                                           args.timesteps)),
        ("WIGHeight-v0, native WIGVecEnv", fps(VecMonitor(WIGVecEnv("WIGHeight-v0", n)),
                                                args.timesteps)),
    ]
    base = rows[0][1]
    print(f"{'PPO, 16 envs':34s} {'fps':>8s} {'vs Pendulum':>12s}")
    for name, f in rows:
        print(f"{name:34s} {f:8.0f} {f / base:11.2f}x")


if __name__ == "__main__":
    main()
