"""The earlier name of :mod:`agents.tune` (which now tunes every classical baseline on
the task's own return): ``python -m agents.tune_pid`` runs ``python -m agents.tune``."""

from __future__ import annotations

from .tune import *  # noqa: F403
from .tune import main

if __name__ == "__main__":
    raise SystemExit(main())
