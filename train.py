"""Train an SB3 policy on a wig-gym task.

    python train.py --env WIGHeight-v0 --algo ppo --timesteps 300000 --seed 0 --n-envs 8

Hyperparameters come from ``hyperparams/<algo>.yml`` (rl-baselines3-zoo format);
command-line values override them. Runs write to ``--out/<env>_<algo>_seed<seed>/``:
TensorBoard logs (``tb/``), checkpoints (``checkpoints/``, written atomically with a
``latest.json`` pointer), the best model by periodic evaluation (``best/``) and
``final.zip``. ``--resume`` continues from the latest checkpoint after a kill.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from agents.training import ALGOS, RunConfig, train


def main(argv: list[str] | None = None) -> int:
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
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--no-tensorboard", action="store_true")
    parser.add_argument("--gust-level", default=None,
                        choices=("none", "light", "moderate", "severe"))
    parser.add_argument("--export", type=Path, default=None,
                        help="also copy the final model (and VecNormalize stats) here as "
                             "<env>_<algo>.zip, the layout eval.py loads")
    args = parser.parse_args(argv)
    if args.seed < 0 or args.seed >= 100_000:
        parser.error("--seed must be in [0, 100000) (higher seeds are reserved for tests)")
    env_kwargs = {} if args.gust_level is None else {"gust_level": args.gust_level}
    cfg = RunConfig(env_id=args.env, algo=args.algo, seed=args.seed, timesteps=args.timesteps,
                    n_envs=args.n_envs, out_dir=args.out, checkpoint_freq=args.checkpoint_freq,
                    eval_freq=args.eval_freq, progress_bar=not args.no_progress,
                    tensorboard=not args.no_tensorboard, vec_env=args.vec_env,
                    env_kwargs=env_kwargs)
    ckpt = cfg.run_dir / "checkpoints" / "latest.json"
    if ckpt.exists() and not args.resume:
        parser.error(f"{cfg.run_dir} already has checkpoints: pass --resume to continue it, "
                     "or choose another --out/--seed")
    final = train(cfg)
    print(f"final model: {final}")
    if args.export is not None:
        args.export.mkdir(parents=True, exist_ok=True)
        dst = args.export / f"{args.env}_{args.algo}.zip"
        shutil.copyfile(final, dst)
        vn = final.with_name("vecnormalize.pkl")
        if vn.exists():
            shutil.copyfile(vn, args.export / f"{args.env}_{args.algo}_vecnormalize.pkl")
        print(f"exported to {dst}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
