"""The tuning entry point (``python -m agents.tune``, item 4 of "Tasks that can't be gamed"):
a ``--quick`` run is deterministic, records its protocol, loads into the controllers, and
never touches the committed gains file."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import wig_gym
from agents import tune
from agents.controllers import APPLICABLE, GAINS_FILE, controller_gains, make_controller

ROOT = Path(__file__).resolve().parents[1]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _without_wall_times(data: dict) -> dict:
    data = json.loads(json.dumps(data))
    for entries in data["controllers"].values():
        for entry in entries.values():
            entry["tuning"].pop("wall_time_s")
    return data


@pytest.fixture(scope="module")
def quick_runs(tmp_path_factory):
    """Two ``--quick`` runs into fresh temp files (and the committed file's digest
    before and after)."""
    d = tmp_path_factory.mktemp("tune")
    before = _digest(GAINS_FILE)
    paths = [d / "a.json", d / "b.json"]
    for p in paths:
        assert tune.main(["--quick", "--out", str(p)]) == 0
    return paths, before, _digest(GAINS_FILE)


def test_quick_tuning_is_deterministic_and_leaves_the_committed_file(quick_runs):
    (a, b), before, after = quick_runs
    assert before == after
    assert _without_wall_times(json.loads(a.read_text())) == _without_wall_times(
        json.loads(b.read_text()))


def test_quick_tuning_records_the_protocol(quick_runs):
    (a, _), _, _ = quick_runs
    data = json.loads(a.read_text())
    assert data["schema"] == 2
    want = {(task, n) for task, names in APPLICABLE.items() for n in names
            if n != "open_loop"}
    got = {(task, n) for task, entries in data["controllers"].items() for n in entries}
    assert got == want
    from wig_gym.envs import ENV_CLASSES

    default_level = {e: ENV_CLASSES[e].task_class.default_gust_level for e in APPLICABLE}
    for task, entries in data["controllers"].items():
        for name, entry in entries.items():
            t = entry["tuning"]
            assert t["objective"] == "mean episode return"
            assert t["budget_evaluations"] == tune.QUICK["evaluations"]
            assert 1 <= t["evaluations"] <= t["budget_evaluations"]
            assert t["env_steps"] > 0 and t["wall_time_s"] >= 0.0
            assert t["seeds"] == {"first": tune.TUNING_SEED0, "count": tune.QUICK["seeds"]}
            assert 500_000 <= t["seeds"]["first"] < 1_000_000  # disjoint from eval/tests/RL
            assert t["level"] == default_level[task] and t["conditions"] == {}
            assert t["wig_gym_version"] == wig_gym.__version__
            assert t["objective_value"] >= t["start_value"]  # the start is evaluated first
            assert t["quick"] is True
            assert set(t["tuned"]) <= set(entry["gains"])
            assert [k.key for k in tune.PLANS[name]] == t["tuned"]
            if name in ("pid", "lqr"):
                assert "speed_ratio" in t["tuned"] and "tau_s" in t["tuned"]
                assert t["design_turbulence"]["turbulence_model"] == "marine"


def test_the_controllers_fly_a_written_file(quick_runs):
    (a, _), _, _ = quick_runs
    for task, names in APPLICABLE.items():
        env = gym.make(task)
        obs, _ = env.reset(seed=2_000_000)
        for name in names:
            if name == "open_loop":
                continue
            g = controller_gains(name, task, a)
            act, _ = make_controller(name, env, gains=g).predict(obs)
            assert env.action_space.contains(act)


def test_quick_refuses_the_committed_file_and_the_old_name_still_runs(tmp_path):
    with pytest.raises(SystemExit):
        tune.main(["--quick"])
    with pytest.raises(SystemExit):
        tune.main(["--quick", "--out", str(GAINS_FILE)])
    # `python -m agents.tune_pid` is the same command (a subset, at the toy budget).
    out = tmp_path / "old_name.json"
    r = subprocess.run([sys.executable, "-m", "agents.tune_pid", "--quick", "--only",
                        "pid_throttle", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True, timeout=300, check=False)
    assert r.returncode == 0, r.stderr
    assert "eval    1/3" in r.stdout  # one progress line per evaluation
    data = json.loads(out.read_text())
    assert data["controllers"]["WIGThrustAltitude-v0"]["pid_throttle"]["tuning"]["quick"]


def test_level_and_conditions_reach_the_tuning_env(tmp_path):
    out = tmp_path / "level.json"
    argv = ["--quick", "--only", "pid_throttle", "--level", "light", "--condition",
            "turbulence_model=mil-f-8785c", "--condition", "wind_speed_mps=0", "--out",
            str(out)]
    assert tune.main(argv) == 0
    t = json.loads(out.read_text())["controllers"]["WIGThrustAltitude-v0"]["pid_throttle"][
        "tuning"]
    assert t["level"] == "light"
    assert t["conditions"] == {"turbulence_model": "mil-f-8785c", "wind_speed_mps": 0.0}
    assert t["resolved_conditions"]["turbulence_model"] == "mil-f-8785c"
    with pytest.raises(SystemExit):
        tune.main(["--quick", "--condition", "nope=1", "--out", str(out)])
