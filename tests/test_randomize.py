"""Per-episode vehicle randomisation (``randomize=``): seeded, reported, off by default,
leaving each seed's draws unchanged, bit-identical single and vector, checked inputs, and
acting on the dynamics."""

from __future__ import annotations

import copy
import inspect
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.envs import engine as _engine
from wig_gym.envs.engine import RANDOMIZE_KEYS, craft_params
from wig_gym.envs.single import WIGHeightEnv
from wig_gym.envs.vector import WIGHeightVectorEnv
from wig_gym.physics import X113, VehicleParams
from wig_gym.physics import dynamics as _dyn
from wig_gym.physics.marine import MARINE_SWITCH_C

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
ALL = {"mu": 0.3, "iy_over_c": 0.3, "cm_alpha": 0.3}
N = 4


def make(env_id="WIGHeight-v0", **kw):
    return gym.make(env_id, **kw)


def make_vec(env_id="WIGHeight-v0", n=N, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def trim_action(env, info):
    """The action that holds the reset's trim controls."""
    p = env.unwrapped.params
    a = [2.0 * info["throttle"] - 1.0]
    if env.action_space.shape[0] == 2:
        a.append(math.radians(info["elevator_deg"]) / p.elevator_limit)
    return np.array(a, dtype=np.float32)


def rollout(env, seed, steps, actions_seed=0):
    """``[(obs, reward, terminated, truncated, info)]`` of a reset and ``steps`` random
    actions (stopping at the episode's end)."""
    o, info = env.reset(seed=seed)
    out = [(o, 0.0, False, False, info)]
    rng = np.random.default_rng(actions_seed)
    for _ in range(steps):
        o, r, te, tr, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape)
                                      .astype(np.float32))
        out.append((o, r, te, tr, info))
        if te or tr:
            break
    return out


def without(info, key="randomized"):
    return {k: v for k, v in info.items() if k != key}


def assert_same_rollout(a, b, compare_randomized=False):
    assert len(a) == len(b)
    for (o, r, te, tr, i), (o2, r2, te2, tr2, i2) in zip(a, b, strict=True):
        assert np.array_equal(o, o2)
        assert r == r2 and te == te2 and tr == tr2
        if compare_randomized:
            assert i == i2
        else:
            assert without(i) == without(i2)


# -- off by default ----------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_off_by_default_no_info_key_and_episodes_identical_to_an_env_without_the_keyword(
        env_id):
    default, explicit = make(env_id), make(env_id, randomize=None)
    a, b = rollout(default, 3, 120), rollout(explicit, 3, 120)
    assert_same_rollout(a, b, compare_randomized=True)
    assert all("randomized" not in step[4] for step in a + b)
    assert default.unwrapped.engine.randomize is None
    venv = make_vec(env_id)
    _, vinfo = venv.reset(seed=0)
    _, *_, vinfo2 = venv.step(np.zeros(venv.action_space.shape, np.float32))
    assert "randomized" not in vinfo and "randomized" not in vinfo2


def test_the_keyword_is_in_the_signatures_with_default_none():
    for cls in (WIGHeightEnv, WIGHeightVectorEnv):
        q = inspect.signature(cls).parameters["randomize"]
        assert q.default is None and q.kind is inspect.Parameter.KEYWORD_ONLY


@pytest.mark.parametrize("env_id", IDS)
def test_zero_widths_reproduce_the_default_episode_bit_for_bit(env_id):
    # The randomised path (craft rows, craft setup, own trims) with every factor exactly
    # 1 gives the nominal vehicle's episode: the default conditions (wind, sea,
    # turbulence), so every per-episode draw is exercised.
    zero = make(env_id, randomize=dict.fromkeys(RANDOMIZE_KEYS, 0.0))
    a, b = rollout(zero, 5, 200), rollout(make(env_id), 5, 200)
    assert_same_rollout(a, b)
    assert all(step[4]["randomized"] == dict.fromkeys(RANDOMIZE_KEYS, 1.0) for step in a)


# -- seeded, reported, in range ---------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_same_seed_gives_the_same_factors_and_an_identical_episode(env_id):
    a = rollout(make(env_id, randomize=ALL), 11, 150)
    b = rollout(make(env_id, randomize=ALL), 11, 150)
    assert_same_rollout(a, b, compare_randomized=True)
    env = make(env_id, randomize=ALL)
    first = env.reset(seed=11)[1]["randomized"]
    for _ in range(3):
        env.reset()
    assert env.reset(seed=11)[1]["randomized"] == first == a[0][4]["randomized"]


def test_reported_in_info_at_reset_and_every_step():
    env = make(randomize={"mu": 0.2, "cm_alpha": 0.1})
    _, info = env.reset(seed=2)
    f = info["randomized"]
    assert list(f) == ["mu", "cm_alpha"]  # only the keys asked for
    assert all(isinstance(x, float) for x in f.values())
    f["mu"] = -1.0  # the caller's copy
    a = trim_action(env, info)
    for _ in range(20):
        *_, info = env.step(a)
        assert info["randomized"] == {k: v for k, v in
                                      env.unwrapped.engine.factors.items()}
        assert info["randomized"]["mu"] != -1.0
    assert info["randomized"] == env.reset(seed=2)[1]["randomized"]


def test_factors_lie_in_range_and_vary_across_episodes():
    widths = {"mu": 0.1, "iy_over_c": 0.3, "cm_alpha": 0.5}
    env = make(gust_level="none", randomize=widths)
    env.reset(seed=0)
    draws = np.array([[env.reset()[1]["randomized"][k] for k in RANDOMIZE_KEYS]
                      for _ in range(400)])
    w = np.array([widths[k] for k in RANDOMIZE_KEYS])
    assert (draws >= 1.0 - w).all() and (draws <= 1.0 + w).all()
    assert len({tuple(r) for r in draws}) == len(draws)
    # Uniform on [1 - w, 1 + w]: mean 1, standard deviation w / sqrt(3).
    assert np.allclose(draws.mean(axis=0), 1.0, atol=0.06 * w.max())
    assert np.allclose(draws.std(axis=0), w / math.sqrt(3.0), rtol=0.15)
    # Successive episodes are independent (no overlap of their factor streams, although
    # without turbulence an episode advances the env's stream by two draws only).
    for j in range(3):
        assert abs(np.corrcoef(draws[:-1, j], draws[1:, (j + 1) % 3])[0, 1]) < 0.2


def test_different_seeds_give_different_factors():
    env = make(randomize=ALL)
    seen = {tuple(env.reset(seed=s)[1]["randomized"].values()) for s in range(60)}
    assert len(seen) == 60


def test_a_key_s_factor_does_not_depend_on_the_other_keys():
    one = make(randomize={"iy_over_c": 0.3}).reset(seed=8)[1]["randomized"]
    both = make(randomize=ALL).reset(seed=8)[1]["randomized"]
    assert one["iy_over_c"] == both["iy_over_c"]


# -- each seed's draws unchanged -------------------------------------------------------------


def first_observations(env_id, widths, seeds=range(12), **kw):
    """``[(obs, info with, obs, info without randomisation)]`` at reset per seed."""
    on, off = make(env_id, randomize=widths, **kw), make(env_id, **kw)
    out = []
    for s in seeds:
        o, i = on.reset(seed=s)
        o0, i0 = off.reset(seed=s)
        out.append((o, i, o0, i0))
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_first_observation_unchanged_against_randomize_off(env_id):
    # In the default conditions (wind, sea, marine turbulence): the inertia and the
    # pitch stiffness leave the trim and every reset value as they are.
    for o, i, o0, i0 in first_observations(env_id, {"iy_over_c": 0.5, "cm_alpha": 0.5}):
        assert np.array_equal(o, o0)
        assert without(i) == i0


@pytest.mark.parametrize("env_id", ["WIGHeight-v0", "WIGThrustAltitude-v0"])
def test_first_observation_unchanged_with_the_mass_randomised_too(env_id):
    # Level starts in calm air over an irregular sea: start height, command, sea and trim
    # (C_L0 at the same v / v_n) are the same whatever the craft's mass.
    for o, i, o0, i0 in first_observations(env_id, ALL, gust_level="none",
                                           significant_wave_height_m=1.5):
        assert np.array_equal(o, o0)
        # (In metres to the last bits: the chord s_n / mu is recomputed for the craft.)
        for k in ("target_height_m", "surface_elevation_m", "height_m"):
            assert i[k] == pytest.approx(i0[k], rel=1e-14, abs=0.0), k
        assert i["surface_elevation_m"] != 0.0


def test_first_observation_in_turbulence_differs_only_in_the_air_data():
    # With the default rung's wind, sea and turbulence the first gust is the same in m/s
    # (the same noise, the nominal filter), but the craft of another mass flies at
    # another speed: the gust angle w/V (obs 6) and the relative airspeed error with the
    # headwind gust (obs 2) differ, everything else is the same.
    rows = first_observations("WIGHeight-v0", ALL)
    same = [0, 1, 3, 4, 5, 7, 8, 9]
    for o, i, o0, i0 in rows:
        assert np.array_equal(o[same], o0[same])
        assert i["gust_w_mps"] == i0["gust_w_mps"] and i["gust_u_mps"] == i0["gust_u_mps"]
        assert i["target_height_m"] == pytest.approx(i0["target_height_m"], rel=1e-14)
    assert any(not np.array_equal(o, o0) for o, _, o0, _ in rows)


def _factors_from_the_env_stream(rng, widths):
    """A wrong draw_factors: from the env's own generator (its stream moves on)."""
    u = rng.random(len(RANDOMIZE_KEYS)).tolist()
    return {k: (1.0 - widths[k]) + 2.0 * widths[k] * x
            for k, x in zip(RANDOMIZE_KEYS, u, strict=True) if k in widths}


def test_the_first_observation_check_fails_if_the_factors_came_from_the_env_stream(
        monkeypatch):
    # The check above is sensitive: drawing the factors from the env's generator shifts
    # every later draw (start, command, noise, sea), and the first observations differ.
    monkeypatch.setattr(_engine, "draw_factors", _factors_from_the_env_stream)
    rows = first_observations("WIGHeight-v0", {"iy_over_c": 0.5, "cm_alpha": 0.5})
    assert sum(not np.array_equal(o, o0) for o, _, o0, _ in rows) == len(rows)


def gust_sequences(env_id, widths, seed, steps=50, **kw):
    """``(gusts on, gusts off, heights on, heights off)`` over ``steps`` steps of the
    nominal trim's fixed action (to the first end of either episode)."""
    on, off = make(env_id, randomize=widths, **kw), make(env_id, **kw)
    _, i = on.reset(seed=seed)
    _, i0 = off.reset(seed=seed)
    a = trim_action(off, i0)
    g, g0, h, h0 = [], [], [], []
    for _ in range(steps):
        _, _, te, tr, i = on.step(a)
        _, _, te0, tr0, i0 = off.step(a)
        g.append((i["gust_w_mps"], i["gust_u_mps"]))
        g0.append((i0["gust_w_mps"], i0["gust_u_mps"]))
        h.append(_height_c(on))
        h0.append(_height_c(off))
        if te or tr or te0 or tr0:
            break
    return g, g0, h, h0


def _height_c(env):
    """The height ``mu z`` (chords) the turbulence update used, as the step computes it."""
    eng = env.unwrapped.engine
    return eng.params.view().mu * eng.state.as_dict()["z"]


@pytest.mark.parametrize("env_id", ["WIGHeight-v0", "WIGFlare-v0"])
@pytest.mark.parametrize("level", ["moderate", "severe"])
def test_gust_sequence_unchanged_against_randomize_off(env_id, level):
    # MIL-F-8785C's filter does not depend on the height: the gusts are the noise through
    # the nominal filter, whichever craft flies in them.
    n = 0
    for seed in range(4):
        g, g0, _, _ = gust_sequences(env_id, ALL, seed, gust_level=level,
                                     turbulence_model="mil-f-8785c")
        assert g == g0
        assert any(x != (0.0, 0.0) for x in g)
        n += len(g)
    assert n >= 120


def test_marine_gusts_unchanged_while_both_crafts_are_at_the_same_grid_height():
    # The marine filter is the one of the grid height the craft is at: the gusts are the
    # same until the two crafts' heights first fall on two sides of a switch height.
    compared = split = 0
    for seed in range(8):
        # moderate: the rung this was measured at (the default rung changes with releases)
        g, g0, h, h0 = gust_sequences("WIGHeight-v0", ALL, seed, gust_level="moderate")
        for k in range(len(g)):
            if (np.searchsorted(MARINE_SWITCH_C, h[k], side="right")
                    != np.searchsorted(MARINE_SWITCH_C, h0[k], side="right")):
                split += 1
                break
            assert g[k] == g0[k]
            compared += 1
    assert compared >= 150 and split >= 1


# -- the vector env ---------------------------------------------------------------------------


def assert_info_row(vinfo, i, info):
    for k, v in info.items():
        assert vinfo["_" + k][i], k
        if isinstance(v, dict):
            for kk, x in v.items():
                assert vinfo[k]["_" + kk][i] and vinfo[k][kk][i] == x, (k, kk)
        else:
            assert vinfo[k][i] == v, k


@pytest.mark.parametrize("env_id", IDS)
def test_vector_is_bit_identical_to_single_envs_with_randomisation_next_step(env_id):
    kw = {"gust_level": "severe", "randomize": ALL, "episode_steps": 60}
    venv = make_vec(env_id, **kw)
    singles = [make(env_id, **kw) for _ in range(N)]
    obs, vinfo = venv.reset(seed=7)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=7 + i)
        assert np.array_equal(obs[i], o)
        assert_info_row(vinfo, i, info)
    rng = np.random.default_rng(0)
    done = [False] * N
    resets = 0
    for _ in range(200):
        acts = rng.uniform(-1.0, 1.0, venv.action_space.shape).astype(np.float32)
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
    assert resets >= N
    assert len(set(vinfo["randomized"]["mu"].tolist())) == N


@pytest.mark.parametrize("env_id", IDS)
def test_vector_is_bit_identical_to_single_envs_with_randomisation_same_step(env_id):
    kw = {"gust_level": "moderate", "randomize": ALL, "episode_steps": 50}
    venv = make_vec(env_id, autoreset_mode="same_step", **kw)
    singles = [make(env_id, **kw) for _ in range(N)]
    seeds = [3, 30, 300, 3000]
    venv.reset(seed=seeds)
    for env, s in zip(singles, seeds, strict=True):
        env.reset(seed=s)
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(160):
        acts = rng.uniform(-1.0, 1.0, venv.action_space.shape).astype(np.float32)
        obs, rew, term, trunc, vinfo = venv.step(acts)
        for i, env in enumerate(singles):
            o, r, te, tr, info = env.step(acts[i])
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            if te or tr:
                ended += 1
                assert np.array_equal(vinfo["final_obs"][i], o)
                assert_info_row(vinfo["final_info"], i, info)
                o, info = env.reset()
            assert np.array_equal(obs[i], o)
            assert_info_row(vinfo, i, info)
    assert ended >= N


def test_vector_reset_with_options_and_reset_mask_matches_single_envs():
    kw = {"gust_level": "light", "randomize": ALL, "episode_steps": 5}
    venv = make_vec(autoreset_mode="disabled", **kw)
    singles = [make(**kw) for _ in range(N)]
    opts = {"target_height_c": 1.1, "significant_wave_height_m": 1.0}
    obs, vinfo = venv.reset(seed=5, options=opts)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=5 + i, options=opts)
        assert np.array_equal(obs[i], o)
        assert_info_row(vinfo, i, info)
    acts = np.zeros(venv.action_space.shape, np.float32)
    for _ in range(5):
        venv.step(acts)
        for i, env in enumerate(singles):
            env.step(acts[i])
    mask = np.array([False, True, False, True])
    obs, vinfo = venv.reset(options={"reset_mask": mask})
    for i in np.flatnonzero(mask):
        o, info = singles[i].reset()
        assert np.array_equal(obs[i], o)
        assert_info_row(vinfo, i, info)


# -- bad inputs ------------------------------------------------------------------------------


@pytest.mark.parametrize("bad, match", [
    ({"mu": 0.6}, r"randomize\['mu'\].*\[0, 0\.5\]"),
    ({"mu": -0.01}, r"randomize\['mu'\].*\[0, 0\.5\]"),
    ({"iy_over_c": math.nan}, r"randomize\['iy_over_c'\].*finite.*\[0, 0\.5\]"),
    ({"cm_alpha": math.inf}, r"randomize\['cm_alpha'\].*\[0, 0\.5\]"),
    ({"mu": True}, r"randomize\['mu'\]"),
    ({"mu": "0.1"}, r"randomize\['mu'\]"),
    ({"mu": None}, r"randomize\['mu'\]"),
    ({"mass": 0.1}, r"unknown keys \['mass'\].*\('mu', 'iy_over_c', 'cm_alpha'\)"),
    ({"mu": 0.1, 3: 0.1}, r"unknown keys \[3\].*allowed keys"),
    (0.1, r"randomize must be None or a dict"),
    ([("mu", 0.1)], r"randomize must be None or a dict"),
    ("mu", r"randomize must be None or a dict"),
])
def test_bad_inputs_give_value_error_and_leave_the_env_usable(bad, match):
    env = make(randomize={"mu": 0.2})
    before = rollout(env, 4, 30)
    kept = copy.deepcopy(bad)
    with pytest.raises(ValueError, match=match):
        WIGHeightEnv(randomize=bad)
    with pytest.raises(ValueError, match=match):
        make(randomize=bad)
    with pytest.raises(ValueError, match=match):
        make_vec(randomize=bad)
    assert repr(bad) == repr(kept)  # the caller's value is left as it was
    assert_same_rollout(rollout(env, 4, 30), before, compare_randomized=True)
    assert_same_rollout(rollout(make(randomize={"mu": 0.2}), 4, 30), before,
                        compare_randomized=True)


def test_a_range_whose_corner_is_no_valid_vehicle_is_refused_at_construction():
    light = VehicleParams(mu=6.0, wing_loading=336.0 * 6.0 / 30.0)
    make(params=light, gust_level="none")  # the nominal craft is fine
    with pytest.raises(ValueError, match=r"randomize: the craft at the corner .*mu"):
        make(params=light, gust_level="none", randomize={"mu": 0.5})


# -- what the factors do ----------------------------------------------------------------------


def _seed_with_factor(widths, key, far, env_id="WIGHeight-v0", **kw):
    """A seed whose factor of ``key`` is at least ``far`` from 1, and the env."""
    env = make(env_id, randomize=widths, **kw)
    for s in range(100):
        if abs(env.reset(seed=s)[1]["randomized"][key] - 1.0) >= far:
            return s, env
    raise AssertionError("no such seed")  # pragma: no cover


def test_a_perturbed_iy_over_c_changes_the_pitch_response():
    seed, env = _seed_with_factor({"iy_over_c": 0.5}, "iy_over_c", 0.3, gust_level="none")
    nominal = make(gust_level="none", randomize={"iy_over_c": 0.0})
    _, info = env.reset(seed=seed)
    f = info["randomized"]["iy_over_c"]
    o, info0 = nominal.reset(seed=seed)
    assert np.array_equal(env.reset(seed=seed)[0], o)  # the same trimmed start
    eng = env.unwrapped.engine
    assert eng.params.view().kq == X113.mu / (X113.iy_over_c * f) ** 2
    # An elevator step from the trim: the pitch acceleration scales with 1 / i_y^2.
    a = trim_action(nominal, info0) + np.array([0.0, 0.3], np.float32)
    q = env.step(a)[4]["pitch_rate_dps"]
    q0 = nominal.step(a)[4]["pitch_rate_dps"]
    assert q != q0 and abs(q0) > 0.1
    assert q / q0 == pytest.approx(1.0 / f**2, rel=0.15)


def test_a_perturbed_cm_alpha_scales_the_pitch_stiffness():
    seed, env = _seed_with_factor({"cm_alpha": 0.5}, "cm_alpha", 0.3, gust_level="none")
    f = env.reset(seed=seed)[1]["randomized"]["cm_alpha"]
    assert env.unwrapped.engine.params.view().cma_scale == f
    nominal = make(gust_level="none", randomize={"cm_alpha": 0.0})
    o0, info0 = nominal.reset(seed=seed)
    o, _ = env.reset(seed=seed)
    assert np.array_equal(o, o0)  # the trim curve is unchanged
    # A pitch-up disturbance of alpha (the elevator pulsed, then back at the trim): the
    # craft's restoring moment per alpha is f times the nominal one.
    a = trim_action(nominal, info0)
    kick = a + np.array([0.0, -0.5], np.float32)
    env.step(kick)
    nominal.step(kick)
    out = [(env.step(a)[4]["pitch_rate_dps"], nominal.step(a)[4]["pitch_rate_dps"])
           for _ in range(15)]
    assert any(x != y for x, y in out)


@pytest.mark.parametrize("env_id", IDS)
def test_a_randomised_mass_flies_as_the_same_vehicle_built_directly(env_id):
    # Calm air, flat sea: the env with randomize gives, bit for bit, the episode of an
    # env built with the drawn vehicle as its params (every derived per-env parameter
    # recomputed by the same code; the tables are the same numbers).
    widths = {"mu": 0.3, "iy_over_c": 0.3}
    env = make(env_id, gust_level="none", randomize=widths)
    for seed in (1, 2):
        a = rollout(env, seed, 200)
        f = a[0][4]["randomized"]
        direct = make(env_id, gust_level="none", params=craft_params(X113, f))
        assert f["mu"] != 1.0 and f["iy_over_c"] != 1.0
        assert_same_rollout(a, rollout(direct, seed, 200))


def test_a_heavier_craft_trims_faster_at_the_same_start():
    seed, env = _seed_with_factor({"mu": 0.3}, "mu", 0.2, gust_level="none")
    _, info = env.reset(seed=seed)
    f = info["randomized"]["mu"]
    _, info0 = make(gust_level="none").reset(seed=seed)
    assert info["speed_mps"] == pytest.approx(info0["speed_mps"] * math.sqrt(f), rel=1e-12)
    assert info["height_m"] == pytest.approx(info0["height_m"], rel=1e-14)
    p = env.unwrapped.engine.params.view()
    assert p.mu == X113.mu * f and p.chord == pytest.approx(X113.chord, rel=1e-14)


def test_the_aero_tables_are_not_rebuilt_at_reset(monkeypatch):
    env = make(randomize=ALL)
    venv = make_vec(randomize=ALL)

    def refuse(*_a, **_k):
        raise AssertionError("the aerodynamic tables were rebuilt")

    monkeypatch.setattr(_dyn, "build_tables", refuse)
    env.reset(seed=0)
    venv.reset(seed=0)
    for _ in range(20):
        env.reset()
        venv.reset()


def test_the_delay_line_is_allocated_for_the_longest_tail_delay():
    env = make(randomize={"mu": 0.5}, gust_level="none")
    eng = env.unwrapped.engine
    nominal = make(gust_level="none").unwrapped.engine
    assert nominal.hist_len == nominal.lag_m + 2
    assert eng.hist_len > nominal.hist_len  # X113: 1.9 steps, 2.7 for the lightest craft
    assert np.shape(eng.state.hist)[-1] == eng.hist_len
    lags = set()
    for s in range(40):
        env.reset(seed=s)
        lag = eng.params.view().lag_m
        assert lag + 2 <= eng.hist_len
        lags.add(lag)
    assert lags == {1.0, 2.0}


def test_pickle_and_deepcopy_keep_the_randomised_episode():
    env = make(randomize=ALL).unwrapped
    env.reset(seed=9)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    acts = [rng.uniform(-0.5, 0.5, 2).astype(np.float32) for _ in range(40)]
    ref = [env.step(a) for a in acts]
    for twin in twins:
        for a, (o, r, _, _, i) in zip(acts, ref, strict=True):
            o2, r2, _, _, i2 = twin.step(a)
            assert np.array_equal(o, o2) and r == r2 and i == i2
