"""The single and the vector env are thin adapters over one transition: the same info keys,
the same render view (termination banner included), the same episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401
from wig_gym.envs import single, vector

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")


def _until_terminated(env_id):
    """A single env and a 1-env vector env driven out of the envelope by full up elevator
    and no throttle (throttle alone for the throttle-only task), same seed."""
    env = gym.make(env_id, gust_level="none")
    venv = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point",
                        gust_level="none", render_mode="rgb_array")
    env.reset(seed=3)
    venv.reset(seed=3)
    a = np.full(env.action_space.shape, -1.0, np.float32)
    for _ in range(600):
        _, _, term, _, info = env.step(a)
        _, _, vterm, _, vinfo = venv.step(a[None])
        assert bool(vterm[0]) == term
        if term:
            return env, venv, info, vinfo
    pytest.fail("no termination in 600 steps")


@pytest.mark.parametrize("env_id", IDS)
def test_single_and_vector_env_report_the_same_info_keys(env_id):
    env = gym.make(env_id)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    _, info = env.reset(seed=0)
    _, vinfo = venv.reset(seed=0)
    assert set(info) == {k for k in vinfo if not k.startswith("_")}
    _, _, _, _, info = env.step(env.action_space.sample())
    _, _, _, _, vinfo = venv.step(venv.action_space.sample())
    assert set(info) == {k for k in vinfo if not k.startswith("_")}


@pytest.mark.parametrize("env_id", IDS)
def test_vector_render_view_is_the_single_envs_including_the_termination_banner(env_id):
    env, venv, _, _ = _until_terminated(env_id)
    view = env.unwrapped.render_view()
    vview = venv.unwrapped.engine.render_view(0, ())
    assert view["terminated_reason"] in ("surface contact", "stall", "left the flight envelope")
    for k, val in view.items():
        if k in ("history_t_s", "history_h_m"):
            continue  # the single env keeps a history only with a render mode
        assert vview[k] == val, k
    # The vector env's frame shows it too (the renderer draws the banner in red).
    frame = venv.render()[0]
    assert frame.shape == (400, 600, 3)


def test_the_vector_env_does_not_import_the_single_env_module():
    import ast
    import pathlib

    tree = ast.parse(pathlib.Path(vector.__file__).read_text())
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert "single" not in names and "core" not in names
    assert single.__name__ == "wig_gym.envs.single"


def test_the_core_module_is_a_deprecated_alias_of_single():
    import importlib
    import sys

    sys.modules.pop("wig_gym.envs.core", None)
    with pytest.warns(DeprecationWarning, match="wig_gym.envs.single"):
        core = importlib.import_module("wig_gym.envs.core")
    assert core.WIGHeightEnv is single.WIGHeightEnv
