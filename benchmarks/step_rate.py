"""Step rate of the WIG envs against Gymnasium's own, measured in one run.

    python benchmarks/step_rate.py [--duration SECONDS]

Single envs: steps/s of each WIG env through ``gymnasium.make`` (default arguments,
random actions, resets included: ``gymnasium.utils.performance.benchmark_step``) beside
``Pendulum-v1`` through ``gymnasium.make`` (measured before and after, averaged).
Vector envs: env-steps/s of the native WIG vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, default arguments,
next-step autoreset) beside ``CartPoleVectorEnv`` at N = 1, 64, 1024, 4096
(``benchmark_vector_step``, which does not count the autoreset steps). Ratios > 1 mean
the WIG env is faster. The first line says which RK4 step runs (compiled or pure Python;
``WIG_GYM_PURE_PYTHON=1`` forces the latter).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from gymnasium.utils.performance import benchmark_step, benchmark_vector_step

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.physics import STEP_BACKEND

ENV_IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
SIZES = (1, 64, 1024, 4096)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0,
                        help="seconds per measurement (default 3)")
    args = parser.parse_args()
    d = args.duration

    pend = [benchmark_step(gym.make("Pendulum-v1"), target_duration=d, seed=0)]
    wig = {env_id: benchmark_step(gym.make(env_id), target_duration=d, seed=0)
           for env_id in ENV_IDS}
    pend.append(benchmark_step(gym.make("Pendulum-v1"), target_duration=d, seed=0))
    p = sum(pend) / len(pend)
    print(f"step backend: {STEP_BACKEND} (WIG_GYM_PURE_PYTHON=1 forces the Python one)")
    print(f"Single envs through gymnasium.make (benchmark_step, {d:g} s each)")
    print(f"{'env':24s} {'steps/s':>10s} {'us/step':>9s} {'vs Pendulum-v1':>15s}")
    print(f"{'Pendulum-v1':24s} {p:10.0f} {1e6 / p:9.1f} {1.0:15.2f}")
    for env_id, r in wig.items():
        print(f"{env_id:24s} {r:10.0f} {1e6 / r:9.1f} {r / p:15.2f}")

    print(f"\nVector envs (benchmark_vector_step, {d:g} s each): env-steps/s")
    print(f"{'N':>6s} {'WIGHeight vector':>17s} {'CartPoleVectorEnv':>18s} {'ratio':>7s}")
    for n in SIZES:
        venv = gym.make_vec("WIGHeight-v0", num_envs=n, vectorization_mode="vector_entry_point")
        w = benchmark_vector_step(venv, target_duration=d, seed=0)
        cart = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
        c = benchmark_vector_step(cart, target_duration=d, seed=0)
        print(f"{n:6d} {w:17.0f} {c:18.0f} {w / c:7.3f}")
        venv.close()
        cart.close()


if __name__ == "__main__":
    main()
