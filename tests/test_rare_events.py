"""Rare contact probabilities (agents/rare_events.py, tools/rare_events.py,
results/rare): subset simulation against exact answers and against brute force."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import special, stats

from agents.metrics import wilson_interval
from agents.rare_events import (
    SubsetRun,
    predicted_cost_ratio,
    repeated_subset_simulation,
    subset_simulation,
)

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "results" / "rare"


class Halfspace:
    """g(z) = b - a.z / |a| in 300 dimensions: P(g <= 0) = Phi(-b) exactly."""

    def __init__(self, b: float, dim: int = 300) -> None:
        self.b, self.dim, self.episodes = b, dim, 0
        self.a = np.random.default_rng(5).normal(size=dim)
        self.a /= np.linalg.norm(self.a)

    def scores(self, z: np.ndarray) -> np.ndarray:
        self.episodes += len(z)
        return self.b - z @ self.a


@pytest.mark.parametrize("p_true", [1e-3, 1e-4])
def test_subset_simulation_interval_contains_an_exact_probability(p_true):
    prob = Halfspace(-special.ndtri(p_true))
    est = repeated_subset_simulation(prob, runs=10, seed=1, n=500, p0=0.1)
    assert est.ci[0] <= p_true <= est.ci[1], (est.p, est.ci)
    assert est.p == pytest.approx(p_true, rel=0.5)
    # And far cheaper than brute force for its precision at 1e-4.
    assert est.episodes < 10 * 500 * 5


def test_a_probability_above_p0_is_plain_monte_carlo():
    prob = Halfspace(-special.ndtri(0.3))
    run = subset_simulation(prob, n=1000, p0=0.1, rng=np.random.default_rng(0))
    assert run.levels == 1 and run.episodes == 1000
    assert abs(run.p - 0.3) < 4 * math.sqrt(0.3 * 0.7 / 1000)


def test_bad_settings_are_value_errors():
    prob = Halfspace(3.0)
    with pytest.raises(ValueError, match="p0"):
        subset_simulation(prob, n=1000, p0=0.3)
    with pytest.raises(ValueError, match="n must"):
        subset_simulation(prob, n=5, p0=0.2)
    with pytest.raises(ValueError, match="runs"):
        repeated_subset_simulation(prob, runs=1)


def test_predicted_cost_ratio_by_hand():
    # Two runs 1e-3 and 3e-3 (3 levels): mean 2e-3, sample variance 2e-6, CoV^2 = 0.5.
    runs = [SubsetRun(p, (0.5, 0.2, 0.0), (0.1, 0.1, p / 0.01), (0.5, 0.5), 2800, 3)
            for p in (1e-3, 3e-3)]
    # At 1e-4: 4 levels, CoV^2 = 0.5 * 4 / 3, one run 1000 (1 + 3 * 0.9) = 3700 episodes.
    want = (1 - 1e-4) / (1e-4 * (0.5 * 4 / 3) * 3700)
    assert predicted_cost_ratio(1e-4, runs, 1000, 0.1) == pytest.approx(want, rel=1e-12)


def test_subset_simulation_in_the_env_agrees_with_brute_force_at_a_toy_budget():
    """WIGHeight-v0 at gale with the PID (about 4 % contacts on the report seeds)."""
    import gymnasium as gym

    from agents.evaluation import build_controller
    from agents.rare_events import ContactProblem, brute_force

    pol = build_controller("pid", gym.make("WIGHeight-v0"))
    prob = ContactProblem("WIGHeight-v0", "gale", pol, batch=400)
    k, n = brute_force(prob, 800, 3_500_000)
    lo, hi = wilson_interval(k, n)
    est = repeated_subset_simulation(prob, runs=4, seed=3, n=200, p0=0.1)
    # The two intervals overlap (each is a 95 % interval of the same probability).
    assert est.ci[0] <= hi and lo <= est.ci[1], ((k, n), est.p, est.ci)


def _committed():
    return sorted(RAW.glob("*.json")) if RAW.is_dir() else []


VALIDATED = [p for p in _committed()
             if "brute_force" in json.loads(p.read_text())]


@pytest.mark.parametrize("path", VALIDATED, ids=[p.stem for p in VALIDATED])
def test_committed_subset_simulation_interval_contains_the_brute_force_estimate(path):
    d = json.loads(path.read_text())
    bf = d["brute_force"]
    p_bf = bf["contacts"] / bf["episodes"]
    ps = np.array([r["p"] for r in d["subset_simulation"]["runs"]])
    h = stats.t.ppf(0.975, len(ps) - 1) * ps.std(ddof=1) / math.sqrt(len(ps))
    assert ps.mean() - h <= p_bf <= ps.mean() + h, (p_bf, ps.mean(), h)
    assert bf["episodes"] <= 100_000 and 1e-4 <= p_bf <= 1e-2
    assert sum(bf["contacts_per_batch"]) == bf["contacts"] == len(bf["contact_seeds"])


@pytest.mark.parametrize("path", VALIDATED, ids=[p.stem for p in VALIDATED])
def test_committed_brute_force_counts_reproduce(path):
    """The first batch of the committed brute force, flown again: the same contacts."""
    import gymnasium as gym

    from agents.batch_rollout import run_batch
    from agents.evaluation import build_controller

    d = json.loads(path.read_text())
    bf = d["brute_force"]
    pol = build_controller(d["controller"], gym.make(d["env_id"]))
    res = run_batch(d["env_id"], pol, bf["seed"], bf["batch"], {"gust_level": d["gust_level"]})
    seeds = (bf["seed"] + np.flatnonzero(res.surface_contact)).tolist()
    assert int(res.surface_contact.sum()) == bf["contacts_per_batch"][0]
    assert seeds == [s for s in bf["contact_seeds"] if s < bf["seed"] + bf["batch"]]


def test_rare_event_table_is_what_the_raw_files_make():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, str(ROOT / "tools" / "rare_events.py"), "check"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
