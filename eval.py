"""Evaluate every shipped controller on every task: ``python eval.py [--quick]``.

Flies every classical controller and shipped policy through every row of each task (each
rung of the conditions ladder; at the task's default rung also perturbed vehicles and
discrete gusts at unannounced times; ``agents/evaluation.py``) with batched rollouts,
``--episodes`` (default 300) seeded episodes per row, and writes to ``--out`` (default
``out/eval``; ``out/eval-quick`` with ``--quick``, so a quick look never overwrites the
full run):

* ``episodes.csv.gz``: the raw results, one line per episode;
* ``meta.json``: the command line, the seeds rule, versions, code revision, env kwargs,
  the rows' definitions and the wall time;
* ``results.md`` and ``img/results/*.png``: the report, built from those two files only
  (``python -m agents.report OUT`` rebuilds it; ``docs/evaluation.md``).

``--quick``: 5 episodes per row at each task's default rung only (no stress rows unless
``--stress``), in seconds. A base install evaluates the classical controllers; PPO
policies and the progress bar need the ``train`` extra (a missing one is named).

The committed run is ``results/eval/`` (``python eval.py --out results/eval``, then
``python -m agents.report results/eval --out docs/results.md``); CI reruns its classical
rows with ``python -m agents.report check results/eval``.

``python eval.py --sweep RESULTS_DIR [--episodes 5] [--levels ...]`` instead evaluates every
trial of a Ray Tune sweep (``train.py sweep``) and writes IQMs with stratified-bootstrap
95 % CIs and performance profiles to ``--out`` (default ``RESULTS_DIR/eval``); see
``docs/sweeps.md``.

Policies are loaded from the safe format (``<env>_<algo>.json`` + ``.npz``, see
``agents/policy_io.py``) without unpickling anything; ``--allow-pickle`` also loads legacy
SB3 zips and ``*_vecnormalize.pkl`` files, which can run code (README: Security).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

from agents.evaluation import (
    DEFAULT_EPISODES,
    ENV_IDS,
    LEVELS,
    QUICK_EPISODES,
    make_meta,
    plan,
    run_jobs,
    write_raw,
)
from agents.policy_io import PolicyFileError, UnsafeFileError
from wig_gym.extras import exit_if_missing_extra, have


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_EPISODES} episodes per row at each task's default rung "
                             "only (seconds)")
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS), choices=ENV_IDS)
    parser.add_argument("--controllers", nargs="+", default=None,
                        help="controller names (open_loop, autothrottle, pid, pid_throttle, "
                             "lqr, or a shipped policy's algorithm name)")
    parser.add_argument("--levels", nargs="+", default=None, choices=LEVELS,
                        help="the rungs (default: all; with --quick each task's default)")
    parser.add_argument("--episodes", type=int, default=None,
                        help=f"episodes per row (default {DEFAULT_EPISODES}, "
                             f"{QUICK_EPISODES} with --quick)")
    parser.add_argument("--stress", action=argparse.BooleanOptionalAction, default=None,
                        help="the perturbed-vehicle and gust rows at the default rung "
                             "(default: on, off with --quick)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default out/eval, out/eval-quick with --quick, "
                             "or RESULTS_DIR/eval with --sweep)")
    parser.add_argument("--no-figures", action="store_true", help="no report PNGs")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--sweep", type=Path, default=None, metavar="RESULTS_DIR",
                        help="aggregate a train.py sweep: evaluate each trial's final policy "
                             "(default 5 episodes per level) and report IQMs with "
                             "stratified-bootstrap CIs")
    parser.add_argument("--allow-pickle", action="store_true",
                        help="also load legacy pickle-based model files (SB3 zips, "
                             "*_vecnormalize.pkl): unpickling runs any code a file contains, "
                             "so only for files you trust (README: Security)")
    args = parser.parse_args(argv)
    if args.allow_pickle:
        print("WARNING: --allow-pickle: legacy model files will be unpickled; this runs any "
              "code they contain", file=sys.stderr)
    if args.sweep is not None:
        return sweep_eval(args, parser)
    from agents import report

    args.out = args.out or Path("out/eval-quick" if args.quick else "out/eval")
    if not args.no_progress and not have("tqdm"):
        print("(no progress bar: tqdm comes with the 'train' extra)", file=sys.stderr)
        args.no_progress = True
    n = args.episodes or (QUICK_EPISODES if args.quick else DEFAULT_EPISODES)
    if n < 1:
        parser.error("--episodes must be >= 1")
    stress = (not args.quick) if args.stress is None else args.stress
    command = shlex.join(["python", "eval.py", *(sys.argv[1:] if argv is None else argv)])
    t0 = time.time()
    try:
        jobs = plan(args.envs, args.controllers, args.levels, stress=stress,
                    default_only=args.quick and args.levels is None)
    except ValueError as e:  # e.g. a controller that flies none of the tasks
        parser.error(str(e))
    try:
        rows = run_jobs(jobs, n, progress=not args.no_progress, allow_pickle=args.allow_pickle)
    except (UnsafeFileError, PolicyFileError) as e:
        parser.error(str(e))
    write_raw(rows, args.out, make_meta(args.envs, n, jobs, time.time() - t0, command))
    paths = report.build(args.out, figures=not args.no_figures)
    text = paths[0].read_text()
    if args.quick:
        print(text[text.index("## "):text.index("## Summary tables")])
    else:
        print("\n".join(line for line in text.splitlines()
                        if line.startswith(("## ", "* "))))
    print(f"{len(jobs)} rows x {n} episodes in {time.time() - t0:.0f} s; wrote "
          f"{args.out / 'episodes.csv.gz'}, {args.out / 'meta.json'}, "
          + ", ".join(str(p) for p in paths))
    return 0


def sweep_eval(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from agents.sweep import evaluate_sweep, summarise, write_sweep_report

    if not args.sweep.is_dir():
        parser.error(f"--sweep {args.sweep}: no such folder")
    levels = args.levels or (["light"] if args.quick else list(LEVELS))
    n = args.episodes or 5
    if n < 1:
        parser.error("--episodes must be >= 1")
    t0 = time.time()
    try:
        rows = evaluate_sweep(args.sweep, levels, n, progress=not args.no_progress,
                              allow_pickle=args.allow_pickle)
    except (FileNotFoundError, UnsafeFileError, PolicyFileError) as e:
        parser.error(str(e))
    if not rows:
        parser.error(f"--sweep {args.sweep}: no complete trials to evaluate")
    summary = summarise(rows)
    paths = write_sweep_report(rows, summary, args.out or args.sweep / "eval")
    print(paths[2].read_text())
    print(f"{len(rows)} trials x {n * len(levels)} episodes; wrote "
          f"{', '.join(str(p) for p in paths)} in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ModuleNotFoundError as e:  # e.g. a PPO policy in a base install
        exit_if_missing_extra(e, "eval.py")
        raise
