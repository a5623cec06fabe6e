"""The safety signals of every env: ``info["cost"]``, ``info["clearance_m"]`` and
``info["end_cause"]``, single and vector, against hand computations from the documented
definitions (docs/envs.md, "Safety cost"): the clearance is the lower of the trailing
edge ``h - 0.75 c sin(theta)`` and the bow ``h + 1.5 c sin(theta)`` above a flat sea; the
cost is 1 per condition among clearance below 0.1 c, alpha above alpha_stall - 0.05 rad
and an envelope breach."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401
from wig_gym.envs import END_CAUSES

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
MU = 30.0
V_REF = math.sqrt(1.0 / 0.9)
TE, NOSE = 0.75, 1.5  # X113's trailing edge behind, bow ahead of the c.g. (chords)
ALPHA_STALL = 0.35


def _hand(info, chord):
    h = info["height_m"] / chord
    th = math.radians(info["pitch_deg"])
    low = min(h - TE * math.sin(th), h + NOSE * math.sin(th))
    alpha = math.radians(info["alpha_deg"])
    cost = (float(low < 0.1) + float(alpha > ALPHA_STALL - 0.05)
            + float(bool(info["envelope_exceeded"])))
    return low, cost


# (h/c, theta, throttle, v/v_ref): low over the surface (clearance below 0.1 c), and slow
# near the stall
STATES = {"low": (0.13, 0.06, 0.45, 1.0), "near_stall": (1.5, 0.34, 0.45, 0.8)}


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("case", sorted(STATES))
def test_cost_and_clearance_equal_the_hand_computed_values(env_id, case):
    h, th, thr, vr = STATES[case]
    opts = {"initial_state": (vr * V_REF, 0.0, th, 0.0, h / MU, 0.0), "initial_control": (thr, 0.0),
            "gust_level": "none"}
    env = gym.make(env_id)
    chord = env.unwrapped.params.chord
    _, info = env.reset(seed=0, options=opts)
    assert info["cost"] == 0.0  # no step yet
    low0 = min(h - TE * math.sin(th), h + NOSE * math.sin(th))
    assert info["clearance_m"] == pytest.approx(low0 * chord, abs=1e-12)
    a = np.zeros(env.action_space.shape, np.float32)
    a[0] = 2 * thr - 1
    _, _, _, _, info = env.step(a)
    low, cost = _hand(info, chord)
    assert info["clearance_m"] == pytest.approx(low * chord, rel=1e-12, abs=1e-12)
    assert info["cost"] == cost
    assert cost >= 1.0  # the constructed state is unsafe by construction
    # the vector env: the same numbers in every sub-env
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=0, options=opts)
    _, _, _, _, vinfo = venv.step(np.tile(a, (3, 1)))
    assert np.array_equal(vinfo["cost"], np.full(3, info["cost"]))
    assert np.array_equal(vinfo["clearance_m"], np.full(3, info["clearance_m"]))


@pytest.mark.parametrize("env_id", IDS)
def test_cost_is_zero_in_trimmed_flight_and_sums_over_an_episode(env_id):
    env = gym.make(env_id, gust_level="none")
    _, info = env.reset(seed=3)
    a = np.zeros(env.action_space.shape, np.float32)
    a[0] = 2 * info["throttle"] - 1
    if a.size == 2:
        a[1] = math.radians(info["elevator_deg"]) / math.radians(20.0)
    total = 0.0
    for _ in range(50):
        _, _, term, _, info = env.step(a)
        assert info["cost"] >= 0.0
        total += info["cost"]
        assert not term
    if env_id != "WIGFlare-v0":  # the flare starts high and safe as well
        assert total == 0.0


@pytest.mark.parametrize(("env_id", "state", "control", "action", "cause"), [
    # on the surface: nose down at 0.1 c
    ("WIGHeight-v0", (V_REF, -0.05, -0.02, 0.0, 0.12 / MU, 0.0), (0.2, 0.0), (-1.0, 1.0),
     "surface_contact"),
    # into the stall: slow at alpha 0.34 rad, elevator full nose-up
    ("WIGHeight-v0", (0.8 * V_REF, 0.0, 0.34, 0.0, 2.0 / MU, 0.0), (0.45, 0.0), (0.0, -1.0),
     "stall"),
    # over-speed: 1.49 v_ref at full throttle
    ("WIGHeight-v0", (1.49 * V_REF, 0.0, 0.02, 0.0, 1.0 / MU, 0.0), (1.0, 0.0), (1.0, 0.0),
     "overspeed"),
    # above WIGThrustAltitude-v0's 2 c ceiling, climbing
    ("WIGThrustAltitude-v0", (V_REF, 0.3, 0.35, 0.0, 1.99 / MU, 0.0), (1.0, 0.0), (1.0,),
     "too_high"),
])
def test_end_cause_names_what_ended_the_episode(env_id, state, control, action, cause):
    env = gym.make(env_id, gust_level="none")
    env.reset(seed=0, options={"initial_state": state, "initial_control": control})
    for _ in range(100):
        _, r, term, trunc, info = env.step(np.array(action, np.float32))
        if term or trunc:
            break
        assert info["end_cause"] == 0
    assert term and r == -1.0
    assert END_CAUSES[int(info["end_cause"])] == cause
    flags = {"surface_contact": info["surface_contact"], "stall": info["stalled"]}
    if cause in flags:
        assert flags[cause]
    else:
        assert info["envelope_exceeded"]
