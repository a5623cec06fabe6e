"""Ray Tune sweeps (agents/sweep.py): IQM and stratified bootstrap by hand, and a tiny
sweep end to end on local Ray followed by eval.py --sweep."""

import importlib
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.sweep import (
    iqm,
    load_sweep_config,
    performance_profile,
    probability_of_improvement,
    run_config_for,
    stratified_bootstrap_ci,
    summarise,
    trial_complete,
)

ROOT = Path(__file__).resolve().parent.parent


def test_iqm_by_hand():
    # n = 4: drop 1 at each end -> mean(2, 3) = 2.5
    assert iqm(np.array([4.0, 1.0, 3.0, 2.0])) == 2.5
    # n = 8: drop 2 at each end -> mean(2, 3, 4, 5) = 3.5; outliers do not matter
    assert iqm(np.array([0, 1, 2, 3, 4, 5, 6, 700.0])) == 3.5
    # n = 5: floor(5/4) = 1 at each end -> mean(2, 3, 10) = 5
    assert iqm(np.array([1.0, 2.0, 3.0, 10.0, 1000.0])) == 5.0
    # n = 3: nothing trimmed -> plain mean
    assert iqm(np.array([1.0, 2.0, 6.0])) == 3.0
    # 2-D (runs x tasks) is pooled: [0, 0, 10, 10] -> mean(0, 10) = 5
    assert iqm(np.array([[0.0, 10.0], [0.0, 10.0]])) == 5.0


def test_stratified_bootstrap_by_hand():
    # Identical runs: every resample is the same, the CI collapses onto the point.
    assert stratified_bootstrap_ci(np.full(5, 7.0)) == (7.0, 7.0, 7.0)
    # One run: no resampling possible.
    assert stratified_bootstrap_ci(np.array([3.0])) == (3.0, 3.0, 3.0)
    # Two runs {0, 10}: resample means are 0, 5, 10 with probability 1/4, 1/2, 1/4, so
    # the 2.5 % and 97.5 % quantiles are 0 and 10.
    m, lo, hi = stratified_bootstrap_ci(np.array([0.0, 10.0]), reps=4000)
    assert (m, lo, hi) == (5.0, 0.0, 10.0)
    # Stratification: task A's runs all score 0, task B's all 10. Resampling within each
    # task keeps two 0s and two 10s, so IQM([0, 0, 10, 10]) = 5 in every resample; an
    # unstratified bootstrap over the four scores would not be constant.
    scores = np.array([[0.0, 10.0], [0.0, 10.0]])
    assert stratified_bootstrap_ci(scores) == (5.0, 5.0, 5.0)
    # Reproducible with the seed, and the point estimate lies in its interval.
    x = np.array([1.0, 4.0, 2.0, 8.0, 5.0, 7.0])
    a = stratified_bootstrap_ci(x, seed=3)
    assert a == stratified_bootstrap_ci(x, seed=3) and a[1] <= a[0] <= a[2]


def _rliable(module: str):
    """rliable's ``module``: required in CI (the ``stats`` extra), else skipped."""
    if os.environ.get("CI"):
        return importlib.import_module(module)
    return pytest.importorskip(module)


def test_iqm_equals_rliables_to_1e_12():
    metrics = _rliable("rliable.metrics")
    rng = np.random.default_rng(0)
    for shape in ((7, 3), (10, 1), (5, 4), (4, 2)):
        x = rng.normal(size=shape) * 100.0
        assert abs(iqm(x) - float(metrics.aggregate_iqm(x))) <= 1e-12 * max(1.0, abs(iqm(x)))


def test_probability_of_improvement_equals_rliables():
    metrics = _rliable("rliable.metrics")
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(10, 3)), rng.normal(0.3, 1.0, size=(5, 3))
    y[0, 0] = x[0, 0]  # a tie
    assert abs(probability_of_improvement(x, y)
               - float(metrics.probability_of_improvement(x, y))) <= 1e-12
    assert probability_of_improvement(x, x) == 0.5
    # By hand: X = {1, 3}, Y = {2}: one of two pairs is higher.
    assert probability_of_improvement(np.array([1.0, 3.0]), np.array([2.0])) == 0.5
    assert probability_of_improvement(np.array([3.0]), np.array([2.0, 3.0])) == 0.75


def test_stratified_bootstrap_ci_endpoints_agree_with_rliables_within_3_mc_errors():
    library = _rliable("rliable.library")
    metrics = _rliable("rliable.metrics")
    x = np.random.default_rng(2).normal(size=(10, 3)) * 50.0
    reps = 2000
    # The Monte-Carlo error of each endpoint, from repeated bootstraps of ours.
    ours = np.array([stratified_bootstrap_ci(x, iqm, reps=reps, seed=s)[1:] for s in range(12)])
    se = ours.std(axis=0, ddof=1)
    np.random.seed(0)  # noqa: NPY002 - rliable draws from numpy's global generator
    _, cis = library.get_interval_estimates({"a": x}, metrics.aggregate_iqm, reps=reps)
    theirs = cis["a"][:, 0]
    # Two independent estimates of each endpoint: the difference's sd is sqrt(2) se.
    assert np.all(np.abs(ours[0] - theirs) <= 3.0 * np.sqrt(2.0) * se), (ours[0], theirs, se)


def test_performance_profile_and_summary_by_hand():
    assert performance_profile(np.array([1.0, 2.0, 3.0, 4.0]), np.array([0, 2, 4])).tolist() \
        == [1.0, 0.5, 0.0]
    rows = [{"task": "T", "algo": "ppo", "seed": s, "return": r, "success": float(s % 2)}
            for s, r in enumerate([1.0, 2.0, 3.0, 4.0])]
    (s,) = summarise(rows, reps=200)
    assert s["return_iqm"] == 2.5 and s["success_iqm"] == 0.5 and s["seeds"] == 4


def _write_cfg(tmp_path: Path, seeds: list[int]) -> Path:
    cfg = {"name": "tiny", "tasks": ["WIGHeight-v0"], "algos": ["ppo"], "seeds": seeds,
           "budget": {"timesteps": 1024}, "n_envs": 2, "vec_env": "native",
           "checkpoint_freq": 512, "eval_freq": 100_000, "n_eval_episodes": 1,
           "num_cpus": 2, "max_failures": 1}
    p = tmp_path / "tiny.yml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def test_config_validation(tmp_path):
    cfg = load_sweep_config(_write_cfg(tmp_path, [0, 1]), tmp_path / "store")
    trials = cfg.trials()
    assert len(trials) == 2 and {t["seed"] for t in trials} == {0, 1}
    # The run folder is a function of the trial's config only.
    assert run_config_for(trials[1]).run_dir == \
        tmp_path / "store" / "trials" / "default" / "WIGHeight-v0_ppo_seed1"
    bad = tmp_path / "bad.yml"
    bad.write_text(yaml.safe_dump({"tasks": ["WIGHeight-v0"], "algos": ["dqn"], "seeds": [0],
                                   "budget": {"timesteps": 10}}))
    with pytest.raises(ValueError, match="algos"):
        load_sweep_config(bad)
    example = load_sweep_config(ROOT / "sweeps" / "example.yml")
    assert len(example.trials()) == 6


def test_tiny_sweep_end_to_end(tmp_path):
    pytest.importorskip("ray.tune")
    from agents.training import train
    from eval import main as eval_main
    from train import main as train_main

    cfg_path = _write_cfg(tmp_path, [0, 1])
    store = tmp_path / "store"
    cfg = load_sweep_config(cfg_path, store)
    t0, t1 = cfg.trials()
    # Seed 1 was killed after 512 steps: its checkpoint is there, final.json is not.
    partial = run_config_for(t1)
    partial.timesteps = 512
    train(partial)
    (partial.run_dir / "final.json").unlink()
    assert not trial_complete(t1)
    assert train_main(["sweep", "--config", str(cfg_path), "--storage", str(store),
                       "--verbose", "0"]) == 0
    for t in (t0, t1):
        assert trial_complete(t)
        info = json.loads((run_config_for(t).run_dir / "train_info.json").read_text())
        assert info["timesteps"] == 1024
    # Seed 1 resumed from its 512-step checkpoint rather than starting again.
    ckpts = run_config_for(t1).run_dir / "checkpoints"
    assert (ckpts / "step_0000000512" / "manifest.json").is_file()
    assert json.loads((ckpts / "latest.json").read_text())["steps"] == 1024
    info = json.loads((run_config_for(t1).run_dir / "train_info.json").read_text())
    assert info["resumed_from_steps"] == 512 and info["steps_this_process"] == 512
    assert json.loads((run_config_for(t0).run_dir / "train_info.json").read_text()
                      )["resumed_from_steps"] is None
    # A restarted sweep submits nothing: every trial is complete.
    from agents.sweep import run_sweep

    again = run_sweep(cfg, verbose=0)
    assert again["already_complete"] == 2 and again["ran"] == 0
    # Aggregation.
    out = tmp_path / "agg"
    assert eval_main(["--sweep", str(store), "--episodes", "1", "--levels", "none",
                      "--no-progress", "--out", str(out)]) == 0
    summary = (out / "sweep_summary.md").read_text()
    assert "| WIGHeight-v0 | ppo | 2 |" in summary
    assert (out / "performance_profiles.png").stat().st_size > 1000
    scores = (out / "sweep_scores.csv").read_text().splitlines()
    assert len(scores) == 3


def test_a_typo_in_one_variant_stops_the_sweep_before_ray_starts(tmp_path):
    import yaml

    from agents.sweep import load_sweep_config

    cfg = {"name": "typo", "tasks": ["WIGHeight-v0"], "algos": ["ppo", "sac"], "seeds": [0],
           "budget": {"timesteps": 1000},
           "variants": [{"name": "ok", "hyperparams": {"learning_rate": 1e-3}},
                        {"name": "bad", "algos": ["sac"], "hyperparams": {"tauu": 0.01}}]}
    path = tmp_path / "c.yml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match=r"variants\[1\] \('bad'\) for sac.*tauu"):
        load_sweep_config(path)
    cfg["variants"][1]["hyperparams"] = {"tau": 0.01}
    path.write_text(yaml.safe_dump(cfg))
    assert len(load_sweep_config(path).trials()) == 3
