"""The tasks cannot be gamed by the choices the issue measured: cruise speed is no free
choice, and a fast cruise does not buy a better return."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401
from agents.batch_rollout import run_batch
from agents.controllers import make_controller
from agents.metrics import mean_ci
from wig_gym.envs.conditions import LEGACY_0_1

#: 100 tuning seeds (the tuning range 500,000-999,999; disjoint from eval.py's report
#: seeds).
SEED, N = 800_000, 100
#: The issue's "moderate turbulence" (MIL-F-8785C moderate, wig-gym 0.1's conditions, where
#: it measured the gain of flying fast) and the task's default rung.
CONDITIONS = {"mil-moderate": {"gust_level": "moderate", **LEGACY_0_1},
              "near_gale": {"gust_level": "near_gale"}}


@pytest.mark.parametrize("where", sorted(CONDITIONS))
def test_flying_fast_does_not_pay(where):
    """LQR flown at 1.0, 1.2 and 1.4 v_ref: the return at 1.4 v_ref lies below the best of
    the three by more than the 95 % CIs (the upper end of 1.4's below the lower end of the
    best's). With wig-gym 0.2's speed penalty, saturating at 5 % error, 1.4 v_ref scored
    best in both conditions (310.0 [296.9, 323.1] against 264.4 and 190.3 in MIL moderate;
    413.9 [408.6, 419.1] against 386.7 and 301.8 at near_gale; measured with that term put
    back, the rest of 0.3's reward kept)."""
    kw = CONDITIONS[where]
    env = gym.make("WIGHeight-v0", **kw)
    ci = {}
    for ratio in (1.0, 1.2, 1.4):
        ctl = make_controller("lqr", env, speed_ratio=ratio)
        out = run_batch("WIGHeight-v0", ctl, SEED, N, **kw)
        ci[ratio] = (float(np.mean(out.returns)), *mean_ci(out.returns))
    best = max(ci, key=lambda r: ci[r][0])
    assert best != 1.4, ci
    assert ci[1.4][2] < ci[best][1], ci
