"""Classical baselines: LQR stability from our linearisation, closed-loop task performance."""

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401
from agents.batch_rollout import run_batch
from agents.controllers import (
    APPLICABLE,
    CONTROLLERS,
    GAIN_DEFAULTS,
    alpha_floor,
    controller_gains,
    decode,
    load_gains,
    make_controller,
    trim_at,
)
from agents.lqr_design import (
    DEFAULT_SPEED_RATIO,
    LEGACY_DESIGN_TURBULENCE,
    WEIGHT_KEYS,
    design_point,
    design_schedule,
    design_turbulence,
    schedule_cached,
)
from agents.rollout import run_episode
from wig_gym.envs import END_CAUSES
from wig_gym.envs import constants as C
from wig_gym.envs.conditions import LEGACY_0_1
from wig_gym.physics import X113

#: Test seeds: disjoint from the tuning seeds (500_000+) and eval.py's (1_000_000+).
SEEDS = tuple(range(2_000_000, 2_000_100))


@pytest.mark.parametrize(("turbulence", "speed"), [
    (None, 1.0), (None, DEFAULT_SPEED_RATIO), (None, 1.4), ("none", DEFAULT_SPEED_RATIO),
    (LEGACY_DESIGN_TURBULENCE, DEFAULT_SPEED_RATIO)],
    ids=["marine-v_ref", "marine-default", "marine-1.4", "floor-default", "mil-default"])
def test_lqr_closed_loop_is_stable_at_every_scheduled_height(turbulence, speed):
    # The closed loop of the linear plant, the gust model, the Kalman filter and the LQR
    # (every state, the estimator's included) at each design point, at v_ref, the default
    # cruise speed and the top of the tuning range, for the default (marine) design
    # turbulence, its floor (calm conditions) and MIL-F-8785C moderate.
    heights = np.geomspace(0.1, 3.0, 30)
    sched = design_schedule(X113, heights, turbulence=turbulence, speed_ratio=speed)
    assert sched.closed_loop_eigs.shape[1] > 12  # plant + gusts + estimator
    assert np.abs(sched.closed_loop_eigs).max() < 1.0
    # ... and not only at the design points: interpolated gains on the plant in between.
    for h in np.geomspace(0.11, 2.9, 9):
        k, _, _, _, lg = design_point(float(h), turbulence=turbulence, speed_ratio=speed)
        ki, _, _ = sched.at(float(h))
        assert np.allclose(k, ki, rtol=0.25, atol=0.05 * np.abs(k).max())
        li = sched.batch("kalman", np.array([h]))[0]
        assert np.allclose(lg, li, rtol=0.25, atol=0.05 * np.abs(lg).max())


def test_lqr_weight_multipliers_change_only_the_regulator():
    # Bryson's rule times the tuned multipliers: the Kalman gain does not depend on them;
    # a heavier height weight gives a stiffer height loop, and the loop stays stable.
    k1, _, _, _, l1 = design_point(1.0)
    w = (1.0, 1.0, 4.0, 1.0, 1.0)
    k4, _, _, eig4, l4 = design_point(1.0, weights=w)
    assert np.array_equal(l1, l4)
    assert abs(k4[1, 4]) > abs(k1[1, 4])  # elevator gain on z
    assert np.abs(eig4).max() < 1.0
    with pytest.raises(ValueError, match="weights"):
        design_point(1.0, weights=(1.0, -1.0, 1.0, 1.0, 1.0))


def test_open_loop_is_unstable_in_the_transition_regime_and_lqr_is_not():
    # The discrete plant at h/c = 1 has an eigenvalue outside the unit circle (P-branch).
    from scipy.linalg import expm

    from wig_gym.physics import linearize, trim

    a, _ = linearize(trim(1.0))
    assert np.abs(np.linalg.eigvals(expm(a * C.DT_S / X113.t_n))).max() > 1.0
    _, _, _, eig, _ = design_point(1.0)
    assert np.abs(eig).max() < 1.0


def test_lqr_kalman_filter_separates_the_headwind_gust_from_the_speed():
    # Only the pitot sees V + u_gust; the filter splits them by the model. In calm air the
    # estimate is exact; in turbulence the headwind gust's estimation error is a small
    # part of the gust itself.
    from agents.controllers import LQR

    for level, tol in (("none", 1e-4), ("light", 0.15), ("moderate", 0.15)):
        env = gym.make("WIGHeight-v0", gust_level=level, **LEGACY_0_1)
        ctrl = make_controller("lqr", env)  # designed for the env's conditions
        assert isinstance(ctrl, LQR) and ctrl.design == design_turbulence(
            {"gust_level": level, **LEGACY_0_1})
        obs, info = env.reset(seed=SEEDS[0])
        state, start, err, ref = None, np.array([True]), [], []
        for _ in range(300):
            action, state = ctrl.predict(obs, state=state, episode_start=start)
            start = np.array([False])
            u_hat = ctrl.schedule.gust.cu3 * state[0, ctrl._S][3]
            err.append(u_hat - info["gust_u_mps"])
            ref.append(info["gust_u_mps"])
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
        assert len(err) > 100
        rms = float(np.sqrt(np.mean(np.square(err[10:]))))
        scale = max(float(np.std(ref)), 1.0)
        assert rms <= tol * scale, (level, rms, scale)


def test_decode_inverts_the_observation_scaling():
    env = gym.make("WIGHeight-v0")
    obs, info = env.reset(seed=3)
    d = decode(obs[None])
    # obs[1] is the radio altimeter (height above the local surface)
    assert d["height"][0] * X113.chord == pytest.approx(info["height_above_surface_m"],
                                                         rel=1e-5)
    assert d["pitch"][0] == pytest.approx(np.radians(info["pitch_deg"]), abs=1e-6)


def test_predict_has_the_sb3_signature_and_batches():
    env = gym.make("WIGHeight-v0")
    obs, _ = env.reset(seed=1)
    for name in APPLICABLE["WIGHeight-v0"]:
        c = make_controller(name, env)
        a, _ = c.predict(obs)
        assert a.shape == env.action_space.shape and a.dtype == np.float32
        assert env.action_space.contains(a)
        batch = np.stack([obs, obs, obs])
        ab, sb = c.predict(batch, state=None, episode_start=np.ones(3, bool))
        assert ab.shape == (3, 2) and np.allclose(ab[0], a) and sb.shape[0] == 3
    with pytest.raises(ValueError, match="controller"):
        make_controller("nope", env)
    with pytest.raises(ValueError, match="finite"):
        make_controller("pid", env).predict(np.full(10, np.nan, np.float32))


def test_gains_file_is_loadable_and_complete():
    # Every tuned controller of every task has an entry (with the stated defaults filled
    # in for what an older file lacks), and every gain is positive.
    g = load_gains()
    for task, names in APPLICABLE.items():
        for name in names:
            if name == "open_loop":
                continue
            assert name in g[task], (task, name)
            full = controller_gains(name, task)
            assert set(GAIN_DEFAULTS[name]) <= set(full)
            assert all(v > 0 for v in full.values()), (task, name)


def test_a_schema_1_gains_file_still_loads_with_the_stated_defaults(tmp_path):
    # The gains file before the return-based tuning: flat sections shared by all tasks,
    # no cruise speed, no LQR weights. Controllers fall back to DEFAULT_SPEED_RATIO and
    # Bryson's rule (multipliers 1) and the shared shaping.
    old = {"note": "schema 1", "gains": {
        "autothrottle": {"kp_v": 8.0, "ki_v": 0.001},
        "pid": {"kp_h": 0.25, "ki_h": 0.006, "kd_h": 0.1, "kp_theta": 18.0, "kq": 3.0,
                "theta_cmd_limit": 0.2, "int_limit": 3.0, "kff_v": 0.2, "kff_w": 0.45},
        "pid_throttle": {"kp_h": 11.0, "ki_h": 0.013, "kd_h": 9.4},
        "shaping": {"tau_s": 2.5, "max_rate_c": 0.2}}}
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    pid = controller_gains("pid", "WIGFlare-v0", path)
    assert pid["speed_ratio"] == DEFAULT_SPEED_RATIO and pid["tau_s"] == 2.5
    assert pid["kp_v"] == 8.0  # the PID's speed loop falls back to the autothrottle's
    lqr = controller_gains("lqr", "WIGHeight-v0", path)
    assert [lqr[k] for k in WEIGHT_KEYS] == [1.0] * len(WEIGHT_KEYS)
    assert lqr["max_rate_c"] == 0.2
    assert controller_gains("pid_throttle", None, path)["kd_h"] == 9.4


#: The cruise speed (over v_ref) of the MIL-F-8785C claims below.
LEGACY_SPEED = 1.25


def _outcome(env_id, name, level, n=100, params=X113):
    """Episodes from SEEDS[:n] (batched on the vector env, the same episodes as single
    envs) in wig-gym 0.1's conditions at ``level``; the controller is built (design
    model, design turbulence) from the nominal vehicle and those conditions, whatever
    ``params`` the env flies. PID and LQR cruise at 1.25 v_ref, the gust-penetration speed
    these claims were made at (their tuned speed_ratio is for the task's default rung of
    the marine ladder, about 1.05, where MIL-F-8785C's 10 ft turbulence is not flown)."""
    kw = {"gust_level": level, **LEGACY_0_1}
    extra = {"speed_ratio": LEGACY_SPEED} if name in ("pid", "lqr") else {}
    ctrl = make_controller(name, gym.make(env_id, params=params, **kw), design=X113, **extra)
    return run_batch(env_id, ctrl, SEEDS[0], n, None, params=params, **kw)


def _share(env_id, name, level, n, key, params=X113):
    return float(np.mean(getattr(_outcome(env_id, name, level, n, params), key)))


def test_batched_episodes_are_the_single_env_episodes():
    env = gym.make("WIGHeight-v0", gust_level="moderate", **LEGACY_0_1)
    out = _outcome("WIGHeight-v0", "lqr", "moderate", 3)
    for i, s in enumerate(SEEDS[:3]):
        tr = run_episode(env, make_controller("lqr", env, design=X113,
                                              speed_ratio=LEGACY_SPEED), s)
        assert len(tr.t) == out.steps[i] and tr.surface_contact == out.surface_contact[i]
        rms = float(np.sqrt(np.mean((tr.h - tr.ref) ** 2)))
        assert rms == pytest.approx(out.rms_height_error_m[i], rel=1e-9)


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_height_hold_keeps_off_the_surface_in_light_turbulence(name):
    assert _share("WIGHeight-v0", name, "light", 100, "surface_contact") <= 0.05


def test_open_loop_does_not_hold_height_in_light_turbulence():
    assert _share("WIGHeight-v0", "open_loop", "light", 30, "surface_contact") > 0.2


@pytest.fixture(scope="module")
def moderate():
    """Per controller: 100 seeded WIGHeight-v0 episodes in moderate turbulence."""
    return {name: _outcome("WIGHeight-v0", name, "moderate", 100)
            for name in ("open_loop", "pid", "lqr")}


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_height_hold_keeps_off_the_surface_in_moderate_turbulence(moderate, name):
    # Issue 5: off the surface in >= 95 % of 100 seeded episodes at target heights across
    # the transition regime (WIGHeight-v0 draws them over 0.6-1.8 c). Stricter than the
    # issue: no other early end either (a stall would hide a contact).
    out = moderate[name]
    assert out.target_c.min() < 0.7 and out.target_c.max() > 1.7
    assert out.surface_contact.mean() <= 0.05
    assert out.terminated.mean() <= 0.05


def test_open_loop_does_not_hold_height_in_moderate_turbulence(moderate):
    assert moderate["open_loop"].surface_contact.mean() > 0.05


def test_airspeed_hold_stabilises_the_p_branch():
    # The note (conclusion 3): "artificial stabilization can be obtained by an airspeed-hold
    # system". Linear check with the tuned proportional gain: every root of the closed
    # loop is stable across the transition regime where the open loop's P-branch is not.
    from wig_gym.physics import linearize, trim

    kp = controller_gains("autothrottle", "WIGHeight-v0")["kp_v"]
    for h in (0.6, 0.8, 1.0, 1.3, 1.7):
        a, b = linearize(trim(h))
        assert np.linalg.eigvals(a).real.max() > 0
        # throttle = trim - kp (v - v_ref)/v_ref  ->  A + B[:, 0] (-kp / v_ref) e_v^T
        closed = a.copy()
        closed[:, 0] += b[:, 0] * (-kp / X113.v_ref)
        assert np.linalg.eigvals(closed).real.max() < 0


def test_autothrottle_beats_open_loop_in_calm_air():
    at = _share("WIGHeight-v0", "autothrottle", "none", 20, "success")
    ol = _share("WIGHeight-v0", "open_loop", "none", 20, "success")
    assert at >= ol and at >= 0.95


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_flare_is_captured(name):
    assert _share("WIGFlare-v0", name, "none", 20, "success") >= 0.9
    assert _share("WIGFlare-v0", name, "light", 20, "surface_contact") <= 0.3
    # With the controls held the craft flares by itself (Fig. 2b) and, at the target it
    # happens to settle near, sometimes meets the 95 % rule: well below the controllers.
    assert _share("WIGFlare-v0", "open_loop", "none", 20, "success") <= 0.3


def test_thrust_only_altitude_changes():
    assert _share("WIGThrustAltitude-v0", "pid_throttle", "none", 20, "success") >= 0.9
    assert _share("WIGThrustAltitude-v0", "open_loop", "none", 20, "success") <= 0.1


#: Where a controller breaks the moderate-turbulence criterion under a +-10 % parameter
#: error (measured share of contacts on SEEDS in the xfail reason). None with wig-gym
#: 0.3's gains (tuned at the marine default rung, flown here at the legacy 1.25 v_ref) and
#: the two-sided limiter; wig-gym 0.2's PID (stall-side limiter only) had 6 % contacts with
#: mu or i_y 10 % high.
_BREAKS: dict[tuple[str, str, float], str] = {}


def _perturbation_cases():
    for name in ("pid", "lqr"):
        for field in ("mu", "iy_over_c", "cm_alpha_scale"):
            for factor in (0.9, 1.1):
                reason = _BREAKS.get((name, field, factor))
                marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
                yield pytest.param(name, field, factor, marks=marks,
                                   id=f"{name}-{field}-{factor}")


@pytest.mark.parametrize(("name", "field", "factor"), list(_perturbation_cases()))
def test_robust_to_parameter_errors(name, field, factor):
    # The controllers keep their nominal (X113) gains, trims, schedules and (LQR)
    # estimator model; the plant flies mu, i_y or C_m,alpha 10 % off. The issue's
    # moderate-turbulence criterion, 100 seeded episodes.
    p = dataclasses.replace(X113, **{field: getattr(X113, field) * factor})
    out = _outcome("WIGHeight-v0", name, "moderate", 100, params=p)
    assert out.surface_contact.mean() <= 0.05


def test_registry_names_match():
    assert set(CONTROLLERS) == {n for names in APPLICABLE.values() for n in names}


#: A strong up-gust in calm air: +6 m/s (up), 1-cosine over 30 m, 10 s into the episode
#: (the speed ramp done). The craft rises with it while the height loop holds the nose
#: down: theta - gamma falls to about -11.5 deg (-0.2 rad: the envelope's ALPHA_MIN_RAD)
#: with the stall-side limiter alone.
UP_GUST = {"gust_level": "none", "gust": {"kind": "1-cosine", "amplitude_mps": 8.0,
                                          "half_width_m": 15.0, "component": "vertical",
                                          "start_s": 10.0}}


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_two_sided_alpha_limiter_keeps_a_strong_up_gust_in_the_envelope(name):
    env = gym.make("WIGHeight-v0")
    alpha_low = END_CAUSES.index("alpha_low")
    # The low side disabled (the old one-sided limiter): every episode leaves the envelope
    # at low alpha.
    old = run_batch("WIGHeight-v0", make_controller(name, env, low_alpha_limit=False),
                    SEEDS[0], 4, UP_GUST)
    assert (old.end_cause == alpha_low).all()
    # Both sides: every episode flies to the end.
    new = run_batch("WIGHeight-v0", make_controller(name, env), SEEDS[0], 4, UP_GUST)
    assert not new.terminated.any() and (new.steps == C.EPISODE_STEPS).all()
    # ... with alpha held near the floor (one episode, single env: theta - gamma).
    ctl = make_controller(name, env)
    obs, info = env.reset(seed=SEEDS[0], options=UP_GUST)
    lowest = np.inf
    while True:
        a, _ = ctl.predict(obs)
        obs, _, term, trunc, info = env.step(a)
        lowest = min(lowest, np.radians(info["pitch_deg"] - info["flight_path_deg"]))
        if term or trunc:
            break
    # near the floor (at most 0.02 rad above it), never near the envelope's edge
    assert C.ALPHA_MIN_RAD + 0.01 < lowest < alpha_floor() + 0.02


@pytest.mark.parametrize("name", ["open_loop", "autothrottle", "pid", "lqr"])
def test_the_design_model_is_the_given_vehicle_not_the_flown_one(name):
    # An env flying a perturbed vehicle; the controller designed for X113 uses X113's
    # trims (and, LQR, X113's schedule), the default one the env's own vehicle.
    flown = dataclasses.replace(X113, mu=X113.mu * 1.1, cm_alpha_scale=0.9)
    env = gym.make("WIGHeight-v0", params=flown)
    nominal = make_controller(name, env, design=X113)
    own = make_controller(name, env)
    assert nominal.params is X113 and own.params is flown
    obs, _ = env.reset(seed=SEEDS[0])
    target = float(decode(obs[None])["height"][0] - decode(obs[None])["height_error"][0])
    if name in ("open_loop", "autothrottle"):
        _, s_nom = nominal.predict(obs)
        _, s_own = own.predict(obs)
        assert s_nom[0, :2] == pytest.approx(trim_at(X113, target)[:2], abs=1e-12)
        assert s_own[0, :2] == pytest.approx(trim_at(flown, target)[:2], abs=1e-12)
        assert not np.allclose(s_nom[0, :2], s_own[0, :2])
    elif name == "pid":
        h = np.array([target])
        assert np.array_equal(nominal._trims(h, np.ones(1)),
                              CONTROLLERS["pid"](X113)._trims(h, np.ones(1)))
        assert not np.allclose(nominal._trims(h, np.ones(1)), own._trims(h, np.ones(1)))
    else:
        ref = schedule_cached(X113, C.DT_S, nominal.speed.target, nominal.design,
                              tuple(nominal.g[k] for k in WEIGHT_KEYS))
        assert nominal.schedule is ref
        assert not np.allclose(nominal.schedule.schedules[0].u_trim,
                               own.schedule.schedules[0].u_trim)
    with pytest.raises(TypeError, match="VehicleParams"):
        make_controller(name, env, design="X113")


def test_speed_ratio_is_the_commanded_cruise_speed_and_the_lqr_design_point():
    env = gym.make("WIGHeight-v0")
    for name in ("pid", "lqr"):
        default = make_controller(name, env)
        assert default.speed.target == controller_gains(name)["speed_ratio"]
        c = make_controller(name, env, speed_ratio=1.1)
        assert c.speed.target == 1.1
        # The command ramps from v_ref to the target and stays there.
        v = np.ones(1)
        for _ in range(200):
            v = c.speed(v)
        assert v[0] == 1.1
        with pytest.raises(ValueError, match="speed_ratio"):
            make_controller(name, env, speed_ratio=2.0)
    lqr = make_controller("lqr", env, speed_ratio=1.1)
    assert lqr.schedule.ratios == (1.0, 1.1)
    # The fast schedule is designed at 1.1 v_ref (level trims at that speed).
    assert lqr.schedule.schedules[1].x_trim[:, 0] == pytest.approx(1.1 * X113.v_ref)
    # Slower than v_ref too (the command ramps down).
    slow = make_controller("pid", env, speed_ratio=0.95)
    v = np.ones(1)
    for _ in range(200):
        v = slow.speed(v)
    assert v[0] == 0.95


def test_the_design_turbulence_follows_the_env_conditions():
    # Default envs fly marine turbulence: the design takes the marine model at the
    # conditions' 10 m wind (at 1 chord); MIL-F-8785C conditions give MIL's model; no
    # turbulence gives the floor. The PID's complementary filter follows (5 L_u / V).
    mod = {"gust_level": "moderate"}
    cases = {"marine": (mod, "marine", False), "mil": ({**mod, **LEGACY_0_1}, "mil-f-8785c",
                                                       False),
             "calm": ({"gust_level": "none"}, "marine", True),
             "no wind": ({**mod, "wind_speed_mps": 0.0}, "marine", True)}
    k_c = {}
    for key, (kw, model, floor) in cases.items():
        env = gym.make("WIGHeight-v0", **kw)
        for name in ("pid", "lqr"):
            c = make_controller(name, env)
            assert c.design.model == model and c.design.floor == floor, (key, name)
        k_c[key] = make_controller("pid", env)._k_c
        if key == "marine":
            assert c.design.u10_mps == env.unwrapped.engine.conditions.u10_mps == 6.7
    assert k_c["marine"] != k_c["mil"]  # L_u: 58 m (marine at 1 c) against 23 m (MIL)
    lqr = make_controller("lqr", gym.make("WIGHeight-v0", **mod))
    mil = make_controller("lqr", gym.make("WIGHeight-v0", **mod, **LEGACY_0_1))
    assert lqr.schedule.gust.p[2, 2] < mil.schedule.gust.p[2, 2]  # marine 6.7 m/s is milder
    # An explicit design overrides the env's; a bad one is a clear error.
    assert make_controller("lqr", gym.make("WIGHeight-v0"),
                           design_conditions=LEGACY_DESIGN_TURBULENCE).design == mil.design
    with pytest.raises(ValueError, match="design conditions"):
        design_turbulence("stormy")
