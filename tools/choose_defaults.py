"""Choose each task's default rung on tuning seeds: ``python tools/choose_defaults.py run``.

The rule (issue "Tasks that can't be gamed"): the default condition of a task is the
mildest rung of the ladder (:data:`wig_gym.envs.conditions.RUNGS`) at which the best
parity-tuned classical baseline - best by mean return, the task's own objective -
succeeds in 20-90 % of episodes with an early-end rate whose 95 % Wilson upper bound is at
most 8 %; where no rung meets both limits, the mildest rung at which its success is at
most 90 % (the early-end limit then missed, and said so in docs/results.md). ``run``
flies every classical baseline (gains of ``agents/pid_gains.json``) on every rung and
writes the raw per-episode results to ``results/defaults/episodes.csv.gz``
and ``results/defaults/meta.json`` (command, seeds, version, revision, wall time);
``show`` prints the table and the choice from those files; ``tests/test_task_defaults.py``
checks that each task's ``default_gust_level`` is the rung the committed files choose.

Seeds: rung ``k``, episode ``i``: ``600_000 + 10_000 k + i``, in the tuning range
(500,000-999,999), disjoint from the tuning episodes of ``agents/tune.py``
(500,000+, fewer than 1,000), the ladder report's (700,000+) and the report seeds of
``eval.py`` (1,000,000+).

WIGThrustAltitude-v0 keeps the note's Fig. 3b (calm air, elevator fixed) as its default
by the issue's own item; its rows here are flown with the opt-in pitch damper
(``pitch_damper_s``, :data:`THRUST_KWARGS`), which names the rung its turbulent benchmark
rows use.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import json
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import wig_gym  # noqa: E402
from wig_gym.envs.conditions import RUNGS  # noqa: E402

OUT = ROOT / "results" / "defaults"
IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
N = 200
SEED_BASE = 600_000
SUCCESS_RANGE = (0.20, 0.90)
EARLY_END_UPPER = 0.08
#: The pitch damper WIGThrustAltitude-v0's turbulent rows fly with (s: elevator rad per
#: rad/s of pitch rate).
THRUST_KWARGS = {"pitch_damper_s": 1.0}


def seed_of(level: str) -> int:
    """The first seed of rung ``level``."""
    return SEED_BASE + 10_000 * RUNGS.index(level)


def env_kwargs(env_id: str) -> dict:
    return dict(THRUST_KWARGS) if env_id == "WIGThrustAltitude-v0" else {}


def run() -> None:
    from agents.batch_rollout import run_batch
    from agents.controllers import APPLICABLE, make_controller

    t0 = time.time()
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for env_id in IDS:
        probe = gym.make(env_id)
        for level in RUNGS:
            for name in APPLICABLE[env_id]:
                if name == "open_loop":
                    continue
                ctl = make_controller(name, probe)
                out = run_batch(env_id, ctl, seed_of(level), N, gust_level=level,
                                **env_kwargs(env_id))
                for r in out.rows(seed_of(level)):
                    rows.append({"env_id": env_id, "level": level, "controller": name,
                                 "seed": r["seed"], "return": r["returns"],
                                 "success": int(r["success"]),
                                 "terminated": int(r["terminated"]),
                                 "end_cause": r["end_cause"], "steps": r["steps"]})
                print(f"{env_id} {level} {name}: return {out.returns.mean():.1f}, success "
                      f"{out.success.mean():.3f}, early ends {out.terminated.mean():.3f}",
                      flush=True)
    with gzip.open(OUT / "episodes.csv.gz", "wt", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=ROOT).stdout.strip()
    meta = {"command": "python tools/choose_defaults.py run", "version": wig_gym.__version__,
            "revision": rev, "episodes_per_row": N,
            "seeds": "600000 + 10000 k + i (k: rung index in " + "/".join(RUNGS) + ")",
            "thrust_altitude_kwargs": THRUST_KWARGS,
            "wall_time_s": round(time.time() - t0, 1)}
    (OUT / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")


def load() -> list[dict]:
    with gzip.open(OUT / "episodes.csv.gz", "rt", newline="") as f:
        return list(csv.DictReader(f))


def wilson(k: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson interval (the report's, :func:`agents.metrics.wilson_interval`)."""
    from agents.metrics import wilson_interval

    return wilson_interval(k, n)


def summary(rows: list[dict]) -> dict[str, list[dict]]:
    """Per task, per rung: the best baseline by mean return and its rates."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["env_id"], r["level"], r["controller"]), []).append(r)
    out: dict[str, list[dict]] = {}
    for env_id in IDS:
        for level in RUNGS:
            cands = []
            for (e, lv, name), g in groups.items():
                if e == env_id and lv == level:
                    n = len(g)
                    ret = sum(float(r["return"]) for r in g) / n
                    k_s = sum(int(r["success"]) for r in g)
                    k_e = sum(int(r["terminated"]) for r in g)
                    cands.append({"level": level, "controller": name, "n": n, "return": ret,
                                  "success": k_s / n, "success_ci": wilson(k_s, n),
                                  "early": k_e / n, "early_ci": wilson(k_e, n)})
            if cands:
                out.setdefault(env_id, []).append(max(cands, key=lambda c: c["return"]))
    return out


def eligible(best: dict) -> bool:
    lo, hi = SUCCESS_RANGE
    return lo <= best["success"] <= hi and best["early_ci"][1] <= EARLY_END_UPPER


def choose(rows: list[dict]) -> dict[str, str | None]:
    """Each task's chosen rung: the mildest eligible one, else the mildest where the best
    baseline's success is at most the upper limit (None where there is none)."""
    out = {}
    for env_id, bests in summary(rows).items():
        pick = next((b["level"] for b in bests if eligible(b)), None)
        if pick is None:
            pick = next((b["level"] for b in bests if b["success"] <= SUCCESS_RANGE[1]), None)
        out[env_id] = pick
    return out


def qualified(rows: list[dict]) -> dict[str, bool]:
    """Whether each task's chosen rung meets both limits."""
    bests = summary(rows)
    return {e: any(b["level"] == lv and eligible(b) for b in bests[e])
            for e, lv in choose(rows).items()}


def show() -> str:
    rows = load()
    lines = []
    for env_id, bests in summary(rows).items():
        lines.append(env_id)
        for b in bests:
            lines.append(f"  {b['level']:10s} best {b['controller']:12s} return "
                         f"{b['return']:7.1f}  success {b['success']:.3f} "
                         f"[{b['success_ci'][0]:.3f}, {b['success_ci'][1]:.3f}]  early "
                         f"{b['early']:.3f} [{b['early_ci'][0]:.3f}, {b['early_ci'][1]:.3f}]"
                         f"{'  <- eligible' if eligible(b) else ''}")
    lines.append(f"chosen: {choose(rows)}; meets both limits: {qualified(rows)}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("run", "show"))
    args = ap.parse_args()
    if args.what == "run":
        run()
    print(show())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
