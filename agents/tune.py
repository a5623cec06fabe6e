"""Tune the classical baselines on the task's own reward: ``python -m agents.tune`` writes
``agents/pid_gains.json`` (``python -m agents.tune_pid`` is the same command).

**Protocol** (every tuned baseline of every task, :data:`PLANS`):

* *Objective*: the mean episode return of the task (the env's own reward, summed; an
  early end costs what the reward makes it cost) over :data:`N_SEEDS` seeded episodes,
  ``reset(seed=TUNING_SEED0 + i)``, batched on the vector env
  (:func:`agents.batch_rollout.run_batch`: the same episodes as single envs). Tuning seeds
  start at 500,000: disjoint from ``eval.py``'s (1,000,000 and up), the tests'
  (2,000,000 and up) and RL training's (below 100,000).
* *Conditions*: each task's default (its env's default ``gust_level`` rung and
  conditions: WIGHeight-v0 ``"moderate"``, WIGFlare-v0 ``"light"``,
  WIGThrustAltitude-v0 ``"none"``) unless ``--level`` / ``--condition KEY=VALUE`` say
  otherwise. The controller is built from that env (:func:`agents.controllers.
  make_controller`), so its design turbulence is the tuning conditions'.
* *Search*: Nelder-Mead (:func:`scipy.optimize.minimize`, with bounds) over the tuned
  gains of :data:`PLANS` (log scale, except the cruise speed ``speed_ratio``), from the
  fixed start :data:`START` with the initial simplex of :data:`STEPS`, at most the
  controller's budget of :data:`BUDGET` evaluations (the LQR's is smaller: every
  evaluation redesigns two 25-point schedules). Everything is seeded and deterministic,
  so a rerun reproduces the file (up to the recorded wall times).
* *Not tuned* (stated rules): the PID's ``theta_cmd_limit`` (0.2 rad: the stall margin at
  trim at h/c = 1, rounded down) and ``int_limit`` (3 chord s); ``open_loop`` has no gains.

The file records, per task and controller, the gains and the tuning: budget and
evaluations used, env steps, wall time, seeds, level and conditions, the design
turbulence the controller was told, ``wig_gym.__version__``, the start and the reached
objective. ``--quick`` is a toy budget (:data:`QUICK`) for tests; it refuses to write
the committed file.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import scipy
from scipy.optimize import minimize

import wig_gym
from wig_gym.envs.conditions import CONDITION_KEYS, LADDER

from .batch_rollout import run_batch
from .controllers import (
    APPLICABLE,
    GAIN_DEFAULTS,
    GAINS_FILE,
    GAINS_SCHEMA,
    complete_gains,
    load_gains,
    make_controller,
)

#: First tuning seed; episode ``i`` of an evaluation is ``reset(seed=TUNING_SEED0 + i)``.
TUNING_SEED0 = 500_000
#: Episodes per evaluation (the same seeds for every evaluation: common random numbers).
N_SEEDS = 64
#: The budget rule: objective evaluations allowed per tuned knob (the LQR gets fewer:
#: each of its evaluations redesigns the schedules, and its knobs are fewer and smoother).
EVALS_PER_KNOB: dict[str, int] = {"autothrottle": 25, "pid": 25, "pid_throttle": 25,
                                  "lqr": 15}
#: ``--quick``: evaluations per controller and episodes per evaluation (a toy budget).
QUICK: dict[str, int] = {"evaluations": 3, "seeds": 4}


@dataclass(frozen=True)
class Knob:
    """One tuned gain: searched as ``log(value)`` (``log``) or the value itself, within
    ``bounds`` (in the value's units), initial simplex step ``step`` (in the search
    coordinate)."""

    key: str
    log: bool = True
    step: float = 0.7  # log: a factor of 2
    bounds: tuple[float, float] | None = None  # None: start / 100 .. start * 100

    def to_x(self, value: float) -> float:
        """The search coordinate of ``value``."""
        return math.log(value) if self.log else float(value)

    def from_x(self, x: float) -> float:
        """The value of the search coordinate ``x``."""
        return float(math.exp(x)) if self.log else float(x)

    def x_bounds(self, start: float) -> tuple[float, float]:
        """The bounds in the search coordinate."""
        lo, hi = self.bounds or (start / 100.0, start * 100.0)
        return self.to_x(lo), self.to_x(hi)


_SPEED = Knob("speed_ratio", log=False, step=0.05, bounds=(0.9, 1.4))
_SHAPING = (Knob("tau_s", bounds=(0.3, 30.0)), Knob("max_rate_c", bounds=(0.02, 1.5)))

#: Per controller: the tasks it is tuned for (:data:`agents.controllers.APPLICABLE`) and
#: the knobs (everything else in its gains is held at :data:`START`).
PLANS: dict[str, tuple[Knob, ...]] = {
    "autothrottle": (Knob("kp_v"), Knob("ki_v")),
    "pid": (*(Knob(k) for k in ("kp_h", "ki_h", "kd_h", "kp_theta", "kq", "kff_v", "kff_w",
                                "kp_v", "ki_v")), _SPEED, *_SHAPING),
    "pid_throttle": (Knob("kp_h"), Knob("ki_h"), Knob("kd_h"), *_SHAPING),
    "lqr": (*(Knob(k, bounds=(1e-2, 1e2)) for k in ("q_v", "q_attitude", "q_h", "q_int",
                                                    "r_throttle")), _SPEED, *_SHAPING),
}

#: Budget (the most objective evaluations) per controller, the same on every task:
#: :data:`EVALS_PER_KNOB` times the number of knobs (autothrottle 50, pid 300,
#: pid_throttle 125, lqr 120).
BUDGET: dict[str, int] = {name: EVALS_PER_KNOB[name] * len(knobs)
                          for name, knobs in PLANS.items()}

#: Where every run starts (so a rerun reproduces the file): the gains of the previous
#: round (tuned on an RMS-height cost, wig-gym 0.2) rounded to two figures, its cruise
#: speed (1.25 v_ref, the earlier penetration-speed rule's) and shaping (3 s, 0.15 c/s);
#: the LQR at Bryson's rule (every multiplier 1). The same start for every task.
START: dict[str, dict[str, float]] = {
    "autothrottle": {"kp_v": 8.4, "ki_v": 0.00017},
    "pid": {"kp_h": 0.25, "ki_h": 0.0058, "kd_h": 0.096, "kp_theta": 18.0, "kq": 2.9,
            "theta_cmd_limit": 0.2, "int_limit": 3.0, "kff_v": 0.22, "kff_w": 0.45,
            "kp_v": 52.0, "ki_v": 0.00013, "speed_ratio": 1.25, "tau_s": 3.0,
            "max_rate_c": 0.15},
    "pid_throttle": {"kp_h": 11.0, "ki_h": 0.013, "kd_h": 9.4, "tau_s": 3.0,
                     "max_rate_c": 0.15},
    "lqr": {"q_v": 1.0, "q_attitude": 1.0, "q_h": 1.0, "q_int": 1.0, "r_throttle": 1.0,
            "speed_ratio": 1.25, "tau_s": 3.0, "max_rate_c": 0.15},
}

#: What an evaluation that cannot be flown (a design that fails) scores (a return far
#: below any flown episode's).
FAILED_RETURN = -1e6


class _BudgetSpent(Exception):
    """The evaluation budget is used up."""


def plans(only: Sequence[str] | None = None, tasks: Sequence[str] | None = None
          ) -> list[tuple[str, str]]:
    """``(task, controller)`` pairs to tune, in a fixed order."""
    out = []
    for task, names in APPLICABLE.items():
        if tasks and task not in tasks:
            continue
        out += [(task, n) for n in names if n in PLANS and (not only or n in only)]
    return out


def env_kwargs(level: str | None, conditions: Mapping[str, Any]) -> dict[str, Any]:
    """The env keywords of the tuning conditions (``{}``: the env's defaults)."""
    kw = dict(conditions)
    if level is not None:
        kw["gust_level"] = level
    return kw


def _resolved(env: Any) -> dict[str, Any]:
    """The tuning env's default conditions, for the record."""
    eng = env.unwrapped.engine
    c = eng.conditions
    return {"gust_level": eng.level, "turbulence_model": c.turbulence_model,
            "wind_speed_10m_mps": c.u10_mps,
            "significant_wave_height_m": 0.0 if c.sea is None else c.sea.hs_m,
            "swell_height_m": 0.0 if c.sea is None else c.sea.swell_height_m}


def evaluate(task: str, name: str, gains: Mapping[str, float], seeds: int,
             kw: Mapping[str, Any], probe: Any) -> tuple[float, int]:
    """``(mean return, env steps)`` of controller ``name`` with ``gains`` on ``seeds``
    tuning episodes of ``task`` in the conditions ``kw``."""
    try:
        ctrl = make_controller(name, probe, gains=dict(gains))
    except (ValueError, np.linalg.LinAlgError):
        return FAILED_RETURN, 0
    out = run_batch(task, ctrl, TUNING_SEED0, seeds, None, **kw)
    return float(np.mean(out.returns)), int(out.steps.sum())


def tune(task: str, name: str, *, budget: int, seeds: int, level: str | None = None,
         conditions: Mapping[str, Any] | None = None,
         start: Mapping[str, float] | None = None, log: Any = sys.stdout
         ) -> dict[str, Any]:
    """Nelder-Mead on controller ``name``'s knobs for ``task``; the file entry
    ``{"gains": ..., "tuning": ...}``. Prints one line per evaluation to ``log``."""
    kw = env_kwargs(level, conditions or {})
    probe = gym.make(task, **kw)
    base = complete_gains(name, dict(start or START[name]))
    knobs = PLANS[name]
    x0 = np.array([k.to_x(base[k.key]) for k in knobs])
    bounds = [k.x_bounds(START[name][k.key]) for k in knobs]
    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])
    simplex = np.vstack([x0, x0 + np.diag([k.step for k in knobs])])
    simplex = np.clip(simplex, [b[0] for b in bounds], [b[1] for b in bounds])
    record: dict[str, Any] = {"n": 0, "steps": 0, "best": -math.inf, "x": x0, "start": None,
                              "failed": 0}
    t0 = time.perf_counter()

    def gains_at(x: np.ndarray) -> dict[str, float]:
        # A coordinate at the start keeps the start's value exactly (exp(log(v)) may not).
        g = dict(base)
        g.update({k.key: base[k.key] if v == s else k.from_x(float(v))
                  for k, v, s in zip(knobs, x, x0, strict=True)})
        return g

    def objective(x: np.ndarray) -> float:
        if record["n"] >= budget:  # a hard cap (scipy's maxfev may overrun by a shrink)
            raise _BudgetSpent
        t = time.perf_counter()
        ret, steps = evaluate(task, name, gains_at(x), seeds, kw, probe)
        record["n"] += 1
        record["steps"] += steps
        record["failed"] += ret == FAILED_RETURN
        if record["start"] is None:
            record["start"] = ret
        if ret > record["best"]:
            record["best"], record["x"] = ret, np.array(x, dtype=float)
        print(f"{task} {name}: eval {record['n']:4d}/{budget}  return {ret:10.4f}  "
              f"best {record['best']:10.4f}  ({time.perf_counter() - t:5.2f} s)",
              file=log, flush=True)
        return -ret

    try:
        minimize(objective, x0, method="Nelder-Mead", bounds=bounds,
                 options={"maxfev": budget, "initial_simplex": simplex, "xatol": 1e-3,
                          "fatol": 1e-3})
    except _BudgetSpent:
        pass
    wall = time.perf_counter() - t0
    best = gains_at(record["x"])
    tuned = [k.key for k in knobs]
    probe_desc = _resolved(probe)
    design = make_controller(name, probe, gains=best)
    probe.close()
    return {
        "gains": best,
        "tuning": {
            "objective": "mean episode return",
            "objective_value": record["best"],
            "start_value": record["start"],
            "budget_evaluations": budget,
            "evaluations": record["n"],
            "failed_evaluations": record["failed"],
            "env_steps": record["steps"],
            "wall_time_s": round(wall, 1),
            "seeds": {"first": TUNING_SEED0, "count": seeds},
            "level": probe_desc["gust_level"],
            "conditions": {k: v for k, v in kw.items() if k != "gust_level"},
            "resolved_conditions": probe_desc,
            "design_turbulence": (design.design.describe()
                                  if hasattr(design, "design") else None),
            "tuned": tuned,
            "start": {k: base[k] for k in tuned},
            "method": "scipy.optimize.minimize Nelder-Mead (bounded; log scale but "
                      "speed_ratio)",
            "wig_gym_version": wig_gym.__version__,
            "scipy_version": scipy.__version__,
        },
    }


def _existing(path: Path) -> dict[str, dict[str, Any]]:
    """Entries to keep for what is not retuned: ``path``'s if it is a schema-2 file, else
    the committed file's gains (a schema-1 file: without a tuning record)."""
    for p in (path, GAINS_FILE):
        if not p.exists():
            continue
        data = json.loads(p.read_text())
        if "controllers" in data:
            return data["controllers"]
        return {task: {n: {"gains": complete_gains(n, g),
                           "tuning": {"source": f"schema-1 file {p.name}, before the "
                                                "return-based tuning"}}
                       for n, g in entries.items()}
                for task, entries in load_gains(p).items()}
    return {}


def _condition(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or key not in CONDITION_KEYS:
        raise argparse.ArgumentTypeError(f"--condition takes KEY=VALUE with KEY one of "
                                         f"{CONDITION_KEYS}, got {text!r}")
    try:
        return key, float(value)
    except ValueError:
        return key, value


def main(argv: list[str] | None = None) -> int:
    """``python -m agents.tune [--quick] [--only NAME ...] [--tasks ID ...] [--level RUNG]
    [--condition KEY=VALUE ...] [--maxfev N] [--seeds N] [--out PATH] [--warm-start]``."""
    parser = argparse.ArgumentParser(prog="python -m agents.tune",
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", nargs="+", choices=sorted(PLANS), metavar="NAME",
                        help=f"controllers to tune (default all: {sorted(PLANS)})")
    parser.add_argument("--tasks", nargs="+", choices=list(APPLICABLE), metavar="ENV_ID",
                        help="tasks to tune for (default all)")
    parser.add_argument("--level", choices=list(LADDER),
                        help="gust_level rung to tune at (default: each task's own)")
    parser.add_argument("--condition", type=_condition, action="append", default=[],
                        metavar="KEY=VALUE", help="an env condition keyword (repeatable)")
    parser.add_argument("--maxfev", type=int, help="budget for every controller "
                        f"(default {BUDGET})")
    parser.add_argument("--seeds", type=int, help=f"episodes per evaluation "
                        f"(default {N_SEEDS})")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"file to write (default {GAINS_FILE})")
    parser.add_argument("--quick", action="store_true",
                        help=f"toy budget {QUICK} for tests; needs --out (never the "
                             "committed file)")
    parser.add_argument("--warm-start", action="store_true",
                        help="start from the gains in the output file instead of START "
                             "(exploring only: not reproducible from the code alone)")
    args = parser.parse_args(argv)
    out = args.out or GAINS_FILE
    if args.quick and out.resolve() == GAINS_FILE.resolve():
        parser.error("--quick never writes the committed gains file: pass --out PATH")
    seeds = args.seeds or (QUICK["seeds"] if args.quick else N_SEEDS)
    conditions = dict(args.condition)
    entries = _existing(out)
    todo = plans(args.only, args.tasks)
    t0 = time.perf_counter()
    for task, name in todo:
        budget = args.maxfev or (QUICK["evaluations"] if args.quick else BUDGET[name])
        start = None
        if args.warm_start:
            start = entries.get(task, {}).get(name, {}).get("gains")
        entry = tune(task, name, budget=budget, seeds=seeds, level=args.level,
                     conditions=conditions, start=start)
        entry["tuning"]["quick"] = bool(args.quick)
        entry["tuning"]["warm_start"] = bool(args.warm_start and start is not None)
        entries.setdefault(task, {})[name] = entry
        t = entry["tuning"]
        print(f"{task} {name}: return {t['start_value']:.4f} -> {t['objective_value']:.4f} "
              f"in {t['evaluations']} evaluations, {t['env_steps']} steps, "
              f"{t['wall_time_s']} s", flush=True)
    ordered = {task: {n: entries[task][n] for n in names if n in entries.get(task, {})}
               for task, names in APPLICABLE.items() if task in entries}
    out.write_text(json.dumps({
        "schema": GAINS_SCHEMA,
        "note": "written by `python -m agents.tune` (agents/tune.py: protocol, START, "
                "BUDGET); per task and controller: the gains and their tuning record",
        "defaults": {"for_missing_keys": GAIN_DEFAULTS},
        "controllers": ordered,
    }, indent=2) + "\n")
    print(f"wrote {out} ({len(todo)} tuned, {time.perf_counter() - t0:.1f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
