"""The ladder of conditions: its table, and each classical baseline's early ends per rung.

    python tools/ladder_report.py run      # offline: 300 episodes per (task, rung, baseline)
    python tools/ladder_report.py table    # docs/conditions.md from the committed raw files

``run`` writes the raw per-episode results to ``results/ladder/episodes.csv.gz`` and
``results/ladder/meta.json`` (command, seeds, package version, code revision, wall time).
``table`` rebuilds ``docs/conditions.md`` from them and from the ladder's definition
(:mod:`wig_gym.envs.conditions`); ``tests/test_ladder_report.py`` checks that the
committed page is what ``table`` makes.

Seeds: rung ``k`` (index in ``LEVELS``, the ladder's seven rungs), episode ``i``:
``700_000 + 10_000 k + i``, inside
the tuning range (500,000-999,999), disjoint from the test seeds of ``eval.py``
(1,000,000+). The figures are information about the rungs (how hard each is for the
baselines as they were tuned), not a tuning target.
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
from scipy.stats import binomtest  # noqa: E402

import wig_gym  # noqa: E402
from wig_gym.envs import conditions as cnd  # noqa: E402
from wig_gym.physics import VehicleParams, marine  # noqa: E402

OUT = ROOT / "results" / "ladder"
DOC = ROOT / "docs" / "conditions.md"
IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
#: The rungs (all seven for the ladder; MIL-F-8785C has the first four).
LEVELS = cnd.RUNGS
N = 300
SEED_BASE = 700_000
#: The rungs flown in each turbulence model: the ladder (its defaults) and, for
#: comparison, wig-gym 0.1's conditions (MIL-F-8785C turbulence, calm air, a flat sea).
MODELS = {"ladder": {}, "mil-0.1": {"turbulence_model": "mil-f-8785c", "wind_speed_mps": 0.0,
                                    "significant_wave_height_m": 0.0}}


def seeds(level: str) -> int:
    return SEED_BASE + 10_000 * LEVELS.index(level)


def run() -> None:
    from agents.batch_rollout import run_batch
    from agents.controllers import APPLICABLE, make_controller

    t0 = time.time()
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for env_id in IDS:
        probe = gym.make(env_id)
        for model, kw in MODELS.items():
            for level in LEVELS if model == "ladder" else cnd.MIL_LEVELS:
                for name in APPLICABLE[env_id]:
                    ctl = make_controller(name, probe)
                    out = run_batch(env_id, ctl, seeds(level), N, gust_level=level, **kw)
                    for i in range(N):
                        rows.append({"env_id": env_id, "model": model, "level": level,
                                     "controller": name, "seed": seeds(level) + i,
                                     "terminated": int(out.terminated[i]),
                                     "contact": int(out.surface_contact[i]),
                                     "success": int(out.success[i]),
                                     "steps": int(out.steps[i])})
                    print(f"{env_id} {model} {level} {name}: early ends "
                          f"{out.terminated.mean():.3f}", flush=True)
    with gzip.open(OUT / "episodes.csv.gz", "wt", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=ROOT).stdout.strip()
    meta = {"command": "python tools/ladder_report.py run", "version": wig_gym.__version__,
            "revision": rev, "episodes_per_row": N, "seed_base": SEED_BASE,
            "seeds": "700000 + 10000 k + i (k: rung index in " + "/".join(LEVELS) + ")",
            "wall_time_s": round(time.time() - t0, 1)}
    (OUT / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")


def wilson(k: int, n: int) -> tuple[float, float]:
    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    return ci.low, ci.high


def ladder_rows() -> list[str]:
    p = VehicleParams()
    out = ["| gust_level | Beaufort force | U10 (m/s) | Hs (m) | Hs/c | Tp (s) | u* (m/s) | "
           "sigma_u (m/s) | sigma_w (m/s) | U at 1 c (m/s) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for level in LEVELS:
        c = cnd.ladder(level)
        force = cnd.LADDER[level]
        b = marine.beaufort_wind(force)
        if c.wind is None:
            out.append(f"| {level} | 0 ({b.name}) | 0 | 0 | 0 | - | 0 | 0 | 0 | 0 |")
            continue
        us, _ = marine.friction_velocity(c.u10_mps)
        out.append(
            f"| {level} | {force} ({b.name}, {b.low_mps:g}-{b.high_mps:g} m/s) | "
            f"{c.u10_mps:.2f} | {c.sea.hs_m:.3f} | {c.sea.hs_m / p.chord:.3f} | "
            f"{c.sea.tp_s:.2f} | {us:.3f} | {marine.SIGMA_U_OVER_USTAR * us:.3f} | "
            f"{marine.SIGMA_W_OVER_USTAR * us:.3f} | {c.wind.at(p.chord):.2f} |")
    return out


def table() -> str:
    meta = json.loads((OUT / "meta.json").read_text())
    with gzip.open(OUT / "episodes.csv.gz", "rt", newline="") as f:
        rows = list(csv.DictReader(f))
    groups: dict[tuple[str, str, str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["env_id"], r["model"], r["controller"], r["level"]), []).append(r)
    lines = [
        "# Conditions: the ladder of wind, sea and turbulence",
        "",
        "Generated by `python tools/ladder_report.py table` from `results/ladder/` (made by",
        f"`{meta['command']}` at {meta['revision']}, wig-gym {meta['version']}, "
        f"{meta['wall_time_s']:.0f} s); do not edit.",
        "",
        "`gust_level` names a rung: the mean 10 m wind of a Beaufort force (WMO; the middle",
        "of its range) blowing as a headwind with the marine log law (Charnock 0.011), the",
        f"fetch-limited JONSWAP sea it raises over {cnd.FETCH_M / 1000:.0f} km (Hasselmann "
        "et al. 1973;",
        "coastal and sheltered waters, a stated assumption) and the neutral marine",
        "surface layer's turbulence of the same `u*` (sigma_u = 2.39 u*, sigma_w = 1.25 u*,",
        "Panofsky & Dutton 1984; length scales ESDU 74031, growing with height:",
        "`docs/turbulence.md`). Each part can be replaced by its own key",
        "(`wind_speed_mps`, `wind_direction_deg`, `wind_model`, `significant_wave_height_m`,",
        "`peak_period_s`, `swell_height_m`, `swell_period_s`, `turbulence_model`), as a",
        "constructor keyword or a reset option. wig-gym 0.1's conditions are",
        "`turbulence_model=\"mil-f-8785c\", wind_speed_mps=0, significant_wave_height_m=0`.",
        "",
        *ladder_rows(),
        "",
        "## Early ends of the classical baselines per rung",
        "",
        f"{meta['episodes_per_row']} episodes per row on tuning seeds",
        f"({meta['seeds']}),",
        "the baselines as shipped (`agents/pid_gains.json`, tuned on each task's reward at",
        "its default rung): the share of episodes that end early (surface contact, stall or",
        "envelope), with its 95 % Wilson interval, and the share of contacts. `ladder` is",
        "the rung as defined above; `mil-0.1` the same level in wig-gym 0.1's conditions",
        "(MIL-F-8785C has no rung above `severe`). Information about the rungs; each",
        "task's default rung is chosen by `tools/choose_defaults.py` (`docs/results.md`).",
        "",
    ]
    for env_id in IDS:
        lines += [f"### {env_id}", "",
                  "| baseline | conditions | " + " | ".join(LEVELS) + " |",
                  "|---|---|" + "---|" * len(LEVELS)]
        names = sorted({k[2] for k in groups if k[0] == env_id})
        for name in names:
            for model in MODELS:
                cells = []
                for level in LEVELS:
                    g = groups.get((env_id, model, name, level), [])
                    n = len(g)
                    if n == 0:  # MIL-F-8785C has no rung above "severe"
                        cells.append("-")
                        continue
                    k = sum(int(r["terminated"]) for r in g)
                    c = sum(int(r["contact"]) for r in g)
                    lo, hi = wilson(k, n)
                    cells.append(f"{k / n:.1%} [{lo:.1%}, {hi:.1%}], contact {c / n:.1%}")
                lines.append(f"| {name} | {model} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("what", choices=("run", "table", "check"))
    args = ap.parse_args()
    if args.what == "run":
        run()
    if args.what in ("run", "table"):
        DOC.write_text(table() + "\n")
        return 0
    return 0 if DOC.read_text() == table() + "\n" else 1


if __name__ == "__main__":
    raise SystemExit(main())

