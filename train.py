"""Train an SB3 policy on a wig-gym task.

    python train.py --env WIGHeight-v0 --algo ppo --timesteps 300000 --seed 0 --n-envs 8

Hyperparameters come from ``hyperparams/<algo>.yml`` (rl-baselines3-zoo format);
command-line values override them. Runs write to ``--out/<env>_<algo>_seed<seed>/``:
TensorBoard logs (``tb/``), checkpoints at rollout boundaries (``checkpoints/step_*/``,
each written atomically, with a ``latest.json`` pointer), the best model by periodic
evaluation (``best/best_model.json``) and the final policy (``final.json`` + ``final.npz``
+ ``final_vecnormalize.npz``). Every file is plain arrays or JSON (no pickles, see
``agents/policy_io.py``). ``--resume`` continues from the latest intact checkpoint after
a kill and, on one thread, ends with the same policy as an uninterrupted run.

Sweeps on Ray Tune (tasks x algorithms x seeds, see ``docs/sweeps.md``)::

    python train.py sweep --config sweeps/example.yml [--address ray://...] [--restore]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from wig_gym.extras import exit_if_missing_extra

try:
    from agents.checkpoint import CheckpointError, has_checkpoint
    from agents.policy_io import UnsafeFileError, copy_policy
    from agents.training import ALGOS, RunConfig, train
except ModuleNotFoundError as _e:  # a base install: name the extra that brings it
    exit_if_missing_extra(_e, "train.py")
    raise


def sweep_main(argv: list[str]) -> int:
    """``train.py sweep``: run a sweep yml on Ray Tune (``agents/sweep.py``)."""
    parser = argparse.ArgumentParser(prog="train.py sweep",
                                     description="Run a tasks x algorithms x seeds sweep on "
                                                 "Ray Tune (docs/sweeps.md).")
    parser.add_argument("--config", type=Path, required=True, help="sweeps/<name>.yml")
    parser.add_argument("--storage", type=Path, default=None,
                        help="override the yml's storage path (default runs/sweeps/<name>); "
                             "on a cluster it must be a path every node sees")
    parser.add_argument("--address", default=None,
                        help="join an existing Ray cluster (e.g. auto or ray://host:10001) "
                             "instead of starting local Ray")
    parser.add_argument("--num-cpus", type=int, default=None,
                        help="CPUs for local Ray (default: the yml's num_cpus, else 2)")
    parser.add_argument("--restore", action="store_true",
                        help="resume the previous Tune experiment with Tuner.restore")
    parser.add_argument("--verbose", type=int, default=1, choices=(0, 1, 2))
    args = parser.parse_args(argv)
    from agents.sweep import load_sweep_config, run_sweep

    try:
        cfg = load_sweep_config(args.config, args.storage)
    except (ValueError, KeyError, FileNotFoundError) as e:
        parser.error(str(e))
    if args.num_cpus is not None:
        cfg.num_cpus = args.num_cpus
    summary = run_sweep(cfg, address=args.address, restore=args.restore, verbose=args.verbose)
    print(f"sweep {cfg.name}: {summary['trials']} trials, {summary['already_complete']} "
          f"already complete, {summary['ran']} run, {summary['errors']} errors, "
          f"{summary['wall_time_s']:.0f} s; results in {cfg.storage}")
    return 1 if summary["errors"] else 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "sweep":
        return sweep_main(argv[1:])
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="WIGHeight-v0")
    parser.add_argument("--algo", default="ppo", choices=ALGOS)
    parser.add_argument("--timesteps", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-envs", type=int, default=None)
    parser.add_argument("--vec-env", default="native", choices=("dummy", "subproc", "native"),
                        help="native: wig_gym's batched vector env through its SB3 adapter")
    parser.add_argument("--out", type=Path, default=Path("runs"))
    parser.add_argument("--resume", action="store_true",
                        help="continue from the run folder's latest checkpoint")
    parser.add_argument("--checkpoint-freq", type=int, default=20_000)
    parser.add_argument("--eval-freq", type=int, default=20_000)
    parser.add_argument("--n-eval-episodes", type=int, default=5,
                        help="episodes per periodic evaluation")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--no-tensorboard", action="store_true")
    parser.add_argument("--gust-level", default=None,
                        choices=("none", "light", "moderate", "severe", "strong", "near_gale",
                                 "gale", "strong_gale"),
                        help="the conditions rung (default: the task's own default rung)")
    parser.add_argument("--export", type=Path, default=None,
                        help="also copy the final policy (and VecNormalize stats) here as "
                             "<env>_<algo>.json/.npz, the layout eval.py loads")
    parser.add_argument("--allow-pickle", action="store_true",
                        help="--resume from a legacy checkpoint (SB3 zip and pickles): "
                             "unpickling runs any code the files contain; only for files "
                             "you trust (README: Security)")
    args = parser.parse_args(argv)
    if args.seed < 0 or args.seed >= 100_000:
        parser.error("--seed must be in [0, 100000) (higher seeds are reserved for tests)")
    env_kwargs = {} if args.gust_level is None else {"gust_level": args.gust_level}
    cfg = RunConfig(env_id=args.env, algo=args.algo, seed=args.seed, timesteps=args.timesteps,
                    n_envs=args.n_envs, out_dir=args.out, checkpoint_freq=args.checkpoint_freq,
                    eval_freq=args.eval_freq, n_eval_episodes=args.n_eval_episodes,
                    progress_bar=not args.no_progress,
                    tensorboard=not args.no_tensorboard, vec_env=args.vec_env,
                    env_kwargs=env_kwargs)
    if has_checkpoint(cfg.run_dir / "checkpoints") and not args.resume:
        parser.error(f"{cfg.run_dir} already has checkpoints: pass --resume to continue it, "
                     "or choose another --out/--seed")
    if args.allow_pickle:
        print("WARNING: --allow-pickle: a legacy checkpoint will be unpickled; this runs any "
              "code it contains", file=sys.stderr)
    try:
        final = train(cfg, allow_pickle=args.allow_pickle)
    except (UnsafeFileError, CheckpointError) as e:
        parser.error(str(e))
    print(f"final policy: {final}")
    if args.export is not None:
        dst = copy_policy(final, args.export / f"{args.env}_{args.algo}.json")
        print(f"exported to {dst}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ModuleNotFoundError as e:  # e.g. train.py sweep without the 'sweep' extra
        exit_if_missing_extra(e, "train.py")
        raise
