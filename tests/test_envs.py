"""Single WIG envs: interface, observation, actions, rewards, termination, options.

Expected values come from the documented formulas and hand-computed constants (the
note's units from W/S = 336 N/m^2, sea-level air, mu = 30), or from the physics core
itself (trim derivatives, the fixed-elevator equilibrium), never from the env code.
"""

from __future__ import annotations

import copy
import math
import os
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from scipy import integrate

import wig_gym  # noqa: F401  (registers the envs)
from wig_gym.envs import OBS_OFFSET, OBS_SCALE, FlareTask
from wig_gym.envs.conditions import LEGACY_0_1
from wig_gym.envs.state import FieldView, Layout
from wig_gym.envs.tasks import ARRAY, FLOAT, EnvSetup
from wig_gym.physics import X113, VehicleParams, get_model

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # human rendering without a display

IDS = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")

# The note's units for the default vehicle, by hand: v_n = sqrt((W/S)/(rho/2)).
V_N = math.sqrt(336.0 / (0.5 * 1.225))
T_N = V_N / 9.80665
S_N = V_N * T_N
CHORD = S_N / 30.0
V_REF = math.sqrt(1.0 / 0.9)  # trim speed at C_L0 = 0.9, in v_n
ELEV_LIM = math.radians(20.0)


def make(env_id: str, **kw):
    kw.setdefault("gust_level", "none")
    return gym.make(env_id, **kw)


def trim_action(env, info) -> np.ndarray:
    a = [2.0 * info["throttle"] - 1.0, math.radians(info["elevator_deg"]) / ELEV_LIM]
    return np.array(a[:env.action_space.shape[0]], dtype=np.float32)


def test_make_registered_without_import():
    code = ("import gymnasium as gym; e = gym.make('wig_gym:WIGHeight-v0'); "
            "o, _ = e.reset(seed=0); print(type(e.unwrapped).__name__, o.shape, o.dtype)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.split() == ["WIGHeightEnv", "(10,)", "float32"]


@pytest.mark.parametrize("env_id,adim", [("WIGHeight-v0", 2), ("WIGFlare-v0", 2),
                                          ("WIGThrustAltitude-v0", 1)])
def test_spaces(env_id, adim):
    env = make(env_id)
    assert env.observation_space == gym.spaces.Box(-20.0, 20.0, (10,), np.float32)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (adim,), np.float32)
    assert env.metadata["render_fps"] == 10
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and obs.shape == (10,)
    assert info["t_s"] == 0.0 and info["success"] is False


def test_units_match_hand_values():
    ph = EnvSetup(X113, 1.5, 600)
    assert ph.v_n == pytest.approx(V_N, rel=1e-12)
    assert ph.chord == pytest.approx(CHORD, rel=1e-12)
    assert CHORD == pytest.approx(1.8646, abs=1e-4)


@pytest.mark.parametrize("env_id", IDS)
def test_reset_starts_trimmed(env_id):
    """The starting state is an equilibrium of the physics core's equations of motion."""
    env = make(env_id)
    model = get_model(X113)
    for seed in range(5):
        env.reset(seed=seed)
        s = env.unwrapped.engine.state.as_dict()
        d = model.rhs_scalar([s[k] for k in ("v", "gamma", "theta", "q", "z", "x")],
                             (s["throttle"], s["elevator"]))
        assert abs(d[0]) < 1e-12 and abs(d[1]) < 1e-12 and abs(d[3]) < 1e-12
        assert d[2] == 0.0  # zero pitch rate


def test_reset_ranges():
    env = make("WIGHeight-v0")
    for seed in range(100):
        _, i = env.reset(seed=seed)
        target = i["target_height_m"] / CHORD
        assert 0.6 <= target <= 1.8
        assert abs(i["height_m"] / CHORD - target) <= 0.15 + 1e-12
        assert i["flight_path_deg"] == 0.0
    env = make("WIGFlare-v0")
    for seed in range(100):
        _, i = env.reset(seed=seed)
        assert 3.0 <= i["height_m"] / CHORD <= 5.0
        assert 0.2 <= i["target_height_m"] / CHORD <= 0.4
        assert -3.5 - 1e-9 <= i["flight_path_deg"] <= -2.5 + 1e-9
        assert i["vertical_speed_mps"] < 0


def test_observation_is_the_documented_normalisation():
    env = make("WIGHeight-v0")
    state = (1.1, 0.02, 0.07, 0.1, 0.5 / 30.0, 0.0)
    obs, info = env.reset(seed=0, options={"initial_state": state, "target_height_c": 0.6,
                                           "initial_control": (0.4, 0.01)})
    expected = [
        (0.5 - 0.6) / 0.5,
        0.5 - 1.0,
        (1.1 - V_REF) / V_REF / 0.1,
        0.02 / 0.1,
        (0.07 - 0.05) / 0.1,
        0.1 / T_N / 0.5,
        (0.05 - 0.08) / 0.1,
        1.1 * math.sin(0.02) * 30.0 / T_N,
        (0.4 - 0.5) / 0.5,
        0.01 / ELEV_LIM,
    ]
    np.testing.assert_allclose(obs, expected, rtol=1e-6, atol=1e-6)
    # The published constants invert it.
    values = obs.astype(float) * np.array(OBS_SCALE) + np.array(OBS_OFFSET)
    assert values[1] == pytest.approx(0.5, abs=1e-6)
    assert values[5] == pytest.approx(0.1 / T_N, rel=1e-6)
    assert info["height_m"] == pytest.approx(0.5 * CHORD, rel=1e-12)
    assert info["pitch_rate_dps"] == pytest.approx(math.degrees(0.1 / T_N), rel=1e-12)
    assert info["speed_mps"] == pytest.approx(1.1 * V_N, rel=1e-12)


def test_action_mapping_and_saturation():
    env = make("WIGHeight-v0")
    env.reset(seed=0)
    twin = copy.deepcopy(env)
    _, _, _, _, i = env.step(np.array([0.2, -0.5], np.float32))
    assert i["throttle"] == pytest.approx(0.6, abs=1e-7)
    assert i["elevator_deg"] == pytest.approx(-10.0, abs=1e-5)
    o1, r1, *_ = env.step(np.array([3.0, -7.0], np.float32))
    assert i is not None
    _, _, _, _, i = twin.step(np.array([0.2, -0.5], np.float32))
    o2, r2, _, _, i2 = twin.step(np.array([1.0, -1.0], np.float32))
    assert i2["throttle"] == 1.0 and i2["elevator_deg"] == pytest.approx(-20.0, abs=1e-12)
    assert np.array_equal(o1, o2) and r1 == r2
    # Lists are accepted too.
    env.step([0.0, 0.0])


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, 0.0],
                                 [0.0, 0.0, 0.0], [0.0], "x"])
def test_bad_actions_raise(bad):
    env = make("WIGHeight-v0")
    env.reset(seed=0)
    arr = np.array(bad, dtype=np.float32) if not isinstance(bad, str) else bad
    with pytest.raises(ValueError, match="action"):
        env.unwrapped.step(arr)
    env.step(np.zeros(2, np.float32))  # still usable


def test_thrust_altitude_rejects_nonfinite_throttle():
    env = make("WIGThrustAltitude-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.unwrapped.step(np.array([np.nan], np.float32))


def _clearance_by_hand(h_c, theta, nose=1.5, te=0.75):
    return min(h_c - te * math.sin(theta), h_c + nose * math.sin(theta))


def test_clearance_geometry():
    for nose in (1.5, 0.0, 3.0):
        env = make("WIGHeight-v0", nose_ahead_of_cg_over_c=nose)
        for theta in (-0.1, 0.0, 0.12):
            state = (1.05, 0.0, theta, 0.0, 0.6 / 30.0, 0.0)
            _, i = env.reset(seed=0, options={"initial_state": state})
            assert i["clearance_m"] / CHORD == pytest.approx(
                _clearance_by_hand(0.6, theta, nose), rel=1e-12)


def test_contact_is_the_lowest_point_not_the_cg():
    """A nose-down pitch puts the bow on the surface while the c.g. is well above it."""
    env = make("WIGHeight-v0")
    state = (1.05, -0.05, -0.15, -1.0, 0.3 / 30.0, 0.0)
    env.reset(seed=0, options={"initial_state": state})
    _, r, term, trunc, i = env.step(np.array([0.0, 0.0], np.float32))
    assert term and not trunc
    assert i["surface_contact"] and not i["stalled"]
    assert i["height_m"] > 0.15 * CHORD
    assert i["clearance_m"] <= 0.0
    assert i["clearance_m"] / CHORD == pytest.approx(
        _clearance_by_hand(i["height_m"] / CHORD, math.radians(i["pitch_deg"])), abs=1e-9)
    assert r == -1.0


def test_initial_state_on_the_surface_is_rejected():
    env = make("WIGHeight-v0")
    with pytest.raises(ValueError, match="surface"):
        env.reset(options={"initial_state": (1.05, 0.0, 0.2, 0.0, 0.1 / 30.0, 0.0)})


def test_stall_terminates():
    env = make("WIGHeight-v0")
    env.reset(seed=0, options={"initial_state": (1.05, 0.0, 0.33, 1.5, 1.0 / 30.0, 0.0)})
    for _ in range(3):
        _, r, term, _, i = env.step(np.array([0.0, -1.0], np.float32))  # nose up
        if term:
            break
    assert term and i["stalled"] and r == -1.0
    assert math.radians(i["alpha_deg"]) > X113.alpha_stall


def test_envelope_terminates():
    env = make("WIGHeight-v0")
    env.reset(seed=0, options={"initial_state": (1.05, 0.1, 0.2, 0.0, 3.98 / 30.0, 0.0)})
    _, r, term, _, i = env.step(np.array([0.0, 0.0], np.float32))
    assert term and i["envelope_exceeded"] and not i["surface_contact"] and r == -1.0
    assert i["height_m"] > 4.0 * CHORD


def test_truncation_only_at_time_limit():
    env = make("WIGThrustAltitude-v0", episode_steps=50)
    _, info = env.reset(seed=3)
    a = trim_action(env, info)
    for k in range(1, 51):
        _, _, term, trunc, info = env.step(a)
        assert not term
        assert trunc == (k == 50)
    assert info["t_s"] == 5.0


def _costs(i, da2, w_speed=0.05):
    """The shared penalties as docs/envs.md "Rewards" states them: safety margin
    0.5 max(0, 1 - clearance/0.2 c) (capped at 1), thrust 0.1 throttle, speed
    0.05 (dv/0.1)^2 on the airspeed, action change 0.05 da2."""
    low = i["clearance_m"] / CHORD
    m = min(max(1.0 - low / 0.2, 0.0), 1.0)
    dv = (i["airspeed_mps"] - V_REF * V_N) / (V_REF * V_N)
    return 0.5 * m + 0.1 * i["throttle"] + w_speed * (dv / 0.1) ** 2 + 0.05 * da2


def test_height_reward_formula():
    env = make("WIGHeight-v0")
    _, info = env.reset(seed=0, options={"target_height_c": 1.0, "initial_height_c": 1.05})
    a = trim_action(env, info)

    def expected(i, da2):
        e = i["height_error_m"] / CHORD
        return 1.0 / (1.0 + (e / 0.1) ** 2) - _costs(i, da2)

    _, r, _, _, i = env.step(a)
    assert r == pytest.approx(expected(i, 0.0), abs=1e-12)
    # e = 0.05 chords: 1/(1 + 0.25), less 0.1 x the trim throttle (about 0.4)
    assert r == pytest.approx(0.8 - 0.1 * i["throttle"], abs=2e-3)
    b = a + np.array([0.2, -0.4], np.float32)
    _, r, _, _, i = env.step(b)
    da2 = (float(b[0]) - float(a[0])) ** 2 + (float(b[1]) - float(a[1])) ** 2
    assert r == pytest.approx(expected(i, da2 / 8.0), abs=1e-9)


def test_height_speed_cost_does_not_saturate():
    """The speed term keeps growing with the speed error (wig-gym <= 0.2 capped it at 5 %):
    flying 40 % fast costs 16x what 10 % fast does."""
    env = make("WIGHeight-v0")
    task = env.unwrapped.task
    costs = [task.costs(FLOAT, 1.0, ev, 0.0, 0.0) for ev in (0.0, 0.1, 0.2, 0.4)]
    assert costs[0] == 0.0
    assert costs[1] == pytest.approx(0.05) and costs[3] == pytest.approx(16 * costs[1])
    assert costs[1] < costs[2] < costs[3]


def test_flare_and_thrust_reward_formulas():
    env = make("WIGFlare-v0")
    _, info = env.reset(seed=0, options={"target_height_c": 0.3,
                                         "initial_state": (1.05, -0.06, 0.0, 0.0, 0.6 / 30.0,
                                                           0.0),
                                         "initial_control": (0.3, 0.0)})
    a = np.array([-0.4, 0.0], np.float32)
    _, r, term, _, i = env.step(a)
    assert not term and not i["captured"]
    e = i["height_error_m"] / CHORD
    sink = -i["vertical_speed_mps"]
    assert e < 0.5 and sink > 0.5  # inside the near-target sink penalty
    excess = min(max(sink - 0.5, 0.0) / 0.5, 1.0)
    da2 = (-0.4 - (2 * 0.3 - 1)) ** 2 / 8
    assert r == pytest.approx(1.0 / (1.0 + abs(e) / 0.2) - 0.3 * excess - _costs(i, da2),
                              abs=1e-9)

    env = make("WIGThrustAltitude-v0")
    _, info = env.reset(seed=0, options={"target_height_c": 0.3, "initial_height_c": 0.32})
    a = trim_action(env, info) + np.float32(0.1)
    _, r, _, _, i = env.step(a)
    e = i["height_error_m"] / CHORD
    assert r == pytest.approx(1.0 / (1.0 + (e / 0.05) ** 2) - _costs(i, 0.1**2 / 4, 0.0),
                              abs=1e-7)


def test_flare_hard_capture_costs_once():
    """A capture at a sink rate beyond the limit costs 25 per limit of excess (at most 4
    limits), on the capture step only."""
    env = make("WIGFlare-v0")
    env.reset(seed=0, options={"target_height_c": 0.3,
                                         "initial_state": (1.05, -0.06, 0.0, 0.0, 0.42 / 30.0,
                                                           0.0),
                                         "initial_control": (0.3, 0.0)})
    a = np.array([-0.4, 0.0], np.float32)
    prev = a
    for _ in range(20):
        _, r, term, _, i = env.step(a)
        assert not term
        if i["captured"]:
            break
        prev = a
    assert i["captured"]
    sink = i["capture_sink_mps"]
    assert sink > 0.5
    e = i["height_error_m"] / CHORD
    excess = min(max(sink - 0.5, 0.0) / 0.5, 1.0)
    hard = min(max(sink - 0.5, 0.0) / 0.5, 4.0)
    da2 = float(((a - prev) ** 2).sum()) / 8
    assert r == pytest.approx(1.0 / (1.0 + abs(e) / 0.2) - 0.3 * excess - 25.0 * hard
                              - _costs(i, da2), abs=1e-9)
    _, r2, _, _, i = env.step(a)
    e = i["height_error_m"] / CHORD
    sink = -i["vertical_speed_mps"]
    excess = min(max(sink - 0.5, 0.0) / 0.5, 1.0) if e < 0.5 else 0.0
    assert r2 == pytest.approx(1.0 / (1.0 + abs(e) / 0.2) - 0.3 * excess - _costs(i, 0.0),
                               abs=1e-9)


def test_height_success_is_a_share_of_the_final_window():
    # 10 s episode, final window 5 s = 50 steps, 95 % of it (48 steps) in the band.
    env = make("WIGHeight-v0", episode_steps=100, hold_s=5.0)
    _, info = env.reset(seed=0, options={"target_height_c": 1.2, "initial_height_c": 1.2})
    a = trim_action(env, info)
    for k in range(1, 101):
        _, _, term, _, info = env.step(a)
        assert not term
        assert info["success"] == (k == 100)
        assert info["window_in_band_s"] == pytest.approx(max(k - 50, 0) / 10.0)
    # Trimmed but 0.3 chords off target: never in the 0.1-chord band, no success.
    _, info = env.reset(seed=0, options={"target_height_c": 1.2, "initial_height_c": 1.5})
    a = trim_action(env, info)
    for _ in range(100):
        _, _, _, _, info = env.step(a)
    assert info["success"] is False and info["window_in_band_s"] == 0.0


@pytest.mark.parametrize("backend", [FLOAT, ARRAY])
def test_height_success_tolerates_five_percent_outside(backend):
    from wig_gym.envs import HeightTask

    task = HeightTask(band_c=0.1, band_share=0.95)
    # 20-step window at the end of a 40-step episode: 19 steps needed.
    P = type("P", (), {"band_c": 0.1, "window_start": 20.0, "window_need": 19.0})

    def run(n_out):
        M = FieldView([0.0], Layout(task.memory_fields))
        succ = False
        for t in range(1, 41):
            e = 0.5 if (t <= 20 or t <= 20 + n_out) else 0.0  # outside early in the window
            e = np.array([e]) if backend is ARRAY else e
            succ = task.progress(backend, P, M, e, 0.0, float(t), False, t == 40)
        return bool(np.all(succ))

    assert run(0) and run(1)  # 1 of 20 steps outside: 95 % in band
    assert not run(2)  # 2 of 20: 90 %


@pytest.mark.parametrize("backend", [FLOAT, ARRAY])
def test_flare_success_bookkeeping(backend):
    task = FlareTask(band_c=0.1, max_capture_sink_mps=0.5)
    # A 6-step episode whose final window is its last 4 steps, 3 of them needed in band.
    P = type("P", (), {"band_c": 0.1, "max_sink_mps": 0.5, "inv_max_sink": 2.0,
                       "window_start": 2.0, "window_need": 3.0})

    def run(errors, sinks):
        names = [f.name for f in task.memory_fields]
        M = FieldView([0.0] * len(names), Layout(task.memory_fields))
        n = len(errors)
        succ = False
        for t, (e, s) in enumerate(zip(errors, sinks, strict=True), start=1):
            if backend is ARRAY:
                e, s = np.array([e]), np.array([s])
            succ = task.progress(backend, P, M, e, -s, float(t), False, t == n)
        return bool(np.all(succ)), dict(zip(names, (float(np.ravel(getattr(M, k))[0])
                                                    for k in names), strict=True))

    ok, m = run([2.0, 0.5, 0.08, 0.02, -0.05, 0.0], [1.0, 0.9, 0.3, 0.1, 0.0, 0.0])
    assert ok and m["captured"] == 1.0 and m["capture_sink_mps"] == pytest.approx(0.3)
    assert m["window_in_band_steps"] == 4.0 and m["hard_capture"] == 0.0
    ok, m = run([2.0, 0.5, 0.08, 0.02, -0.05, 0.0], [1.0, 0.9, 0.8, 0.1, 0.0, 0.0])
    assert not ok and m["capture_sink_mps"] == pytest.approx(0.8)  # captured too fast
    ok, m = run([2.0, 0.5, 0.05, -0.15, 0.0, 0.0], [1.0, 0.9, 0.3, 0.1, 0.0, 0.0])
    assert ok and m["window_in_band_steps"] == 3.0  # one of four window steps outside
    ok, m = run([2.0, 0.5, 0.05, -0.15, 0.2, 0.0], [1.0, 0.9, 0.3, 0.1, 0.0, 0.0])
    assert not ok and m["window_in_band_steps"] == 2.0  # two outside
    ok, _ = run([2.0, 1.0, 0.5], [1.0, 0.3, 0.1])
    assert not ok  # never captured


def test_automatic_flare_with_fixed_controls():
    """The note's Fig. 2b: with the descent's controls held, the craft flares by itself
    into ground effect without touching the surface."""
    env = make("WIGFlare-v0")
    _, info = env.reset(seed=0, options={"initial_height_c": 4.0})
    a = trim_action(env, info)
    lowest = math.inf
    for _ in range(600):
        _, _, term, trunc, info = env.step(a)
        assert not term
        lowest = min(lowest, info["clearance_m"])
    assert trunc and 0.0 < lowest and info["height_m"] < 0.5 * CHORD


def test_thrust_altitude_reaches_the_fixed_elevator_equilibrium():
    """Fig. 3b: with the elevator at its trim, a throttle setting has one equilibrium
    height, computed here from the aerodynamic tables alone (c_m = 0, lift = weight,
    thrust = drag at that elevator)."""
    p = X113
    tables = get_model(p).tables
    env = make("WIGThrustAltitude-v0")
    _, info = env.reset(seed=0, options={"initial_height_c": 0.25,
                                         "target_heights_c": [0.35] * 4})
    eta = math.radians(info["elevator_deg"])
    ev = tables.evaluate(0.35)
    da = -p.cm_de * (eta - float(ev["eta_t"])) / float(ev["Cma"])
    cl = p.cl_design + float(ev["CLa"]) * da + p.cl_de * (eta - float(ev["eta_t"]))
    cd = float(ev["Dt"]) + (float(ev["CDa"]) + float(ev["Kd"]) * da) * da
    thr = cd / cl / p.thrust_max
    a = np.array([2.0 * thr - 1.0], np.float32)
    elev = set()
    for _ in range(600):
        _, _, term, _, info = env.step(a)
        assert not term
        elev.add(info["elevator_deg"])
    assert len(elev) == 1 and elev.pop() == pytest.approx(math.degrees(eta))
    assert info["height_m"] / CHORD == pytest.approx(0.35, abs=2e-3)
    assert info["success"]


def test_thrust_altitude_command_schedule():
    env = make("WIGThrustAltitude-v0")
    for seed in range(20):
        _, info = env.reset(seed=seed)
        h0 = info["height_m"] / CHORD
        targets = [info["target_height_m"] / CHORD]
        a = trim_action(env, info)
        for k in range(1, 600):
            _, _, term, _, info = env.step(a)
            tgt = info["target_height_m"] / CHORD
            if tgt != targets[-1]:
                assert k % 150 == 0
                targets.append(tgt)
            if term:
                break
        prev = h0
        for tgt in targets:
            assert 0.15 - 1e-12 <= tgt <= 0.45 + 1e-12
            assert abs(tgt - prev) <= 0.2 + 1e-12
            prev = tgt


def _rollout(env, seed, steps=300):
    env.action_space.seed(seed)
    out = [env.reset(seed=seed)]
    for _ in range(steps):
        o, r, term, trunc, i = env.step(env.action_space.sample())
        out.append((o, r, term, trunc, i))
        if term or trunc:
            out.append(env.reset())
    return out


def _equal(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    assert u[k] == v[k] or (u[k] != u[k] and v[k] != v[k]), k
            elif isinstance(u, np.ndarray):
                assert np.array_equal(u, v)
            else:
                assert u == v


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episodes_including_gusts(env_id):
    a = _rollout(make(env_id, gust_level="severe"), 11)
    b = _rollout(make(env_id, gust_level="severe"), 11)
    _equal(a, b)
    c = _rollout(make(env_id, gust_level="severe"), 12, steps=20)
    assert a[0][1]["gust_w_mps"] != c[0][1]["gust_w_mps"]


def span_averaged_sigma_w(sigma_w: float) -> float:
    """RMS of the Dryden w (L_w = 10 ft) through 1/(1 + T_b s), T_b = 4 b/(pi V), b = 3.16 c:
    sqrt(int_0^inf Phi_w(omega) / (1 + (T_b omega)^2) d omega)."""
    v = V_REF * V_N
    bw = 10.0 * 0.3048 / v
    t_b = 4.0 * 3.16 * CHORD / (math.pi * v)

    def spectrum(omega):
        x2 = (bw * omega) ** 2
        return (sigma_w**2 * bw / math.pi * (1 + 3 * x2) / (1 + x2) ** 2
                / (1 + (t_b * omega) ** 2))

    var, _ = integrate.quad(spectrum, 0.0, np.inf, limit=200)
    return math.sqrt(var)


@pytest.mark.parametrize("level,w20_kt", [("light", 15.0), ("moderate", 30.0),
                                          ("severe", 45.0)])
def test_turbulence_intensity(level, w20_kt):
    """MIL-F-8785C low altitude at the 10 ft clamp: sigma_w = 0.1 W20, sigma_u =
    sigma_w / (0.177 + 0.000823 * 10)^0.4; the envs' w is span-averaged (about 0.43
    sigma_w at the X-113); the reset state is stationary."""
    env = make("WIGHeight-v0", gust_level=level, **LEGACY_0_1).unwrapped
    w, u = [], []
    for seed in range(1500):
        _, i = env.reset(seed=seed)
        w.append(i["gust_w_mps"])
        u.append(i["gust_u_mps"])
    sigma_w = span_averaged_sigma_w(0.1 * w20_kt * 1852.0 / 3600.0)
    assert 0.4 < sigma_w / (0.1 * w20_kt * 1852.0 / 3600.0) < 0.5
    sigma_u = 0.1 * w20_kt * 1852.0 / 3600.0 / (0.177 + 0.000823 * 10.0) ** 0.4
    assert np.std(w) == pytest.approx(sigma_w, rel=0.07)
    assert np.std(u) == pytest.approx(sigma_u, rel=0.07)
    assert abs(np.mean(w)) < 0.1 * sigma_w


def test_no_turbulence_is_exactly_zero():
    env = make("WIGHeight-v0", gust_level="none")
    _, info = env.reset(seed=0)
    a = trim_action(env, info)
    for _ in range(50):
        _, _, _, _, info = env.step(a)
        assert info["gust_w_mps"] == 0.0 and info["gust_u_mps"] == 0.0


@pytest.mark.parametrize("kind", ["1-cosine", "triangular"])
@pytest.mark.parametrize("component", ["vertical", "horizontal"])
def test_discrete_gust_profile(kind, component):
    amp, half, start_s = 2.0, 15.0, 1.0
    env = make("WIGHeight-v0")
    _, info = env.reset(seed=0, options={
        "target_height_c": 1.5, "initial_height_c": 1.5,
        "gust": {"kind": kind, "amplitude_mps": amp, "half_width_m": half,
                 "start_s": start_s, "component": component}})
    x0 = start_s * V_REF * V_N
    a = trim_action(env, info)
    seen_peak = 0.0
    key, other = ("gust_w_mps", "gust_u_mps") if component == "vertical" else (
        "gust_u_mps", "gust_w_mps")
    for _ in range(40):
        s = (info["downrange_m"] - x0) / half
        if kind == "1-cosine":
            expected = 0.5 * amp * (1.0 - math.cos(math.pi * s)) if 0.0 <= s <= 2.0 else 0.0
        else:
            expected = amp * max(1.0 - abs(s - 1.0), 0.0)
        assert info[key] == pytest.approx(expected, abs=1e-9)
        assert info[other] == 0.0
        seen_peak = max(seen_peak, info[key])
        _, _, term, _, info = env.step(a)
        if term:
            break
    assert seen_peak > 0.8 * amp


@pytest.mark.parametrize("options,match", [
    ({"bogus": 1}, "bogus"),
    ({"gust_level": "extreme"}, "gust_level"),
    ({"target_height_c": -1.0}, "target_height_c"),
    ({"target_height_c": float("nan")}, "target_height_c"),
    ({"initial_height_c": 100.0}, "initial_height_c"),
    ({"initial_state": (1.0, 0.0, 0.0)}, "initial_state"),
    ({"initial_state": (3.0, 0.0, 0.05, 0.0, 0.03, 0.0)}, "v must lie"),
    ({"initial_control": (2.0, 0.0)}, "throttle"),
    ({"target_heights_c": [0.3, 0.3]}, "target_heights_c"),
    ({"gust": {"kind": "square"}}, "kind"),
    ({"gust": {"amplitude_mps": float("inf")}}, "amplitude_mps"),
    ({"gust": {"half_width_m": 0.0}}, "half_width_m"),
    ({"gust": {"colour": "red"}}, "colour"),
    ("not a dict", "options"),
])
def test_bad_reset_options_raise(options, match):
    env = make("WIGHeight-v0")
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


@pytest.mark.filterwarnings("ignore:.*render_mode:UserWarning")
@pytest.mark.parametrize("kwargs,match", [
    ({"gust_level": "extreme"}, "gust_level"),
    ({"episode_steps": 0}, "episode_steps"),
    ({"episode_steps": 1.5}, "episode_steps"),
    ({"target_range_c": (2.0, 1.0)}, "target_range_c"),
    ({"target_range_c": (0.0, 1.0)}, "target_range_c"),
    ({"hold_s": -1.0}, "hold_s"),
    ({"initial_offset_c": -0.1}, "initial_offset_c"),
    ({"params": "X113"}, "params"),
    ({"params": VehicleParams(thrust_max=0.05)}, "throttle"),
    ({"nose_ahead_of_cg_over_c": -1.0}, "nose_ahead_of_cg_over_c"),
    ({"render_mode": "ascii"}, "render_mode"),
])
def test_bad_constructor_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("WIGHeight-v0", **kwargs)


def test_flare_and_thrust_constructor_checks():
    with pytest.raises(ValueError, match="start_height_range_c"):
        gym.make("WIGFlare-v0", start_height_range_c=(0.3, 0.4))
    with pytest.raises(ValueError, match="settle_window_s"):
        gym.make("WIGThrustAltitude-v0", segment_s=2.0, settle_window_s=3.0)
    with pytest.raises(TypeError):
        gym.make("WIGThrustAltitude-v0", descent_deg_range=(1.0, 2.0))


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_and_deepcopy_mid_episode(env_id):
    env = gym.make(env_id, gust_level="severe").unwrapped
    env.reset(seed=5)
    env.action_space.seed(5)
    for _ in range(10):
        env.step(env.action_space.sample())
    twins = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    acts = [env.action_space.sample() for _ in range(40)]
    ref = [env.step(a)[:4] for a in acts]
    for twin in twins:
        got = [twin.step(a)[:4] for a in acts]
        for (o1, r1, t1, u1), (o2, r2, t2, u2) in zip(ref, got, strict=True):
            assert np.array_equal(o1, o2) and r1 == r2 and t1 == t2 and u1 == u2


def test_render_rgb_array_and_none():
    pytest.importorskip("pygame")
    env = gym.make("WIGHeight-v0", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    view = env.unwrapped.render_view()
    assert len(view["history_h_m"]) == 6
    assert view["transition_band_m"] == pytest.approx((0.5 * CHORD, 2.0 * CHORD))
    env = gym.make("WIGHeight-v0").unwrapped
    env.reset(seed=0)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert env.render() is None
    assert env._history is None  # no history kept without a render mode


def test_render_human_headless():
    pytest.importorskip("pygame")
    env = gym.make("WIGThrustAltitude-v0", render_mode="human")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


def test_airspeed_and_alpha_are_air_data():
    # Pitot airspeed and vane alpha include the gust; in calm air they equal the motion.
    import gymnasium as gym

    from wig_gym.envs import constants as C

    for level in ("none", "severe"):
        env = gym.make("WIGHeight-v0", gust_level=level, **LEGACY_0_1)
        obs, info = env.reset(seed=5)
        for _ in range(20):
            obs, _, term, _, info = env.step(np.zeros(2, np.float32))
            if term:
                break
            v_ref = 1 / np.sqrt(0.9) * env.unwrapped.params.v_n
            airspeed = info["speed_mps"] + info["gust_u_mps"]
            ev = obs[2] * C.OBS_SCALE[2] + C.OBS_OFFSET[2]
            assert ev == pytest.approx(airspeed / v_ref - 1.0, abs=2e-6)
            alpha = obs[6] * C.OBS_SCALE[6] + C.OBS_OFFSET[6]
            vane = np.radians(info["alpha_deg"]) + info["gust_w_mps"] / airspeed
            assert alpha == pytest.approx(vane, abs=2e-6)
            if level == "none":
                assert info["gust_u_mps"] == 0.0


def test_thrust_altitude_pitch_damper_moves_the_elevator_with_the_pitch_rate():
    """Off (the default, Fig. 3b) the elevator stays at its trim; with ``pitch_damper_s``
    it is ``de_trim + k_q q`` over each step, with q the pitch rate at the step's start
    (docs/envs.md), clipped to the elevator limit."""
    off = make("WIGThrustAltitude-v0", gust_level="light")
    _, info = off.reset(seed=4)
    de0 = info["elevator_deg"]
    for _ in range(30):
        _, _, _, _, info = off.step(np.array([0.2], np.float32))
        assert info["elevator_deg"] == de0
    k = 0.8
    on = make("WIGThrustAltitude-v0", gust_level="light", pitch_damper_s=k)
    _, info = on.reset(seed=4)
    assert info["elevator_deg"] == de0
    moved = 0.0
    for _ in range(30):
        q = math.radians(info["pitch_rate_dps"])
        _, _, _, _, info = on.step(np.array([0.2], np.float32))
        want = min(max(math.radians(de0) + k * q, -ELEV_LIM), ELEV_LIM)
        assert math.radians(info["elevator_deg"]) == pytest.approx(want, abs=1e-12)
        moved = max(moved, abs(info["elevator_deg"] - de0))
    assert moved > 0.05  # degrees: the damper acted


def test_thrust_altitude_pitch_damper_checks_its_gain():
    with pytest.raises(ValueError, match="pitch_damper_s"):
        make("WIGThrustAltitude-v0", pitch_damper_s=-0.1)
    with pytest.raises(ValueError, match="pitch_damper_s"):
        make("WIGThrustAltitude-v0", pitch_damper_s=float("nan"))


def test_reward_bounds_follow_from_the_weights():
    """Height: 0.5 margin + 0.1 thrust + 0.05 (0.5/0.1)^2 speed + 0.05 action = 1.9;
    the flare adds its sink (0.3) and hard-capture (25 x 4) penalties; ThrustAltitude has
    no speed cost."""
    assert make("WIGHeight-v0").unwrapped.task.reward_bounds() == pytest.approx((-1.9, 1.0))
    assert make("WIGFlare-v0").unwrapped.task.reward_bounds() == pytest.approx((-102.2, 1.0))
    assert make("WIGThrustAltitude-v0").unwrapped.task.reward_bounds() == pytest.approx(
        (-1.0, 1.0))
