"""Step rate of the WIG envs against Gymnasium's own, measured side by side in one run.

    python benchmarks/step_rate.py [--duration S] [--repeats R] [--quick] [--json PATH]

Single envs: steps/s of each WIG env through ``gymnasium.make`` (default arguments)
beside ``Pendulum-v1`` through ``gymnasium.make`` (measured before and after the WIG
envs in every round, the two averaged), three ways:

* ``benchmark_step``: ``gymnasium.utils.performance.benchmark_step`` (random actions
  sampled inside the loop, ``action_space.sample()`` timed with the step);
* pre-sampled random: a pre-drawn array of random actions; the loop only calls
  ``step`` and ``reset`` on termination (random WIG actions end episodes after a few
  dozen steps, so this is largely the reset cost);
* pre-sampled held: actions held at trim, i.e. the reset observation's ``obs[8:8+n]``
  (the applied throttle / elevator actions); when an episode ends (contact, envelope or
  time limit) it resets and holds the new trim. Pendulum holds a constant action.

Vector envs: env-steps/s of the native WIG vector env
(``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``, default
arguments, next-step autoreset) beside ``CartPoleVectorEnv`` (``make_vec("CartPole-v1",
..., vectorization_mode="vector_entry_point")``), the same three ways with
``benchmark_vector_step`` in place of ``benchmark_step``; held actions are per env,
and an env's held action is re-read from its observation after its autoreset
(CartPole holds action 0). As in ``benchmark_vector_step``, the autoreset steps (whose
action is ignored) are not counted as env steps.

Each measurement is repeated ``--repeats`` times (rounds interleave all envs, so drift
hits all alike) and the best rate is reported; the JSON file has every repeat. Ratios >
1 mean the WIG env is faster. "ep" is env steps per episode end in the pre-sampled loops
(the mean episode length when a run spans many episodes; biased up for short runs and
large N, where all envs start together; "-": no episode ended). The first line says
which RK4 step runs (compiled or pure Python; ``WIG_GYM_PURE_PYTHON=1`` forces the latter).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils.performance import benchmark_step, benchmark_vector_step

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.physics import STEP_BACKEND

ENV_IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
SIZES = (1, 64, 1024, 4096)
PENDULUM = "Pendulum-v1"
CARTPOLE = "CartPole-v1"
HOLD_START = 8  # obs[8:8+n]: the actions applied over the last step (trim at reset)
METHODS = ("helper", "random", "held")
METHOD_NAMES = {"helper": "benchmark_step", "random": "pre-sampled random",
                "held": "pre-sampled held"}
VECTOR_METHOD_NAMES = {**METHOD_NAMES, "helper": "benchmark_vector_step"}

Result = dict[str, float]


# -- single envs ---------------------------------------------------------------------------
def single_helper(env: gym.Env, duration: float, seed: int) -> Result:
    return {"rate": benchmark_step(env, target_duration=duration, seed=seed)}


def single_loop(env: gym.Env, duration: float, seed: int, regime: str,
                hold: slice | None) -> Result:
    """Steps/s with pre-drawn random actions (``regime="random"``) or held actions
    (``"held"``: ``obs[hold]`` of each reset observation, or a constant if ``hold`` is
    None); reset on termination or truncation (inside the timing, as benchmark_step)."""
    space = env.action_space
    space.seed(seed)
    obs, _ = env.reset(seed=seed)
    step, reset = env.step, env.reset
    if regime == "random":
        pool = [space.sample() for _ in range(4096)]
    else:
        held = (np.asarray(obs[hold], dtype=space.dtype).copy() if hold is not None
                else np.zeros(space.shape, dtype=space.dtype))
    k = len(pool) if regime == "random" else 0
    chunk = 32
    steps = episodes = i = 0
    clock = time.perf_counter
    start = clock()
    while True:
        if regime == "random":
            for _ in range(chunk):
                _, _, term, trunc, _ = step(pool[i])
                i += 1
                if i == k:
                    i = 0
                if term or trunc:
                    reset()
                    episodes += 1
        else:
            for _ in range(chunk):
                _, _, term, trunc, _ = step(held)
                if term or trunc:
                    obs, _ = reset()
                    episodes += 1
                    if hold is not None:
                        held = obs[hold].copy()
        steps += chunk
        elapsed = clock() - start
        if elapsed > duration:
            break
    return {"rate": steps / elapsed, "ep_len": steps / episodes if episodes else None}


def run_single(env_id: str, env: gym.Env, method: str, duration: float, seed: int) -> Result:
    if method == "helper":
        return single_helper(env, duration, seed)
    hold = slice(HOLD_START, HOLD_START + env.action_space.shape[0]) if env_id != PENDULUM \
        else None
    return single_loop(env, duration, seed, method, hold)


# -- vector envs ---------------------------------------------------------------------------
def vector_helper(venv: Any, duration: float, seed: int) -> Result:
    return {"rate": benchmark_vector_step(venv, target_duration=duration, seed=seed)}


def vector_loop(venv: Any, duration: float, seed: int, regime: str,
                hold: slice | None) -> Result:
    """Env-steps/s with pre-drawn random action batches or held actions (per env, from
    its reset observation ``obs[:, hold]``, re-read after its autoreset; a constant
    batch if ``hold`` is None). Autoreset steps are not counted (as
    ``benchmark_vector_step``)."""
    n = venv.num_envs
    space = venv.action_space
    space.seed(seed)
    obs, _ = venv.reset(seed=seed)
    venv.step(space.sample())  # warm-up, as benchmark_vector_step
    obs, _ = venv.reset(seed=seed)
    if regime == "random":
        pool = [space.sample() for _ in range(max(8, min(512, 2**19 // n)))]
    else:
        held = (np.array(obs[:, hold], dtype=space.dtype) if hold is not None
                else np.zeros(space.shape, dtype=space.dtype))
    step = venv.step
    count = np.count_nonzero
    prev = np.zeros(n, dtype=bool)
    chunk = max(1, 256 // n)
    steps = episodes = i = 0
    clock = time.perf_counter
    start = clock()
    while True:
        if regime == "random":
            k = len(pool)
            for _ in range(chunk):
                _, _, term, trunc, _ = step(pool[i])
                i += 1
                if i == k:
                    i = 0
                steps += n - count(prev)
                prev = term | trunc
                episodes += count(prev)
        else:
            for _ in range(chunk):
                obs, _, term, trunc, _ = step(held)
                r = count(prev)
                if r and hold is not None:  # these envs were autoreset in this step
                    held[prev] = obs[prev, hold]
                steps += n - r
                prev = term | trunc
                episodes += count(prev)
        elapsed = clock() - start
        if elapsed > duration:
            break
    return {"rate": steps / elapsed,
            "ep_len": steps / episodes if episodes else None}


def run_vector(env_id: str, venv: Any, method: str, duration: float, seed: int) -> Result:
    if method == "helper":
        return vector_helper(venv, duration, seed)
    hold = (slice(HOLD_START, HOLD_START + venv.single_action_space.shape[0])
            if env_id != CARTPOLE else None)
    return vector_loop(venv, duration, seed, method, hold)


# -- aggregation and printing -------------------------------------------------------------
def summary(runs: Sequence[Result]) -> dict[str, Any]:
    rates = [r["rate"] for r in runs]
    out: dict[str, Any] = {"best": max(rates), "median": statistics.median(rates),
                           "runs": rates}
    if "ep_len" in runs[0]:  # None: no episode ended within the timed runs
        eps = [r["ep_len"] for r in runs if r["ep_len"] is not None]
        out["ep_len"] = statistics.median(eps) if eps else None
        out["ep_len_runs"] = [r["ep_len"] for r in runs]
    return out


def fmt_rate(x: float) -> str:
    if x >= 1e6:
        return f"{x / 1e6:.3g}M"
    if x >= 1e3:
        return f"{x / 1e3:.3g}k"
    return f"{x:.3g}"


def fmt_ep(x: float | None) -> str:
    return "-" if x is None else f"{x:.0f}"


def machine_info() -> dict[str, Any]:
    info: dict[str, Any] = {"platform": platform.platform(), "machine": platform.machine(),
                            "python": platform.python_version(), "cpu_count": os.cpu_count(),
                            "numpy": np.__version__, "gymnasium": gym.__version__}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    root = Path(__file__).resolve().parent.parent
    try:  # read-only git queries (no index refresh)
        git = ["git", "--no-optional-locks", "-C", str(root)]
        info["revision"] = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True,
                                          text=True, check=True).stdout.strip()
        dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout
        info["modified"] = [line[3:] for line in dirty.splitlines()]
    except (OSError, subprocess.CalledProcessError):
        info["revision"] = None
    return info


def measure_rounds(jobs: Sequence[tuple[str, str, Callable[[float], Result]]],
                   duration: float, repeats: int) -> dict[tuple[str, str], list[Result]]:
    """Run every job once per round, ``repeats`` rounds (interleaved against drift),
    after one short untimed warm-up run of each."""
    for _, _, fn in jobs:
        fn(min(0.02, duration))
    out: dict[tuple[str, str], list[Result]] = {}
    for _ in range(repeats):
        for key, method, fn in jobs:
            out.setdefault((key, method), []).append(fn(duration))
    return out


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=None,
                        help="seconds per timed run (default 0.4; --quick 0.05)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timed runs per measurement, best reported (default 3; "
                             "--quick 1)")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: 0.05 s, one repeat (all envs and sizes)")
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES),
                        help="vector env sizes (default 1 64 1024 4096)")
    parser.add_argument("--env-ids", nargs="+", default=list(ENV_IDS),
                        help="WIG env ids (default all three)")
    parser.add_argument("--no-single", action="store_true", help="skip the single envs")
    parser.add_argument("--no-vector", action="store_true", help="skip the vector envs")
    parser.add_argument("--json", type=Path, default=None,
                        help="write the raw numbers (every repeat) and the run's "
                             "command, revision and machine to this file")
    args = parser.parse_args(argv)
    d = args.duration if args.duration is not None else (0.05 if args.quick else 0.4)
    reps = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if d <= 0 or reps < 1:
        parser.error("--duration must be > 0 and --repeats >= 1")
    ids = tuple(args.env_ids)
    t_start = time.perf_counter()

    print(f"step backend: {STEP_BACKEND} (WIG_GYM_PURE_PYTHON=1 forces the Python one)")
    print(f"best of {reps} x {d:g} s per measurement; ratio = WIG / anchor "
          "(> 1: WIG faster)")
    print("ep: env steps per episode end in the pre-sampled loops (~ mean episode length; "
          "'-': none ended)")
    record: dict[str, Any] = {
        "command": " ".join(
            (["WIG_GYM_PURE_PYTHON=" + os.environ["WIG_GYM_PURE_PYTHON"]]
             if os.environ.get("WIG_GYM_PURE_PYTHON") else [])
            + ["python", *(sys.argv if argv is None else ["benchmarks/step_rate.py", *argv])]),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "step_backend": STEP_BACKEND,
        "pure_python_env": os.environ.get("WIG_GYM_PURE_PYTHON"),
        "duration_s": d, "repeats": reps, "machine": machine_info(),
        "single": {}, "vector": {},
    }

    # -- single envs --------------------------------------------------------------------
    if not args.no_single:
        envs = {"before": gym.make(PENDULUM), **{i: gym.make(i) for i in ids},
                "after": gym.make(PENDULUM)}
        jobs = []
        for j, (key, env) in enumerate(envs.items()):
            env_id = PENDULUM if key in ("before", "after") else key
            for m in METHODS:
                jobs.append((key, m, (lambda t, e=env, i=env_id, m=m, k=j:
                                      run_single(i, e, m, t, seed=k))))
        raw = measure_rounds(jobs, d, reps)
        res = {k: summary(v) for k, v in raw.items()}
        for e in envs.values():
            e.close()
        anchor = {m: 0.5 * (res["before", m]["best"] + res["after", m]["best"])
                  for m in METHODS}
        print(f"\nSingle envs through gymnasium.make: steps/s, ratio to {PENDULUM} "
              "(before/after mean)")
        head = "".join(f" | {METHOD_NAMES[m]:>26s}" for m in METHODS)
        print(f"{'env':24s}{head}")
        sub = "".join(f" | {'steps/s':>8s} {'us':>6s} {'ratio':>5s} {'ep':>4s}"
                      for _ in METHODS)
        print(f"{'':24s}{sub}")

        def line(name: str, cells: dict[str, tuple[float, float | None, float | None]]) -> str:
            s = f"{name:24s}"
            for m in METHODS:
                rate, ratio, ep = cells[m]
                r = f"{ratio:5.2f}" if ratio is not None else ""
                e = "" if m == "helper" else fmt_ep(ep)
                s += f" | {fmt_rate(rate):>8s} {1e6 / rate:6.1f} {r:>5s} {e:>4s}"
            return s

        print(line(f"{PENDULUM} (mean)", {m: (anchor[m], 1.0, res["before", m].get("ep_len"))
                                          for m in METHODS}))
        for side in ("before", "after"):
            print(line(f"  {side}", {m: (res[side, m]["best"], res[side, m]["best"] / anchor[m],
                                         res[side, m].get("ep_len")) for m in METHODS}))
        for i in ids:
            print(line(i, {m: (res[i, m]["best"], res[i, m]["best"] / anchor[m],
                               res[i, m].get("ep_len")) for m in METHODS}))
        record["single"] = {
            "anchor": PENDULUM, "anchor_rate": anchor,
            "envs": {f"{PENDULUM}:{k}" if k in ("before", "after") else k:
                     {m: {**res[k, m], "ratio": res[k, m]["best"] / anchor[m]}
                      for m in METHODS} for k in envs},
        }

    # -- vector envs --------------------------------------------------------------------
    if not args.no_vector:
        print("\nVector envs (make_vec, vector_entry_point, next-step autoreset): "
              "env-steps/s, ratio to CartPoleVectorEnv")
        col = 22
        print(f"{'N':>5s} {'method':22s} {'CartPole':>10s}"
              + "".join(f" {i:>{col}s}" for i in ids))
        for n in args.sizes:
            venvs = {CARTPOLE: gym.make_vec(CARTPOLE, num_envs=n,
                                            vectorization_mode="vector_entry_point")}
            for i in ids:
                venvs[i] = gym.make_vec(i, num_envs=n, vectorization_mode="vector_entry_point")
            jobs = [(k, m, (lambda t, v=v, k=k, m=m: run_vector(k, v, m, t, seed=0)))
                    for k, v in venvs.items() for m in METHODS]
            raw = measure_rounds(jobs, d, reps)
            res = {k: summary(v) for k, v in raw.items()}
            for v in venvs.values():
                v.close()
            for m in METHODS:
                c = res[CARTPOLE, m]["best"]
                s = f"{n:5d} {VECTOR_METHOD_NAMES[m]:22s} {fmt_rate(c):>10s}"
                for i in ids:
                    w = res[i, m]["best"]
                    s += f" {fmt_rate(w) + f' {w / c:7.3f}':>{col}s}"
                print(s)
            eps = f"{fmt_ep(res[CARTPOLE, 'random']['ep_len'])}/" \
                  f"{fmt_ep(res[CARTPOLE, 'held']['ep_len'])}"
            s = f"{'':5s} {'ep (random/held)':22s} {eps:>10s}"
            for i in ids:
                ep = f"{fmt_ep(res[i, 'random']['ep_len'])}/{fmt_ep(res[i, 'held']['ep_len'])}"
                s += f" {ep:>{col}s}"
            print(s)
            record["vector"][str(n)] = {
                k: {m: {**res[k, m], "ratio": res[k, m]["best"] / res[CARTPOLE, m]["best"]}
                    for m in METHODS} for k in venvs}
        record["vector_anchor"] = "CartPoleVectorEnv"

    total = time.perf_counter() - t_start
    record["wall_s"] = total
    print(f"\ntotal {total:.0f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(record, indent=1, default=float) + "\n")
        print(f"raw numbers written to {args.json}")
    return record


if __name__ == "__main__":
    main()
