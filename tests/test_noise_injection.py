"""``reset(options={"noise": ...})``: an episode's random inputs given from outside.

The expected numbers are drawn here by hand in the order the docs state
(wig_gym/envs/noise.py), from Gymnasium's seeding of the same seed, not by the env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import wig_gym  # noqa: F401
from wig_gym.envs.constants import NOISE_BLOCK_STEPS as NB
from wig_gym.envs.noise import noise_shapes
from wig_gym.physics.surface import N_SEA

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
STEPS = 120


def seeds_numbers(env_id: str, seed: int, n_uniform: int, sea: bool, turbulence: bool,
                  rows: int, swell: bool = False) -> dict[str, np.ndarray]:
    """What ``reset(seed=seed)`` draws: the start uniforms, then (from a PCG64 seeded by
    four words of the generator jumped once) 2 x n sea uniforms, then blocks of 64 x 4
    normals."""
    rng, _ = seeding.np_random(seed)
    out = {"start": rng.random(n_uniform)}
    if sea:
        words = rng.bit_generator.jumped().random_raw(4)
        srng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(words.tolist())))
        n = N_SEA - (1 if swell else 0)
        out["sea"] = np.stack([srng.random(n), srng.random(n)])
    if turbulence:
        blocks = -(-rows // NB)
        out["turbulence"] = np.concatenate(
            [rng.standard_normal(NB * 4).reshape(NB, 4) for _ in range(blocks)])[:rows]
    return out


def n_uniform(env_id: str, steps: int = STEPS) -> int:
    """Start height and target (Height), + flight-path angle (Flare), start height and
    two per command segment of 20 s (ThrustAltitude)."""
    return {"WIGHeight-v0": 2, "WIGFlare-v0": 3,
            "WIGThrustAltitude-v0": 1 + 2 * -(-steps // 200)}[env_id]


def rollout(env, actions, **reset_kw) -> np.ndarray:
    o, info = env.reset(**reset_kw)
    out = [np.r_[o, info["clearance_m"]]]
    for a in actions:
        o, r, te, tr, info = env.step(a)
        out.append(np.r_[o, r, te, tr, info["clearance_m"], info["gust_w_mps"]])
        if te or tr:
            break
    return np.concatenate(out)


def actions_for(env, n=STEPS, seed=1):
    return np.random.default_rng(seed).uniform(-0.2, 0.2, (n, env.action_space.shape[0])
                                               ).astype(np.float32)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("rung", ["none", "moderate", "gale"])
def test_reset_with_the_numbers_a_seed_draws_is_bit_identical_to_the_seeded_reset(env_id,
                                                                                   rung):
    env = gym.make(env_id, gust_level=rung, episode_steps=STEPS)
    shapes = noise_shapes(env)
    assert shapes["start"] == (n_uniform(env_id),)
    nz = seeds_numbers(env_id, 7, n_uniform(env_id), shapes["sea"] is not None,
                       rung != "none", STEPS + 1)
    assert (shapes["turbulence"] is not None) == (rung != "none")
    if shapes["turbulence"] is not None:
        assert shapes["turbulence"] == nz["turbulence"].shape == (STEPS + 1, 4)
    acts = actions_for(env)
    a = rollout(env, acts, seed=7)
    b = rollout(env, acts, seed=7, options={"noise": nz})
    assert np.array_equal(a, b)
    # Given all of them, the numbers are the episode's whole randomness: another seed
    # plays the same episode.
    c = rollout(env, acts, seed=8, options={"noise": nz})
    assert np.array_equal(a, c)
    assert not np.array_equal(a, rollout(env, acts, seed=8))


def test_the_next_episode_after_an_injected_one_continues_the_seeds_stream():
    env = gym.make("WIGHeight-v0", gust_level="moderate", episode_steps=STEPS)
    nz = seeds_numbers("WIGHeight-v0", 3, 2, True, True, STEPS + 1)
    acts = actions_for(env)
    rollout(env, acts, seed=3)
    after_seeded = rollout(env, acts)
    rollout(env, acts, seed=3, options={"noise": nz})
    after_injected = rollout(env, acts)
    assert np.array_equal(after_seeded, after_injected)


def test_given_rows_replace_only_the_rows_they_cover():
    env = gym.make("WIGFlare-v0", gust_level="severe", episode_steps=STEPS)
    nz = seeds_numbers("WIGFlare-v0", 5, 3, True, True, STEPS + 1)
    acts = actions_for(env)
    ref = rollout(env, acts, seed=5)
    # The first 70 rows (more than a block) given, the rest from the generator.
    part = rollout(env, acts, seed=5, options={"noise": {"turbulence": nz["turbulence"][:70]}})
    assert np.array_equal(ref, part)
    # One changed row changes the gust from that step on, not before.
    z = nz["turbulence"].copy()
    z[80, 1] += 3.0
    env.reset(seed=5, options={"noise": {"turbulence": z}})
    w = [env.step(a)[4]["gust_w_mps"] for a in acts]
    env.reset(seed=5)
    w0 = [env.step(a)[4]["gust_w_mps"] for a in acts]
    first = next(i for i in range(len(w)) if w[i] != w0[i])
    assert first == 79  # row 80 sets the turbulence for the step after step 80 (index 79)


def test_given_sea_numbers_make_the_sea_they_describe():
    env = gym.make("WIGHeight-v0", gust_level="gale")
    u = np.full((2, N_SEA), 0.5)
    _, i1 = env.reset(seed=1, options={"noise": {"sea": u}})
    _, i2 = env.reset(seed=2, options={"noise": {"sea": u}})
    assert i1["surface_elevation_m"] == i2["surface_elevation_m"]
    _, i3 = env.reset(seed=1)
    assert i1["surface_elevation_m"] != i3["surface_elevation_m"]


@pytest.mark.parametrize("env_id", IDS)
def test_vector_env_takes_one_row_of_numbers_per_env(env_id):
    n, steps = 3, 70  # past the first episode's end: the autoresets draw as seeded
    seeds = [11, 12, 13]
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        gust_level="gale", episode_steps=30)
    per = [seeds_numbers(env_id, s, n_uniform(env_id, 30), True, True, 31) for s in seeds]
    nz = {k: np.stack([p[k] for p in per]) for k in per[0]}
    # The same actions in every env.
    acts = np.repeat(np.random.default_rng(2).uniform(
        -0.2, 0.2, (steps, 1, venv.single_action_space.shape[0])), n, axis=1).astype(np.float32)

    def run(**kw):
        o, _ = venv.reset(**kw)
        out = [o]
        for a in acts:
            o, r, te, tr, _ = venv.step(a)
            out += [o, r[:, None], te[:, None], tr[:, None]]
        return np.concatenate([x.reshape(n, -1) for x in out], axis=1)

    ref = run(seed=seeds)
    assert np.array_equal(ref, run(seed=seeds, options={"noise": nz}))
    # Env 1 given env 0's numbers plays env 0's first episode.
    swapped = {k: v[[0, 0, 2]] for k, v in nz.items()}
    got = run(seed=seeds, options={"noise": swapped})
    d = venv.single_observation_space.shape[0]
    ends = ref[0, d:].reshape(steps, d + 3)
    k = int(np.flatnonzero(ends[:, d + 1] + ends[:, d + 2])[0]) + 1  # env 0's first episode
    first = d + k * (d + 3)  # its reset and its steps
    assert np.array_equal(got[1, :first], ref[0, :first])
    assert not np.array_equal(got[1, :first], ref[1, :first])
    assert np.array_equal(got[[0, 2]], ref[[0, 2]])
    venv.close()


BAD = [
    ({"turbulence": np.zeros((5, 3))}, r"options\['noise'\]\['turbulence'\] must have shape"),
    ({"turbulence": np.full((5, 4), np.nan)}, "finite"),
    ({"turbulence": [["a", "b", "c", "d"]]}, "real numbers"),
    ({"start": [0.5]}, r"options\['noise'\]\['start'\] must have shape \(2,\)"),
    ({"start": [0.5, 1.0]}, r"uniforms in \[0, 1\)"),
    ({"sea": np.full((2, N_SEA), -0.1)}, r"uniforms in \[0, 1\)"),
    ({"sea": np.zeros((2, 3))}, r"must have shape \(2, 32\)"),
    ({"wind": 1.0}, "unknown keys"),
    ([1, 2], "must be a dict"),
]


@pytest.mark.parametrize(("noise", "match"), BAD)
def test_bad_noise_is_a_value_error_naming_it_and_leaves_the_env_as_it_was(noise, match):
    env = gym.make("WIGHeight-v0", gust_level="gale", episode_steps=STEPS)
    acts = actions_for(env, 20)
    env.reset(seed=4)
    state = env.unwrapped.np_random.bit_generator.state
    with pytest.raises(ValueError, match=match):
        env.reset(options={"noise": noise})
    assert env.unwrapped.np_random.bit_generator.state == state
    # The episode in progress goes on.
    env.step(acts[0])


def test_noise_the_episode_cannot_use_is_an_error():
    calm = gym.make("WIGHeight-v0", gust_level="none")
    with pytest.raises(ValueError, match="no turbulence"):
        calm.reset(seed=0, options={"noise": {"turbulence": np.zeros((3, 4))}})
    with pytest.raises(ValueError, match="sea is flat"):
        calm.reset(seed=0, options={"noise": {"sea": np.zeros((2, N_SEA))}})


def test_vector_noise_needs_a_leading_axis_of_num_envs():
    venv = gym.make_vec("WIGHeight-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=r"leading axis of num_envs = 2"):
        venv.reset(seed=0, options={"noise": {"turbulence": np.zeros((3, 5, 4))}})
    venv.close()
