"""``python -m wig_gym.paper {all,rootlocus,...} --out DIR``."""

from __future__ import annotations

import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")

from . import FIGURES, make


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wig_gym.paper", description=__doc__)
    parser.add_argument("figure", choices=["all", *FIGURES], help="which figure to make")
    parser.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    args = parser.parse_args(argv)
    results = make(args.figure, args.out)
    print(json.dumps(results, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
