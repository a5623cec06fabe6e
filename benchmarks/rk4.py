"""RK4 step cost of every implementation in ``wig_gym.physics.dynamics.Model``, in one run.

    python benchmarks/rk4.py [--quick] [--json PATH]

One state (a tuple of floats, trimmed flight at h/c = 0.5), microseconds per step:

* ``step_scalar``: the envs' scalar step (the compiled kernel where built, else it is
  the generated Python: see the backend line);
* ``step_scalar_python``: the generated straight-line Python step (no compiler);
* ``step_scalar_reference``: the generic :func:`~wig_gym.physics.dynamics.rk4` run
  directly on Python floats;
* the raw compiled call ``_kernel.rk4_rows`` on one row (where built; the wrappers'
  argument conversion and checks left out, the output copy kept), to show their cost;
* ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-10) over the same step, for reference.

Rows of N states (``(6, N)`` array, heights spread by 0.5x-2x), microseconds per state at
N = 1, 64, 1024, 4096:

* ``step_rows``: the compiled rows kernel (NumPy where not built);
* ``step_rows_numpy``: the NumPy rows step;
* ``step_batch``: the ``(N, 6)`` API (``step_rows`` plus the transposes and checks);
* raw ``_kernel.rk4_rows`` (where built), as above.

All give the same bits (tests/test_dynamics.py). Times are the best of several repeats.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from wig_gym.physics import DEFAULT_DT_SECONDS, STEP_BACKEND, X113, dynamics, get_model, trim

SIZES = (1, 64, 1024, 4096)


def best(fn: Callable[[], Any], target: float, repeat: int) -> float:
    """Seconds per call: best of ``repeat`` runs of about ``target`` seconds each."""
    fn()  # warm-up
    timer = timeit.Timer(fn)
    number = 1
    while True:  # calibrate: smallest power of 2 calls taking >= target / 4
        t = timer.timeit(number)
        if t >= target / 4 or number >= 1 << 24:
            break
        number *= 2
    number = max(1, int(number * target / max(t, 1e-9)))
    return min(timer.repeat(repeat=repeat, number=number)) / number


def time_rows(model: Any, y: Any, u: Any, dt: float, n: int, rng: np.random.Generator,
              target: float, repeat: int,
              raw: Callable[[np.ndarray, list[np.ndarray]], Callable[[], Any]] | None,
              ) -> dict[str, float]:
    """Seconds per state of each rows method at N = ``n`` (heights spread 0.5x-2x)."""
    ys = np.tile(np.asarray(y), (n, 1))
    ys[:, 4] *= rng.uniform(0.5, 2.0, n)
    rows = np.ascontiguousarray(ys.T)
    thr = np.full(n, u[0])
    de = np.full(n, u[1])
    zero = np.zeros(n)
    us = np.tile(np.asarray(u), (n, 1))
    gs = np.zeros((n, 3))
    out = {
        "step_rows": best(lambda: model.step_rows(rows, thr, de, zero, zero, zero, dt),
                          target, repeat) / n,
        "step_rows_numpy": best(lambda: model.step_rows_numpy(rows, thr, de, zero, zero,
                                                              zero, dt), target, repeat) / n,
        "step_batch": best(lambda: model.step_batch(ys, us, dt, gs), target, repeat) / n,
    }
    if raw is not None:
        out["kernel_raw"] = best(raw(rows, [thr, de, zero, zero, zero]), target, repeat) / n
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run (short timings)")
    parser.add_argument("--json", type=Path, default=None, help="write the numbers here")
    args = parser.parse_args(argv)
    target, repeat = (0.02, 1) if args.quick else (0.2, 5)

    model = get_model(X113)
    t = trim(0.5)
    dt = DEFAULT_DT_SECONDS / X113.t_n
    y = t.state
    u = t.control
    g = (0.0, 0.0, 0.0)
    compiled = dynamics._kernel is not None and STEP_BACKEND == "c"

    scalar = {
        "step_scalar": best(lambda: model.step_scalar(y, u, dt, g), target, repeat),
        "step_scalar_python": best(lambda: model.step_scalar_python(y, u, dt, g), target,
                                   repeat),
        "step_scalar_reference": best(lambda: model.step_scalar_reference(y, u, dt, g),
                                      target, repeat),
    }
    kernel = dynamics._kernel

    def raw(rows: np.ndarray, cols: list[np.ndarray]) -> Callable[[], Any]:
        kv, flat = model._kvec, model.tables.flat
        return lambda: kernel.rk4_rows(kv, flat, rows.copy(), *cols, dt, 1)

    if kernel is not None:
        one = [np.array([u[0]]), np.array([u[1]]), np.zeros(1), np.zeros(1), np.zeros(1)]
        scalar["kernel_raw"] = best(raw(np.array(y).reshape(6, 1), one), target, repeat)
    ua = np.array([u])

    def ivp_step() -> None:
        solve_ivp(lambda _, x: model.rhs_batch(x[None], ua)[0], (0.0, dt), np.asarray(y),
                  method="RK45", rtol=1e-8, atol=1e-10)

    ivp = best(ivp_step, target, repeat)

    rng = np.random.default_rng(0)
    rows_res = {n: time_rows(model, y, u, dt, n, rng, target, repeat, raw if kernel else None)
                for n in SIZES}

    kern = "compiled" if compiled else "generated Python / NumPy"
    print(f"step backend: {STEP_BACKEND} (step_scalar / step_rows run: {kern}; "
          "WIG_GYM_PURE_PYTHON=1 forces Python)")
    print("\nOne state: us per step")
    print(f"{'method':48s} {'us/step':>9s} {'vs solve_ivp':>13s} {'vs step_scalar':>15s}")
    names = {"step_scalar": f"step_scalar ({'compiled' if compiled else 'Python'})",
             "step_scalar_python": "step_scalar_python (generated straight-line)",
             "step_scalar_reference": "step_scalar_reference (generic rk4 on floats)",
             "kernel_raw": "_kernel.rk4_rows raw, one row (no wrapper)"}
    base = scalar["step_scalar"]
    print(f"{'solve_ivp RK45 (rtol 1e-8, atol 1e-10)':48s} {ivp * 1e6:9.2f} {1.0:12.1f}x "
          f"{base / ivp:14.3f}x")
    for k, sec in scalar.items():
        print(f"{names[k]:48s} {sec * 1e6:9.2f} {ivp / sec:12.1f}x {base / sec:14.3f}x")

    print("\nRows of N states: us per state (ratio: step_rows_numpy / step_rows)")
    rname = f"step_rows ({'compiled' if compiled else 'NumPy'})"
    print(f"{'N':>6s} {rname:>20s} {'step_rows_numpy':>16s} {'step_batch':>11s} "
          f"{'kernel raw':>11s} {'numpy/rows':>11s} {'vs solve_ivp':>13s}")
    for n, r in rows_res.items():
        kr = f"{r['kernel_raw'] * 1e6:11.4f}" if "kernel_raw" in r else f"{'(not built)':>11s}"
        print(f"{n:6d} {r['step_rows'] * 1e6:20.4f} {r['step_rows_numpy'] * 1e6:16.4f} "
              f"{r['step_batch'] * 1e6:11.4f} {kr} "
              f"{r['step_rows_numpy'] / r['step_rows']:10.1f}x "
              f"{ivp / r['step_rows']:12.0f}x")

    record = {
        "command": " ".join(
            (["WIG_GYM_PURE_PYTHON=" + os.environ["WIG_GYM_PURE_PYTHON"]]
             if os.environ.get("WIG_GYM_PURE_PYTHON") else [])
            + ["python", *(sys.argv if argv is None else ["benchmarks/rk4.py", *argv])]),
        "step_backend": STEP_BACKEND, "compiled_kernel_built": dynamics._kernel is not None,
        "seconds_per_step": {"solve_ivp": ivp, **scalar},
        "seconds_per_state": {str(n): r for n, r in rows_res.items()},
    }
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(record, indent=1) + "\n")
        print(f"numbers written to {args.json}")
    return record


if __name__ == "__main__":
    main()
