"""The MPC baseline (agents/mpc.py) and its committed comparison (results/mpc/)."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wig_gym  # noqa: F401  (registers the envs)
from agents.batch_rollout import run_batch
from agents.controllers import make_controller
from agents.metrics import wilson_interval

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import mpc_compare  # noqa: E402

RESULTS = ROOT / "results" / "mpc"
TOL = 2e-3  # chords, rad and throttle units: OSQP's tolerances (eps 1e-4) with margin


@pytest.fixture(scope="module")
def committed():
    rows, meta = mpc_compare.read(RESULTS)
    return rows, meta


def _by(rows, name):
    return [r for r in rows if r["controller"] == name]


def test_mpc_contact_rate_wilson_upper_below_lqr_wilson_lower(committed):
    rows, meta = committed
    mpc, lqr = _by(rows, "mpc"), _by(rows, "lqr")
    assert len(mpc) == len(lqr) == meta["seeds"]["count"] == 300
    assert [r["seed"] for r in mpc] == [r["seed"] for r in lqr]
    assert mpc[0]["seed"] >= 1_000_000  # report seeds
    _, mpc_hi = wilson_interval(sum(r["surface_contact"] for r in mpc), len(mpc))
    lqr_lo, _ = wilson_interval(sum(r["surface_contact"] for r in lqr), len(lqr))
    assert mpc_hi < lqr_lo, (mpc_hi, lqr_lo)


def test_live_rerun_of_three_report_seeds_reproduces_the_committed_rows(committed):
    rows, meta = committed
    env_id, kw, seed0 = meta["env_id"], meta["env_kwargs"], meta["seeds"]["first"]
    probe = gym.make(env_id, **kw)
    for name in ("mpc", "lqr"):
        out = run_batch(env_id, make_controller(name, probe), seed0, 3, **kw)
        want = _by(rows, name)[:3]
        assert [r["seed"] for r in want] == [seed0, seed0 + 1, seed0 + 2]
        for i, r in enumerate(want):
            assert float(out.returns[i]) == r["return"], (name, i)
            assert int(out.surface_contact[i]) == r["surface_contact"], (name, i)
            assert int(out.steps[i]) == r["steps"], (name, i)


def _low_target_flare(seed0: int = 2_000_000):
    env = gym.make("WIGFlare-v0", gust_level="severe")
    for seed in range(seed0, seed0 + 50):
        obs, info = env.reset(seed=seed)
        if info["target_height_m"] / env.unwrapped.params.chord < 0.25:
            return env, obs
    raise AssertionError("no low-target episode among the seeds")  # pragma: no cover


def test_constraints_hold_in_the_mpcs_own_predictions_over_a_closed_loop_run():
    env, obs = _low_target_flare()
    ctl = make_controller("mpc", env)
    lim = ctl.params.elevator_limit
    k0 = ctl.clearance_from - 1
    active = 0
    for _ in range(250):
        a, _ = ctl.predict(obs)
        p = ctl.last_prediction[0]
        if p["ok"]:
            for side in ("stern", "bow"):
                slack = p[f"clearance_{side}_c"][k0:] - p[f"margin_{side}_c"][k0:]
                assert slack.min() >= -TOL, (side, slack.min())
            assert p["alpha_rad"].min() >= ctl._a_lo - TOL
            assert p["alpha_rad"].max() <= ctl._a_hi + TOL
            assert p["throttle"].min() >= -TOL and p["throttle"].max() <= 1 + TOL
            assert np.abs(p["elevator_rad"]).max() <= lim + TOL
            # The first planned input is the action flown.
            assert abs(2 * p["throttle"][0] - 1 - a[0]) < 1e-5 + 2 * TOL
            assert abs(p["elevator_rad"][0] / lim - a[1]) < 1e-5 + TOL / lim
            active += bool(np.any(p["dual_clearance"] < -1e-9))
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    assert active > 0, "the clearance constraint never bound: the check checked nothing"
    assert ctl.solves[0] > 0


def test_infeasible_qp_falls_back_to_the_lqr_action_and_is_counted():
    env = gym.make("WIGFlare-v0", gust_level="severe")
    obs, _ = env.reset(seed=2_000_100)
    obs = np.array(obs, dtype=np.float64)
    obs[1] = 0.03 - 1.0  # c.g. at 0.03 c: the tightened clearance cannot be reached
    mpc = make_controller("mpc", env, z=10.0)
    lqr = make_controller("lqr", env)
    a_mpc, _ = mpc.predict(obs)
    a_lqr, _ = lqr.predict(obs)
    assert mpc.solves[0] == 1
    assert mpc.infeasible_count[0] == 1 and mpc.fallback_count[0] == 1
    assert not mpc.last_prediction[0]["ok"]
    np.testing.assert_array_equal(a_mpc, a_lqr)
    # The same state with the constraint reachable (z = 0, from the horizon's end) solves.
    ok = make_controller("mpc", env, z=0.0, clearance_from=20)
    ok.predict(np.array(env.reset(seed=2_000_100)[0]))
    assert ok.fallback_count[0] == 0


@pytest.mark.parametrize("kw, name", [
    ({"horizon": 0}, "horizon"), ({"horizon": 2.5}, "horizon"), ({"z": -1.0}, "z"),
    ({"z": float("nan")}, "z"), ({"q_h_scale": 0.0}, "q_h_scale"),
    ({"clearance_from": 40}, "clearance_from"), ({"sea_sigma_c": -0.1}, "sea_sigma_c"),
    ({"max_iter": 0}, "max_iter"), ({"eps": 1.0}, "eps"),
])
def test_bad_constructor_input_raises_valueerror_naming_the_parameter(kw, name):
    env = gym.make("WIGFlare-v0")
    with pytest.raises(ValueError, match=name):
        make_controller("mpc", env, **kw)


def test_thrust_altitude_is_refused_with_a_clear_valueerror():
    with pytest.raises(ValueError, match="WIGThrustAltitude-v0"):
        make_controller("mpc", gym.make("WIGThrustAltitude-v0"))
