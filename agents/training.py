"""Training SB3 policies on wig-gym tasks: the library behind ``train.py``.

Hyperparameters live in ``hyperparams/<algo>.yml`` in rl-baselines3-zoo's format (one
top-level key per env id; ``n_timesteps``, ``policy``, ``n_envs``, ``normalize`` and
the algorithm's keyword arguments; ``policy_kwargs`` may be the zoo's
``"dict(...)"`` string), so ``python -m rl_zoo3.train --algo ppo --env WIGHeight-v0
--gym-packages wig_gym`` reads the same files.

Runs are seeded (``set_random_seed`` seeds Python, NumPy and torch, and the envs get
``seed + i``). On CPU with ``torch.use_deterministic_algorithms`` left off, PyTorch
is deterministic for these small MLPs on one thread count; across machines or thread
counts results can differ in the last bits, which then grow. We set one torch
thread per process for repeatability.
"""

from __future__ import annotations

import ast
import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ALGOS = ("ppo", "sac", "td3")
HYPERPARAMS_DIR = Path(__file__).resolve().parent.parent / "hyperparams"

#: Zoo keys that are not algorithm keyword arguments.
_ZOO_KEYS = {"n_timesteps", "policy", "n_envs", "normalize", "env_wrapper", "frame_stack",
             "callback", "normalize_kwargs", "vec_env_wrapper"}


def _algo_class(algo: str):
    from stable_baselines3 import PPO, SAC, TD3

    classes = {"ppo": PPO, "sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"algo must be one of {sorted(classes)}, got {algo!r}")
    return classes[algo]


def _parse_zoo_value(key: str, value: Any) -> Any:
    """Zoo files write ``policy_kwargs: "dict(net_arch=[64, 64])"``; parse that safely."""
    if not isinstance(value, str) or not value.startswith("dict("):
        return value
    node = ast.parse(value, mode="eval").body
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == "dict" and not node.args):
        raise ValueError(f"{key}: only dict(key=literal, ...) is supported, got {value!r}")
    out = {}
    for kw in node.keywords:
        if isinstance(kw.value, ast.Name) and kw.value.id in ("True", "False", "None"):
            out[kw.arg] = ast.literal_eval(kw.value.id)
        else:
            out[kw.arg] = ast.literal_eval(kw.value)
    return out


@dataclass
class RunConfig:
    """One training run."""

    env_id: str
    algo: str
    seed: int = 0
    timesteps: int | None = None  # None: the yml's n_timesteps
    n_envs: int | None = None  # None: the yml's n_envs (default 1)
    out_dir: Path = Path("runs")
    checkpoint_freq: int = 20_000  # env steps (summed over envs)
    eval_freq: int = 20_000
    n_eval_episodes: int = 5
    progress_bar: bool = True
    tensorboard: bool = True
    vec_env: str = "dummy"  # dummy | subproc | native
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams_dir: Path = HYPERPARAMS_DIR

    @property
    def run_dir(self) -> Path:
        return Path(self.out_dir) / f"{self.env_id}_{self.algo}_seed{self.seed}"


def load_hyperparams(algo: str, env_id: str, directory: Path = HYPERPARAMS_DIR) -> dict[str, Any]:
    """The zoo-format entry for ``env_id`` in ``<directory>/<algo>.yml``."""
    _algo_class(algo)
    path = Path(directory) / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise KeyError(f"{path} has no entry for {env_id!r}; it has {sorted(data)}")
    return {k: _parse_zoo_value(k, v) for k, v in data[env_id].items()}


def make_vec_env(env_id: str, n_envs: int, seed: int, kind: str = "dummy",
                 env_kwargs: dict[str, Any] | None = None):
    """An SB3 VecEnv of ``n_envs`` copies, seeded ``seed + i``, wrapped in Monitor."""
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import wig_gym  # noqa: F401  (registers the envs)

    if kind == "native":
        from stable_baselines3.common.vec_env import VecMonitor

        from wig_gym.sb3 import WIGVecEnv

        vec = VecMonitor(WIGVecEnv(env_id, num_envs=n_envs, **(env_kwargs or {})))
        vec.seed(seed)
        return vec
    if kind not in ("dummy", "subproc"):
        raise ValueError(f"vec_env must be 'dummy', 'subproc' or 'native', got {kind!r}")
    cls = DummyVecEnv if kind == "dummy" else SubprocVecEnv
    return sb3_make_vec_env(env_id, n_envs=n_envs, seed=seed, vec_env_cls=cls,
                            env_kwargs=env_kwargs)


def _atomic_save(save_fn, path: Path) -> None:
    """Write via a temporary file in the same folder, then rename: a kill mid-write
    never leaves a truncated checkpoint under the final name."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp_", suffix=path.suffix)
    os.close(fd)
    try:
        save_fn(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _checkpoint_callback(run_dir: Path, freq: int, n_envs: int):
    from stable_baselines3.common.callbacks import BaseCallback

    ckpt = run_dir / "checkpoints"

    class AtomicCheckpoint(BaseCallback):
        """Model, replay buffer and VecNormalize statistics, each written atomically,
        then ``latest.json`` (also atomic) naming the complete set."""

        def _on_step(self) -> bool:
            if self.n_calls % max(freq // n_envs, 1) == 0:
                save_checkpoint(self.model, ckpt)
            return True

    return AtomicCheckpoint()


def save_checkpoint(model, ckpt_dir: Path) -> Path:
    steps = model.num_timesteps
    model_path = ckpt_dir / f"model_{steps}.zip"
    _atomic_save(model.save, model_path)
    entry: dict[str, Any] = {"steps": steps, "model": model_path.name}
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        rb = ckpt_dir / f"replay_{steps}.pkl"
        _atomic_save(model.save_replay_buffer, rb)
        entry["replay_buffer"] = rb.name
    venv = model.get_vec_normalize_env()
    if venv is not None:
        vn = ckpt_dir / f"vecnormalize_{steps}.pkl"
        _atomic_save(venv.save, vn)
        entry["vecnormalize"] = vn.name
    _atomic_save(lambda p: Path(p).write_text(json.dumps(entry)), ckpt_dir / "latest.json")
    return model_path


def train(cfg: RunConfig) -> Path:
    """Train one policy; returns the path of the final model zip.

    With ``resume`` semantics: if ``run_dir/checkpoints/latest.json`` exists the run
    continues from it (model, replay buffer, normalisation) up to the same budget.
    """
    import torch
    from stable_baselines3.common.callbacks import CallbackList, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    hp = load_hyperparams(cfg.algo, cfg.env_id, cfg.hyperparams_dir)
    timesteps = int(cfg.timesteps if cfg.timesteps is not None else hp.get("n_timesteps", 1e5))
    n_envs = int(cfg.n_envs if cfg.n_envs is not None else hp.get("n_envs", 1))
    normalize = hp.get("normalize", False)
    algo_kwargs = {k: v for k, v in hp.items() if k not in _ZOO_KEYS}
    policy = hp.get("policy", "MlpPolicy")
    set_random_seed(cfg.seed)
    run_dir = cfg.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    ckpt_dir = run_dir / "checkpoints"
    latest = ckpt_dir / "latest.json"

    env = make_vec_env(cfg.env_id, n_envs, cfg.seed, cfg.vec_env, cfg.env_kwargs)
    # Same wrapper stack as the training env, so that VecNormalize statistics can sync.
    eval_env = make_vec_env(cfg.env_id, 1, cfg.seed + 10_000, cfg.vec_env, cfg.env_kwargs)
    cls = _algo_class(cfg.algo)
    if latest.is_file():
        entry = json.loads(latest.read_text())
        if normalize and "vecnormalize" in entry:
            env = VecNormalize.load(str(ckpt_dir / entry["vecnormalize"]), env)
        elif normalize:
            env = VecNormalize(env, **(hp.get("normalize_kwargs") or {}))
        model = cls.load(ckpt_dir / entry["model"], env=env, device="cpu")
        if "replay_buffer" in entry:
            model.load_replay_buffer(ckpt_dir / entry["replay_buffer"])
        reset = False
    else:
        if normalize:
            env = VecNormalize(env, **(hp.get("normalize_kwargs") or {}))
        tb = str(run_dir / "tb") if cfg.tensorboard else None
        model = cls(policy, env, seed=cfg.seed, device="cpu", tensorboard_log=tb, verbose=0,
                    **algo_kwargs)
        reset = True
    if normalize:
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
        eval_env.obs_rms = env.obs_rms
    callbacks = CallbackList([
        _checkpoint_callback(run_dir, cfg.checkpoint_freq, n_envs),
        EvalCallback(eval_env, n_eval_episodes=cfg.n_eval_episodes,
                     eval_freq=max(cfg.eval_freq // n_envs, 1),
                     best_model_save_path=str(run_dir / "best"), log_path=str(run_dir / "eval"),
                     deterministic=True, verbose=0),
    ])
    remaining = timesteps - model.num_timesteps
    t0 = time.time()
    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=cfg.progress_bar,
                    reset_num_timesteps=reset, tb_log_name=f"{cfg.algo}")
    final = run_dir / "final.zip"
    _atomic_save(model.save, final)
    if normalize:
        _atomic_save(env.save, run_dir / "vecnormalize.pkl")
    (run_dir / "train_info.json").write_text(json.dumps({
        "env_id": cfg.env_id, "algo": cfg.algo, "seed": cfg.seed, "timesteps": timesteps,
        "n_envs": n_envs, "vec_env": cfg.vec_env, "wall_time_s": round(time.time() - t0, 1),
        "hyperparams": {k: (v if isinstance(v, (int, float, str, bool, list, dict)) else str(v))
                        for k, v in hp.items()},
    }, indent=2))
    env.close()
    eval_env.close()
    return final
