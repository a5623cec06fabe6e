"""eval.py's metrics on hand-made trajectories (values worked out by hand)."""

import math

import numpy as np
import pytest

from agents.metrics import Trajectory, aggregate, bootstrap_ci, episode_metrics


def traj(h, ref, actions=None, rewards=None, dt=0.1, **flags):
    n = len(h)
    return Trajectory(t=dt * np.arange(1, n + 1), h=np.asarray(h, float),
                      ref=np.asarray(ref, float),
                      actions=np.zeros((n, 2)) if actions is None else np.asarray(actions, float),
                      rewards=np.ones(n) if rewards is None else np.asarray(rewards, float),
                      success=flags.get("success", True),
                      surface_contact=flags.get("surface_contact", False),
                      terminated=flags.get("terminated", False))


def test_rms_return_and_flags():
    m = episode_metrics(traj([1.0, 1.2, 0.8, 1.0], [1.0] * 4, rewards=[1, 0.5, 0.5, 1],
                             surface_contact=True, success=False), band_m=0.05)
    assert m["rms_height_error_m"] == pytest.approx(math.sqrt((0 + 0.04 + 0.04 + 0) / 4))
    assert m["return"] == pytest.approx(3.0)
    assert m["surface_contact"] == 1.0 and m["success"] == 0.0


def test_settling_time_and_overshoot_of_a_step_up():
    # Climb from 1.0 to a 2.0 reference: overshoot to 2.3, settles inside 0.1 from step 6.
    h = [1.2, 1.8, 2.3, 2.2, 1.95, 2.05, 2.02, 1.99, 2.0, 2.0]
    m = episode_metrics(traj(h, [2.0] * 10), band_m=0.1, h_start_m=1.0)
    assert m["overshoot_m"] == pytest.approx(0.3)
    assert m["settling_time_s"] == pytest.approx(0.5)  # last outside at step 4 (t=0.4)
    never = episode_metrics(traj([1.0] * 9 + [3.0], [2.0] * 10), band_m=0.1, h_start_m=1.0)
    assert math.isnan(never["settling_time_s"])


def test_metrics_follow_the_last_reference_change():
    # Reference steps down at step 4 (t = 0.4 s): overshoot measured below the new one.
    h = [1.0, 1.0, 1.0, 1.0, 0.8, 0.58, 0.48, 0.5, 0.5]
    ref = [1.0] * 4 + [0.5] * 5
    m = episode_metrics(traj(h, ref), band_m=0.05)
    assert m["overshoot_m"] == pytest.approx(0.02)
    assert m["settling_time_s"] == pytest.approx(0.7 - 0.4)  # inside from t = 0.7 s


def test_control_effort_and_variation():
    a = [[0.0, 0.5], [1.0, 0.5], [1.0, -0.5]]
    m = episode_metrics(traj([1, 1, 1], [1, 1, 1], actions=a), band_m=0.1)
    assert m["control_effort"] == pytest.approx((0.25 + 1.25 + 1.25) / 3)
    assert m["control_variation"] == pytest.approx((1.0 + 1.0) / 2)


def test_bootstrap_ci_brackets_the_mean_and_shrinks_with_n():
    rng = np.random.default_rng(0)
    small = rng.normal(5.0, 1.0, 20)
    big = rng.normal(5.0, 1.0, 2000)
    lo, hi = bootstrap_ci(small)
    assert lo < small.mean() < hi
    blo, bhi = bootstrap_ci(big)
    assert (bhi - blo) < (hi - lo) / 4
    assert bootstrap_ci(np.array([2.0, 2.0, 2.0])) == (2.0, 2.0)


def test_aggregate_rates():
    rows = [episode_metrics(traj([1, 1], [1, 1], success=s, surface_contact=not s), band_m=0.1)
            for s in (True, True, False, True)]
    agg = aggregate(rows)
    assert agg["success"] == pytest.approx(0.75)
    assert agg["surface_contact"] == pytest.approx(0.25)
    assert agg["episodes"] == 4
    with pytest.raises(ValueError, match="rows"):
        aggregate([])


def test_trajectory_validates_lengths():
    with pytest.raises(ValueError, match="ref"):
        Trajectory(t=np.arange(3.0), h=np.zeros(3), ref=np.zeros(2), actions=np.zeros((3, 1)),
                   rewards=np.zeros(3), success=True, surface_contact=False, terminated=False)
