"""The native vector env and the SB3 adapter: bit-identical to N single envs."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.envs.vector import WIGVectorEnv

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
N = 4


def make_vec(env_id, n=N, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def assert_info_row(vinfo, i, info):
    for k, v in info.items():
        assert vinfo["_" + k][i], k
        got = vinfo[k][i]
        assert got == v, (k, got, v)


def test_make_vec_is_native():
    venv = make_vec("WIGHeight-v0")
    assert isinstance(venv, VectorEnv) and isinstance(venv.unwrapped, WIGVectorEnv)
    assert not isinstance(venv, gym.vector.SyncVectorEnv)
    assert venv.observation_space.shape == (N, 10)
    assert venv.action_space.shape == (N, 2)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert make_vec("WIGThrustAltitude-v0").action_space.shape == (N, 1)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("level", ["none", "severe"])
def test_next_step_autoreset_is_bit_identical_to_single_envs(env_id, level):
    venv = make_vec(env_id, gust_level=level)
    singles = [gym.make(env_id, gust_level=level) for _ in range(N)]
    obs, vinfo = venv.reset(seed=7)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=7 + i)
        assert np.array_equal(obs[i], o)
        assert_info_row(vinfo, i, info)
    rng = np.random.default_rng(0)
    done = [False] * N
    resets = 0
    for _ in range(250):
        acts = rng.uniform(-1.2, 1.2, venv.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, vinfo = venv.step(acts)
        for i, env in enumerate(singles):
            if done[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, info = env.step(acts[i])
            done[i] = te or tr
            assert np.array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            assert_info_row(vinfo, i, info)
    assert resets > 0


@pytest.mark.parametrize("env_id", IDS)
def test_same_step_autoreset_is_bit_identical_to_single_envs(env_id):
    venv = make_vec(env_id, gust_level="moderate", autoreset_mode="same_step")
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    singles = [gym.make(env_id, gust_level="moderate") for _ in range(N)]
    venv.reset(seed=[3, 30, 300, 3000])
    for env, s in zip(singles, [3, 30, 300, 3000], strict=True):
        env.reset(seed=s)
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(200):
        acts = rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, vinfo = venv.step(acts)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(acts[i])
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            if te or tr:
                ended += 1
                assert vinfo["_final_obs"][i]
                assert np.array_equal(vinfo["final_obs"][i], o)
                assert_info_row(vinfo["final_info"], i, info)
                o, info = env.reset()
            else:
                assert not vinfo.get("_final_obs", np.zeros(N, bool))[i]
            assert np.array_equal(obs[i], o)
            assert_info_row(vinfo, i, info)
    assert ended > 0


def test_reset_options_apply_to_every_env():
    opts = {"gust_level": "light", "target_height_c": 1.1,
            "gust": {"kind": "triangular", "amplitude_mps": 2.0, "half_width_m": 10.0,
                     "start_s": 0.5}}
    venv = make_vec("WIGHeight-v0", gust_level="none")
    singles = [gym.make("WIGHeight-v0", gust_level="none") for _ in range(N)]
    obs, _ = venv.reset(seed=5, options=opts)
    for i, env in enumerate(singles):
        assert np.array_equal(obs[i], env.reset(seed=5 + i, options=opts)[0])
    acts = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(30):
        obs, rew, _, _, vinfo = venv.step(acts)
        for i, env in enumerate(singles):
            o, r, _, _, info = env.step(acts[i])
            assert np.array_equal(obs[i], o) and rew[i] == r
            assert vinfo["gust_w_mps"][i] == info["gust_w_mps"]


def test_disabled_autoreset_and_reset_mask():
    venv = make_vec("WIGHeight-v0", autoreset_mode="disabled", gust_level="none",
                    episode_steps=5)
    single = gym.make("WIGHeight-v0", gust_level="none", episode_steps=5)
    obs0, _ = venv.reset(seed=1)
    acts = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(5):
        _, _, _, trunc, _ = venv.step(acts)
    assert trunc.all()
    mask = np.array([False, True, False, False])
    obs, _ = venv.reset(options={"reset_mask": mask})
    single.reset(seed=2)
    for _ in range(5):
        single.step(acts[1])
    assert np.array_equal(obs[1], single.reset()[0])  # env 1's own generator continued
    assert np.array_equal(obs[0], obs0[0]) is False  # env 0 was not reset: it flew on
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.zeros(N, bool)})


def test_int_seed_is_seed_plus_index():
    a, _ = make_vec("WIGFlare-v0").reset(seed=10)
    b, _ = make_vec("WIGFlare-v0").reset(seed=[10, 11, 12, 13])
    assert np.array_equal(a, b)
    assert not np.array_equal(a[0], a[1])


def test_vector_rejects_bad_actions():
    venv = make_vec("WIGHeight-v0")
    venv.reset(seed=0)
    acts = np.zeros((N, 2), np.float32)
    acts[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        venv.step(acts)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((N, 3), np.float32))
    with pytest.raises(ValueError, match="num_envs"):
        make_vec("WIGHeight-v0", n=0)


def test_vector_infos_have_masks():
    venv = make_vec("WIGFlare-v0")
    _, info = venv.reset(seed=0)
    for k in ("height_m", "gust_w_mps", "success", "captured", "capture_sink_mps"):
        assert info[k].shape == (N,) and info["_" + k].all()


def test_vector_pickle_and_deepcopy():
    venv = make_vec("WIGHeight-v0", gust_level="severe").unwrapped
    venv.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (N, 2)).astype(np.float32))
    twins = [pickle.loads(pickle.dumps(venv)), copy.deepcopy(venv)]
    acts = [rng.uniform(-1, 1, (N, 2)).astype(np.float32) for _ in range(60)]
    ref = [venv.step(a)[:4] for a in acts]
    for twin in twins:
        for a, (o, r, t, u) in zip(acts, ref, strict=True):
            o2, r2, t2, u2, _ = twin.step(a)
            assert np.array_equal(o, o2) and np.array_equal(r, r2)
            assert np.array_equal(t, t2) and np.array_equal(u, u2)


# -- SB3 adapter -------------------------------------------------------------------------------


def test_sb3_adapter_matches_single_envs():
    from wig_gym.sb3 import WIGVecEnv

    venv = WIGVecEnv("WIGThrustAltitude-v0", num_envs=3, gust_level="light", episode_steps=40)
    venv.seed(21)
    obs = venv.reset()
    singles = [gym.make("WIGThrustAltitude-v0", gust_level="light", episode_steps=40)
               for _ in range(3)]
    for i, env in enumerate(singles):
        assert np.array_equal(obs[i], env.reset(seed=21 + i)[0])
    rng = np.random.default_rng(3)
    ended = truncated = 0
    for _ in range(120):
        acts = rng.uniform(-0.3, 0.3, (3, 1)).astype(np.float32)
        obs, rew, dones, infos = venv.step(acts)
        assert rew.dtype == np.float32 and dones.dtype == bool and len(infos) == 3
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(acts[i])
            assert rew[i] == np.float32(r) and dones[i] == (te or tr)
            if te or tr:
                ended += 1
                truncated += int(tr and not te)
                assert np.array_equal(infos[i]["terminal_observation"], o)
                assert infos[i]["TimeLimit.truncated"] == (tr and not te)
                assert infos[i]["is_success"] == info["success"]
                o, _ = env.reset()
            else:
                assert "terminal_observation" not in infos[i]
            assert np.array_equal(obs[i], o)
    assert ended > 0 and truncated > 0
    with pytest.raises(ValueError, match="env_id"):
        WIGVecEnv("CartPole-v1")


def test_sb3_ppo_trains_on_the_adapter():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from wig_gym.sb3 import WIGVecEnv

    venv = VecMonitor(WIGVecEnv("wig_gym:WIGHeight-v0", num_envs=4))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256
    assert venv.get_attr("render_mode") == [None] * 4
