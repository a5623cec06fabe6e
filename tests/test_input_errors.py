"""Bad inputs get an error naming the input and its allowed range, and leave the object as
it was; ``max_episode_steps`` is mapped to ``episode_steps`` (issue 15, items 5 and 6)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

import wig_gym  # noqa: F401  (registers the envs)
from agents.controllers import make_controller
from wig_gym.envs import WIGHeightEnv, WIGThrustAltitudeEnv
from wig_gym.physics import X113, get_model


def _single(env_id: str = "WIGHeight-v0"):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    return env


def _vector(n: int = 3):
    env = gym.make_vec("WIGHeight-v0", num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    return env


def _snapshot(env) -> tuple[bytes, ...]:
    st = env.engine.state
    return tuple(np.asarray(a).tobytes() for a in (st.buffer, st.noise, st.hist, st.targets))


def _rng_state(env) -> str:
    return repr(env.np_random.bit_generator.state)


# -- single-env actions -------------------------------------------------------------------
@pytest.mark.parametrize("action", ["ab", ("a", "b"), [1 + 1j, 0.0], 1j, 10**400,
                                    [10**400, 0.0], [np.nan, 0.0], None, [0.0],
                                    {"throttle": 0.0}],
                         ids=["str", "str-pair", "complex", "complex-scalar", "huge-int",
                              "huge-int-pair", "nan", "none", "short", "dict"])
def test_bad_single_env_actions_name_the_action_and_its_range(action):
    env = _single()
    before, rng = _snapshot(env), _rng_state(env)
    with pytest.raises(ValueError, match=r"action must be 2 finite real numbers .*\[-1, 1\]"):
        env.step(action)
    assert _snapshot(env) == before and _rng_state(env) == rng
    env.step(np.zeros(2, np.float32))  # and the env carries on


# -- reset options ------------------------------------------------------------------------
@pytest.mark.parametrize("make", [_single, _vector], ids=["single", "vector"])
def test_mixed_type_option_keys_name_the_unknown_keys(make):
    env = make()
    before = _snapshot(env.unwrapped if hasattr(env, "unwrapped") else env)
    with pytest.raises(ValueError, match=r"unknown reset options \['nope', 1\]; allowed"):
        env.reset(seed=1, options={1: 2, "nope": 3, "gust_level": "none"})
    assert _snapshot(env.unwrapped if hasattr(env, "unwrapped") else env) == before


def test_mixed_type_gust_keys_name_the_unknown_keys():
    env = _single()
    with pytest.raises(ValueError, match=r"options\['gust'\] has unknown keys \['x', 2\]"):
        env.reset(seed=1, options={"gust": {2: 0, "x": 1, "kind": "1-cosine"}})


def test_target_heights_accept_a_numpy_array():
    env = WIGThrustAltitudeEnv()
    n = env.task.n_segments
    heights = np.linspace(0.2, 0.4, n)
    _, info_arr = env.reset(seed=3, options={"target_heights_c": heights})
    _, info_list = env.reset(seed=3, options={"target_heights_c": heights.tolist()})
    assert info_arr == info_list
    assert info_arr["target_height_m"] == pytest.approx(0.2 * X113.chord)


@pytest.mark.parametrize("value", [np.zeros((2, 2)), np.float64(0.3), "abcd", [0.3], None])
def test_bad_target_heights_name_the_option_and_its_range(value):
    env = WIGThrustAltitudeEnv()
    env.reset(seed=0)
    before, rng = _snapshot(env), _rng_state(env)
    with pytest.raises(ValueError, match=r"options\['target_heights_c'\] must be a sequence "
                                         r"\(or 1-D array\) of 4 heights in \[0.02, 2\]"):
        env.reset(seed=1, options={"target_heights_c": value})
    assert _snapshot(env) == before and _rng_state(env) == rng


def test_target_heights_out_of_range_name_the_element():
    env = WIGThrustAltitudeEnv()
    with pytest.raises(ValueError, match=r"options\['target_heights_c'\]\[2\] must be a finite "
                                         r"number in \[0.02, 2\]"):
        env.reset(seed=1, options={"target_heights_c": np.array([0.2, 0.3, 9.0, 0.3])})


# -- vector-env seeds ---------------------------------------------------------------------
@pytest.mark.parametrize("seed", [1.5, np.float64(2.0), "1", -1, True, [0, 1], [0, 1, 2.5]])
def test_bad_vector_seeds_name_the_seed_and_what_is_allowed(seed):
    env = _vector(3)
    before = _snapshot(env)
    with pytest.raises(ValueError, match=r"seed(\[\d\])? must be"):
        env.reset(seed=seed)
    assert _snapshot(env) == before
    env.step(np.zeros((3, 2)))


# -- substeps -----------------------------------------------------------------------------
@pytest.mark.parametrize("substeps", [0, -1, 1.5, True, 2_000_000])
def test_substeps_outside_its_range_is_an_error(substeps):
    m = get_model(X113)
    y = np.array([[1.05, 0.0, 0.1, 0.0, 0.03, 0.0]])
    u = np.array([[0.5, 0.0]])
    for call in (lambda: m.step_batch(y, u, 0.04, None, substeps),
                 lambda: m.step_scalar(tuple(y[0]), tuple(u[0]), 0.04, (0, 0, 0), substeps),
                 lambda: m.step_scalar_python(tuple(y[0]), tuple(u[0]), 0.04, (0, 0, 0),
                                              substeps)):
        with pytest.raises(ValueError, match=r"substeps must be an integer in \[1, 1000000\]"):
            call()


# -- max_episode_steps --------------------------------------------------------------------
def _lqr_episodes(env, n: int = 2) -> tuple[int, list[int]]:
    ok, lengths = 0, []
    ctl = make_controller("lqr", env)
    for s in range(n):
        ctl.reset()
        obs, _ = env.reset(seed=s, options={"gust_level": "none"})
        k = 0
        while True:
            a, _ = ctl.predict(obs)
            obs, _, term, trunc, info = env.step(a)
            k += 1
            if term or trunc:
                break
        ok += bool(info["success"])
        lengths.append(k)
    return ok, lengths


@pytest.mark.parametrize("steps", [300, 700])  # shorter and longer than the default 600
def test_max_episode_steps_is_mapped_to_episode_steps(steps):
    env = gym.make("WIGHeight-v0", max_episode_steps=steps)
    assert _lqr_episodes(env) == (2, [steps, steps])  # LQR succeeds in calm air
    assert env.unwrapped.setup.episode_steps == steps
    assert env.spec.max_episode_steps == steps and env.spec.kwargs["episode_steps"] == steps
    again = gym.make(env.spec)  # the recorded spec rebuilds the same env
    again.reset(seed=0)
    assert again.unwrapped.setup.episode_steps == steps


def test_max_episode_steps_equal_to_episode_steps_is_accepted():
    env = gym.make("WIGHeight-v0", max_episode_steps=300, episode_steps=300)
    assert _lqr_episodes(env, 1) == (1, [300])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"max_episode_steps": 300, "episode_steps": 400},
     r"max_episode_steps=300 and episode_steps=400 disagree"),
    ({"max_episode_steps": 2_000_000}, r"max_episode_steps .* must be an integer in \[1, "),
])
def test_conflicting_or_out_of_range_time_limits_are_rejected(kwargs, match):
    env = gym.make("WIGHeight-v0", **kwargs)
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0)


def test_a_hand_made_time_limit_that_differs_is_rejected():
    with pytest.raises(ValueError, match=r"TimeLimit of max_episode_steps=300 .* "
                                         r"episode_steps=600"):
        TimeLimit(WIGHeightEnv(), 300).reset(seed=0)
    TimeLimit(WIGHeightEnv(episode_steps=300), 300).reset(seed=0)  # agreeing is fine


def test_vector_env_maps_max_episode_steps():
    venv = gym.make_vec("WIGHeight-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        max_episode_steps=50, gust_level="none")
    assert venv.unwrapped.setup.episode_steps == 50
    venv.reset(seed=0)
    for _ in range(49):
        _, _, _, trunc, _ = venv.step(np.zeros((2, 2)))
    _, _, _, trunc, _ = venv.step(np.zeros((2, 2)))
    assert trunc.all()
    with pytest.raises(ValueError, match="disagree"):
        gym.make_vec("WIGHeight-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     max_episode_steps=50, episode_steps=60)
    sync = gym.make_vec("WIGHeight-v0", num_envs=2, vectorization_mode="sync",
                        max_episode_steps=50)
    sync.reset(seed=0)
    assert all(e.unwrapped.setup.episode_steps == 50 for e in sync.envs)
