"""RK4 step cost: one state (pure floats), per state at batch 4096, against solve_ivp.

    python benchmarks/rk4.py

Prints microseconds per step and the ratios, all measured in this one run.
"""

from __future__ import annotations

import timeit

import numpy as np
from scipy.integrate import solve_ivp

from wig_gym.physics import DEFAULT_DT_SECONDS, X113, get_model, trim


def _best(fn, number: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    model = get_model(X113)
    t = trim(0.5)
    dt = DEFAULT_DT_SECONDS / X113.t_n
    y = t.state
    u = t.control
    scalar = _best(lambda: model.step_scalar(y, u, dt), 20000)

    n = 4096
    rng = np.random.default_rng(0)
    ys = np.tile(y, (n, 1))
    ys[:, 4] *= rng.uniform(0.5, 2.0, n)
    us = np.tile(u, (n, 1))
    batch = _best(lambda: model.step_batch(ys, us, dt), 50) / n

    one = np.tile(y, (1, 1))
    batch1 = _best(lambda: model.step_batch(one, us[:1], dt), 2000)

    ua = np.array([u])

    def ivp_step():
        solve_ivp(lambda _, x: model.rhs_batch(x[None], ua)[0], (0.0, dt), np.asarray(y),
                  method="RK45", rtol=1e-8, atol=1e-10)

    ivp = _best(ivp_step, 50)
    print(f"{'method':40s} {'us/step/state':>14s} {'ratio to solve_ivp':>20s}")
    for name, sec in [("solve_ivp RK45 (rtol 1e-8), one state", ivp),
                      ("RK4 numpy, batch of 1", batch1),
                      ("RK4 pure floats, one state", scalar),
                      (f"RK4 numpy, batch of {n}, per state", batch)]:
        print(f"{name:40s} {sec * 1e6:14.3f} {ivp / sec:19.1f}x")


if __name__ == "__main__":
    main()
