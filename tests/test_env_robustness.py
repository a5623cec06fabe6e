"""Robustness: env checkers, warnings, subprocesses, property tests, a short soak."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import pathlib
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.physics import X113

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
LEVELS = ("none", "light", "moderate", "severe")
ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("level", LEVELS)
def test_gymnasium_check_env(env_id, level):
    env = gym.make(env_id, gust_level=level)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The render modes need only be checked once per env.
        check_env(env.unwrapped, skip_render_check=level != "none")


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("level", LEVELS)
def test_sb3_check_env(env_id, level):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(gym.make(env_id, gust_level=level).unwrapped, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_passive_checker_is_silent(env_id):
    env = gym.make(env_id, gust_level="severe")  # PassiveEnvChecker is in the stack
    env.action_space.seed(0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=0)
        for _ in range(300):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()


def _make_thunk(env_id):
    def thunk():
        import wig_gym as _registers  # noqa: F401  (in the worker process)

        return gym.make(env_id, gust_level="moderate")
    return thunk


def test_sb3_subproc_vec_env():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([_make_thunk("WIGHeight-v0"), _make_thunk("WIGFlare-v0")])
    try:
        venv.seed(0)
        obs = venv.reset()
        assert obs.shape == (2, 10)
        ended = 0
        for _ in range(60):
            obs, rew, dones, infos = venv.step(np.ones((2, 2), np.float32))
            assert np.isfinite(obs).all() and np.isfinite(rew).all()
            for done, info in zip(dones, infos, strict=True):
                assert done == ("terminal_observation" in info)
            ended += int(dones.sum())
        assert ended > 0
    finally:
        venv.close()


def test_gymnasium_async_vector_env():
    venv = gym.make_vec("WIGFlare-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, _ = venv.reset(seed=0)
        for _ in range(10):
            obs, *_ = venv.step(venv.action_space.sample())
        assert obs.shape == (2, 10) and np.isfinite(obs).all()
    finally:
        venv.close()


# -- property tests ---------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
any_float = st.one_of(finite, st.just(math.nan), st.just(math.inf), st.floats(-10, 10))

gust_options = st.fixed_dictionaries({}, optional={
    "kind": st.sampled_from(["1-cosine", "triangular", "square"]),
    "amplitude_mps": any_float,
    "half_width_m": any_float,
    "start_s": any_float,
    "component": st.sampled_from(["vertical", "horizontal", "sideways"]),
})

reset_options = st.fixed_dictionaries({}, optional={
    "target_height_c": any_float,
    "initial_height_c": st.one_of(st.floats(0.0, 8.0), any_float),
    "gust_level": st.sampled_from([*LEVELS, "extreme"]),
    "gust": gust_options,
    "initial_state": st.lists(st.floats(-0.5, 1.5), min_size=5, max_size=7),
    "initial_control": st.lists(st.floats(-0.5, 1.5), min_size=2, max_size=2),
})


def _check_rollout(env, actions) -> None:
    space = env.observation_space
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        assert obs.dtype == np.float32 and np.isfinite(obs).all() and space.contains(obs)
        lo, hi = env.unwrapped.task.reward_bounds()
        assert math.isfinite(r) and lo <= r <= hi
        assert all(math.isfinite(v) for v in info.values() if isinstance(v, float))
        if term or trunc:
            env.reset()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(env_id=st.sampled_from(IDS), seed=st.integers(0, 2**32 - 1), options=reset_options,
       actions=st.lists(st.lists(st.floats(-3.0, 3.0, width=32), min_size=2, max_size=2),
                        min_size=1, max_size=40))
def test_property_reset_options_and_actions(env_id, seed, options, actions):
    env = gym.make(env_id).unwrapped
    try:
        obs, _ = env.reset(seed=seed, options=options)
    except ValueError:
        return  # documented: invalid options
    assert np.isfinite(obs).all() and env.observation_space.contains(obs)
    dim = env.action_space.shape[0]
    _check_rollout(env, [np.array(a[:dim], np.float32) for a in actions])


_PARAM_RANGES = {
    "mu": st.floats(5.0, 200.0),
    "iy_over_c": st.floats(0.3, 3.0),
    "cl_design": st.floats(0.3, 1.5),
    "alpha_trim_inf": st.floats(-0.1, 0.25),
    "cm_de": st.floats(-2.0, -0.2),
    "elevator_limit": st.floats(0.05, 0.6),
    "thrust_max": st.floats(0.05, 1.0),
    "thrust_speed_slope": st.floats(0.0, 1.0),
    "alpha_stall": st.floats(0.2, 0.6),
    "tail_arm_over_c": st.floats(0.0, 5.0),
    "cg_to_trailing_edge_over_c": st.floats(0.0, 2.0),
    "wing_loading": st.floats(100.0, 3000.0),
}


@st.composite
def vehicle(draw):
    chosen = draw(st.sets(st.sampled_from(sorted(_PARAM_RANGES)), max_size=4))
    return {k: draw(_PARAM_RANGES[k]) for k in chosen}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(env_id=st.sampled_from(IDS), fields=vehicle(), level=st.sampled_from(LEVELS),
       nose=st.floats(0.0, 4.0), seed=st.integers(0, 1000))
def test_property_vehicle_parameters(env_id, fields, level, nose, seed):
    try:
        params = dataclasses.replace(X113, **fields)
        env = gym.make(env_id, params=params, gust_level=level,
                       nose_ahead_of_cg_over_c=nose).unwrapped
        env.reset(seed=seed)
    except ValueError:
        return  # documented: parameters without a valid trim or out of range
    env.action_space.seed(seed)
    _check_rollout(env, [env.action_space.sample() for _ in range(60)])


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(env_id=st.sampled_from(IDS), seed=st.integers(0, 1000), n=st.integers(1, 5))
def test_property_vector_env_finite(env_id, seed, n):
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        gust_level="severe")
    venv.action_space.seed(seed)
    venv.reset(seed=seed)
    for _ in range(60):
        obs, rew, *_ = venv.step(venv.action_space.sample() * 2.0)
        assert np.isfinite(obs).all() and venv.observation_space.contains(obs)
        assert np.isfinite(rew).all()


def test_short_soak():
    spec = importlib.util.spec_from_file_location("soak", ROOT / "benchmarks" / "soak.py")
    soak = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(soak)
    result = soak.soak(steps=60_000, seed=1)
    assert result["steps"] == 60_000
    assert result["episodes"] > 100
    assert result["max_abs_obs"] <= 20.0
    # Flat memory: a leak of even ~200 bytes a step would show over 57 000 steps.
    rss = result["rss_mib"]
    assert len(rss) == 20
    assert rss[-1] - rss[0] < 10.0
