"""Which optional extra of wig-gym brings which package, for messages that name it.

The base install (``pip install wig-gym``, or ``-e .`` in a clone) has the envs, the
physics and the classical controllers; training and PPO policies need the ``train``
extra, sweeps ``sweep``, the zoo ``zoo`` and windows ``render``.
"""

from __future__ import annotations

import importlib.util
import sys

__all__ = ["EXTRA_OF", "exit_if_missing_extra", "have", "missing_extra_message"]

#: Top-level module -> the extra that installs it.
EXTRA_OF: dict[str, str] = {
    "stable_baselines3": "train", "torch": "train", "tqdm": "train", "rich": "train",
    "tensorboard": "train", "yaml": "train", "ray": "sweep", "rl_zoo3": "zoo",
    "pygame": "render", "rliable": "stats",
}


def have(module: str) -> bool:
    """Whether ``module`` (top-level name) can be imported."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def missing_extra_message(exc: ModuleNotFoundError, what: str) -> str | None:
    """``"<what> needs <module>, from wig-gym's '<extra>' extra: pip install ..."`` for a
    module of :data:`EXTRA_OF`, else None (an error that is not a missing extra)."""
    name = (exc.name or "").split(".")[0]
    extra = EXTRA_OF.get(name)
    if extra is None:
        return None
    return (f"{what} needs the package {name!r}, which wig-gym's {extra!r} extra installs: "
            f"pip install -e \".[{extra}]\" in a clone (or pip install \"wig-gym[{extra}]\"); "
            f"see the README's Quickstart for torch")


def exit_if_missing_extra(exc: ModuleNotFoundError, what: str) -> None:
    """Exit with :func:`missing_extra_message` (status 2) if ``exc`` is a missing extra;
    return otherwise (the caller re-raises)."""
    msg = missing_extra_message(exc, what)
    if msg is not None:
        print(f"error: {msg}", file=sys.stderr)
        raise SystemExit(2)
    return None
