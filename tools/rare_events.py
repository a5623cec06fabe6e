"""Rare contact probabilities: subset simulation beside brute-force Monte Carlo.

    python tools/rare_events.py run --env WIGHeight-v0 --rung near_gale --controller pid \\
        [--brute 100000] [--runs 10] [--n 1000] [--p0 0.1]
    python tools/rare_events.py report [--out docs/rare_events.md]
    python tools/rare_events.py check        # the committed table is what report makes

``run`` writes ``results/rare/<env>_<rung>_<controller>.json``: every subset-simulation
run (estimate, thresholds, conditional probabilities, acceptance rates, episodes; run
``k`` uses the generator ``SeedSequence([seed, k])``), and, with ``--brute``, the brute
force's contact count per batch of 500 seeded episodes (seeds ``3_000_000 + i``, disjoint
from tuning 500,000+, training 10,000+ and report 1,000,000+ seeds) and the seeds that
touched the surface, with the command, the package version, the revision and the wall
time. ``report`` rebuilds the table of docs/rare_events.md from those files.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RAW = ROOT / "results" / "rare"
DOC = ROOT / "docs" / "rare_events.md"
BRUTE_SEED = 3_000_000
BATCH = 500


def _revision() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _policy(env_id: str, name: str):
    import gymnasium as gym

    from agents.evaluation import build_controller, load_policy, pretrained_policies

    if name == "ppo":
        return load_policy(pretrained_policies(env_id)["ppo"])
    return build_controller(name, gym.make(env_id))


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import torch

    import wig_gym
    from agents.batch_rollout import run_batch
    from agents.rare_events import ContactProblem, repeated_subset_simulation

    torch.set_num_threads(1)
    t0 = time.time()
    pol = _policy(args.env, args.controller)
    prob = ContactProblem(args.env, args.rung, pol, batch=BATCH)
    out: dict = {
        "env_id": args.env, "gust_level": args.rung, "controller": args.controller,
        "event": "surface contact in an episode (info['surface_contact'] on its last step)",
        "command": "python tools/rare_events.py " + " ".join(sys.argv[1:]),
        "wig_gym_version": wig_gym.__version__, "revision": _revision(),
        "env_kwargs": {}, "noise_dim": prob.dim}
    if args.brute:
        counts, hits = [], []
        for a in range(0, args.brute, BATCH):
            k = min(BATCH, args.brute - a)
            res = run_batch(args.env, pol, BRUTE_SEED + a, k, {"gust_level": args.rung})
            c = res.surface_contact
            counts.append(int(c.sum()))
            hits += (BRUTE_SEED + a + np.flatnonzero(c)).tolist()
            if (a // BATCH) % 20 == 0:
                print(f"brute force {a + k}/{args.brute}: {sum(counts)} contacts "
                      f"({time.time() - t0:.0f} s)", flush=True)
        out["brute_force"] = {"seed": BRUTE_SEED, "episodes": args.brute, "batch": BATCH,
                              "contacts": sum(counts), "contacts_per_batch": counts,
                              "contact_seeds": hits,
                              "wall_time_s": round(time.time() - t0, 1)}
    t1 = time.time()
    if args.runs:
        est = repeated_subset_simulation(prob, runs=args.runs, seed=args.seed, n=args.n,
                                         p0=args.p0, max_levels=args.max_levels)
        out["subset_simulation"] = {
            "n": args.n, "p0": args.p0, "seed": args.seed, "max_levels": args.max_levels,
            "runs": [
                {"p": r.p, "thresholds_m": list(r.thresholds),
                 "conditional": list(r.conditional), "acceptance": list(r.acceptance),
                 "episodes": r.episodes, "levels": r.levels} for r in est.runs],
            "wall_time_s": round(time.time() - t1, 1)}
        print(f"subset simulation: p = {est.p:.3g} [{est.ci[0]:.3g}, {est.ci[1]:.3g}], "
              f"{est.episodes} episodes", flush=True)
    out["wall_time_s"] = round(time.time() - t0, 1)
    RAW.mkdir(parents=True, exist_ok=True)
    path = RAW / f"{args.env}_{args.rung}_{args.controller}.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")
    return 0


def summarise(d: dict) -> dict:
    """The table's numbers of one raw file (no simulation)."""
    import numpy as np
    from scipy import stats

    from agents.metrics import wilson_interval
    from agents.rare_events import SubsetRun, predicted_cost_ratio

    row: dict = {"env_id": d["env_id"], "gust_level": d["gust_level"],
                 "controller": d["controller"]}
    bf = d.get("brute_force")
    if bf:
        row["bf"] = (bf["contacts"], bf["episodes"],
                     *wilson_interval(bf["contacts"], bf["episodes"]))
    ss = d.get("subset_simulation")
    if ss:
        runs = [SubsetRun(p=r["p"], thresholds=tuple(r["thresholds_m"]),
                          conditional=tuple(r["conditional"]),
                          acceptance=tuple(r["acceptance"]), episodes=r["episodes"],
                          levels=r["levels"]) for r in ss["runs"]]
        ps = np.array([r.p for r in runs])
        k = len(ps)
        h = float(stats.t.ppf(0.975, k - 1)) * ps.std(ddof=1) / math.sqrt(k)
        episodes = sum(r.episodes for r in runs)
        row["ss"] = (float(ps.mean()), max(float(ps.mean()) - h, 0.0),
                     float(ps.mean()) + h, k, episodes)
        if not ps.any():
            # No run saw a contact at its last level: below the estimator's resolution,
            # p0^(m-1) / n at the deepest level reached.
            m = max(r.levels for r in runs)
            row["below"] = ss["p0"] ** (m - 1) / ss["n"]
        if ps.mean() > 0 and k >= 2:
            cov2 = ps.var(ddof=1) / ps.mean() ** 2 / k  # of the mean of the k runs
            p = float(ps.mean())
            row["ratio_here"] = (1 - p) / (p * cov2) / episodes
            # The prediction extrapolates the variance per subset level: runs that stopped
            # at level 0 (plain Monte Carlo, p >= p0) measured none.
            if min(r.levels for r in runs) >= 2:
                row["ratio_1e-4"] = predicted_cost_ratio(1e-4, runs, ss["n"], ss["p0"])
    return row


def counted() -> dict[tuple[str, str, str], tuple[int, int]]:
    """Contacts / episodes of each (task, rung, controller) on the 300 report seeds of
    ``eval.py`` (the committed raw file ``results/eval``)."""
    from agents.evaluation import read_raw

    rows, _ = read_raw(ROOT / "results" / "eval")
    out: dict[tuple[str, str, str], list[int]] = {}
    for r in rows:
        if r["kind"] == "rung" and r["row"] == r["gust_level"]:  # not the "+damper" rows
            c = out.setdefault((r["env_id"], r["gust_level"], r["controller"]), [0, 0])
            c[0] += int(bool(r["surface_contact"]))
            c[1] += 1
    return {k: (v[0], v[1]) for k, v in out.items()}


def report_text() -> str:
    from agents.metrics import wilson_interval

    rows = [summarise(json.loads(p.read_text())) for p in sorted(RAW.glob("*.json"))]
    seen = counted()
    lines = [
        "# Rare contact probabilities",
        "",
        "<!-- generated by `python tools/rare_events.py report` from results/rare/*.json; "
        "do not edit -->",
        "",
        "Probability of surface contact per episode, estimated by subset simulation over "
        "the episode's random inputs (`agents.rare_events`; `reset(options={\"noise\": "
        "...})`), beside brute-force Monte Carlo where it was run. Subset simulation: "
        "mean of independent runs, 95 % Student-t interval over the runs. Brute force: "
        "contacts / episodes on seeds 3,000,000+, 95 % Wilson interval. *Cost ratio*: "
        "brute-force episodes for the same coefficient of variation over the episodes "
        "the subset simulation used, measured here and predicted at p = 1e-4 "
        "(`predicted_cost_ratio`; only from runs that went past level 0, where p < p0 = "
        "0.1). Where p >= p0 a run is plain Monte Carlo with its first level's "
        "episodes.",
        "",
        "*Counted*: contacts on the 300 report seeds of `eval.py` (results/eval), 95 % "
        "Wilson interval.",
        "",
        "| task | rung | controller | counted (report seeds) | subset simulation "
        "| runs, episodes | brute force | cost ratio here | predicted at 1e-4 |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ss = r.get("ss")
        bf = r.get("bf")
        c = seen.get((r["env_id"], r["gust_level"], r["controller"]))
        cnt = "-" if c is None else (f"{c[0]} / {c[1]} [{wilson_interval(*c)[0]:.2g}, "
                                     f"{wilson_interval(*c)[1]:.2g}]")
        lines.append(
            f"| {r['env_id']} | {r['gust_level']} | {r['controller']} | {cnt} | "
            + ((f"0 in every run (resolution {r['below']:.1g}) | {ss[3]}, {ss[4]:,} | "
                if "below" in r
                else f"{ss[0]:.3g} [{ss[1]:.3g}, {ss[2]:.3g}] | {ss[3]}, {ss[4]:,} | ")
               if ss else "- | - | ")
            + (f"{bf[0]} / {bf[1]:,} = {bf[0] / bf[1]:.3g} [{bf[2]:.3g}, {bf[3]:.3g}] | "
               if bf else "- | ")
            + (f"{r['ratio_here']:.2g} | " if "ratio_here" in r else "- | ")
            + (f"{r['ratio_1e-4']:.2g} |" if "ratio_1e-4" in r else "- |"))
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--env", required=True)
    r.add_argument("--rung", required=True)
    r.add_argument("--controller", required=True)
    r.add_argument("--brute", type=int, default=0, help="brute-force episodes (0: none)")
    r.add_argument("--runs", type=int, default=10, help="subset-simulation runs (0: none)")
    r.add_argument("--n", type=int, default=1000, help="episodes per level")
    r.add_argument("--p0", type=float, default=0.1)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--max-levels", type=int, default=10,
                   help="levels at most (the resolution: about p0^(levels-1) / n)")
    rep = sub.add_parser("report")
    rep.add_argument("--out", type=pathlib.Path, default=DOC)
    sub.add_parser("check")
    args = ap.parse_args()
    if args.cmd == "run":
        return run(args)
    from doc_check import report_or_check

    return report_or_check(args.cmd, args.out if args.cmd == "report" else DOC,
                           report_text(), ROOT, "python tools/rare_events.py report")


if __name__ == "__main__":
    sys.exit(main())
