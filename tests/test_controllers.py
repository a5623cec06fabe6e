"""Classical baselines: LQR stability from our linearisation, closed-loop task performance."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401
from agents.controllers import APPLICABLE, CONTROLLERS, decode, load_gains, make_controller
from agents.lqr_design import design_point, design_schedule
from agents.rollout import run_episode
from wig_gym.envs import constants as C
from wig_gym.physics import X113

#: Test seeds: disjoint from the tuning seeds (500_000+) and eval.py's (1_000_000+).
SEEDS = tuple(range(2_000_000, 2_000_100))


def test_lqr_closed_loop_is_stable_at_every_scheduled_height():
    heights = np.geomspace(0.1, 3.0, 30)
    sched = design_schedule(X113, heights)
    assert np.abs(sched.closed_loop_eigs).max() < 1.0
    # ... and not only at the design points: interpolated gains on the plant in between.
    for h in np.geomspace(0.11, 2.9, 17):
        k, _, _, _ = design_point(float(h))
        ki, _, _ = sched.at(float(h))
        assert np.allclose(k, ki, rtol=0.25, atol=0.05 * np.abs(k).max())


def test_open_loop_is_unstable_in_the_transition_regime_and_lqr_is_not():
    # The discrete plant at h/c = 1 has an eigenvalue outside the unit circle (P-branch).
    from scipy.linalg import expm

    from wig_gym.physics import linearize, trim

    a, _ = linearize(trim(1.0))
    assert np.abs(np.linalg.eigvals(expm(a * C.DT_S / X113.t_n))).max() > 1.0
    _, _, _, eig = design_point(1.0)
    assert np.abs(eig).max() < 1.0


def test_decode_inverts_the_observation_scaling():
    env = gym.make("WIGHeight-v0")
    obs, info = env.reset(seed=3)
    d = decode(obs[None])
    assert d["height"][0] * X113.chord == pytest.approx(info["height_m"], rel=1e-5)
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
    g = load_gains()
    assert {"autothrottle", "pid", "pid_throttle"} <= set(g)
    assert all(v > 0 for sec in g.values() for v in sec.values())


def _share(env_id, name, level, n, key, params=X113):
    env = gym.make(env_id, params=params)
    ctrl = make_controller(name, env)
    hits = [getattr(run_episode(env, ctrl, s, {"gust_level": level}), key) for s in SEEDS[:n]]
    return float(np.mean(hits))


@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_height_hold_keeps_off_the_surface_in_light_turbulence(name):
    assert _share("WIGHeight-v0", name, "light", 100, "surface_contact") <= 0.05


def test_open_loop_does_not_hold_height_in_light_turbulence():
    assert _share("WIGHeight-v0", "open_loop", "light", 30, "surface_contact") > 0.2


def test_moderate_turbulence_ranks_the_controllers():
    # MIL-F-8785C moderate at 1-3 m is beyond every classical baseline here (README):
    # the test pins the ordering, not a success.
    c = {n: _share("WIGHeight-v0", n, "moderate", 20, "surface_contact")
         for n in ("open_loop", "pid", "lqr")}
    assert c["lqr"] < c["pid"] and c["lqr"] < c["open_loop"]
    assert c["lqr"] <= 0.5


def test_airspeed_hold_stabilises_the_p_branch():
    # The note (conclusion 3): "artificial stabilization can be obtained by an airspeed-hold
    # system". Linear check with the tuned proportional gain: every root of the closed
    # loop is stable across the transition regime where the open loop's P-branch is not.
    from wig_gym.physics import linearize, trim

    kp = load_gains()["autothrottle"]["kp_v"]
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
    assert _share("WIGFlare-v0", "open_loop", "none", 20, "success") == 0.0


def test_thrust_only_altitude_changes():
    assert _share("WIGThrustAltitude-v0", "pid_throttle", "none", 20, "success") >= 0.9
    assert _share("WIGThrustAltitude-v0", "open_loop", "none", 20, "success") <= 0.1


@pytest.mark.parametrize("field", ["mu", "iy_over_c"])
@pytest.mark.parametrize("factor", [0.9, 1.1])
@pytest.mark.parametrize("name", ["pid", "lqr"])
def test_robust_to_parameter_errors(field, factor, name):
    # The controllers keep their nominal (X113) gains and trims; the plant is perturbed.
    p = dataclasses.replace(X113, **{field: getattr(X113, field) * factor})
    env = gym.make("WIGHeight-v0", params=p)
    ctrl = CONTROLLERS[name](X113, 2)
    hits = [run_episode(env, ctrl, s, {"gust_level": "light"}).surface_contact
            for s in SEEDS[:20]]
    assert np.mean(hits) <= 0.1


def test_registry_names_match():
    assert set(CONTROLLERS) == {n for names in APPLICABLE.values() for n in names}
