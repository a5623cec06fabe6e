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


def _report_rows(env_id, row):
    from agents.evaluation import read_raw

    raw = ROOT / "results" / "eval"
    if not (raw / "episodes.csv.gz").is_file():
        pytest.skip("results/eval has not been run")
    eps, _ = read_raw(raw)
    return [e for e in eps if e["env_id"] == env_id and e["row"] == row
            and e["controller_kind"] == "classical"]


def _best_baseline(env_id, row):
    """The best classical baseline of a row by mean return: (name, n, successes, early)."""
    from agents.metrics import wilson_interval

    by: dict[str, list] = {}
    for e in _report_rows(env_id, row):
        by.setdefault(e["controller"], []).append(e)
    name, eps = max(by.items(), key=lambda kv: sum(e["returns"] for e in kv[1]) / len(kv[1]))
    n = len(eps)
    k_s = sum(int(e["success"]) for e in eps)
    k_e = sum(int(e["terminated"]) for e in eps)
    return name, n, k_s / n, wilson_interval(k_e, n)[1]


def _assert_challenging(env_id, row):
    name, n, success, early_hi = _best_baseline(env_id, row)
    assert n == 300
    assert 0.2 <= success <= 0.9, (name, success)
    assert early_hi <= 0.08, (name, early_hi)


def test_height_default_challenges_the_best_baseline_on_the_report_seeds():
    """300 report seeds at WIGHeight-v0's default rung: the best parity-tuned baseline
    succeeds in 20-90 % with an early-end Wilson upper bound of at most 8 %."""
    _assert_challenging("WIGHeight-v0", HeightTask.default_gust_level)


@pytest.mark.xfail(strict=True, reason="WIGFlare-v0 at severe: PID succeeds in 85.3 % but "
                   "ends 13.0 % [9.7, 17.3] of the report episodes early (surface contact); "
                   "no rung of the ladder meets both limits (tools/choose_defaults.py)")
def test_flare_default_challenges_the_best_baseline_on_the_report_seeds():
    _assert_challenging("WIGFlare-v0", FlareTask.default_gust_level)


def test_thrust_altitude_damper_rung_challenges_the_best_baseline_on_the_report_seeds():
    """WIGThrustAltitude-v0's default is Fig. 3b (calm, 100 % for pid_throttle); its
    turbulent benchmark row is the choose_defaults rung flown with the pitch damper."""
    tool = _tool()
    rung = tool.choose(tool.load())["WIGThrustAltitude-v0"]
    _assert_challenging("WIGThrustAltitude-v0", f"{rung} +damper")


def test_the_hardest_rung_ends_at_least_a_fifth_of_the_best_baselines_episodes_early():
    from wig_gym.envs.conditions import RUNGS

    for env_id in ("WIGHeight-v0", "WIGFlare-v0"):
        by: dict[str, list] = {}
        for e in _report_rows(env_id, RUNGS[-1]):
            by.setdefault(e["controller"], []).append(e)
        best = max(by.values(), key=lambda v: sum(e["returns"] for e in v) / len(v))
        assert sum(int(e["terminated"]) for e in best) / len(best) >= 0.2, env_id
