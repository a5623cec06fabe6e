"""``max_episode_steps`` for the WIG envs: Gymnasium's time limit, mapped to ``episode_steps``.

The WIG envs end their episodes themselves after ``episode_steps`` steps (default 600 =
60 s) and judge success on that last step (``info["success"]``), so that single and
vector envs share one time limit. ``gymnasium.make(id, max_episode_steps=N)`` wraps the
env in a :class:`gymnasium.wrappers.TimeLimit` of ``N`` steps; left alone, that cut
episodes behind the env's back (shorter: no episode could succeed; longer: no effect).
So ``max_episode_steps`` is mapped to ``episode_steps``:

* ``gymnasium.make(id, max_episode_steps=N)``: the env finds the ``TimeLimit`` around it
  at its first ``reset()`` and rebuilds itself with ``episode_steps=N`` (from
  ``env.spec.kwargs``, which then records ``episode_steps=N``); the ``TimeLimit`` stays
  and ends episodes on the same step as the env. (Registering a wrapper hook instead
  would be seen at ``make`` already, but ``gymnasium.make_vec``'s ``vector_entry_point``
  mode refuses envs registered with ``additional_wrappers``.)
* ``gymnasium.make_vec(id, num_envs, vectorization_mode="vector_entry_point",
  max_episode_steps=N)``: the vector env takes it as ``episode_steps=N``; ``"sync"`` and
  ``"async"`` make single envs, so the first rule applies.
* ``max_episode_steps`` together with a different explicit ``episode_steps``, or a
  ``TimeLimit`` put by hand around an env built without ``gymnasium.make`` (no spec to
  rebuild it from) whose limit differs from ``episode_steps``, is a ``ValueError`` that
  names both.
"""

from __future__ import annotations

import sys
from typing import Any

from gymnasium.wrappers import TimeLimit

__all__ = ["apply_enclosing_time_limit", "enclosing_time_limit", "episode_steps_for"]

#: How many calling frames ``reset()`` looks through for a ``TimeLimit`` around the env
#: (``make``'s chain is TimeLimit > OrderEnforcing > PassiveEnvChecker, about 6 frames).
_FRAMES = 24


def episode_steps_for(max_episode_steps: Any, episode_steps: Any, explicit: bool) -> int:
    """The ``episode_steps`` an env gets when it is made with ``max_episode_steps``:
    ``max_episode_steps`` itself, unless ``episode_steps`` was given too (``explicit``)
    and differs (``ValueError`` naming both)."""
    if (isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int) or not 1 <= max_episode_steps <= 10**6):
        raise ValueError(f"max_episode_steps (the WIG envs' episode_steps) must be an integer "
                         f"in [1, 1000000], got {max_episode_steps!r}")
    if explicit and episode_steps != max_episode_steps:
        raise ValueError(
            f"max_episode_steps={max_episode_steps!r} and episode_steps={episode_steps!r} "
            f"disagree: the WIG envs end (and judge success on) their episodes themselves "
            f"after episode_steps steps, and max_episode_steps is mapped to it; give one "
            f"of them")
    return max_episode_steps


def enclosing_time_limit(env: Any) -> int | None:
    """The limit of the innermost :class:`~gymnasium.wrappers.TimeLimit` around ``env``
    that is calling into it now (found among the calling frames), else None."""
    w = _enclosing_wrapper(env)
    return None if w is None else int(w._max_episode_steps)


def _enclosing_wrapper(env: Any) -> Any:
    f = sys._getframe(2)
    for _ in range(_FRAMES):
        f = f.f_back
        if f is None:
            return None
        if "self" not in f.f_code.co_varnames[:1]:
            continue
        obj = f.f_locals.get("self")
        if isinstance(obj, TimeLimit) and obj.unwrapped is env:
            return obj
    return None


def apply_enclosing_time_limit(env: Any) -> None:
    """Called by the single env's ``reset()``: if a ``TimeLimit`` of ``N != episode_steps``
    steps wraps ``env``, rebuild ``env`` in place with ``episode_steps=N`` (see the module
    docstring), or raise ``ValueError``."""
    wrapper = _enclosing_wrapper(env)
    limit = None if wrapper is None else int(wrapper._max_episode_steps)
    steps = env.setup.episode_steps
    if limit is None or limit == steps:
        return
    spec = env.spec
    if spec is None:
        raise ValueError(
            f"a TimeLimit of max_episode_steps={limit} wraps this env, which ends (and judges "
            f"success on) its episodes itself after episode_steps={steps} steps; build it "
            f"with episode_steps={limit} (or through gymnasium.make(..., "
            f"max_episode_steps={limit}), which maps it)")
    kwargs = dict(spec.kwargs)
    kwargs["episode_steps"] = episode_steps_for(limit, kwargs.get("episode_steps"),
                                                "episode_steps" in kwargs)
    type(env).__init__(env, **kwargs)
    spec.kwargs = kwargs
    # Gymnasium's wrappers cache their spec at its first read (a controller built before
    # the first reset reads it): drop the cached copies so that they show the new kwargs.
    w = wrapper
    while w is not None and w is not env:
        if "_cached_spec" in vars(w):
            w._cached_spec = None
        w = getattr(w, "env", None)
