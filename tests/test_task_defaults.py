"""Each task's default rung is the one the committed tuning-seed runs choose
(``tools/choose_defaults.py``: the mildest rung where the best parity-tuned baseline
succeeds in 20-90 % with an early-end Wilson upper bound of at most 8 %), and the report
seeds confirm it (``results/eval``: docs/results.md's raw files)."""

from __future__ import annotations

import importlib.util
import pathlib

import pytest

from wig_gym.envs import FlareTask, HeightTask, ThrustAltitudeTask

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _tool():
    spec = importlib.util.spec_from_file_location("choose_defaults",
                                                  ROOT / "tools" / "choose_defaults.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_default_rungs_are_the_ones_the_tuning_seed_runs_choose():
    tool = _tool()
    if not (tool.OUT / "episodes.csv.gz").is_file():
        pytest.skip("results/defaults has not been run")
    chosen = tool.choose(tool.load())
    assert chosen["WIGHeight-v0"] == HeightTask.default_gust_level
    assert chosen["WIGFlare-v0"] == FlareTask.default_gust_level


def test_thrust_altitude_keeps_fig_3b_by_default():
    """Calm air and a fixed elevator (the pitch damper off) unless asked for."""
    assert ThrustAltitudeTask.default_gust_level == "none"
    assert ThrustAltitudeTask().pitch_damper_s == 0.0


def test_the_choice_rule_rejects_rungs_outside_its_limits():
    tool = _tool()
    ok = {"success": 0.5, "early_ci": (0.0, 0.05)}
    assert tool.eligible(ok)
    assert not tool.eligible({**ok, "success": 0.95})
    assert not tool.eligible({**ok, "success": 0.15})
    assert not tool.eligible({**ok, "early_ci": (0.03, 0.09)})
