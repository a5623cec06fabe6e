"""eval.py's metrics on hand-made trajectories (values worked out by hand)."""

import math

import numpy as np
import pytest

from agents.metrics import (
    WARMUP_S,
    Trajectory,
    aggregate,
    bootstrap_ci,
    cvar,
    episode_metrics,
    mean_ci,
    row_stats,
    wilson_interval,
)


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


# ------------------------------------------------------------- the report statistics
@pytest.mark.parametrize(("k", "n", "low", "high"), [
    # Newcombe (1998), "Two-sided confidence intervals for the single proportion",
    # Statistics in Medicine 17:857-872, Table I, method 3 (Wilson score, no correction).
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
])
def test_wilson_interval_matches_the_published_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert round(lo, 4) == low and round(hi, 4) == high


def test_wilson_interval_matches_scipy_and_its_edges():
    from scipy.stats import binomtest

    for n in (1, 5, 37, 300):
        for k in sorted({0, 1, n // 3, n // 2, n - 1, n}):
            ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
            lo, hi = wilson_interval(k, n)
            assert lo == pytest.approx(ci.low, abs=1e-12)
            assert hi == pytest.approx(ci.high, abs=1e-12)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    with pytest.raises(ValueError, match="k <= n"):
        wilson_interval(3, 2)


def test_cvar_is_the_mean_of_the_worst_tenth():
    assert cvar(np.arange(1.0, 11.0)) == 1.0  # ceil(0.1 * 10) = 1 episode
    assert cvar(np.arange(20.0)) == 0.5  # the worst 2 of 20: 0 and 1
    assert cvar(np.arange(15.0)) == 0.5  # ceil(1.5) = 2
    assert cvar([5.0, -3.0, 7.0], alpha=0.5) == pytest.approx(1.0)  # ceil(1.5) = 2: -3, 5
    assert cvar([4.0]) == 4.0 and math.isnan(cvar([]))
    with pytest.raises(ValueError, match="alpha"):
        cvar([1.0], alpha=0.0)


def test_mean_ci_is_the_t_interval():
    from scipy.stats import t

    x = np.array([1.0, 2.0, 4.0, 7.0, 11.0])
    lo, hi = mean_ci(x)
    ref = t.interval(0.95, len(x) - 1, loc=x.mean(), scale=x.std(ddof=1) / math.sqrt(len(x)))
    assert (lo, hi) == pytest.approx(ref, rel=1e-12)
    assert mean_ci([3.0, 3.0]) == (3.0, 3.0) and mean_ci([2.0]) == (2.0, 2.0)


def _ep(success=0, terminated=0, t_end=60.0, ret=1.0, cause="none", contact=0):
    return {"success": success, "terminated": terminated, "surface_contact": contact,
            "t_end_s": t_end, "returns": ret, "cost": 2.0 * terminated,
            "rms_height_error_m": 0.1, "mean_sq_action_change": 0.01,
            "end_cause_name": cause, "min_clearance_m": 0.5}


def test_row_stats_counts_rates_causes_and_the_warm_up():
    eps = ([_ep(success=1, ret=10.0)] * 6
           + [_ep(terminated=1, t_end=4.0, ret=-5.0, cause="surface_contact", contact=1)] * 2
           + [_ep(terminated=1, t_end=10.0, ret=-1.0, cause="too_high")]
           + [_ep(terminated=1, t_end=33.3, ret=0.0, cause="surface_contact", contact=1)])
    s = row_stats(eps)
    assert s["episodes"] == 10 and s["success"] == 0.6 and s["success_count"] == 6
    assert (s["success_ci_low"], s["success_ci_high"]) == wilson_interval(6, 10)
    assert s["early_end"] == 0.4 and s["surface_contact"] == 0.3
    # At or before WARMUP_S (10 s) counts as warm-up: 2 at 4 s and 1 at 10 s.
    assert WARMUP_S == 10.0
    assert s["early_end_warmup_count"] == 3 and s["early_end_after_count"] == 1
    assert s["early_end_causes"] == {"surface_contact": 3, "too_high": 1}
    assert list(s["early_end_causes"]) == ["surface_contact", "too_high"]
    assert s["return"] == pytest.approx((60 - 10 - 1 + 0) / 10)
    assert s["cvar10"] == -5.0 and s["cost"] == pytest.approx(0.8)
    assert s["action_change"] == pytest.approx(0.01)
    with pytest.raises(ValueError, match="episodes"):
        row_stats([])
