"""Reproduction of the note's figures: ``python -m wig_gym.paper NAME --out DIR``.

Each figure is a function ``make(out_dir: Path) -> dict`` that writes PNGs into
``out_dir`` and returns the numbers it measured (what ``docs/paper.md`` quotes).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import dryden, flare, gust, identify, limitcycle, rootlocus, steps

FigureMaker = Callable[[Path], dict[str, Any]]

#: Figure name -> maker. ``all`` runs every one.
FIGURES: dict[str, FigureMaker] = {
    "rootlocus": rootlocus.make,
    "identify": identify.make,
    "limitcycle": limitcycle.make,
    "flare": flare.make,
    "steps": steps.make,
    "gust": gust.make,
    "dryden": dryden.make,
}


def make(name: str, out_dir: str | Path) -> dict[str, Any]:
    """Make one figure (or ``"all"``) into ``out_dir``; return the measured numbers."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if name == "all":
        return {n: f(out) for n, f in FIGURES.items()}
    if name not in FIGURES:
        raise ValueError(f"figure must be one of {['all', *FIGURES]}, got {name!r}")
    return {name: FIGURES[name](out)}
