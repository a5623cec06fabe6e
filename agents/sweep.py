"""Sweeps on Ray Tune: tasks x algorithms x seeds (x hyperparameter variants).

The library behind ``python train.py sweep --config sweeps/<name>.yml`` and
``python eval.py --sweep RESULTS_DIR``; ``docs/sweeps.md`` documents the config format.

* :func:`load_sweep_config` parses the yml into a :class:`SweepConfig`;
  :meth:`SweepConfig.trials` expands it into one plain dict per trial.
* :func:`run_sweep` runs the pending trials on Ray Tune. Each trial is one ordinary
  :func:`agents.training.train` run whose run folder is a function of the trial's config
  only (``<storage>/trials/<variant>/<task>_<algo>_seed<seed>/``), never of Tune's trial
  id, so that a retried trial (``FailureConfig(max_failures=...)``) resumes from its
  ``checkpoints/latest.json``, and a restarted sweep skips trials that are already
  complete (:func:`trial_complete`).
* :func:`evaluate_sweep` evaluates every trial's final policy on the fixed test set and
  :func:`summarise` reports, per (task, algorithm), the interquartile mean (IQM) of the
  per-seed scores with stratified-bootstrap 95 % confidence intervals and performance
  profiles, following Agarwal et al., "Deep Reinforcement Learning at the Edge of the
  Statistical Precipice", NeurIPS 2021 (the ``rliable`` library's definitions,
  reimplemented here with NumPy so that they need no extra dependency).
"""

from __future__ import annotations

import csv
import json
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .training import ALGOS, HYPERPARAMS_DIR, RunConfig, load_hyperparams

DEFAULT_VARIANT = "default"
#: Keys a sweep yml may have.
_CONFIG_KEYS = {"name", "storage", "tasks", "algos", "seeds", "budget", "variants", "n_envs",
                "vec_env", "checkpoint_freq", "eval_freq", "n_eval_episodes", "env_kwargs",
                "num_cpus", "cpus_per_trial", "max_failures", "tensorboard"}


def _per_algo(value: Any, algo: str, what: str) -> Any:
    """``value`` or, if it is a mapping, ``value[algo]`` (``None`` when absent)."""
    if isinstance(value, dict):
        unknown = set(value) - set(ALGOS)
        if unknown:
            raise ValueError(f"{what}: keys must be algorithm names {ALGOS}, got {sorted(unknown)}")
        return value.get(algo)
    return value


@dataclass
class SweepConfig:
    """A parsed sweep yml (see ``docs/sweeps.md``)."""

    name: str
    storage: Path
    tasks: list[str]
    algos: list[str]
    seeds: list[int]
    timesteps: int | dict[str, int]
    variants: list[dict[str, Any]] = field(
        default_factory=lambda: [{"name": DEFAULT_VARIANT, "hyperparams": {}}])
    n_envs: int | dict[str, int] | None = None
    vec_env: str = "native"
    checkpoint_freq: int = 10_000
    eval_freq: int = 10_000
    n_eval_episodes: int = 2
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    num_cpus: int = 2
    cpus_per_trial: float = 1.0
    max_failures: int = 2
    time_budget_s: float | None = None
    tensorboard: bool = False

    def trials(self) -> list[dict[str, Any]]:
        """One JSON-able dict per trial: everything the trial function needs."""
        out = []
        for task in self.tasks:
            for algo in self.algos:
                for var in self.variants:
                    if var.get("algos") and algo not in var["algos"]:
                        continue
                    hp = dict(var.get("hyperparams") or {})
                    for seed in self.seeds:
                        out.append({
                            "task": task, "algo": algo, "seed": int(seed),
                            "variant": var["name"], "hyperparams": hp,
                            "timesteps": int(_per_algo(self.timesteps, algo, "budget.timesteps")),
                            "n_envs": _per_algo(self.n_envs, algo, "n_envs"),
                            "vec_env": self.vec_env,
                            "checkpoint_freq": self.checkpoint_freq,
                            "eval_freq": self.eval_freq,
                            "n_eval_episodes": self.n_eval_episodes,
                            "env_kwargs": dict(self.env_kwargs),
                            "tensorboard": self.tensorboard,
                            "storage": str(self.storage),
                        })
        return out


def check_hyperparams(algo: str, hp: dict[str, Any], where: str) -> None:
    """``ValueError`` naming ``where`` unless every key of the merged hyperparameters
    ``hp`` is a zoo key or a keyword of the algorithm's constructor (so that a typo in
    one variant stops the whole sweep before Ray starts, not after its retries)."""
    import inspect

    from .training import _ZOO_KEYS, _algo_class

    allowed = set(inspect.signature(_algo_class(algo).__init__).parameters) - {"self"}
    bad = sorted(k for k in hp if k not in _ZOO_KEYS and k not in allowed)
    if bad:
        raise ValueError(f"{where}: unknown hyperparameters {bad}; allowed: the zoo keys "
                         f"{sorted(_ZOO_KEYS)} and {algo}'s keyword arguments")


def load_sweep_config(path: str | Path, storage: str | Path | None = None) -> SweepConfig:
    """Parse and validate a sweep yml. ``storage`` overrides the yml's ``storage``
    (default ``runs/sweeps/<name>``); it is made absolute because Tune runs trials in
    other working directories."""
    path = Path(path)
    data = yaml.safe_load(path.read_text()) or {}
    unknown = set(data) - _CONFIG_KEYS
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}; allowed {sorted(_CONFIG_KEYS)}")
    for key in ("tasks", "algos", "seeds", "budget"):
        if key not in data:
            raise ValueError(f"{path}: missing required key {key!r}")
    name = str(data.get("name", path.stem))
    algos = [str(a).lower() for a in data["algos"]]
    bad = set(algos) - set(ALGOS)
    if bad:
        raise ValueError(f"{path}: algos must be among {ALGOS}, got {sorted(bad)}")
    seeds = [int(s) for s in data["seeds"]]
    if any(s < 0 or s >= 100_000 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(f"{path}: seeds must be distinct and in [0, 100000)")
    budget = data["budget"]
    if not isinstance(budget, dict) or "timesteps" not in budget:
        raise ValueError(f"{path}: budget must be a mapping with 'timesteps' "
                         "(an int, or one per algorithm)")
    timesteps = budget["timesteps"]
    for algo in algos:
        t = _per_algo(timesteps, algo, "budget.timesteps")
        if t is None or int(t) < 1:
            raise ValueError(f"{path}: budget.timesteps has no positive value for {algo}")
    variants = []
    for i, var in enumerate(data.get("variants") or [{"name": DEFAULT_VARIANT}]):
        if not isinstance(var, dict) or "name" not in var:
            raise ValueError(f"{path}: variants[{i}] must be a mapping with a 'name'")
        extra = set(var) - {"name", "hyperparams", "algos"}
        if extra:
            raise ValueError(f"{path}: variants[{i}] has unknown keys {sorted(extra)}")
        vname = str(var["name"])
        if not vname.replace("-", "").replace("_", "").replace(".", "").isalnum():
            raise ValueError(f"{path}: variant name {vname!r} must be [A-Za-z0-9._-]")
        variants.append({"name": vname, "hyperparams": dict(var.get("hyperparams") or {}),
                         "algos": [str(a).lower() for a in var.get("algos") or []]})
    if len({v["name"] for v in variants}) != len(variants):
        raise ValueError(f"{path}: variant names must be distinct")
    for task in data["tasks"]:
        for algo in algos:
            base = load_hyperparams(algo, task)  # fail now, not inside a Ray worker
            for i, var in enumerate(variants):
                if var["algos"] and algo not in var["algos"]:
                    continue
                check_hyperparams(algo, {**base, **var["hyperparams"]},
                                  f"{path}: variants[{i}] ({var['name']!r}) for {algo} on {task}")
    store = Path(storage if storage is not None else data.get("storage")
                 or Path("runs") / "sweeps" / name).expanduser().resolve()
    return SweepConfig(
        name=name, storage=store, tasks=[str(t) for t in data["tasks"]], algos=algos,
        seeds=seeds, timesteps=timesteps, variants=variants, n_envs=data.get("n_envs"),
        vec_env=str(data.get("vec_env", "native")),
        checkpoint_freq=int(data.get("checkpoint_freq", 10_000)),
        eval_freq=int(data.get("eval_freq", 10_000)),
        n_eval_episodes=int(data.get("n_eval_episodes", 2)),
        env_kwargs=dict(data.get("env_kwargs") or {}),
        num_cpus=int(data.get("num_cpus", 2)),
        cpus_per_trial=float(data.get("cpus_per_trial", 1)),
        max_failures=int(data.get("max_failures", 2)),
        time_budget_s=budget.get("time_budget_s"),
        tensorboard=bool(data.get("tensorboard", False)))


# --------------------------------------------------------------------------- trials


def run_config_for(trial: dict[str, Any]) -> RunConfig:
    """The :class:`RunConfig` of a trial. Its run folder depends on the trial's config
    only: ``<storage>/trials/<variant>/<task>_<algo>_seed<seed>/``."""
    out_dir = Path(trial["storage"]) / "trials" / trial["variant"]
    cfg = RunConfig(env_id=trial["task"], algo=trial["algo"], seed=trial["seed"],
                    timesteps=trial["timesteps"], n_envs=trial["n_envs"], out_dir=out_dir,
                    checkpoint_freq=trial["checkpoint_freq"], eval_freq=trial["eval_freq"],
                    n_eval_episodes=trial["n_eval_episodes"], progress_bar=False,
                    tensorboard=trial["tensorboard"], vec_env=trial["vec_env"],
                    env_kwargs=dict(trial["env_kwargs"]))
    if trial["hyperparams"]:
        cfg.hyperparams_dir = cfg.run_dir / "hyperparams"
    return cfg


def trial_complete(trial: dict[str, Any], legacy: bool = False) -> bool:
    """Whether the trial's run folder holds its final policy (``final.json``; with
    ``legacy``, a pre-safe-format ``final.zip`` instead) and a ``train_info.json``
    recording the trial's full budget."""
    run_dir = run_config_for(trial).run_dir
    info = run_dir / "train_info.json"
    final = run_dir / ("final.zip" if legacy else "final.json")
    if not (final.is_file() and info.is_file()):
        return False
    try:
        return int(json.loads(info.read_text())["timesteps"]) >= int(trial["timesteps"])
    except (ValueError, KeyError, OSError):
        return False


def run_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """Run (or resume, or skip) one trial; returns the metrics reported to Tune."""
    from .training import train

    cfg = run_config_for(trial)
    run_dir = cfg.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "trial.json").write_text(json.dumps(trial, indent=2))
    if trial_complete(trial):
        return {"timesteps": trial["timesteps"], "skipped": 1, "wall_time_s": 0.0}
    if trial["hyperparams"]:
        hp = load_hyperparams(trial["algo"], trial["task"], HYPERPARAMS_DIR)
        hp.update(trial["hyperparams"])
        cfg.hyperparams_dir.mkdir(parents=True, exist_ok=True)
        (cfg.hyperparams_dir / f"{trial['algo']}.yml").write_text(
            yaml.safe_dump({trial["task"]: hp}, sort_keys=False))
    t0 = time.time()
    train(cfg)  # resumes from the run folder's checkpoint, if any (exactly, no pickles)
    info = json.loads((run_dir / "train_info.json").read_text())
    resumed_from = info.get("resumed_from_steps")
    return {"timesteps": trial["timesteps"], "skipped": 0, "resumed": int(resumed_from is not None),
            "resumed_from_steps": resumed_from or 0, "wall_time_s": round(time.time() - t0, 1)}


def _tune_trainable(config: dict[str, Any]) -> None:
    """Tune's function trainable: one trial, config under ``config['trial']``."""
    from ray import tune

    tune.report(run_trial(config["trial"]))


def _trial_name(trial: Any) -> str:
    """Tune's trial name and folder: ``<task>_<algo>_<variant>_seed<seed>``, not the
    whole config."""
    t = trial.config["trial"]
    return f"{t['task']}_{t['algo']}_{t['variant']}_seed{t['seed']}"


def run_sweep(cfg: SweepConfig, address: str | None = None, restore: bool = False,
              verbose: int = 1) -> dict[str, Any]:
    """Run the sweep's pending trials on Ray Tune (local Ray unless ``address``).

    Complete trials are not submitted again. Each launch is a new Tune experiment in
    ``<storage>/tune/<timestamp>/``; with ``restore``, ``Tuner.restore`` resumes the latest
    one instead (its unfinished and errored trials run again and continue from their run
    folders' checkpoints; finished trials stay finished).
    """
    import ray
    from ray import tune

    cfg.storage.mkdir(parents=True, exist_ok=True)
    all_trials = cfg.trials()
    pending = [t for t in all_trials if not trial_complete(t)]
    summary: dict[str, Any] = {"trials": len(all_trials), "already_complete":
                               len(all_trials) - len(pending), "storage": str(cfg.storage)}
    (cfg.storage / "sweep.json").write_text(json.dumps(
        {"name": cfg.name, "trials": all_trials}, indent=2))
    if not pending:
        summary.update(ran=0, errors=0, wall_time_s=0.0)
        return summary
    t0 = time.time()
    started_ray = False
    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, log_to_driver=verbose > 1)
        else:
            ray.init(num_cpus=cfg.num_cpus, include_dashboard=False,
                     log_to_driver=verbose > 1)
        started_ray = True
    try:
        trainable = tune.with_resources(_tune_trainable, {"cpu": cfg.cpus_per_trial})
        tune_dir = cfg.storage / "tune"
        previous = [d for d in sorted(tune_dir.glob("*")) if tune.Tuner.can_restore(str(d))]
        if restore and previous:
            summary["restored"] = str(previous[-1])
            tuner = tune.Tuner.restore(str(previous[-1]), trainable, resume_unfinished=True,
                                       resume_errored=True)
        else:
            tuner = tune.Tuner(
                trainable,
                param_space={"trial": tune.grid_search(pending)},
                tune_config=tune.TuneConfig(time_budget_s=cfg.time_budget_s,
                                            trial_name_creator=_trial_name,
                                            trial_dirname_creator=_trial_name),
                run_config=tune.RunConfig(
                    name=time.strftime("%Y%m%d-%H%M%S"), storage_path=str(tune_dir),
                    verbose=verbose,
                    failure_config=tune.FailureConfig(max_failures=cfg.max_failures)))
        grid = tuner.fit()
        errors = sum(r.error is not None for r in grid)
    finally:
        if started_ray:
            ray.shutdown()
    summary.update(ran=len(pending), errors=errors, wall_time_s=round(time.time() - t0, 1))
    (cfg.storage / "sweep_summary.json").write_text(json.dumps(summary, indent=2))
    return summary


# --------------------------------------------------------------------- statistics


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean over all entries: the mean of the middle 50 % after removing
    ``floor(n/4)`` entries at each end (``scipy.stats.trim_mean(x, 0.25)``, as rliable)."""
    x = np.sort(np.asarray(scores, dtype=float).ravel())
    n = len(x)
    if n == 0:
        return float("nan")
    k = int(0.25 * n)
    return float(x[k:n - k].mean())


def stratified_bootstrap_ci(scores: np.ndarray, statistic: Callable[[np.ndarray], float] = iqm,
                            confidence: float = 0.95, reps: int = 2000, seed: int = 0
                            ) -> tuple[float, float, float]:
    """Point estimate and percentile confidence interval of ``statistic`` by the
    stratified bootstrap of Agarwal et al. (2021): ``scores`` is (runs x tasks); each
    bootstrap sample resamples the runs with replacement independently within every
    task (column), so that every task keeps its number of runs. A 1-D array is one task.
    """
    x = np.asarray(scores, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    n_runs, n_tasks = x.shape
    point = statistic(x)
    if n_runs < 2:
        return point, point, point
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n_runs, size=(reps, n_runs, n_tasks))
    cols = np.arange(n_tasks)[None, None, :]
    samples = x[idx, cols]  # (reps, runs, tasks)
    stats = np.array([statistic(s) for s in samples])
    alpha = (1 - confidence) / 2
    lo, hi = np.quantile(stats, [alpha, 1 - alpha])
    return point, float(lo), float(hi)


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """``P(X > Y)`` averaged over tasks (Agarwal et al. 2021, rliable's definition): for
    each task (column) the share of (run of X, run of Y) pairs where X scores higher,
    ties counting one half (the Mann-Whitney U statistic over ``n_x n_y``); 0.5 where the
    two columns are identical. ``scores_*`` are (runs x tasks); 1-D is one task."""
    x = np.asarray(scores_x, dtype=float)
    y = np.asarray(scores_y, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    y = y[:, None] if y.ndim == 1 else y
    if x.shape[1] != y.shape[1] or not len(x) or not len(y):
        raise ValueError(f"scores_x and scores_y must be (runs x tasks) with the same tasks, "
                         f"got {x.shape} and {y.shape}")
    out = []
    for t in range(x.shape[1]):
        a, b = x[:, t], y[:, t]
        if np.array_equal(a, b):
            out.append(0.5)
            continue
        d = a[:, None] - b[None, :]
        out.append(float(((d > 0).sum() + 0.5 * (d == 0).sum()) / d.size))
    return float(np.mean(out))


def performance_profile(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """Run-score distribution: the fraction of all runs (over tasks) scoring above tau."""
    x = np.asarray(scores, dtype=float).ravel()
    return np.array([(x > t).mean() for t in np.asarray(taus, dtype=float)])


# --------------------------------------------------------------------- evaluation


def find_trials(results_dir: str | Path) -> list[tuple[dict[str, Any], Path]]:
    """Every trial (its ``trial.json``) under a sweep's storage path, with its run folder."""
    out = []
    for p in sorted(Path(results_dir).glob("trials/*/*/trial.json")):
        out.append((json.loads(p.read_text()), p.parent))
    return out


def group_label(trial: dict[str, Any]) -> str:
    """The algorithm column: ``ppo``, or ``ppo[variant]`` for a non-default variant."""
    v = trial.get("variant", DEFAULT_VARIANT)
    return trial["algo"] if v == DEFAULT_VARIANT else f"{trial['algo']}[{v}]"


def evaluate_sweep(results_dir: str | Path, levels: Sequence[str], n_episodes: int,
                   progress: bool = False, allow_pickle: bool = False) -> list[dict[str, Any]]:
    """Evaluate each complete trial's final policy (``final.json``, the safe format) on
    the fixed test set (the seeds of :func:`agents.evaluation.seeds_for_level` at each of
    ``levels``); one row per trial with the per-seed mean return and success rate over
    all those episodes. A trial finished before the safe format (``final.zip`` +
    ``vecnormalize.pkl``) is loaded only with ``allow_pickle`` and raises
    :class:`~agents.policy_io.UnsafeFileError` otherwise."""
    from .evaluation import evaluate
    from .policy_io import UnsafeFileError, copy_policy, unsafe_message

    rows = []
    found = find_trials(results_dir)
    if not found:
        raise FileNotFoundError(f"no trials (trials/*/*/trial.json) under {results_dir}")
    for trial, run_dir in found:
        full = {**trial, "storage": str(Path(run_dir).parents[2])}
        legacy = not trial_complete(full) and trial_complete(full, legacy=True)
        if not (legacy or trial_complete(full)):
            print(f"skipping incomplete trial {run_dir}")
            continue
        if legacy and not allow_pickle:
            raise UnsafeFileError(unsafe_message(run_dir / "final.zip", "SB3 zip"))
        # evaluation's loader wants <env>_<algo>.json (+ .npz files) in a folder.
        export = run_dir / "export"
        export.mkdir(exist_ok=True)
        stem = f"{trial['task']}_{trial['algo']}"
        for old in export.glob(f"{stem}*"):
            old.unlink()
        if legacy:
            shutil.copyfile(run_dir / "final.zip", export / f"{stem}.zip")
            if (run_dir / "vecnormalize.pkl").is_file():
                shutil.copyfile(run_dir / "vecnormalize.pkl",
                                export / f"{stem}_vecnormalize.pkl")
        else:
            copy_policy(run_dir / "final.json", export / f"{stem}.json")
        results, _ = evaluate([trial["task"]], [trial["algo"]], list(levels), n_episodes,
                              progress=progress, pretrained_dir=export,
                              allow_pickle=allow_pickle)
        # Every level has n_episodes episodes, so the mean over levels is the episode mean.
        rows.append({"task": trial["task"], "algo": group_label(trial), "seed": trial["seed"],
                     "timesteps": trial["timesteps"], "episodes": n_episodes * len(levels),
                     "return": float(np.mean([r.metrics["return"] for r in results])),
                     "success": float(np.mean([r.metrics["success"] for r in results])),
                     "run_dir": str(run_dir)})
    return rows


def summarise(rows: list[dict[str, Any]], reps: int = 2000, seed: int = 0
              ) -> list[dict[str, Any]]:
    """Per (task, algorithm) and, with several tasks, per algorithm over all tasks
    (``task == 'all'``, stratified by task; returns are not normalised across tasks, so
    that row is only meaningful for tasks with comparable return scales): IQM of the
    per-seed mean return and success rate with stratified-bootstrap 95 % CIs."""
    out = []
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    algos = list(dict.fromkeys(r["algo"] for r in rows))
    for algo in algos:
        groups = [(task, [r for r in rows if r["task"] == task and r["algo"] == algo])
                  for task in tasks]
        groups = [(t, g) for t, g in groups if g]
        for task, g in groups:
            entry: dict[str, Any] = {"task": task, "algo": algo, "seeds": len(g)}
            for key in ("return", "success"):
                m, lo, hi = stratified_bootstrap_ci(np.array([r[key] for r in g]), iqm,
                                                    reps=reps, seed=seed)
                entry.update({f"{key}_iqm": m, f"{key}_ci_low": lo, f"{key}_ci_high": hi})
            out.append(entry)
        n_runs = {len(g) for _, g in groups}
        if len(groups) > 1 and len(n_runs) == 1:
            entry = {"task": "all", "algo": algo, "seeds": n_runs.pop()}
            for key in ("return", "success"):
                mat = np.array([[r[key] for r in sorted(g, key=lambda r: r["seed"])]
                                for _, g in groups]).T  # runs x tasks
                m, lo, hi = stratified_bootstrap_ci(mat, iqm, reps=reps, seed=seed)
                entry.update({f"{key}_iqm": m, f"{key}_ci_low": lo, f"{key}_ci_high": hi})
            out.append(entry)
    return out


def write_sweep_report(rows: list[dict[str, Any]], summary: list[dict[str, Any]],
                       out_dir: str | Path, reps: int = 500, seed: int = 0) -> list[Path]:
    """``sweep_scores.csv`` (one row per trial), ``sweep_summary.csv``/``.md`` and
    ``performance_profiles.png`` (one panel per task: fraction of seeds whose mean
    return exceeds tau, with a stratified-bootstrap 95 % band)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, table in (("sweep_scores.csv", rows), ("sweep_summary.csv", summary)):
        p = out / name
        with open(p, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
        paths.append(p)
    lines = ["| task | algorithm | seeds | IQM return | 95% CI | IQM success | 95% CI |",
             "|---|---|---|---|---|---|---|"]
    for s in summary:
        lines.append(f"| {s['task']} | {s['algo']} | {s['seeds']} | {s['return_iqm']:.1f} | "
                     f"[{s['return_ci_low']:.1f}, {s['return_ci_high']:.1f}] | "
                     f"{s['success_iqm']:.0%} | "
                     f"[{s['success_ci_low']:.0%}, {s['success_ci_high']:.0%}] |")
    md = out / "sweep_summary.md"
    md.write_text("\n".join(lines) + "\n")
    paths.append(md)
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.5 * len(tasks), 3.5), squeeze=False,
                             constrained_layout=True)
    rng = np.random.default_rng(seed)
    for ax, task in zip(axes[0], tasks, strict=True):
        rt = [r for r in rows if r["task"] == task]
        vals = np.array([r["return"] for r in rt])
        span = max(float(vals.max() - vals.min()), 1e-6)
        taus = np.linspace(vals.min() - 0.05 * span, vals.max() + 0.05 * span, 101)
        for algo in dict.fromkeys(r["algo"] for r in rt):
            x = np.array([r["return"] for r in rt if r["algo"] == algo])
            prof = performance_profile(x, taus)
            line, = ax.plot(taus, prof, label=algo)
            if len(x) > 1:
                boot = np.array([performance_profile(x[rng.integers(0, len(x), len(x))], taus)
                                 for _ in range(reps)])
                lo, hi = np.quantile(boot, [0.025, 0.975], axis=0)
                ax.fill_between(taus, lo, hi, color=line.get_color(), alpha=0.2)
        ax.set_title(task, fontsize=9)
        ax.set_xlabel("per-seed mean return τ")
        ax.set_ylabel("fraction of seeds with return > τ")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=8)
    p = out / "performance_profiles.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    paths.append(p)
    return paths
