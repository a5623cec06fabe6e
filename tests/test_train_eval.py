"""train.py -> save -> load -> evaluate round trip on a tiny budget; eval.py --quick."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents.evaluation import SB3Policy, evaluate, load_policy, seeds_for_level
from agents.policy_io import copy_policy
from agents.training import RunConfig, load_hyperparams, train

ROOT = Path(__file__).resolve().parent.parent


def test_hyperparams_are_zoo_format():
    hp = load_hyperparams("ppo", "WIGHeight-v0")
    assert hp["policy"] == "MlpPolicy" and hp["policy_kwargs"]["net_arch"] == [64, 64]
    assert load_hyperparams("sac", "WIGFlare-v0")["n_envs"] == 1
    with pytest.raises(KeyError, match="Nope-v0"):
        load_hyperparams("ppo", "Nope-v0")
    with pytest.raises(ValueError, match="algo"):
        load_hyperparams("dqn", "WIGHeight-v0")


def test_train_save_load_evaluate_and_resume(tmp_path):
    cfg = RunConfig(env_id="WIGThrustAltitude-v0", algo="ppo", seed=3, timesteps=2048,
                    n_envs=4, out_dir=tmp_path, checkpoint_freq=1024, eval_freq=1024,
                    n_eval_episodes=1, progress_bar=False, tensorboard=False, vec_env="native")
    final = train(cfg)
    assert final == cfg.run_dir / "final.json" and final.is_file()
    assert final.with_suffix(".npz").stat().st_size < 200_000
    assert not list(tmp_path.rglob("*.pkl")) and not list(tmp_path.rglob("*.zip"))
    latest = json.loads((cfg.run_dir / "checkpoints" / "latest.json").read_text())
    assert latest["steps"] == 2048
    assert (cfg.run_dir / "checkpoints" / latest["checkpoint"] / "manifest.json").is_file()
    # Resume to a larger budget continues from the checkpoint, not from zero.
    cfg.timesteps = 3072
    train(cfg)
    info = json.loads((cfg.run_dir / "train_info.json").read_text())
    assert info["timesteps"] == 3072 and info["resumed_from_steps"] == 2048
    assert info["steps_this_process"] == 1024
    latest = json.loads((cfg.run_dir / "checkpoints" / "latest.json").read_text())
    assert latest["steps"] >= 3072
    # Load and evaluate through eval's loader, with the run's VecNormalize statistics.
    exported = copy_policy(final, tmp_path / "pre" / "WIGThrustAltitude-v0_ppo.json")
    assert exported.with_name("WIGThrustAltitude-v0_ppo_vecnormalize.npz").is_file()
    pol = load_policy(exported)
    assert pol.obs_rms is not None and pol.spec["env_id"] == "WIGThrustAltitude-v0"
    a, _ = pol.predict(np.zeros(10, np.float32))
    assert a.shape == (1,)
    results, _ = evaluate(["WIGThrustAltitude-v0"], ["ppo"], ["none"], 2, progress=False,
                          pretrained_dir=exported.parent)
    assert results[0].controller == "ppo" and results[0].metrics["episodes"] == 2


def test_bad_model_files_give_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"missing_ppo\.zip"):
        SB3Policy(tmp_path / "missing_ppo.zip")
    bad = tmp_path / "WIGHeight-v0_ppo.zip"
    bad.write_bytes(b"not a zip at all")
    with pytest.raises(ValueError, match=r"WIGHeight-v0_ppo\.zip"):
        SB3Policy(bad)
    spec = tmp_path / "WIGHeight-v0_ppo.json"
    spec.write_text('{"format": "wig-gym-pol')
    with pytest.raises(ValueError, match=r"WIGHeight-v0_ppo\.json"):
        SB3Policy(spec)


def test_test_seeds_are_disjoint_across_levels():
    seen = set()
    for lv in ("none", "light", "moderate", "severe"):
        s = set(seeds_for_level(lv, 50))
        assert not (s & seen) and min(s) >= 1_000_000
        seen |= s


def test_eval_quick_end_to_end(tmp_path):
    import gzip

    out = tmp_path / "eval"
    r = subprocess.run([sys.executable, str(ROOT / "eval.py"), "--quick", "--no-progress",
                        "--episodes", "2", "--out", str(out)], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert (out / "episodes.csv.gz").is_file() and (out / "results.md").is_file()
    meta = json.loads((out / "meta.json").read_text())
    assert meta["episodes_per_row"] == 2 and meta["command"].startswith("python eval.py --quick")
    assert meta["versions"]["wig-gym"] and "env_kwargs" in meta and meta["wall_time_s"] >= 0
    with gzip.open(out / "episodes.csv.gz", "rt") as f:
        lines = f.read().splitlines()
    assert lines[0].startswith("env_id,controller,controller_kind,row,kind,gust_level")
    # The default rung only: 4 + 4 + 2 classical controllers and 4 policies (PPO for each
    # task, SAC for WIGHeight-v0), plus WIGThrustAltitude-v0's 3 at that rung with the
    # pitch damper; 2 episodes each.
    assert len(lines) == 1 + 2 * meta["rows"] and meta["rows"] == 17
    assert len(list((out / "img" / "results").glob("*.png"))) == 3
    assert "WIGFlare-v0" in r.stdout and "| `pid` |" in r.stdout
    for column in ("success [95% CI]", "early ends [95% CI]", "CVaR10", "cost", "by cause"):
        assert column in r.stdout
    # The report is what agents.report makes from the raw files.
    from agents import report

    assert (out / "results.md").read_text() == report.render(report.Report.load(out))


def test_rl_zoo3_trains_with_our_hyperparameters(tmp_path):
    pytest.importorskip("rl_zoo3")
    r = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env",
                        "WIGThrustAltitude-v0", "--gym-packages", "wig_gym", "-n", "1024",
                        "--conf-file", str(ROOT / "hyperparams" / "ppo.yml"), "-f",
                        str(tmp_path), "--eval-freq", "-1", "--seed", "1"],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert list(tmp_path.glob("ppo/WIGThrustAltitude-v0_*/WIGThrustAltitude-v0.zip"))


def test_same_seed_gives_the_same_policy(tmp_path):
    finals = []
    for run in ("a", "b"):
        cfg = RunConfig(env_id="WIGThrustAltitude-v0", algo="ppo", seed=7, timesteps=2048,
                        n_envs=4, out_dir=tmp_path / run, checkpoint_freq=10**6,
                        eval_freq=10**6, progress_bar=False, tensorboard=False)
        with np.load(train(cfg).with_suffix(".npz"), allow_pickle=False) as z:
            finals.append({k: z[k] for k in z.files})
    assert finals[0].keys() == finals[1].keys()
    assert all(np.array_equal(finals[0][k], finals[1][k]) for k in finals[0])


def test_results_record_the_package_version_and_the_env_kwargs(tmp_path):
    import json

    import wig_gym
    from agents.evaluation import Result, evaluate, write_tables

    r = evaluate(["WIGHeight-v0"], ["pid"], levels=["none"], n_episodes=2,
                 progress=False)[0][0]
    assert isinstance(r, Result)
    write_tables([r], tmp_path)
    meta = json.loads((tmp_path / "results.json").read_text())
    assert meta["versions"]["wig-gym"] == wig_gym.__version__
    assert meta["env_kwargs"] == {"WIGHeight-v0": {}}


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_each_off_policy_algorithm_trains_and_is_scored_at_a_toy_budget(tmp_path, algo):
    """The benchmark's pipeline at a toy budget: train.py's training, the best checkpoint,
    and tools/ship_median_policy.py's scoring of the seeds (--dry-run: nothing shipped)."""
    runs = tmp_path / "runs"
    for seed in (0, 1):
        cfg = RunConfig(env_id="WIGHeight-v0", algo=algo, seed=seed, timesteps=1200,
                        out_dir=runs, checkpoint_freq=600, eval_freq=1100,
                        n_eval_episodes=1, progress_bar=False, tensorboard=False)
        final = train(cfg)
        assert final.is_file() and (cfg.run_dir / "best" / "best_model.json").is_file()
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "ship_median_policy.py"),
                        "--env", "WIGHeight-v0", "--runs", str(runs), "--algo", algo,
                        "--n", "2", "--dry-run"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    import re

    scores = {int(k): float(v) for k, v in re.findall(
        rf"WIGHeight-v0_{algo}_seed(\d+): return (-?[\d.]+)", r.stdout)}
    assert sorted(scores) == [0, 1]
    # The lower median of two seeds is the lower-scoring one.
    assert f"lower median: seed {min(scores, key=scores.get)}" in r.stdout
