"""Evaluate every shipped controller on every task: ``python eval.py [--quick]``.

Prints the results table and writes ``results.csv``, ``results.md`` and PNG plots to
``--out`` (default ``out/eval``). See ``agents/evaluation.py`` for the test set.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.evaluation import ENV_IDS, LEVELS, evaluate, plot, write_tables


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true",
                        help="5 episodes at one gust level per task (well under a minute)")
    parser.add_argument("--envs", nargs="+", default=list(ENV_IDS), choices=ENV_IDS)
    parser.add_argument("--controllers", nargs="+", default=None,
                        help="controller names (open_loop, autothrottle, pid, pid_throttle, "
                             "lqr, or a shipped policy's algorithm name)")
    parser.add_argument("--levels", nargs="+", default=None, choices=LEVELS)
    parser.add_argument("--episodes", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("out/eval"))
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    levels = args.levels or (["light"] if args.quick else list(LEVELS))
    n = args.episodes or (5 if args.quick else 50)
    if n < 1:
        parser.error("--episodes must be >= 1")
    t0 = time.time()
    results, traces = evaluate(args.envs, args.controllers, levels, n,
                               progress=not args.no_progress)
    csv_path, md_path = write_tables(results, args.out)
    plots = plot(results, traces, args.out)
    print(md_path.read_text())
    print(f"wrote {csv_path}, {md_path} and {len(plots)} plots in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
