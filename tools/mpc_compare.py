"""MPC against LQR on the report seeds at one hard condition: raw episodes and meta.

    python tools/mpc_compare.py [--env WIGFlare-v0] [--level severe] [--n 300]
                                [--out results/mpc]

Both controllers fly the same ``n`` episodes, ``reset(seed=seeds_for_level(level, n)[0]
+ i)`` (the report seeds of ``agents.evaluation``), batched on the vector env
(:func:`agents.batch_rollout.run_batch`), built by ``make_controller`` from the env at
the condition (so both are designed for it). Writes ``episodes.csv.gz`` (one row per
controller and episode, floats as ``repr``: exact; gzip with a zero mtime) and
``meta.json`` (command, seeds, ``wig_gym.__version__``, git revision, wall times, env
kwargs, the MPC's parameters, fallback counts, a summary with Wilson intervals).

**The condition** (WIGFlare-v0 at ``gust_level="severe"``, its default rung) was chosen
from tuning-seed runs (64 episodes, seeds 500,000+; see :data:`CONDITION_CHOICE`), never
from report seeds.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(ROOT))

import wig_gym  # noqa: E402
from agents.batch_rollout import run_batch  # noqa: E402
from agents.controllers import make_controller  # noqa: E402
from agents.evaluation import seeds_for_level  # noqa: E402
from agents.metrics import wilson_interval  # noqa: E402

OUT_DIR = ROOT / "results" / "mpc"
EPISODES_FILE = "episodes.csv.gz"
META_FILE = "meta.json"
COLUMNS = ("controller", "seed", "return", "surface_contact", "terminated", "success",
           "end_cause", "steps", "min_clearance_m", "target_c", "rms_height_error_m",
           "solves", "infeasible", "nonconverged")
#: Tuning-seed runs (64 episodes from seed 500,000, agents/mpc.py's first working
#: parameters) that chose the condition: WIGFlare-v0 severe separates, WIGHeight-v0
#: strong_gale does not (its contacts come as early as the first seconds and with
#: attitude ends; the MPC did no better there).
CONDITION_CHOICE: dict[str, Any] = {
    "WIGFlare-v0 severe": {"lqr_contact_rate": 0.156, "mpc_contact_rate": 0.0,
                           "mpc": {"z": 3.5, "clearance_from": 6}},
    "WIGHeight-v0 strong_gale": {"lqr_contact_rate": 0.297, "mpc_contact_rate": 0.344,
                                 "mpc": {"z": 3.5, "clearance_from": 1}},
    "seeds": {"first": 500_000, "count": 64},
}


class CountingPolicy:
    """Wraps an MPC for :func:`run_batch`: records each row's solve and fallback counts
    at the end of its first episode (the only one that counts)."""

    def __init__(self, ctl: Any) -> None:
        self.ctl = ctl
        self.first: dict[int, tuple[int, int, int]] = {}

    def _snap(self, rows: np.ndarray) -> None:
        c = self.ctl
        for r in rows:
            if int(r) not in self.first and len(c.solves) > r:
                self.first[int(r)] = (int(c.solves[r]), int(c.infeasible_count[r]),
                                      int(c.nonconverged_count[r]))

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if state is not None and episode_start is not None:
            self._snap(np.nonzero(np.asarray(episode_start))[0])
        return self.ctl.predict(obs, state, episode_start, deterministic)

    def counts(self, n: int) -> list[tuple[int, int, int]]:
        self._snap(np.arange(n))  # rows whose episode ended at the last step
        return [self.first[i] for i in range(n)]


def git_revision() -> str:
    """``git rev-parse --short HEAD`` of the checkout ("unknown" without git)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def episode_rows(name: str, out: Any, seed0: int,
                 counts: list[tuple[int, int, int]] | None) -> list[dict[str, Any]]:
    rows = []
    for i, r in enumerate(out.rows(seed0)):
        s, inf, nc = counts[i] if counts else (0, 0, 0)
        rows.append({"controller": name, "seed": r["seed"], "return": r["returns"],
                     "surface_contact": r["surface_contact"], "terminated": r["terminated"],
                     "success": r["success"], "end_cause": r["end_cause"],
                     "steps": r["steps"], "min_clearance_m": r["min_clearance_m"],
                     "target_c": r["target_c"],
                     "rms_height_error_m": r["rms_height_error_m"],
                     "solves": s, "infeasible": inf, "nonconverged": nc})
    return rows


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write(rows: list[dict[str, Any]], meta: dict[str, Any], out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows([[_cell(r[c]) for c in COLUMNS] for r in rows])
    with open(out_dir / EPISODES_FILE, "wb") as f, \
            gzip.GzipFile(filename="", mode="wb", fileobj=f, mtime=0) as gz:
        gz.write(buf.getvalue().encode())
    (out_dir / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")


def read(out_dir: Path = OUT_DIR) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The rows (typed) and the meta of a comparison folder."""
    with gzip.open(Path(out_dir) / EPISODES_FILE, "rt", newline="") as f:
        raw = list(csv.DictReader(f))
    ints = {"seed", "surface_contact", "terminated", "success", "end_cause", "steps",
            "solves", "infeasible", "nonconverged"}
    rows = [{k: (v if k == "controller" else int(v) if k in ints else float(v))
             for k, v in r.items()} for r in raw]
    return rows, json.loads((Path(out_dir) / META_FILE).read_text())


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out = {}
    for name in sorted({r["controller"] for r in rows}):
        rs = [r for r in rows if r["controller"] == name]
        k, n = sum(r["surface_contact"] for r in rs), len(rs)
        lo, hi = wilson_interval(k, n)
        ret = np.array([r["return"] for r in rs])
        out[name] = {"episodes": n, "contacts": k, "contact_rate": k / n,
                     "contact_wilson95": [lo, hi], "mean_return": float(ret.mean()),
                     "return_sem": float(ret.std(ddof=1) / np.sqrt(n)),
                     "early_ends": sum(r["terminated"] for r in rs),
                     "solves": sum(r["solves"] for r in rs),
                     "infeasible": sum(r["infeasible"] for r in rs),
                     "nonconverged": sum(r["nonconverged"] for r in rs)}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="WIGFlare-v0")
    ap.add_argument("--level", default="severe")
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--out", type=Path, default=OUT_DIR)
    args = ap.parse_args(argv)
    seed0 = seeds_for_level(args.level, args.n)[0]
    kw = {"gust_level": args.level}
    probe = gym.make(args.env, **kw)
    rows, wall = [], {}
    t = time.perf_counter()
    lqr = make_controller("lqr", probe)
    rows += episode_rows("lqr", run_batch(args.env, lqr, seed0, args.n, **kw), seed0, None)
    wall["lqr"] = round(time.perf_counter() - t, 1)
    t = time.perf_counter()
    mpc = make_controller("mpc", probe)
    pol = CountingPolicy(mpc)
    out = run_batch(args.env, pol, seed0, args.n, **kw)
    rows += episode_rows("mpc", out, seed0, pol.counts(args.n))
    wall["mpc"] = round(time.perf_counter() - t, 1)
    meta = {
        "command": "python " + " ".join(shlex.quote(a) for a in
                                        [str(Path(sys.argv[0]).relative_to(ROOT))
                                         if Path(sys.argv[0]).is_absolute() else
                                         sys.argv[0], *(argv or sys.argv[1:])]),
        "env_id": args.env, "env_kwargs": kw,
        "seeds": {"first": seed0, "count": args.n,
                  "rule": "agents.evaluation.seeds_for_level(level, n) (report seeds)"},
        "wig_gym_version": wig_gym.__version__, "git_revision": git_revision(),
        "wall_time_s": wall, "mpc_params": mpc.describe(), "lqr_gains": dict(lqr.g),
        "condition_choice": CONDITION_CHOICE,
        "summary": summary(rows),
    }
    write(rows, meta, args.out)
    print(json.dumps(meta["summary"], indent=2))
    probe.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
