"""Evaluation of every controller on every task: the library behind ``eval.py``.

The test set is fixed and seeded: for gust level ``k`` (index in :data:`LEVELS`) and
episode ``i`` the seed is ``1_000_000 + 10_000 k + i``. Those seeds are disjoint from
the PID tuning seeds (500,000+), the tests' (2,000,000+) and SB3 training (below
100,000, its eval env at +10,000).
"""

from __future__ import annotations

import csv
import math
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .controllers import APPLICABLE, make_controller
from .metrics import Trajectory, aggregate, episode_metrics
from .rollout import run_episode

LEVELS: tuple[str, ...] = ("none", "light", "moderate", "severe")
ENV_IDS: tuple[str, ...] = ("WIGHeight-v0", "WIGFlare-v0", "WIGThrustAltitude-v0")
PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
TEST_SEED_BASE = 1_000_000

#: Table columns: (key in the aggregate, header, format).
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("success", "success", "{:.0%}"),
    ("return", "return", "{:.1f}"),
    ("return_ci", "95% CI", "{}"),
    ("rms_height_error_m", "RMS h err (m)", "{:.3f}"),
    ("surface_contact", "contacts", "{:.0%}"),
    ("settling_time_s", "settling (s)", "{:.1f}"),
    ("overshoot_m", "overshoot (m)", "{:.3f}"),
    ("control_effort", "effort", "{:.3f}"),
    ("control_variation", "variation", "{:.3f}"),
)


def seeds_for_level(level: str, n: int) -> list[int]:
    if level not in LEVELS:
        raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
    return [TEST_SEED_BASE + 10_000 * LEVELS.index(level) + i for i in range(n)]


class SB3Policy:
    """A saved SB3 model (plus optional VecNormalize statistics) behind ``predict``."""

    def __init__(self, path: str | Path, vecnormalize: str | Path | None = None) -> None:
        import pickle

        from stable_baselines3 import PPO, SAC, TD3

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"model file {self.path} does not exist")
        if not zipfile.is_zipfile(self.path):
            raise ValueError(f"model file {self.path} is not an SB3 zip (truncated or corrupt)")
        self.algo = self.path.stem.split("_")[-1].lower()
        classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
        if self.algo not in classes:
            raise ValueError(f"model file {self.path}: name must end in _ppo, _sac or _td3")
        try:
            self.model = classes[self.algo].load(self.path, device="cpu")
        except Exception as e:  # torch/zip errors are opaque: name the file instead
            raise ValueError(f"model file {self.path} could not be loaded as "
                             f"{self.algo.upper()}: {type(e).__name__}: {e}") from None
        self.obs_rms = None
        self.clip_obs = 10.0
        self.epsilon = 1e-8
        if vecnormalize is not None and Path(vecnormalize).is_file():
            try:
                with open(vecnormalize, "rb") as f:
                    vn = pickle.load(f)
            except Exception as e:
                raise ValueError(f"VecNormalize file {vecnormalize} is unreadable: {e}") from None
            self.obs_rms = vn.obs_rms
            self.clip_obs = vn.clip_obs
            self.epsilon = vn.epsilon
        self.name = self.path.stem

    def check_env(self, env: Any) -> None:
        space = self.model.observation_space
        if space.shape != env.observation_space.shape:
            raise ValueError(f"model file {self.path} expects observations {space.shape}, "
                             f"the env gives {env.observation_space.shape}")
        if self.model.action_space.shape != env.action_space.shape:
            raise ValueError(f"model file {self.path} acts in {self.model.action_space.shape}, "
                             f"the env takes {env.action_space.shape}")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                          -self.clip_obs, self.clip_obs).astype(np.float32)
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action, state


def pretrained_policies(env_id: str, directory: Path = PRETRAINED_DIR) -> dict[str, Path]:
    """Shipped models for ``env_id``: ``<env_id>_<algo>.zip`` -> name ``<algo>``."""
    out = {}
    for p in sorted(Path(directory).glob(f"{env_id}_*.zip")):
        out[p.stem.split("_")[-1].lower()] = p
    return out


def load_policy(path: Path) -> SB3Policy:
    vn = path.with_name(path.stem + "_vecnormalize.pkl")
    return SB3Policy(path, vn if vn.is_file() else None)


@dataclass
class Result:
    env_id: str
    controller: str
    level: str
    metrics: dict[str, float]


def evaluate(env_ids: Sequence[str] = ENV_IDS, controllers: Iterable[str] | None = None,
             levels: Sequence[str] = LEVELS, n_episodes: int = 50, progress: bool = True,
             pretrained_dir: Path = PRETRAINED_DIR, keep_traces_seed_index: int = 0
             ) -> tuple[list[Result], dict[str, dict[str, Trajectory]]]:
    """Run the test set. Returns the results and, per env, one trace per controller
    (episode ``keep_traces_seed_index`` of the first level) for the plots."""
    import gymnasium as gym

    import wig_gym  # noqa: F401

    wanted = None if controllers is None else set(controllers)
    jobs = []
    for env_id in env_ids:
        if env_id not in APPLICABLE:
            raise ValueError(f"env id must be one of {sorted(APPLICABLE)}, got {env_id!r}")
        names: list[tuple[str, Any]] = [(n, None) for n in APPLICABLE[env_id]]
        names += list(pretrained_policies(env_id, pretrained_dir).items())
        for name, path in names:
            if wanted is None or name in wanted:
                for level in levels:
                    jobs.append((env_id, name, path, level))
    if wanted is not None:
        known = {j[1] for j in jobs}
        missing = wanted - known
        if missing:
            raise ValueError(f"unknown or inapplicable controllers {sorted(missing)}")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs) * n_episodes, desc="eval", unit="ep")
    results: list[Result] = []
    traces: dict[str, dict[str, Trajectory]] = {}
    envs: dict[str, Any] = {}
    for env_id, name, path, level in jobs:
        env = envs.get(env_id) or envs.setdefault(env_id, gym.make(env_id))
        if path is None:
            policy = make_controller(name, env)
        else:
            policy = load_policy(path)
            policy.check_env(env)
        band = env.unwrapped.params.chord * 0.1
        rows = []
        for i, seed in enumerate(seeds_for_level(level, n_episodes)):
            tr = run_episode(env, policy, seed, options={"gust_level": level})
            rows.append(episode_metrics(tr, band, tr.h_start_m))
            if i == keep_traces_seed_index and level == levels[0]:
                traces.setdefault(env_id, {})[name] = tr
            if bar is not None:
                bar.update(1)
        results.append(Result(env_id, name, level, aggregate(rows)))
    if bar is not None:
        bar.close()
    return results, traces


def _cell(m: dict[str, float], key: str, fmt: str) -> str:
    if key == "return_ci":
        return f"[{m['return_ci_low']:.1f}, {m['return_ci_high']:.1f}]"
    v = m[key]
    return "-" if isinstance(v, float) and math.isnan(v) else fmt.format(v)


def write_tables(results: list[Result], out_dir: Path) -> tuple[Path, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "results.csv"
    keys = sorted({k for r in results for k in r.metrics})
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["env_id", "controller", "gust_level", *keys])
        for r in results:
            w.writerow([r.env_id, r.controller, r.level, *(r.metrics[k] for k in keys)])
    md_path = out_dir / "results.md"
    lines = []
    for env_id in dict.fromkeys(r.env_id for r in results):
        lines += [f"### {env_id}", "",
                  "| controller | gusts | " + " | ".join(c[1] for c in COLUMNS) + " |",
                  "|---|---|" + "---|" * len(COLUMNS)]
        for r in results:
            if r.env_id == env_id:
                cells = [_cell(r.metrics, k, f) for k, _, f in COLUMNS]
                lines.append(f"| {r.controller} | {r.level} | " + " | ".join(cells) + " |")
        lines.append("")
    md_path.write_text("\n".join(lines))
    return csv_path, md_path


def plot(results: list[Result], traces: dict[str, dict[str, Trajectory]], out_dir: Path
         ) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for env_id, by_ctrl in traces.items():
        fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
        for name, tr in by_ctrl.items():
            ax[0].plot(tr.t, tr.h, label=name)
            ax[1].plot(tr.t, tr.extra["pitch_deg"], label=name)
            ax[2].plot(tr.t, tr.extra["throttle"], label=name)
        first = next(iter(by_ctrl.values()))
        ax[0].plot(first.t, first.ref, "k--", lw=1, label="target")
        ax[0].set_ylabel("height (m)")
        ax[1].set_ylabel("pitch (deg)")
        ax[2].set_ylabel("throttle")
        ax[2].set_xlabel("t (s)")
        ax[0].legend(fontsize=8, ncol=3)
        ax[0].set_title(f"{env_id}: one shared test seed")
        p = out_dir / f"traces_{env_id}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    for key, label in (("success", "success rate"), ("rms_height_error_m", "RMS height error (m)")):
        fig, axes = plt.subplots(1, len(traces) or 1, figsize=(4 * max(len(traces), 1), 3.5),
                                 constrained_layout=True, squeeze=False)
        for ax, env_id in zip(axes[0], traces, strict=False):
            rs = [r for r in results if r.env_id == env_id]
            names = list(dict.fromkeys(r.controller for r in rs))
            levels = list(dict.fromkeys(r.level for r in rs))
            width = 0.8 / max(len(levels), 1)
            for j, lv in enumerate(levels):
                vals = [next((r.metrics[key] for r in rs if r.controller == n and r.level == lv),
                             np.nan) for n in names]
                ax.bar(np.arange(len(names)) + j * width, vals, width, label=lv)
            ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=30,
                          fontsize=8)
            ax.set_title(env_id, fontsize=9)
            ax.set_ylabel(label)
        axes[0][0].legend(fontsize=7)
        p = out_dir / f"bars_{key}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    return paths
