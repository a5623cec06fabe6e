"""RK4 step cost of every implementation, against solve_ivp, in one run.

    python benchmarks/rk4.py

One state: the compiled step (if built), the fused pure-Python step, the NumPy batch of
one; per state at N = 4096: the compiled rows step and the NumPy batch. All give the
same bits (tests/test_dynamics.py). Prints microseconds per step and ratios.
"""

from __future__ import annotations

import timeit

import numpy as np
from scipy.integrate import solve_ivp

from wig_gym.physics import DEFAULT_DT_SECONDS, STEP_BACKEND, X113, get_model, trim


def _best(fn, number: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main() -> None:
    model = get_model(X113)
    t = trim(0.5)
    dt = DEFAULT_DT_SECONDS / X113.t_n
    y = t.state
    u = t.control
    g = (0.0, 0.0, 0.0)
    fused = _best(lambda: model.step_scalar_python(y, u, dt, g), 20000)
    compiled = (_best(lambda: model.scalar_step(y, u, dt, g), 200000)
                if STEP_BACKEND == "c" else None)

    n = 4096
    rng = np.random.default_rng(0)
    ys = np.tile(y, (n, 1))
    ys[:, 4] *= rng.uniform(0.5, 2.0, n)
    us = np.tile(u, (n, 1))
    rows = np.ascontiguousarray(ys.T)
    thr, de = np.ascontiguousarray(us.T)
    zero = np.zeros(n)
    batch = _best(lambda: model.step_rows_numpy(rows, thr, de, zero, zero, zero, dt), 50) / n
    c_batch = (_best(lambda: model.step_rows(rows, thr, de, zero, zero, zero, dt), 200) / n
               if STEP_BACKEND == "c" else None)

    one = np.tile(y, (1, 1))
    batch1 = _best(lambda: model.step_rows_numpy(np.ascontiguousarray(one.T), thr[:1], de[:1],
                                                 zero[:1], zero[:1], zero[:1], dt), 2000)

    ua = np.array([u])

    def ivp_step():
        solve_ivp(lambda _, x: model.rhs_batch(x[None], ua)[0], (0.0, dt), np.asarray(y),
                  method="RK45", rtol=1e-8, atol=1e-10)

    ivp = _best(ivp_step, 50)
    print(f"step backend in use: {STEP_BACKEND}")
    print(f"{'method':40s} {'us/step/state':>14s} {'ratio to solve_ivp':>20s}")
    rows_out = [("solve_ivp RK45 (rtol 1e-8), one state", ivp),
                ("RK4 numpy, batch of 1", batch1),
                ("RK4 pure Python (fused), one state", fused),
                ("RK4 compiled, one state", compiled),
                (f"RK4 numpy, batch of {n}, per state", batch),
                (f"RK4 compiled, batch of {n}, per state", c_batch)]
    for name, sec in rows_out:
        if sec is None:
            print(f"{name:40s} {'(not built)':>14s}")
        else:
            print(f"{name:40s} {sec * 1e6:14.3f} {ivp / sec:19.1f}x")


if __name__ == "__main__":
    main()
