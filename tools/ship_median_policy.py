"""Ship the lower-median training seed's policy of a task (PPO, SAC, TD3), not the best.

    python tools/ship_median_policy.py --env WIGHeight-v0 --runs RUNS_DIR [--algo ppo] [--n 300]

``RUNS_DIR`` holds ``train.py`` runs ``<env>_<algo>_seed<k>/`` (``--out RUNS_DIR``). Each
seed's best checkpoint (``best/best_model.*``, chosen by its own training-time
evaluation on seeds 10,000+) is flown on ``n`` report seeds of ``eval.py`` at the task's
default rung (batched, deterministic); the seed whose mean return is the lower median is
copied to ``agents/pretrained/<env>_<algo>.{json,npz}`` (+ ``_vecnormalize.npz`` where
the algorithm normalises), and every seed's score, the choice, the training command, the
wall time, the versions and each shipped file's SHA-256 go to
``results/<algo>/<env>.json`` (the per-seed raw results).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pathlib
import re
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import wig_gym  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", required=True)
    ap.add_argument("--runs", type=pathlib.Path, required=True)
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--algo", default="ppo", choices=("ppo", "sac", "td3"))
    ap.add_argument("--dry-run", action="store_true", help="score the seeds, copy nothing")
    args = ap.parse_args()
    import torch

    from agents.batch_rollout import run_batch
    from agents.evaluation import default_level, load_policy, seeds_for_level
    from agents.metrics import mean_ci

    torch.set_num_threads(1)
    level = default_level(args.env)
    seed0 = seeds_for_level(level, 1)[0]
    scores = []
    for run in sorted(args.runs.glob(f"{args.env}_{args.algo}_seed*")):
        k = int(re.search(r"seed(\d+)$", run.name).group(1))
        pol = load_policy(run / "best" / "best_model.json")
        out = run_batch(args.env, pol, seed0, args.n, gust_level=level)
        info = json.loads((run / "train_info.json").read_text()) if (
            run / "train_info.json").is_file() else {}
        lo, hi = mean_ci(out.returns)
        scores.append({"seed": k, "run": run.name, "mean_return": float(out.returns.mean()),
                       "return_std": float(out.returns.std(ddof=1)), "episodes": args.n,
                       "return_ci": [lo, hi],
                       "success": float(out.success.mean()),
                       "early_ends": float(out.terminated.mean()), "train_info": info})
        print(f"{run.name}: return {out.returns.mean():.1f}, success {out.success.mean():.3f}, "
              f"early ends {out.terminated.mean():.3f}", flush=True)
    if not scores:
        raise SystemExit(f"no runs {args.env}_{args.algo}_seed* in {args.runs}")
    order = sorted(scores, key=lambda s: s["mean_return"])
    pick = order[(len(order) - 1) // 2]  # the lower median
    print(f"lower median: seed {pick['seed']}")
    if args.dry_run:
        return 0
    dest = ROOT / "agents" / "pretrained"
    src = args.runs / pick["run"] / "best"
    shas = {}
    for suffix in (".json", ".npz", "_vecnormalize.npz"):
        if not (src / f"best_model{suffix}").is_file():
            continue  # no normaliser (SAC, TD3)
        target = dest / f"{args.env}_{args.algo}{suffix}"
        shutil.copyfile(src / f"best_model{suffix}", target)
        shas[target.name] = hashlib.sha256(target.read_bytes()).hexdigest()
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True, cwd=ROOT).stdout.strip()
    ti = pick["train_info"]
    n_envs = f"--n-envs {ti['n_envs']} " if ti.get("n_envs", 1) != 1 else ""
    rec = {"env_id": args.env, "algo": args.algo, "version": wig_gym.__version__,
           "revision": rev,
           "train_command": f"python train.py --env {args.env} --algo {args.algo} "
                            f"--timesteps {ti.get('timesteps')} --seed K {n_envs}"
                            "--out RUNS_DIR --no-progress --no-tensorboard",
           "score": f"mean return of best/best_model on {args.n} report seeds from {seed0} "
                    f"(eval.py's, rung {level!r}), batched, deterministic",
           "seeds": scores, "shipped_seed": pick["seed"], "rule": "lower median of the seeds",
           "median_return": float(np.median([s["mean_return"] for s in scores])),
           "sha256": shas,
           "command": f"python tools/ship_median_policy.py --env {args.env} --runs RUNS_DIR "
                      f"--algo {args.algo} --n {args.n}"}
    out_dir = ROOT / "results" / args.algo
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / f"{args.env}.json").write_text(json.dumps(rec, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
