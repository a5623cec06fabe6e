"""The sea in the envs: the surface the craft meets, contact on crests, exact vanishing."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils import seeding

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.envs import constants as C
from wig_gym.envs.conditions import LEGACY_0_1
from wig_gym.envs.vector import WIGHeightVectorEnv
from wig_gym.physics import dynamics as D
from wig_gym.physics import sea, surface
from wig_gym.physics.backend import FLOAT
from wig_gym.physics.surface import N_SEA

SEA = {"significant_wave_height_m": 0.5, "peak_period_s": 3.5}


def _trim_action(env):
    d = env.engine.state.as_dict()
    a = np.array([2 * d["throttle"] - 1, d["elevator"] / env.params.elevator_limit])
    return a[:env.task.action_dim]


@pytest.mark.parametrize("wind", [0.0, 8.0])
def test_surface_under_the_cg_is_the_sea_at_the_crafts_position(wind):
    """info['surface_elevation_m'] equals the numpy reference sea.elevation at the
    craft's own downrange position and time, with the components the episode drew
    (a PCG64 seeded through a SeedSequence by four words of the episode's generator
    jumped once, after its start draws)."""
    seed = 11
    env = gym.make("WIGHeight-v0", gust_level="none", wind_speed_mps=wind, **SEA).unwrapped
    _, info = env.reset(seed=seed)
    rng, _ = seeding.np_random(seed)
    rng.random(env.task.n_uniform)
    words = rng.bit_generator.jumped().random_raw(4).tolist()
    sea_rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(words)))
    comps = sea.sea_components(0.5, 3.5, sea_rng, n=N_SEA, direction=-1)
    a = _trim_action(env)
    worst = 0.0
    for _ in range(200):
        want = float(sea.elevation(comps, info["downrange_m"], info["t_s"]))
        worst = max(worst, abs(info["surface_elevation_m"] - want))
        assert info["height_above_surface_m"] == pytest.approx(
            info["height_m"] - info["surface_elevation_m"], abs=1e-12)
        obs, _, term, _, info = env.step(a)
        assert obs[1] == np.float32(info["height_above_surface_m"] / env.params.chord - 1.0)
        assert not term
    assert worst < 1e-9


def test_swell_crest_contact_that_the_mean_height_clears():
    env = gym.make("WIGHeight-v0", gust_level="none", swell_height_m=1.0,
                   swell_period_s=6.0).unwrapped
    _, info = env.reset(seed=0, options={"initial_height_c": 0.3, "target_height_c": 0.3})
    assert info["clearance_m"] > 0.5  # starts over a trough
    a = _trim_action(env)
    for _ in range(200):
        _, _, term, _, info = env.step(a)
        if term:
            break
    assert term and info["surface_contact"]
    p = env.params
    msl = D.clearance(FLOAT, info["height_m"] / p.chord, math.radians(info["pitch_deg"]),
                      env.setup.te_c, env.setup.nose_c) * p.chord
    assert msl > 0.3  # the lowest point is 0.3 m above mean sea level: a crest hit it
    # the same flight over a flat sea does not touch down
    flat = gym.make("WIGHeight-v0", gust_level="none").unwrapped
    flat.reset(seed=0, options={"initial_height_c": 0.3, "target_height_c": 0.3})
    for _ in range(200):
        _, _, term, _, _ = flat.step(a)
        assert not term


def test_sea_terms_vanish_exactly_with_zero_amplitudes():
    """sea_on = 1 with all amplitudes 0: every step is the flat sea's, bit for bit."""
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (150, 2))
    runs = []
    for on in (False, True):
        env = gym.make("WIGHeight-v0", gust_level="light", **LEGACY_0_1).unwrapped
        env.reset(seed=4)
        if on:
            env.engine.params.set({"sea_on": 1.0, "sea_k0": 1.0, "sea_w0": 2.0})
        runs.append([env.step(a)[0].tobytes() for a in acts])
    assert runs[0] == runs[1]


def test_switching_the_sea_on_leaves_the_start_and_the_turbulence_unchanged():
    # MIL-F-8785C's filter does not depend on the height (the marine one does, so there
    # a sea that moves the craft across a grid height changes the gust by physics).
    out = []
    for kw in ({}, SEA):
        env = gym.make("WIGHeight-v0", gust_level="moderate", turbulence_model="mil-f-8785c",
                       **kw).unwrapped
        _, info = env.reset(seed=9)
        rec = [(info["height_m"], info["speed_mps"], info["gust_w_mps"])]
        for _ in range(100):
            _, _, _, _, info = env.step(np.zeros(2))
            rec.append(info["gust_w_mps"])
        out.append(rec)
    assert out[0] == out[1]


def test_single_and_vector_envs_agree_bit_for_bit_in_wind_and_waves():
    kw = {"gust_level": "light", "wind_speed_mps": 7.0, **SEA}
    vec = WIGHeightVectorEnv(3, **kw)
    single = gym.make("WIGHeight-v0", **kw).unwrapped
    ov, _ = vec.reset(seed=[1, 2, 3])
    o1, _ = single.reset(seed=2)
    assert np.array_equal(ov[1], o1)
    rng = np.random.default_rng(1)
    for _ in range(120):
        a = rng.uniform(-1, 1, (3, 2))
        ov, _, term, trunc, _ = vec.step(a)
        o1, _, t1, _, _ = single.step(a[1])
        assert np.array_equal(ov[1], o1)
        if t1 or term[1] or trunc[1]:
            break


_DIGEST = """
import hashlib, numpy as np, gymnasium as gym, wig_gym
from wig_gym.envs.vector import WIGHeightVectorEnv
h = hashlib.sha256()
kw = dict(gust_level="light", wind_speed_mps=7.0, significant_wave_height_m=0.5,
          peak_period_s=3.5)
env = gym.make("WIGHeight-v0", **kw)
o, _ = env.reset(seed=2); h.update(o.tobytes())
vec = WIGHeightVectorEnv(2, **kw)
ov, _ = vec.reset(seed=[2, 5]); h.update(ov.tobytes())
rng = np.random.default_rng(3)
for _ in range(80):
    a = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
    o, *_ = env.step(a[0]); h.update(o.tobytes())
    ov, *_ = vec.step(a); h.update(ov.tobytes())
print(h.hexdigest())
"""


def test_compiled_and_pure_python_steps_agree_in_wind_and_waves():
    from wig_gym.physics.dynamics import STEP_BACKEND

    if STEP_BACKEND != "c":
        pytest.skip("needs the compiled kernel to compare against")
    digests = []
    for pure in ("", "1"):
        env = dict(os.environ, WIG_GYM_PURE_PYTHON=pure)
        if not pure:
            env.pop("WIG_GYM_PURE_PYTHON")
        r = subprocess.run([sys.executable, "-c", _DIGEST], env=env, capture_output=True,
                           text=True, timeout=600, check=True)
        digests.append(r.stdout.strip())
    assert digests[0] == digests[1]


@pytest.mark.parametrize(("key", "value"), [
    ("significant_wave_height_m", -0.1), ("significant_wave_height_m", float("nan")),
    ("peak_period_s", 0.2), ("swell_height_m", 5.0), ("swell_period_s", 50.0)])
def test_bad_sea_values_raise_naming_the_key(key, value):
    kw = {key: value}
    if key == "peak_period_s":
        kw["significant_wave_height_m"] = 0.5
    with pytest.raises(ValueError, match=key):
        gym.make("WIGHeight-v0", **kw)
    env = gym.make("WIGHeight-v0")
    with pytest.raises(ValueError, match=key):
        env.reset(seed=0, options=kw)


def test_a_swell_without_a_period_and_a_sea_too_steep_are_refused():
    with pytest.raises(ValueError, match="swell_period_s"):
        gym.make("WIGHeight-v0", swell_height_m=1.0)
    with pytest.raises(ValueError, match="steeper"):
        gym.make("WIGHeight-v0", significant_wave_height_m=3.0, peak_period_s=1.5)


def test_info_has_the_air_and_sea_entries_single_and_vector():
    keys = {"wind_mps", "airspeed_mps", "surface_elevation_m", "height_above_surface_m"}
    for env_id in ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0"):
        env = gym.make(env_id)
        _, info = env.reset(seed=0)
        assert keys <= set(info)
    vec = WIGHeightVectorEnv(2)
    _, info = vec.reset(seed=0)
    assert keys <= set(info)
    assert C.OBS_NAMES[1] == "height"


def test_the_render_view_carries_the_sea_the_step_flies_over_and_the_wind():
    env = gym.make("WIGHeight-v0", gust_level="none", wind_speed_mps=6.0, **SEA).unwrapped
    _, info = env.reset(seed=2)
    for _ in range(15):
        _, _, _, _, info = env.step(np.zeros(2))
    view = env.engine.render_view(None, [])
    at_cg = dict(view["sea_surface_m"])[0.0]
    assert at_cg == pytest.approx(info["surface_elevation_m"], abs=1e-9)
    assert view["wind_mps"] == pytest.approx(info["wind_mps"])
    flat = gym.make("WIGHeight-v0", gust_level="none").unwrapped
    flat.reset(seed=2)
    assert flat.engine.render_view(None, [])["sea_surface_m"] is None


def test_consecutive_episodes_without_turbulence_get_independent_seas():
    """Without turbulence an episode advances the env's generator by only its few start
    uniforms; the sea must still be a fresh draw (wig-gym 0.2 shared 30 of 32 phases
    between consecutive episodes)."""
    env = gym.make("WIGHeight-v0", gust_level="none", **SEA).unwrapped
    env.reset(seed=5)
    # the phases of the 32 components
    idx = [env.engine.param_layout.index[n] for n in surface.field_names()
           if n.startswith("sea_p") and n[5:].isdigit()]
    assert len(idx) == N_SEA
    first = np.asarray(env.engine.params.p)[idx].copy()
    env.reset()
    second = np.asarray(env.engine.params.p)[idx]
    shared = np.isin(np.round(first, 12), np.round(second, 12)).sum()
    assert shared <= 1, f"{shared} of {len(idx)} sea parameters repeat"
